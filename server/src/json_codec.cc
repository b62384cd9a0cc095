#include "json_codec.h"

#include <cmath>

namespace anchoring::server {

namespace {
double Round(double value, double scale) { return std::round(value * scale) / scale; }
}  // namespace

nlohmann::json HealthJson(const pipeline::EngineStatus& s, const std::string& version, Time now) {
  nlohmann::json body = {
      {"status", "ok"},
      {"version", version},
      {"source", s.source},
      {"source_state", pipeline::SourceStateName(s.source_state)},
      {"frames_received", s.frames_received},
      {"frame_rate", Round(s.frame_rate, 100)},
      {"frame_width", s.frame_width},
      {"frame_height", s.frame_height},
      {"uptime_s", Round(ToSeconds(now - s.started), 1000)},
  };
  body["last_frame_stamp"] = s.frames_received > 0 ? nlohmann::json(ToSeconds(s.last_frame_stamp)) : nlohmann::json();
  if (!s.source_error.empty()) body["source_error"] = s.source_error;
  return body;
}

Status RejectQuery(const ApiRequest& request, std::initializer_list<const char*> allowed) {
  for (const auto& [key, value] : request.query) {
    bool known = false;
    for (const char* name : allowed) known |= key == name;
    if (!known) return InvalidArgumentError("unknown query parameter '" + key + "'").WithDetail("field", key);
  }
  return OkStatus();
}

}  // namespace anchoring::server
