// The cache of ConceptNet's upstream answers (paper §4.4), a table of the
// daemon's database file beside the history and the offline base
// (conceptnet_cache in schema/sql/conceptnet.sql), so that what the robot
// once asked survives restarts and network outages.
//
// Keyed by the normalised request (ConceptNetRequest::key()). A positive
// entry keeps the answer's body; a negative one remembers a 404 or an empty
// answer (no edges). Each gets a time to live (positive 30 days, negative 1
// day by default); an expired entry is still returned, marked stale, for the
// caller to serve when upstream cannot answer.
//
// Thread-safety: every method may be called from any thread (one connection,
// guarded by a mutex). Other connections to the same file (the history) may
// write at the same time: SQLite's busy timeout serialises them.
#ifndef ANCHORING_AFFORDANCE_CONCEPTNET_CACHE_H_
#define ANCHORING_AFFORDANCE_CONCEPTNET_CACHE_H_

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "anchoring/core/status.h"

namespace anchoring::affordance {

struct ConceptNetCacheOptions {
  std::chrono::seconds positive_ttl{std::chrono::hours(24 * 30)};
  std::chrono::seconds negative_ttl{std::chrono::hours(24)};
};

enum class CacheEntryKind { kPositive, kNotFound, kEmpty };

struct CacheEntry {
  CacheEntryKind kind = CacheEntryKind::kPositive;
  std::string body;  // positive entries only
  std::chrono::system_clock::time_point fetched_at, expires_at;
  bool stale = false;  // now >= expires_at
  bool negative() const { return kind != CacheEntryKind::kPositive; }
};

class ConceptNetCache {
 public:
  /// Opens the database at `path`, creating the table if needed.
  /// kUnavailable when it cannot be opened, kDataLoss when it is not SQLite.
  static Result<std::unique_ptr<ConceptNetCache>> Open(const std::string& path, ConceptNetCacheOptions options = {});
  ~ConceptNetCache();

  /// The entry for `request_key` (stale when expired at `now`), or nullopt
  /// when none was ever stored. kUnavailable when the database is busy.
  Result<std::optional<CacheEntry>> Get(const std::string& request_key,
                                        std::chrono::system_clock::time_point now = std::chrono::system_clock::now()) const;
  /// Stores (replacing) a positive entry that expires positive_ttl after `now`.
  Status PutPositive(const std::string& request_key, const std::string& body,
                     std::chrono::system_clock::time_point now = std::chrono::system_clock::now());
  /// Stores (replacing) a negative entry (kNotFound or kEmpty) for negative_ttl.
  Status PutNegative(const std::string& request_key, CacheEntryKind kind,
                     std::chrono::system_clock::time_point now = std::chrono::system_clock::now());
  /// Entries stored (fresh and stale).
  Result<std::uint64_t> EntryCount() const;

  const ConceptNetCacheOptions& options() const { return options_; }

  struct Impl;

 private:
  ConceptNetCache(std::unique_ptr<Impl> impl, ConceptNetCacheOptions options);
  Status Put(const std::string& key, CacheEntryKind kind, const std::string& body,
             std::chrono::system_clock::time_point now, std::chrono::seconds ttl);
  std::unique_ptr<Impl> impl_;
  ConceptNetCacheOptions options_;
};

}  // namespace anchoring::affordance

#endif  // ANCHORING_AFFORDANCE_CONCEPTNET_CACHE_H_
