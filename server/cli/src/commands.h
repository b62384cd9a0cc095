// The commands of `anchord`, each a pair of its flags and its body.
#ifndef ANCHORING_CLI_SRC_COMMANDS_H_
#define ANCHORING_CLI_SRC_COMMANDS_H_

#include <boost/program_options.hpp>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "anchoring/core/status.h"

namespace anchoring::perception {
struct TrackerOptions;
}

namespace anchoring::cli {

namespace po = boost::program_options;

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

struct Command {
  const char* name;
  const char* summary;
  po::options_description (*flags)();
  int (*run)(const po::variables_map& flags);
  const char* positional = nullptr;  // the option a bare argument fills (bench's WHAT), if any
  int positional_count = 1;          // how many bare arguments it takes (-1: any)
};

/// Every command, in the order --help lists them.
const std::vector<Command>& Commands();

po::options_description ServeFlags();
int RunServe(const po::variables_map& flags);

po::options_description SimulateFlags();
int RunSimulate(const po::variables_map& flags);

po::options_description BenchFlags();
int RunBench(const po::variables_map& flags);

po::options_description SegmentFlags();
int RunSegment(const po::variables_map& flags);

po::options_description EvaluateFlags();
int RunEvaluate(const po::variables_map& flags);

po::options_description TrainFlags();
int RunTrain(const po::variables_map& flags);

po::options_description DatasetFlags();
int RunDataset(const po::variables_map& flags);

po::options_description ModelsFlags();
int RunModels(const po::variables_map& flags);

po::options_description ConceptNetFlags();
int RunConceptNet(const po::variables_map& flags);

/// The benchmarks of `anchord bench WHAT`, one file each.
int RunPerceptionBench(const po::variables_map& flags);
int RunHistoryBench(const po::variables_map& flags);
int RunLearningBench(const po::variables_map& flags);
int RunConceptNetBench(const po::variables_map& flags);
int RunApiBench(const po::variables_map& flags);

/// Prints "anchord <command>: <message>" and returns kExitUsage.
int UsageError(const char* command, const std::string& message);

/// --tracker NAME (serve, bench perception, evaluate tracking, anchoring and
/// online-actions): "annealed" (TrackerOptions::Annealed, PerceiverOptions'
/// default) or "single" (TrackerOptions' own defaults: weighed once a frame).
/// InvalidArgument ("--tracker 'NAME'; use annealed or single"), leaving
/// *out alone, for another name.
Status TrackerNamed(const std::string& name, perception::TrackerOptions* out);
/// The flag itself: the usage error's exit code when it names neither.
std::optional<int> TrackerFromFlag(const char* command, const po::variables_map& vm, perception::TrackerOptions* out);

/// Scenarios `anchord evaluate` runs at once (the reference machine's cores).
inline constexpr int kEvaluationThreads = 2;

/// `anchord evaluate`'s --scenarios, in [1, max] (`for_what` names the
/// evaluation whose bound it is, when it has its own), and --seed; the usage
/// error's exit code when either is bad (evaluate.cc).
std::optional<int> ScenariosAndSeed(const po::variables_map& vm, int max, const std::string& for_what, int* scenarios,
                                    std::uint64_t* seed);

}  // namespace anchoring::cli

#endif  // ANCHORING_CLI_SRC_COMMANDS_H_
