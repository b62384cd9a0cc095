#include "anchoring/sensor/frame_source.h"

#include <gtest/gtest.h>

namespace anchoring::sensor {
namespace {

// A recording of `n` tiny frames stamped `period` apart from t0.
class FakeRecording final : public FrameSource {
 public:
  FakeRecording(int n, Duration period, Time t0) : n_(n), period_(period), t0_(t0) {}
  Status Open() override { return OkStatus(); }
  Result<Frame> Next() override {
    if (next_ >= n_) return OutOfRangeError("end");
    Frame f = Frame::Organized(2, 2, Intrinsics{});
    f.stamp = t0_ + period_ * next_;
    f.sequence = next_++;
    return f;
  }
  Status Rewind() override {
    next_ = 0;
    return OkStatus();
  }
  std::string description() const override { return "fake"; }

 private:
  int n_, next_ = 0;
  Duration period_;
  Time t0_;
};

constexpr auto kPeriod = std::chrono::milliseconds(100);

// Realtime playback waits out each recorded period and rebases stamps onto
// the wall time at which playback started.
TEST(PlayerTest, RealtimeRebasesAndPaces) {
  FakeClock clock(TimeFromSeconds(5000));
  Player player(std::make_unique<FakeRecording>(3, kPeriod, TimeFromSeconds(10)), PlaybackOptions{}, clock);
  std::stop_source stop;
  for (int i = 0; i < 3; ++i) {
    Result<Frame> f = player.Next(stop.get_token());
    ASSERT_TRUE(f.ok()) << f.status();
    EXPECT_EQ(f->stamp, TimeFromSeconds(5000) + kPeriod * i);
    EXPECT_EQ(clock.Now(), TimeFromSeconds(5000) + kPeriod * i);  // slept until the frame was due
  }
  EXPECT_EQ(player.Next(stop.get_token()).status().code(), StatusCode::kOutOfRange);
}

// --rate max never sleeps, yet keeps the recorded spacing of the stamps.
TEST(PlayerTest, MaxRateKeepsRecordedSpacing) {
  FakeClock clock(TimeFromSeconds(5000));
  Player player(std::make_unique<FakeRecording>(3, kPeriod, TimeFromSeconds(10)),
                PlaybackOptions{*Rate::Parse("max"), false}, clock);
  std::stop_source stop;
  for (int i = 0; i < 3; ++i) EXPECT_EQ(player.Next(stop.get_token())->stamp, TimeFromSeconds(5000) + kPeriod * i);
  EXPECT_EQ(clock.Now(), TimeFromSeconds(5000));
}

// --rate 4 delivers a frame every 250 ms whatever the recording's own rate.
TEST(PlayerTest, FixedRatePacesByCount) {
  FakeClock clock(TimeFromSeconds(5000));
  Player player(std::make_unique<FakeRecording>(3, kPeriod, TimeFromSeconds(10)),
                PlaybackOptions{*Rate::Parse("4"), false}, clock);
  std::stop_source stop;
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(player.Next(stop.get_token()).ok());
  EXPECT_EQ(clock.Now(), TimeFromSeconds(5000.5));
}

// Looping continues the time line one period after the last frame, with
// increasing sequence numbers; the first frame after a rewind is a new scene.
TEST(PlayerTest, LoopContinuesTheTimeLine) {
  FakeClock clock(TimeFromSeconds(5000));
  Player player(std::make_unique<FakeRecording>(2, kPeriod, TimeFromSeconds(10)),
                PlaybackOptions{*Rate::Parse("max"), true}, clock);
  std::stop_source stop;
  for (int i = 0; i < 5; ++i) {
    Result<Frame> f = player.Next(stop.get_token());
    ASSERT_TRUE(f.ok()) << f.status();
    EXPECT_EQ(f->stamp, TimeFromSeconds(5000) + kPeriod * i);
    EXPECT_EQ(f->sequence, static_cast<std::uint64_t>(i));
    EXPECT_EQ(f->new_scene, i == 2 || i == 4) << i;
  }
}

TEST(PlayerTest, StopRequestCancels) {
  FakeClock clock;
  Player player(std::make_unique<FakeRecording>(2, kPeriod, TimeFromSeconds(10)), PlaybackOptions{}, clock);
  std::stop_source stop;
  stop.request_stop();
  EXPECT_EQ(player.Next(stop.get_token()).status().code(), StatusCode::kCancelled);
}

TEST(RateTest, ParsesAndRejects) {
  EXPECT_EQ(Rate::Parse("realtime")->kind, Rate::Kind::kRealtime);
  EXPECT_EQ(Rate::Parse("max")->kind, Rate::Kind::kMax);
  EXPECT_DOUBLE_EQ(Rate::Parse("12.5")->hz, 12.5);
  for (const char* bad : {"", "fast", "0", "-3", "1e9", "10hz"}) {
    const Result<Rate> r = Rate::Parse(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_EQ(r.status().details().at("field"), "rate");
  }
}

}  // namespace
}  // namespace anchoring::sensor
