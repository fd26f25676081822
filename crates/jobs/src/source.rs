//! Where the data a job names comes from: meshes, surfaces and marker traces, by name, by
//! file (the command line), by upload id (the service) or inline. [`crate::inputs`] resolves
//! them.

use crate::spec_error::SpecError;
use mammasim_fe::mesh::generate::TorsoPhantom;
use mammasim_fe::mesh::Mesh;
use mammasim_study::twin::LeanProfile;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Where a mesh comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum MeshSource {
    /// A built-in subject by name (`"phantom"`, see [`crate::builtin`]).
    Named(String),
    /// `{"file": "path/mesh.json"}`, relative to the spec file's folder (command line only).
    File { file: String },
    /// `{"inline": {...native JSON mesh...}}`.
    Inline {
        #[schemars(with = "mammasim_io::json_mesh::NativeMesh")]
        inline: serde_json::Value,
    },
    /// `{"id": "..."}`: a mesh uploaded to the service (`POST /v1/meshes`).
    Uploaded { id: String },
    /// `{"phantom": {"band_cm": 75, "cup": "D", "ptosis": 0.2, "edge_mm": 20}}`: the torso
    /// phantom generated to these measurements (each field defaults to the built-in
    /// `"phantom"`'s).
    Phantom { phantom: PhantomSpec },
}

/// The finest phantom a job spec generates, mm (the generator itself goes to 2.5 mm).
pub const MIN_JOB_PHANTOM_EDGE_MM: f64 = 5.0;

/// The torso phantom's measurements (see `mammasim_fe::mesh::generate::TorsoPhantom`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct PhantomSpec {
    /// Underbust band circumference, cm (65..=100).
    pub band_cm: f64,
    /// Cup letter, "A".."E".
    pub cup: char,
    /// Ptosis 0..=1.
    pub ptosis: f64,
    /// Element edge length, mm (5..=40 in a job: about 0.5 to 0.7 million tets at 5 mm,
    /// generated in about 3 s; a finer one is `mammasim phantom --edge-mm`, uploaded).
    #[schemars(range(min = 5.0, max = 40.0))]
    pub edge_mm: f64,
    /// Cells along each side of the breast patch for a deliberately coarse mesh (4..=10;
    /// omit for the regular mesh, at least 10).
    #[schemars(range(min = 4, max = 10))]
    pub rim_cells: Option<usize>,
}

impl Default for PhantomSpec {
    fn default() -> Self {
        let p = TorsoPhantom::default();
        Self {
            band_cm: p.band_cm,
            cup: p.cup,
            ptosis: p.ptosis,
            edge_mm: p.edge_mm,
            rim_cells: None,
        }
    }
}

impl PhantomSpec {
    pub fn phantom(&self) -> TorsoPhantom {
        TorsoPhantom {
            band_cm: self.band_cm,
            cup: self.cup,
            ptosis: self.ptosis,
            edge_mm: self.edge_mm,
        }
    }

    /// The mesh, or the out-of-range field under `pointer` (the source's own pointer).
    pub fn mesh(&self, pointer: &str) -> Result<Mesh, SpecError> {
        // a few bytes of spec must not make seconds of meshing and gigabytes at submission
        if self.edge_mm < MIN_JOB_PHANTOM_EDGE_MM {
            return Err(SpecError::new(
                format!("{pointer}/phantom/edge_mm"),
                format!(
                    "{} is finer than a job generates ({MIN_JOB_PHANTOM_EDGE_MM} mm, about half \
                     a million tets): make it with `mammasim phantom --edge-mm` and upload it",
                    self.edge_mm
                ),
            ));
        }
        let p = self.phantom();
        let mesh = match self.rim_cells {
            Some(n) => p.coarse_mesh(n),
            None => p.mesh(),
        };
        mesh.map_err(|e| SpecError::new(format!("{pointer}/phantom/{}", e.field), e.reason))
    }
}

impl MeshSource {
    /// The torso phantom this source names, if it names one: a `{"phantom": ...}` source or
    /// the built-in `"phantom"` and `"phantom_coarse"`.
    pub fn torso_phantom(&self) -> Option<PhantomSpec> {
        match self {
            MeshSource::Phantom { phantom } => Some(*phantom),
            MeshSource::Named(name) if name == "phantom" => Some(PhantomSpec::default()),
            MeshSource::Named(name) if name == "phantom_coarse" => Some(PhantomSpec {
                edge_mm: crate::builtin::COARSE_PHANTOM_EDGE_MM,
                rim_cells: Some(crate::builtin::COARSE_PHANTOM_RIM_CELLS),
                ..Default::default()
            }),
            _ => None,
        }
    }
}

/// A surface given by file (STL, OBJ; command line only) or inline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum SurfaceSource {
    File {
        file: String,
    },
    Inline {
        vertices: Vec<[f64; 3]>,
        triangles: Vec<[usize; 3]>,
    },
}

/// A surface whose triangles are grouped (a designer's bra, a group per component): an OBJ
/// file with `g` groups (command line only), or inline with a group name per triangle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum GroupedSurfaceSource {
    File {
        file: String,
    },
    Inline {
        vertices: Vec<[f64; 3]>,
        triangles: Vec<[usize; 3]>,
        /// Group of each triangle, by name.
        groups: Vec<String>,
    },
}

/// Where a motion-capture trace comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum TraceSource {
    /// `{"file": "lean.trc"}` (TRC or CSV), relative to the spec file (command line only).
    File { file: String },
    /// `{"id": "…"}`: a trace uploaded with `POST /v1/traces`.
    Uploaded { id: String },
    /// `{"inline": {"times_s": [...], "markers": {"name": [[x, y, z] | null, ...]}}}`.
    Inline { inline: InlineTrace },
    /// `{"synthetic": {...}}`: a twin-experiment trace generated by the model at a known
    /// alpha, with Gaussian marker noise (made when the job runs).
    Synthetic { synthetic: SyntheticSpec },
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct InlineTrace {
    pub times_s: Vec<f64>,
    pub markers: BTreeMap<String, Vec<Option<[f64; 3]>>>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SyntheticSpec {
    pub alpha: f64,
    #[serde(default)]
    pub profile: LeanProfile,
    #[serde(default = "default_noise")]
    pub noise_mm: f64,
    #[serde(default)]
    pub seed: u64,
}

fn default_noise() -> f64 {
    0.5
}

#[cfg(test)]
mod tests {
    use super::PhantomSpec;

    /// A job's phantom stops at 5 mm, refused before any meshing (the fuzzer's hang was a
    /// 4 mm phantom: a million tets at submission).
    #[test]
    fn a_job_phantom_finer_than_5_mm_is_refused_at_its_field() {
        let fine = PhantomSpec {
            edge_mm: 4.0,
            ..Default::default()
        };
        let e = fine.mesh("/breast/mesh").unwrap_err();
        assert_eq!(e.pointer, "/breast/mesh/phantom/edge_mm");
        assert!(e.message.contains("mammasim phantom"), "{}", e.message);
    }

    /// `rim_cells` makes a coarse patch; a huge one once asked for a mesh whose size
    /// overflowed (a 500 from the generated-request fuzzer), and one above 10 would refine.
    #[test]
    fn rim_cells_outside_4_to_10_are_refused_at_their_field() {
        for n in [0, 3, 11, 2_432_902_008_176_640_001] {
            let spec = PhantomSpec {
                edge_mm: 15.5,
                rim_cells: Some(n),
                ..Default::default()
            };
            let e = spec.mesh("/subject/mesh").unwrap_err();
            assert_eq!(e.pointer, "/subject/mesh/phantom/rim_cells", "{n}");
        }
        let ok = PhantomSpec {
            edge_mm: 20.0,
            rim_cells: Some(6),
            ..Default::default()
        };
        assert!(ok.mesh("/subject/mesh").is_ok());
    }
}
