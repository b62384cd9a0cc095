// The action data set of the paper's §4.1: simulated scenarios run through
// the whole pipeline (perception and anchoring, as the daemon runs them; no
// ground-truth positions), and, for each, the trajectories of the two anchors
// that are the scenario's objects of interest, over its action window.
//
// The paper picked those anchors by hand, from the categories named in the
// user's sentence. Here the choice uses the ground truth the same way the
// anchoring evaluation does: for each object of interest, the anchor that
// most often lies nearest to it (within the match distance) during the
// action. Positions are the anchors' own (tracked) positions, in the table
// frame estimated by perception (z up: the table's normal; x, y in the
// table's plane), held at their last value in frames where the anchor was
// not updated.
#ifndef ANCHORING_PIPELINE_ACTION_DATASET_H_
#define ANCHORING_PIPELINE_ACTION_DATASET_H_

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <stop_token>
#include <string>
#include <vector>

#include "anchoring/anchors/anchorer.h"
#include "anchoring/core/status.h"
#include "anchoring/learning/experiment.h"
#include "anchoring/learning/preprocess.h"
#include "anchoring/learning/recognizer.h"
#include "anchoring/perception/classifier.h"
#include "anchoring/perception/perceiver.h"

namespace anchoring::pipeline {

struct ActionEpisode {
  std::string scenario;  // "stir"
  std::uint64_t seed = 0;
  std::string action;    // the class label: "stir"
  std::string anchor_a, anchor_b;  // the two anchors' symbols
  learning::Trajectory trajectory;  // table frame, stamps in seconds from the scenario's start
};

struct ActionDatasetOptions {
  /// Episodes per action (the paper's counts), from scenarios of seeds
  /// first_seed, first_seed + 1, ...: a scenario whose two objects did not
  /// get two anchors is left out, as the paper left out recordings its
  /// anchoring did not capture, and the next seed is tried, up to
  /// max_attempts_per_episode times the count.
  std::map<std::string, int> counts = {{"pour", 8}, {"put", 5}, {"stir", 6}, {"grate", 4}, {"slice", 9}};
  int max_attempts_per_episode = 4;
  std::uint64_t first_seed = 1;
  double fps = 30.0;
  double match_distance_m = 0.05;
  perception::PerceiverOptions perceiver;
  anchors::AnchorerOptions anchorer;
  std::shared_ptr<const perception::Classifier> classifier;  // null: percepts without categories
  /// Called after each scenario: index from 0, the most scenarios it may
  /// run, and the scenario and seed; `kept` false when no pair of anchors
  /// was found.
  std::function<void(int index, int count, const std::string& scenario, std::uint64_t seed, bool kept)> on_scenario;
  /// Scenarios run at once, one thread each; the data set does not depend on it.
  int threads = 1;
  /// Which part of a scenario an episode is. kActionWindow: the scenario's
  /// action (the paper's hand-cut recordings; Table 1). kMotion: as online
  /// recognition cuts it (learning::MovingSamples on the two anchors): from a
  /// second before either first moves to when both last moved, approach and
  /// transport included; the built-in model learns from these, since the
  /// daemon recognises such segments.
  enum class Segment { kActionWindow, kMotion };
  Segment segment = Segment::kActionWindow;
  /// Checked every frame: the build then returns Cancelled.
  std::stop_token stop;
};

/// The action classes, in the order of the models' outputs: pour, put, stir, grate, slice.
const std::vector<std::string>& ActionClasses();
/// The episodes labelled by ActionClasses(), grouped by scenario and seed
/// (for the by-scenario split). DataLoss for an unknown action or no episode.
Result<std::vector<learning::LabelledTrajectory>> Labelled(const std::vector<ActionEpisode>& episodes);

/// Builds the data set (fewer episodes of an action than asked when even
/// the last attempt finds none; on_scenario reports each).
Result<std::vector<ActionEpisode>> BuildActionDataset(const ActionDatasetOptions& options);

/// Online recognition scored on simulated scenarios (counts[action] of each,
/// seeds first_seed, first_seed + 1, ...; no retries): each scenario runs
/// through perception and anchoring with an ActionRecognizer fed every frame
/// as the daemon feeds its own. The scenario's true pair is chosen as the
/// data set chooses it; its recognition is the pair of those two anchors
/// (either order) with the most samples, and its action the averaged one at
/// the end.
struct OnlineRecognitionResult {
  std::string scenario;  // the true action
  std::uint64_t seed = 0;
  bool truth_pair = false;  // the two objects got two anchors
  std::string anchor_a, anchor_b;
  bool recognised = false;  // the recogniser paired those two anchors
  std::string predicted;
  double probability = 0;
  int samples = 0;
  int pairs = 0;  // every pair the recogniser started in the scenario
};
Result<std::vector<OnlineRecognitionResult>> EvaluateOnlineRecognition(
    const ActionDatasetOptions& options, std::shared_ptr<const learning::LoadedModel> model,
    const learning::RecognizerOptions& recognizer = {});

/// One JSON file: {"format": "anchord-action-dataset", "version": 1, "episodes": [...]}.
Status SaveActionDataset(const std::vector<ActionEpisode>& episodes, const std::filesystem::path& path);
/// NotFound for a missing file; DataLoss naming what is malformed.
Result<std::vector<ActionEpisode>> LoadActionDataset(const std::filesystem::path& path);

}  // namespace anchoring::pipeline

#endif  // ANCHORING_PIPELINE_ACTION_DATASET_H_
