#include "anchoring/pipeline/evaluation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <optional>
#include <set>
#include <utility>

#include "anchoring/core/ground_truth.h"
#include "anchoring/sim/renderer.h"
#include "anchoring/sim/sim_source.h"

#include "apply_feedback.h"
#include "recognition_input.h"

namespace anchoring::pipeline {

namespace {

// Minimum-cost perfect assignment on a square n x n cost matrix (row-major):
// the Hungarian method (Kuhn 1955, Munkres 1957) in its O(n^3) shortest
// augmenting path form with row and column potentials u, v (reduced cost
// c(i, j) - u(i) - v(j) >= 0 throughout). Returns the column of each row.
// Index 0 of p and way is a virtual column holding the row being inserted.
std::vector<int> SolveAssignment(const std::vector<double>& cost, int n) {
  const double kInfinity = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0.0), v(n + 1, 0.0);
  std::vector<int> p(n + 1, 0), way(n + 1, 0);  // p[j]: the row (1-based) in column j, 0 for none
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::vector<double> min_reduced(n + 1, kInfinity);
    std::vector<bool> used(n + 1, false);
    do {
      used[j0] = true;
      const int i0 = p[j0];
      double delta = kInfinity;
      int j1 = 0;
      for (int j = 1; j <= n; ++j) {
        if (used[j]) continue;
        const double reduced = cost[static_cast<std::size_t>(i0 - 1) * n + (j - 1)] - u[i0] - v[j];
        if (reduced < min_reduced[j]) {
          min_reduced[j] = reduced;
          way[j] = j0;
        }
        if (min_reduced[j] < delta) {
          delta = min_reduced[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= n; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          min_reduced[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {  // flip the augmenting path back to the virtual column
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> column(n, -1);
  for (int j = 1; j <= n; ++j)
    if (p[j] != 0) column[p[j] - 1] = j - 1;
  return column;
}

// A one-to-one matching of rows to columns among the allowed pairs that has
// as many pairs as possible and, among those, the least total cost. Pairs
// not allowed, and the padding that makes the matrix square, cost kUnmatched,
// which exceeds any sum of allowed costs, so the solver leaves a row
// unmatched rather than trade one match for a cheaper total. Allowed costs
// must be in [0, kUnmatched / (rows + cols)). Returns (row, column) pairs.
constexpr double kUnmatched = 1e9;

std::vector<std::pair<int, int>> MaximumMinimumCostMatching(
    int rows, int cols, const std::function<std::optional<double>(int, int)>& cost) {
  const int n = std::max(rows, cols);
  if (n == 0 || rows == 0 || cols == 0) return {};
  std::vector<double> matrix(static_cast<std::size_t>(n) * n, kUnmatched);
  std::vector<bool> allowed(matrix.size(), false);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j)
      if (const std::optional<double> c = cost(i, j)) {
        matrix[static_cast<std::size_t>(i) * n + j] = *c;
        allowed[static_cast<std::size_t>(i) * n + j] = true;
      }
  const std::vector<int> column = SolveAssignment(matrix, n);
  std::vector<std::pair<int, int>> pairs;
  for (int i = 0; i < rows; ++i)
    if (column[i] >= 0 && column[i] < cols && allowed[static_cast<std::size_t>(i) * n + column[i]])
      pairs.emplace_back(i, column[i]);
  return pairs;
}

double Distance(const Eigen::Vector3f& a, const Eigen::Vector3f& b) { return (a - b).cast<double>().norm(); }

double Ratio(double numerator, double denominator, double if_empty) {
  return denominator > 0 ? numerator / denominator : if_empty;
}

}  // namespace

double IdentityScores::idf1() const { return Ratio(2.0 * idtp, 2.0 * idtp + idfp + idfn, 1.0); }
double IdentityScores::idp() const { return Ratio(idtp, idtp + idfp, 1.0); }
double IdentityScores::idr() const { return Ratio(idtp, idtp + idfn, 1.0); }
double IdentityScores::mota() const {
  if (truth_observations == 0) return misses + false_positives + id_switches == 0 ? 1.0 : 0.0;
  return 1.0 - static_cast<double>(misses + false_positives + id_switches) / truth_observations;
}
double IdentityScores::motp_m() const { return Ratio(match_distance_sum_m, matches, 0.0); }
double IdentityScores::category_accuracy() const { return Ratio(category_matches, matches, 0.0); }

void IdentityScores::Add(const IdentityScores& o) {
  frames += o.frames;
  truth_observations += o.truth_observations;
  anchor_observations += o.anchor_observations;
  hand_observations += o.hand_observations;
  matches += o.matches;
  misses += o.misses;
  false_positives += o.false_positives;
  duplicate_positives += o.duplicate_positives;
  false_positives_on_objects += o.false_positives_on_objects;
  misses_with_anchor_on += o.misses_with_anchor_on;
  id_switches += o.id_switches;
  fragmentations += o.fragmentations;
  match_distance_sum_m += o.match_distance_sum_m;
  category_matches += o.category_matches;
  idtp += o.idtp;
  idfp += o.idfp;
  idfn += o.idfn;
  truth_objects += o.truth_objects;
  anchors += o.anchors;
  false_anchors += o.false_anchors;
  hand_anchors += o.hand_anchors;
  hand_named_objects += o.hand_named_objects;
}

// The definitions, in the order they are computed per frame t:
//
// 0. Don't-care hypotheses. An anchor observation on the occluder (the hand
//    and arm) with no ground-truth object within T is removed before
//    anything is counted, the way MOT16 (Milan et al. 2016, §4.1.2) removes
//    hypotheses on its distractor classes: perceiving the hand is no error of
//    anchoring, and no object of the scene is missed by it.
// 1. CLEAR-MOT matching (Bernardin and Stiefelhagen 2008, §2.1.1 steps 1-2):
//    each pair (o, h) of frame t-1 is kept when o and h are both in frame t
//    and at most T apart; the remaining objects and anchors are matched one
//    to one by the Hungarian method, as many pairs as possible within T and,
//    among those, the least total distance.
// 2. Counts (their §2.1.1 steps 3-5): a matched object is a true positive
//    with its distance (MOTP = sum of distances / matches, their Eq. 1); an
//    unmatched object is a miss (FN), an unmatched anchor a false positive
//    (FP). An ID switch is counted when an object is matched to another
//    anchor than at its last matched frame, however long ago (the MOT
//    benchmarks' reading of their mismatch; ours: "the matched anchor id
//    changes between two matched frames"). MOTA = 1 - (FN + FP + IDSW) / GT
//    (their Eq. 2).
// 3. Fragmentation (Li, Huang and Nevatia 2009, §5, "Frag"): an object that
//    was matched, then is observable and unmatched in one or more frames, and
//    is matched again, counts one fragmentation per such interruption. Frames
//    in which the object is not observable (not in the ground truth) neither
//    start nor end an interruption.
// 4. IDF1 (Ristani et al. 2016, §4): over the whole scenario, objects and
//    anchors are matched one to one so as to maximise IDTP, the number of
//    frames in which a matched pair is present and at most T apart (their
//    bipartite matching with false-positive and false-negative costs; the
//    minimum of IDFP + IDFN is the maximum of IDTP since IDFP = hypotheses -
//    IDTP and IDFN = GT - IDTP). IDF1 = 2 IDTP / (2 IDTP + IDFP + IDFN),
//    IDP = IDTP / (IDTP + IDFP), IDR = IDTP / (IDTP + IDFN).
// 5. Anchors: a hand anchor has more than half its observations removed in
//    step 0; a false anchor is any other anchor never matched in step 1.
//    Category accuracy is the share of CLEAR-MOT matches whose anchor
//    category (its p_obj then) is the object's category.
IdentityScores ScoreIdentities(const std::vector<EvaluationFrame>& frames, const ScoringOptions& options) {
  const double t = options.match_distance_m;
  ANCHORING_THROW_UNLESS(t > 0 && std::isfinite(t), options.match_distance_m);
  IdentityScores scores;
  scores.frames = static_cast<std::int64_t>(frames.size());

  // Dense indices of the objects and anchors, in order of first appearance.
  std::map<int, int> object_index;
  std::map<AnchorId, int> anchor_index;
  std::vector<ObjectIdentity>& objects = scores.objects;
  std::vector<AnchorIdentity>& anchors = scores.anchor_identities;
  struct ObjectState {
    std::optional<int> last_anchor;  // at its last matched frame
    bool interrupted = false;        // unmatched while observable since that frame
  };
  std::vector<ObjectState> state;
  std::map<std::pair<int, int>, std::int64_t> pair_frames;  // (object, anchor) -> frames present together within T
  std::map<int, int> previous;                              // object -> anchor matched in the previous frame

  for (std::size_t f = 0; f < frames.size(); ++f) {
    const EvaluationFrame& frame = frames[f];
    std::vector<int> gt;  // dense object index per truth entry
    for (const TruthObservation& o : frame.truth) {
      auto [it, inserted] = object_index.try_emplace(o.object_id, static_cast<int>(objects.size()));
      if (inserted) {
        objects.push_back({});
        objects.back().object_id = o.object_id;
        state.push_back({});
      }
      ANCHORING_THROW_UNLESS(std::find(gt.begin(), gt.end(), it->second) == gt.end(), "object listed twice in a frame",
                             f, o.object_id);
      gt.push_back(it->second);
      objects[it->second].category = o.category;
      ++objects[it->second].frames;
    }
    scores.truth_observations += static_cast<std::int64_t>(gt.size());

    // Step 0: drop the don't-care hypotheses.
    std::vector<const AnchorObservation*> hyp;
    std::vector<int> hyp_anchor;
    std::set<AnchorId> seen;
    for (const AnchorObservation& h : frame.anchors) {
      ANCHORING_THROW_UNLESS(seen.insert(h.anchor_id).second, "anchor listed twice in a frame", f, h.anchor_id.value());
      auto [it, inserted] = anchor_index.try_emplace(h.anchor_id, static_cast<int>(anchors.size()));
      if (inserted) {
        anchors.push_back({});
        anchors.back().anchor_id = h.anchor_id;
      }
      AnchorIdentity& a = anchors[it->second];
      a.category = h.category;
      ++a.frames;
      ++a.surface_frames[h.surface_label];
      const bool near_object = std::any_of(frame.truth.begin(), frame.truth.end(), [&](const TruthObservation& o) {
        return Distance(o.position, h.position) <= t;
      });
      if (h.named_occluder || (h.on_occluder && !near_object)) {
        ++a.hand_frames;
        a.hand_named_object_frames += !h.named_occluder;
        ++scores.hand_observations;
        continue;
      }
      hyp.push_back(&h);
      hyp_anchor.push_back(it->second);
    }
    scores.anchor_observations += static_cast<std::int64_t>(hyp.size());

    // IDF1's pair counts (step 4 needs the whole scenario).
    for (std::size_t i = 0; i < gt.size(); ++i)
      for (std::size_t j = 0; j < hyp.size(); ++j)
        if (Distance(frame.truth[i].position, hyp[j]->position) <= t) ++pair_frames[{gt[i], hyp_anchor[j]}];

    // Step 1: keep last frame's pairs, then the Hungarian method for the rest.
    std::vector<int> match_of_truth(gt.size(), -1);  // index into hyp
    std::vector<bool> hyp_taken(hyp.size(), false);
    for (std::size_t i = 0; i < gt.size(); ++i) {
      const auto it = previous.find(gt[i]);
      if (it == previous.end()) continue;
      for (std::size_t j = 0; j < hyp.size(); ++j)
        if (hyp_anchor[j] == it->second && !hyp_taken[j] && Distance(frame.truth[i].position, hyp[j]->position) <= t) {
          match_of_truth[i] = static_cast<int>(j);
          hyp_taken[j] = true;
          break;
        }
    }
    std::vector<int> free_truth, free_hyp;
    for (std::size_t i = 0; i < gt.size(); ++i)
      if (match_of_truth[i] < 0) free_truth.push_back(static_cast<int>(i));
    for (std::size_t j = 0; j < hyp.size(); ++j)
      if (!hyp_taken[j]) free_hyp.push_back(static_cast<int>(j));
    const auto pairs = MaximumMinimumCostMatching(
        static_cast<int>(free_truth.size()), static_cast<int>(free_hyp.size()),
        [&](int r, int c) -> std::optional<double> {
          const double d = Distance(frame.truth[free_truth[r]].position, hyp[free_hyp[c]]->position);
          if (d <= t) return d;
          return std::nullopt;
        });
    for (const auto& [r, c] : pairs) {
      match_of_truth[free_truth[r]] = free_hyp[c];
      hyp_taken[free_hyp[c]] = true;
    }

    // Steps 2 and 3.
    std::map<int, int> current;
    for (std::size_t i = 0; i < gt.size(); ++i) {
      ObjectIdentity& object = objects[gt[i]];
      ObjectState& s = state[gt[i]];
      if (match_of_truth[i] < 0) {
        ++scores.misses;
        if (s.last_anchor) s.interrupted = true;
        continue;
      }
      const int j = match_of_truth[i];
      const int anchor = hyp_anchor[j];
      ++scores.matches;
      ++object.matched_frames;
      scores.match_distance_sum_m += Distance(frame.truth[i].position, hyp[j]->position);
      if (hyp[j]->category == frame.truth[i].category) ++scores.category_matches;
      if (s.last_anchor && *s.last_anchor != anchor) {
        ++scores.id_switches;
        ++object.id_switches;
      }
      if (s.interrupted) {
        ++scores.fragmentations;
        ++object.fragmentations;
        s.interrupted = false;
      }
      s.last_anchor = anchor;
      if (std::find(object.anchors.begin(), object.anchors.end(), anchors[anchor].anchor_id) == object.anchors.end())
        object.anchors.push_back(anchors[anchor].anchor_id);
      ++anchors[anchor].matched_frames;
      ++anchors[anchor].matched_objects[object.object_id];
      current[gt[i]] = anchor;
    }
    for (std::size_t j = 0; j < hyp.size(); ++j) {
      if (hyp_taken[j]) continue;
      ++scores.false_positives;
      const bool near_object = std::any_of(frame.truth.begin(), frame.truth.end(), [&](const TruthObservation& o) {
        return Distance(o.position, hyp[j]->position) <= t;
      });
      if (near_object) ++scores.duplicate_positives;
      const bool on_object = std::any_of(frame.truth.begin(), frame.truth.end(), [&](const TruthObservation& o) {
        return o.object_id == hyp[j]->surface_label;
      });
      if (on_object) ++scores.false_positives_on_objects;
    }
    for (std::size_t i = 0; i < gt.size(); ++i) {
      if (match_of_truth[i] >= 0) continue;
      for (std::size_t j = 0; j < hyp.size(); ++j)
        if (!hyp_taken[j] && hyp[j]->surface_label == frame.truth[i].object_id) {
          ++scores.misses_with_anchor_on;
          break;
        }
    }
    previous = std::move(current);
  }

  // Step 4: the global identity matching, maximising IDTP: the Hungarian
  // method on cost -IDTP, square-padded with 0 (an object or anchor left
  // without identity adds nothing). Pairs that never agree cost 0 too, and
  // are dropped if the solver pairs them.
  const int n = static_cast<int>(std::max(objects.size(), anchors.size()));
  if (n > 0) {
    std::vector<double> cost(static_cast<std::size_t>(n) * n, 0.0);
    for (const auto& [pair, count] : pair_frames)
      cost[static_cast<std::size_t>(pair.first) * n + pair.second] = -static_cast<double>(count);
    const std::vector<int> column = SolveAssignment(cost, n);
    for (int r = 0; r < static_cast<int>(objects.size()); ++r) {
      const auto it = pair_frames.find({r, column[r]});
      if (it == pair_frames.end()) continue;
      scores.idtp += it->second;
      objects[r].identity = anchors[column[r]].anchor_id;
      objects[r].identity_frames = it->second;
    }
  }
  scores.idfp = scores.anchor_observations - scores.idtp;
  scores.idfn = scores.truth_observations - scores.idtp;

  // Step 5.
  scores.truth_objects = static_cast<std::int64_t>(objects.size());
  scores.anchors = static_cast<std::int64_t>(anchors.size());
  for (AnchorIdentity& a : anchors) {
    a.hand_anchor = 2 * a.hand_frames > a.frames;
    a.false_anchor = !a.hand_anchor && a.matched_frames == 0;
    a.hand_named_object = a.hand_anchor && 2 * a.hand_named_object_frames > a.frames;
    scores.hand_anchors += a.hand_anchor;
    scores.hand_named_objects += a.hand_named_object;
    scores.false_anchors += a.false_anchor;
  }
  return scores;
}

namespace {

// The label most of the frame's labelled points within `radius` of
// `position` carry (0 when none): which truth an anchor's position lies on.
// Searches the pixels of the square that the sphere projects into.
std::uint16_t SurfaceLabel(const Frame& frame, const Eigen::Vector3f& position, double radius) {
  if (!(position.z() > 0.05f) || !position.allFinite()) return 0;
  const Intrinsics& k = frame.intrinsics;
  const double z = position.z();
  const int u0 = static_cast<int>(std::lround(k.fx * position.x() / z + k.cx));
  const int v0 = static_cast<int>(std::lround(k.fy * position.y() / z + k.cy));
  const int half =
      std::min(200, static_cast<int>(std::ceil(std::max(k.fx, k.fy) * radius / std::max(z - radius, 0.05))));
  std::map<std::uint16_t, int> votes;
  const float r2 = static_cast<float>(radius * radius);
  for (int v = std::max(0, v0 - half); v <= std::min(frame.height - 1, v0 + half); ++v)
    for (int u = std::max(0, u0 - half); u <= std::min(frame.width - 1, u0 + half); ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * frame.width + u;
      const std::uint16_t label = frame.truth->labels[i];
      if (label == 0 || !std::isfinite(frame.points[i].z())) continue;
      if ((frame.points[i] - position).squaredNorm() <= r2) ++votes[label];
    }
  std::uint16_t best = 0;
  int best_votes = 0;
  for (const auto& [label, n] : votes)
    if (n > best_votes) {
      best = label;
      best_votes = n;
    }
  return best;
}

}  // namespace

// Ground truth: the position is the centroid of the object's visible points
// with depth, not ObjectTruth::position_camera. A depth camera measures only
// the surface facing it, so a percept's centroid is that surface's centroid;
// the 3D centroid sits several centimetres behind it for a bowl or a bottle
// (half the object's depth), which would make the 5 cm threshold a test of
// the object's size rather than of anchoring. Perception's own tests compare
// against the same point (tests/engine/pipeline/perception_sim_test.cc).
EvaluationFrame MakeEvaluationFrame(const Frame& frame, const anchors::AnchorDelta& delta,
                                    const AnchoringEvaluationOptions& options) {
  ANCHORING_THROW_UNLESS(frame.truth != nullptr, "frame without ground truth", frame.sequence);
  const FrameTruth& truth = *frame.truth;
  ANCHORING_THROW_UNLESS(truth.labels.size() == frame.pixel_count(), truth.labels.size(), frame.pixel_count());
  struct Sum {
    Eigen::Vector3d points = Eigen::Vector3d::Zero();
    int count = 0;
  };
  std::vector<Sum> sums(FrameTruth::kOccluderLabel + 1);
  for (std::size_t i = 0; i < frame.pixel_count(); ++i) {
    const std::uint16_t label = truth.labels[i];
    if (label == 0 || !std::isfinite(frame.points[i].z())) continue;
    if (label >= sums.size()) sums.resize(label + 1);
    sums[label].points += frame.points[i].cast<double>();
    ++sums[label].count;
  }
  EvaluationFrame out;
  auto add_truth = [&](int id, const std::string& category) {
    if (id < 0 || static_cast<std::size_t>(id) >= sums.size()) return;
    const Sum& s = sums[id];
    if (s.count < options.min_visible_pixels) return;
    out.truth.push_back({id, category, (s.points / s.count).cast<float>()});
  };
  for (const ObjectTruth& o : truth.objects) add_truth(o.object_id, o.category);
  if (options.include_hand) add_truth(FrameTruth::kOccluderLabel, "hand");

  // Hypotheses: the anchors this update touched, at their last position
  // sample of the frame, with their category after the update.
  std::vector<AnchorId> updated;
  for (const anchors::AnchorEvent& e : delta.events) {
    if (e.kind != anchors::EventKind::kAcquire && e.kind != anchors::EventKind::kReacquire &&
        e.kind != anchors::EventKind::kTrack)
      continue;
    if (std::find(updated.begin(), updated.end(), e.anchor_id) == updated.end()) updated.push_back(e.anchor_id);
  }
  for (const AnchorId& id : updated) {
    AnchorObservation h;
    h.anchor_id = id;
    bool has_position = false;
    for (const anchors::AnchorDelta::NewSample& s : delta.samples)
      if (s.anchor_id == id && s.attribute == anchors::kPositionAttribute && s.sample.values.size() == 3) {
        h.position = Eigen::Vector3f(s.sample.values[0], s.sample.values[1], s.sample.values[2]);
        has_position = true;
      }
    if (!has_position) continue;
    for (const anchors::Anchor& a : delta.changed)
      if (a.anchor_id == id) h.category = a.category;
    h.surface_label = SurfaceLabel(frame, h.position, options.match_distance_m);
    h.on_occluder = !options.include_hand && h.surface_label == FrameTruth::kOccluderLabel;
    h.named_occluder = !options.include_hand && h.category == options.perceiver.occluder_category;
    out.anchors.push_back(std::move(h));
  }
  return out;
}

namespace {

// As Engine's fallback: without a table, up is the camera's -y.
const Eigen::Vector4f kNoTable(0.0f, -1.0f, 0.0f, 0.0f);

// A merge decided in this frame: the fragment's observations of the frame
// are the survivor's.
void RenameInDelta(anchors::AnchorDelta& delta, const AnchorId& from, const AnchorId& to) {
  for (anchors::AnchorEvent& e : delta.events)
    if (e.anchor_id == from) e.anchor_id = to;
  for (anchors::AnchorDelta::NewSample& s : delta.samples)
    if (s.anchor_id == from) s.anchor_id = to;
  for (anchors::Anchor& a : delta.changed)
    if (a.anchor_id == from) a.anchor_id = to;
}

}  // namespace

Result<AnchoringEvaluation> EvaluateAnchoring(const AnchoringEvaluationOptions& options) {
  ANCHORING_THROW_UNLESS(options.scenarios >= 1, options.scenarios);
  ANCHORING_THROW_UNLESS(!options.scenario_names.empty(), "no scenario names");
  ANCHORING_THROW_UNLESS(options.fps > 0 && options.fps <= 1000, options.fps);
  ANCHORING_THROW_UNLESS(options.max_frames >= 0, options.max_frames);
  ANCHORING_THROW_UNLESS(options.match_distance_m > 0 && std::isfinite(options.match_distance_m),
                         options.match_distance_m);
  ANCHORING_THROW_UNLESS(options.min_visible_pixels >= 1, options.min_visible_pixels);
  using SteadyClock = std::chrono::steady_clock;
  const auto start = SteadyClock::now();
  AnchoringEvaluation result;
  sim::Renderer renderer;
  const std::size_t names = options.scenario_names.size();
  for (int i = 0; i < options.scenarios; ++i) {
    const auto scenario_start = SteadyClock::now();
    const std::string& name = options.scenario_names[static_cast<std::size_t>(i) % names];
    const std::uint64_t seed = options.first_seed + static_cast<std::uint64_t>(i) / names;
    Result<sim::Scenario> scenario = sim::Scenario::Make(name, seed, options.scenario);
    if (!scenario.ok()) return scenario.status();
    if (options.on_scenario_start) options.on_scenario_start(i, options.scenarios, *scenario);

    // A fresh scene: new trackers, new anchors, symbols from 1.
    perception::Perceiver perceiver(options.perceiver, options.classifier);
    anchors::Anchorer anchorer(options.anchorer);
    ScenarioEvaluation evaluation;
    evaluation.scenario = name;
    evaluation.seed = seed;
    evaluation.frames = scenario->FrameCount(options.fps);
    if (options.max_frames > 0) evaluation.frames = std::min(evaluation.frames, options.max_frames);
    std::vector<EvaluationFrame> frames;
    frames.reserve(static_cast<std::size_t>(evaluation.frames));
    std::unique_ptr<learning::ActionRecognizer> recognizer;
    std::unique_ptr<affordance::AnchorFeedback> feedback;
    std::optional<perception::TableFrame> table;
    if (options.feedback_model) {
      recognizer = std::make_unique<learning::ActionRecognizer>(options.feedback_model, options.recognizer);
      feedback = std::make_unique<affordance::AnchorFeedback>(options.feedback_model, options.knowledge, options.feedback);
    }
    for (int k = 0; k < evaluation.frames; ++k) {
      const Frame frame = sim::RenderScenarioFrame(*scenario, k, options.fps, renderer);
      // As Engine::Perceive: a frame that perception refuses is an empty
      // frame for anchoring, so that lifespans still run.
      Result<PerceptSet> percepts = perceiver.Perceive(frame);
      PerceptSet input;
      if (percepts.ok()) {
        input = std::move(percepts).value();
      } else {
        ++evaluation.perception_failures;
        input.frame_sequence = frame.sequence;
        input.stamp = frame.stamp;
      }
      anchors::AnchorDelta delta = anchorer.Update(input);
      if (feedback) {
        if (input.table_plane) table = perception::TableFrame::FromPlane(*input.table_plane);
        const perception::TableFrame tf = table.value_or(perception::TableFrame::FromPlane(kNoTable));
        const std::shared_ptr<const anchors::AnchorSet> set = anchorer.snapshot();
        recognizer->Update(ToSeconds(input.stamp), RecognitionInput(*set, input.stamp, tf));
        const auto to_table = [&tf](const Eigen::Vector3f& p) { return InTableFrame(tf, p); };
        const std::vector<affordance::FeedbackDecision> decisions =
            feedback->Update(*set, recognizer->live(), input.stamp, to_table);
        for (const anchors::AnchorDelta& applied : ApplyFeedback(anchorer, decisions, input.stamp))
          for (const anchors::AnchorEvent& e : applied.events) {
            if (e.kind == anchors::EventKind::kMerge) {
              ++evaluation.merges;
              RenameInDelta(delta, e.anchor_id, AnchorId(e.details.at("into")));
            }
            if (e.kind == anchors::EventKind::kRelabel) ++evaluation.relabels;
          }
        // The frame reports the anchors as they are after the feedback.
        const std::shared_ptr<const anchors::AnchorSet> after = anchorer.snapshot();
        for (anchors::Anchor& a : delta.changed)
          if (const anchors::Anchor* now = after->Find(a.anchor_id)) a.category = now->category;
      }
      frames.push_back(MakeEvaluationFrame(frame, delta, options));
    }
    evaluation.scores = ScoreIdentities(frames, {options.match_distance_m});
    evaluation.seconds = std::chrono::duration<double>(SteadyClock::now() - scenario_start).count();
    result.totals.Add(evaluation.scores);
    result.merges += evaluation.merges;
    result.relabels += evaluation.relabels;
    result.scenarios.push_back(std::move(evaluation));
    if (options.on_scenario_done) options.on_scenario_done(i, options.scenarios, result.scenarios.back());
  }
  result.seconds = std::chrono::duration<double>(SteadyClock::now() - start).count();
  return result;
}

}  // namespace anchoring::pipeline
