-- 0002: 'action' events: online action recognition (engine/learning) records
-- when a pair of anchors starts an action, when its most probable action
-- changes, and when it ends; details name the other anchor, the action and
-- its probability. SQLite cannot alter a CHECK constraint, so the events
-- table is rebuilt with the same rows, ids and indexes.
CREATE TABLE events_new (
  event_id  INTEGER PRIMARY KEY,
  t         INTEGER NOT NULL,
  kind      TEXT NOT NULL CHECK (kind IN ('acquire', 'reacquire', 'track', 'lost', 'delete', 'merge', 'relabel',
                                          'action')),
  anchor_id TEXT NOT NULL,
  details   TEXT NOT NULL DEFAULT '{}'             -- JSON object
);
INSERT INTO events_new (event_id, t, kind, anchor_id, details) SELECT event_id, t, kind, anchor_id, details FROM events;
DROP TABLE events;
ALTER TABLE events_new RENAME TO events;
CREATE INDEX events_by_time ON events (t);
CREATE INDEX events_by_anchor ON events (anchor_id, t);
