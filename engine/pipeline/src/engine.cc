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
  if (!options.classifier && options.make_classifier) {
    ANCHORING_ASSIGN_OR_RETURN(options.classifier, options.make_classifier());
  }
  std::unique_ptr<history::Store> store;
  if (!options.db_path.empty()) {
    ANCHORING_ASSIGN_OR_RETURN(store, history::Store::Open(options.db_path, options.store));
  }
  auto engine = std::unique_ptr<Engine>(new Engine(std::move(source), options, clock, std::move(store)));
  if (engine->store_) {
    // Continue where the last run stopped: same anchors (as lost until seen
    // again), same symbol counters.
    ANCHORING_ASSIGN_OR_RETURN(history::StoredState state, engine->store_->LoadState());
    LOG_INFO << "history " << options.db_path << ": " << state.anchors.size() << " anchors restored";
    engine->anchorer_.Restore(std::move(state.anchors), std::move(state.symbol_counters));
    engine->snapshot_ = engine->anchorer_.snapshot();
    engine->status_.anchors = engine->snapshot_->anchors.size();
  }
  return engine;
}

Engine::Engine(std::unique_ptr<sensor::FrameSource> source, EngineOptions options, Clock& clock,
               std::unique_ptr<history::Store> store)
    : options_(options),
      clock_(clock),
      player_(std::move(source), options.playback, clock),
      store_(std::move(store)),
      perceiver_(options.perceiver, options.classifier),
      anchorer_(options.anchorer),
      snapshot_(anchorer_.snapshot()) {
  status_.source = player_.source().description();
  status_.started = clock_.Now();
  status_.db_path = options.db_path;
}

PerceptSet Engine::Perceive(const Frame& frame) {
  Result<PerceptSet> percepts = perceiver_.Perceive(frame);
  if (percepts.ok()) return std::move(percepts).value();
  // A malformed frame is logged and skipped: anchoring sees an empty frame,
  // so lifespans still run.
  LOG_WARNING << "frame " << frame.sequence << ": " << percepts.status();
  PerceptSet none;
  none.frame_sequence = frame.sequence;
  none.stamp = frame.stamp;
  return none;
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
    // The stages, in order, on this thread: perception, anchoring, history.
    const auto t0 = std::chrono::steady_clock::now();
    const PerceptSet percepts = Perceive(*frame);
    const auto t1 = std::chrono::steady_clock::now();
    anchors::AnchorDelta delta = anchorer_.Update(percepts);
    std::shared_ptr<const anchors::AnchorSet> snapshot = anchorer_.snapshot();
    const auto t2 = std::chrono::steady_clock::now();
    if (store_) store_->Append(std::move(delta));
    {
      std::lock_guard lock(snapshot_mutex_);
      snapshot_ = snapshot;
    }
    std::lock_guard lock(mutex_);
    status_.percepts = percepts.percepts.size();
    status_.anchors = snapshot->anchors.size();
    status_.perception_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    status_.anchoring_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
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

std::shared_ptr<const anchors::AnchorSet> Engine::anchors() const {
  std::lock_guard lock(snapshot_mutex_);
  return snapshot_;
}

namespace {
Status NoHistory() {
  return FailedPreconditionError("anchord keeps no history in this run (start it with --db)");
}
}  // namespace

Result<history::AnchorRecord> Engine::FindAnchor(const AnchorId& id) const {
  const std::shared_ptr<const anchors::AnchorSet> set = anchors();
  if (const anchors::Anchor* a = set->Find(id)) {
    history::AnchorRecord r;
    r.anchor = *a;
    r.state = anchors::AnchorStateName(a->state);
    return r;
  }
  if (store_) return store_->FindAnchor(id);
  return NotFoundError("anchor '" + id.value() + "' does not exist").WithDetail("anchor_id", id.value());
}

Result<std::vector<history::AnchorRecord>> Engine::AnchorsAt(Time t, const std::optional<std::string>& category) const {
  if (!store_) return NoHistory();
  return store_->AnchorsAt(t, category);
}

Result<std::vector<history::PositionRecord>> Engine::History(const AnchorId& id, Time from, Time to,
                                                             std::size_t limit) const {
  if (!store_) return NoHistory();
  return store_->History(id, from, to, limit);
}

Result<std::vector<history::EventRecord>> Engine::Events(const history::EventQuery& query) const {
  if (!store_) return NoHistory();
  return store_->Events(query);
}

Status Engine::FlushHistory() { return store_ ? store_->Flush() : OkStatus(); }

void Engine::LogStats(std::stop_token stop) {
  SystemClock wall;
  Time next = wall.Now();
  while (true) {
    next += std::chrono::seconds(1);
    if (!wall.SleepUntil(next, stop)) return;
    const EngineStatus s = status();
    char line[256];
    std::snprintf(line, sizeof line,
                  "stats: frames=%llu rate=%.1fHz size=%dx%d source=%s percepts=%zu anchors=%zu "
                  "perception=%.1fms anchoring=%.2fms",
                  static_cast<unsigned long long>(s.frames_received), s.frame_rate, s.frame_width, s.frame_height,
                  SourceStateName(s.source_state), s.percepts, s.anchors, s.perception_ms, s.anchoring_ms);
    LOG_INFO << line;
  }
}

}  // namespace anchoring::pipeline
