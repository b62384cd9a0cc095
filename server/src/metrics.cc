#include "metrics.h"

namespace anchoring::server {

void Metrics::RecordRequest(const std::string& route, int status, double seconds) {
  std::lock_guard lock(mutex_);
  ++requests_[{route, status}];
  RouteLatency& l = latency_[route];
  for (std::size_t i = 0; i < kLatencyBuckets.size(); ++i)
    if (seconds <= kLatencyBuckets[i]) ++l.buckets[i];
  ++l.count;
  l.sum_s += seconds;
}

MetricsSnapshot Metrics::Snapshot() const {
  MetricsSnapshot s;
  {
    std::lock_guard lock(mutex_);
    s.requests = requests_;
    s.latency = latency_;
  }
  s.stream_connected = stream_connected.load();
  s.stream_accepted = stream_accepted.load();
  s.stream_dropped = stream_dropped.load();
  s.stream_messages = stream_messages.load();
  s.stream_thinned = stream_thinned.load();
  return s;
}

}  // namespace anchoring::server
