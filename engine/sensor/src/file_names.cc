#include "file_names.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <ctime>
#include <regex>

#include "anchoring/sensor/recorded_sources.h"

namespace anchoring::sensor {

namespace fs = std::filesystem;

Result<std::vector<fs::path>> FilesEndingWith(const fs::path& dir, const std::string& suffix) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return NotFoundError("'" + dir.string() + "' is not a directory");
  std::vector<fs::path> files;
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file() && name.size() > suffix.size() &&
        name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
      files.push_back(entry.path());
  }
  if (ec) return NotFoundError("cannot list '" + dir.string() + "': " + ec.message());
  std::sort(files.begin(), files.end());
  return files;
}

std::optional<Time> StampFromFileName(const std::string& file_name) {
  // PCL grabber: frame_YYYYMMDDTHHMMSS.ffffff (UTC).
  static const std::regex kGrabber(R"((\d{4})(\d{2})(\d{2})T(\d{2})(\d{2})(\d{2})\.(\d{1,6}))");
  std::smatch m;
  if (std::regex_search(file_name, m, kGrabber)) {
    std::tm tm{};
    tm.tm_year = std::stoi(m[1]) - 1900;
    tm.tm_mon = std::stoi(m[2]) - 1;
    tm.tm_mday = std::stoi(m[3]);
    tm.tm_hour = std::stoi(m[4]);
    tm.tm_min = std::stoi(m[5]);
    tm.tm_sec = std::stoi(m[6]);
    std::string frac = m[7];
    frac.resize(6, '0');
    const std::int64_t micros = static_cast<std::int64_t>(timegm(&tm)) * 1'000'000 + std::stoll(frac);
    return Time(Duration(micros));
  }
  // TUM: seconds since the epoch with a fraction, e.g. 1305031102.175304.png.
  static const std::regex kSeconds(R"(^(\d{9,10}\.\d{1,9}))");
  if (std::regex_search(file_name, m, kSeconds)) return TimeFromSeconds(std::stod(m[1]));
  return std::nullopt;
}

}  // namespace anchoring::sensor
