// anchord dataset build --out FILE: the action data set of the paper's §4.1
// (pipeline::BuildActionDataset): simulated scenarios, the paper's counts by
// default (8 pour, 5 put, 6 stir, 4 grate, 9 slice; --pour N ... to change),
// run through perception and anchoring with the built-in classifier; for each,
// the trajectories of the two anchors on its objects of interest. Progress on
// stderr; the file is JSON (see action_dataset.h).
#include <filesystem>
#include <iostream>

#include "anchoring/pipeline/action_dataset.h"
#include "anchoring/pipeline/classifier_training.h"
#include "commands.h"
#include "config.h"

namespace anchoring::cli {

po::options_description DatasetFlags() {
  po::options_description d;
  d.add_options()
      ("what", po::value<std::string>(), "what to do (the first argument): build")
      ("out", po::value<std::string>(), "the data set file to write (JSON)")
      ("seed", po::value<std::string>()->default_value("1"), "the first seed of each action's scenarios")
      ("pour", po::value<int>()->default_value(8), "pour episodes (scenarios whose objects get no anchor pair are left out, and the next seed tried)")
      ("put", po::value<int>()->default_value(5), "put episodes")
      ("stir", po::value<int>()->default_value(6), "stir episodes")
      ("grate", po::value<int>()->default_value(4), "grate episodes")
      ("slice", po::value<int>()->default_value(9), "slice episodes")
      ("segment", po::value<std::string>()->default_value("action-window"),
       "each episode is the scenario's action-window (the paper's, Table 1) or its motion (as online recognition "
       "cuts it; the built-in model's)")
      ("threads", po::value<int>()->default_value(2), "scenarios run at once (the data set does not depend on it)");
  return d;
}

int RunDataset(const po::variables_map& vm) {
  if (!vm.count("what") || vm["what"].as<std::string>() != "build")
    return UsageError("dataset", "say what to do: 'anchord dataset build --out FILE'");
  if (!vm.count("out")) return UsageError("dataset", "--out FILE is required");
  pipeline::ActionDatasetOptions options;
  for (const char* action : {"pour", "put", "stir", "grate", "slice"}) {
    const int n = vm[action].as<int>();
    if (n < 0 || n > 1000) return UsageError("dataset", std::string("--") + action + " must be in [0, 1000]");
    options.counts[action] = n;
  }
  Result<std::uint64_t> seed = ParseSeed(vm["seed"].as<std::string>());
  if (!seed.ok()) return UsageError("dataset", seed.status().message());
  options.first_seed = *seed;
  const std::string segment = vm["segment"].as<std::string>();
  if (segment == "motion") options.segment = pipeline::ActionDatasetOptions::Segment::kMotion;
  else if (segment != "action-window")
    return UsageError("dataset", "--segment '" + segment + "' is not action-window or motion");
  options.threads = vm["threads"].as<int>();
  if (options.threads < 1 || options.threads > 64) return UsageError("dataset", "--threads must be in [1, 64]");
  Result<std::shared_ptr<const perception::BuiltinClassifier>> classifier = pipeline::LoadOrTrainBuiltinClassifier(
      BuiltinClassifierPath(DefaultDataDir()), options.perceiver.segmenter);
  if (!classifier.ok()) {
    std::cerr << "anchord dataset: " << classifier.status().message() << "\n";
    return kExitFailure;
  }
  options.classifier = *classifier;
  options.on_scenario = [](int i, int n, const std::string& name, std::uint64_t s, bool kept) {
    std::cerr << "scenario " << i + 1 << "/" << n << ": " << name << " seed " << s
              << (kept ? "" : ": no anchor pair on its objects, left out") << std::endl;
  };
  Result<std::vector<pipeline::ActionEpisode>> episodes = pipeline::BuildActionDataset(options);
  if (!episodes.ok()) {
    std::cerr << "anchord dataset: " << episodes.status().message() << "\n";
    return kExitFailure;
  }
  const Status saved = pipeline::SaveActionDataset(*episodes, vm["out"].as<std::string>());
  if (!saved.ok()) {
    std::cerr << "anchord dataset: " << saved.message() << "\n";
    return kExitFailure;
  }
  std::cerr << episodes->size() << " episodes written to " << vm["out"].as<std::string>() << "\n";
  return kExitOk;
}

}  // namespace anchoring::cli
