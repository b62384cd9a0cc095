// anchord evaluate real-actions --take DIR --truth FILE --model-files A[,B...]:
// the trained action models (anchord train, or the built-in one) on the real
// stir and pour segments of a KIT bimacs take (pipeline/real_actions.h). For
// each segment and model: the action after averaging (the paper's §4.3), its
// mean probability, and the share of samples given to each class. Markdown,
// or one JSON object with --json.
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "anchoring/learning/model.h"
#include "anchoring/pipeline/action_model_training.h"
#include "anchoring/pipeline/classifier_training.h"
#include "anchoring/pipeline/real_actions.h"
#include "config.h"
#include "commands.h"
#include "learning_commands.h"

namespace anchoring::cli {

int RunRealActionsEvaluation(const po::variables_map& vm) {
  if (!vm.count("take") || !vm.count("truth") || !vm.count("model-files"))
    return UsageError("evaluate", "real-actions needs --take DIR (3d_objects), --truth FILE and --model-files A[,B]");
  std::vector<std::string> files;
  {
    std::stringstream list(vm["model-files"].as<std::string>());
    for (std::string f; std::getline(list, f, ',');)
      if (!f.empty()) files.push_back(f);
  }
  if (files.empty()) return UsageError("evaluate", "--model-files is empty");
  std::vector<std::pair<std::string, learning::LoadedModel>> models;
  for (const std::string& f : files) {
    Result<learning::LoadedModel> m = learning::LoadModel(f);
    if (!m.ok()) {
      std::cerr << "anchord evaluate: " << m.status().message() << "\n";
      return kExitFailure;
    }
    models.emplace_back(f, std::move(m).value());
  }
  Result<std::vector<pipeline::RealSegment>> segments =
      pipeline::BimacsActionSegments(vm["take"].as<std::string>(), vm["truth"].as<std::string>());
  if (!segments.ok()) {
    std::cerr << "anchord evaluate: " << segments.status().message() << "\n";
    return kExitFailure;
  }
  nlohmann::ordered_json results = nlohmann::ordered_json::array();
  std::ostringstream table;
  table << "| segment | frames | anchors | model | averaged prediction | p | share of samples |\n"
        << "|---|---|---|---|---|---|---|\n";
  int right = 0, total = 0;
  for (const pipeline::RealSegment& s : *segments) {
    for (const auto& [file, m] : models) {
      Result<Eigen::MatrixXf> x = learning::Features(s.trajectory, m.preprocessing);
      if (!x.ok()) {
        std::cerr << "anchord evaluate: " << s.action << " segment: " << x.status().message() << "\n";
        return kExitFailure;
      }
      const Eigen::MatrixXf p = m.model->Predict(learning::Normalise(*x, m.preprocessing));
      const Eigen::VectorXf mean = p.colwise().mean().transpose();
      Eigen::Index best = 0;
      mean.maxCoeff(&best);
      std::vector<int> votes(m.classes.size(), 0);
      for (Eigen::Index r = 0; r < p.rows(); ++r) {
        Eigen::Index c = 0;
        p.row(r).maxCoeff(&c);
        ++votes[c];
      }
      const std::string predicted = m.classes[best];
      right += predicted == s.action;
      ++total;
      nlohmann::ordered_json share = nlohmann::ordered_json::object();
      std::ostringstream shares;
      for (std::size_t c = 0; c < m.classes.size(); ++c) {
        const double f = static_cast<double>(votes[c]) / p.rows();
        share[m.classes[c]] = f;
        if (votes[c] > 0) {
          char buf[48];
          std::snprintf(buf, sizeof buf, "%s%s %.0f%%", shares.tellp() > 0 ? ", " : "", m.classes[c].c_str(), 100 * f);
          shares << buf;
        }
      }
      results.push_back({{"action", s.action}, {"hand", s.hand}, {"first_frame", s.first_frame},
                         {"end_frame", s.end_frame}, {"anchors", {s.anchor_a, s.anchor_b}},
                         {"model", file}, {"kind", m.model->kind()}, {"samples", p.rows()},
                         {"predicted", predicted}, {"probability", mean(best)}, {"share", share}});
      char row[256];
      std::snprintf(row, sizeof row, "| %s (%s) | %d-%d | %s + %s | %s | %s | %.2f | %s |\n", s.action.c_str(),
                    s.hand.c_str(), s.first_frame, s.end_frame, s.anchor_a.c_str(), s.anchor_b.c_str(),
                    m.model->kind().c_str(), predicted.c_str(), mean(best), shares.str().c_str());
      table << row;
    }
  }
  if (vm.count("json")) {
    std::cout << nlohmann::ordered_json{{"evaluate", "real-actions"}, {"segments", results},
                                        {"correct", right}, {"predictions", total}}
                     .dump()
              << "\n";
  } else {
    std::cout << table.str() << "\n" << right << " of " << total << " averaged predictions name the true action.\n";
  }
  return kExitOk;
}

}  // namespace anchoring::cli

namespace anchoring::cli {

Result<std::shared_ptr<const learning::LoadedModel>> LoadActionModel(
    const po::variables_map& vm, std::shared_ptr<const perception::Classifier> classifier, const std::string& data_dir) {
  if (vm.count("model-files")) {
    ANCHORING_ASSIGN_OR_RETURN(learning::LoadedModel m, learning::LoadModel(vm["model-files"].as<std::string>()));
    return std::make_shared<const learning::LoadedModel>(std::move(m));
  }
  pipeline::BuiltinActionModelOptions builtin;
  builtin.dataset.classifier = std::move(classifier);
  builtin.progress = [](const std::string& line) { std::cerr << line << "\n"; };
  // Learnt from the trajectories of the filter the evaluation runs.
  const std::string tracker = vm.count("tracker") ? vm["tracker"].as<std::string>() : "annealed";
  ANCHORING_RETURN_IF_ERROR(TrackerNamed(tracker, &builtin.dataset.perceiver.tracker));
  return pipeline::LoadOrTrainBuiltinActionModel(BuiltinActionModelPath(data_dir, tracker), builtin);
}

// anchord evaluate online-actions [--scenarios N] [--seed S] [--model-files M]:
// online recognition as the daemon runs it, on N simulated scenarios
// (cycling pour, stir, put, grate, slice; seeds S, S + 1, ... per action),
// scored against the scenario's action (pipeline::EvaluateOnlineRecognition).
// The model is the built-in one (cached in the data directory; its
// scenarios start at seed 1001, unseen here) unless --model-files names one.
int RunOnlineActionsEvaluation(const po::variables_map& vm) {
  int scenarios = 0;
  pipeline::ActionDatasetOptions options;
  if (const std::optional<int> bad = ScenariosAndSeed(vm, 10000, "", &scenarios, &options.first_seed)) return *bad;
  const std::string data_dir = DefaultDataDir();
  options.threads = kEvaluationThreads;
  if (const std::optional<int> bad = TrackerFromFlag("evaluate", vm, &options.perceiver.tracker)) return *bad;
  options.counts.clear();
  for (int i = 0; i < scenarios; ++i) ++options.counts[pipeline::ActionClasses()[i % 5]];
  Result<std::shared_ptr<const perception::BuiltinClassifier>> classifier =
      pipeline::LoadOrTrainBuiltinClassifier(BuiltinClassifierPath(data_dir), options.perceiver.segmenter);
  if (!classifier.ok()) {
    std::cerr << "anchord evaluate: " << classifier.status().message() << "\n";
    return kExitFailure;
  }
  options.classifier = *classifier;
  Result<std::shared_ptr<const learning::LoadedModel>> loaded = LoadActionModel(vm, *classifier, data_dir);
  if (!loaded.ok()) {
    std::cerr << "anchord evaluate: " << loaded.status().message() << "\n";
    return kExitFailure;
  }
  const std::shared_ptr<const learning::LoadedModel> model = *loaded;
  options.on_scenario = [](int i, int n, const std::string& name, std::uint64_t s, bool recognised) {
    std::cerr << "\r[" << i + 1 << "/" << n << "] " << name << " seed " << s << (recognised ? "" : " (pair not recognised)")
              << "          " << std::flush;
  };
  Result<std::vector<pipeline::OnlineRecognitionResult>> results = pipeline::EvaluateOnlineRecognition(options, model);
  std::cerr << "\n";
  if (!results.ok()) {
    std::cerr << "anchord evaluate: " << results.status().message() << "\n";
    return kExitFailure;
  }
  int with_truth = 0, recognised = 0, correct = 0, pairs = 0;
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  std::ostringstream md;
  md << "| scenario | seed | true pair | recognised as | p | samples | pairs started |\n|---|---|---|---|---|---|---|\n";
  for (const pipeline::OnlineRecognitionResult& r : *results) {
    with_truth += r.truth_pair;
    recognised += r.recognised;
    correct += r.recognised && r.predicted == r.scenario;
    pairs += r.pairs;
    list.push_back({{"scenario", r.scenario}, {"seed", r.seed}, {"truth_pair", r.truth_pair},
                    {"anchors", {r.anchor_a, r.anchor_b}}, {"recognised", r.recognised},
                    {"predicted", r.predicted}, {"probability", r.probability}, {"samples", r.samples},
                    {"pairs", r.pairs}});
    char row[256];
    std::snprintf(row, sizeof row, "| %s | %llu | %s | %s | %.2f | %d | %d |\n", r.scenario.c_str(),
                  static_cast<unsigned long long>(r.seed),
                  r.truth_pair ? (r.anchor_a + " + " + r.anchor_b).c_str() : "(no two anchors)",
                  r.recognised ? r.predicted.c_str() : "(not paired)", r.probability, r.samples, r.pairs);
    md << row;
  }
  const int n = static_cast<int>(results->size());
  if (vm.count("json")) {
    std::cout << nlohmann::ordered_json{{"evaluate", "online-actions"}, {"model", model->model->kind()},
                                        {"tracker", vm["tracker"].as<std::string>()}, {"scenarios", n},
                                        {"with_true_pair", with_truth}, {"recognised", recognised},
                                        {"correct", correct}, {"pairs_per_scenario", n ? double(pairs) / n : 0.0},
                                        {"results", list}}
                     .dump()
              << "\n";
  } else {
    std::cout << md.str() << "\n"
              << correct << " of " << n << " scenarios recognised with their true action (" << recognised
              << " had their true pair recognised, " << with_truth << " had it anchored); "
              << (n ? double(pairs) / n : 0.0) << " pairs started per scenario.\n";
  }
  return kExitOk;
}

}  // namespace anchoring::cli
