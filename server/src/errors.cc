#include "errors.h"

namespace anchoring::server {

int HttpStatusFor(const Status& status) {
  switch (status.code()) {
    case StatusCode::kOk: return 200;
    case StatusCode::kInvalidArgument:
      return status.details().count("content_type") ? 415 : status.details().count("words") ? 422 : 400;
    case StatusCode::kFailedPrecondition:
    case StatusCode::kOutOfRange: return 400;
    case StatusCode::kUnauthenticated: return 401;
    case StatusCode::kPermissionDenied: return 403;
    case StatusCode::kNotFound: return 404;
    case StatusCode::kAlreadyExists:
    case StatusCode::kAborted: return 409;
    case StatusCode::kResourceExhausted: return status.details().count("limit") ? 413 : 429;
    case StatusCode::kCancelled: return 499;
    case StatusCode::kUnimplemented: return 501;
    case StatusCode::kUnavailable: return 503;
    case StatusCode::kDeadlineExceeded: return 504;
    case StatusCode::kUnknown:
    case StatusCode::kInternal:
    case StatusCode::kDataLoss: return 500;
  }
  return 500;
}

namespace {

// An error may quote what the client sent, cut to a length: keep it valid
// UTF-8 (invalid bytes become U+FFFD), so that the error body always
// serialises (nlohmann's dump() throws on invalid UTF-8).
std::string Utf8(const std::string& text) {
  const std::string quoted = nlohmann::json(text).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return nlohmann::json::parse(quoted).get<std::string>();
}

}  // namespace

nlohmann::json ErrorJson(const Status& status, const std::string& request_id) {
  nlohmann::json details = nlohmann::json::object();
  for (const auto& [key, value] : status.details()) details[Utf8(key)] = Utf8(value);
  return {{"error",
           {{"code", HttpStatusFor(status)},
            {"status", std::string(StatusCodeName(status.code()))},
            {"message", Utf8(status.message())},
            {"details", std::move(details)},
            {"request_id", request_id}}}};
}

nlohmann::json MethodNotAllowedJson(const std::string& method, const std::string& path, const std::string& allow,
                                    const std::string& request_id) {
  return {{"error",
           {{"code", 405},
            {"status", "METHOD_NOT_ALLOWED"},
            {"message", Utf8("method " + method + " is not allowed on " + path + "; allowed: " + allow)},
            {"details", {{"method", Utf8(method)}, {"allow", allow}}},
            {"request_id", request_id}}}};
}

}  // namespace anchoring::server
