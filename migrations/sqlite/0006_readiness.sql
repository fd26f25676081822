-- One row that readiness rewrites: a store that cannot commit a write is not ready.
CREATE TABLE readiness (
    id INTEGER PRIMARY KEY NOT NULL,
    at INTEGER NOT NULL
);
