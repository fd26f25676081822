//! The tagged job specification and its shared pieces.

use super::compression_spec::CompressionSpec;
use super::lean_spec::{CalibrateSpec, DynamicSpec};
use super::static_spec::StaticSpec;
use serde::{Deserialize, Serialize};

/// A job, tagged by `"kind"`. (Parsed once per job; the size difference of the variants
/// does not matter.)
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[allow(clippy::large_enum_variant)]
pub enum JobSpec {
    Static(StaticSpec),
    Dynamic(DynamicSpec),
    Calibrate(CalibrateSpec),
    Compression(CompressionSpec),
}

impl JobSpec {
    /// The mesh the job runs on.
    pub fn mesh(&self) -> &MeshSource {
        match self {
            JobSpec::Static(s) => &s.mesh,
            JobSpec::Dynamic(d) => &d.subject.mesh,
            JobSpec::Calibrate(c) => &c.subject.mesh,
            JobSpec::Compression(c) => &c.breast.mesh,
        }
    }

    /// Checks everything that does not need the mesh.
    pub fn validate(&self) -> Result<(), SpecError> {
        match self {
            JobSpec::Static(s) => s.validate(),
            JobSpec::Dynamic(d) => d.validate(),
            JobSpec::Calibrate(c) => c.validate(),
            JobSpec::Compression(c) => c.validate(),
        }
    }

    pub fn kind(&self) -> &'static str {
        match self {
            JobSpec::Static(_) => "static",
            JobSpec::Dynamic(_) => "dynamic",
            JobSpec::Calibrate(_) => "calibrate",
            JobSpec::Compression(_) => "compression",
        }
    }
}

/// Where the mesh of a job comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum MeshSource {
    /// `"phantom"`: the built-in breast-on-slab subject.
    Named(String),
    /// `{"file": "path/mesh.json"}`, relative to the spec file's folder.
    File { file: String },
    /// `{"inline": {...native JSON mesh...}}`.
    Inline { inline: serde_json::Value },
    /// `{"id": "..."}`: a mesh uploaded to the service (`POST /v1/meshes`).
    Uploaded { id: String },
}

/// A specification error, naming the offending field by its JSON pointer (RFC 6901).
#[derive(Debug, Clone, PartialEq, thiserror::Error, Serialize)]
#[error("{pointer}: {message}")]
pub struct SpecError {
    pub pointer: String,
    pub message: String,
}

impl SpecError {
    pub fn new(pointer: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            pointer: pointer.into(),
            message: message.into(),
        }
    }
}

/// Escapes a map key for use in a JSON pointer.
pub fn pointer_key(key: &str) -> String {
    key.replace('~', "~0").replace('/', "~1")
}
