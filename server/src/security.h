// The transport's security rules (README.md, API, Security): the bearer token
// for writes, the per-client rate limit, and the checks on a request's bytes
// (UTF-8, Content-Type, strict JSON) that run before any handler sees it.
//
// Pure functions but for RateLimiter, which is thread-safe (one mutex).
#ifndef ANCHORING_SERVER_SRC_SECURITY_H_
#define ANCHORING_SERVER_SRC_SECURITY_H_

#include <chrono>
#include <cstddef>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

#include "anchoring/core/status.h"

namespace anchoring::server {

/// POST, PUT, PATCH and DELETE: the methods that need the token.
bool IsWriteMethod(std::string_view method);

/// Compares in time that depends only on expected.size(), never on where the
/// first difference is (so a client cannot find the token byte by byte).
bool ConstantTimeEquals(std::string_view given, std::string_view expected);

/// OkStatus when `token` is empty (none configured) or `authorization` is
/// "Bearer <token>" (scheme case-insensitive). kUnauthenticated when the header
/// is missing or not a bearer token, kPermissionDenied when the token is wrong;
/// both with details.field "Authorization". The token is never echoed.
Status CheckBearer(std::string_view authorization, const std::string& token);

/// kInvalidArgument (field "token") unless `token` is empty or 16 to 256
/// printable ASCII characters without spaces.
Status CheckTokenSyntax(const std::string& token);

/// The offset of the first byte that is not part of well-formed UTF-8
/// (RFC 3629: no overlong forms, no surrogates, at most U+10FFFF); nullopt
/// when all of `text` is well formed.
std::optional<std::size_t> FirstInvalidUtf8(std::string_view text);

/// The body checks of a write request, in order: a non-empty body must have
/// Content-Type application/json (a charset parameter, if any, utf-8), else
/// kInvalidArgument with detail "content_type" (HTTP 415); it must be UTF-8,
/// else kInvalidArgument naming field "body" and the byte "offset"; and it
/// must be one strict JSON value (RFC 8259: no comments, no trailing data, no
/// duplicate keys, nesting at most kMaxJsonDepth), else kInvalidArgument
/// naming field "body". An empty body passes.
inline constexpr int kMaxJsonDepth = 64;
Status CheckJsonBody(std::string_view content_type, std::string_view body);

/// A token bucket per client address (README.md, Security): each client may
/// make `burst` requests at once and `rate` a second after that.
/// Thread-safe. Memory is bounded: at most kMaxClients buckets; when full,
/// buckets that have refilled completely (idle clients) are forgotten first,
/// and if none has, the oldest-touched one is.
class RateLimiter {
 public:
  using TimePoint = std::chrono::steady_clock::time_point;
  static constexpr std::size_t kMaxClients = 4096;

  /// `rate` > 0 requests per second, `burst` >= 1.
  RateLimiter(double rate, double burst);

  /// 0 when the client may go ahead (and a token is taken); else the whole
  /// seconds (>= 1) until the next token, for a Retry-After header.
  long Take(const std::string& client, TimePoint now);

 private:
  struct Bucket {
    double tokens;
    TimePoint last;
  };
  void Evict(TimePoint now);

  const double rate_;
  const double burst_;
  std::mutex mutex_;
  std::unordered_map<std::string, Bucket> buckets_;  // guarded by mutex_
};

}  // namespace anchoring::server

#endif  // ANCHORING_SERVER_SRC_SECURITY_H_
