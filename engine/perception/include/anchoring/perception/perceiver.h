// Perceiver: the perception stage (paper §3.1, Figure 2), one frame in, its
// percepts out. It runs the Segmenter, describes each cluster, keeps a pool
// of particle filters (one per object) and classifies.
//
// Inputs:  a Frame: organized RGB-D, or an external detector's boxes (these
//          become percepts directly, see detections.h).
// Outputs: PerceptSet. A percept measured by a tracker carries its TrackId;
//          anchoring binds that id to an anchor (the paper's track).
// State:   the tracker pool and, per track, its last description and
//          categories (objects that touch are one cluster: then each tracked
//          object keeps its own position from its filter and its last box and
//          categories).
// Not thread-safe: the pipeline calls Perceive() from its thread only.
//
// Per frame: segment -> describe -> update the trackers -> associate clusters
// and tracks (a track belongs to the cluster its position projects into, or
// the nearest within association_radius_m) -> seed a track for every cluster
// with none -> classify (a track is re-classified every
// reclassify_every_frames frames) -> percepts.
#ifndef ANCHORING_PERCEPTION_PERCEIVER_H_
#define ANCHORING_PERCEPTION_PERCEIVER_H_

#include <map>
#include <memory>

#include "anchoring/core/frame.h"
#include "anchoring/core/percept.h"
#include "anchoring/perception/classifier.h"
#include "anchoring/perception/segmenter.h"
#include "anchoring/perception/tracker.h"

namespace anchoring::perception {

struct PerceiverOptions {
  SegmenterOptions segmenter;
  TrackerOptions tracker;
  bool track = true;                    // false: percepts are the clusters, as segmented
  float association_radius_m = 0.05f;   // a track this close to a cluster's centroid is that cluster's
  int refresh_every_frames = 15;        // re-learn a track's model from its own (unmerged) cluster
  int reclassify_every_frames = 5;
};

/// Milliseconds of the last frame's stages.
struct PerceptionTimes {
  StageTimes segmentation;  // normals, plane, clusters, refine, describe
  double track_ms = 0;
  double classify_ms = 0;
  double total_ms = 0;
};

class Perceiver {
 public:
  /// `classifier` may be null: percepts then carry no categories.
  Perceiver(PerceiverOptions options, std::shared_ptr<const Classifier> classifier);
  ~Perceiver();

  /// The frame's percepts. Returns the Segmenter's error for a malformed frame.
  Result<PerceptSet> Perceive(const Frame& frame);

  const PerceptionTimes& last_times() const { return times_; }
  std::vector<TrackState> tracks() const { return pool_.tracks(); }

 private:
  struct TrackMemory;

  PerceiverOptions options_;
  std::shared_ptr<const Classifier> classifier_;
  Segmenter segmenter_;
  TrackerPool pool_;
  std::map<std::uint32_t, TrackMemory> memory_;  // by TrackId value
  PerceptionTimes times_;
};

}  // namespace anchoring::perception

#endif  // ANCHORING_PERCEPTION_PERCEIVER_H_
