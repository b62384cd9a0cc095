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
#include "anchoring/pipeline/real_actions.h"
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
