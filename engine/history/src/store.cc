#include "anchoring/history/store.h"

#include <nlohmann/json.hpp>

#include <condition_variable>
#include <cstdlib>
#include <deque>
#include <mutex>
#include <thread>
#include <unordered_map>

#include "anchoring/core/log.h"
#include "anchoring/storage/sqlite.h"

namespace anchoring::history {

using storage::Database;
using storage::SqliteError;
using storage::Statement;

namespace {

using anchors::Anchor;
using anchors::AnchorDelta;

using anchors::EventKind;

std::int64_t Micros(Time t) { return t.time_since_epoch().count(); }
Time FromMicros(std::int64_t us) { return Time(Duration(us)); }

std::string DistributionJson(const std::map<std::string, double>& d) {
  nlohmann::json j = nlohmann::json::object();
  for (const auto& [k, v] : d) j[k] = v;
  return j.dump();
}

std::map<std::string, double> ParseDistribution(const std::string& text) {
  std::map<std::string, double> d;
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_object())
    for (const auto& [k, v] : j.items())
      if (v.is_number()) d[k] = v.get<double>();
  return d;
}

// "coffee-mug-12" -> 12; 0 when the symbol has no number.
std::uint64_t SymbolNumber(const std::string& symbol) {
  const std::size_t dash = symbol.rfind('-');
  if (dash == std::string::npos) return 0;
  try {
    return std::stoull(symbol.substr(dash + 1));
  } catch (...) {
    return 0;
  }
}

const char* kAnchorColumns =
    "anchor_key, anchor_id, category, confidence, category_distribution, state, confirmed, observations, created, "
    "last_seen, deleted_at, category_decided";

AnchorRecord ReadAnchor(const Statement& s) {
  AnchorRecord r;
  r.anchor.anchor_id = AnchorId(s.Text(1));
  r.anchor.category = s.Text(2);
  r.anchor.confidence = s.Real(3);
  r.anchor.category_distribution = ParseDistribution(s.Text(4));
  r.state = s.Text(5);
  r.anchor.state = r.state == "lost" ? anchors::AnchorState::kLost : anchors::AnchorState::kActive;
  r.anchor.confirmed = s.Int(6) != 0;
  r.anchor.observations = static_cast<std::uint64_t>(s.Int(7));
  r.anchor.created = FromMicros(s.Int(8));
  r.anchor.last_seen = FromMicros(s.Int(9));
  if (!s.IsNull(10)) r.deleted_at = FromMicros(s.Int(10));
  r.anchor.category_decided = s.Int(11) != 0;
  return r;
}

}  // namespace

const std::vector<std::pair<int, std::string>>& Migrations();  // migrations.cc, generated

struct Store::Impl {
  StoreOptions options;
  Database writer_db;
  Database reader_db;
  mutable std::mutex reader_mutex;
  Database episode_db;       // AppendEpisode's own connection, so the writer thread's stays its own
  std::mutex episode_mutex;  // guards episode_db
  int schema_version = 0;

  // Writer thread state.
  std::mutex queue_mutex;
  std::condition_variable queue_changed;
  std::deque<AnchorDelta> queue;
  std::uint64_t appended = 0, committed = 0;
  bool stopping = false;
  int flush_waiters = 0;
  Status last_error;
  StoreStats stats;
  std::thread writer;

  // Writer-only caches.
  std::unordered_map<std::string, std::int64_t> anchor_keys;
  std::unordered_map<std::string, std::pair<std::string, double>> last_static;  // category, confidence
  std::map<std::string, std::uint64_t> counters;
  Statement upsert_anchor, insert_position, insert_sample, insert_event, insert_attribute, delete_anchor,
      upsert_counter;

  Status PrepareWriter() {
    ANCHORING_RETURN_IF_ERROR(upsert_anchor.Prepare(writer_db, R"sql(
      INSERT INTO anchors (anchor_id, category, confidence, category_distribution, state, confirmed, observations,
                           created, last_seen, category_decided)
      VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)
      ON CONFLICT (anchor_id) DO UPDATE SET category = ?2, confidence = ?3, category_distribution = ?4, state = ?5,
        confirmed = ?6, observations = ?7, last_seen = ?9, deleted_at = NULL, category_decided = ?10
      RETURNING anchor_key)sql"));
    ANCHORING_RETURN_IF_ERROR(insert_position.Prepare(
        writer_db, "INSERT OR REPLACE INTO positions (anchor_key, t, x, y, z) VALUES (?1, ?2, ?3, ?4, ?5)"));
    ANCHORING_RETURN_IF_ERROR(insert_sample.Prepare(
        writer_db, "INSERT OR REPLACE INTO samples (anchor_key, attribute, t, value) VALUES (?1, ?2, ?3, ?4)"));
    ANCHORING_RETURN_IF_ERROR(insert_event.Prepare(
        writer_db, "INSERT INTO events (t, kind, anchor_id, details) VALUES (?1, ?2, ?3, ?4)"));
    ANCHORING_RETURN_IF_ERROR(insert_attribute.Prepare(
        writer_db,
        "INSERT OR REPLACE INTO attribute_values (anchor_key, t, attribute, value) VALUES (?1, ?2, ?3, ?4)"));
    ANCHORING_RETURN_IF_ERROR(delete_anchor.Prepare(
        writer_db, "UPDATE anchors SET state = 'deleted', deleted_at = ?2, last_seen = MAX(last_seen, ?2) "
                   "WHERE anchor_id = ?1"));
    ANCHORING_RETURN_IF_ERROR(upsert_counter.Prepare(
        writer_db, "INSERT INTO symbol_counters (category, value) VALUES (?1, ?2) "
                   "ON CONFLICT (category) DO UPDATE SET value = MAX(value, ?2)"));
    return OkStatus();
  }

  // Inserts or updates the anchor's row; learns its key.
  Status UpsertAnchor(const Anchor& a) {
    upsert_anchor.Bind(1, a.anchor_id.value());
    upsert_anchor.Bind(2, a.category);
    upsert_anchor.Bind(3, a.confidence);
    upsert_anchor.Bind(4, DistributionJson(a.category_distribution));
    upsert_anchor.Bind(5, std::string_view(anchors::AnchorStateName(a.state)));
    upsert_anchor.Bind(6, static_cast<std::int64_t>(a.confirmed));
    upsert_anchor.Bind(7, static_cast<std::int64_t>(a.observations));
    upsert_anchor.Bind(8, Micros(a.created));
    upsert_anchor.Bind(9, Micros(a.last_seen));
    upsert_anchor.Bind(10, static_cast<std::int64_t>(a.category_decided));
    Status status;
    if (upsert_anchor.Step(&status)) anchor_keys[a.anchor_id.value()] = upsert_anchor.Int(0);
    upsert_anchor.Reset();
    return status;
  }

  // Records a change of the static attributes (category, confidence) at t.
  Status RecordStatic(const Anchor& a, Time t) {
    auto& last = last_static[a.anchor_id.value()];
    const std::int64_t key = anchor_keys[a.anchor_id.value()];
    if (last.first != a.category) {
      insert_attribute.Bind(1, key);
      insert_attribute.Bind(2, Micros(t));
      insert_attribute.Bind(3, std::string_view("category"));
      insert_attribute.Bind(4, a.category);
      ANCHORING_RETURN_IF_ERROR(insert_attribute.Run());
    }
    if (std::abs(last.second - a.confidence) > 0.01) {  // 1% steps keep the table small
      insert_attribute.Bind(1, key);
      insert_attribute.Bind(2, Micros(t));
      insert_attribute.Bind(3, std::string_view("confidence"));
      insert_attribute.Bind(4, std::to_string(a.confidence));
      ANCHORING_RETURN_IF_ERROR(insert_attribute.Run());
      last.second = a.confidence;
    }
    last.first = a.category;
    return OkStatus();
  }

  // The latest state of each anchor changed in this transaction, written once
  // at its end: a tracked anchor changes every frame, its row need not.
  std::map<std::string, Anchor> pending_rows;

  Status FlushPendingRow(const std::string& anchor_id) {
    const auto it = pending_rows.find(anchor_id);
    if (it == pending_rows.end()) return OkStatus();
    Status status = UpsertAnchor(it->second);
    pending_rows.erase(it);
    return status;
  }

  Status FlushPendingRows() {
    for (const auto& [id, anchor] : pending_rows) ANCHORING_RETURN_IF_ERROR(UpsertAnchor(anchor));
    pending_rows.clear();
    return OkStatus();
  }

  Status WriteDelta(const AnchorDelta& d) {
    for (const Anchor& a : d.changed) {
      if (!anchor_keys.count(a.anchor_id.value())) {
        ANCHORING_RETURN_IF_ERROR(UpsertAnchor(a));  // a new anchor: its key is needed now
      } else {
        pending_rows[a.anchor_id.value()] = a;
      }
      ANCHORING_RETURN_IF_ERROR(RecordStatic(a, d.stamp));
    }
    for (const AnchorDelta::NewSample& s : d.samples) {
      const auto key = anchor_keys.find(s.anchor_id.value());
      if (key == anchor_keys.end()) continue;  // an anchor the delta did not describe: nothing to attach to
      if (s.attribute == anchors::kPositionAttribute && s.sample.values.size() == 3) {
        insert_position.Bind(1, key->second);
        insert_position.Bind(2, Micros(s.sample.stamp));
        insert_position.Bind(3, static_cast<double>(s.sample.values[0]));
        insert_position.Bind(4, static_cast<double>(s.sample.values[1]));
        insert_position.Bind(5, static_cast<double>(s.sample.values[2]));
        ANCHORING_RETURN_IF_ERROR(insert_position.Run());
      } else {
        insert_sample.Bind(1, key->second);
        insert_sample.Bind(2, s.attribute);
        insert_sample.Bind(3, Micros(s.sample.stamp));
        insert_sample.Bind(4, nlohmann::json(s.sample.values).dump());
        ANCHORING_RETURN_IF_ERROR(insert_sample.Run());
      }
      ++stats.samples_written;
    }
    for (const anchors::AnchorEvent& e : d.events) {
      if (e.continuous && !options.record_continuous_events) continue;
      nlohmann::json details = nlohmann::json::object();
      for (const auto& [k, v] : e.details) details[k] = v;
      insert_event.Bind(1, Micros(e.stamp));
      insert_event.Bind(2, std::string_view(anchors::EventKindName(e.kind)));
      insert_event.Bind(3, e.anchor_id.value());
      insert_event.Bind(4, details.dump());
      ANCHORING_RETURN_IF_ERROR(insert_event.Run());
      ++stats.events_written;
      if (e.kind == EventKind::kDelete || e.kind == EventKind::kMerge) {
        // Deleted, or merged into another anchor (feedback): its last state, then the deletion.
        ANCHORING_RETURN_IF_ERROR(FlushPendingRow(e.anchor_id.value()));
        delete_anchor.Bind(1, e.anchor_id.value());
        delete_anchor.Bind(2, Micros(e.stamp));
        ANCHORING_RETURN_IF_ERROR(delete_anchor.Run());
        last_static.erase(e.anchor_id.value());
      } else if (e.kind == EventKind::kAcquire) {
        for (const Anchor& a : d.changed) {
          if (a.anchor_id != e.anchor_id) continue;
          upsert_counter.Bind(1, a.category);
          upsert_counter.Bind(2, static_cast<std::int64_t>(SymbolNumber(a.anchor_id.value())));
          ANCHORING_RETURN_IF_ERROR(upsert_counter.Run());
        }
      }
    }
    ++stats.deltas_written;
    return OkStatus();
  }

  void WriterLoop() {
    std::unique_lock lock(queue_mutex);
    while (true) {
      queue_changed.wait(lock, [&] { return stopping || !queue.empty(); });
      if (queue.empty()) return;  // stopping, and everything is written
      // Batch: gather what arrives within commit_interval of the first delta
      // (sooner when stopping or someone flushes), then write it in one
      // transaction. A crash loses at most this window.
      queue_changed.wait_for(lock, options.commit_interval, [&] { return stopping || flush_waiters > 0; });
      // At most kMaxBatch deltas per transaction, so that a backlog is written
      // in bounded steps and the WAL stays small.
      constexpr std::size_t kMaxBatch = 600;  // 20 s at 30 frames/s
      std::deque<AnchorDelta> batch;
      if (queue.size() <= kMaxBatch) {
        batch.swap(queue);
      } else {
        batch.insert(batch.end(), std::make_move_iterator(queue.begin()),
                     std::make_move_iterator(queue.begin() + kMaxBatch));
        queue.erase(queue.begin(), queue.begin() + kMaxBatch);
      }
      lock.unlock();
      Status status = writer_db.Exec("BEGIN IMMEDIATE", "cannot begin a transaction");
      for (const AnchorDelta& d : batch) {
        if (!status.ok()) break;
        status = WriteDelta(d);
      }
      if (status.ok()) status = FlushPendingRows();
      pending_rows.clear();
      status = status.ok() ? writer_db.Exec("COMMIT", "cannot commit") : status;
      if (!status.ok()) {
        writer_db.Exec("ROLLBACK", "rollback").ok();
        LOG_ERROR << "history: " << status;
      }
      lock.lock();
      ++stats.transactions;
      committed += batch.size();
      if (!status.ok()) last_error = status;
      queue_changed.notify_all();
    }
  }
};

Result<std::unique_ptr<Store>> Store::Open(const std::string& path, StoreOptions options) {
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  ANCHORING_RETURN_IF_ERROR(impl->writer_db.Open(path, /*read_only=*/false));
  ANCHORING_RETURN_IF_ERROR(impl->writer_db.Exec("PRAGMA journal_mode = WAL; PRAGMA synchronous = NORMAL; "
                                                 "PRAGMA foreign_keys = ON; PRAGMA cache_size = -16384;",
                                                 "cannot configure the database"));
  {
    // Quick check that this is a database we can read at all.
    Status probe = impl->writer_db.Exec("SELECT count(*) FROM sqlite_schema", "cannot read the database");
    if (!probe.ok()) return probe;
  }
  ANCHORING_RETURN_IF_ERROR(impl->writer_db.Exec(
      "CREATE TABLE IF NOT EXISTS schema_migrations (version INTEGER PRIMARY KEY, applied_at INTEGER NOT NULL)",
      "cannot create schema_migrations"));
  {
    Statement current;
    ANCHORING_RETURN_IF_ERROR(current.Prepare(impl->writer_db, "SELECT COALESCE(MAX(version), 0) FROM schema_migrations"));
    Status status;
    if (current.Step(&status)) impl->schema_version = static_cast<int>(current.Int(0));
    ANCHORING_RETURN_IF_ERROR(status);
  }
  const int newest = Migrations().empty() ? 0 : Migrations().back().first;
  if (impl->schema_version > newest)
    return FailedPreconditionError("database '" + path + "' has schema version " +
                                   std::to_string(impl->schema_version) + ", newer than this anchord's " +
                                   std::to_string(newest));
  for (const auto& [version, sql] : Migrations()) {
    if (version <= impl->schema_version) continue;
    ANCHORING_RETURN_IF_ERROR(impl->writer_db.Exec("BEGIN IMMEDIATE", "cannot begin a migration"));
    Status status = impl->writer_db.Exec(sql, "migration " + std::to_string(version) + " failed");
    if (status.ok())
      status = impl->writer_db.Exec("INSERT INTO schema_migrations (version, applied_at) VALUES (" +
                                        std::to_string(version) + ", " + std::to_string(Micros(SystemClock().Now())) + ")",
                                    "cannot record a migration");
    if (!status.ok()) {
      impl->writer_db.Exec("ROLLBACK", "rollback").ok();
      return status;
    }
    ANCHORING_RETURN_IF_ERROR(impl->writer_db.Exec("COMMIT", "cannot commit a migration"));
    impl->schema_version = version;
  }
  ANCHORING_RETURN_IF_ERROR(impl->PrepareWriter());
  ANCHORING_RETURN_IF_ERROR(impl->reader_db.Open(path, /*read_only=*/true));
  ANCHORING_RETURN_IF_ERROR(impl->episode_db.Open(path, /*read_only=*/false));
  ANCHORING_RETURN_IF_ERROR(impl->episode_db.Exec("PRAGMA foreign_keys = ON", "cannot configure the database"));
  {
    // The writer caches anchor keys; fill them from the file.
    Statement keys;
    ANCHORING_RETURN_IF_ERROR(keys.Prepare(impl->writer_db, "SELECT anchor_id, anchor_key, category, confidence FROM anchors"));
    Status status;
    while (keys.Step(&status)) {
      impl->anchor_keys[keys.Text(0)] = keys.Int(1);
      impl->last_static[keys.Text(0)] = {keys.Text(2), keys.Real(3)};
    }
    ANCHORING_RETURN_IF_ERROR(status);
  }
  Impl* raw = impl.get();
  impl->writer = std::thread([raw] { raw->WriterLoop(); });
  return std::unique_ptr<Store>(new Store(std::move(impl)));
}

Store::Store(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Store::~Store() {
  {
    std::lock_guard lock(impl_->queue_mutex);
    impl_->stopping = true;
  }
  impl_->queue_changed.notify_all();
  if (impl_->writer.joinable()) impl_->writer.join();
}

void Store::Append(AnchorDelta delta) {
  if (delta.empty() && delta.changed.empty()) return;
  {
    std::lock_guard lock(impl_->queue_mutex);
    if (impl_->queue.size() >= impl_->options.max_queued_deltas) {
      ++impl_->stats.deltas_dropped;
      return;
    }
    impl_->queue.push_back(std::move(delta));
    ++impl_->appended;
  }
  impl_->queue_changed.notify_all();
}

Status Store::Flush() {
  std::unique_lock lock(impl_->queue_mutex);
  const std::uint64_t target = impl_->appended;
  ++impl_->flush_waiters;
  impl_->queue_changed.notify_all();
  impl_->queue_changed.wait(lock, [&] { return impl_->committed >= target; });
  --impl_->flush_waiters;
  return impl_->last_error;
}

int Store::schema_version() const { return impl_->schema_version; }

StoreStats Store::stats() const {
  std::lock_guard lock(impl_->queue_mutex);
  return impl_->stats;
}

namespace {

// Fills r.anchor's position (the last sample at or before t) from `positions`.
Status AttachPosition(const Database& db, std::int64_t anchor_key, Time t, AnchorRecord& r) {
  Statement s;
  ANCHORING_RETURN_IF_ERROR(s.Prepare(db, "SELECT t, x, y, z FROM positions WHERE anchor_key = ?1 AND t <= ?2 "
                                          "ORDER BY t DESC LIMIT 1"));
  s.Bind(1, anchor_key);
  s.Bind(2, Micros(t));
  Status status;
  if (s.Step(&status))
    r.anchor.volatile_attributes[anchors::kPositionAttribute].push_back(
        {FromMicros(s.Int(0)), {static_cast<float>(s.Real(1)), static_cast<float>(s.Real(2)), static_cast<float>(s.Real(3))}});
  return status;
}

// The last value of a static attribute ("category", "confidence") at or
// before t; none when it had none recorded by then.
Result<std::optional<std::string>> StaticAt(const Database& db, std::int64_t anchor_key, std::string_view attribute,
                                            Time t) {
  Statement s;
  ANCHORING_RETURN_IF_ERROR(s.Prepare(db, "SELECT value FROM attribute_values WHERE anchor_key = ?1 AND "
                                          "attribute = ?2 AND t <= ?3 ORDER BY t DESC LIMIT 1"));
  s.Bind(1, anchor_key);
  s.Bind(2, attribute);
  s.Bind(3, Micros(t));
  Status status;
  std::optional<std::string> value;
  if (s.Step(&status)) value = s.Text(0);
  ANCHORING_RETURN_IF_ERROR(status);
  return value;
}

// Gives r.anchor the category and confidence it had at t (where none was
// recorded by then, the current ones stay), and says whether its category
// had been decided by then: only a relabel of it, or a merge into it,
// decides one.
Status AttachStaticAt(const Database& db, std::int64_t anchor_key, Time t, AnchorRecord& r) {
  ANCHORING_ASSIGN_OR_RETURN(std::optional<std::string> category, StaticAt(db, anchor_key, "category", t));
  if (category) r.anchor.category = std::move(*category);
  ANCHORING_ASSIGN_OR_RETURN(std::optional<std::string> confidence, StaticAt(db, anchor_key, "confidence", t));
  if (confidence) {
    char* end = nullptr;
    const double value = std::strtod(confidence->c_str(), &end);
    if (end == confidence->c_str() || *end != '\0')
      return InternalError("history: anchor '" + r.anchor.anchor_id.value() + "' has confidence '" + *confidence +
                           "', not a number");
    r.anchor.confidence = value;
  }
  if (!r.anchor.category_decided) return OkStatus();
  Statement s;
  ANCHORING_RETURN_IF_ERROR(s.Prepare(db, "SELECT 1 FROM events WHERE t <= ?2 AND ((kind = 'relabel' AND anchor_id = ?1) "
                                          "OR (kind = 'merge' AND json_extract(details, '$.into') = ?1)) LIMIT 1"));
  s.Bind(1, r.anchor.anchor_id.value());
  s.Bind(2, Micros(t));
  Status status;
  r.anchor.category_decided = s.Step(&status);
  return status;
}

}  // namespace

Result<std::vector<AnchorRecord>> Store::AnchorsAt(Time t, const std::optional<std::string>& category) const {
  std::lock_guard lock(impl_->reader_mutex);
  Statement s;
  ANCHORING_RETURN_IF_ERROR(s.Prepare(
      impl_->reader_db, std::string("SELECT ") + kAnchorColumns +
                            " FROM anchors WHERE created <= ?1 AND (deleted_at IS NULL OR deleted_at > ?1)" +
                            " ORDER BY anchor_id"));
  s.Bind(1, Micros(t));
  std::vector<AnchorRecord> out;
  Status status;
  while (s.Step(&status)) {
    AnchorRecord r = ReadAnchor(s);
    // Its static attributes as they were then: a category that feedback
    // changed later is not the one it had at t.
    ANCHORING_RETURN_IF_ERROR(AttachStaticAt(impl_->reader_db, s.Int(0), t, r));
    if (category && r.anchor.category != *category) continue;
    // The state at t: the last acquire / reacquire / lost event up to t.
    Statement state;
    ANCHORING_RETURN_IF_ERROR(state.Prepare(impl_->reader_db,
                                            "SELECT kind FROM events WHERE anchor_id = ?1 AND t <= ?2 AND kind IN "
                                            "('acquire', 'reacquire', 'lost') ORDER BY t DESC, event_id DESC LIMIT 1"));
    state.Bind(1, r.anchor.anchor_id.value());
    state.Bind(2, Micros(t));
    Status state_status;
    r.state = state.Step(&state_status) && state.Text(0) == "lost" ? "lost" : "active";
    ANCHORING_RETURN_IF_ERROR(state_status);
    r.anchor.state = r.state == "lost" ? anchors::AnchorState::kLost : anchors::AnchorState::kActive;
    r.deleted_at.reset();
    ANCHORING_RETURN_IF_ERROR(AttachPosition(impl_->reader_db, s.Int(0), t, r));
    out.push_back(std::move(r));
  }
  ANCHORING_RETURN_IF_ERROR(status);
  return out;
}

Result<std::vector<AnchorRecord>> Store::CurrentAnchors() const {
  std::lock_guard lock(impl_->reader_mutex);
  Statement s;
  ANCHORING_RETURN_IF_ERROR(s.Prepare(impl_->reader_db, std::string("SELECT ") + kAnchorColumns +
                                                            " FROM anchors WHERE deleted_at IS NULL ORDER BY anchor_id"));
  std::vector<AnchorRecord> out;
  Status status;
  while (s.Step(&status)) {
    AnchorRecord r = ReadAnchor(s);
    ANCHORING_RETURN_IF_ERROR(AttachPosition(impl_->reader_db, s.Int(0), Time::max(), r));
    out.push_back(std::move(r));
  }
  ANCHORING_RETURN_IF_ERROR(status);
  return out;
}

Result<AnchorRecord> Store::FindAnchor(const AnchorId& id) const {
  std::lock_guard lock(impl_->reader_mutex);
  Statement s;
  ANCHORING_RETURN_IF_ERROR(
      s.Prepare(impl_->reader_db, std::string("SELECT ") + kAnchorColumns + " FROM anchors WHERE anchor_id = ?1"));
  s.Bind(1, id.value());
  Status status;
  if (!s.Step(&status)) {
    ANCHORING_RETURN_IF_ERROR(status);
    return NotFoundError("anchor '" + id.value() + "' does not exist").WithDetail("anchor_id", id.value());
  }
  AnchorRecord r = ReadAnchor(s);
  ANCHORING_RETURN_IF_ERROR(AttachPosition(impl_->reader_db, s.Int(0), Time::max(), r));
  return r;
}

Result<std::vector<PositionRecord>> Store::History(const AnchorId& id, Time from, Time to, std::size_t limit) const {
  std::lock_guard lock(impl_->reader_mutex);
  Statement key;
  ANCHORING_RETURN_IF_ERROR(key.Prepare(impl_->reader_db, "SELECT anchor_key FROM anchors WHERE anchor_id = ?1"));
  key.Bind(1, id.value());
  Status status;
  if (!key.Step(&status)) {
    ANCHORING_RETURN_IF_ERROR(status);
    return NotFoundError("anchor '" + id.value() + "' does not exist").WithDetail("anchor_id", id.value());
  }
  Statement s;
  ANCHORING_RETURN_IF_ERROR(s.Prepare(impl_->reader_db, "SELECT t, x, y, z FROM positions WHERE anchor_key = ?1 "
                                                        "AND t >= ?2 AND t <= ?3 ORDER BY t LIMIT ?4"));
  s.Bind(1, key.Int(0));
  s.Bind(2, Micros(from));
  s.Bind(3, Micros(to));
  s.Bind(4, static_cast<std::int64_t>(limit));
  std::vector<PositionRecord> out;
  while (s.Step(&status))
    out.push_back({FromMicros(s.Int(0)), Eigen::Vector3f(static_cast<float>(s.Real(1)), static_cast<float>(s.Real(2)),
                                                         static_cast<float>(s.Real(3)))});
  ANCHORING_RETURN_IF_ERROR(status);
  return out;
}

Result<std::vector<EventRecord>> Store::Events(const EventQuery& q) const {
  std::lock_guard lock(impl_->reader_mutex);
  std::string sql = "SELECT event_id, t, kind, anchor_id, details FROM events WHERE t >= ?1 AND t <= ?2";
  if (q.anchor_id) sql += " AND anchor_id = ?3";
  if (q.kind) sql += " AND kind = ?4";
  sql += " ORDER BY t, event_id LIMIT ?5";
  Statement s;
  ANCHORING_RETURN_IF_ERROR(s.Prepare(impl_->reader_db, sql));
  s.Bind(1, Micros(q.from));
  s.Bind(2, Micros(q.to));
  if (q.anchor_id) s.Bind(3, q.anchor_id->value());
  if (q.kind) s.Bind(4, *q.kind);
  s.Bind(5, static_cast<std::int64_t>(q.limit));
  std::vector<EventRecord> out;
  Status status;
  while (s.Step(&status)) {
    EventRecord r;
    r.event_id = s.Int(0);
    r.event.stamp = FromMicros(s.Int(1));
    r.event.kind = anchors::ParseEventKind(s.Text(2)).value_or(EventKind::kAcquire);
    r.event.anchor_id = AnchorId(s.Text(3));
    const nlohmann::json details = nlohmann::json::parse(s.Text(4), nullptr, false);
    if (details.is_object())
      for (const auto& [k, v] : details.items()) r.event.details[k] = v.is_string() ? v.get<std::string>() : v.dump();
    out.push_back(std::move(r));
  }
  ANCHORING_RETURN_IF_ERROR(status);
  return out;
}

Result<StoredState> Store::LoadState() const {
  ANCHORING_ASSIGN_OR_RETURN(std::vector<AnchorRecord> current, CurrentAnchors());
  StoredState state;
  for (AnchorRecord& r : current) state.anchors.push_back(std::move(r.anchor));
  std::lock_guard lock(impl_->reader_mutex);
  Statement s;
  ANCHORING_RETURN_IF_ERROR(s.Prepare(impl_->reader_db, "SELECT category, value FROM symbol_counters"));
  Status status;
  while (s.Step(&status)) state.symbol_counters[s.Text(0)] = static_cast<std::uint64_t>(s.Int(1));
  ANCHORING_RETURN_IF_ERROR(status);
  return state;
}

namespace {

// The anchors of one episode, in the order written.
Status ReadEpisodeAnchors(const Database& db, EpisodeRecord& e) {
  Statement s;
  ANCHORING_RETURN_IF_ERROR(s.Prepare(db, "SELECT anchor_id, role, category, phrase, trajectory_slot FROM episode_anchors "
                                          "WHERE episode_id = ?1 ORDER BY ordinal"));
  s.Bind(1, e.episode_id);
  Status status;
  while (s.Step(&status)) e.anchors.push_back({AnchorId(s.Text(0)), s.Text(1), s.Text(2), s.Text(3), s.Text(4)});
  return status;
}

const char* kEpisodeColumns =
    "e.episode_id, e.action, e.t_from, e.t_to, e.source, COALESCE(s.text, ''), e.created "
    "FROM episodes e LEFT JOIN sentences s ON s.sentence_id = e.sentence_id";

EpisodeRecord ReadEpisode(const Statement& s) {
  EpisodeRecord e;
  e.episode_id = s.Int(0);
  e.action = s.Text(1);
  e.from = FromMicros(s.Int(2));
  e.to = FromMicros(s.Int(3));
  e.source = s.Text(4);
  e.text = s.Text(5);
  e.created = FromMicros(s.Int(6));
  return e;
}

}  // namespace

Result<EpisodeRecord> Store::AppendEpisode(EpisodeRecord e) {
  std::lock_guard lock(impl_->episode_mutex);
  Database& db = impl_->episode_db;
  ANCHORING_RETURN_IF_ERROR(db.Exec("BEGIN IMMEDIATE", "cannot begin a transaction"));
  auto write = [&]() -> Status {
    std::optional<std::int64_t> sentence_id;
    if (!e.text.empty()) {
      Statement s;
      ANCHORING_RETURN_IF_ERROR(
          s.Prepare(db, "INSERT INTO sentences (text, received, t_from, t_to) VALUES (?1, ?2, ?3, ?4) RETURNING sentence_id"));
      s.Bind(1, e.text);
      s.Bind(2, Micros(e.created));
      s.Bind(3, Micros(e.from));
      s.Bind(4, Micros(e.to));
      Status status;
      if (s.Step(&status)) sentence_id = s.Int(0);
      ANCHORING_RETURN_IF_ERROR(status);
    }
    Statement s;
    ANCHORING_RETURN_IF_ERROR(s.Prepare(db, "INSERT INTO episodes (action, t_from, t_to, source, sentence_id, created) "
                                            "VALUES (?1, ?2, ?3, ?4, ?5, ?6) RETURNING episode_id"));
    s.Bind(1, e.action);
    s.Bind(2, Micros(e.from));
    s.Bind(3, Micros(e.to));
    s.Bind(4, e.source);
    if (sentence_id) s.Bind(5, *sentence_id); else s.BindNull(5);
    s.Bind(6, Micros(e.created));
    Status status;
    if (s.Step(&status)) e.episode_id = s.Int(0);
    ANCHORING_RETURN_IF_ERROR(status);
    Statement a;
    ANCHORING_RETURN_IF_ERROR(a.Prepare(db, "INSERT INTO episode_anchors (episode_id, anchor_id, role, category, phrase, "
                                            "trajectory_slot, ordinal) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)"));
    std::int64_t ordinal = 0;
    for (const EpisodeAnchor& x : e.anchors) {
      a.Bind(7, ordinal++);
      a.Bind(1, e.episode_id);
      a.Bind(2, x.anchor_id.value());
      a.Bind(3, x.role);
      a.Bind(4, x.category);
      a.Bind(5, x.phrase);
      a.Bind(6, x.trajectory_slot);
      ANCHORING_RETURN_IF_ERROR(a.Run());
    }
    return OkStatus();
  };
  Status status = write();
  status = status.ok() ? db.Exec("COMMIT", "cannot commit") : status;
  if (!status.ok()) {
    db.Exec("ROLLBACK", "rollback").ok();
    return status;
  }
  return e;
}

Result<std::vector<EpisodeRecord>> Store::Episodes(const EpisodeQuery& q) const {
  std::lock_guard lock(impl_->reader_mutex);
  Statement s;
  ANCHORING_RETURN_IF_ERROR(s.Prepare(impl_->reader_db, std::string("SELECT ") + kEpisodeColumns +
                                                            (q.action ? " WHERE e.action = ?1" : "") +
                                                            " ORDER BY e.episode_id DESC LIMIT ?2"));
  if (q.action) s.Bind(1, *q.action);
  s.Bind(2, static_cast<std::int64_t>(q.limit));
  std::vector<EpisodeRecord> out;
  Status status;
  while (s.Step(&status)) out.push_back(ReadEpisode(s));
  ANCHORING_RETURN_IF_ERROR(status);
  for (EpisodeRecord& e : out) ANCHORING_RETURN_IF_ERROR(ReadEpisodeAnchors(impl_->reader_db, e));
  return out;
}

Result<EpisodeRecord> Store::FindEpisode(std::int64_t episode_id) const {
  std::lock_guard lock(impl_->reader_mutex);
  Statement s;
  ANCHORING_RETURN_IF_ERROR(
      s.Prepare(impl_->reader_db, std::string("SELECT ") + kEpisodeColumns + " WHERE e.episode_id = ?1"));
  s.Bind(1, episode_id);
  Status status;
  if (!s.Step(&status)) {
    ANCHORING_RETURN_IF_ERROR(status);
    return NotFoundError("episode " + std::to_string(episode_id) + " does not exist")
        .WithDetail("episode_id", std::to_string(episode_id));
  }
  EpisodeRecord e = ReadEpisode(s);
  ANCHORING_RETURN_IF_ERROR(ReadEpisodeAnchors(impl_->reader_db, e));
  return e;
}

}  // namespace anchoring::history
