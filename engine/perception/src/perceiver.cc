#include "anchoring/perception/perceiver.h"

#include <chrono>
#include <algorithm>
#include <cmath>
#include <limits>

#include "anchoring/perception/description.h"
#include "anchoring/perception/detections.h"

namespace anchoring::perception {

namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

// The most likely category; "" when there is none (no classifier).
std::string TopCategory(const std::vector<CategoryScore>& categories) {
  return categories.empty() ? std::string() : categories.front().category;
}

// Whether an object whose top category is `top` may be seen again by a track
// of that category: not the occluder, and of a category, unless there is no
// classifier and so no object has one.
bool MayBeSeenAgain(const std::string& top, bool classified, const std::string& occluder) {
  return (!top.empty() || !classified) && top != occluder;
}

// Marks `value` on the pixels of `mask` (w x h) within r of any of `pixels`
// that are still unmarked (0).
void MarkDiscs(std::vector<std::uint8_t>& mask, int w, int h, const std::vector<int>& pixels, int r,
               std::uint8_t value) {
  for (int pixel : pixels) {
    const int u0 = pixel % w, v0 = pixel / w;
    for (int v = std::max(0, v0 - r); v <= std::min(h - 1, v0 + r); ++v)
      for (int u = std::max(0, u0 - r); u <= std::min(w - 1, u0 + r); ++u) {
        std::uint8_t& m = mask[static_cast<std::size_t>(v) * w + u];
        if (m == 0 && (u - u0) * (u - u0) + (v - v0) * (v - v0) <= r * r) m = value;
      }
  }
}

// The pixels of `cluster` that another track's footprint covers (each
// footprint pixel dilated by its track's radius, as SplitUnexplained does)
// and track t's own does not.
int ExplainedByOthers(const Segmentation& seg, const std::vector<int>& cluster, std::size_t t,
                      const std::vector<std::vector<int>>& footprints, const std::vector<int>& radii) {
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(seg.width) * seg.height, 0);  // 1: t's, 2: another's
  MarkDiscs(mask, seg.width, seg.height, footprints[t], radii[t], 1);
  for (std::size_t u = 0; u < footprints.size(); ++u)
    if (u != t) MarkDiscs(mask, seg.width, seg.height, footprints[u], radii[u], 2);
  return static_cast<int>(std::count_if(cluster.begin(), cluster.end(), [&](int p) { return mask[p] == 2; }));
}

// Sorts the clusters largest first (pixels ascending) and rewrites the labels.
void Relabel(Segmentation& seg) {
  for (std::vector<int>& c : seg.clusters) std::sort(c.begin(), c.end());
  std::stable_sort(seg.clusters.begin(), seg.clusters.end(),
                   [](const std::vector<int>& a, const std::vector<int>& b) { return a.size() > b.size(); });
  std::fill(seg.labels.begin(), seg.labels.end(), 0);
  for (std::size_t k = 0; k < seg.clusters.size(); ++k)
    for (int pixel : seg.clusters[k]) seg.labels[pixel] = static_cast<std::uint16_t>(k + 1);
}

// Joins the clusters that one track alone explains into one cluster: the
// segmentation split one object (a bowl's inside from its outside, an object
// cut in two by the arm in front of it), and the track says they are one.
// Keeps Segmentation's order (largest first) and its labels.
void MergeExclusiveClaims(Segmentation& seg, const std::vector<std::vector<std::size_t>>& claims) {
  const std::size_t n = seg.clusters.size();
  std::vector<int> claimants(n, 0);
  for (const auto& c : claims)
    for (std::size_t i : c) ++claimants[i];
  std::vector<int> group(n, -1);  // cluster -> the cluster it joins
  bool any = false;
  for (const auto& c : claims) {
    int first = -1;
    for (std::size_t i : c) {
      if (claimants[i] != 1) continue;
      if (first < 0) first = static_cast<int>(i);
      else {
        group[i] = first;
        any = true;
      }
    }
  }
  if (!any) return;
  std::vector<std::vector<int>> merged;
  std::vector<int> target(n, -1);
  for (std::size_t i = 0; i < n; ++i)
    if (group[i] < 0) {
      target[i] = static_cast<int>(merged.size());
      merged.push_back(std::move(seg.clusters[i]));
    }
  for (std::size_t i = 0; i < n; ++i)
    if (group[i] >= 0) {
      std::vector<int>& into = merged[target[group[i]]];
      into.insert(into.end(), seg.clusters[i].begin(), seg.clusters[i].end());
    }
  seg.clusters = std::move(merged);
  Relabel(seg);
}

// For each track, the clusters it explains: those that hold at least
// min_points, and min_fraction, of its footprint's pixels.
std::vector<std::vector<std::size_t>> Claims(const Segmentation& seg, const std::vector<std::vector<int>>& footprints,
                                             int min_points, float min_fraction) {
  std::vector<std::vector<std::size_t>> claims(footprints.size());
  std::vector<int> hits(seg.clusters.size());
  for (std::size_t t = 0; t < footprints.size(); ++t) {
    std::fill(hits.begin(), hits.end(), 0);
    for (int pixel : footprints[t])
      if (const std::uint16_t label = seg.labels[pixel]; label != 0) ++hits[label - 1];
    const float needed = std::max<float>(min_points, min_fraction * static_cast<float>(footprints[t].size()));
    for (std::size_t c = 0; c < hits.size(); ++c)
      if (hits[c] > 0 && static_cast<float>(hits[c]) >= needed) claims[t].push_back(c);
  }
  return claims;
}

// Splits off, from each claimed cluster, the connected parts that no track
// explains: pixels farther than its radius (in the image) from every
// footprint pixel of the tracks. A part of at least min_pixels is an object
// that appeared in contact with a tracked one (put down against it, or
// uncovered by it): it becomes a cluster of its own, which seeds a track.
//
// Returns, per cluster after the split, whether it is a part split off a
// cluster that the hand and arm (`deformable`) claims: it bends and reaches
// in from the image border, so such a part may be more of it (the caller
// classifies it) or an object it holds.
std::vector<bool> SplitUnexplained(Segmentation& seg, const std::vector<std::vector<int>>& footprints,
                                   const std::vector<int>& radii, const std::vector<bool>& deformable,
                                   const std::vector<std::vector<std::size_t>>& claims, int min_pixels) {
  const int w = seg.width, h = seg.height;
  std::vector<bool> claimed(seg.clusters.size(), false), by_deformable(seg.clusters.size(), false);
  for (std::size_t t = 0; t < claims.size(); ++t)
    for (std::size_t i : claims[t]) {
      claimed[i] = true;
      if (deformable[t]) by_deformable[i] = true;
    }
  std::vector<bool> off_deformable(seg.clusters.size(), false);
  if (std::none_of(claimed.begin(), claimed.end(), [](bool b) { return b; })) return off_deformable;
  std::vector<std::uint8_t> mask(static_cast<std::size_t>(w) * h, 0);  // 1 explained, 2 unexplained part, 3 visited
  for (std::size_t t = 0; t < footprints.size(); ++t) MarkDiscs(mask, w, h, footprints[t], radii[t], 1);
  bool any = false;
  std::vector<int> stack, part;
  const std::size_t n = seg.clusters.size();
  for (std::size_t c = 0; c < n; ++c) {
    if (!claimed[c]) continue;
    int unexplained = 0;
    for (int pixel : seg.clusters[c])
      if (mask[pixel] == 0) {
        mask[pixel] = 2;
        ++unexplained;
      }
    if (unexplained < min_pixels) {
      for (int pixel : seg.clusters[c])
        if (mask[pixel] == 2) mask[pixel] = 0;
      continue;
    }
    std::vector<int> split_off;
    for (int seed : seg.clusters[c]) {
      if (mask[seed] != 2) continue;
      part.clear();
      stack.assign(1, seed);
      mask[seed] = 3;
      while (!stack.empty()) {
        const int p = stack.back();
        stack.pop_back();
        part.push_back(p);
        const int u = p % w, v = p / w;
        const int neighbours[4] = {u > 0 ? p - 1 : -1, u + 1 < w ? p + 1 : -1, v > 0 ? p - w : -1, v + 1 < h ? p + w : -1};
        for (int q : neighbours)
          if (q >= 0 && mask[q] == 2) {
            mask[q] = 3;
            stack.push_back(q);
          }
      }
      if (static_cast<int>(part.size()) >= min_pixels) {
        std::sort(part.begin(), part.end());
        split_off.insert(split_off.end(), part.begin(), part.end());
        seg.clusters.push_back(part);
        off_deformable.push_back(by_deformable[c]);
        any = true;
      }
    }
    for (int pixel : seg.clusters[c]) mask[pixel] = 0;
    if (!split_off.empty()) {
      std::sort(split_off.begin(), split_off.end());
      std::vector<int> rest;
      std::set_difference(seg.clusters[c].begin(), seg.clusters[c].end(), split_off.begin(), split_off.end(),
                          std::back_inserter(rest));
      seg.clusters[c] = std::move(rest);
    }
  }
  if (!any) return off_deformable;
  // Drop emptied clusters, then sort largest first, carrying the flags along.
  std::vector<std::size_t> order;
  for (std::size_t i = 0; i < seg.clusters.size(); ++i)
    if (!seg.clusters[i].empty()) order.push_back(i);
  std::stable_sort(order.begin(), order.end(),
                   [&](std::size_t a, std::size_t b) { return seg.clusters[a].size() > seg.clusters[b].size(); });
  std::vector<std::vector<int>> clusters;
  std::vector<bool> flags;
  for (std::size_t i : order) {
    clusters.push_back(std::move(seg.clusters[i]));
    flags.push_back(off_deformable[i]);
  }
  seg.clusters = std::move(clusters);
  Relabel(seg);
  return flags;
}

// The smallest 3D distance between two clusters' points, on a subsample of
// each (every stride-th pixel): an upper bound within a few millimetres.
float ClusterGap(const Frame& frame, const std::vector<int>& a, const std::vector<int>& b) {
  const std::size_t stride_a = std::max<std::size_t>(1, a.size() / 200), stride_b = std::max<std::size_t>(1, b.size() / 200);
  float best = std::numeric_limits<float>::infinity();
  for (std::size_t i = 0; i < a.size(); i += stride_a) {
    const Eigen::Vector3f& p = frame.points[a[i]];
    for (std::size_t j = 0; j < b.size(); j += stride_b) best = std::min(best, (frame.points[b[j]] - p).squaredNorm());
  }
  return std::sqrt(best);
}

// Whether at least half of a footprint's pixels are points where the
// segmenter takes objects (InObjectBand: above the table, not its top),
// whether or not it made a cluster of them.
bool MostlyAboveTable(const Frame& frame, const std::vector<int>& footprint, const std::optional<Plane>& table,
                      const SegmenterOptions& segmenter) {
  if (!table || footprint.empty()) return false;
  std::size_t above = 0;
  for (int pixel : footprint) above += InObjectBand(segmenter, table->coefficients, frame.points[pixel]);
  return 2 * above >= footprint.size();
}

}  // namespace

// What a track remembers of its object between frames.
struct Perceiver::TrackMemory {
  Percept last;                        // the last description of its own cluster
  std::vector<CategoryScore> categories;
  std::uint64_t frames_since_classified = 0;
  std::uint64_t frames_since_refresh = 0;
  std::size_t model_pixels = 0;        // the size of the cluster its model was last learned from
  int frames_unclaimed = 0;            // in a row: visible and supported, but in no cluster
};

Perceiver::Perceiver(PerceiverOptions options, std::shared_ptr<const Classifier> classifier)
    : options_(options), classifier_(std::move(classifier)), segmenter_(options.segmenter), pool_(options.tracker) {}

Perceiver::~Perceiver() = default;

Result<PerceptSet> Perceiver::Perceive(const Frame& frame) {
  if (frame.new_scene) ForgetTracks();
  if (!frame.organized()) return PerceptsFromDetections(frame);
  const auto t0 = Clock::now();
  ANCHORING_ASSIGN_OR_RETURN(Segmentation seg, segmenter_.Segment(frame));
  times_ = PerceptionTimes{};

  PerceptSet out;
  out.frame_sequence = frame.sequence;
  out.stamp = frame.stamp;
  out.new_scene = frame.new_scene;
  if (seg.table) out.table_plane = seg.table->coefficients;
  auto emit = [&](Percept p) {
    p.index = PerceptIndex(static_cast<std::uint32_t>(out.percepts.size()));
    out.percepts.push_back(std::move(p));
  };
  std::vector<Percept> described;
  std::vector<ClusterAppearance> appearances;
  auto describe = [&] {
    const auto t_describe = Clock::now();
    described = Describe(frame, seg);
    appearances = DescribeAppearances(frame, seg, described);
    seg.times.describe_ms = Ms(t_describe, Clock::now());
    times_.segmentation = seg.times;
  };
  double classify_ms = 0;
  auto classify_percept = [&](const Percept& percept, const ClusterAppearance& a) -> std::vector<CategoryScore> {
    if (!classifier_) return {};
    const auto tc = Clock::now();
    ClassifierInput input{CropView{a.width, a.height, a.crop.data()}, &percept, &a.histogram};
    Result<std::vector<CategoryScore>> scores = classifier_->Classify(input);
    classify_ms += Ms(tc, Clock::now());
    return scores.ok() ? std::move(scores).value() : std::vector<CategoryScore>{};
  };
  auto classify = [&](std::size_t cluster) { return classify_percept(described[cluster], appearances[cluster]); };

  if (!options_.track) {
    describe();
    for (std::size_t i = 0; i < described.size(); ++i) {
      described[i].categories = classify(i);
      emit(described[i]);
    }
    times_.classify_ms = classify_ms;
    times_.total_ms = Ms(t0, Clock::now());
    return out;
  }

  // Track, then find which clusters each track explains.
  const auto tt = Clock::now();
  pool_.Update(frame, seg.table ? seg.table->coefficients : Eigen::Vector4f::Zero());
  for (TrackId lost : pool_.DropLost()) Retire(lost);
  ForgetDormant(frame.sequence);
  const std::vector<TrackState> tracks = pool_.tracks();
  std::vector<std::vector<int>> footprints(tracks.size());
  std::vector<int> radii(tracks.size());
  std::vector<bool> deformable(tracks.size());
  // A footprint pixel's radius: about the spacing of the model's points on
  // the image (the model holds model_points of the model_pixels pixels it
  // was learned from).
  const auto radius = [&](std::size_t t) {
    const double spacing = std::sqrt(static_cast<double>(memory_[tracks[t].id.value()].model_pixels) /
                                     std::max(1, options_.tracker.model_points));
    return std::clamp(static_cast<int>(std::ceil(1.5 * spacing)), 4, 16);
  };
  for (std::size_t t = 0; t < tracks.size(); ++t) {
    footprints[t] = pool_.Footprint(tracks[t].id, frame);
    const std::vector<CategoryScore>& categories = memory_[tracks[t].id.value()].categories;
    deformable[t] = !categories.empty() && categories.front().category == options_.occluder_category;
    pool_.SetCarriable(tracks[t].id, !deformable[t]);  // a fist does not carry the hand
    radii[t] = radius(t);
  }
  auto claims = [&] { return Claims(seg, footprints, options_.min_claim_points, options_.min_claim_fraction); };
  MergeExclusiveClaims(seg, claims());
  std::vector<bool> off_hand =
      SplitUnexplained(seg, footprints, radii, deformable, claims(), options_.min_unexplained_pixels);
  off_hand.resize(seg.clusters.size(), false);
  std::vector<std::vector<std::size_t>> claimed = claims();
  times_.track_ms = Ms(tt, Clock::now());
  describe();

  // Parts of one object: a glass bottle cut in two by the depth it loses, a
  // plate cut in two by the cup on it. Two clusters of the same category,
  // within part_gap_m of each other, whose union the classifier calls that
  // category at least as confidently as either part, are one object. A track
  // on each means one of them is a duplicate: the younger is absorbed (its id
  // ends; the older re-learns its model from the whole).
  std::vector<bool> absorbed(tracks.size(), false);
  if (classifier_ && options_.join_parts) {
    std::vector<std::vector<CategoryScore>> part_categories(seg.clusters.size());
    std::vector<int> owner(seg.clusters.size(), -1);  // the one track claiming it; -2: several
    for (std::size_t t = 0; t < tracks.size(); ++t)
      for (std::size_t c : claimed[t]) owner[c] = owner[c] == -1 ? static_cast<int>(t) : -2;
    for (std::size_t c = 0; c < seg.clusters.size(); ++c) {
      if (owner[c] == -2) continue;
      part_categories[c] = owner[c] >= 0 ? memory_[tracks[owner[c]].id.value()].categories : classify(c);
    }
    bool joined = false;
    for (std::size_t i = 0; i < seg.clusters.size(); ++i) {
      if (part_categories[i].empty() || part_categories[i].front().category == options_.occluder_category) continue;
      for (std::size_t j = i + 1; j < seg.clusters.size(); ++j) {
        if (part_categories[j].empty() || part_categories[j].front().category != part_categories[i].front().category)
          continue;
        // Not a part split off the hand's cluster with a tracked one: that
        // part is as likely more of the arm, read as the tracked object
        // (issue 4, 2026-12-25: stir seed 3's spoon, under the filters' draw
        // 2, re-learnt from its cluster joined with such a part as the hand
        // arrived, 1,549 of the whole's 2,111 pixels the hand's, and left the
        // spoon for the remaining 338 frames).
        if ((off_hand[i] && owner[j] >= 0) || (off_hand[j] && owner[i] >= 0)) continue;
        if (owner[i] >= 0 && owner[i] == owner[j]) continue;
        if (ClusterGap(frame, seg.clusters[i], seg.clusters[j]) > options_.part_gap_m) continue;
        std::vector<int> whole;
        std::merge(seg.clusters[i].begin(), seg.clusters[i].end(), seg.clusters[j].begin(), seg.clusters[j].end(),
                   std::back_inserter(whole));
        Segmentation one;
        one.width = seg.width;
        one.height = seg.height;
        one.table = seg.table;
        one.clusters = {whole};
        const std::vector<Percept> whole_percept = Describe(frame, one);
        const ClusterAppearance a = DescribeAppearance(frame, whole, whole_percept[0].image_box);
        std::vector<CategoryScore> whole_categories = classify_percept(whole_percept[0], a);
        const float part_best =
            std::max(part_categories[i].front().probability, part_categories[j].front().probability);
        if (whole_categories.empty() || whole_categories.front().category != part_categories[i].front().category ||
            whole_categories.front().probability < part_best)
          continue;
        // Join j into i; the older track (lower id) keeps the object.
        int keep = owner[i], gone = owner[j];
        if (keep >= 0 && gone >= 0 && tracks[gone].id.value() < tracks[keep].id.value()) std::swap(keep, gone);
        if (keep < 0) keep = gone, gone = -1;
        if (gone >= 0) absorbed[gone] = true;
        seg.clusters[i] = std::move(whole);
        seg.clusters[j].clear();
        off_hand[i] = off_hand[i] || off_hand[j];  // the whole holds a part of the hand's cluster
        part_categories[i] = std::move(whole_categories);
        part_categories[j].clear();
        owner[i] = keep;
        if (keep >= 0) {
          pool_.Refresh(tracks[keep].id, frame, seg.clusters[i]);
          TrackMemory& m = memory_[tracks[keep].id.value()];
          m.categories = part_categories[i];
          m.model_pixels = seg.clusters[i].size();
          m.frames_since_refresh = m.frames_since_classified = 0;
        }
        joined = true;
      }
    }
    if (joined) {
      std::vector<std::vector<int>> kept;
      std::vector<bool> kept_off_hand;
      for (std::size_t c = 0; c < seg.clusters.size(); ++c)
        if (!seg.clusters[c].empty()) {
          kept.push_back(std::move(seg.clusters[c]));
          kept_off_hand.push_back(off_hand[c]);
        }
      // Largest first again, the flags carried along.
      std::vector<std::size_t> order(kept.size());
      for (std::size_t c = 0; c < order.size(); ++c) order[c] = c;
      std::stable_sort(order.begin(), order.end(),
                       [&](std::size_t a, std::size_t b) { return kept[a].size() > kept[b].size(); });
      seg.clusters.clear();
      off_hand.clear();
      for (std::size_t c : order) {
        seg.clusters.push_back(std::move(kept[c]));
        off_hand.push_back(kept_off_hand[c]);
      }
      Relabel(seg);
      for (std::size_t t = 0; t < tracks.size(); ++t)
        if (!absorbed[t]) {
          footprints[t] = pool_.Footprint(tracks[t].id, frame);
          radii[t] = radius(t);
        } else {
          footprints[t].clear();
        }
      claimed = claims();
      describe();
    }
  }

  const std::size_t clusters = seg.clusters.size();
  std::vector<std::vector<std::size_t>> claimants(clusters);  // cluster -> tracks claiming it
  for (std::size_t t = 0; t < tracks.size(); ++t)
    for (std::size_t c : claimed[t]) claimants[c].push_back(t);

  // Each track's own cluster: one that it alone explains (after merging, at
  // most one); and whether it shares one with other tracks.
  std::vector<int> own(tracks.size(), -1);
  std::vector<bool> shares(tracks.size(), false), redetected(tracks.size(), false);
  for (std::size_t t = 0; t < tracks.size(); ++t)
    for (std::size_t c : claimed[t]) {
      if (claimants[c].size() == 1) own[t] = static_cast<int>(c);
      else shares[t] = true;
    }

  // A track (new, or revived) that starts from cluster i: fresh memory, and
  // the cluster's percept.
  auto start_track = [&](TrackId id, std::size_t i, std::vector<CategoryScore> categories) {
    TrackMemory& m = memory_[id.value()];
    m = TrackMemory{};
    m.categories = std::move(categories);
    m.last = described[i];
    m.model_pixels = seg.clusters[i].size();
    Percept p = described[i];
    p.categories = m.categories;
    p.track = id;
    emit(std::move(p));
  };

  // A cluster that no track explains: an object seen again by a track that
  // lost it, or a new object.
  for (std::size_t i = 0; i < clusters; ++i) {
    if (!claimants[i].empty()) continue;
    std::vector<CategoryScore> categories = classify(i);
    const std::string top = TopCategory(categories);
    // More of the hand and arm than its model covers: not a new object.
    if (off_hand[i] && top == options_.occluder_category) continue;
    // Seen again: the nearest track of the same category that has no cluster
    // of its own (its model no longer fits: the hand turned the object, or
    // its filter slid onto the hand) re-learns its model here and keeps its id.
    // Without a classifier no object has a category, and the nearest is taken.
    const bool known = MayBeSeenAgain(top, classifier_ != nullptr, options_.occluder_category);
    int again = -1;
    float nearest = options_.redetect_radius_m;
    for (std::size_t t = 0; t < tracks.size() && known; ++t) {
      const TrackMemory& m = memory_[tracks[t].id.value()];
      if (own[t] >= 0 || redetected[t] || absorbed[t] || TopCategory(m.categories) != top) continue;
      // Not while a fist carries it: the part is as likely the fist (issue
      // 4, session 30: slice seed 1's carried knife re-learnt from the
      // hand's cluster in frame 86).
      if (tracks[t].carried) continue;
      // Not from a part of the hand's cluster while the track is on its
      // object in contact: it shares a cluster, shows contact_visible of its
      // model and matches contact_support of that. Such a part is as likely
      // more of the arm, which the classifier can read as the spoon (issue 4,
      // 2026-12-24: stir seed 3's spoon track re-learnt from arm parts and
      // left the spoon for 193 frames).
      if (off_hand[i] && !claimed[t].empty() && tracks[t].visible >= options_.contact_visible &&
          tracks[t].support >= options_.contact_support)
        continue;
      const float d = (tracks[t].position - described[i].position).norm();
      if (d < nearest) {
        nearest = d;
        again = static_cast<int>(t);
      }
    }
    if (again < 0 && known) {
      // Or a track lost a short while ago: it comes back under its id.
      std::uint32_t back = 0;
      float nearest_dormant = options_.redetect_radius_m;
      for (const auto& [value, d] : dormant_) {
        const float dist = (d.position - described[i].position).norm();
        if (d.category == top && dist < nearest_dormant) {
          nearest_dormant = dist;
          back = value;
        }
      }
      if (back != 0) {
        const TrackId id(back);
        pool_.Revive(id, frame, seg.clusters[i]);
        dormant_.erase(back);
        start_track(id, i, std::move(categories));
        continue;
      }
    }
    if (again >= 0) {
      pool_.Refresh(tracks[again].id, frame, seg.clusters[i]);
      TrackMemory& m = memory_[tracks[again].id.value()];
      m.categories = std::move(categories);
      m.model_pixels = seg.clusters[i].size();
      m.frames_since_refresh = m.frames_since_classified = 0;
      own[again] = static_cast<int>(i);
      shares[again] = false;
      redetected[again] = true;
      continue;
    }
    // A part of the hand's cluster that no known object takes: more of the
    // arm, or an object it holds that is seeded once it leaves the hand.
    if (off_hand[i] && !options_.hand_parts_seed) continue;
    start_track(pool_.Seed(frame, seg.clusters[i]), i, std::move(categories));
  }
  for (std::size_t t = 0; t < tracks.size(); ++t) {
    const TrackState& s = tracks[t];
    if (absorbed[t]) {  // a duplicate on part of another track's object: gone for good, not dormant
      pool_.Drop(s.id);
      memory_.erase(s.id.value());
      continue;
    }
    TrackMemory& m = memory_[s.id.value()];
    if (redetected[t]) {
      m.last = described[own[t]];
      Percept p = described[own[t]];
      p.categories = m.categories;
      p.track = s.id;
      emit(std::move(p));
      continue;
    }
    if (own[t] >= 0) {
      // The cluster describes the object; its position stays the filter's.
      const std::size_t n = seg.clusters[own[t]].size();
      const bool whole = !shares[t] && n >= options_.refresh_size_ratio_min * m.model_pixels &&
                         n <= options_.refresh_size_ratio_max * m.model_pixels;
      // Re-learnt only from the object alone: not from a cluster that holds
      // a part of another track's object too, which that track does not
      // claim (issue 4, 2026-12-25: under the filters' draws 2 and 3, stir
      // seed 1's spoon re-learnt from a cluster that was 57% and 58% the
      // fist, 34% of it on the hand's footprint, and drifted 13-14 mm off
      // the spoon). Measured only when a re-learning is due, on the
      // footprints as they were before this frame's re-learnings (a track
      // seen again above keeps its old one here, which errs towards
      // refusing); a refused re-learning is tried again the next frame.
      const auto alone = [&] {
        return ExplainedByOthers(seg, seg.clusters[own[t]], t, footprints, radii) <=
               options_.refresh_foreign_max * static_cast<float>(n);
      };
      // Re-classified, a track does not cross between the hand and an
      // object: the hand's cluster classified as an object is the hand
      // holding it, and an object's classified as the hand is the object in
      // the hand (issue 4, 2026-12-22: the hand's anchor renamed
      // wooden_spoon, or the spoon's renamed hand, failed the live "which
      // anchor is being stirred?").
      if (++m.frames_since_classified >= static_cast<std::uint64_t>(options_.reclassify_every_frames) && whole) {
        std::vector<CategoryScore> categories = classify(own[t]);
        const std::string& hand = options_.occluder_category;
        if (m.categories.empty() || (TopCategory(m.categories) == hand) == (TopCategory(categories) == hand))
          m.categories = std::move(categories);
        m.frames_since_classified = 0;
      }
      // A held track is not re-learnt: it lies still where its model fits,
      // and its cluster is as likely a part of it (a bowl that the hand and
      // spoon cut in two) as the whole. Nor a carried one: its cluster is
      // as likely the fist with it.
      if (++m.frames_since_refresh >= static_cast<std::uint64_t>(options_.refresh_every_frames) && whole &&
          !s.held && !s.carried && alone()) {
        pool_.Refresh(s.id, frame, seg.clusters[own[t]]);
        m.model_pixels = n;
        m.frames_since_refresh = 0;
      }
      m.last = described[own[t]];
      Percept p = described[own[t]];
      p.position = s.position;
      p.categories = m.categories;
      p.track = s.id;
      emit(std::move(p));
      continue;
    }
    // In contact with another object (a cluster that several tracks explain),
    // or visible and supported but in no cluster: the filter describes it,
    // with its last box moved along.
    const bool alone_unseen = claimed[t].empty() && s.visible >= options_.tracker.min_visible_fraction &&
                              s.support >= options_.tracker.min_support;
    // A visible track that explains no cluster for a while has slid off its
    // object onto what the segmentation calls background (a thin knife's
    // model fits the bare table once the knife is lifted): drop it. Not while
    // its footprint lies above the table: there it is on a piece of its
    // object too small to be a cluster (the handle of a spoon in a bowl,
    // between the rim and the hand). Issue 4, 2026-12-24: stir seeds 10, 29
    // and 40 dropped the spoon so, its median error until then under 3 mm.
    const bool off_objects = alone_unseen && !MostlyAboveTable(frame, footprints[t], seg.table, options_.segmenter);
    m.frames_unclaimed = off_objects ? m.frames_unclaimed + 1 : 0;
    if (m.frames_unclaimed > options_.max_unclaimed_frames) {
      pool_.Drop(s.id);
      Retire(s.id);
      continue;
    }
    if (!shares[t] && !alone_unseen) continue;
    Percept p = m.last;
    const Eigen::Vector3f shift = s.position - p.position;
    p.position = s.position;
    p.box.center += shift;
    p.categories = m.categories;
    p.track = s.id;
    emit(std::move(p));
  }
  for (const TrackState& s : pool_.tracks()) out.live_tracks.push_back(s.id);
  times_.classify_ms = classify_ms;
  times_.total_ms = Ms(t0, Clock::now());
  return out;
}

void Perceiver::Retire(TrackId id) {
  const auto it = memory_.find(id.value());
  if (it == memory_.end()) return;
  const TrackMemory& m = it->second;
  const std::string top = TopCategory(m.categories);
  if (MayBeSeenAgain(top, classifier_ != nullptr, options_.occluder_category))
    dormant_[id.value()] = Dormant{m.last.position, top, sequence_};
  memory_.erase(it);
}

void Perceiver::ForgetTracks() {
  for (const TrackState& s : pool_.tracks()) pool_.Drop(s.id);
  memory_.clear();
  dormant_.clear();
}

void Perceiver::ForgetDormant(std::uint64_t sequence) {
  sequence_ = sequence;
  std::erase_if(dormant_, [&](const auto& entry) {
    return sequence - entry.second.since_sequence > static_cast<std::uint64_t>(options_.dormant_frames);
  });
}

}  // namespace anchoring::perception
