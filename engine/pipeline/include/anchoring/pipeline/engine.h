// Engine: the one place that wires the stages (source -> perception ->
// anchoring -> history -> learning/affordance) and owns their threads.
//
// Inputs:  a FrameSource (opened here) and the Clock.
// Outputs: EngineStatus, a thread-safe summary of what the pipeline is doing,
//          for /api/v1/health and the once-a-second stats log line.
// Threads: Start() runs the pipeline on one thread and the stats logger on
//          another; Stop() ends both within a second. status() may be called
//          from any thread.
#ifndef ANCHORING_PIPELINE_ENGINE_H_
#define ANCHORING_PIPELINE_ENGINE_H_

#include <condition_variable>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <string>
#include <thread>

#include "anchoring/core/status.h"
#include "anchoring/core/time.h"
#include "anchoring/sensor/frame_source.h"

namespace anchoring::pipeline {

struct EngineOptions {
  sensor::PlaybackOptions playback;
  bool log_stats = true;  // one stats line per second on stderr
};

/// What the source is doing.
enum class SourceState { kStarting, kRunning, kEnded, kFailed };
const char* SourceStateName(SourceState state);  // "starting", "running", "ended", "failed"

struct EngineStatus {
  std::string source;            // FrameSource::description()
  SourceState source_state = SourceState::kStarting;
  std::string source_error;      // why the source failed, for kFailed
  std::uint64_t frames_received = 0;
  double frame_rate = 0.0;       // frames per second over the last 2 s of arrivals
  int frame_width = 0;           // of the last frame
  int frame_height = 0;
  Time last_frame_stamp{};
  Time started{};
};

class Engine {
 public:
  /// Opens the source. Returns the source's Open() failure (kNotFound for a
  /// missing file or device, ...), with its message for the user.
  static Result<std::unique_ptr<Engine>> Open(std::unique_ptr<sensor::FrameSource> source, EngineOptions options,
                                              Clock& clock);
  ~Engine();
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  /// Starts the pipeline and stats threads. Calling it twice is a programmer error.
  void Start();
  /// Stops both threads and joins them; idempotent.
  void Stop();
  /// Blocks until the source has ended or failed, or `timeout` passes; true if it did.
  bool WaitForSourceEnd(Duration timeout) const;

  EngineStatus status() const;

 private:
  Engine(std::unique_ptr<sensor::FrameSource> source, EngineOptions options, Clock& clock);
  void Run(std::stop_token stop);
  void LogStats(std::stop_token stop);
  double FrameRateLocked() const;

  EngineOptions options_;
  Clock& clock_;
  sensor::Player player_;
  mutable std::mutex mutex_;  // guards status_ and arrivals_
  mutable std::condition_variable_any changed_;
  EngineStatus status_;
  std::deque<std::chrono::steady_clock::time_point> arrivals_;
  std::jthread pipeline_thread_;
  std::jthread stats_thread_;
};

}  // namespace anchoring::pipeline

#endif  // ANCHORING_PIPELINE_ENGINE_H_
