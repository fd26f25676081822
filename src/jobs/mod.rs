//! Job specifications: the serde types of the experiment definitions accepted by
//! `mammasim run spec.json` and `POST /v1/jobs`, with their validation; the worker pool that
//! runs them for the service, and the event fan-out for progress streams.

pub mod builtin;
pub mod compression_job;
pub mod compression_spec;
pub mod events;
pub mod lean_jobs;
pub mod lean_spec;
pub mod niftysim_import;
pub mod output;
pub mod spec;
pub mod static_spec;
pub mod worker;

pub use spec::{JobSpec, MeshSource, SpecError};
pub use static_spec::StaticSpec;
