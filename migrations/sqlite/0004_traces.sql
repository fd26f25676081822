-- Uploaded motion-capture traces, stored as zlib-compressed CSV (time + marker columns, mm).
CREATE TABLE traces (
    id TEXT PRIMARY KEY NOT NULL,
    tenant TEXT NOT NULL DEFAULT '',
    info TEXT NOT NULL,
    data BLOB NOT NULL,
    created_at INTEGER NOT NULL
);
CREATE INDEX traces_tenant ON traces (tenant, created_at);
