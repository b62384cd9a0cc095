#include <fstream>
#include <regex>

#include "anchoring/perception/classifier.h"

namespace anchoring::perception {

Result<std::vector<std::string>> LoadLabels(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) return NotFoundError("cannot open label file '" + path.string() + "'");
  static const std::regex kWordNetId(R"(^n\d{8}\s+)");
  std::vector<std::string> labels;
  std::size_t empty_run = 0;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    line = std::regex_replace(line, kWordNetId, "");
    std::string name = line.substr(0, line.find(','));
    const std::size_t begin = name.find_first_not_of(" \t");
    const std::size_t end = name.find_last_not_of(" \t");
    name = begin == std::string::npos ? "" : name.substr(begin, end - begin + 1);
    if (name.empty()) {
      ++empty_run;
      continue;
    }
    if (empty_run > 0 && !labels.empty())
      return InvalidArgumentError("label file '" + path.string() + "' has an empty line before line " +
                                  std::to_string(labels.size() + empty_run + 1));
    empty_run = 0;
    for (char& c : name)
      if (c == ' ') c = '_';
    labels.push_back(std::move(name));
  }
  if (labels.empty()) return InvalidArgumentError("label file '" + path.string() + "' has no label");
  return labels;
}

}  // namespace anchoring::perception
