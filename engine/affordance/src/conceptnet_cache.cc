#include "anchoring/affordance/conceptnet_cache.h"

#include <mutex>

#include "anchoring/storage/sqlite.h"

namespace anchoring::affordance {

extern const char* const kConceptNetSchema;  // conceptnet_schema.cc, generated from schema/sql/conceptnet.sql

namespace {

std::int64_t UnixSeconds(std::chrono::system_clock::time_point t) {
  return std::chrono::duration_cast<std::chrono::seconds>(t.time_since_epoch()).count();
}
std::chrono::system_clock::time_point FromUnixSeconds(std::int64_t s) {
  return std::chrono::system_clock::time_point(std::chrono::seconds(s));
}
const char* KindName(CacheEntryKind kind) {
  switch (kind) {
    case CacheEntryKind::kPositive: return "positive";
    case CacheEntryKind::kNotFound: return "not_found";
    case CacheEntryKind::kEmpty: return "empty";
  }
  return "positive";
}

}  // namespace

struct ConceptNetCache::Impl {
  mutable std::mutex mutex;  // guards db
  storage::Database db;
};

ConceptNetCache::ConceptNetCache(std::unique_ptr<Impl> impl, ConceptNetCacheOptions options)
    : impl_(std::move(impl)), options_(options) {}
ConceptNetCache::~ConceptNetCache() = default;

Result<std::unique_ptr<ConceptNetCache>> ConceptNetCache::Open(const std::string& path, ConceptNetCacheOptions options) {
  ANCHORING_THROW_UNLESS(options.positive_ttl.count() >= 0 && options.negative_ttl.count() >= 0,
                         options.positive_ttl.count(), options.negative_ttl.count());
  auto impl = std::make_unique<Impl>();
  ANCHORING_RETURN_IF_ERROR(impl->db.Open(path, false));
  ANCHORING_RETURN_IF_ERROR(impl->db.Exec(kConceptNetSchema, "cannot create the ConceptNet tables in '" + path + "'"));
  return std::unique_ptr<ConceptNetCache>(new ConceptNetCache(std::move(impl), options));
}

Result<std::optional<CacheEntry>> ConceptNetCache::Get(const std::string& key,
                                                       std::chrono::system_clock::time_point now) const {
  std::lock_guard lock(impl_->mutex);
  storage::Statement s;
  ANCHORING_RETURN_IF_ERROR(
      s.Prepare(impl_->db, "SELECT kind, body, fetched_at, expires_at FROM conceptnet_cache WHERE request = ?"));
  s.Bind(1, key);
  Status status;
  if (!s.Step(&status)) {
    if (!status.ok()) return status;
    return std::optional<CacheEntry>();
  }
  CacheEntry e;
  const std::string kind = s.Text(0);
  e.kind = kind == "not_found" ? CacheEntryKind::kNotFound : kind == "empty" ? CacheEntryKind::kEmpty
                                                                             : CacheEntryKind::kPositive;
  e.body = s.Text(1);
  e.fetched_at = FromUnixSeconds(s.Int(2));
  e.expires_at = FromUnixSeconds(s.Int(3));
  e.stale = UnixSeconds(now) >= s.Int(3);
  return std::optional<CacheEntry>(std::move(e));
}

Status ConceptNetCache::Put(const std::string& key, CacheEntryKind kind, const std::string& body,
                            std::chrono::system_clock::time_point now, std::chrono::seconds ttl) {
  std::lock_guard lock(impl_->mutex);
  storage::Statement s;
  ANCHORING_RETURN_IF_ERROR(s.Prepare(
      impl_->db, "INSERT OR REPLACE INTO conceptnet_cache (request, kind, body, fetched_at, expires_at) VALUES (?, ?, ?, ?, ?)"));
  s.Bind(1, key);
  s.Bind(2, std::string_view(KindName(kind)));
  s.Bind(3, body);
  s.Bind(4, UnixSeconds(now));
  s.Bind(5, UnixSeconds(now) + static_cast<std::int64_t>(ttl.count()));
  return s.Run();
}

Status ConceptNetCache::PutPositive(const std::string& key, const std::string& body,
                                    std::chrono::system_clock::time_point now) {
  return Put(key, CacheEntryKind::kPositive, body, now, options_.positive_ttl);
}

Status ConceptNetCache::PutNegative(const std::string& key, CacheEntryKind kind, std::chrono::system_clock::time_point now) {
  ANCHORING_THROW_UNLESS(kind != CacheEntryKind::kPositive, "PutNegative with kPositive");
  return Put(key, kind, "", now, options_.negative_ttl);
}

Result<std::uint64_t> ConceptNetCache::EntryCount() const {
  std::lock_guard lock(impl_->mutex);
  storage::Statement s;
  ANCHORING_RETURN_IF_ERROR(s.Prepare(impl_->db, "SELECT COUNT(*) FROM conceptnet_cache"));
  Status status;
  if (!s.Step(&status)) return status.ok() ? InternalError("conceptnet: COUNT gave no row") : status;
  return static_cast<std::uint64_t>(s.Int(0));
}

}  // namespace anchoring::affordance
