#include "anchoring/cli/cli.h"

#include <cctype>
#include <cstdint>
#include <cstring>
#include <iostream>
#include <string>

#include "anchoring/perception/tracker.h"
#include "commands.h"
#include "config.h"

namespace anchoring::cli {

const std::vector<Command>& Commands() {
  static const std::vector<Command> kCommands = {
      {"serve", "run the daemon: frames -> percepts -> anchors, with the HTTP API", &ServeFlags, &RunServe},
      {"simulate", "record one simulated scenario as PCD frames plus its ground truth", &SimulateFlags,
       &RunSimulate},
      {"bench", "measure one part of anchord and print a JSON line: bench sim, perception, history, learning, conceptnet, api", &BenchFlags, &RunBench, "what"},
      {"segment", "segment one organized .pcd cloud: the table, the objects, each stage's ms", &SegmentFlags, &RunSegment,
       "file"},
      {"evaluate", "score anchoring against the simulator's ground truth: evaluate anchoring (IDF1, ID switches)",
       &EvaluateFlags, &RunEvaluate, "what"},
      {"dataset", "build the action data set: simulated scenarios through the pipeline, two anchors' trajectories each",
       &DatasetFlags, &RunDataset, "what"},
      {"train", "train an action model (hmm, crbm, lstm) on a data set and save it", &TrainFlags, &RunTrain},
      {"models", "make sure the built-in classifier and action model are cached, training what is missing",
       &ModelsFlags, &RunModels},
      {"conceptnet", "the offline ConceptNet base: conceptnet import FILE|DIR, affords CONCEPT ACTION, "
                     "related A B, top ACTION, query --node /c/en/TERM",
       &ConceptNetFlags, &RunConceptNet, "args", -1},
  };
  return kCommands;
}

int UsageError(const char* command, const std::string& message) {
  std::cerr << "anchord" << (command ? std::string(" ") + command : "") << ": " << message << "\n"
            << "Run 'anchord --help' for the commands and their flags.\n";
  return kExitUsage;
}

Status TrackerNamed(const std::string& name, perception::TrackerOptions* out) {
  if (name == "single") *out = perception::TrackerOptions{};
  else if (name == "annealed") *out = perception::TrackerOptions::Annealed();
  else return InvalidArgumentError("--tracker '" + name + "'; use annealed or single");
  return OkStatus();
}

std::optional<int> TrackerFromFlag(const char* command, const po::variables_map& vm, perception::TrackerOptions* out) {
  if (const Status named = TrackerNamed(vm["tracker"].as<std::string>(), out); !named.ok())
    return UsageError(command, named.message());
  if (vm.count("occluded-cost")) {  // evaluate's study flag
    const double cost = vm["occluded-cost"].as<double>();
    if (!(cost >= 0 && cost <= 18))
      return UsageError(command, "--occluded-cost must be in [0, 18] (a model point's largest cost), not " +
                                     std::to_string(cost));
    out->occluded_cost = static_cast<float>(cost);
  }
  if (vm.count("tracker-seed")) {  // evaluate's study flag: how much a result owes to the filters' draws
    const long long seed = vm["tracker-seed"].as<long long>();
    if (seed < 0) return UsageError(command, "--tracker-seed must be >= 0, not " + std::to_string(seed));
    out->seed = static_cast<std::uint64_t>(seed);
  }
  return std::nullopt;
}

namespace {

// " WHAT" for a command that takes one bare argument (named by its option).
std::string Positional(const Command& c) {
  if (c.positional == nullptr) return "";
  std::string name = c.positional;
  for (char& ch : name) ch = static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  return " " + name;
}

void PrintHelp(std::ostream& out) {
  out << "anchord " ANCHORING_VERSION " - a perceptual-anchoring daemon for home robots\n\n"
      << "Usage: anchord COMMAND [flags]\n       anchord --help | --version\n\nCommands:\n";
  for (const Command& c : Commands()) out << "  " << c.name << std::string(12 - std::strlen(c.name), ' ') << c.summary << "\n";
  for (const Command& c : Commands()) out << "\n" << "anchord " << c.name << Positional(c) << " flags:\n" << c.flags();
  out << "\nExit codes: 0 ok, 1 runtime failure (missing file or device, port in use), 2 usage error.\n";
}

}  // namespace

int Main(int argc, char** argv) {
  if (argc < 2) {
    PrintHelp(std::cerr);
    return kExitUsage;
  }
  const std::string first = argv[1];
  if (first == "--help" || first == "-h" || first == "help") {
    PrintHelp(std::cout);
    return kExitOk;
  }
  if (first == "--version") {
    std::cout << "anchord " ANCHORING_VERSION "\n";
    return kExitOk;
  }
  for (const Command& command : Commands()) {
    if (first != command.name) continue;
    std::vector<std::string> args(argv + 2, argv + argc);
    po::options_description desc = command.flags();
    for (const std::string& a : args) {
      if (a == "--help" || a == "-h") {
        std::cout << "Usage: anchord " << command.name << Positional(command) << " [flags]\n" << command.summary << "\n"
                  << desc;
        return kExitOk;
      }
    }
    po::variables_map vm;
    po::positional_options_description positional;
    if (command.positional != nullptr) positional.add(command.positional, command.positional_count);
    if (Status s = ParseFlags(args, desc, vm, command.positional ? &positional : nullptr); !s.ok())
      return UsageError(command.name, s.message());
    return command.run(vm);
  }
  if (first.rfind("-", 0) == 0) return UsageError(nullptr, "unknown flag '" + first + "'");
  return UsageError(nullptr, "unknown command '" + first + "'");
}

}  // namespace anchoring::cli
