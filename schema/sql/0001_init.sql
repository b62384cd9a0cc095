-- 0001: anchors, their attribute values and samples, events, sentences, episodes.
-- Times are INTEGER microseconds since the Unix epoch (the API prints seconds).
-- Column names are the API's JSON field names and the C++ accessors.

-- One row per anchor ever acquired. A deleted anchor keeps its row, with
-- deleted_at set, so that the anchor space can be queried at any past time.
CREATE TABLE anchors (
  anchor_key            INTEGER PRIMARY KEY,       -- internal, compact key for the sample tables
  anchor_id             TEXT NOT NULL UNIQUE,      -- the symbol, e.g. 'coffee-mug-1'
  category              TEXT NOT NULL,
  confidence            REAL NOT NULL,
  category_distribution TEXT NOT NULL,             -- JSON object: category -> mean probability
  state                 TEXT NOT NULL CHECK (state IN ('active', 'lost', 'deleted')),
  confirmed             INTEGER NOT NULL DEFAULT 0,
  observations          INTEGER NOT NULL DEFAULT 0,
  created               INTEGER NOT NULL,
  last_seen             INTEGER NOT NULL,
  deleted_at            INTEGER                    -- NULL while the anchor exists
);
CREATE INDEX anchors_by_category ON anchors (category);

-- Static attribute values over time: every change of category or confidence.
CREATE TABLE attribute_values (
  anchor_key INTEGER NOT NULL REFERENCES anchors (anchor_key),
  t          INTEGER NOT NULL,
  attribute  TEXT NOT NULL,                        -- 'category', 'confidence'
  value      TEXT NOT NULL,
  PRIMARY KEY (anchor_key, attribute, t)
) WITHOUT ROWID;

-- The position attribute: one row per sample, clustered by anchor and time so
-- that one anchor's history in a window is one contiguous range scan.
CREATE TABLE positions (
  anchor_key INTEGER NOT NULL REFERENCES anchors (anchor_key),
  t          INTEGER NOT NULL,
  x          REAL NOT NULL,
  y          REAL NOT NULL,
  z          REAL NOT NULL,
  PRIMARY KEY (anchor_key, t)
) WITHOUT ROWID;

-- Further volatile attributes (e.g. colour): values as a JSON array.
CREATE TABLE samples (
  anchor_key INTEGER NOT NULL REFERENCES anchors (anchor_key),
  attribute  TEXT NOT NULL,
  t          INTEGER NOT NULL,
  value      TEXT NOT NULL,
  PRIMARY KEY (anchor_key, attribute, t)
) WITHOUT ROWID;

-- What happened: acquire, reacquire, track, lost, delete, merge, relabel.
CREATE TABLE events (
  event_id  INTEGER PRIMARY KEY,
  t         INTEGER NOT NULL,
  kind      TEXT NOT NULL CHECK (kind IN ('acquire', 'reacquire', 'track', 'lost', 'delete', 'merge', 'relabel')),
  anchor_id TEXT NOT NULL,
  details   TEXT NOT NULL DEFAULT '{}'             -- JSON object
);
CREATE INDEX events_by_time ON events (t);
CREATE INDEX events_by_anchor ON events (anchor_id, t);

-- The next number of each category's symbols, so that symbols stay unique
-- across restarts ('coffee-mug-3' after 'coffee-mug-2').
CREATE TABLE symbol_counters (
  category TEXT PRIMARY KEY,
  value    INTEGER NOT NULL
) WITHOUT ROWID;

-- Sentences users uploaded to label what happened, and the episodes they make.
CREATE TABLE sentences (
  sentence_id INTEGER PRIMARY KEY,
  text        TEXT NOT NULL,
  received    INTEGER NOT NULL,
  t_from      INTEGER NOT NULL,
  t_to        INTEGER NOT NULL
);

CREATE TABLE episodes (
  episode_id  INTEGER PRIMARY KEY,
  action      TEXT NOT NULL,                       -- pour, stir, put, grate, slice
  t_from      INTEGER NOT NULL,
  t_to        INTEGER NOT NULL,
  source      TEXT NOT NULL,                       -- 'sentence', 'simulator', ...
  sentence_id INTEGER REFERENCES sentences (sentence_id),
  created     INTEGER NOT NULL
);

CREATE TABLE episode_anchors (
  episode_id INTEGER NOT NULL REFERENCES episodes (episode_id),
  anchor_id  TEXT NOT NULL,
  role       TEXT NOT NULL,                        -- e.g. 'tool', 'target', or the noun's category
  PRIMARY KEY (episode_id, anchor_id)
) WITHOUT ROWID;
