// Flags and the JSON config file, parsed the same way for every command.
//
// A config file is a JSON object whose keys are the long flag names without
// "--" ({"source": "sim", "port": 8080, "loop": true}); it is parsed through
// the very same option descriptions, so it is validated exactly as flags are.
// Flags on the command line win over the file's values.
#ifndef ANCHORING_CLI_SRC_CONFIG_H_
#define ANCHORING_CLI_SRC_CONFIG_H_

#include <boost/program_options.hpp>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "anchoring/core/frame.h"
#include "anchoring/core/status.h"

namespace anchoring::cli {

namespace po = boost::program_options;

/// Parses `args` against `desc`; when desc has "config" and it is given, also
/// the JSON file it names. `positional`, when given, names the options that
/// bare arguments fill (`anchord bench sim`). kInvalidArgument naming the flag,
/// key or value (detail "field"), or the file.
Status ParseFlags(const std::vector<std::string>& args, const po::options_description& desc, po::variables_map& vm,
                  const po::positional_options_description* positional = nullptr);

/// "fx,fy,cx,cy" in pixels, all positive. kInvalidArgument otherwise.
Result<Intrinsics> ParseIntrinsics(const std::string& text);

/// A seed: a whole number in [0, 2^64). kInvalidArgument (field "seed") otherwise.
Result<std::uint64_t> ParseSeed(const std::string& text);

/// The default data directory: $ANCHORD_DATA_DIR, else $XDG_DATA_HOME/anchord,
/// else ~/.local/share/anchord.
std::string DefaultDataDir();

/// Where the built-in classifier's model is cached under a data directory.
std::filesystem::path BuiltinClassifierPath(const std::string& data_dir);
/// Where the built-in action model (pipeline/action_model_training.h) is
/// cached, for the Perceiver's particle filter `tracker` (TrackerNamed):
/// the model learns from the anchors' trajectories, and each filter gives
/// its own. builtin_actions-v4.json for the annealed filter (the default),
/// builtin_actions-v4-single.json for the single one.
std::filesystem::path BuiltinActionModelPath(const std::string& data_dir, const std::string& tracker = "annealed");

}  // namespace anchoring::cli

#endif  // ANCHORING_CLI_SRC_CONFIG_H_
