// Evaluation of anchoring against the simulator's ground truth (issue 5):
// how well anchors keep the identity of the objects they stand for.
//
// Two layers, so that the metrics can be tested on hand-built tracks:
//  - ScoreIdentities() is the scoring alone: per-frame lists of ground-truth
//    objects and of the anchors updated in that frame, in; CLEAR-MOT and IDF1
//    counts, out. Pure.
//  - EvaluateAnchoring() runs simulated scenarios through the stages as the
//    Engine wires them (sim::RenderScenarioFrame -> perception::Perceiver ->
//    anchors::Anchorer), with no source, no history, no clock and no
//    sleeping, turns each frame into those lists, and scores each scenario.
//    Pure but for the time it takes (the perception of every frame).
//
// Metrics (definitions in evaluation.cc, with their sources):
//  - CLEAR-MOT (Bernardin and Stiefelhagen, "Evaluating Multiple Object
//    Tracking Performance: The CLEAR MOT Metrics", EURASIP JIVP 2008, §2.1):
//    per-frame one-to-one matching within a distance; misses (FN), false
//    positives (FP), identity switches, MOTA (Eq. 2 there) and MOTP (Eq. 1);
//  - fragmentations (Li, Huang and Nevatia, CVPR 2009, §5): a ground-truth
//    trajectory interrupted while observable, then matched again;
//  - IDF1, IDP, IDR (Ristani, Solera, Zou, Cucchiara and Tomasi, "Performance
//    Measures and a Data Set for Multi-Target, Multi-Camera Tracking", ECCV
//    2016 workshops, §4): one global one-to-one matching of ground-truth
//    objects to anchors per scenario, maximising the frames they agree;
//  - false anchors (never matched to any object), hand anchors (anchors on
//    the hand and arm, which is not an object of the scene), and category
//    accuracy.
#ifndef ANCHORING_PIPELINE_EVALUATION_H_
#define ANCHORING_PIPELINE_EVALUATION_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "anchoring/affordance/feedback.h"
#include "anchoring/anchors/anchorer.h"
#include "anchoring/core/ids.h"
#include "anchoring/core/status.h"
#include "anchoring/perception/classifier.h"
#include "anchoring/perception/perceiver.h"
#include "anchoring/sim/scenario.h"

namespace anchoring::pipeline {

/// One ground-truth object that a frame shows.
struct TruthObservation {
  int object_id = 0;                                   // stable within a scenario
  std::string category;                                // e.g. "coffee_mug"
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // camera frame, metres
};

/// One hypothesis: an anchor that the frame updated (acquired, re-acquired or
/// tracked), at its new position.
struct AnchorObservation {
  AnchorId anchor_id;
  std::string category;                                // the anchor's p_obj after the update
  Eigen::Vector3f position = Eigen::Vector3f::Zero();  // camera frame, metres
  /// The anchor lies on the hand and arm (most labelled points near its
  /// position are the occluder's). Such an observation that no object is
  /// near is a "don't care": left out of every count (see ScoreIdentities).
  bool on_occluder = false;
  /// The anchor's category is the occluder's ("hand"): the system itself
  /// reports it as the hand, not as an object. Also a "don't care", wherever
  /// it lies: objects are scored against the anchors that claim to be
  /// objects, as a class-specific MOT benchmark scores one class.
  bool named_occluder = false;
  /// For diagnosis only: the ground-truth label that most labelled points
  /// near the position carry (an object_id, FrameTruth::kOccluderLabel for
  /// the hand and arm, 0 for none): which surface the anchor lies on.
  int surface_label = 0;
};

/// What one frame shows and what anchoring said about it.
struct EvaluationFrame {
  std::vector<TruthObservation> truth;     // each object_id at most once
  std::vector<AnchorObservation> anchors;  // each anchor_id at most once
};

struct ScoringOptions {
  /// A ground-truth object and an anchor match when their positions are at
  /// most this far apart (CLEAR-MOT's threshold T; also IDF1's).
  double match_distance_m = 0.05;
};

/// One ground-truth object's identity over a scenario.
struct ObjectIdentity {
  int object_id = 0;
  std::string category;
  std::int64_t frames = 0;          // observable
  std::int64_t matched_frames = 0;  // matched by CLEAR-MOT
  std::int64_t id_switches = 0;
  std::int64_t fragmentations = 0;
  std::vector<AnchorId> anchors;     // every anchor it was matched to, first first
  AnchorId identity;                 // its IDF1 partner ("" when none)
  std::int64_t identity_frames = 0;  // IDTP with that partner
};

/// One anchor's life over a scenario, as the evaluation saw it.
struct AnchorIdentity {
  AnchorId anchor_id;
  std::string category;                         // at its last observation
  std::int64_t frames = 0;                      // observations, hand ones included
  std::int64_t matched_frames = 0;              // matched to an object by CLEAR-MOT
  std::int64_t hand_frames = 0;                 // on the occluder, with no object near (ignored)
  std::int64_t hand_named_object_frames = 0;    // of those, frames where it claimed an object's category
  std::map<int, std::int64_t> matched_objects;  // object_id -> frames matched to it
  std::map<int, std::int64_t> surface_frames;   // AnchorObservation::surface_label -> frames (diagnosis)
  bool false_anchor = false;                    // never matched, and not a hand anchor
  bool hand_anchor = false;                     // more than half its frames on the occluder, none near an object
  bool hand_named_object = false;               // a hand anchor that claimed an object's category in most of its frames
};

/// Counts over one scenario, or summed over several. The rates are computed
/// from the counts, so sums give the pooled rates (IDF1 from summed IDTP,
/// IDFP and IDFN, as Ristani et al. aggregate).
struct IdentityScores {
  std::int64_t frames = 0;
  std::int64_t truth_observations = 0;   // GT: object-frames, sum over frames of the observable objects
  std::int64_t anchor_observations = 0;  // hypotheses, hand observations excluded
  std::int64_t hand_observations = 0;    // hypotheses on the occluder with no object near (ignored)
  std::int64_t matches = 0;              // CLEAR-MOT matches (true positives)
  std::int64_t misses = 0;               // FN = truth_observations - matches
  std::int64_t false_positives = 0;      // FP = anchor_observations - matches
  std::int64_t duplicate_positives = 0;  // of the FPs: within the match distance of an object that another anchor took
  // Diagnosis, from AnchorObservation::surface_label:
  std::int64_t false_positives_on_objects = 0;  // FPs lying on an object of the frame (split or merged percepts)
  std::int64_t misses_with_anchor_on = 0;       // misses of an object that an unmatched anchor lies on (displaced)
  std::int64_t id_switches = 0;
  std::int64_t fragmentations = 0;
  double match_distance_sum_m = 0.0;  // over matches, for MOTP
  std::int64_t category_matches = 0;  // matches whose anchor category is the object's
  std::int64_t idtp = 0;              // IDF1's true positives, ...
  std::int64_t idfp = 0;              // = anchor_observations - idtp
  std::int64_t idfn = 0;              // = truth_observations - idtp
  std::int64_t truth_objects = 0;     // distinct objects observable at least once
  std::int64_t anchors = 0;           // distinct anchors observed at least once
  std::int64_t false_anchors = 0;
  std::int64_t hand_anchors = 0;
  /// Hand anchors that said they were an object (the arm read as a bowl): a
  /// planner asking for that category is given the arm. Not counted in
  /// false_anchors, which hand anchors are not.
  std::int64_t hand_named_objects = 0;
  /// Per object and per anchor, for one scenario (empty in sums).
  std::vector<ObjectIdentity> objects;
  std::vector<AnchorIdentity> anchor_identities;

  /// 2 IDTP / (2 IDTP + IDFP + IDFN); 1 when there is nothing to find and nothing was said.
  double idf1() const;
  /// IDTP / (IDTP + IDFP), IDTP / (IDTP + IDFN); 1 when the denominator is 0.
  double idp() const;
  double idr() const;
  /// 1 - (FN + FP + ID switches) / GT; may be negative; 1 when GT is 0 and nothing else happened.
  double mota() const;
  /// Mean distance of the matches, metres; 0 without matches.
  double motp_m() const;
  /// category_matches / matches; 0 without matches.
  double category_accuracy() const;
  /// Adds the counts of `other` (not its per-object and per-anchor lists).
  void Add(const IdentityScores& other);
};

/// Scores one scenario's frames: CLEAR-MOT per-frame matching, ID switches,
/// fragmentations, IDF1's global matching, false and hand anchors.
/// Throws ProgrammerError for a non-positive match distance or a frame that
/// lists an object or an anchor twice.
IdentityScores ScoreIdentities(const std::vector<EvaluationFrame>& frames, const ScoringOptions& options = {});

struct ScenarioEvaluation;

struct AnchoringEvaluationOptions {
  int scenarios = 20;            // scenario i plays names[i % names.size()] ...
  std::uint64_t first_seed = 1;  // ... with seed first_seed + i / names.size() (SimSource's rounds)
  std::vector<std::string> scenario_names = sim::ScenarioNames();
  double fps = 30.0;
  int max_frames = 0;  // per scenario, from its start; 0: the whole scenario
  sim::ScenarioOptions scenario;
  perception::PerceiverOptions perceiver;
  anchors::AnchorerOptions anchorer;
  std::shared_ptr<const perception::Classifier> classifier;  // null: percepts without categories
  double match_distance_m = 0.05;
  /// An object is ground truth in a frame when at least this many of its
  /// visible pixels have depth: a camera can observe it.
  int min_visible_pixels = 200;
  /// true: the hand and arm is one more ground-truth object (category
  /// "hand"); false (default): it is no object, and anchors on it are counted
  /// apart (hand_anchors), not as false anchors or false positives.
  bool include_hand = false;
  /// Feedback from recognised actions into anchoring (issue 7; paper §4.4;
  /// affordance/feedback.h). With a model, each scenario also runs the
  /// online recogniser on the anchors (as the Engine does) and
  /// AnchorFeedback, whose merges and relabels are applied to the Anchorer
  /// as they are decided; from then on the frames report the merged anchor
  /// and its corrected category (earlier frames are not rewritten). Null:
  /// feedback off.
  std::shared_ptr<const learning::LoadedModel> feedback_model;
  affordance::CommonSense knowledge;  // ConceptNet's answers; empty: the action model alone decides
  affordance::FeedbackOptions feedback;
  learning::RecognizerOptions recognizer;
  /// Progress, e.g. for stderr: called before each scenario (index from 0)
  /// and after it, with its result.
  std::function<void(int index, int count, const sim::Scenario& scenario)> on_scenario_start;
  std::function<void(int index, int count, const ScenarioEvaluation& done)> on_scenario_done;
};

struct ScenarioEvaluation {
  std::string scenario;
  std::uint64_t seed = 0;
  int frames = 0;
  int perception_failures = 0;  // frames whose perception failed (anchoring then saw no percepts, as in the Engine)
  double seconds = 0.0;         // wall time, rendering and perception included
  int merges = 0, relabels = 0;  // feedback's decisions applied
  IdentityScores scores;
};

struct AnchoringEvaluation {
  std::vector<ScenarioEvaluation> scenarios;
  IdentityScores totals;  // summed counts; pooled rates
  int merges = 0, relabels = 0;  // feedback's, summed over the scenarios
  double seconds = 0.0;
};

/// The ground truth and the hypotheses of one frame: the observable objects
/// at the centroid of their visible points with depth, and the anchors that
/// `delta` updated. Exposed for tests. Throws ProgrammerError when the frame
/// has no truth.
EvaluationFrame MakeEvaluationFrame(const Frame& frame, const anchors::AnchorDelta& delta,
                                    const AnchoringEvaluationOptions& options);

/// Runs options.scenarios scenarios, each with a fresh Perceiver and Anchorer
/// (independent scenes), and scores them. kInvalidArgument (detail
/// "scenario") for an unknown scenario name. Throws ProgrammerError for
/// scenarios < 1, no names, fps outside (0, 1000], max_frames < 0, a
/// non-positive match distance or min_visible_pixels < 1.
Result<AnchoringEvaluation> EvaluateAnchoring(const AnchoringEvaluationOptions& options);

}  // namespace anchoring::pipeline

#endif  // ANCHORING_PIPELINE_EVALUATION_H_
