-- 0004: whether feedback decided an anchor's category (Anchor::category_decided,
-- README "Feedback into anchoring"): a relabel or merge that the recognised
-- action and commonsense chose fixes the category against later percepts.
-- Kept, so that a daemon restarted on its database keeps it too.
ALTER TABLE anchors ADD COLUMN category_decided INTEGER NOT NULL DEFAULT 0;
