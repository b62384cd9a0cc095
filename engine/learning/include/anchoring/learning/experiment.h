// The paper's evaluation protocol (§4.1.2-4.3) on labelled trajectories:
// augmentation by rotation about the vertical axis (10 degree steps, 36 per
// episode), an 80/10/10 split, the training set doubled by swapping the two
// anchors, normalisation fitted on the training set only; and the scores the
// paper reports: per-sample accuracy (Table 1), accuracy against the percent
// of the action done (Figure 9A), and the confusion matrix after action
// averaging, the action's class being the one of highest mean probability
// over its samples (Table 2).
//
// Two splits. kRandom is the paper's: the 80/10/10 split is drawn over the
// rotated copies, so rotations of one recorded episode land in training and
// in test. kByScenario splits the episodes first, so that no rotation of a
// test episode is seen in training: the honest measure of generalisation.
#ifndef ANCHORING_LEARNING_EXPERIMENT_H_
#define ANCHORING_LEARNING_EXPERIMENT_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "anchoring/core/status.h"
#include "anchoring/learning/model.h"
#include "anchoring/learning/preprocess.h"

namespace anchoring::learning {

struct LabelledTrajectory {
  Trajectory trajectory;
  int label = -1;     // class index
  std::string group;  // the recorded episode it comes from (e.g. "stir-3"), for kByScenario
  std::vector<std::string> categories;  // the two objects' categories, when known (a, b)
};

/// Per class, the share of its episodes whose two objects were of each pair
/// of categories (episodes that do not name both are not counted).
Participants CountParticipants(const std::vector<LabelledTrajectory>& episodes, const std::vector<std::string>& classes);

enum class Split { kRandom, kByScenario };
const char* SplitName(Split s);  // "random", "by-scenario"

struct ProtocolOptions {
  Signals signals = Signals::kPosVel;
  Split split = Split::kRandom;
  std::uint64_t seed = 1;
  int rotations = 36;            // yaw steps of 360 / rotations degrees
  double train_fraction = 0.8, validation_fraction = 0.1;
  bool swap_anchors = true;      // double the training set by swapping the two anchors
  /// Late starts: each training copy is also added cut to begin this share
  /// of the way into its episode, for each share listed (e.g. {0.25, 0.5}).
  /// Online, a pair may start mid-action (an anchor acquired while it moves,
  /// a track broken and its continuation joined to it), and the positions
  /// are taken from the pair's first sample: a model that saw only whole
  /// episodes reads such a start as another action.
  std::vector<double> late_starts;
};

struct PreparedData {
  Preprocessing preprocessing;   // with the training set's mean and stddev
  std::vector<Sequence> train, validation, test;
};

/// InvalidArgument when there are fewer episodes than the split needs (one
/// per part at least), a label is negative, or a trajectory is malformed.
Result<PreparedData> Prepare(const std::vector<LabelledTrajectory>& episodes, const ProtocolOptions& options);

struct Scores {
  double per_sample_accuracy = 0;
  std::vector<double> accuracy_by_percent;  // 10 bins: 0-10%, ..., 90-100% of the action done
  Eigen::MatrixXi averaged_confusion;       // classes x classes: row = truth, column = predicted
  double averaged_accuracy = 0;
  std::int64_t samples = 0, actions = 0;
};
Scores Score(const ActionModel& model, const std::vector<Sequence>& test, int classes);

}  // namespace anchoring::learning

#endif  // ANCHORING_LEARNING_EXPERIMENT_H_
