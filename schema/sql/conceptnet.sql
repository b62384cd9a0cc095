-- The offline ConceptNet knowledge base (engine/affordance), in the same
-- database file as the history; created by the affordance module when it
-- opens the file (its own tables, outside the history's migrations).
-- One row per ConceptNet 5 edge, by its URI; *_concept is the node URI cut
-- to /c/LANG/TERM, so that a query for /c/en/spoon finds every sense.
CREATE TABLE IF NOT EXISTS conceptnet_edges (
  uri           TEXT PRIMARY KEY,                  -- /a/[/r/UsedFor/,/c/en/spoon/,/c/en/stir_soup/]
  rel           TEXT NOT NULL,                     -- /r/UsedFor
  start         TEXT NOT NULL,
  end           TEXT NOT NULL,
  start_concept TEXT NOT NULL,
  end_concept   TEXT NOT NULL,
  start_label   TEXT NOT NULL,
  end_label     TEXT NOT NULL,
  weight        REAL NOT NULL,
  surface_text  TEXT NOT NULL DEFAULT '',
  dataset       TEXT NOT NULL DEFAULT '',
  license       TEXT NOT NULL DEFAULT ''
) WITHOUT ROWID;
CREATE INDEX IF NOT EXISTS conceptnet_by_start ON conceptnet_edges (start_concept, rel);
CREATE INDEX IF NOT EXISTS conceptnet_by_end ON conceptnet_edges (end_concept, rel);
-- The cache of upstream answers (affordance::ConceptNetCache): one row per
-- normalised request (path + sorted query, "/c/en/spoon?limit=1000").
-- kind 'positive' keeps the body; 'not_found' (404) and 'empty' (no edges)
-- are negative entries with an empty body. Times are Unix seconds; a row
-- past expires_at is stale: served only while upstream cannot answer.
CREATE TABLE IF NOT EXISTS conceptnet_cache (
  request    TEXT PRIMARY KEY,
  kind       TEXT NOT NULL CHECK (kind IN ('positive', 'not_found', 'empty')),
  body       TEXT NOT NULL DEFAULT '',
  fetched_at INTEGER NOT NULL,
  expires_at INTEGER NOT NULL
) WITHOUT ROWID;
