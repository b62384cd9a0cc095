// Store: the append-only record of what the robot has seen, in SQLite.
//
// Anchors, their attribute values and samples, and events go in the tables
// of schema/sql (migrations applied at Open, embedded in the binary). The
// database runs in WAL mode; one writer thread takes AnchorDeltas from a
// queue and commits them in batched transactions with prepared statements,
// at least every commit_interval, so a crash loses at most that much.
// Queries answer the anchor space at a past time, one anchor's history in a
// window, and the events in a window.
//
// Threads: Append() is called by one thread (the pipeline's) and never
// blocks on the disk; queries may be called from any thread (they share one
// read connection under a mutex). SQLite errors are translated here:
// SQLITE_BUSY/LOCKED -> kUnavailable, SQLITE_CORRUPT/NOTADB -> kDataLoss,
// SQLITE_CONSTRAINT -> kFailedPrecondition, anything else -> kInternal.
#ifndef ANCHORING_HISTORY_STORE_H_
#define ANCHORING_HISTORY_STORE_H_

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "anchoring/anchors/anchor.h"
#include "anchoring/core/status.h"
#include "anchoring/core/time.h"

namespace anchoring::history {

struct StoreOptions {
  Duration commit_interval = std::chrono::milliseconds(200);  // the most a crash can lose
  std::size_t max_queued_deltas = 100'000;  // beyond this Append() drops and counts (never blocks the pipeline)
  /// Continuous track and re-acquire events (AnchorEvent::continuous) happen
  /// every frame for every visible anchor; their positions are already in
  /// `positions`. Off by default: the events table keeps acquires, re-acquires
  /// after a gap, losses, deletions, merges and relabels.
  bool record_continuous_events = false;
};

/// An anchor as the store knows it (the `anchors` table).
struct AnchorRecord {
  anchors::Anchor anchor;  // volatile_attributes holds the position at the queried time, if any
  std::optional<Time> deleted_at;
  std::string state;  // "active", "lost" or "deleted"
};

struct PositionRecord {
  Time t{};
  Eigen::Vector3f position = Eigen::Vector3f::Zero();
};

struct EventRecord {
  std::int64_t event_id = 0;
  anchors::AnchorEvent event;
};

struct EventQuery {
  Time from{};
  Time to = Time::max();
  std::optional<AnchorId> anchor_id;
  std::optional<std::string> kind;
  std::size_t limit = 1000;
};

/// What a restarted daemon continues from.
struct StoredState {
  std::vector<anchors::Anchor> anchors;  // not deleted, each with its last position
  std::map<std::string, std::uint64_t> symbol_counters;
};

/// One anchor of a labelled episode (the `episode_anchors` table).
struct EpisodeAnchor {
  AnchorId anchor_id;
  std::string role;             // the sentence's: "patient", "tool", "target", "source"
  std::string category;         // the category it was bound by
  std::string phrase;           // the noun phrase that named it: "wooden spoon"
  std::string trajectory_slot;  // "mover" (learning::Trajectory a), "partner" (b) or ""
};

/// A labelled episode: an action over a time window with its anchors, for
/// training (the `episodes` table and its sentence).
struct EpisodeRecord {
  std::int64_t episode_id = 0;  // set by AppendEpisode
  std::string action;           // pour, put, stir, grate, slice
  Time from{}, to{};
  std::string source = "sentence";
  std::string text;             // the sentence, when source is "sentence"
  Time created{};
  std::vector<EpisodeAnchor> anchors;
};

struct EpisodeQuery {
  std::optional<std::string> action;
  std::size_t limit = 100;
};

struct StoreStats {
  std::uint64_t deltas_written = 0;
  std::uint64_t samples_written = 0;
  std::uint64_t events_written = 0;
  std::uint64_t deltas_dropped = 0;
  std::uint64_t transactions = 0;
};

class Store {
 public:
  /// Opens (creating if needed) the database at `path` and applies the
  /// migrations it lacks. kUnavailable when the file cannot be opened or is
  /// locked, kDataLoss when it is not a SQLite database or is corrupt,
  /// kFailedPrecondition when it is newer than this binary's schema.
  static Result<std::unique_ptr<Store>> Open(const std::string& path, StoreOptions options = {});
  ~Store();  // flushes and commits what is queued, then closes

  /// Queues a delta for the writer thread. Never blocks on the disk.
  void Append(anchors::AnchorDelta delta);
  /// Blocks until everything appended so far is committed; returns the
  /// writer's last error, if any.
  Status Flush();

  /// The anchors that existed at time t (created <= t, not deleted by t), each
  /// with its last position sample at or before t, its state, category and
  /// confidence as they were at t (the optional category filter is on that
  /// one), and whether its category had been decided by then. Its category
  /// distribution and `confirmed` are the current ones.
  Result<std::vector<AnchorRecord>> AnchorsAt(Time t, const std::optional<std::string>& category = std::nullopt) const;
  /// Every anchor not deleted, now (after the committed deltas).
  Result<std::vector<AnchorRecord>> CurrentAnchors() const;
  /// One anchor. kNotFound when no anchor ever had that id.
  Result<AnchorRecord> FindAnchor(const AnchorId& id) const;
  /// Its position samples with from <= t <= to, oldest first, at most `limit`.
  /// kNotFound for an unknown anchor.
  Result<std::vector<PositionRecord>> History(const AnchorId& id, Time from, Time to,
                                              std::size_t limit) const;
  Result<std::vector<EventRecord>> Events(const EventQuery& query) const;
  /// The state a restarted daemon continues from.
  Result<StoredState> LoadState() const;

  /// Writes one labelled episode (its sentence, the episode, its anchors)
  /// in one transaction, on a connection of its own: it waits for the
  /// writer thread's transaction at most the busy timeout (2 s), then
  /// answers kUnavailable; it never delays Append(). Returns the episode
  /// with episode_id set. Any thread; episodes are written one at a time.
  Result<EpisodeRecord> AppendEpisode(EpisodeRecord episode);
  /// The episodes, newest first, at most `limit`, of one action if given.
  Result<std::vector<EpisodeRecord>> Episodes(const EpisodeQuery& query) const;
  /// One episode; kNotFound (detail episode_id) when there is none with that id.
  Result<EpisodeRecord> FindEpisode(std::int64_t episode_id) const;

  /// The applied schema version (the highest migration number).
  int schema_version() const;
  StoreStats stats() const;

  struct Impl;

 private:
  explicit Store(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

/// The migrations compiled into this binary: (version, SQL), ascending.
const std::vector<std::pair<int, std::string>>& Migrations();

}  // namespace anchoring::history

#endif  // ANCHORING_HISTORY_STORE_H_
