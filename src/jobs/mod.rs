//! Job specifications: the serde types of the experiment definitions accepted by
//! `mammasim run spec.json` (and, later, `POST /v1/jobs`), with their validation.

pub mod spec;
pub mod static_spec;

pub use spec::{JobSpec, MeshSource, SpecError};
pub use static_spec::StaticSpec;
