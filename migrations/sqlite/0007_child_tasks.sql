-- Child tasks: a job's independent evaluations (a calibration stage's alphas) as jobs of
-- kind 'evaluation' that any worker claims; `task_key` names the evaluation within its
-- parent, once.
ALTER TABLE jobs ADD COLUMN parent_id TEXT REFERENCES jobs (id) ON DELETE CASCADE;
ALTER TABLE jobs ADD COLUMN task_key TEXT;
CREATE UNIQUE INDEX jobs_children ON jobs (parent_id, task_key) WHERE parent_id IS NOT NULL;
-- The claim's order as an index of the queued jobs only: the claim reads its first entry
-- however many jobs wait or have finished (SQLite keeps the rowid in every index).
CREATE INDEX jobs_claim ON jobs (priority DESC, (parent_id IS NULL), created_at)
    WHERE status = 'queued';
