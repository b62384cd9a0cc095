#include "anchoring/pipeline/tracking_evaluation.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>

#include "anchoring/core/ground_truth.h"
#include "anchoring/sim/scenario.h"
#include "anchoring/sim/scene.h"
#include "anchoring/sim/sim_source.h"

namespace anchoring::pipeline {

namespace {

constexpr double kFps = 30.0;

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// What is followed of one object of interest.
struct Followed {
  std::optional<TrackId> track;
  Eigen::Vector3f offset = Eigen::Vector3f::Zero();  // tracked point minus the true centroid, table frame, when taken
  Eigen::Quaternionf turned_from = Eigen::Quaternionf::Identity();  // the object's true orientation then
  Eigen::Quaternionf track_orientation = Eigen::Quaternionf::Identity();  // the track's orientation then
  std::uint64_t generation = 0;                      // the track's model generation then
  std::vector<double> errors;
  DriftedFrames drifted;
  int lost = 0, relearnt_off = 0;
  std::vector<FollowedFrame> history;  // from the frame after its track first lay on it
  std::optional<Eigen::Vector3f> last_position;  // the object's true position the frame before
};

// The centroid of the object's truly visible points with depth, and the
// share of its visible pixels without depth.
struct VisiblePixels {
  std::optional<Eigen::Vector3f> centroid;
  double no_depth_fraction = 0;
};

VisiblePixels VisibleOf(const Frame& f, int id) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int with_depth = 0, without = 0;
  for (std::size_t i = 0; i < f.points.size(); ++i) {
    if (f.truth->labels[i] != id) continue;
    if (std::isfinite(f.points[i].z())) {
      sum += f.points[i].cast<double>();
      ++with_depth;
    } else {
      ++without;
    }
  }
  VisiblePixels out;
  if (with_depth > 0) out.centroid = (sum / with_depth).cast<float>();
  if (with_depth + without > 0) out.no_depth_fraction = static_cast<double>(without) / (with_depth + without);
  return out;
}

// Whether at least half of a (non-empty) footprint truly is `label`.
bool Mostly(const std::vector<int>& footprint, const Frame& f, int label) {
  const auto on = std::count_if(footprint.begin(), footprint.end(), [&](int pixel) { return f.truth->labels[pixel] == label; });
  return !footprint.empty() && 2 * static_cast<std::size_t>(on) >= footprint.size();
}

// Whether a track that re-learnt its model learnt it from the object: at
// least half of what its model explains now (its footprint) is the object's.
// A part of the object counts (the head of a spoon whose handle is in the
// hand's cluster); the hand holding it, or another object, does not.
bool LearntOn(const std::vector<int>& footprint, const Frame& f, int id) { return Mostly(footprint, f, id); }

// Where a drifted track lies (tracking_evaluation.h).
void CountDrift(const std::vector<int>& footprint, const Frame& f, int id, DriftedFrames& drifted) {
  if (static_cast<int>(footprint.size()) < kSeenFootprintPixels) ++drifted.unseen;
  else if (Mostly(footprint, f, id)) ++drifted.on_object;
  else if (Mostly(footprint, f, FrameTruth::kOccluderLabel)) ++drifted.on_hand;
  else ++drifted.on_other;
}

}  // namespace

std::optional<Eigen::Vector3f> VisibleCentroid(const Frame& f, int id) { return VisibleOf(f, id).centroid; }

std::optional<LossOnset> FirstLoss(const std::vector<FollowedFrame>& frames) {
  auto over = [](const FollowedFrame& r) {
    return r.what != FollowedFrame::What::kScored || r.error_m > kKeptMedianDriftM;
  };
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const FollowedFrame& r = frames[i];
    const bool lost = r.what != FollowedFrame::What::kScored;
    if (!lost) {
      const std::size_t end = std::min(frames.size(), i + kOnsetFrames);
      if (!std::all_of(frames.begin() + i, frames.begin() + end, over)) continue;
    }
    LossOnset onset;
    onset.frame = r.frame;
    onset.how = r.what == FollowedFrame::What::kEnded        ? "ended"
                : r.what == FollowedFrame::What::kRelearntOff ? "relearnt_off"
                                                              : "drifted";
    onset.visible_fraction = r.visible_fraction;
    onset.no_depth_fraction = r.no_depth_fraction;
    onset.step_m = r.step_m;
    onset.estimate_fits_better = r.estimate_fits_better;
    for (std::size_t j = i >= kHeldLookbackFrames ? i - kHeldLookbackFrames : 0; j <= i; ++j)
      onset.held_before = onset.held_before || frames[j].held;
    return onset;
  }
  return std::nullopt;
}

Result<TrackingEvaluation> EvaluateTracking(const TrackingEvaluationOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  ANCHORING_ASSIGN_OR_RETURN(sim::Scenario scenario, sim::Scenario::Make(options.scenario, options.seed));
  perception::Perceiver perceiver(options.perceiver, options.classifier);
  sim::Renderer renderer;
  const std::vector<int> ids = scenario.objects_of_interest();
  std::map<int, Followed> followed;
  std::map<int, std::string> category;
  const Eigen::Isometry3f table_from_camera = sim::CameraPose(scenario.SceneAt(0).camera);
  const int frames = scenario.FrameCount(kFps);
  for (int k = 0; k < frames; ++k) {
    const Frame f = sim::RenderScenarioFrame(scenario, k, kFps, renderer);
    ANCHORING_RETURN_IF_ERROR(perceiver.Perceive(f).status());
    std::map<int, const ObjectTruth*> truth;
    for (const ObjectTruth& o : f.truth->objects) truth[o.object_id] = &o;
    const std::vector<perception::TrackState> tracks = perceiver.tracks();
    for (int id : ids) {
      if (!truth.count(id)) continue;
      category[id] = truth[id]->category;
      Followed& o = followed[id];
      const VisiblePixels seen = VisibleOf(f, id);
      const std::optional<Eigen::Vector3f>& visible = seen.centroid;
      FollowedFrame record;
      record.frame = k;
      record.visible_fraction = truth[id]->projected_pixels > 0
                                    ? static_cast<double>(truth[id]->visible_pixels) / truth[id]->projected_pixels
                                    : 0.0;
      record.no_depth_fraction = seen.no_depth_fraction;
      if (o.last_position) record.step_m = (truth[id]->position_camera - *o.last_position).norm();
      o.last_position = truth[id]->position_camera;
      // The point a track follows: its own position when it learnt its model,
      // fixed to the object and turned with it since.
      auto take_reference = [&](const perception::TrackState& s) {
        o.offset = table_from_camera.linear() * (s.position - truth[id]->position_camera);
        o.turned_from = truth[id]->orientation_table;
        o.track_orientation = s.orientation;
        o.generation = s.model_generation;
      };
      if (!o.track) {
        for (const perception::TrackState& s : tracks)
          if (visible && (s.position - *visible).norm() < options.association_radius_m) {
            o.track = s.id;
            take_reference(s);
            break;
          }
        continue;
      }
      const auto it = std::find_if(tracks.begin(), tracks.end(),
                                   [&](const perception::TrackState& s) { return s.id == *o.track; });
      if (it == tracks.end()) {
        ++o.lost;
        record.what = FollowedFrame::What::kEnded;
        o.history.push_back(record);
        continue;
      }
      if (it->model_generation != o.generation) {
        // It re-learnt its model: from the object, or it has left it.
        if (!LearntOn(perceiver.Footprint(it->id, f), f, id)) {
          ++o.relearnt_off;
          ++o.lost;
          record.what = FollowedFrame::What::kRelearntOff;
          o.history.push_back(record);
          continue;
        }
        take_reference(*it);
      }
      const Eigen::Quaternionf turned = truth[id]->orientation_table * o.turned_from.conjugate();  // table frame
      const Eigen::Vector3f true_position =
          truth[id]->position_camera + table_from_camera.linear().transpose() * (turned * o.offset);
      o.errors.push_back((it->position - true_position).norm());
      record.error_m = o.errors.back();
      record.held = it->held;
      if (o.errors.back() > kKeptMedianDriftM) {
        CountDrift(perceiver.Footprint(it->id, f), f, id, o.drifted);
        const Eigen::Quaternionf camera_from_table(table_from_camera.linear().transpose());
        const Eigen::Quaternionf true_orientation = camera_from_table * turned * camera_from_table.conjugate() *
                                                    o.track_orientation;
        const std::optional<float> at_estimate = perceiver.CostAt(it->id, f, it->position, it->orientation);
        const std::optional<float> at_truth = perceiver.CostAt(it->id, f, true_position, true_orientation);
        record.estimate_fits_better = at_estimate && at_truth && *at_estimate < *at_truth;
        o.drifted.estimate_fits_better += record.estimate_fits_better;
      }
      o.history.push_back(record);
    }
  }
  TrackingEvaluation out;
  out.scenario = options.scenario;
  out.seed = options.seed;
  for (int id : ids) {
    const Followed& o = followed[id];
    TrackedObject t;
    t.object_id = id;
    t.category = category[id];
    t.frames = frames;
    t.tracked = o.track.has_value();
    t.scored_frames = static_cast<int>(o.errors.size());
    t.lost_frames = o.lost;
    t.relearnt_off_frames = o.relearnt_off;
    t.median_error_m = Median(o.errors);
    t.drifted = o.drifted;
    t.max_error_m = o.errors.empty() ? 0 : *std::max_element(o.errors.begin(), o.errors.end());
    t.onset = FirstLoss(o.history);
    out.objects.push_back(std::move(t));
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace anchoring::pipeline
