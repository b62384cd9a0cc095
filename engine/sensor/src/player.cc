#include <charconv>
#include <cmath>

#include "anchoring/sensor/frame_source.h"

namespace anchoring::sensor {

Result<Rate> Rate::Parse(std::string_view text) {
  if (text == "realtime") return Rate{};
  if (text == "max") return Rate{Rate::Kind::kMax, 0.0};
  double hz = 0;
  auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), hz);
  if (ec != std::errc() || end != text.data() + text.size() || !(hz > 0.0) || !std::isfinite(hz) || hz > 10'000)
    return InvalidArgumentError("rate '" + std::string(text) +
                                "' is not 'realtime', 'max' or a number of frames per second in (0, 10000]")
        .WithDetail("field", "rate");
  return Rate{Rate::Kind::kFixed, hz};
}

std::string Rate::ToString() const {
  switch (kind) {
    case Kind::kRealtime: return "realtime";
    case Kind::kMax: return "max";
    case Kind::kFixed: break;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", hz);
  return buf;
}

Player::Player(std::unique_ptr<FrameSource> source, PlaybackOptions options, Clock& clock)
    : source_(std::move(source)), options_(options), clock_(clock) {
  ANCHORING_THROW_UNLESS(source_ != nullptr, "null source");
}

Result<Frame> Player::Next(std::stop_token stop) {
  if (stop.stop_requested()) return CancelledError("playback stopped");
  Result<Frame> next = source_->Next();
  if (!next.ok() && next.status().code() == StatusCode::kOutOfRange && options_.loop && emitted_ > 0) {
    ANCHORING_RETURN_IF_ERROR(source_->Rewind());
    next = source_->Next();
    // Continue the time line: the first frame after a rewind comes one period
    // after the last one.
    if (next.ok()) {
      loop_offset_ = (last_recorded_ + last_period_) - next->stamp;
      next->new_scene = true;  // the recording's first scene again, not what its last frame showed
    }
  }
  if (!next.ok()) return next;
  Frame frame = std::move(next).value();
  if (source_->live()) {
    ++emitted_;
    return frame;
  }
  const Time recorded = frame.stamp + loop_offset_;
  if (emitted_ == 0) {
    wall_start_ = clock_.Now();
    recorded_start_ = recorded;
  } else if (recorded > last_recorded_) {
    last_period_ = recorded - last_recorded_;
  }
  last_recorded_ = recorded;
  const Duration since_start = recorded - recorded_start_;
  frame.stamp = wall_start_ + since_start;
  frame.sequence = emitted_;

  Time due = wall_start_;
  switch (options_.rate.kind) {
    case Rate::Kind::kRealtime: due = frame.stamp; break;
    case Rate::Kind::kFixed: due = wall_start_ + DurationFromSeconds(emitted_ / options_.rate.hz); break;
    case Rate::Kind::kMax: due = wall_start_; break;
  }
  if (!clock_.SleepUntil(due, stop)) return CancelledError("playback stopped");
  ++emitted_;
  return frame;
}

}  // namespace anchoring::sensor
