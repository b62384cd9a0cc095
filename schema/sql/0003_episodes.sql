-- 0003: labelled episodes from sentences (issue 8, POST /api/v1/sentences).
-- 0001 made sentences, episodes and episode_anchors; an episode's anchors
-- now also keep the category they were bound by and the noun phrase that
-- named them ("wooden spoon"), and their place in the learning trajectory
-- (the mover is the trajectory's first anchor, the partner its second,
-- learning::Trajectory a and b), and the order the sentence named
-- them in. Episodes are listed by action, newest first.
ALTER TABLE episode_anchors ADD COLUMN category TEXT NOT NULL DEFAULT '';
ALTER TABLE episode_anchors ADD COLUMN phrase TEXT NOT NULL DEFAULT '';
ALTER TABLE episode_anchors ADD COLUMN trajectory_slot TEXT NOT NULL DEFAULT ''
  CHECK (trajectory_slot IN ('', 'mover', 'partner'));
ALTER TABLE episode_anchors ADD COLUMN ordinal INTEGER NOT NULL DEFAULT 0;  -- the order written
CREATE INDEX episodes_by_action ON episodes (action, episode_id);
