#include "anchoring/core/log.h"

#include <atomic>
#include <cstdio>
#include <mutex>

#include "anchoring/core/time.h"

namespace anchoring {
namespace {
std::atomic<int> g_level{static_cast<int>(LogLevel::kInfo)};
std::mutex g_mutex;
}  // namespace

void SetLogLevel(LogLevel level) { g_level = static_cast<int>(level); }
LogLevel GetLogLevel() { return static_cast<LogLevel>(g_level.load()); }

void LogLine(LogLevel level, std::string_view message) {
  static constexpr const char* kNames[] = {"DEBUG", "INFO ", "WARN ", "ERROR"};
  const std::string stamp = FormatTime(SystemClock().Now());
  std::lock_guard lock(g_mutex);
  std::fprintf(stderr, "%.23sZ %s %.*s\n", stamp.c_str(), kNames[static_cast<int>(level)],
               static_cast<int>(message.size()), message.data());
}

}  // namespace anchoring
