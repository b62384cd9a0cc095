// A small synchronous client of anchord's HTTP API, for planners, scripts and
// anchord's own API tests. One connection per request; not thread-safe (use
// one Client per thread).
#ifndef ANCHORING_CLIENT_CLIENT_H_
#define ANCHORING_CLIENT_CLIENT_H_

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "anchoring/core/status.h"

namespace anchoring::client {

struct Response {
  int status = 0;
  std::map<std::string, std::string> headers;  // lower-case names
  std::string body;
  /// The body parsed as JSON; a discarded value when it is not JSON.
  nlohmann::json json() const;
};

class Client {
 public:
  /// `host` is a name or address; `token`, when not empty, is sent as a bearer token.
  Client(std::string host, std::uint16_t port, std::string token = "");

  /// Sends one request and reads the whole response. kUnavailable when the
  /// daemon cannot be reached, kDeadlineExceeded after `timeout_ms`.
  Result<Response> Request(const std::string& method, const std::string& target, const std::string& body = "",
                           const std::map<std::string, std::string>& headers = {});
  Result<Response> Get(const std::string& target) { return Request("GET", target); }
  Result<Response> Post(const std::string& target, const nlohmann::json& body) {
    return Request("POST", target, body.dump(), {{"Content-Type", "application/json"}});
  }

  void set_timeout_ms(int ms) { timeout_ms_ = ms; }

 private:
  std::string host_;
  std::uint16_t port_;
  std::string token_;
  int timeout_ms_ = 5000;
};

}  // namespace anchoring::client

#endif  // ANCHORING_CLIENT_CLIENT_H_
