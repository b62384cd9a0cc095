#include "anchoring/perception/perceiver.h"

#include <chrono>
#include <cmath>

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

}  // namespace

// What a track remembers of its object between frames.
struct Perceiver::TrackMemory {
  Percept last;                        // the last description of its own cluster
  std::vector<CategoryScore> categories;
  std::uint64_t frames_since_classified = 0;
  std::uint64_t frames_since_refresh = 0;
};

Perceiver::Perceiver(PerceiverOptions options, std::shared_ptr<const Classifier> classifier)
    : options_(options), classifier_(std::move(classifier)), segmenter_(options.segmenter), pool_(options.tracker) {}

Perceiver::~Perceiver() = default;

Result<PerceptSet> Perceiver::Perceive(const Frame& frame) {
  if (!frame.organized()) return PerceptsFromDetections(frame);
  const auto t0 = Clock::now();
  ANCHORING_ASSIGN_OR_RETURN(Segmentation seg, segmenter_.Segment(frame));
  const auto t_describe = Clock::now();
  std::vector<Percept> described = Describe(frame, seg);
  std::vector<ClusterAppearance> appearances = DescribeAppearances(frame, seg, described);
  seg.times.describe_ms = Ms(t_describe, Clock::now());
  times_ = PerceptionTimes{};
  times_.segmentation = seg.times;

  auto classify = [&](std::size_t cluster) -> std::vector<CategoryScore> {
    if (!classifier_) return {};
    const ClusterAppearance& a = appearances[cluster];
    ClassifierInput input{CropView{a.width, a.height, a.crop.data()}, &described[cluster], &a.histogram};
    Result<std::vector<CategoryScore>> scores = classifier_->Classify(input);
    return scores.ok() ? std::move(scores).value() : std::vector<CategoryScore>{};
  };

  PerceptSet out;
  out.frame_sequence = frame.sequence;
  out.stamp = frame.stamp;
  auto emit = [&](Percept p) {
    p.index = PerceptIndex(static_cast<std::uint32_t>(out.percepts.size()));
    out.percepts.push_back(std::move(p));
  };

  if (!options_.track) {
    const auto tc = Clock::now();
    for (std::size_t i = 0; i < described.size(); ++i) {
      described[i].categories = classify(i);
      emit(described[i]);
    }
    times_.classify_ms = Ms(tc, Clock::now());
    times_.total_ms = Ms(t0, Clock::now());
    return out;
  }

  // Track, then associate each live track with the cluster it lies in.
  const auto tt = Clock::now();
  pool_.Update(frame);
  for (TrackId lost : pool_.DropLost()) memory_.erase(lost.value());
  std::vector<TrackState> tracks = pool_.tracks();
  std::vector<std::vector<std::size_t>> tracks_of(described.size());  // cluster -> indices into `tracks`
  std::vector<int> cluster_of(tracks.size(), -1);
  for (std::size_t t = 0; t < tracks.size(); ++t) {
    int c = ClusterAt(frame, seg, tracks[t].position);
    if (c < 0) {
      float best = options_.association_radius_m;
      for (std::size_t i = 0; i < described.size(); ++i) {
        const float d = (described[i].position - tracks[t].position).norm();
        if (d < best) {
          best = d;
          c = static_cast<int>(i);
        }
      }
    }
    cluster_of[t] = c;
    if (c >= 0) tracks_of[c].push_back(t);
  }
  times_.track_ms = Ms(tt, Clock::now());

  double classify_ms = 0;
  auto timed_classify = [&](std::size_t cluster) {
    const auto tc = Clock::now();
    std::vector<CategoryScore> scores = classify(cluster);
    classify_ms += Ms(tc, Clock::now());
    return scores;
  };

  for (std::size_t i = 0; i < described.size(); ++i) {
    if (tracks_of[i].empty()) {
      // A new object: seed its filter from this cluster.
      const TrackId id = pool_.Seed(frame, seg.clusters[i]);
      TrackMemory& m = memory_[id.value()];
      m.categories = timed_classify(i);
      m.last = described[i];
      Percept p = described[i];
      p.categories = m.categories;
      p.track = id;
      emit(std::move(p));
      continue;
    }
    if (tracks_of[i].size() == 1) {
      // One object alone in its cluster: the cluster describes it.
      const TrackState& s = tracks[tracks_of[i][0]];
      TrackMemory& m = memory_[s.id.value()];
      if (++m.frames_since_classified >= static_cast<std::uint64_t>(options_.reclassify_every_frames)) {
        m.categories = timed_classify(i);
        m.frames_since_classified = 0;
      }
      if (++m.frames_since_refresh >= static_cast<std::uint64_t>(options_.refresh_every_frames)) {
        pool_.Refresh(s.id, frame, seg.clusters[i]);
        m.frames_since_refresh = 0;
      }
      m.last = described[i];
      Percept p = described[i];
      p.position = s.position;
      p.categories = m.categories;
      p.track = s.id;
      emit(std::move(p));
    }
    // Clusters holding several tracks (objects in contact) are described by
    // the tracks themselves, below.
  }
  for (std::size_t t = 0; t < tracks.size(); ++t) {
    const int c = cluster_of[t];
    const bool merged = c >= 0 && tracks_of[c].size() > 1;
    const bool alone_unseen = c < 0 && tracks[t].visible >= options_.tracker.min_visible_fraction &&
                              tracks[t].support >= options_.tracker.min_support;
    if (!merged && !alone_unseen) continue;
    const TrackMemory& m = memory_[tracks[t].id.value()];
    Percept p = m.last;
    const Eigen::Vector3f shift = tracks[t].position - p.position;
    p.position = tracks[t].position;
    p.box.center += shift;
    p.categories = m.categories;
    p.track = tracks[t].id;
    emit(std::move(p));
  }
  times_.classify_ms = classify_ms;
  times_.total_ms = Ms(t0, Clock::now());
  return out;
}

}  // namespace anchoring::perception
