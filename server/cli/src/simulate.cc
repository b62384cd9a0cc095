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
      ("out", po::value<std::string>()->required(),
       "directory for frame_NNNNNN.pcd (x y z rgb label) and truth.json (required)")
      ("frames", po::value<int>(), "record only the first N frames (default: the whole scenario)")
      ("fps", po::value<double>()->default_value(30.0), "frames per second of scenario time");
  return d;
}

int RunSimulate(const po::variables_map& vm) {
  sim::RecordOptions options;
  options.scenario = vm["scenario"].as<std::string>();
  Result<std::uint64_t> seed = ParseSeed(vm["seed"].as<std::string>());
  if (!seed.ok()) return UsageError("simulate", seed.status().message());
  options.seed = *seed;
  options.out_dir = vm["out"].as<std::string>();
  if (vm.count("frames")) {
    options.max_frames = vm["frames"].as<int>();
    if (*options.max_frames < 1)
      return UsageError("simulate", "--frames must be at least 1, not " + std::to_string(*options.max_frames));
  }
  options.fps = vm["fps"].as<double>();
  if (!(options.fps > 0 && options.fps <= 1000))
    return UsageError("simulate", "--fps must be in (0, 1000], not " + std::to_string(options.fps));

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
