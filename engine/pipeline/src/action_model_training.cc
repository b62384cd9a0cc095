#include "anchoring/pipeline/action_model_training.h"

#include <chrono>
#include <cstdio>

#include "anchoring/learning/experiment.h"

namespace anchoring::pipeline {

Result<std::shared_ptr<const learning::LoadedModel>> LoadOrTrainBuiltinActionModel(
    const std::filesystem::path& path, const BuiltinActionModelOptions& options) {
  auto say = [&](const std::string& line) {
    if (options.progress) options.progress(line);
  };
  if (std::filesystem::exists(path)) {
    Result<learning::LoadedModel> loaded = learning::LoadModel(path);
    if (loaded.ok()) return std::make_shared<const learning::LoadedModel>(std::move(loaded).value());
    say("action model " + path.string() + " is unreadable (" + loaded.status().message() + "); training it again");
  }
  const auto started = std::chrono::steady_clock::now();
  auto elapsed = [&] { return std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count(); };
  ActionDatasetOptions dataset = options.dataset;
  auto on_scenario = dataset.on_scenario;
  dataset.on_scenario = [&](int index, int count, const std::string& scenario, std::uint64_t seed, bool kept) {
    if (on_scenario) on_scenario(index, count, scenario, seed, kept);
    char line[160];
    std::snprintf(line, sizeof line, "action model: scenario %s seed %llu %s (%.0f s)", scenario.c_str(),
                  static_cast<unsigned long long>(seed), kept ? "kept" : "left out", elapsed());
    say(line);
  };
  say("action model: building the data set from the simulated kitchen (about 4 min at first start)");
  ANCHORING_ASSIGN_OR_RETURN(std::vector<ActionEpisode> episodes, BuildActionDataset(dataset));
  std::filesystem::path data_path = path;
  data_path.replace_extension(".dataset.json");
  std::error_code ec;
  std::filesystem::create_directories(path.parent_path(), ec);
  if (Status s = SaveActionDataset(episodes, data_path); !s.ok()) say("action model: " + s.message());
  ANCHORING_ASSIGN_OR_RETURN(std::vector<learning::LabelledTrajectory> labelled, Labelled(episodes));
  learning::ProtocolOptions protocol;
  protocol.signals = options.signals;
  protocol.split = learning::Split::kRandom;
  ANCHORING_ASSIGN_OR_RETURN(learning::PreparedData data, learning::Prepare(labelled, protocol));
  ANCHORING_ASSIGN_OR_RETURN(std::unique_ptr<learning::ActionModel> model, learning::MakeModel(options.kind));
  learning::FitOptions fit;
  fit.stop = dataset.stop;
  const int classes = static_cast<int>(ActionClasses().size());
  say("action model: fitting " + options.kind + " on " + std::to_string(episodes.size()) + " episodes");
  ANCHORING_RETURN_IF_ERROR(model->Fit(data.train, data.validation, classes, fit));
  const learning::Scores scores = learning::Score(*model, data.test, classes);
  ANCHORING_RETURN_IF_ERROR(learning::SaveModel(*model, ActionClasses(), data.preprocessing, path));
  char line[200];
  std::snprintf(line, sizeof line,
                "action model: %s saved to %s after %.0f s; test %.1f%% per sample (random split)",
                options.kind.c_str(), path.c_str(), elapsed(), 100 * scores.per_sample_accuracy);
  say(line);
  auto out = std::make_shared<learning::LoadedModel>();
  out->model = std::move(model);
  out->classes = ActionClasses();
  out->preprocessing = data.preprocessing;
  return std::shared_ptr<const learning::LoadedModel>(std::move(out));
}

}  // namespace anchoring::pipeline
