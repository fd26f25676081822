//! The `compression` experiment (seed 002): where a lesion seen in the diagnostic MRI (breast
//! hanging freely) lies when the breast is compressed for an MRI-guided biopsy.
//!
//! ```json
//! {"kind": "compression",
//!  "breast": {"mesh": "lesion_phantom", "materials": {...}, "fixed": ["posterior"],
//!             "plates": [...], "steps": 20},
//!  "lesion": {"model": "embedded", "mesh": {"file": "lesion.json"},
//!             "material": {"model": "neo_hookean", "c10_kpa": 4.2, "nu": 0.495}},
//!  "target_surface": {"surface": {"file": "compressed.stl"}},
//!  "observed": {"centroid_mm": [68.7, 218.0, 40.1]},
//!  "budget_minutes": 30}
//! ```
//!
//! `breast` is a `static` job without its `kind`: the breast mesh, its materials, the fixed
//! chest wall, gravity, the plates, load steps and solver settings. `lesion` is one of the four
//! lesion models of seed 002's Table 1:
//!
//! | `model` | the lesion is | fields |
//! |---|---|---|
//! | `specific_elements` | the breast tets whose centroid lies in a sphere, given the lesion's material | `center_mm`, `radius_mm`, `material` |
//! | `single_node` | one tracked point (no stiffness of its own) | `center_mm` |
//! | `conformal` | a region of the breast mesh (its material in `breast.materials`) | `region` |
//! | `embedded` | an independent tet mesh tied into the breast mesh | `mesh`, `material` |
//!
//! Loading: the breast's `plates` (compression and immobilization plates with their travel),
//! and/or `target_surface`, a registered compressed breast surface: each breast surface node
//! (all boundary nodes, or the set `nodes`, minus fixed nodes) is moved to its closest point on
//! it along the load ramp (seed 002 Fig. 8).

use crate::material_spec::MaterialSpec;
use crate::source::{MeshSource, SurfaceSource};
use crate::spec_error::SpecError;
use crate::static_spec::StaticSpec;
use serde::{Deserialize, Serialize};

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CompressionSpec {
    pub breast: StaticSpec,
    pub lesion: LesionSpec,
    #[serde(default)]
    pub target_surface: Option<TargetSurfaceSpec>,
    #[serde(default)]
    pub observed: Option<ObservedLesion>,
    /// Wall-clock budget of the solve, minutes (seed 002: a clinical planner's 30).
    #[serde(default = "default_budget")]
    pub budget_minutes: f64,
    /// Another answer for the same breast mesh, node for node (a peer solver's compressed
    /// mesh, e.g. NiftySim's): the report gives the RMS and largest nodal distance to it.
    #[serde(default)]
    pub reference: Option<ReferenceSpec>,
}

/// `{"mesh": {"file": "volmesh3_compressed.vtk"}}`: the compressed breast in the breast
/// mesh's node order (its node positions are the compressed ones).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ReferenceSpec {
    pub mesh: MeshSource,
}

fn default_budget() -> f64 {
    30.0
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum LesionSpec {
    SpecificElements {
        center_mm: [f64; 3],
        radius_mm: f64,
        material: MaterialSpec,
    },
    SingleNode {
        center_mm: [f64; 3],
    },
    Conformal {
        region: String,
    },
    Embedded {
        mesh: MeshSource,
        material: MaterialSpec,
    },
}

impl LesionSpec {
    pub fn model_name(&self) -> &'static str {
        match self {
            LesionSpec::SpecificElements { .. } => "specific_elements",
            LesionSpec::SingleNode { .. } => "single_node",
            LesionSpec::Conformal { .. } => "conformal",
            LesionSpec::Embedded { .. } => "embedded",
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TargetSurfaceSpec {
    pub surface: SurfaceSource,
    /// Node set whose surface nodes follow the target (default: every boundary node); fixed
    /// nodes and nodes inside the body are left out.
    #[serde(default)]
    pub nodes: Option<String>,
}

/// The lesion as seen in the biopsy (compressed) image, for the errors of Table 1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ObservedLesion {
    #[serde(default)]
    pub centroid_mm: Option<[f64; 3]>,
    /// The segmented compressed lesion as a tet mesh, for the surface overlap and Dice.
    #[serde(default)]
    pub mesh: Option<MeshSource>,
    /// ... or as its closed surface (STL file or inline), star-shaped about its centroid.
    #[serde(default)]
    pub surface: Option<SurfaceSource>,
}

fn finite3(pointer: &str, v: &[f64; 3]) -> Result<(), SpecError> {
    for (i, x) in v.iter().enumerate() {
        if !x.is_finite() {
            return Err(SpecError::new(
                format!("{pointer}/{i}"),
                "must be a finite number",
            ));
        }
    }
    Ok(())
}

impl CompressionSpec {
    /// Checks the fields of its own that need no mesh (the breast is checked with its model,
    /// the lesion's material when it is converted).
    pub(crate) fn check(&self) -> Result<(), SpecError> {
        if !(self.budget_minutes.is_finite() && self.budget_minutes > 0.0) {
            return Err(SpecError::new(
                "/budget_minutes",
                "the budget must be a positive number of minutes",
            ));
        }
        match &self.lesion {
            LesionSpec::SpecificElements {
                center_mm,
                radius_mm,
                ..
            } => {
                finite3("/lesion/center_mm", center_mm)?;
                if !(radius_mm.is_finite() && *radius_mm > 0.0) {
                    return Err(SpecError::new(
                        "/lesion/radius_mm",
                        "the lesion radius must be positive",
                    ));
                }
            }
            LesionSpec::SingleNode { center_mm } => finite3("/lesion/center_mm", center_mm)?,
            LesionSpec::Conformal { region } => {
                if !self.breast.materials.contains_key(region) {
                    return Err(SpecError::new(
                        "/lesion/region",
                        format!("region '{region}' has no material in /breast/materials"),
                    ));
                }
            }
            LesionSpec::Embedded { .. } => {}
        }
        if let Some(ObservedLesion {
            mesh: Some(_),
            surface: Some(_),
            ..
        }) = &self.observed
        {
            return Err(SpecError::new(
                "/observed/surface",
                "give the observed lesion as a mesh or as a surface, not both",
            ));
        }
        if let Some(c) = self.observed.as_ref().and_then(|o| o.centroid_mm.as_ref()) {
            finite3("/observed/centroid_mm", c)?;
        }
        if self.breast.plates.is_empty() && self.target_surface.is_none() {
            return Err(SpecError::new(
                "/breast/plates",
                "a compression needs plates or a target_surface",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_observed_lesion_is_a_mesh_or_a_surface_not_both() {
        let base = serde_json::json!({
            "breast": {"mesh": "lesion_phantom_host", "materials": {
                "breast": {"model": "neo_hookean", "c10_kpa": 1.1, "nu": 0.495}},
                "fixed": ["posterior"],
                "plates": [{"name": "paddle", "nodes": "all", "point_mm": [0, 0, 60],
                            "normal": [0, 0, -1], "travel_mm": [0, 0, -10]}]},
            "lesion": {"model": "single_node", "center_mm": [0, 5, 25]},
        });
        let with = |observed: serde_json::Value| {
            let mut j = base.clone();
            j["observed"] = observed;
            serde_json::from_value::<CompressionSpec>(j).unwrap()
        };
        let surface = serde_json::json!({"vertices": [[0, 0, 0]], "triangles": []});
        assert!(with(serde_json::json!({"surface": surface}))
            .check()
            .is_ok());
        let both = with(serde_json::json!({"surface": surface, "mesh": "lesion_phantom_lesion"}));
        assert_eq!(both.check().unwrap_err().pointer, "/observed/surface");
    }
}
