#include "router.h"

#include "anchoring/core/log.h"
#include "errors.h"
#include "security.h"

namespace anchoring::server {

namespace {

std::vector<std::string> SplitPath(const std::string& path) {
  std::vector<std::string> segments;
  std::size_t begin = 1;  // paths start with '/'
  while (begin <= path.size()) {
    const std::size_t slash = path.find('/', begin);
    const std::size_t end = slash == std::string::npos ? path.size() : slash;
    if (end > begin) segments.push_back(path.substr(begin, end - begin));
    if (slash == std::string::npos) break;
    begin = slash + 1;
  }
  return segments;
}

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

Status BadTarget(std::string why) { return InvalidArgumentError(std::move(why)).WithDetail("field", "path"); }

Result<std::string> Decode(std::string_view text, bool plus_is_space) {
  std::string out;
  out.reserve(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    char c = text[i];
    if (c == '%') {
      if (i + 2 >= text.size()) return BadTarget("truncated percent-encoding in the request target");
      const int hi = HexValue(text[i + 1]);
      const int lo = HexValue(text[i + 2]);
      if (hi < 0 || lo < 0) return BadTarget("bad percent-encoding in the request target");
      c = static_cast<char>(hi * 16 + lo);
      i += 2;
    } else if (c == '+' && plus_is_space) {
      c = ' ';
    }
    if (c == '\0') return BadTarget("NUL in the request target");
    out.push_back(c);
  }
  return out;
}

}  // namespace

Status ParseTarget(std::string_view target, std::string& path, std::map<std::string, std::string>& query) {
  if (target.empty() || target.front() != '/') return BadTarget("the request target must start with '/'");
  const std::size_t q = target.find('?');
  ANCHORING_ASSIGN_OR_RETURN(path, Decode(target.substr(0, q), /*plus_is_space=*/false));
  for (const std::string& segment : SplitPath(path))
    if (segment == "..") return BadTarget("'..' is not allowed in a path");
  if (const auto bad = FirstInvalidUtf8(path))
    return BadTarget("the path is not valid UTF-8 (byte " + std::to_string(*bad) + " after decoding)");
  query.clear();
  if (q == std::string_view::npos) return OkStatus();
  std::string_view rest = target.substr(q + 1);
  while (!rest.empty()) {
    const std::size_t amp = rest.find('&');
    const std::string_view pair = rest.substr(0, amp);
    rest = amp == std::string_view::npos ? std::string_view() : rest.substr(amp + 1);
    if (pair.empty()) continue;
    const std::size_t eq = pair.find('=');
    ANCHORING_ASSIGN_OR_RETURN(std::string key, Decode(pair.substr(0, eq), true));
    if (FirstInvalidUtf8(key))
      return InvalidArgumentError("a query parameter's name is not valid UTF-8").WithDetail("field", "query");
    std::string value;
    if (eq != std::string_view::npos) {
      ANCHORING_ASSIGN_OR_RETURN(value, Decode(pair.substr(eq + 1), true));
    }
    if (FirstInvalidUtf8(value))
      return InvalidArgumentError("query parameter '" + key + "' is not valid UTF-8").WithDetail("field", key);
    if (query.count(key))
      return InvalidArgumentError("query parameter '" + key + "' is given twice").WithDetail("field", key);
    query.emplace(std::move(key), std::move(value));
  }
  return OkStatus();
}

void Router::Add(std::string method, std::string pattern, Handler handler) {
  AddWithHeaders(std::move(method), std::move(pattern), [handler = std::move(handler)](const ApiRequest& r) -> Result<Reply> {
    ANCHORING_ASSIGN_OR_RETURN(nlohmann::json body, handler(r));
    Reply reply;
    reply.body = std::move(body);
    return reply;
  });
}

void Router::AddWithHeaders(std::string method, std::string pattern, ReplyHandler handler) {
  std::vector<std::string> segments = SplitPath(pattern);
  routes_.push_back({std::move(method), std::move(segments), std::move(pattern), std::move(handler)});
}

void Router::AddCheck(Check check) { checks_.push_back(std::move(check)); }

std::vector<std::pair<std::string, std::string>> Router::routes() const {
  std::vector<std::pair<std::string, std::string>> table;
  for (const Route& route : routes_) {
    std::string pattern;
    for (const std::string& segment : route.segments) pattern += "/" + segment;
    table.emplace_back(route.method, pattern.empty() ? "/" : pattern);
  }
  return table;
}

bool Router::Match(const Route& route, const std::vector<std::string>& segments,
                   std::map<std::string, std::string>* params) {
  if (route.segments.size() != segments.size()) return false;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const std::string& want = route.segments[i];
    if (want.size() > 2 && want.front() == '{' && want.back() == '}') {
      if (params) (*params)[want.substr(1, want.size() - 2)] = segments[i];
    } else if (want != segments[i]) {
      return false;
    }
  }
  return true;
}

bool Router::Matches(const std::string& path) const {
  const std::vector<std::string> segments = SplitPath(path);
  for (const Route& route : routes_)
    if (Match(route, segments, nullptr)) return true;
  return false;
}

ApiResponse Router::ErrorResponse(const Status& status, const std::string& request_id) {
  ApiResponse response;
  response.status = HttpStatusFor(status);
  response.body = ErrorJson(status, request_id).dump();
  if (status.code() == StatusCode::kUnauthenticated)
    response.headers.emplace_back("WWW-Authenticate", "Bearer realm=\"anchord\"");
  return response;
}

ApiResponse Router::Dispatch(ApiRequest request) const {
  const std::vector<std::string> segments = SplitPath(request.path);
  std::string allow;
  std::string matched_pattern;  // of a route with another method, for the 405's metrics
  for (const Route& route : routes_) {
    std::map<std::string, std::string> params;
    if (!Match(route, segments, &params)) continue;
    if (route.method != request.method) {
      matched_pattern = route.pattern;
      if (allow.find(route.method) == std::string::npos) allow += (allow.empty() ? "" : ", ") + route.method;
      continue;
    }
    request.params = std::move(params);
    try {
      for (const Check& check : checks_)
        if (Status s = check(request); !s.ok()) return ErrorResponse(s, request.request_id);
    } catch (const std::exception& e) {
      LOG_ERROR << "request " << request.request_id << " " << request.method << " " << request.path
                << " threw in a check: " << e.what();
      return ErrorResponse(InternalError("internal error; see the daemon log for request " + request.request_id),
                           request.request_id);
    }
    return Respond(route.handler, request, route.pattern);
  }
  if (!allow.empty()) {
    ApiResponse response;
    response.status = 405;
    response.body = MethodNotAllowedJson(request.method, request.path, allow, request.request_id).dump();
    response.headers.emplace_back("Allow", allow);
    response.route = matched_pattern;
    return response;
  }
  if (fallback_ && request.method == "GET" && request.path.rfind("/api/", 0) != 0) return Respond(fallback_, request, "static");
  return ErrorResponse(NotFoundError("no route for " + request.path).WithDetail("path", request.path),
                       request.request_id);
}

void Router::SetFallback(ReplyHandler handler) { fallback_ = std::move(handler); }

ApiResponse Router::Respond(const ReplyHandler& handler, const ApiRequest& request, const std::string& pattern) {
  try {
    Result<Reply> result = handler(request);
    if (!result.ok()) {
      ApiResponse error = ErrorResponse(result.status(), request.request_id);
      error.route = pattern;
      return error;
    }
    ApiResponse response;
    response.status = result->status;
    response.route = pattern;
    if (result->text) {
      response.body = std::move(*result->text);
      response.content_type = result->content_type;
    } else {
      response.body = result->body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    }
    response.headers = std::move(result->headers);
    return response;
  } catch (const std::exception& e) {
    LOG_ERROR << "request " << request.request_id << " " << request.method << " " << request.path
              << " threw: " << e.what();
    ApiResponse error = ErrorResponse(
        InternalError("internal error; see the daemon log for request " + request.request_id), request.request_id);
    error.route = pattern;
    return error;
  }
}

}  // namespace anchoring::server
