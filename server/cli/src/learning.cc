// anchord train and anchord evaluate learning (paper §4.1-4.3), over a data
// set from `anchord dataset build`:
//
//   train     --data FILE --model hmm|crbm|lstm [--signals pos+vel]
//             [--split random|by-scenario] --out MODEL: prepares the data
//             (learning::Prepare: rotations, 80/10/10, swapped anchors,
//             normalisation), fits on the training part with early stopping
//             on the validation part, saves the model (with its
//             preprocessing), and prints its test scores.
//   evaluate learning --data FILE [--models hmm,crbm,lstm] [--signals all]
//             [--splits random,by-scenario]: Table 1 (per-sample accuracy per
//             model and input), Figure 9A (accuracy against the percent of
//             the action) and Table 2 (confusion after action averaging) for
//             pos+vel, for each split. Markdown, or one JSON object (--json).
//
// Both show a progress bar on stderr: epoch, loss, validation accuracy, ETA.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "anchoring/learning/experiment.h"
#include "anchoring/learning/model.h"
#include "anchoring/pipeline/action_dataset.h"
#include "commands.h"
#include "config.h"
#include "learning_commands.h"

namespace anchoring::cli {

const std::vector<std::string>& ActionClasses() { return pipeline::ActionClasses(); }

Result<std::vector<learning::LabelledTrajectory>> LoadLabelled(const std::string& path) {
  Result<std::vector<pipeline::ActionEpisode>> episodes = pipeline::LoadActionDataset(path);
  if (!episodes.ok()) return episodes.status();
  Result<std::vector<learning::LabelledTrajectory>> labelled = pipeline::Labelled(*episodes);
  if (!labelled.ok()) return DataLossError("dataset: " + path + ": " + labelled.status().message());
  return labelled;
}

namespace {

std::string Duration(double seconds) {
  const int s = static_cast<int>(std::lround(seconds));
  char buf[32];
  if (s >= 60) std::snprintf(buf, sizeof buf, "%dm%02ds", s / 60, s % 60);
  else std::snprintf(buf, sizeof buf, "%ds", s);
  return buf;
}

}  // namespace

std::function<void(const learning::EpochReport&)> ProgressBar(const std::string& label) {
  return [label](const learning::EpochReport& r) {
    const double per = r.epoch > 0 ? r.seconds / r.epoch : 0;
    const int width = 20;
    const int filled = r.max_epochs > 0 ? std::min(width, width * r.epoch / r.max_epochs) : 0;
    char buf[160];
    std::snprintf(buf, sizeof buf, "\r%s [%s%s] epoch %d/%d loss %.4f val %.3f ETA <= %s   ", label.c_str(),
                  std::string(filled, '#').c_str(), std::string(width - filled, '.').c_str(), r.epoch, r.max_epochs,
                  r.loss, r.validation_accuracy, Duration(per * std::max(0, r.max_epochs - r.epoch)).c_str());
    std::cerr << buf << std::flush;
  };
}

Result<TrainedRun> TrainOne(const std::vector<learning::LabelledTrajectory>& episodes, const std::string& kind,
                            const learning::ProtocolOptions& protocol, int max_epochs,
                            const learning::ModelSize& size) {
  Result<learning::PreparedData> data = learning::Prepare(episodes, protocol);
  if (!data.ok()) return data.status();
  Result<std::unique_ptr<learning::ActionModel>> model = learning::MakeModel(kind, size);
  if (!model.ok()) return model.status();
  learning::FitOptions fit;
  fit.seed = protocol.seed;
  if (max_epochs > 0) fit.max_epochs = max_epochs;
  fit.on_epoch = ProgressBar(kind + " " + learning::SignalsName(protocol.signals) + " " +
                             learning::SplitName(protocol.split));
  const auto start = std::chrono::steady_clock::now();
  const Status fitted = (*model)->Fit(data->train, data->validation, static_cast<int>(ActionClasses().size()), fit);
  std::cerr << "\n";
  if (!fitted.ok()) return fitted;
  TrainedRun run;
  run.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  run.scores = learning::Score(**model, data->test, static_cast<int>(ActionClasses().size()));
  run.validation = learning::Score(**model, data->validation, static_cast<int>(ActionClasses().size()));
  run.preprocessing = data->preprocessing;
  run.model = std::move(model).value();
  return run;
}

po::options_description TrainFlags() {
  po::options_description d;
  d.add_options()
      ("data", po::value<std::string>(), "the data set (anchord dataset build)")
      ("model", po::value<std::string>()->default_value("lstm"), "hmm, crbm or lstm")
      ("signals", po::value<std::string>()->default_value("pos+vel"), "pos, vel, acc, pos+vel or pos+vel+acc")
      ("split", po::value<std::string>()->default_value("random"), "random (the paper's) or by-scenario")
      ("seed", po::value<std::string>()->default_value("1"), "seed of the split and of the model")
      ("max-epochs", po::value<int>()->default_value(0), "0: the model's own default")
      ("components", po::value<int>()->default_value(0), "hmm: GMM components (0: chosen on validation from 10-200)")
      ("hidden", po::value<int>()->default_value(0), "crbm, lstm: hidden units (0: the default, 500 and 50)")
      ("order", po::value<int>()->default_value(0), "crbm: past samples (0: the default, 10)")
      ("late-starts", po::value<std::string>()->default_value(""),
       "training copies also cut to start this share of the way into their episode, comma-separated (the built-in "
       "model's: 0.25,0.5)")
      ("out", po::value<std::string>(), "the model file to write")
      ("json", "print the scores as one JSON object");
  return d;
}

Result<learning::ProtocolOptions> ParseProtocol(const std::string& signals, const std::string& split,
                                                const std::string& seed) {
  learning::ProtocolOptions p;
  Result<learning::Signals> s = learning::ParseSignals(signals);
  if (!s.ok()) return s.status();
  p.signals = *s;
  if (split == "random") p.split = learning::Split::kRandom;
  else if (split == "by-scenario") p.split = learning::Split::kByScenario;
  else return InvalidArgumentError("split: '" + split + "' is not random or by-scenario");
  Result<std::uint64_t> sd = ParseSeed(seed);
  if (!sd.ok()) return sd.status();
  p.seed = *sd;
  return p;
}

nlohmann::ordered_json ScoresJson(const learning::Scores& s) {
  nlohmann::ordered_json confusion = nlohmann::ordered_json::array();
  for (int r = 0; r < s.averaged_confusion.rows(); ++r) {
    std::vector<int> row;
    for (int c = 0; c < s.averaged_confusion.cols(); ++c) row.push_back(s.averaged_confusion(r, c));
    confusion.push_back(row);
  }
  return {{"per_sample_accuracy", s.per_sample_accuracy}, {"averaged_accuracy", s.averaged_accuracy},
          {"accuracy_by_percent", s.accuracy_by_percent}, {"averaged_confusion", confusion},
          {"samples", s.samples}, {"actions", s.actions}};
}

std::string ConfusionTable(const learning::Scores& s) {
  std::ostringstream out;
  const std::vector<std::string>& c = ActionClasses();
  out << "| truth \\ predicted |";
  for (const std::string& n : c) out << " " << n << " |";
  out << "\n|---|";
  for (std::size_t i = 0; i < c.size(); ++i) out << "---|";
  out << "\n";
  for (std::size_t r = 0; r < c.size(); ++r) {
    out << "| " << c[r] << " |";
    for (std::size_t k = 0; k < c.size(); ++k) out << " " << s.averaged_confusion(r, k) << " |";
    out << "\n";
  }
  char buf[96];
  std::snprintf(buf, sizeof buf, "\nAveraged accuracy %.2f%% (%lld/%lld actions).\n", 100 * s.averaged_accuracy,
                static_cast<long long>(std::lround(s.averaged_accuracy * s.actions)), static_cast<long long>(s.actions));
  out << buf;
  return out.str();
}

int RunTrain(const po::variables_map& vm) {
  if (!vm.count("data")) return UsageError("train", "--data FILE is required (anchord dataset build --out FILE)");
  if (!vm.count("out")) return UsageError("train", "--out MODEL is required");
  Result<learning::ProtocolOptions> protocol =
      ParseProtocol(vm["signals"].as<std::string>(), vm["split"].as<std::string>(), vm["seed"].as<std::string>());
  if (!protocol.ok()) return UsageError("train", protocol.status().message());
  {
    std::stringstream list(vm["late-starts"].as<std::string>());
    for (std::string item; std::getline(list, item, ',');) {
      char* end = nullptr;
      const double share = std::strtod(item.c_str(), &end);
      if (item.empty() || end != item.c_str() + item.size() || !(share > 0 && share < 1))
        return UsageError("train", "--late-starts: '" + item + "' is not a share in (0, 1)");
      protocol->late_starts.push_back(share);
    }
  }
  const int max_epochs = vm["max-epochs"].as<int>();
  if (max_epochs < 0 || max_epochs > 100000) return UsageError("train", "--max-epochs must be in [0, 100000]");
  const std::string kind = vm["model"].as<std::string>();
  if (kind != "hmm" && kind != "crbm" && kind != "lstm")
    return UsageError("train", "--model '" + kind + "' is not hmm, crbm or lstm");
  Result<std::vector<learning::LabelledTrajectory>> episodes = LoadLabelled(vm["data"].as<std::string>());
  if (!episodes.ok()) {
    std::cerr << "anchord train: " << episodes.status().message() << "\n";
    return kExitFailure;
  }
  const learning::ModelSize size{vm["components"].as<int>(), vm["hidden"].as<int>(), vm["order"].as<int>()};
  if (Result<std::unique_ptr<learning::ActionModel>> m = learning::MakeModel(kind, size); !m.ok())
    return UsageError("train", m.status().message());
  Result<TrainedRun> run = TrainOne(*episodes, kind, *protocol, max_epochs, size);
  if (!run.ok()) {
    std::cerr << "anchord train: " << run.status().message() << "\n";
    return kExitFailure;
  }
  const Status saved = learning::SaveModel(*run->model, ActionClasses(), run->preprocessing, vm["out"].as<std::string>(),
                                           learning::CountParticipants(*episodes, ActionClasses()));
  if (!saved.ok()) {
    std::cerr << "anchord train: " << saved.message() << "\n";
    return kExitFailure;
  }
  if (vm.count("json")) {
    nlohmann::ordered_json j = {{"model", kind}, {"signals", learning::SignalsName(protocol->signals)},
                                {"split", learning::SplitName(protocol->split)}, {"seconds", run->seconds},
                                {"out", vm["out"].as<std::string>()}};
    j.update(ScoresJson(run->scores));
    std::cout << j.dump() << "\n";
  } else {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%s on %s (%s split): %.2f%% per sample, %.2f%% after averaging; fitted in %s\n\n",
                  kind.c_str(), learning::SignalsName(protocol->signals), learning::SplitName(protocol->split),
                  100 * run->scores.per_sample_accuracy, 100 * run->scores.averaged_accuracy,
                  Duration(run->seconds).c_str());
    std::cout << buf << ConfusionTable(run->scores);
  }
  return kExitOk;
}

int RunLearningEvaluation(const po::variables_map& vm) {
  if (!vm.count("data")) return UsageError("evaluate", "--data FILE is required (anchord dataset build --out FILE)");
  auto split_list = [](const std::string& text) {
    std::vector<std::string> out;
    std::stringstream in(text);
    for (std::string item; std::getline(in, item, ',');)
      if (!item.empty()) out.push_back(item);
    return out;
  };
  std::vector<std::string> models = split_list(vm["models"].as<std::string>());
  for (const std::string& m : models)
    if (m != "hmm" && m != "crbm" && m != "lstm") return UsageError("evaluate", "--models: '" + m + "' is not hmm, crbm or lstm");
  std::vector<std::string> signals = split_list(vm["signals"].as<std::string>());
  if (signals.size() == 1 && signals[0] == "all") signals = {"pos", "vel", "acc", "pos+vel", "pos+vel+acc"};
  const std::vector<std::string> splits = split_list(vm["splits"].as<std::string>());
  const int max_epochs = vm["max-epochs"].as<int>();
  if (max_epochs < 0 || max_epochs > 100000) return UsageError("evaluate", "--max-epochs must be in [0, 100000]");
  for (const std::string& sig : signals)
    for (const std::string& sp : splits)
      if (Result<learning::ProtocolOptions> p = ParseProtocol(sig, sp, vm["seed"].as<std::string>()); !p.ok())
        return UsageError("evaluate", p.status().message());
  Result<std::vector<learning::LabelledTrajectory>> episodes = LoadLabelled(vm["data"].as<std::string>());
  if (!episodes.ok()) {
    std::cerr << "anchord evaluate: " << episodes.status().message() << "\n";
    return kExitFailure;
  }
  nlohmann::ordered_json json_out = {{"evaluate", "learning"}, {"episodes", episodes->size()}};
  std::ostringstream md;
  for (const std::string& sp : splits) {
    std::map<std::string, std::map<std::string, learning::Scores>> table;  // signals -> model -> scores
    std::map<std::string, std::map<std::string, double>> seconds;
    for (const std::string& sig : signals)
      for (const std::string& m : models) {
        const learning::ProtocolOptions p = *ParseProtocol(sig, sp, vm["seed"].as<std::string>());
        Result<TrainedRun> run = TrainOne(*episodes, m, p, max_epochs);
        if (!run.ok()) {
          std::cerr << "anchord evaluate: " << m << " " << sig << " " << sp << ": " << run.status().message() << "\n";
          return kExitFailure;
        }
        table[sig][m] = run->scores;
        seconds[sig][m] = run->seconds;
      }
    nlohmann::ordered_json split_json = nlohmann::ordered_json::object();
    md << "## " << sp << " split\n\nTable 1: per-sample test accuracy (%)\n\n| input |";
    for (const std::string& m : models) md << " " << m << " |";
    md << "\n|---|";
    for (std::size_t i = 0; i < models.size(); ++i) md << "---|";
    md << "\n";
    for (const std::string& sig : signals) {
      md << "| " << sig << " |";
      for (const std::string& m : models) {
        char buf[32];
        std::snprintf(buf, sizeof buf, " %.2f |", 100 * table[sig][m].per_sample_accuracy);
        md << buf;
        nlohmann::ordered_json cell = ScoresJson(table[sig][m]);
        cell["seconds"] = seconds[sig][m];
        split_json[sig][m] = cell;
      }
      md << "\n";
    }
    const std::string main_signals = table.count("pos+vel") ? "pos+vel" : signals.front();
    md << "\nFigure 9A: per-sample accuracy (%) against the percent of the action done (" << main_signals << ")\n\n"
       << "| model | 0-10 | 10-20 | 20-30 | 30-40 | 40-50 | 50-60 | 60-70 | 70-80 | 80-90 | 90-100 |\n"
       << "|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const std::string& m : models) {
      md << "| " << m << " |";
      for (double a : table[main_signals][m].accuracy_by_percent) {
        char buf[16];
        std::snprintf(buf, sizeof buf, " %.1f |", 100 * a);
        md << buf;
      }
      md << "\n";
    }
    for (const std::string& m : models)
      md << "\nTable 2 (" << m << ", " << main_signals << "): confusion after action averaging\n\n"
         << ConfusionTable(table[main_signals][m]);
    md << "\n";
    json_out[sp] = split_json;
  }
  if (vm.count("json")) std::cout << json_out.dump() << "\n";
  else std::cout << md.str();
  return kExitOk;
}

}  // namespace anchoring::cli

namespace anchoring::cli {

// anchord evaluate complexity: the paper's Figure 7, per-sample accuracy
// against each model's size, pos+vel, one fit per size: HMM GMM components,
// cRBM hidden units (order 10) and order (500 hidden), LSTM hidden units.
int RunComplexityEvaluation(const po::variables_map& vm) {
  if (!vm.count("data")) return UsageError("evaluate", "--data FILE is required (anchord dataset build --out FILE)");
  std::vector<std::string> models;
  {
    std::stringstream in(vm["models"].as<std::string>());
    for (std::string m; std::getline(in, m, ',');) {
      if (m.empty()) continue;
      if (m != "hmm" && m != "crbm" && m != "lstm")
        return UsageError("evaluate", "--models: '" + m + "' is not hmm, crbm or lstm");
      models.push_back(m);
    }
  }
  const std::string split = vm["splits"].as<std::string>() == "random,by-scenario" ? "random" : vm["splits"].as<std::string>();
  Result<learning::ProtocolOptions> protocol = ParseProtocol("pos+vel", split, vm["seed"].as<std::string>());
  if (!protocol.ok()) return UsageError("evaluate", protocol.status().message() + " (complexity takes one split)");
  const int max_epochs = vm["max-epochs"].as<int>();
  if (max_epochs < 0 || max_epochs > 100000) return UsageError("evaluate", "--max-epochs must be in [0, 100000]");
  Result<std::vector<learning::LabelledTrajectory>> episodes = LoadLabelled(vm["data"].as<std::string>());
  if (!episodes.ok()) {
    std::cerr << "anchord evaluate: " << episodes.status().message() << "\n";
    return kExitFailure;
  }
  struct Point {
    std::string model, parameter;
    int value;
    learning::ModelSize size;
  };
  std::vector<Point> points;
  for (const std::string& m : models) {
    if (m == "hmm")
      for (int k : {10, 30, 50, 70, 150, 200}) points.push_back({m, "components", k, {k, 0, 0}});
    if (m == "crbm") {
      for (int h : {50, 100, 250, 500, 1000}) points.push_back({m, "hidden", h, {0, h, 10}});
      for (int n : {5, 15, 20}) points.push_back({m, "order", n, {0, 500, n}});  // order 10 is the hidden sweep's 500
    }
    if (m == "lstm")
      for (int h : {10, 25, 50, 75, 100}) points.push_back({m, "hidden", h, {0, h, 0}});
  }
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  std::ostringstream md;
  md << "Figure 7: per-sample accuracy (%) against model size, pos+vel, " << split << " split\n\n"
     << "| model | parameter | value | validation | test | fit |\n|---|---|---|---|---|---|\n";
  for (const Point& p : points) {
    Result<TrainedRun> run = TrainOne(*episodes, p.model, *protocol, max_epochs, p.size);
    if (!run.ok()) {
      std::cerr << "anchord evaluate: " << p.model << " " << p.parameter << " " << p.value << ": "
                << run.status().message() << "\n";
      return kExitFailure;
    }
    list.push_back({{"model", p.model}, {"parameter", p.parameter}, {"value", p.value},
                    {"validation_accuracy", run->validation.per_sample_accuracy},
                    {"test_accuracy", run->scores.per_sample_accuracy}, {"seconds", run->seconds}});
    char row[160];
    std::snprintf(row, sizeof row, "| %s | %s | %d | %.2f | %.2f | %s |\n", p.model.c_str(), p.parameter.c_str(),
                  p.value, 100 * run->validation.per_sample_accuracy, 100 * run->scores.per_sample_accuracy,
                  Duration(run->seconds).c_str());
    md << row;
  }
  if (vm.count("json")) {
    std::cout << nlohmann::ordered_json{{"evaluate", "complexity"}, {"signals", "pos+vel"}, {"split", split},
                                        {"episodes", episodes->size()}, {"points", list}}
                     .dump()
              << "\n";
  } else {
    std::cout << md.str();
  }
  return kExitOk;
}

}  // namespace anchoring::cli
