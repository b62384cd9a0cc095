#include "anchoring/core/time.h"

#include <gtest/gtest.h>

#include <thread>

namespace anchoring {
namespace {

TEST(TimeTest, ParsesSecondsAndIso8601) {
  EXPECT_EQ(ParseTime("1765675531.5")->time_since_epoch().count(), 1765675531500000);
  EXPECT_EQ(*ParseTime("2026-12-14T01:25:31Z"), TimeFromSeconds(1797211531.0));
  EXPECT_EQ(*ParseTime("2026-12-14T01:25:31.25Z"), TimeFromSeconds(1797211531.25));
  EXPECT_EQ(FormatTime(TimeFromSeconds(1797211531.25)), "2026-12-14T01:25:31.250000Z");
}

TEST(TimeTest, RejectsMalformedTimesWithTheText) {
  for (const char* bad : {"", "yesterday", "12abc", "2026-13-01T00:00:00Z", "2026-12-14T01:25:31", "1e300", "nan"}) {
    const Result<Time> t = ParseTime(bad);
    ASSERT_FALSE(t.ok()) << bad;
    EXPECT_EQ(t.status().code(), StatusCode::kInvalidArgument);
    EXPECT_NE(t.status().message().find(std::string("'") + bad + "'"), std::string::npos);
  }
}

TEST(FakeClockTest, MovesOnlyWhenTold) {
  FakeClock clock(TimeFromSeconds(100));
  EXPECT_EQ(clock.Now(), TimeFromSeconds(100));
  std::stop_source stop;
  EXPECT_TRUE(clock.SleepUntil(TimeFromSeconds(105), stop.get_token()));
  EXPECT_EQ(clock.Now(), TimeFromSeconds(105));
  EXPECT_TRUE(clock.SleepUntil(TimeFromSeconds(101), stop.get_token()));  // never backwards
  EXPECT_EQ(clock.Now(), TimeFromSeconds(105));
  clock.Advance(std::chrono::seconds(2));
  EXPECT_EQ(clock.Now(), TimeFromSeconds(107));
}

// A stop request wakes a long sleep at once: the daemon's 1 s shutdown bound rests on it.
TEST(SystemClockTest, StopRequestEndsSleep) {
  SystemClock clock;
  std::stop_source stop;
  std::thread stopper([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    stop.request_stop();
  });
  const auto begin = std::chrono::steady_clock::now();
  EXPECT_FALSE(clock.SleepUntil(clock.Now() + std::chrono::seconds(30), stop.get_token()));
  stopper.join();
  EXPECT_LT(std::chrono::steady_clock::now() - begin, std::chrono::seconds(5));
}

}  // namespace
}  // namespace anchoring
