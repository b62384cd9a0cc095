// Metrics: the server's own counters for GET /metrics (requests by route
// pattern and status, request latency, WebSocket clients), kept in
// SharedState. The engine's figures (frames, stage times, anchors) come from
// Engine::status() when the handler formats the page.
// Thread-safe: sessions record from any io thread; the handler reads a copy.
#ifndef ANCHORING_SERVER_SRC_METRICS_H_
#define ANCHORING_SERVER_SRC_METRICS_H_

#include <array>
#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <utility>

namespace anchoring::server {

/// The latency histogram's upper bounds in seconds (Prometheus "le"); a
/// last bucket, +Inf, counts every request.
inline constexpr std::array<double, 12> kLatencyBuckets = {0.0001, 0.00025, 0.0005, 0.001, 0.0025, 0.005,
                                                           0.01,   0.025,   0.05,   0.1,   0.5,    1.0};

struct RouteLatency {
  std::array<std::uint64_t, kLatencyBuckets.size()> buckets{};  // cumulative counts, as Prometheus shows them
  std::uint64_t count = 0;
  double sum_s = 0.0;
};

struct MetricsSnapshot {
  std::map<std::pair<std::string, int>, std::uint64_t> requests;  // (route pattern, status) -> count
  std::map<std::string, RouteLatency> latency;                    // by route pattern
  std::uint64_t stream_connected = 0;  // WebSocket clients now
  std::uint64_t stream_accepted = 0;   // since start
  std::uint64_t stream_dropped = 0;    // closed by the server: too far behind, or silent past the idle timeout
  std::uint64_t stream_messages = 0;   // messages written to clients
  std::uint64_t stream_thinned = 0;    // messages a newer one replaced in a slow client's queue
};

class Metrics {
 public:
  /// One answered request: its route pattern ("" when no route matched),
  /// status and the time from the end of its read to the end of its write.
  void RecordRequest(const std::string& route, int status, double seconds);
  MetricsSnapshot Snapshot() const;

  std::atomic<std::uint64_t> stream_connected{0};
  std::atomic<std::uint64_t> stream_accepted{0};
  std::atomic<std::uint64_t> stream_dropped{0};
  std::atomic<std::uint64_t> stream_messages{0};
  std::atomic<std::uint64_t> stream_thinned{0};

 private:
  mutable std::mutex mutex_;  // guards requests_ and latency_
  std::map<std::pair<std::string, int>, std::uint64_t> requests_;
  std::map<std::string, RouteLatency> latency_;
};

}  // namespace anchoring::server

#endif  // ANCHORING_SERVER_SRC_METRICS_H_
