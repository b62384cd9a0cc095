// GET /metrics (Prometheus text exposition format 0.0.4) and the plain-HTTP
// answer of GET /api/v1/stream (which needs a WebSocket upgrade).
#include <cstdio>
#include <sstream>

#include "handlers/handlers.h"
#include "json_codec.h"

namespace anchoring::server {

namespace {

std::string Number(double value) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", value);
  return buf;
}

// A label value: backslash, double quote and newline escaped.
std::string Label(const std::string& value) {
  std::string out;
  for (char c : value) {
    if (c == '\\' || c == '"') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out;
}

void Metric(std::ostringstream& out, const char* name, const char* type, const char* help) {
  out << "# HELP " << name << " " << help << "\n# TYPE " << name << " " << type << "\n";
}

std::string RouteLabel(const std::string& route) { return Label(route.empty() ? "unmatched" : route); }

}  // namespace

std::string MetricsText(const pipeline::EngineStatus& s, const MetricsSnapshot& m) {
  std::ostringstream out;
  Metric(out, "anchord_frames_received_total", "counter", "Frames the pipeline has processed.");
  out << "anchord_frames_received_total " << s.frames_received << "\n";
  Metric(out, "anchord_frame_rate_hz", "gauge", "Frames per second over the last 2 s.");
  out << "anchord_frame_rate_hz " << Number(s.frame_rate) << "\n";
  Metric(out, "anchord_stage_ms", "gauge", "The last frame's time in each pipeline stage, in milliseconds.");
  out << "anchord_stage_ms{stage=\"perception\"} " << Number(s.perception_ms) << "\n";
  out << "anchord_stage_ms{stage=\"anchoring\"} " << Number(s.anchoring_ms) << "\n";
  Metric(out, "anchord_anchors", "gauge", "Anchors known now (active and lost).");
  out << "anchord_anchors " << s.anchors << "\n";
  Metric(out, "anchord_percepts", "gauge", "Percepts in the last frame.");
  out << "anchord_percepts " << s.percepts << "\n";
  Metric(out, "anchord_live_actions", "gauge", "Actions being recognised now.");
  out << "anchord_live_actions " << s.live_actions << "\n";
  Metric(out, "anchord_stream_clients", "gauge", "WebSocket stream clients connected now.");
  out << "anchord_stream_clients " << m.stream_connected << "\n";
  Metric(out, "anchord_stream_clients_accepted_total", "counter", "WebSocket stream clients accepted.");
  out << "anchord_stream_clients_accepted_total " << m.stream_accepted << "\n";
  Metric(out, "anchord_stream_clients_dropped_total", "counter",
         "WebSocket stream clients the server closed: too far behind, or silent past the idle timeout.");
  out << "anchord_stream_clients_dropped_total " << m.stream_dropped << "\n";
  Metric(out, "anchord_stream_messages_total", "counter", "Messages written to WebSocket stream clients.");
  out << "anchord_stream_messages_total " << m.stream_messages << "\n";
  Metric(out, "anchord_stream_messages_thinned_total", "counter",
         "Messages dropped from a slow client's queue because a newer one replaced them.");
  out << "anchord_stream_messages_thinned_total " << m.stream_thinned << "\n";
  Metric(out, "anchord_http_requests_total", "counter", "HTTP requests answered, by route pattern and status.");
  for (const auto& [key, count] : m.requests)
    out << "anchord_http_requests_total{route=\"" << RouteLabel(key.first) << "\",status=\"" << key.second << "\"} "
        << count << "\n";
  Metric(out, "anchord_http_request_duration_seconds", "histogram",
         "From the end of a request's read to the end of its response's write, by route pattern.");
  for (const auto& [route, l] : m.latency) {
    const std::string r = RouteLabel(route);
    for (std::size_t i = 0; i < kLatencyBuckets.size(); ++i)
      out << "anchord_http_request_duration_seconds_bucket{route=\"" << r << "\",le=\"" << Number(kLatencyBuckets[i])
          << "\"} " << l.buckets[i] << "\n";
    out << "anchord_http_request_duration_seconds_bucket{route=\"" << r << "\",le=\"+Inf\"} " << l.count << "\n";
    out << "anchord_http_request_duration_seconds_sum{route=\"" << r << "\"} " << Number(l.sum_s) << "\n";
    out << "anchord_http_request_duration_seconds_count{route=\"" << r << "\"} " << l.count << "\n";
  }
  return out.str();
}

Result<Reply> GetMetrics(const ApiRequest& request, const pipeline::Engine& engine, const Metrics& metrics) {
  ANCHORING_RETURN_IF_ERROR(RejectQuery(request, {}));
  Reply reply;
  reply.text = MetricsText(engine.status(), metrics.Snapshot());
  reply.content_type = "text/plain; version=0.0.4; charset=utf-8";
  return reply;
}

Result<nlohmann::json> GetStreamWithoutUpgrade(const ApiRequest&) {
  return FailedPreconditionError("/api/v1/stream is a WebSocket: connect with an upgrade (Upgrade: websocket)")
      .WithDetail("field", "Upgrade");
}

}  // namespace anchoring::server
