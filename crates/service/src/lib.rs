//! The HTTP service: the API (axum), the job store and queue (sqlx, SQLite), the worker pool
//! that runs compiled job plans on OS threads, and the progress fan-out to SSE.

pub mod api;
pub mod compile;
pub mod events;
pub mod fan_out;
pub mod job_observer;
pub mod store;
pub mod worker;
