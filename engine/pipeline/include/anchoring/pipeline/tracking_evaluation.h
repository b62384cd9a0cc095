// The tracker through contact and occlusion, against the simulator's ground
// truth (issue 4): one scenario run through the Perceiver as in the daemon,
// and, for each of its two objects of interest, how well the track that first
// lies on it keeps it until the end.
//
// The score, per object: the track that first lies on it (within
// association_radius_m of the centroid of its truly visible points) is
// followed to the end, each object on its own. A track follows a point fixed
// to the object: where it was when it learnt its model (at seeding, and again
// at each refresh), not the 3D centroid. The error is the track's position
// against where that point truly is now, moved and turned with the object
// since (its drift; segmentation's own error is scored elsewhere). A track
// that re-learns its model from something that is not mostly the object (less
// than half of its footprint then lies on the object's true pixels: the hand,
// another object) has left it: each frame from then until it re-learns on
// the object again counts as lost, as do frames after the track ended. (One
// that re-learns from a part of the object, the head of a spoon whose handle
// is in the hand's cluster, has not: it follows that part's point from then.)
//
// Where a track that drifted lies: each scored frame whose error exceeds
// kKeptMedianDriftM is counted by what at least half of the track's footprint
// (TrackerPool::Footprint) truly is then: the object (it follows it, off the
// point it should), the hand and arm, something else (another object, the
// table), or nothing (fewer than kSeenFootprintPixels: it only predicts).
// And whether its likelihood (TrackerPool::CostAt) fits its estimate better
// than the object's true pose: the model's centroid at the followed point
// above, turned as the object turned since the reference, from the track's
// orientation then (taken as true, as its position is). Counted in such a
// frame, the drift is the likelihood's fault, which a wider search would
// not mend; otherwise its search missed a pose that fits better.
//
// Where the track first lost its object (TrackedObject::onset, FirstLoss):
// the first frame from which its error stays over kKeptMedianDriftM for
// kOnsetFrames frames (or to the end), or the first frame it is lost,
// whichever comes first; and what the object and the track were doing then:
// how much of the object truly showed, how much of that had no depth (a
// metal blade facing the projector), how fast it moved, whether the track
// was held (not run) then or in the kHeldLookbackFrames frames before, and
// whether its estimate then fit better than the true pose (as above). A
// kept object can have one (a drift it recovered from); every lost one has
// one.
//
// `anchord evaluate tracking` runs this over several seeds; the perception
// test runs one seed and asserts on it. Pure but for the time it takes
// (about 10 s a scenario on the reference machine).
#ifndef ANCHORING_PIPELINE_TRACKING_EVALUATION_H_
#define ANCHORING_PIPELINE_TRACKING_EVALUATION_H_

#include <cstdint>
#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "anchoring/core/frame.h"
#include "anchoring/core/status.h"
#include "anchoring/perception/classifier.h"
#include "anchoring/perception/perceiver.h"

namespace anchoring::pipeline {

struct TrackingEvaluationOptions {
  std::string scenario = "stir";  // sim::ScenarioNames()
  std::uint64_t seed = 5;
  float association_radius_m = 0.03f;
  perception::PerceiverOptions perceiver;
  std::shared_ptr<const perception::Classifier> classifier;  // may be null (then no re-detection by category)
};

/// Issue 4's target: a kept object is never lost and drifts at most this
/// much (median).
constexpr double kKeptMedianDriftM = 0.015;

/// A drifted track with a smaller footprint than this is "unseen".
constexpr int kSeenFootprintPixels = 10;

/// Scored frames whose error exceeds kKeptMedianDriftM, by where the track
/// lies; and, of them, those in which the track's likelihood costs less at
/// its estimate than at the object's true pose (`estimate_fits_better`).
struct DriftedFrames {
  int on_object = 0, on_hand = 0, on_other = 0, unseen = 0;
  int estimate_fits_better = 0;  // not a bin of total(): the likelihood, not the search, is at fault
  int total() const { return on_object + on_hand + on_other + unseen; }
  DriftedFrames& operator+=(const DriftedFrames& o) {
    on_object += o.on_object, on_hand += o.on_hand, on_other += o.on_other, unseen += o.unseen;
    estimate_fits_better += o.estimate_fits_better;
    return *this;
  }
};

/// A drift counts as the loss's onset once it lasts this many frames.
constexpr int kOnsetFrames = 10;
/// A track held at the onset or in any of this many frames before it was held "just before".
constexpr int kHeldLookbackFrames = 8;

/// One frame of an object of interest, once a track lay on it.
struct FollowedFrame {
  enum class What { kScored, kEnded, kRelearntOff };
  int frame = 0;
  What what = What::kScored;
  double error_m = 0;           // scored frames
  double visible_fraction = 0;  // its truly visible pixels over the pixels it would cover alone
  double no_depth_fraction = 0; // of its visible pixels, those without depth
  double step_m = 0;            // how far the object truly moved since the frame before
  bool held = false;            // its track was held (scored frames)
  bool estimate_fits_better = false;  // drifted (scored) frames: the track's likelihood costs less at its
                                      // estimate than at the object's true pose (DriftedFrames)
};

/// Where a track first lost its object (see above).
struct LossOnset {
  int frame = 0;
  std::string how;  // "drifted", "ended" (the track was dropped) or "relearnt_off"
  double visible_fraction = 0, no_depth_fraction = 0, step_m = 0;
  bool held_before = false;
  bool estimate_fits_better = false;  // at the onset: the likelihood, not the search, led it off
};

/// The onset in an object's frames, in order; none when its track never lost it.
std::optional<LossOnset> FirstLoss(const std::vector<FollowedFrame>& frames);

struct TrackedObject {
  int object_id = 0;
  std::string category;
  int frames = 0;            // in the scenario
  int scored_frames = 0;     // frames with an error (the track on the object)
  int lost_frames = 0;       // frames without its track, or with its track re-learnt off the object
  int relearnt_off_frames = 0;  // of those, the frames its track had re-learnt off the object
  double median_error_m = 0, max_error_m = 0;
  DriftedFrames drifted;
  bool tracked = false;      // a track ever lay on it
  std::optional<LossOnset> onset;
  bool kept() const { return tracked && lost_frames == 0 && median_error_m <= kKeptMedianDriftM; }
};

struct TrackingEvaluation {
  std::string scenario;
  std::uint64_t seed = 0;
  std::vector<TrackedObject> objects;  // the scenario's objects of interest, in order
  double seconds = 0;
};

/// Unknown scenario names are InvalidArgument; perception errors are passed on.
Result<TrackingEvaluation> EvaluateTracking(const TrackingEvaluationOptions& options);

/// The centroid of the frame's points where its truth says the object is
/// visible (the nearest surface, with depth); none when it is hidden. The
/// frame must carry its truth.
std::optional<Eigen::Vector3f> VisibleCentroid(const Frame& frame, int object_id);

}  // namespace anchoring::pipeline

#endif  // ANCHORING_PIPELINE_TRACKING_EVALUATION_H_
