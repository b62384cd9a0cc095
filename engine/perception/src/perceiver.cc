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

// The cluster (index) that a 3D point projects into, or -1.
int ClusterAt(const Frame& frame, const Segmentation& seg, const Eigen::Vector3f& p) {
  if (!(p.z() > 0.05f)) return -1;
  const int u = static_cast<int>(std::lround(frame.intrinsics.fx * p.x() / p.z() + frame.intrinsics.cx));
  const int v = static_cast<int>(std::lround(frame.intrinsics.fy * p.y() / p.z() + frame.intrinsics.cy));
  if (u < 0 || v < 0 || u >= frame.width || v >= frame.height) return -1;
  const std::uint16_t label = seg.labels[static_cast<std::size_t>(v) * frame.width + u];
  return label == 0 ? -1 : label - 1;
}

// The centroid of a cluster's finite points.
Eigen::Vector3f ClusterCentroid(const Frame& frame, const std::vector<int>& cluster) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  int n = 0;
  for (int i : cluster)
    if (std::isfinite(frame.points[i].z())) {
      sum += frame.points[i].cast<double>();
      ++n;
    }
  if (n == 0) return Eigen::Vector3f::Constant(std::numeric_limits<float>::quiet_NaN());
  return (sum / n).cast<float>();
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
  for (std::vector<int>& c : merged) std::sort(c.begin(), c.end());
  std::stable_sort(merged.begin(), merged.end(),
                   [](const std::vector<int>& a, const std::vector<int>& b) { return a.size() > b.size(); });
  std::fill(seg.labels.begin(), seg.labels.end(), 0);
  for (std::size_t k = 0; k < merged.size(); ++k)
    for (int pixel : merged[k]) seg.labels[pixel] = static_cast<std::uint16_t>(k + 1);
  seg.clusters = std::move(merged);
}

}  // namespace

// What a track remembers of its object between frames.
struct Perceiver::TrackMemory {
  Percept last;                        // the last description of its own cluster
  std::vector<CategoryScore> categories;
  std::uint64_t frames_since_classified = 0;
  std::uint64_t frames_since_refresh = 0;
  std::size_t model_pixels = 0;        // the size of the cluster its model was last learned from
};

Perceiver::Perceiver(PerceiverOptions options, std::shared_ptr<const Classifier> classifier)
    : options_(options), classifier_(std::move(classifier)), segmenter_(options.segmenter), pool_(options.tracker) {}

Perceiver::~Perceiver() = default;

Result<PerceptSet> Perceiver::Perceive(const Frame& frame) {
  if (!frame.organized()) return PerceptsFromDetections(frame);
  const auto t0 = Clock::now();
  ANCHORING_ASSIGN_OR_RETURN(Segmentation seg, segmenter_.Segment(frame));
  times_ = PerceptionTimes{};

  PerceptSet out;
  out.frame_sequence = frame.sequence;
  out.stamp = frame.stamp;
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
  auto classify = [&](std::size_t cluster) -> std::vector<CategoryScore> {
    if (!classifier_) return {};
    const auto tc = Clock::now();
    const ClusterAppearance& a = appearances[cluster];
    ClassifierInput input{CropView{a.width, a.height, a.crop.data()}, &described[cluster], &a.histogram};
    Result<std::vector<CategoryScore>> scores = classifier_->Classify(input);
    classify_ms += Ms(tc, Clock::now());
    return scores.ok() ? std::move(scores).value() : std::vector<CategoryScore>{};
  };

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
  pool_.Update(frame);
  for (TrackId lost : pool_.DropLost()) memory_.erase(lost.value());
  const std::vector<TrackState> tracks = pool_.tracks();
  const std::vector<std::vector<std::size_t>> claims = Claims(frame, seg, tracks);
  MergeExclusiveClaims(seg, claims);  // relabels seg; claims follow below
  // Recompute the claims on the merged clusters (cheap: footprints are ~150 pixels).
  const std::vector<std::vector<std::size_t>> claimed = Claims(frame, seg, tracks);
  times_.track_ms = Ms(tt, Clock::now());
  describe();

  const std::size_t clusters = seg.clusters.size();
  std::vector<std::vector<std::size_t>> claimants(clusters);  // cluster -> tracks claiming it
  for (std::size_t t = 0; t < tracks.size(); ++t)
    for (std::size_t c : claimed[t]) claimants[c].push_back(t);

  // New objects: a cluster that no track explains seeds one.
  for (std::size_t i = 0; i < clusters; ++i) {
    if (!claimants[i].empty()) continue;
    const TrackId id = pool_.Seed(frame, seg.clusters[i]);
    TrackMemory& m = memory_[id.value()];
    m.categories = classify(i);
    m.last = described[i];
    m.model_pixels = seg.clusters[i].size();
    Percept p = described[i];
    p.categories = m.categories;
    p.track = id;
    emit(std::move(p));
  }
  for (std::size_t t = 0; t < tracks.size(); ++t) {
    const TrackState& s = tracks[t];
    TrackMemory& m = memory_[s.id.value()];
    // Its own cluster: one that it alone explains (after merging, at most one).
    int own = -1;
    bool shares = false;
    for (std::size_t c : claimed[t]) {
      if (claimants[c].size() == 1) own = static_cast<int>(c);
      else shares = true;
    }
    if (own >= 0) {
      // The cluster describes the object; its position stays the filter's.
      const std::size_t n = seg.clusters[own].size();
      const bool whole = !shares && n >= options_.refresh_size_ratio_min * m.model_pixels &&
                         n <= options_.refresh_size_ratio_max * m.model_pixels;
      if (++m.frames_since_classified >= static_cast<std::uint64_t>(options_.reclassify_every_frames) && whole) {
        m.categories = classify(own);
        m.frames_since_classified = 0;
      }
      if (++m.frames_since_refresh >= static_cast<std::uint64_t>(options_.refresh_every_frames) && whole) {
        pool_.Refresh(s.id, frame, seg.clusters[own]);
        m.model_pixels = n;
        m.frames_since_refresh = 0;
      }
      m.last = described[own];
      Percept p = described[own];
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
    if (!shares && !alone_unseen) continue;
    Percept p = m.last;
    const Eigen::Vector3f shift = s.position - p.position;
    p.position = s.position;
    p.box.center += shift;
    p.categories = m.categories;
    p.track = s.id;
    emit(std::move(p));
  }
  times_.classify_ms = classify_ms;
  times_.total_ms = Ms(t0, Clock::now());
  return out;
}

std::vector<std::vector<std::size_t>> Perceiver::Claims(const Frame& frame, const Segmentation& seg,
                                                        const std::vector<TrackState>& tracks) const {
  std::vector<std::vector<std::size_t>> claims(tracks.size());
  std::vector<int> hits(seg.clusters.size());
  for (std::size_t t = 0; t < tracks.size(); ++t) {
    std::fill(hits.begin(), hits.end(), 0);
    const std::vector<int> footprint = pool_.Footprint(tracks[t].id, frame);
    for (int pixel : footprint)
      if (const std::uint16_t label = seg.labels[pixel]; label != 0) ++hits[label - 1];
    const float needed = std::max<float>(options_.min_claim_points,
                                         options_.min_claim_fraction * static_cast<float>(footprint.size()));
    for (std::size_t c = 0; c < hits.size(); ++c)
      if (hits[c] > 0 && static_cast<float>(hits[c]) >= needed) claims[t].push_back(c);
    if (!claims[t].empty()) continue;
    // No footprint in any cluster (e.g. the model no longer fits the object's
    // look): fall back to the cluster the track's position projects into, or
    // the nearest centroid within association_radius_m.
    int c = ClusterAt(frame, seg, tracks[t].position);
    if (c < 0 && !seg.clusters.empty()) {
      float best = options_.association_radius_m;
      for (std::size_t i = 0; i < seg.clusters.size(); ++i) {
        const float d = (ClusterCentroid(frame, seg.clusters[i]) - tracks[t].position).norm();
        if (d < best) {
          best = d;
          c = static_cast<int>(i);
        }
      }
    }
    if (c >= 0) claims[t].push_back(static_cast<std::size_t>(c));
  }
  return claims;
}

}  // namespace anchoring::perception
