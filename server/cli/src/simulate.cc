// anchord simulate: record one simulated scenario (issue 3) as PCD frames plus
// its ground truth, for tests and evaluations that want files on disk.
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>

#include "anchoring/sim/record.h"
#include "anchoring/sim/scenario.h"
#include "commands.h"
#include "config.h"

namespace anchoring::cli {

po::options_description SimulateFlags() {
  po::options_description d;
  d.add_options()
      ("scenario", po::value<std::string>()->required(), "pour, stir, put, grate or slice (required)")
      ("seed", po::value<std::string>()->default_value("1"), "the scenario's seed; one seed, the same frames")
      ("out", po::value<std::string>(),
       "directory for frame_NNNNNN.pcd (x y z rgb label) and truth.json (required unless --truth-only)")
      ("truth-only", "print the scenario's timing and objects as one JSON line, render nothing: its duration, "
       "the action and hold windows (seconds from its start) and the two objects of interest")
      ("frames", po::value<int>(), "record only the first N frames (default: the whole scenario)")
      ("fps", po::value<double>()->default_value(30.0), "frames per second of scenario time");
  return d;
}

namespace {

// What a test needs to label a played scenario (the sim source plays the
// scenarios back to back, so scenario k starts at the sum of the durations
// before it), without rendering a frame.
int PrintTruth(const std::string& name, std::uint64_t seed, double fps) {
  Result<sim::Scenario> scenario = sim::Scenario::Make(name, seed);
  if (!scenario.ok()) return UsageError("simulate", "--scenario: " + scenario.status().message());
  auto window = [](const sim::TimeWindow& w) {
    return nlohmann::ordered_json{{"start", std::round(w.start * 1e6) / 1e6}, {"end", std::round(w.end * 1e6) / 1e6}};
  };
  nlohmann::ordered_json objects = nlohmann::ordered_json::array();
  for (int id : scenario->objects_of_interest())
    for (const sim::SceneObject& o : scenario->objects())
      if (o.id == id) objects.push_back({{"id", o.id}, {"category", o.shape.category}, {"manipulated", o.manipulated}});
  const int frames = scenario->FrameCount(fps);
  std::cout << nlohmann::ordered_json{{"scenario", name},
                                      {"seed", seed},
                                      {"action", scenario->action()},
                                      {"frames", frames},
                                      {"duration", std::round(frames / fps * 1e6) / 1e6},
                                      {"action_window", window(scenario->action_window())},
                                      {"hold_window", window(scenario->hold_window())},
                                      {"objects", objects}}
                   .dump()
            << "\n";
  return kExitOk;
}

}  // namespace

int RunSimulate(const po::variables_map& vm) {
  sim::RecordOptions options;
  options.scenario = vm["scenario"].as<std::string>();
  Result<std::uint64_t> seed = ParseSeed(vm["seed"].as<std::string>());
  if (!seed.ok()) return UsageError("simulate", seed.status().message());
  options.seed = *seed;
  options.fps = vm["fps"].as<double>();
  if (!(options.fps > 0 && options.fps <= 1000))
    return UsageError("simulate", "--fps must be in (0, 1000], not " + std::to_string(options.fps));
  if (vm.count("truth-only")) return PrintTruth(options.scenario, options.seed, options.fps);
  if (!vm.count("out")) return UsageError("simulate", "--out is required (or give --truth-only)");
  options.out_dir = vm["out"].as<std::string>();
  if (vm.count("frames")) {
    options.max_frames = vm["frames"].as<int>();
    if (*options.max_frames < 1)
      return UsageError("simulate", "--frames must be at least 1, not " + std::to_string(*options.max_frames));
  }

  const Result<sim::RecordSummary> summary = sim::WriteScenario(options);
  if (!summary.ok()) {
    if (summary.status().code() == StatusCode::kInvalidArgument)
      return UsageError("simulate", "--scenario: " + summary.status().message());
    std::cerr << "anchord simulate: " << summary.status().message() << "\n";
    return kExitFailure;
  }
  std::cout << nlohmann::ordered_json{{"scenario", options.scenario},
                              {"seed", options.seed},
                              {"frames", summary->frames},
                              {"duration", std::round(summary->duration * 1e6) / 1e6},
                              {"out", options.out_dir.string()},
                              {"truth", summary->truth_path.string()}}
                   .dump()
            << "\n";
  return kExitOk;
}

}  // namespace anchoring::cli
