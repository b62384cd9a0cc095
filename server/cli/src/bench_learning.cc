// anchord bench learning --data FILE: fits each action model (HMM+GMM, cRBM,
// LSTM at their defaults: 150 components chosen among the candidates, order
// 10 with 500 hidden units, 50 hidden units) on the data set's pos+vel input
// with the paper's random split, and times it; then per-sample online
// inference for 5 anchor pairs (one Step each), against the baseline of
// predicting each pair's whole history again at every sample (what an online
// system without per-pair state would do). One JSON line:
// {"bench":"learning","episodes","train_sequences","train_samples",
//  "<model>": {"fit_s","per_sample_accuracy","step_5_pairs_ms","prefix_5_pairs_ms"}, ...,
//  "cores","paper_fit_minutes": {...}}.
#include <chrono>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>

#include "commands.h"
#include "learning_commands.h"

namespace anchoring::cli {

int RunLearningBench(const po::variables_map& vm) {
  if (!vm.count("data"))
    return UsageError("bench", "learning needs --data FILE (anchord dataset build --out FILE)");
  Result<std::vector<learning::LabelledTrajectory>> episodes = LoadLabelled(vm["data"].as<std::string>());
  if (!episodes.ok()) {
    std::cerr << "anchord bench: " << episodes.status().message() << "\n";
    return kExitFailure;
  }
  learning::ProtocolOptions protocol;  // pos+vel, random split, seed 1
  Result<learning::PreparedData> data = learning::Prepare(*episodes, protocol);
  if (!data.ok()) {
    std::cerr << "anchord bench: " << data.status().message() << "\n";
    return kExitFailure;
  }
  std::int64_t samples = 0;
  for (const learning::Sequence& s : data->train) samples += s.x.rows();
  nlohmann::ordered_json out = {{"bench", "learning"},
                                {"episodes", episodes->size()},
                                {"train_sequences", data->train.size()},
                                {"train_samples", samples}};
  const int pairs = 5;
  for (const std::string kind : {"hmm", "crbm", "lstm"}) {
    Result<TrainedRun> run = TrainOne(*episodes, kind, protocol, 0);
    if (!run.ok()) {
      std::cerr << "anchord bench: " << kind << ": " << run.status().message() << "\n";
      return kExitFailure;
    }
    const learning::ActionModel& model = *run->model;
    // Online: 5 pairs, each a test sequence played one sample at a time.
    std::vector<std::unique_ptr<learning::OnlineState>> states;
    std::vector<const learning::Sequence*> seqs;
    for (int p = 0; p < pairs; ++p) {
      seqs.push_back(&data->test[static_cast<std::size_t>(p) % data->test.size()]);
      states.push_back(model.Start());
    }
    Eigen::Index length = seqs[0]->x.rows();
    for (const auto* s : seqs) length = std::min(length, s->x.rows());
    double step_total = 0, prefix_total = 0;
    float sink = 0;
    for (Eigen::Index k = 0; k < length; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      for (int p = 0; p < pairs; ++p) sink += model.Step(*states[p], seqs[p]->x.row(k).transpose())(0);
      const auto t1 = std::chrono::steady_clock::now();
      for (int p = 0; p < pairs; ++p) sink += model.Predict(seqs[p]->x.topRows(k + 1))(k, 0);
      const auto t2 = std::chrono::steady_clock::now();
      step_total += std::chrono::duration<double, std::milli>(t1 - t0).count();
      prefix_total += std::chrono::duration<double, std::milli>(t2 - t1).count();
    }
    const double step_ms = step_total / length, prefix_ms = prefix_total / length;
    out[kind] = {{"fit_s", std::round(run->seconds * 10) / 10},
                 {"per_sample_accuracy", std::round(run->scores.per_sample_accuracy * 1e4) / 1e4},
                 {"averaged_accuracy", std::round(run->scores.averaged_accuracy * 1e4) / 1e4},
                 {"step_5_pairs_ms", std::round(step_ms * 1e4) / 1e4},
                 {"prefix_5_pairs_ms", std::round(prefix_ms * 1e4) / 1e4},
                 {"ratio", step_ms > 0 ? std::round(prefix_ms / step_ms * 10) / 10 : 0.0},
                 {"checksum", std::isfinite(sink)}};
  }
  out["cores"] = std::thread::hardware_concurrency();
  out["paper_fit_minutes"] = {{"crbm", 40}, {"lstm", 90}};
  std::cout << out.dump() << "\n";
  return kExitOk;
}

}  // namespace anchoring::cli
