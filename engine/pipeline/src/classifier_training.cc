#include "anchoring/pipeline/classifier_training.h"

#include <map>

#include "anchoring/core/ground_truth.h"
#include "anchoring/core/log.h"
#include "anchoring/perception/description.h"
#include "anchoring/sim/scenario.h"
#include "anchoring/sim/sim_source.h"

namespace anchoring::pipeline {

Result<ClassifierData> SimulatedClassifierData(const ClassifierDataOptions& options) {
  ClassifierData data;
  data.categories = sim::Categories();
  data.categories.push_back("hand");
  std::map<std::string, int> index;
  for (std::size_t i = 0; i < data.categories.size(); ++i) index[data.categories[i]] = static_cast<int>(i);
  const int hand = index["hand"];

  perception::Segmenter segmenter(options.segmenter);
  sim::Renderer renderer;
  const std::vector<std::string>& names = sim::ScenarioNames();
  for (int s = 0; s < options.scenarios; ++s) {
    ANCHORING_ASSIGN_OR_RETURN(sim::Scenario scenario,
                               sim::Scenario::Make(names[s % names.size()], options.first_seed + s));
    const int frames = scenario.FrameCount(30.0);
    for (int k = 0; k < options.frames_per_scenario; ++k) {
      const int frame_index = static_cast<int>((k + 0.5) / options.frames_per_scenario * frames);
      const Frame frame = sim::RenderScenarioFrame(scenario, frame_index, 30.0, renderer);
      ANCHORING_ASSIGN_OR_RETURN(perception::Segmentation seg, segmenter.Segment(frame));
      const std::vector<Percept> percepts = perception::Describe(frame, seg);
      const std::vector<perception::ClusterAppearance> looks = perception::DescribeAppearances(frame, seg, percepts);
      std::map<int, std::string> category_of;
      for (const ObjectTruth& o : frame.truth->objects) category_of[o.object_id] = o.category;
      for (std::size_t c = 0; c < seg.clusters.size(); ++c) {
        std::map<int, int> votes;
        for (int pixel : seg.clusters[c]) ++votes[frame.truth->labels[pixel]];
        const auto best = std::max_element(votes.begin(), votes.end(),
                                           [](const auto& a, const auto& b) { return a.second < b.second; });
        if (best->second < options.min_purity * seg.clusters[c].size()) continue;
        int label = -1;
        if (best->first == FrameTruth::kOccluderLabel) {
          label = hand;
        } else if (const auto it = category_of.find(best->first); it != category_of.end()) {
          label = index.count(it->second) ? index[it->second] : -1;
        }
        if (label < 0) continue;  // the table or background
        data.samples.push_back({perception::BuiltinFeatures(percepts[c], looks[c].histogram), label});
      }
    }
  }
  return data;
}

Result<std::shared_ptr<const perception::BuiltinClassifier>> LoadOrTrainBuiltinClassifier(
    const std::filesystem::path& path, const perception::SegmenterOptions& segmenter) {
  Result<perception::BuiltinModel> loaded = perception::LoadBuiltinModel(path);
  if (loaded.ok()) return std::make_shared<const perception::BuiltinClassifier>(std::move(loaded).value());
  if (loaded.status().code() != StatusCode::kNotFound)
    LOG_WARNING << "retraining the built-in classifier: " << loaded.status().message();
  LOG_INFO << "training the built-in classifier on the simulated kitchen (once; cached at " << path.string() << ")";
  const auto start = std::chrono::steady_clock::now();
  ClassifierDataOptions options;
  options.segmenter = segmenter;
  ANCHORING_ASSIGN_OR_RETURN(ClassifierData data, SimulatedClassifierData(options));
  perception::BuiltinTrainReport report;
  ANCHORING_ASSIGN_OR_RETURN(perception::BuiltinModel model,
                             perception::TrainBuiltinModel(data.samples, data.categories, {}, &report));
  LOG_INFO << "built-in classifier: " << data.samples.size() << " clusters, validation accuracy "
           << report.validation_accuracy << ", temperature " << report.temperature << ", "
           << std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() << " s";
  std::error_code ec;
  std::filesystem::create_directories(path.parent_path(), ec);
  if (Status saved = perception::SaveBuiltinModel(model, path); !saved.ok())
    LOG_WARNING << "cannot cache the classifier: " << saved.message();
  return std::make_shared<const perception::BuiltinClassifier>(std::move(model));
}

}  // namespace anchoring::pipeline
