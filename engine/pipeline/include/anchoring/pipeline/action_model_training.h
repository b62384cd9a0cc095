// The built-in action model: what a fresh install recognises actions with,
// without the user training anything (issue "Action learning", out of the
// box). It is an LSTM on pos+vel, trained by the paper's protocol (random
// 80/10/10 split of the rotated episodes, early stopping on validation) on
// the action data set of the simulated kitchen run through the full pipeline
// (action_dataset.h, the paper's counts), its episodes cut as online
// recognition cuts them (Segment::kMotion: the daemon recognises whole
// manipulations, not the paper's hand-cut actions), and cached as a model
// file. The file name carries a version: builtin_actions-v4.json.
//
// v3 (v2 had the paper's counts and whole episodes only): 16 episodes of each
// action, the training copies also cut to start a quarter and half of the
// way in (ProtocolOptions::late_starts: pairs that start mid-action, such as
// a broken track's joined candidate in affordance/feedback.h), and the
// experience of which categories did each action (learning::Participants).
// v4: the same, on the trajectories of the annealed tracker, the
// Perceiver's default since session 19 (v3's came from the single-layer one).
//
// Its scenarios start at seed 1001, so that the simulated kitchen the daemon
// plays by default (seeds 1, 2, ...) and the tests' scenarios are unseen.
#ifndef ANCHORING_PIPELINE_ACTION_MODEL_TRAINING_H_
#define ANCHORING_PIPELINE_ACTION_MODEL_TRAINING_H_

#include <filesystem>
#include <functional>
#include <memory>
#include <stop_token>
#include <string>
#include <vector>

#include "anchoring/core/status.h"
#include "anchoring/learning/model.h"
#include "anchoring/pipeline/action_dataset.h"

namespace anchoring::pipeline {

struct BuiltinActionModelOptions {
  ActionDatasetOptions dataset;  // first_seed 1001 and 2 threads unless set otherwise
  std::string kind = "lstm";
  learning::Signals signals = learning::Signals::kPosVel;
  std::vector<double> late_starts = {0.25, 0.5};
  std::function<void(const std::string&)> progress;  // one line per step (log)
  BuiltinActionModelOptions() {
    dataset.first_seed = 1001;
    dataset.threads = 2;
    dataset.segment = ActionDatasetOptions::Segment::kMotion;
    dataset.counts = {{"pour", 16}, {"put", 16}, {"stir", 16}, {"grate", 16}, {"slice", 16}};
  }
};

/// Loads the model at `path` when it is a readable model file; else builds the
/// data set (saved beside it as ...dataset.json), fits, saves and returns the
/// model. About 15 minutes on the 2-core reference machine (logged through
/// `progress`). Cancelled when options.dataset.stop is requested.
Result<std::shared_ptr<const learning::LoadedModel>> LoadOrTrainBuiltinActionModel(
    const std::filesystem::path& path, const BuiltinActionModelOptions& options);

}  // namespace anchoring::pipeline

#endif  // ANCHORING_PIPELINE_ACTION_MODEL_TRAINING_H_
