-- The PostgreSQL schema: the same tables and columns as SQLite's migrations 0001-0006 (the
-- store's statements are shared), with PostgreSQL's types. Times are Unix milliseconds;
-- flags are 0/1 integers as in SQLite. `rowid` is an identity column: SQLite's implicit
-- rowid, which orders pages and breaks ties in the queue, made explicit.

CREATE TABLE jobs (
    rowid BIGINT GENERATED ALWAYS AS IDENTITY UNIQUE,
    id TEXT PRIMARY KEY NOT NULL,
    tenant TEXT NOT NULL DEFAULT '',
    kind TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN ('queued', 'running', 'succeeded', 'failed', 'cancelled')),
    priority BIGINT NOT NULL DEFAULT 0,
    attempts BIGINT NOT NULL DEFAULT 0,
    max_attempts BIGINT NOT NULL DEFAULT 3,
    lease_owner TEXT,
    lease_expires_at BIGINT,
    cancel_requested BIGINT NOT NULL DEFAULT 0,
    progress TEXT,
    spec TEXT NOT NULL,
    result TEXT,
    error TEXT,
    idempotency_key TEXT,
    request_hash TEXT,
    created_at BIGINT NOT NULL,
    started_at BIGINT,
    finished_at BIGINT,
    plan TEXT
);
CREATE UNIQUE INDEX jobs_idempotency ON jobs (tenant, idempotency_key) WHERE idempotency_key IS NOT NULL;
-- the claim reads only queued rows: a partial index keeps it small however many jobs finished
CREATE INDEX jobs_queue ON jobs (priority DESC, created_at, rowid) WHERE status = 'queued';
CREATE INDEX jobs_leases ON jobs (lease_expires_at) WHERE status = 'running';
CREATE INDEX jobs_tenant ON jobs (tenant, status);

CREATE TABLE meshes (
    rowid BIGINT GENERATED ALWAYS AS IDENTITY UNIQUE,
    id TEXT PRIMARY KEY NOT NULL,
    tenant TEXT NOT NULL DEFAULT '',
    name TEXT,
    source_format TEXT NOT NULL,
    nodes BIGINT NOT NULL,
    tets BIGINT NOT NULL,
    info TEXT NOT NULL,
    data BYTEA NOT NULL,
    created_at BIGINT NOT NULL
);
CREATE INDEX meshes_tenant ON meshes (tenant, created_at);

-- Large job outputs in their own table, so that the queue's rows stay small.
CREATE TABLE job_blobs (
    job_id TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
    name TEXT NOT NULL,
    content_type TEXT NOT NULL,
    data BYTEA NOT NULL,
    PRIMARY KEY (job_id, name)
);

CREATE TABLE traces (
    rowid BIGINT GENERATED ALWAYS AS IDENTITY UNIQUE,
    id TEXT PRIMARY KEY NOT NULL,
    tenant TEXT NOT NULL DEFAULT '',
    info TEXT NOT NULL,
    data BYTEA NOT NULL,
    created_at BIGINT NOT NULL
);
CREATE INDEX traces_tenant ON traces (tenant, created_at);

CREATE TABLE readiness (
    id BIGINT PRIMARY KEY NOT NULL,
    at BIGINT NOT NULL
);
