-- Uploaded meshes, stored as zlib-compressed native JSON.
CREATE TABLE meshes (
    id TEXT PRIMARY KEY NOT NULL,
    tenant TEXT NOT NULL DEFAULT '',
    name TEXT,
    source_format TEXT NOT NULL,
    nodes INTEGER NOT NULL,
    tets INTEGER NOT NULL,
    info TEXT NOT NULL,
    data BLOB NOT NULL,
    created_at INTEGER NOT NULL
);
CREATE INDEX meshes_tenant ON meshes (tenant, created_at);
