#include "anchoring/pipeline/engine.h"

#include <cstdio>

#include "anchoring/core/log.h"

namespace anchoring::pipeline {

namespace {
constexpr auto kRateWindow = std::chrono::seconds(2);
}

const char* SourceStateName(SourceState state) {
  switch (state) {
    case SourceState::kStarting: return "starting";
    case SourceState::kRunning: return "running";
    case SourceState::kEnded: return "ended";
    case SourceState::kFailed: return "failed";
  }
  return "unknown";
}

Result<std::unique_ptr<Engine>> Engine::Open(std::unique_ptr<sensor::FrameSource> source, EngineOptions options,
                                             Clock& clock) {
  ANCHORING_THROW_UNLESS(source != nullptr, "null source");
  ANCHORING_RETURN_IF_ERROR(source->Open());
  return std::unique_ptr<Engine>(new Engine(std::move(source), options, clock));
}

Engine::Engine(std::unique_ptr<sensor::FrameSource> source, EngineOptions options, Clock& clock)
    : options_(options), clock_(clock), player_(std::move(source), options.playback, clock) {
  status_.source = player_.source().description();
  status_.started = clock_.Now();
}

Engine::~Engine() { Stop(); }

void Engine::Start() {
  ANCHORING_THROW_UNLESS(!pipeline_thread_.joinable(), "Engine::Start called twice");
  pipeline_thread_ = std::jthread([this](std::stop_token stop) { Run(stop); });
  if (options_.log_stats) stats_thread_ = std::jthread([this](std::stop_token stop) { LogStats(stop); });
}

void Engine::Stop() {
  for (std::jthread* t : {&pipeline_thread_, &stats_thread_}) {
    if (t->joinable()) {
      t->request_stop();
      t->join();
    }
  }
}

bool Engine::WaitForSourceEnd(Duration timeout) const {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] {
    return status_.source_state == SourceState::kEnded || status_.source_state == SourceState::kFailed;
  });
}

void Engine::Run(std::stop_token stop) {
  {
    std::lock_guard lock(mutex_);
    status_.source_state = SourceState::kRunning;
  }
  while (!stop.stop_requested()) {
    Result<Frame> frame = player_.Next(stop);
    if (!frame.ok()) {
      const Status status = frame.status();
      if (status.code() == StatusCode::kCancelled) break;
      std::lock_guard lock(mutex_);
      if (status.code() == StatusCode::kOutOfRange) {
        status_.source_state = SourceState::kEnded;
        LOG_INFO << "source ended after " << status_.frames_received << " frames: " << status_.source;
      } else {
        status_.source_state = SourceState::kFailed;
        status_.source_error = status.ToString();
        LOG_ERROR << "source failed: " << status;
      }
      changed_.notify_all();
      break;
    }
    // Stages that later issues add (perception, anchoring, history) run here,
    // in this order, on this thread.
    std::lock_guard lock(mutex_);
    ++status_.frames_received;
    status_.frame_width = frame->width;
    status_.frame_height = frame->height;
    status_.last_frame_stamp = frame->stamp;
    const auto now = std::chrono::steady_clock::now();
    arrivals_.push_back(now);
    while (!arrivals_.empty() && now - arrivals_.front() > kRateWindow) arrivals_.pop_front();
    changed_.notify_all();
  }
}

double Engine::FrameRateLocked() const {
  if (arrivals_.size() < 2) return 0.0;
  const auto now = std::chrono::steady_clock::now();
  if (now - arrivals_.back() > kRateWindow) return 0.0;
  const double span = std::chrono::duration<double>(arrivals_.back() - arrivals_.front()).count();
  return span > 0 ? (arrivals_.size() - 1) / span : 0.0;
}

EngineStatus Engine::status() const {
  std::lock_guard lock(mutex_);
  EngineStatus copy = status_;
  copy.frame_rate = FrameRateLocked();
  return copy;
}

void Engine::LogStats(std::stop_token stop) {
  SystemClock wall;
  Time next = wall.Now();
  while (true) {
    next += std::chrono::seconds(1);
    if (!wall.SleepUntil(next, stop)) return;
    const EngineStatus s = status();
    char line[256];
    std::snprintf(line, sizeof line, "stats: frames=%llu rate=%.1fHz size=%dx%d source=%s",
                  static_cast<unsigned long long>(s.frames_received), s.frame_rate, s.frame_width, s.frame_height,
                  SourceStateName(s.source_state));
    LOG_INFO << line;
  }
}

}  // namespace anchoring::pipeline
