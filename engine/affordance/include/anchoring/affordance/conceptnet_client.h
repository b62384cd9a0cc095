// A client of ConceptNet 5's public web API (api.conceptnet.io; paper §4.4),
// over libcurl: /c/{lang}/{term}, /query, /relatedness and /uri, each read
// into our own value types (Edge, a relatedness value, a URI).
//
// Failure handling, in order, before any byte is sent:
//   - a circuit breaker: after `breaker_failures` consecutive failed
//     requests (transport error, timeout, 5xx, 429) it opens for
//     `breaker_cooldown`; while open every call fails fast with kUnavailable;
//     after the cooldown one trial request is let through (half-open): its
//     success closes the breaker, its failure opens it again.
//   - a client-side token bucket, sized to the public API's documented limit
//     (3600 requests per hour, bursts of 120; /relatedness and /related cost
//     two): an empty bucket fails fast with kResourceExhausted.
// Then up to `max_attempts` attempts, retrying timeouts, connection errors,
// 5xx and 429 after an exponential backoff with jitter (initial_backoff x
// 2^k, capped, times a uniform factor in [0.5, 1]), or after the server's
// Retry-After when that is longer. Each attempt takes a token and counts for
// the breaker.
//
// Results: 404 -> kNotFound; other 4xx -> kInvalidArgument; a body that is
// not the JSON expected -> kDataLoss; upstream unreachable after the
// attempts -> kUnavailable (kResourceExhausted when the last answer was a
// 429); Cancel() -> kCancelled. Paging (view.nextPage) is not followed: one
// page of up to `limit` edges (the API caps limit at 1000).
//
// Thread-safety: every method may be called from any thread; the breaker and
// the bucket are guarded by one mutex, each request has its own curl handle.
#ifndef ANCHORING_AFFORDANCE_CONCEPTNET_CLIENT_H_
#define ANCHORING_AFFORDANCE_CONCEPTNET_CLIENT_H_

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "anchoring/affordance/knowledge_base.h"
#include "anchoring/core/status.h"

namespace anchoring::affordance {

/// The public API, the default upstream.
inline constexpr const char* kConceptNetPublicApi = "https://api.conceptnet.io";

/// Time for the breaker, the bucket and the backoff; tests inject a fake one
/// (LevelDB's Env) so that a 30 s cooldown passes in no time.
class ClientEnv {
 public:
  virtual ~ClientEnv() = default;
  virtual std::chrono::steady_clock::time_point Now() = 0;
  /// Sleeps `d`, or less when `cancelled` becomes true.
  virtual void SleepFor(std::chrono::milliseconds d, const std::atomic<bool>& cancelled) = 0;
  /// A uniform draw in [0, 1) for the jitter.
  virtual double Uniform() = 0;
};
/// The steady clock and real sleeps (in 20 ms slices, checking `cancelled`).
ClientEnv& RealClientEnv();

struct ConceptNetClientOptions {
  std::string base_url = kConceptNetPublicApi;  // no trailing slash needed
  std::chrono::milliseconds connect_timeout{2000};
  std::chrono::milliseconds request_timeout{5000};
  int max_attempts = 3;
  std::chrono::milliseconds initial_backoff{200};
  std::chrono::milliseconds max_backoff{5000};
  std::chrono::milliseconds max_retry_after{30000};  // a longer Retry-After ends the retries
  int breaker_failures = 3;
  std::chrono::milliseconds breaker_cooldown{30000};
  double rate_per_hour = 3600;  // the public API's documented limit
  double burst = 120;
  ClientEnv* env = nullptr;  // null: RealClientEnv(); not owned, outlives the client
};

/// One GET: a path and its query parameters (kept sorted, so that key() is
/// the same for the same request), and its cost in the rate limit.
struct ConceptNetRequest {
  std::string path;                          // "/c/en/spoon", "/query", "/relatedness", "/uri"
  std::map<std::string, std::string> query;  // {"limit": "1000"}
  int cost = 1;                              // 2 for /relatedness and /related
  /// "/c/en/spoon?limit=1000": the path and the sorted, escaped query.
  std::string key() const;

  static ConceptNetRequest Node(const std::string& concept_uri, std::size_t limit);
  static ConceptNetRequest Query(const EdgeQuery& query);
  static ConceptNetRequest Relatedness(const std::string& node1_uri, const std::string& node2_uri);
  static ConceptNetRequest Uri(const std::string& language, const std::string& text);
};

enum class BreakerState { kClosed, kOpen, kHalfOpen };
const char* BreakerStateName(BreakerState state);  // "closed", "open", "half-open"

struct ConceptNetClientCounters {
  std::uint64_t requests = 0;      // HTTP exchanges attempted (retries included)
  std::uint64_t failures = 0;      // of which failed (transport, timeout, 5xx, 429)
  std::uint64_t fast_failures = 0; // calls refused by the breaker or the bucket, no request sent
  BreakerState breaker = BreakerState::kClosed;
};

/// The bodies parsed. Edges of a /c/ or /query answer; kDataLoss when the
/// body is not an object with an "edges" array.
Result<std::vector<Edge>> ParseConceptNetEdges(const std::string& body);
/// The "value" of a /relatedness answer, in [-1, 1].
Result<double> ParseConceptNetRelatedness(const std::string& body);
/// The "@id" of a /uri answer.
Result<std::string> ParseConceptNetUri(const std::string& body);

class ConceptNetClient {
 public:
  explicit ConceptNetClient(ConceptNetClientOptions options);
  ~ConceptNetClient();
  ConceptNetClient(const ConceptNetClient&) = delete;
  ConceptNetClient& operator=(const ConceptNetClient&) = delete;

  /// The body of a 200 answer to `request` (see the header comment for the
  /// failures).
  Result<std::string> Fetch(const ConceptNetRequest& request);

  Result<std::vector<Edge>> Node(const std::string& concept_uri, std::size_t limit);
  Result<std::vector<Edge>> Query(const EdgeQuery& query);
  Result<double> Relatedness(const std::string& node1_uri, const std::string& node2_uri);
  Result<std::string> Uri(const std::string& language, const std::string& text);

  /// Aborts the transfers and backoff sleeps in progress and fails every
  /// later call with kCancelled. Irreversible.
  void Cancel();

  ConceptNetClientCounters counters() const;
  const ConceptNetClientOptions& options() const { return options_; }

 private:
  struct Attempt;
  Status Admit(int cost);           // breaker + bucket, under mutex_
  void Record(bool failed);         // breaker bookkeeping, under mutex_
  Attempt Perform(const std::string& url);

  ConceptNetClientOptions options_;
  ClientEnv& env_;
  std::atomic<bool> cancelled_{false};
  mutable std::mutex mutex_;  // guards everything below
  double tokens_;
  std::chrono::steady_clock::time_point refilled_;
  int consecutive_failures_ = 0;
  BreakerState breaker_ = BreakerState::kClosed;
  std::chrono::steady_clock::time_point opened_at_;
  bool trial_in_flight_ = false;
  ConceptNetClientCounters counters_;
};

}  // namespace anchoring::affordance

#endif  // ANCHORING_AFFORDANCE_CONCEPTNET_CLIENT_H_
