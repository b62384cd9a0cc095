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
// pixels and agree with their depth (TrackerPool::Footprint). Then:
//  - clusters that one track alone claims are joined (segmentation split
//    one object: a bowl's inside from its rim, or an arm cut it in two);
//  - a connected part of a claimed cluster that no track's footprint covers
//    (min_unexplained_pixels or more) is split off: a new object put down
//    against a tracked one, uncovered by it, or held by the hand (a part
//    split off the hand's cluster that is classified as the hand is more of
//    the arm, and is left alone);
//  - a cluster that no track claims is an object seen again by the nearest
//    track (within redetect_radius_m) of the same category that has no
//    cluster of its own (its model no longer fits: the hand turned the
//    object, or the filter slid onto the hand), which re-learns its model
//    there and keeps its id; or by a track of that category lost (dropped)
//    within dormant_frames near there, which comes back under its id; or
//    else a new object, which seeds a track, unless it is a part split off
//    the hand's cluster (hand_parts_seed): that is a known object the hand
//    holds, found again as above, or more of the arm (measured: 17 of the 19
//    such parts that seeded a track over 20 scenarios were the arm, read as a
//    spoon, a mug, a board, a grater or a bottle; an object brought in by the
//    hand seeds its track once it leaves the hand's cluster);
//  - a cluster claimed by one track describes that track's object, and
//    re-learns its model every refresh_every_frames frames if its size is
//    still close to the model's (not the object plus a grasping hand), at
//    most refresh_foreign_max of it lies on another track's dilated
//    footprint and not on its own (not the spoon with the fist merged into
//    its cluster, while the rest of the arm lies in a cluster of its own,
//    which the hand's track claims), and the track is neither held (a still
//    object's cluster may be a part of it) nor carried;
//  - tracks in a cluster that several claim (objects in contact) keep their
//    filter's position and their last box and categories.
#ifndef ANCHORING_PERCEPTION_PERCEIVER_H_
#define ANCHORING_PERCEPTION_PERCEIVER_H_

#include <map>
#include <memory>
#include <string>

#include "anchoring/core/frame.h"
#include "anchoring/core/percept.h"
#include "anchoring/perception/classifier.h"
#include "anchoring/perception/segmenter.h"
#include "anchoring/perception/tracker.h"

namespace anchoring::perception {

struct PerceiverOptions {
  SegmenterOptions segmenter;
  // The annealed filter (README, Perception): it keeps more of the tools the
  // hand carries than the single-layer TrackerOptions{} (Known gaps).
  TrackerOptions tracker = TrackerOptions::Annealed();
  bool track = true;                    // false: percepts are the clusters, as segmented
  int refresh_every_frames = 15;        // re-learn a track's model from its own (unmerged) cluster ...
  float refresh_size_ratio_min = 0.6f;  // ... when that cluster is between these times the size of the
  float refresh_size_ratio_max = 1.6f;  // one the model was learned from (not an object grasped by the hand)
  float refresh_foreign_max = 0.1f;     // ... and at most this fraction of it lies on another track's footprint
  int min_claim_points = 5;             // a track explains a cluster when this many of its footprint's points,
  float min_claim_fraction = 0.15f;     // and this fraction of them, fall in it
  int min_unexplained_pixels = 600;     // a connected part of a tracked cluster that no track explains is a new object ...
  std::string occluder_category = "hand";  // ... unless, split off a cluster that a track of this category
                                           // claims, it is classified as this category too (more of the arm)
  bool hand_parts_seed = false;         // true: a part split off the hand's cluster may seed a new track
  int reclassify_every_frames = 5;
  float redetect_radius_m = 0.3f;       // a track with no cluster of its own re-learns from a same-category cluster this near,
  float contact_visible = 0.4f;         // but not from a part of the hand's cluster while it shares a cluster and shows
                                        // (0.4, not 0.5, since 2026-12-25: stir seed 3's spoon, under the filters' draw
                                        // 3, showed 49% of its model and was taken by a part that was all arm)
  float contact_support = 0.8f;         // this much of its model, this much of that matching (on its object, in contact)
  int dormant_frames = 60;              // a lost track can be found again (same id) this many frames later
  int max_unclaimed_frames = 10;        // a visible track in no cluster, its footprint not above the table, for
                                        // longer is dropped (it left its object for the table or background)
  bool join_parts = true;               // two same-category clusters this near, whose union the classifier calls
  float part_gap_m = 0.12f;             // that category at least as confidently, are one object (and one track);
                                        // but not a part split off the hand's cluster and a tracked one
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
  /// A new scene (Frame::new_scene) first drops every track: they followed
  /// objects that are not where they were, and would hold on to whatever
  /// now lies there (the next scenario's board under the last one's spoon).
  Result<PerceptSet> Perceive(const Frame& frame);

  const PerceptionTimes& last_times() const { return times_; }
  std::vector<TrackState> tracks() const { return pool_.tracks(); }
  /// What the track's model explains of `frame` (TrackerPool::Footprint).
  std::vector<int> Footprint(TrackId id, const Frame& frame) const { return pool_.Footprint(id, frame); }
  /// The track's likelihood cost at a pose, against the frame last perceived (TrackerPool::CostAt).
  std::optional<float> CostAt(TrackId id, const Frame& frame, const Eigen::Vector3f& position,
                              const Eigen::Quaternionf& orientation) const {
    return pool_.CostAt(id, frame, position, orientation);
  }

 private:
  struct TrackMemory;
  // A lost track that may be found again: where and what it was.
  struct Dormant {
    Eigen::Vector3f position;
    std::string category;
    std::uint64_t since_sequence = 0;
  };
  void Retire(TrackId id);                   // memory -> dormant_
  void ForgetDormant(std::uint64_t sequence);  // drops the dormant tracks older than dormant_frames
  void ForgetTracks();                         // a new scene: every track, live or dormant, is dropped

  PerceiverOptions options_;
  std::shared_ptr<const Classifier> classifier_;
  Segmenter segmenter_;
  TrackerPool pool_;
  std::map<std::uint32_t, TrackMemory> memory_;  // by TrackId value
  std::map<std::uint32_t, Dormant> dormant_;     // by TrackId value
  std::uint64_t sequence_ = 0;                   // of the frame being perceived
  PerceptionTimes times_;
};

}  // namespace anchoring::perception

#endif  // ANCHORING_PERCEPTION_PERCEIVER_H_
