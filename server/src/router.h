// Router: (method, path pattern) -> handler, and the one function that turns a
// handler's Result<json> into a status code and body.
//
// Patterns are literal segments and {name} captures: "/api/v1/anchors/{anchor_id}".
// Unknown paths answer 404 NOT_FOUND, known paths with another method 405 with
// an Allow header, both in the JSON error shape. A handler that throws answers
// 500 INTERNAL; the exception text goes to the log, never to the client.
// Before a matched route's handler runs, the router runs its checks (AddCheck):
// the server installs the write rules there (bearer token, Content-Type,
// UTF-8 and strict JSON bodies; security.h), so a route added later gets them
// without doing anything.
// Routes are added before serving; Dispatch() is then const and thread-safe.
#ifndef ANCHORING_SERVER_SRC_ROUTER_H_
#define ANCHORING_SERVER_SRC_ROUTER_H_

#include <functional>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "anchoring/core/status.h"

namespace anchoring::server {

struct ApiRequest {
  std::string method;                         // "GET", "POST", ...
  std::string path;                           // decoded, without the query
  std::map<std::string, std::string> params;  // {name} captures
  std::map<std::string, std::string> query;   // decoded query parameters
  std::string body;
  std::string request_id;
  std::map<std::string, std::string> headers;  // lower-case names; those the checks read (authorization, content-type)
};

struct ApiResponse {
  int status = 200;
  std::string content_type = "application/json";
  std::string body;
  std::vector<std::pair<std::string, std::string>> headers;
  std::string route;  // the matched route's pattern, for the metrics; "" when none matched
};

using Handler = std::function<Result<nlohmann::json>(const ApiRequest&)>;

/// A body with response headers, for the handlers that set some (such as
/// the ConceptNet proxy's X-Anchord-Source).
struct Reply {
  nlohmann::json body;
  std::vector<std::pair<std::string, std::string>> headers;
  int status = 200;  // 201 for a POST that created something
  /// When set, sent as the body instead of `body`, with `content_type`
  /// (GET /metrics' text format).
  std::optional<std::string> text;
  std::string content_type;
};
using ReplyHandler = std::function<Result<Reply>(const ApiRequest&)>;

/// Splits "/a/b?x=1&y=%20" into a decoded path and query. kInvalidArgument for
/// bad percent-encoding, a NUL, a ".." segment (no path escapes anywhere), or
/// a decoded path (field "path") or query parameter (field: its name, or
/// "query" when the name itself is bad) that is not UTF-8.
Status ParseTarget(std::string_view target, std::string& path, std::map<std::string, std::string>& query);

class Router {
 public:
  void Add(std::string method, std::string pattern, Handler handler);
  void AddWithHeaders(std::string method, std::string pattern, ReplyHandler handler);

  /// A check run, in the order added, on every request that matches a route
  /// (method and path) before its handler; the first failure is the response.
  using Check = std::function<Status(const ApiRequest&)>;
  void AddCheck(Check check);

  /// Answers the GET requests whose path no route matches and does not
  /// start with /api/ (the dashboard's static files); without one, they are 404. Its responses count under
  /// the route name `static` in the metrics.
  void SetFallback(ReplyHandler handler);

  /// The route table: (method, pattern) in the order added, for the test that
  /// every route is documented in schema/api/openapi.json and back.
  std::vector<std::pair<std::string, std::string>> routes() const;

  /// True when some route's pattern matches `path` (any method).
  bool Matches(const std::string& path) const;

  /// Routes one request; request.path and query must be parsed already.
  ApiResponse Dispatch(ApiRequest request) const;

  /// The response for a failed Status, in the JSON error shape (with
  /// WWW-Authenticate: Bearer for kUnauthenticated, RFC 6750).
  static ApiResponse ErrorResponse(const Status& status, const std::string& request_id);

 private:
  struct Route {
    std::string method;
    std::vector<std::string> segments;  // "{name}" marks a capture
    std::string pattern;
    ReplyHandler handler;
  };
  static bool Match(const Route& route, const std::vector<std::string>& segments,
                    std::map<std::string, std::string>* params);
  static ApiResponse Respond(const ReplyHandler& handler, const ApiRequest& request, const std::string& pattern);
  std::vector<Route> routes_;
  std::vector<Check> checks_;
  ReplyHandler fallback_;
};

}  // namespace anchoring::server

#endif  // ANCHORING_SERVER_SRC_ROUTER_H_
