// Shared by train, evaluate learning and bench learning.
#ifndef ANCHORING_CLI_SRC_LEARNING_COMMANDS_H_
#define ANCHORING_CLI_SRC_LEARNING_COMMANDS_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "anchoring/learning/experiment.h"
#include "anchoring/learning/model.h"
#include "anchoring/perception/classifier.h"
#include "commands.h"

namespace anchoring::cli {

/// The action classes, in the paper's order; a model's outputs follow it.
const std::vector<std::string>& ActionClasses();

/// A data set file's episodes, labelled by ActionClasses(), grouped by scenario and seed.
Result<std::vector<learning::LabelledTrajectory>> LoadLabelled(const std::string& path);

/// "\r<label> [####....] epoch 3/100 loss 0.41 val 0.87 ETA <= 2m10s" on stderr.
std::function<void(const learning::EpochReport&)> ProgressBar(const std::string& label);

struct TrainedRun {
  std::unique_ptr<learning::ActionModel> model;
  learning::Preprocessing preprocessing;
  learning::Scores scores;  // on the test part
  learning::Scores validation;
  double seconds = 0;       // fitting only
};
/// Prepare, fit (max_epochs 0: the model's default), score on the test part.
Result<TrainedRun> TrainOne(const std::vector<learning::LabelledTrajectory>& episodes, const std::string& kind,
                            const learning::ProtocolOptions& protocol, int max_epochs,
                            const learning::ModelSize& size = {});

/// The action model of --model-files, or the built-in one for --tracker
/// (loaded from the data directory, or trained there first on that
/// filter's trajectories: about 11 minutes).
Result<std::shared_ptr<const learning::LoadedModel>> LoadActionModel(
    const po::variables_map& flags, std::shared_ptr<const perception::Classifier> classifier,
    const std::string& data_dir);

int RunLearningEvaluation(const po::variables_map& flags);
int RunRealActionsEvaluation(const po::variables_map& flags);
int RunComplexityEvaluation(const po::variables_map& flags);
int RunOnlineActionsEvaluation(const po::variables_map& flags);

}  // namespace anchoring::cli

#endif  // ANCHORING_CLI_SRC_LEARNING_COMMANDS_H_
