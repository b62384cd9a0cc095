// anchord models [--data-dir DIR] [--tracker annealed|single]: makes sure the
// built-in models are in DIR/models, training what is missing on the
// simulated kitchen: the classifier (about 20 s) and the action model for
// that particle filter (about 11 min), as serve would at its first start.
// ./deploy/demo runs it before the daemon, so that the demo recognises
// actions from its first minute.
#include <iostream>

#include "anchoring/core/log.h"
#include "anchoring/pipeline/action_model_training.h"
#include "anchoring/pipeline/classifier_training.h"
#include "commands.h"
#include "config.h"

namespace anchoring::cli {

po::options_description ModelsFlags() {
  po::options_description d;
  d.add_options()("data-dir", po::value<std::string>(), "where anchord keeps its files (default $XDG_DATA_HOME/anchord)")(
      "tracker", po::value<std::string>()->default_value("annealed"),
      "the particle filters whose trajectories the action model learns from, as serve --tracker: annealed or single");
  return d;
}

int RunModels(const po::variables_map& vm) {
  const std::string data_dir = vm.count("data-dir") ? vm["data-dir"].as<std::string>() : DefaultDataDir();
  if (data_dir.empty()) return UsageError("models", "--data-dir is empty");
  perception::PerceiverOptions perceiver;
  if (const std::optional<int> bad = TrackerFromFlag("models", vm, &perceiver.tracker)) return *bad;
  const std::filesystem::path classifier_path = BuiltinClassifierPath(data_dir);
  Result<std::shared_ptr<const perception::BuiltinClassifier>> classifier =
      pipeline::LoadOrTrainBuiltinClassifier(classifier_path, perceiver.segmenter);
  if (!classifier.ok()) {
    std::cerr << "anchord models: classifier: " << classifier.status().message() << "\n";
    return kExitFailure;
  }
  std::cout << "classifier:   " << classifier_path.string() << "\n" << std::flush;
  pipeline::BuiltinActionModelOptions options;
  options.dataset.perceiver = perceiver;
  options.dataset.classifier = *classifier;
  options.progress = [](const std::string& line) { std::cerr << line << "\n"; };
  const std::filesystem::path actions_path = BuiltinActionModelPath(data_dir, vm["tracker"].as<std::string>());
  Result<std::shared_ptr<const learning::LoadedModel>> actions =
      pipeline::LoadOrTrainBuiltinActionModel(actions_path, options);
  if (!actions.ok()) {
    std::cerr << "anchord models: action model: " << actions.status().message() << "\n";
    return kExitFailure;
  }
  std::cout << "action model: " << actions_path.string() << " (" << (*actions)->model->kind() << ")\n";
  return kExitOk;
}

}  // namespace anchoring::cli
