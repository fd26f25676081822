//! The tagged job specification: parsed from `mammasim run spec.json` and `POST /v1/jobs`,
//! compiled once into a [`Plan`].

use crate::bra_fit_spec::BraFitSpec;
use crate::compression_spec::{CompressionSpec, LesionSpec};
use crate::inputs::{Inputs, Upload};
use crate::lean_spec::{CalibrateSpec, DynamicSpec};
use crate::plan::{Plan, Work};
use crate::source::{MeshSource, TraceSource};
use crate::spec_error::SpecError;
use crate::static_spec::StaticSpec;
use serde::{Deserialize, Serialize};

/// A job, tagged by `"kind"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[allow(clippy::large_enum_variant)]
pub enum JobSpec {
    Static(StaticSpec),
    Dynamic(DynamicSpec),
    Calibrate(CalibrateSpec),
    Compression(CompressionSpec),
    BraFit(BraFitSpec),
}

impl JobSpec {
    pub fn kind(&self) -> &'static str {
        match self {
            JobSpec::Static(_) => "static",
            JobSpec::Dynamic(_) => "dynamic",
            JobSpec::Calibrate(_) => "calibrate",
            JobSpec::Compression(_) => "compression",
            JobSpec::BraFit(_) => "bra_fit",
        }
    }

    /// Validates the whole job and prepares everything its run needs, resolving each mesh,
    /// surface and trace it names through `inputs` once. Errors name the field by its JSON
    /// pointer.
    pub fn compile(&self, inputs: &dyn Inputs) -> Result<Plan, SpecError> {
        let (work, facts) = match self {
            JobSpec::Static(s) => {
                let (p, f) = s.compile(inputs)?;
                (Work::Static(Box::new(p)), f)
            }
            JobSpec::Compression(c) => {
                let (p, f) = c.compile(inputs)?;
                (Work::Compression(Box::new(p)), f)
            }
            JobSpec::Dynamic(d) => {
                let (p, f) = d.compile(inputs)?;
                (Work::Dynamic(Box::new(p)), f)
            }
            JobSpec::Calibrate(c) => {
                let (p, f) = c.compile(inputs)?;
                (Work::Calibrate(Box::new(p)), f)
            }
            JobSpec::BraFit(b) => {
                let (p, f) = b.compile(inputs)?;
                (Work::BraFit(Box::new(p)), f)
            }
        };
        Ok(Plan { facts, work })
    }

    /// Every mesh the job names, with its pointer.
    pub fn meshes(&self) -> Vec<(&MeshSource, &'static str)> {
        match self {
            JobSpec::Static(s) => vec![(&s.mesh, "/mesh")],
            JobSpec::Dynamic(d) => vec![(&d.subject.mesh, "/subject/mesh")],
            JobSpec::Calibrate(c) => vec![(&c.subject.mesh, "/subject/mesh")],
            JobSpec::BraFit(b) => vec![(&b.subject.mesh, "/subject/mesh")],
            JobSpec::Compression(c) => {
                let mut v = vec![(&c.breast.mesh, "/breast/mesh")];
                if let LesionSpec::Embedded { mesh, .. } = &c.lesion {
                    v.push((mesh, "/lesion/mesh"));
                }
                if let Some(m) = c.observed.as_ref().and_then(|o| o.mesh.as_ref()) {
                    v.push((m, "/observed/mesh"));
                }
                if let Some(r) = &c.reference {
                    v.push((&r.mesh, "/reference/mesh"));
                }
                v
            }
        }
    }

    /// Every trace the job reads, with its pointer.
    pub fn traces(&self) -> Vec<(&TraceSource, &'static str)> {
        match self {
            JobSpec::Static(_) | JobSpec::Compression(_) | JobSpec::BraFit(_) => Vec::new(),
            JobSpec::Dynamic(d) => d
                .motion
                .trace()
                .map(|(t, _, at, _)| vec![(t, at)])
                .unwrap_or_default(),
            JobSpec::Calibrate(c) => {
                let mut v = vec![(&c.trace, "/trace")];
                if let Some(w) = &c.walking {
                    v.push((&w.trace, "/walking/trace"));
                }
                v
            }
        }
    }

    /// The uploads the job refers to, for the service to fetch before compiling.
    pub fn uploads(&self) -> Vec<Upload> {
        let meshes = self.meshes().into_iter().filter_map(|(m, at)| match m {
            MeshSource::Uploaded { id } => Some(Upload::Mesh {
                id: id.clone(),
                pointer: format!("{at}/id"),
            }),
            _ => None,
        });
        let traces = self.traces().into_iter().filter_map(|(t, at)| match t {
            TraceSource::Uploaded { id } => Some(Upload::Trace {
                id: id.clone(),
                pointer: format!("{at}/id"),
            }),
            _ => None,
        });
        meshes.chain(traces).collect()
    }
}
