#include "anchoring/pipeline/action_model_training.h"

#include <chrono>
#include <cstdio>

#include "anchoring/learning/experiment.h"
#include "anchoring/pipeline/training_jobs.h"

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
  int episodes_wanted = 0;
  for (const auto& [action, count] : dataset.counts) episodes_wanted += count;
  say("action model: building the data set for " + path.string() + " from the simulated kitchen, " +
      std::to_string(episodes_wanted) + " episodes (once; one line per scenario below)");
  ANCHORING_ASSIGN_OR_RETURN(std::vector<ActionEpisode> episodes, BuildActionDataset(dataset));
  std::filesystem::path data_path = path;
  data_path.replace_extension(".dataset.json");
  std::error_code ec;
  std::filesystem::create_directories(path.parent_path(), ec);
  if (Status s = SaveActionDataset(episodes, data_path); !s.ok()) say("action model: " + s.message());
  TrainingData data;
  ANCHORING_ASSIGN_OR_RETURN(data.episodes, Labelled(episodes));
  data.classes = ActionClasses();
  data.builtin = static_cast<int>(data.episodes.size());
  TrainRequest request;
  request.kind = options.kind;
  request.signals = options.signals;
  request.late_starts = options.late_starts;
  say("action model: fitting " + options.kind + " on " + std::to_string(episodes.size()) + " episodes");
  ANCHORING_ASSIGN_OR_RETURN(FittedActionModel fitted, FitActionModel(data, request, {}, dataset.stop));
  ANCHORING_RETURN_IF_ERROR(learning::SaveModel(*fitted.model->model, fitted.model->classes,
                                                fitted.model->preprocessing, path, fitted.model->participants));
  char line[200];
  std::snprintf(line, sizeof line,
                "action model: %s saved to %s after %.0f s; test %.1f%% per sample (random split)",
                options.kind.c_str(), path.c_str(), elapsed(), 100 * fitted.test_accuracy);
  say(line);
  return fitted.model;
}

}  // namespace anchoring::pipeline
