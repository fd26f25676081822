-- Child tasks: a job's independent evaluations (a calibration stage's alphas) as jobs of
-- kind 'evaluation' that any worker claims; `task_key` names the evaluation within its
-- parent, once. The claim takes a running job's children before other jobs of the same
-- priority, so that the queue's order is part of the index.
ALTER TABLE jobs ADD COLUMN parent_id TEXT REFERENCES jobs (id) ON DELETE CASCADE;
ALTER TABLE jobs ADD COLUMN task_key TEXT;
CREATE UNIQUE INDEX jobs_children ON jobs (parent_id, task_key) WHERE parent_id IS NOT NULL;
DROP INDEX jobs_queue;
CREATE INDEX jobs_queue ON jobs (priority DESC, (parent_id IS NULL), created_at, rowid)
    WHERE status = 'queued';
