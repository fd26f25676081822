//! Job specifications: the serde types of the experiment definitions accepted by
//! `mammasim run spec.json` and `POST /v1/jobs`, compiled once into a [`Plan`] that the
//! command line and the service's workers run alike, with one list of artifacts per kind.
//!
//! ```text
//! JobSpec ──compile(&dyn Inputs)──> Plan ──run(&dyn Observer)──> JobOutput { report, artifacts }
//! ```

pub mod artifacts;
pub mod bra_fit_job;
pub mod bra_fit_spec;
pub mod builtin;
pub mod compression_job;
pub mod compression_spec;
pub mod implant_catalogue;
pub mod implant_job;
pub mod implant_spec;
pub mod inputs;
pub mod lean_jobs;
pub mod lean_report;
pub mod lean_spec;
pub mod marker_trace;
pub mod material_spec;
pub mod niftysim_import;
pub mod outcome;
pub mod plan;
pub mod schema;
pub mod source;
pub mod spec;
pub mod spec_error;
pub mod static_job;
pub mod static_spec;

pub use artifacts::Artifact;
pub use inputs::{Inputs, Resolver, Upload};
pub use lean_jobs::FanOut;
pub use outcome::{JobOutput, PlanFacts, Report, RunError};
pub use plan::Plan;
pub use source::{GroupedSurfaceSource, MeshSource, SurfaceSource, TraceSource};
pub use spec::JobSpec;
pub use spec_error::{pointer_key, shorten, SpecError};
pub use static_spec::StaticSpec;
