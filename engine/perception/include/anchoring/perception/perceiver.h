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
// Per frame: segment -> update the trackers -> associate clusters and tracks
// -> merge -> describe -> seed a track for every cluster with none ->
// classify (a track is re-classified every reclassify_every_frames frames)
// -> percepts.
//
// Association is by footprint: a track explains ("claims") a cluster when
// enough of its model points, placed at its estimate, land on that cluster's
// pixels and agree with their depth (TrackerPool::Footprint); a track with
// no footprint in any cluster falls back to the cluster its position
// projects into, or the nearest within association_radius_m. Then:
//  - clusters that one track alone claims are joined (segmentation split
//    one object: a bowl's inside from its rim, or an arm cut it in two);
//  - a cluster that no track claims is a new object and seeds one;
//  - a cluster claimed by one track describes that track's object, and
//    re-learns its model every refresh_every_frames frames if its size is
//    still close to the model's (not the object plus a grasping hand);
//  - tracks in a cluster that several claim (objects in contact) keep their
//    filter's position and their last box and categories.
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
  int refresh_every_frames = 15;        // re-learn a track's model from its own (unmerged) cluster ...
  float refresh_size_ratio_min = 0.6f;  // ... when that cluster is between these times the size of the
  float refresh_size_ratio_max = 1.6f;  // one the model was learned from (not an object grasped by the hand)
  int min_claim_points = 5;             // a track explains a cluster when this many of its footprint's points,
  float min_claim_fraction = 0.15f;     // and this fraction of them, fall in it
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

  // For each track, the clusters it explains: those holding enough of its
  // footprint (TrackerPool::Footprint), or else the one its position lies in.
  std::vector<std::vector<std::size_t>> Claims(const Frame& frame, const Segmentation& seg,
                                               const std::vector<TrackState>& tracks) const;

  PerceiverOptions options_;
  std::shared_ptr<const Classifier> classifier_;
  Segmenter segmenter_;
  TrackerPool pool_;
  std::map<std::uint32_t, TrackMemory> memory_;  // by TrackId value
  PerceptionTimes times_;
};

}  // namespace anchoring::perception

#endif  // ANCHORING_PERCEPTION_PERCEIVER_H_
