-- What compiling a job found out (nodes, tets, equations, estimate, warnings), stored at
-- submission; and the artifact names shared with the command line.
ALTER TABLE jobs ADD COLUMN plan TEXT;
UPDATE job_blobs SET name = 'deformed.vtu' WHERE name = 'mesh.vtu';
UPDATE job_blobs SET name = 'deformed.json' WHERE name = 'mesh.json';
