// The ConceptNet service the daemon asks (paper §4.4): the upstream API
// through a client (conceptnet_client.h), its answers kept in a cache
// (conceptnet_cache.h), and the offline knowledge base (knowledge_base.h)
// when neither has the answer. Owns all three, and one worker thread.
//
// Every answer says where it came from (Source):
//   upstream     fetched just now, within the caller's wait
//   cache        a fresh cache entry
//   stale-cache  an expired cache entry, because upstream did not answer
//   offline      the offline base (or, with --conceptnet-offline, always)
// A composite answer (an affordance reads the concept and its IsA parents)
// carries the weakest source of its parts, upstream > cache > stale-cache;
// when any part has no upstream or cached answer, the whole answer comes
// from the offline base (never a mix of the two graphs).
//
// Latency: upstream requests run on the worker thread only (a bounded queue,
// one request per key at a time). A caller waits at most its `wait` for its
// request to complete (the HTTP proxy 50 ms, the pipeline thread 0: it never
// blocks on the network), then answers from the cache or the offline base
// while the fetch goes on and fills the cache for the next call. Successful
// answers are cached (an empty edge list or a 404 as a negative entry);
// failures are not. When a concept's fetch completes with no caller waiting
// (wait 0, or the wait ran out), the worker also queues its IsA parents, so
// that the next affordance call finds them all cached.
//
// Thread-safety: every method may be called from any thread. Stop() (or the
// destructor) cancels the transfer in flight and joins the worker promptly.
#ifndef ANCHORING_AFFORDANCE_CONCEPTNET_H_
#define ANCHORING_AFFORDANCE_CONCEPTNET_H_

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "anchoring/affordance/conceptnet_cache.h"
#include "anchoring/affordance/conceptnet_client.h"
#include "anchoring/affordance/knowledge_base.h"
#include "anchoring/core/status.h"

namespace anchoring::affordance {

/// Where an answer came from, strongest first.
enum class Source { kUpstream, kCache, kStaleCache, kOffline };
const char* SourceName(Source source);  // "upstream", "cache", "stale-cache", "offline"
/// The weaker of two sources (the later in the enum).
Source Weakest(Source a, Source b);

template <typename T>
struct Sourced {
  T value;
  Source source = Source::kOffline;
};

struct RelatednessValue {
  double value = 0;
  /// "conceptnet": upstream's /relatedness (Numberbatch embeddings, [-1, 1]);
  /// "graph": the offline base's KnowledgeBase::Relatedness ([0, 1]).
  std::string measure;
};

struct ConceptNetOptions {
  std::string db_path;   // the offline base and the cache (the daemon's file)
  bool offline = false;  // never ask upstream (anchord serve --conceptnet-offline)
  ConceptNetClientOptions client;
  ConceptNetCacheOptions cache;
  std::size_t queue_capacity = 256;   // pending upstream requests; more are dropped (counted)
  std::size_t node_limit = 1000;      // edges asked of /c/{lang}/{term} for an affordance (the API's cap)
  std::size_t max_isa_parents = 8;    // IsA parents read upstream for an affordance, strongest first
};

struct ConceptNetHealth {
  bool offline = false;
  std::string upstream;  // base URL, "" when offline
  std::uint64_t cache_hits = 0, cache_misses = 0, stale_served = 0;
  std::uint64_t offline_answers = 0;
  std::uint64_t queued = 0, dropped = 0;       // upstream requests queued / refused (queue full)
  ConceptNetClientCounters client;             // upstream calls, failures, breaker
};

class ConceptNet {
 public:
  /// The wait of the HTTP proxy's callers.
  static constexpr std::chrono::milliseconds kProxyWait{50};

  /// Opens the offline base and the cache at options.db_path and, unless
  /// offline, starts the worker. Errors as KnowledgeBase::Open.
  static Result<std::unique_ptr<ConceptNet>> Open(ConceptNetOptions options);
  ~ConceptNet();

  /// Does `concept_term` afford `action` (affordance_scoring.h)? Upstream
  /// (/c/en/X and its IsA parents) or cached, else the offline base.
  /// kInvalidArgument naming "concept" or "action" for words-less input;
  /// kUnavailable when neither upstream nor the cache answered and the
  /// offline base is empty (the message says how to import it).
  Result<Sourced<Affordance>> Affords(const std::string& concept_term, const std::string& action,
                                      std::chrono::milliseconds wait) const;
  /// ConceptNet's /query (and /c/{lang}/{term} as query.node); errors as Affords.
  Result<Sourced<std::vector<Edge>>> Query(const EdgeQuery& query, std::chrono::milliseconds wait) const;
  /// Upstream /relatedness ("conceptnet"), else the graph measure ("graph").
  Result<Sourced<RelatednessValue>> Relatedness(const std::string& a, const std::string& b,
                                                std::chrono::milliseconds wait) const;
  /// Upstream /uri, else our own normalisation (/c/LANG/words_joined, offline).
  /// kInvalidArgument naming "language" or "text".
  Result<Sourced<std::string>> Uri(const std::string& language, const std::string& text,
                                   std::chrono::milliseconds wait) const;

  ConceptNetHealth health() const;
  const KnowledgeBase& offline_base() const { return *base_; }
  /// Cancels upstream work and joins the worker; later calls answer from
  /// the cache and the offline base only. Idempotent.
  void Stop();

  struct Impl;

 private:
  explicit ConceptNet(std::unique_ptr<Impl> impl, std::unique_ptr<KnowledgeBase> base);
  std::unique_ptr<Impl> impl_;
  std::unique_ptr<KnowledgeBase> base_;
};

}  // namespace anchoring::affordance

#endif  // ANCHORING_AFFORDANCE_CONCEPTNET_H_
