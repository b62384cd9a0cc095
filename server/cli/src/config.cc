#include "config.h"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

namespace anchoring::cli {

namespace {

Status FlagError(const std::string& message, const std::string& field) {
  return InvalidArgumentError(message).WithDetail("field", field);
}

// Turns a JSON config object into "--key=value" tokens.
Result<std::vector<std::string>> ConfigTokens(const std::string& path) {
  std::ifstream in(path);
  if (!in) return FlagError("cannot open config file '" + path + "'", "config");
  nlohmann::json doc = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded() || !doc.is_object())
    return FlagError("config file '" + path + "' is not a JSON object", "config");
  std::vector<std::string> tokens;
  for (const auto& [key, value] : doc.items()) {
    if (key == "config") return FlagError("config file '" + path + "' may not name another config", "config");
    if (value.is_boolean()) {
      if (value.get<bool>()) tokens.push_back("--" + key);
    } else if (value.is_string()) {
      tokens.push_back("--" + key + "=" + value.get<std::string>());
    } else if (value.is_number()) {
      tokens.push_back("--" + key + "=" + value.dump());
    } else if (value.is_array()) {
      std::string joined;
      for (const auto& item : value) {
        if (!item.is_number() && !item.is_string())
          return FlagError("config key '" + key + "' must be a list of numbers or strings", key);
        joined += (joined.empty() ? "" : ",") + (item.is_string() ? item.get<std::string>() : item.dump());
      }
      tokens.push_back("--" + key + "=" + joined);
    } else {
      return FlagError("config key '" + key + "' has a value of the wrong type", key);
    }
  }
  return tokens;
}

Status Parse(const std::vector<std::string>& tokens, const po::options_description& desc, po::variables_map& vm,
             const std::string& origin, const po::positional_options_description* positional = nullptr) {
  try {
    po::command_line_parser parser(tokens);
    parser.options(desc).style(po::command_line_style::unix_style ^ po::command_line_style::allow_guessing);
    if (positional != nullptr) parser.positional(*positional);
    po::store(parser.run(), vm);
  } catch (const po::unknown_option& e) {
    std::string name = e.get_option_name();
    name = name.substr(0, name.find('='));  // "--colour=red" names the key "colour"
    return FlagError("unknown " + std::string(origin == "flag" ? "flag '" + name + "'" : "key '" + name.substr(2) + "' in " + origin),
                     name);
  } catch (const po::error_with_option_name& e) {
    return FlagError(std::string(e.what()) + (origin == "flag" ? "" : " (in " + origin + ")"), e.get_option_name());
  } catch (const po::too_many_positional_options_error&) {
    return FlagError("too many arguments (flags start with --)", "flags");
  } catch (const po::error& e) {
    return FlagError(std::string(e.what()) + (origin == "flag" ? "" : " (in " + origin + ")"), "flags");
  }
  return OkStatus();
}

}  // namespace

Status ParseFlags(const std::vector<std::string>& args, const po::options_description& desc, po::variables_map& vm,
                  const po::positional_options_description* positional) {
  ANCHORING_RETURN_IF_ERROR(Parse(args, desc, vm, "flag", positional));
  if (desc.find_nothrow("config", false) != nullptr && vm.count("config")) {
    const std::string path = vm["config"].as<std::string>();
    ANCHORING_ASSIGN_OR_RETURN(std::vector<std::string> tokens, ConfigTokens(path));
    ANCHORING_RETURN_IF_ERROR(Parse(tokens, desc, vm, "config file '" + path + "'"));
  }
  try {
    po::notify(vm);
  } catch (const po::error_with_option_name& e) {
    return FlagError(e.what(), e.get_option_name());
  } catch (const po::error& e) {
    return FlagError(e.what(), "flags");
  }
  return OkStatus();
}

Result<Intrinsics> ParseIntrinsics(const std::string& text) {
  std::istringstream in(text);
  double values[4];
  char comma;
  for (int i = 0; i < 4; ++i) {
    if (!(in >> values[i]) || !std::isfinite(values[i]) || values[i] <= 0 || (i < 3 && !(in >> comma && comma == ',')))
      return FlagError("--intrinsics '" + text + "' is not fx,fy,cx,cy (four positive numbers in pixels)",
                       "intrinsics");
  }
  if (!(in >> std::ws).eof())
    return FlagError("--intrinsics '" + text + "' has more than four numbers", "intrinsics");
  return Intrinsics{values[0], values[1], values[2], values[3]};
}

Result<std::uint64_t> ParseSeed(const std::string& text) {
  std::uint64_t seed = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), seed);
  if (text.empty() || ec != std::errc() || end != text.data() + text.size())
    return FlagError("--seed '" + text + "' is not a whole number in [0, 18446744073709551615]", "seed");
  return seed;
}

std::string DefaultDataDir() {
  if (const char* dir = std::getenv("ANCHORD_DATA_DIR"); dir && *dir) return dir;
  if (const char* xdg = std::getenv("XDG_DATA_HOME"); xdg && *xdg) return std::string(xdg) + "/anchord";
  if (const char* home = std::getenv("HOME"); home && *home) return std::string(home) + "/.local/share/anchord";
  return "/var/lib/anchord";
}

std::filesystem::path BuiltinClassifierPath(const std::string& data_dir) {
  return std::filesystem::path(data_dir) / "models" / "builtin_classifier-v2.json";
}

std::filesystem::path BuiltinActionModelPath(const std::string& data_dir, const std::string& tracker) {
  return std::filesystem::path(data_dir) / "models" /
         (tracker == "annealed" ? std::string("builtin_actions-v4.json") : "builtin_actions-v4-" + tracker + ".json");
}

}  // namespace anchoring::cli
