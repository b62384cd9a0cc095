// Time, Duration and the Clock that the pipeline reads them from.
//
// Time is wall time with microsecond resolution (what SQLite stores and the API
// prints). Clock is injected (LevelDB's Env): the daemon uses SystemClock, tests
// and offline evaluations use FakeClock, which only moves when told to.
// SystemClock is thread-safe; FakeClock is thread-safe too (an atomic time).
#ifndef ANCHORING_CORE_TIME_H_
#define ANCHORING_CORE_TIME_H_

#include <atomic>
#include <chrono>
#include <cstdint>
#include <stop_token>
#include <string>
#include <string_view>

#include "anchoring/core/status.h"

namespace anchoring {

using Duration = std::chrono::microseconds;
using Time = std::chrono::time_point<std::chrono::system_clock, Duration>;

/// Seconds since the Unix epoch, as the API and the database print them.
inline double ToSeconds(Time t) { return std::chrono::duration<double>(t.time_since_epoch()).count(); }
inline double ToSeconds(Duration d) { return std::chrono::duration<double>(d).count(); }
/// The Time that is `seconds` after the Unix epoch, rounded to the microsecond.
Time TimeFromSeconds(double seconds);
/// The Duration of `seconds`, rounded to the microsecond.
Duration DurationFromSeconds(double seconds);

/// "2026-12-14T01:25:31.123456Z".
std::string FormatTime(Time t);
/// Parses seconds since the epoch ("1765675531.5") or an ISO 8601 UTC time
/// ("2026-12-14T01:25:31Z", fraction optional). kInvalidArgument otherwise.
Result<Time> ParseTime(std::string_view text);

/// Where the pipeline gets the time and waits for it.
class Clock {
 public:
  virtual ~Clock() = default;
  /// The current wall time.
  virtual Time Now() const = 0;
  /// Blocks until Now() >= deadline. Returns false, early, if stop is requested.
  virtual bool SleepUntil(Time deadline, std::stop_token stop) = 0;
};

/// The real clock: std::chrono::system_clock, sleeping on a condition variable
/// so that a stop request wakes it at once.
class SystemClock final : public Clock {
 public:
  Time Now() const override;
  bool SleepUntil(Time deadline, std::stop_token stop) override;
};

/// A clock that stands still until SleepUntil() or Advance() moves it.
/// SleepUntil() returns at once, having moved the time to the deadline.
class FakeClock final : public Clock {
 public:
  explicit FakeClock(Time start = TimeFromSeconds(1'700'000'000.0)) : now_(start.time_since_epoch().count()) {}
  Time Now() const override { return Time(Duration(now_.load())); }
  bool SleepUntil(Time deadline, std::stop_token stop) override;
  void Advance(Duration d) { now_ += d.count(); }
  void Set(Time t) { now_ = t.time_since_epoch().count(); }

 private:
  std::atomic<std::int64_t> now_;
};

}  // namespace anchoring

#endif  // ANCHORING_CORE_TIME_H_
