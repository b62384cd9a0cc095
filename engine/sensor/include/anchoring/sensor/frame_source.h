// FrameSource: where frames come from (a camera, recorded files, a simulator,
// an external detector), and Player, which paces recorded ones in time.
//
// A source returns frames in order with the time they were captured. Recorded
// sources carry their recorded times; Player rebases them onto the wall time at
// which playback started, so that --rate changes only how fast frames arrive,
// never the motion that anchoring sees between two frames.
// A FrameSource is not thread-safe: one thread (the pipeline's) calls it.
#ifndef ANCHORING_SENSOR_FRAME_SOURCE_H_
#define ANCHORING_SENSOR_FRAME_SOURCE_H_

#include <cstddef>
#include <memory>
#include <optional>
#include <stop_token>
#include <string>
#include <string_view>

#include "anchoring/core/frame.h"
#include "anchoring/core/status.h"
#include "anchoring/core/time.h"

namespace anchoring::sensor {

class FrameSource {
 public:
  virtual ~FrameSource() = default;

  /// Opens the files or the device. Returns kNotFound when a file or device is
  /// missing, kInvalidArgument when a file is unreadable, kUnavailable when a
  /// device is present but cannot stream. The message is written for the user.
  virtual Status Open() = 0;

  /// The next frame. Returns kOutOfRange after the last frame of a recording,
  /// kDataLoss when a file is corrupt, kUnavailable when a device stopped.
  /// A live source blocks until the device delivers (at most about 1 s).
  virtual Result<Frame> Next() = 0;

  /// Back to the first frame, for looped playback. kUnimplemented for live sources.
  virtual Status Rewind() { return UnimplementedError(description() + " cannot rewind"); }

  /// A short description for logs and /health, such as "pcd:DIR (3 frames)".
  virtual std::string description() const = 0;
  /// True for a camera: the device paces the frames and Player adds no delay.
  virtual bool live() const { return false; }
  /// The number of frames of a recording, when known.
  virtual std::optional<std::size_t> frame_count() const { return std::nullopt; }
};

/// How fast recorded frames are played.
struct Rate {
  enum class Kind { kRealtime, kMax, kFixed };
  Kind kind = Kind::kRealtime;
  double hz = 0.0;  // for kFixed

  /// "realtime" (the default), "max", or a positive number of frames per second.
  /// kInvalidArgument otherwise.
  static Result<Rate> Parse(std::string_view text);
  std::string ToString() const;
};

struct PlaybackOptions {
  Rate rate;
  bool loop = false;  // rewind at the end of a recording instead of ending
};

/// Plays a FrameSource: paces recorded frames by their timestamps (realtime),
/// at a fixed rate, or not at all (max); rebases their stamps onto the wall
/// time of the first frame; loops when asked (the first frame after a rewind
/// is a new scene, Frame::new_scene). Live sources pass through.
/// Not thread-safe; Next() may be interrupted through its stop_token.
class Player {
 public:
  Player(std::unique_ptr<FrameSource> source, PlaybackOptions options, Clock& clock);

  /// The next paced frame. Returns kCancelled when stop is requested while
  /// waiting, kOutOfRange at the end of a recording that does not loop, or the
  /// source's own error.
  Result<Frame> Next(std::stop_token stop);

  FrameSource& source() { return *source_; }
  const FrameSource& source() const { return *source_; }

 private:
  std::unique_ptr<FrameSource> source_;
  PlaybackOptions options_;
  Clock& clock_;
  std::uint64_t emitted_ = 0;
  Time wall_start_{};          // wall time of the first frame played
  Time recorded_start_{};      // recorded stamp of the first frame played
  Duration loop_offset_{0};    // added to recorded stamps after each rewind
  Time last_recorded_{};       // last recorded stamp seen (for looping)
  Duration last_period_{Duration(33'333)};
};

}  // namespace anchoring::sensor

#endif  // ANCHORING_SENSOR_FRAME_SOURCE_H_
