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
