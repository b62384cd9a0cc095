#include "anchoring/core/time.h"

#include <charconv>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <ctime>
#include <mutex>

namespace anchoring {

Time TimeFromSeconds(double seconds) { return Time(DurationFromSeconds(seconds)); }

Duration DurationFromSeconds(double seconds) {
  return Duration(static_cast<std::int64_t>(std::llround(seconds * 1e6)));
}

std::string FormatTime(Time t) {
  const std::int64_t micros = t.time_since_epoch().count();
  std::int64_t secs = micros / 1'000'000;
  std::int64_t frac = micros % 1'000'000;
  if (frac < 0) {  // floor division for times before the epoch
    frac += 1'000'000;
    secs -= 1;
  }
  const std::time_t tt = static_cast<std::time_t>(secs);
  std::tm tm{};
  gmtime_r(&tt, &tm);
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%06lldZ", tm.tm_year + 1900, tm.tm_mon + 1,
                tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, static_cast<long long>(frac));
  return buf;
}

namespace {

Status BadTime(std::string_view text) {
  return InvalidArgumentError("'" + std::string(text) +
                              "' is not a time: give seconds since the epoch or ISO 8601 UTC "
                              "(2026-12-14T01:25:31Z)");
}

// Parses exactly `n` digits at text[pos], advancing pos.
bool Digits(std::string_view text, size_t& pos, int n, int& out) {
  if (pos + n > text.size()) return false;
  auto [end, ec] = std::from_chars(text.data() + pos, text.data() + pos + n, out);
  if (ec != std::errc() || end != text.data() + pos + n) return false;
  pos += n;
  return true;
}

bool Expect(std::string_view text, size_t& pos, char c) {
  if (pos >= text.size() || text[pos] != c) return false;
  ++pos;
  return true;
}

}  // namespace

Result<Time> ParseTime(std::string_view text) {
  if (text.empty()) return BadTime(text);
  if (text.find('T') == std::string_view::npos) {
    double seconds = 0;
    auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), seconds);
    if (ec != std::errc() || end != text.data() + text.size() || !std::isfinite(seconds)) return BadTime(text);
    if (std::fabs(seconds) > 1e11) return BadTime(text);  // beyond year 5000: surely a unit mistake
    return TimeFromSeconds(seconds);
  }
  std::tm tm{};
  size_t pos = 0;
  int year, month, day, hour, minute, second;
  if (!Digits(text, pos, 4, year) || !Expect(text, pos, '-') || !Digits(text, pos, 2, month) ||
      !Expect(text, pos, '-') || !Digits(text, pos, 2, day) || !Expect(text, pos, 'T') ||
      !Digits(text, pos, 2, hour) || !Expect(text, pos, ':') || !Digits(text, pos, 2, minute) ||
      !Expect(text, pos, ':') || !Digits(text, pos, 2, second))
    return BadTime(text);
  if (month < 1 || month > 12 || day < 1 || day > 31 || hour > 23 || minute > 59 || second > 60)
    return BadTime(text);
  std::int64_t micros = 0;
  if (pos < text.size() && text[pos] == '.') {
    ++pos;
    int scale = 100000;
    size_t digits = 0;
    while (pos < text.size() && text[pos] >= '0' && text[pos] <= '9') {
      if (scale > 0) micros += (text[pos] - '0') * scale;
      scale /= 10;
      ++pos;
      ++digits;
    }
    if (digits == 0) return BadTime(text);
  }
  if (!Expect(text, pos, 'Z') || pos != text.size()) return BadTime(text);
  tm.tm_year = year - 1900;
  tm.tm_mon = month - 1;
  tm.tm_mday = day;
  tm.tm_hour = hour;
  tm.tm_min = minute;
  tm.tm_sec = second;
  const std::time_t secs = timegm(&tm);
  return Time(Duration(static_cast<std::int64_t>(secs) * 1'000'000 + micros));
}

Time SystemClock::Now() const {
  return std::chrono::time_point_cast<Duration>(std::chrono::system_clock::now());
}

bool SystemClock::SleepUntil(Time deadline, std::stop_token stop) {
  // Sleep on the steady clock, so that a wall-clock step cannot stretch a wait.
  const auto remaining = deadline - Now();
  if (remaining <= Duration::zero()) return !stop.stop_requested();
  const auto steady_deadline = std::chrono::steady_clock::now() + remaining;
  std::mutex mutex;
  std::condition_variable_any cv;
  std::unique_lock lock(mutex);
  cv.wait_until(lock, stop, steady_deadline, [] { return false; });
  return !stop.stop_requested();
}

bool FakeClock::SleepUntil(Time deadline, std::stop_token stop) {
  std::int64_t target = deadline.time_since_epoch().count();
  std::int64_t current = now_.load();
  while (current < target && !now_.compare_exchange_weak(current, target)) {
  }
  return !stop.stop_requested();
}

}  // namespace anchoring
