// A minimal line logger: one line per call, to stderr, with UTC time and level.
// Thread-safe (one mutex around the write). The daemon's log is for operators;
// nothing here is ever sent to an API client.
#ifndef ANCHORING_CORE_LOG_H_
#define ANCHORING_CORE_LOG_H_

#include <sstream>
#include <string>
#include <string_view>

namespace anchoring {

enum class LogLevel { kDebug = 0, kInfo = 1, kWarning = 2, kError = 3 };

/// Lines below this level are dropped. Default kInfo.
void SetLogLevel(LogLevel level);
LogLevel GetLogLevel();
/// Writes "2026-12-14T01:25:31.123Z INFO  message\n" to stderr.
void LogLine(LogLevel level, std::string_view message);

/// LOG_INFO << "started on " << port;
class LogMessage {
 public:
  explicit LogMessage(LogLevel level) : level_(level) {}
  ~LogMessage() { LogLine(level_, stream_.str()); }
  std::ostringstream& stream() { return stream_; }

 private:
  LogLevel level_;
  std::ostringstream stream_;
};

/// Turns the streamed chain into void, for ANCHORING_LOG's conditional.
struct LogVoidify {
  void operator&(std::ostream&) {}
};

}  // namespace anchoring

// One expression, not an if/else: `if (x) LOG_WARNING << ...; else ...`
// binds as written (no dangling else). `&` binds looser than `<<`, so the
// whole chain is streamed before the message is written, at the end of the
// full expression.
#define ANCHORING_LOG(level)                                              \
  (::anchoring::LogLevel::level < ::anchoring::GetLogLevel())             \
      ? (void)0                                                           \
      : ::anchoring::LogVoidify() & ::anchoring::LogMessage(::anchoring::LogLevel::level).stream()
#define LOG_DEBUG ANCHORING_LOG(kDebug)
#define LOG_INFO ANCHORING_LOG(kInfo)
#define LOG_WARNING ANCHORING_LOG(kWarning)
#define LOG_ERROR ANCHORING_LOG(kError)

#endif  // ANCHORING_CORE_LOG_H_
