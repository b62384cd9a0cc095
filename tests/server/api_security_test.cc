// Bad input and the security rules through the real server (issue 8, Done
// means): each case checks the exact status and JSON error body, and that the
// daemon goes on serving (GET /api/v1/health answers 200 afterwards). Writes
// are tested on a small write route that the test adds to the router: the
// rules (token, Content-Type, UTF-8, strict JSON) are the router's, so every
// write route gets them without asking.
#include "anchoring/server/server.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <regex>

#include "router.h"
#include "served_engine.h"

namespace anchoring::server {
namespace {

using nlohmann::json;

constexpr const char* kToken = "test-token-0123456789abcdef";

class NoFrames final : public sensor::FrameSource {
 public:
  Status Open() override { return OkStatus(); }
  Result<Frame> Next() override { return OutOfRangeError("end"); }
  std::string description() const override { return "none"; }
};

// POST /api/v1/test/labels {"text": string[, "from": number]}: a write route
// of the test's own, checking its fields the way a handler does (a JSON
// Pointer in details.field). The transport's checks have run before it.
void AddTestRoutes(Router& router) {
  router.Add("POST", "/api/v1/test/labels", [](const ApiRequest& r) -> Result<json> {
    const json body = json::parse(r.body);
    if (!body.is_object()) return InvalidArgumentError("the body must be an object").WithDetail("field", "");
    for (const auto& [key, value] : body.items())
      if (key != "text" && key != "from") return InvalidArgumentError("unknown field '" + key + "'").WithDetail("field", "/" + key);
    if (!body.contains("text") || !body["text"].is_string())
      return InvalidArgumentError("'text' must be a string").WithDetail("field", "/text");
    if (body.contains("from") && !body["from"].is_number())
      return InvalidArgumentError("'from' must be a number").WithDetail("field", "/from");
    return json{{"text", body["text"]}};
  });
}

class SecurityApiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ServerOptions options;
    options.token = kToken;
    options.read_timeout_s = 1;  // the slow-loris case waits for it
    pipeline::EngineOptions engine_options;
    ASSERT_TRUE(served_.Start(std::make_unique<NoFrames>(), engine_options, clock_, options, AddTestRoutes).ok());
  }

  client::Response Send(const std::string& method, const std::string& target, const std::string& body = "",
                        std::map<std::string, std::string> headers = {}, const std::string& token = kToken) {
    client::Client client("127.0.0.1", served_.port(), token);
    Result<client::Response> r = client.Request(method, target, body, headers);
    EXPECT_TRUE(r.ok()) << r.status();
    return r.ok() ? *r : client::Response{};
  }
  client::Response PostJson(const std::string& body, const std::string& token = kToken) {
    return Send("POST", "/api/v1/test/labels", body, {{"Content-Type", "application/json"}}, token);
  }

  // The response is `code` with exactly this error (request_id checked for shape).
  static void ExpectError(const client::Response& r, int code, const char* status, const std::string& message,
                          const json& details) {
    EXPECT_EQ(r.status, code) << r.body;
    EXPECT_EQ(r.headers.count("content-type") ? r.headers.at("content-type") : "", "application/json");
    json body = r.json();
    ASSERT_TRUE(body.contains("error")) << r.body;
    EXPECT_TRUE(std::regex_match(body["error"].value("request_id", ""), std::regex("[0-9a-f]{8}"))) << r.body;
    body["error"].erase("request_id");
    EXPECT_EQ(body, json({{"error", {{"code", code}, {"status", status}, {"message", message}, {"details", details}}}}));
  }

  void ExpectStillServing() {
    const client::Response health = Send("GET", "/api/v1/health", "", {}, "");
    EXPECT_EQ(health.status, 200) << health.body;
    EXPECT_EQ(health.json()["status"], "ok");
  }

  SystemClock clock_;
  ServedEngine served_{"api_security"};
};

// The write route works when everything is right (so the failures below are the checks').
TEST_F(SecurityApiTest, AWellFormedWriteWithTheTokenIs200) {
  const client::Response r = PostJson(R"({"text": "I am stirring", "from": 1.5})");
  EXPECT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.json(), json({{"text", "I am stirring"}}));
}

TEST_F(SecurityApiTest, MalformedJsonIs400) {
  ExpectError(PostJson(R"({"text": "stir")"), 400, "INVALID_ARGUMENT",
              "the request body is not strict JSON: syntax error at byte 15", {{"field", "body"}});
  ExpectStillServing();
}

TEST_F(SecurityApiTest, DuplicateKeysAre400) {
  ExpectError(PostJson(R"({"text": "stir", "text": "pour"})"), 400, "INVALID_ARGUMENT",
              "the request body is not strict JSON: the key 'text' is given twice", {{"field", "body"}});
  ExpectStillServing();
}

// A repeated key quoted in the message is cut at 64 bytes; cut inside a
// character it made an error body that was not UTF-8, whose serialisation
// threw out of the event loop and ended the daemon (found in review).
TEST_F(SecurityApiTest, ALongRepeatedNonAsciiKeyIs400AndTheDaemonLives) {
  std::string key = "a";
  for (int i = 0; i < 40; ++i) key += "\xc3\xa9";  // é: byte 64 falls inside one
  ExpectError(PostJson("{\"" + key + "\": 1, \"" + key + "\": 2}"), 400, "INVALID_ARGUMENT",
              "the request body is not strict JSON: the key '" + key.substr(0, 63) + "' is given twice",
              {{"field", "body"}});
  ExpectStillServing();
}

TEST_F(SecurityApiTest, WrongTypeIs400NamingTheField) {
  ExpectError(PostJson(R"({"text": 5})"), 400, "INVALID_ARGUMENT", "'text' must be a string", {{"field", "/text"}});
  ExpectStillServing();
}

TEST_F(SecurityApiTest, UnknownBodyFieldIs400NamingIt) {
  ExpectError(PostJson(R"({"text": "stir", "colour": "red"})"), 400, "INVALID_ARGUMENT", "unknown field 'colour'",
              {{"field", "/colour"}});
  ExpectStillServing();
}

TEST_F(SecurityApiTest, UnknownQueryParameterIs400NamingIt) {
  ExpectError(Send("GET", "/api/v1/anchors?colour=red"), 400, "INVALID_ARGUMENT", "unknown query parameter 'colour'",
              {{"field", "colour"}});
  ExpectStillServing();
}

TEST_F(SecurityApiTest, TenMegabyteBodyIs413) {
  ExpectError(PostJson(std::string(10 << 20, ' ')), 413, "RESOURCE_EXHAUSTED",
              "the request body is over the limit of 1048576 bytes", {{"field", "body"}, {"limit", "1048576"}});
  ExpectStillServing();
}

TEST_F(SecurityApiTest, InvalidUtf8BodyIs400) {
  ExpectError(PostJson("{\"text\": \"caf\xe9\"}"), 400, "INVALID_ARGUMENT",
              "the request body is not valid UTF-8 (byte 13)", {{"field", "body"}, {"offset", "13"}});
  ExpectStillServing();
}

TEST_F(SecurityApiTest, InvalidUtf8InPathOrQueryIs400) {
  ExpectError(Send("GET", "/api/v1/anchors/caf%E9"), 400, "INVALID_ARGUMENT",
              "the path is not valid UTF-8 (byte 19 after decoding)", {{"field", "path"}});
  ExpectError(Send("GET", "/api/v1/anchors?category=caf%E9"), 400, "INVALID_ARGUMENT",
              "query parameter 'category' is not valid UTF-8", {{"field", "category"}});
  ExpectError(Send("GET", "/api/v1/anchors?%FF=1"), 400, "INVALID_ARGUMENT",
              "a query parameter's name is not valid UTF-8", {{"field", "query"}});
  ExpectStillServing();
}

// No path escapes, however '..' is spelled; a doubly encoded one is a literal
// "%2e%2e" segment that no route has.
TEST_F(SecurityApiTest, PathTraversalIs400) {
  for (const char* target : {"/../../etc/passwd", "/api/v1/../../etc/passwd", "/%2e%2e/%2e%2e/etc/passwd",
                             "/api/v1/%2E%2E/%2E%2E/etc/passwd", "/api/v1/.%2e/etc/passwd", "/api/v1/%2e./etc/passwd",
                             "/api/v1/..%2f..%2fetc%2fpasswd", "/api/v1/anchors/..", "/api/v1/anchors/%2e%2e?x=1"}) {
    SCOPED_TRACE(target);
    ExpectError(Send("GET", target), 400, "INVALID_ARGUMENT", "'..' is not allowed in a path", {{"field", "path"}});
  }
  ExpectError(Send("GET", "/api/v1/%252e%252e/etc/passwd"), 404, "NOT_FOUND", "no route for /api/v1/%2e%2e/etc/passwd",
              {{"path", "/api/v1/%2e%2e/etc/passwd"}});
  ExpectStillServing();
}

TEST_F(SecurityApiTest, MissingTokenIs401) {
  const client::Response r = PostJson(R"({"text": "stir"})", /*token=*/"");
  ExpectError(r, 401, "UNAUTHENTICATED",
              "this request changes the daemon's state and needs 'Authorization: Bearer TOKEN'",
              {{"field", "Authorization"}});
  EXPECT_EQ(r.headers.at("www-authenticate"), "Bearer realm=\"anchord\"");
  ExpectError(Send("POST", "/api/v1/test/labels", R"({"text": "stir"})",
                   {{"Content-Type", "application/json"}, {"Authorization", std::string("Basic ") + kToken}}, ""),
              401, "UNAUTHENTICATED", "the Authorization header is not a bearer token ('Bearer TOKEN')",
              {{"field", "Authorization"}});
  ExpectStillServing();
}

TEST_F(SecurityApiTest, WrongTokenIs403) {
  for (const std::string token : {"test-token-0123456789abcdeX", "test-token-0123456789abcde", "x"}) {
    SCOPED_TRACE(token);
    ExpectError(PostJson(R"({"text": "stir"})", token), 403, "PERMISSION_DENIED",
                "the bearer token is not the daemon's token", {{"field", "Authorization"}});
  }
  ExpectStillServing();
}

// The token guards every write method, before the body is looked at; reads stay open.
TEST_F(SecurityApiTest, TokenGuardsWritesOnlyAndComesFirst) {
  EXPECT_EQ(PostJson("not json", /*token=*/"").status, 401);
  EXPECT_EQ(Send("GET", "/api/v1/anchors", "", {}, "").status, 200);
  EXPECT_EQ(Send("GET", "/api/v1/openapi.json", "", {}, "").status, 200);
}

// The token is checked on the header, before the body: a write that announces
// a body it never sends still gets its 401 at once (were the body read first,
// the read would time out and the connection close without an answer).
TEST_F(SecurityApiTest, TokenIsCheckedBeforeTheBodyIsRead) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(served_.port());
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  const std::string header =
      "POST /api/v1/test/labels HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
      "Content-Length: 500000\r\n\r\n";
  ASSERT_EQ(::send(fd, header.data(), header.size(), MSG_NOSIGNAL), static_cast<ssize_t>(header.size()));
  std::string answer;
  char buf[4096];
  for (ssize_t n; (n = ::recv(fd, buf, sizeof buf, 0)) > 0;) answer.append(buf, n);  // until the server closes
  ::close(fd);
  EXPECT_EQ(answer.rfind("HTTP/1.1 401 Unauthorized\r\n", 0), 0u) << answer;
  EXPECT_NE(answer.find("\"status\":\"UNAUTHENTICATED\""), std::string::npos) << answer;
  ExpectStillServing();
}

TEST_F(SecurityApiTest, NonJsonContentTypeIs415) {
  ExpectError(Send("POST", "/api/v1/test/labels", "text=stir", {{"Content-Type", "application/x-www-form-urlencoded"}}),
              415, "INVALID_ARGUMENT", "the request body must be application/json, not application/x-www-form-urlencoded",
              {{"field", "Content-Type"}, {"content_type", "application/x-www-form-urlencoded"}});
  ExpectError(Send("POST", "/api/v1/test/labels", R"({"text": "stir"})"), 415, "INVALID_ARGUMENT",
              "the request body must be application/json, not none",
              {{"field", "Content-Type"}, {"content_type", "none"}});
  ExpectStillServing();
}

TEST_F(SecurityApiTest, UnknownRouteIs404) {
  ExpectError(Send("GET", "/api/v1/nothing"), 404, "NOT_FOUND", "no route for /api/v1/nothing",
              {{"path", "/api/v1/nothing"}});
  ExpectError(Send("POST", "/api/v2/anchors", "{}", {{"Content-Type", "application/json"}}), 404, "NOT_FOUND",
              "no route for /api/v2/anchors", {{"path", "/api/v2/anchors"}});
  ExpectStillServing();
}

TEST_F(SecurityApiTest, WrongMethodIs405WithAllow) {
  const client::Response get = Send("GET", "/api/v1/test/labels");
  ExpectError(get, 405, "METHOD_NOT_ALLOWED", "method GET is not allowed on /api/v1/test/labels; allowed: POST",
              {{"method", "GET"}, {"allow", "POST"}});
  EXPECT_EQ(get.headers.at("allow"), "POST");
  const client::Response put = Send("PUT", "/api/v1/anchors");
  ExpectError(put, 405, "METHOD_NOT_ALLOWED", "method PUT is not allowed on /api/v1/anchors; allowed: GET",
              {{"method", "PUT"}, {"allow", "GET"}});
  EXPECT_EQ(put.headers.at("allow"), "GET");
  ExpectStillServing();
}

// A client that never finishes its headers is cut off after the read timeout
// (1 s here), while other clients are served meanwhile and afterwards.
TEST_F(SecurityApiTest, SlowLorisIsCutOffAndTheDaemonKeepsServing) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_port = htons(served_.port());
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  const std::string start = "GET /api/v1/health HTTP/1.1\r\nHost: x\r\n";
  ASSERT_EQ(::send(fd, start.data(), start.size(), MSG_NOSIGNAL), static_cast<ssize_t>(start.size()));
  ExpectStillServing();  // while the slow client holds its connection
  bool closed = false;
  // One header line every 100 ms, for at most 100 lines (10 s, far beyond the timeout).
  for (int i = 0; i < 100 && !closed; ++i) {
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, 100) > 0) {
      char buf[256];
      const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      closed = n <= 0;
      ASSERT_TRUE(closed) << "the server answered an unfinished request: " << std::string(buf, std::max<ssize_t>(n, 0));
    } else {
      const std::string line = "X-Slow-" + std::to_string(i) + ": 1\r\n";
      closed = ::send(fd, line.data(), line.size(), MSG_NOSIGNAL) < 0;
    }
  }
  ::close(fd);
  EXPECT_TRUE(closed) << "the slow client was never cut off";
  ExpectStillServing();
}

// A client over its bucket gets 429 with Retry-After; other servers' clients
// (and loopback, by default) are not limited.
TEST_F(SecurityApiTest, RateLimitIs429WithRetryAfter) {
  ServerOptions options;
  options.port = 0;
  options.rate_limit = 1e-6;  // the bucket refills in about 11 days: no timing in this test
  options.rate_burst = 2;
  options.rate_limit_loopback = true;
  Server limited(options, served_.engine());
  ASSERT_TRUE(limited.Start().ok());
  client::Client client("127.0.0.1", limited.port());
  EXPECT_EQ(client.Get("/api/v1/health")->status, 200);
  EXPECT_EQ(client.Get("/api/v1/anchors")->status, 200);
  const client::Response r = *client.Get("/api/v1/health");
  ExpectError(r, 429, "RESOURCE_EXHAUSTED",
              "too many requests from 127.0.0.1: at most 1e-06 a second (burst 2); retry after 1000000 s",
              {{"retry_after_s", "1000000"}});
  EXPECT_EQ(r.headers.at("retry-after"), "1000000");
  for (int i = 0; i < 200; ++i) ASSERT_EQ(Send("GET", "/api/v1/health").status, 200) << "loopback is not limited";
  ExpectStillServing();
  limited.Stop();
}

Status StartOn(const std::string& bind, const std::string& token, pipeline::Engine& engine) {
  ServerOptions options;
  options.bind_address = bind;
  options.port = 0;
  options.token = token;
  Server server(options, engine);
  return server.Start();
}

// A non-loopback bind needs a token; loopback (v4, v6, v4-mapped) does not.
TEST_F(SecurityApiTest, NonLoopbackBindWithoutATokenRefusesToStart) {
  const Status refused = StartOn("0.0.0.0", "", served_.engine());
  EXPECT_EQ(refused.code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(refused.message(),
            "refusing to listen on 0.0.0.0 without a token: anyone on the network could change the daemon's state. "
            "Give --token (or ANCHORD_TOKEN), or bind a loopback address such as 127.0.0.1");
  EXPECT_EQ(refused.details().at("field"), "token");
  EXPECT_EQ(StartOn("::", "", served_.engine()).code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(StartOn("0.0.0.0", kToken, served_.engine()), OkStatus());
  EXPECT_EQ(StartOn("127.0.0.2", "", served_.engine()), OkStatus());
  EXPECT_EQ(StartOn("0.0.0.0", "short", served_.engine()).details().at("field"), "token");
  ServerOptions mapped;
  mapped.bind_address = "::ffff:127.0.0.1";
  EXPECT_EQ(CheckServerOptions(mapped), OkStatus());
  ExpectStillServing();
}

}  // namespace
}  // namespace anchoring::server
