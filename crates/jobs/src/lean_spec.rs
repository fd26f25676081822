//! The `dynamic` and `calibrate` experiment definitions (seed 000): a subject (mesh,
//! materials, attachment, nipples, lean axis), a motion-capture trace with its marker
//! mapping, and the settings of the dynamic model and of the calibration.
//!
//! ```json
//! {"kind": "calibrate",
//!  "subject": {"mesh": "phantom", "materials": {
//!     "breast": {"model": "mooney_rivlin", "c10_kpa": 0.3, "c01_kpa": 0.31, "c11_kpa": 2.25,
//!                "c20_kpa": 4.72, "c02_kpa": 3.8, "nu": 0.495},
//!     "chestwall": {"model": "mooney_rivlin", "c10_kpa": 5, "c01_kpa": 5, "nu": 0.495}}},
//!  "trace": {"id": "…"},
//!  "markers": {"LPSIS": "LPSIS", "RPSIS": "RPSIS", "T7": "MidBack",
//!              "nipple_left": "LNipple", "nipple_right": "RNipple"},
//!  "settings": {"interval": [1, 30], "epsilon": 2, "refinement_step": 0.25}}
//! ```

use crate::material_spec::{convert_materials, MaterialSpec};
use crate::source::{MeshSource, TraceSource};
use crate::spec_error::SpecError;
use crate::static_spec::{ElementChoice, SkinSpec};
use mammasim_fe::mesh::Mesh;
use mammasim_fe::{Constraint, Model};
use mammasim_study::calibrate::CalibrationSettings;
use mammasim_study::lean::{DynamicsSettings, Subject};
use mammasim_study::trace_processing::lean_angle_deg;
use mammasim_study::twin::LeanProfile;
use mammasim_study::unloaded::UnloadOptions;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The body of a lean or walking study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SubjectSpec {
    pub mesh: MeshSource,
    #[serde(default)]
    pub element: ElementChoice,
    /// Materials keyed by region name, at alpha = 1 (the initial set).
    pub materials: BTreeMap<String, MaterialSpec>,
    /// Regions whose coefficients are divided by alpha (default: `breast`).
    #[serde(default = "default_scaled")]
    pub scaled_regions: Vec<String>,
    /// Node set attached to the rigid torso (default: `posterior`).
    #[serde(default = "default_attached")]
    pub attached: String,
    /// One-node sets of the left and right nipple.
    #[serde(default = "default_nipples")]
    pub nipples: [String; 2],
    /// Landmarks of the lean axis (L1 = midpoint of the PSIS) and the back line.
    #[serde(default = "default_back")]
    pub back_landmarks: BackLandmarks,
    /// A skin membrane over a surface of the mesh, as in a `static` job (not scaled by
    /// alpha; its rest shape follows the unloaded reference).
    #[serde(default)]
    pub skin: Option<SkinSpec>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BackLandmarks {
    pub lpsis: String,
    pub rpsis: String,
    pub t7: String,
}

fn default_scaled() -> Vec<String> {
    vec!["breast".into()]
}
fn default_attached() -> String {
    "posterior".into()
}
fn default_nipples() -> [String; 2] {
    ["nipple_left".into(), "nipple_right".into()]
}
fn default_back() -> BackLandmarks {
    BackLandmarks {
        lpsis: "LPSIS".into(),
        rpsis: "RPSIS".into(),
        t7: "T7".into(),
    }
}

impl SubjectSpec {
    /// The subject on `mesh`, with warnings: every region has a material (converted once),
    /// the attachment, nipples and back landmarks exist.
    pub fn to_subject(&self, mesh: Mesh) -> Result<(Subject, Vec<String>), SpecError> {
        let (by_name, mut warnings) = convert_materials("/subject/materials", &self.materials)?;
        let mut materials = Vec::new();
        for r in &mesh.regions {
            let m = by_name.get(r).ok_or_else(|| {
                SpecError::new(
                    format!("/subject/materials/{}", crate::spec_error::pointer_key(r)),
                    format!("region '{r}' of the mesh has no material"),
                )
            })?;
            materials.push(*m);
        }
        for name in self.materials.keys() {
            if !mesh.regions.contains(name) {
                return Err(SpecError::new(
                    format!(
                        "/subject/materials/{}",
                        crate::spec_error::pointer_key(name)
                    ),
                    format!(
                        "the mesh has no region '{name}' (regions: {:?})",
                        mesh.regions
                    ),
                ));
            }
        }
        let mut scaled = Vec::new();
        for (i, r) in self.scaled_regions.iter().enumerate() {
            let idx = mesh.region_index(r).ok_or_else(|| {
                SpecError::new(
                    format!("/subject/scaled_regions/{i}"),
                    format!("the mesh has no region '{r}'"),
                )
            })?;
            scaled.push(idx);
        }
        let base = mesh
            .node_sets
            .get(&self.attached)
            .filter(|s| !s.is_empty())
            .cloned()
            .ok_or_else(|| {
                SpecError::new(
                    "/subject/attached",
                    format!("the mesh has no node set '{}'", self.attached),
                )
            })?;
        let mut nipples = [0usize; 2];
        for (i, name) in self.nipples.iter().enumerate() {
            let set = mesh
                .node_sets
                .get(name)
                .filter(|s| !s.is_empty())
                .ok_or_else(|| {
                    SpecError::new(
                        format!("/subject/nipples/{i}"),
                        format!("the mesh has no node set '{name}'"),
                    )
                })?;
            if set.len() > 1 {
                warnings.push(format!(
                    "nipple set '{name}' has {} nodes; its first node is tracked",
                    set.len()
                ));
            }
            nipples[i] = set[0];
        }
        let b = &self.back_landmarks;
        let mark = |field: &str, name: &str| {
            mesh.landmark(name).ok_or_else(|| {
                SpecError::new(
                    format!("/subject/back_landmarks/{field}"),
                    format!("the mesh has no landmark or one-node set '{name}'"),
                )
            })
        };
        let (lpsis, rpsis, t7) = (
            mark("lpsis", &b.lpsis)?,
            mark("rpsis", &b.rpsis)?,
            mark("t7", &b.t7)?,
        );
        let l1: [f64; 3] = std::array::from_fn(|k| 0.5 * (lpsis[k] + rpsis[k]));
        let skin = match &self.skin {
            Some(sk) => Some(sk.membrane(&mesh, "/subject")?),
            None => None,
        };
        let mut model = Model::new(mesh, materials, self.element.formulation());
        model.membranes.extend(skin);
        if model.formulation == mammasim_fe::Formulation::Tet10 {
            return Err(SpecError::new(
                "/subject/element",
                "dynamic studies run on the tet4 or MINI element (tet10 has no mass matrix yet)",
            ));
        }
        model
            .constraints
            .push(Constraint::fixed(&self.attached, base.clone()));
        Ok((
            Subject {
                model,
                scaled_regions: scaled,
                base_nodes: base,
                nipples,
                lean_center_mm: l1,
                scan_angle_deg: lean_angle_deg(lpsis, rpsis, t7),
                torso_axes: mammasim_study::body_frame::torso_axes(lpsis, rpsis, t7),
            },
            warnings,
        ))
    }
}

/// Which trace marker plays which role.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, rename_all = "snake_case")]
pub struct MarkerMap {
    #[serde(rename = "LPSIS", default = "m_lpsis")]
    pub lpsis: String,
    #[serde(rename = "RPSIS", default = "m_rpsis")]
    pub rpsis: String,
    #[serde(rename = "T7", default = "m_t7")]
    pub t7: String,
    #[serde(default = "m_nl")]
    pub nipple_left: String,
    #[serde(default = "m_nr")]
    pub nipple_right: String,
    #[serde(default = "m_clav")]
    pub clavicle: String,
}

fn m_lpsis() -> String {
    "LPSIS".into()
}
fn m_rpsis() -> String {
    "RPSIS".into()
}
fn m_t7() -> String {
    "T7".into()
}
fn m_nl() -> String {
    "nipple_left".into()
}
fn m_nr() -> String {
    "nipple_right".into()
}
fn m_clav() -> String {
    "clavicle".into()
}

impl Default for MarkerMap {
    fn default() -> Self {
        Self {
            lpsis: m_lpsis(),
            rpsis: m_rpsis(),
            t7: m_t7(),
            nipple_left: m_nl(),
            nipple_right: m_nr(),
            clavicle: m_clav(),
        }
    }
}

/// The motion of a `dynamic` job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum MotionSpec {
    /// Forward lean driven by the back-line angle of the trace (seed 000 §3.2).
    Lean {
        trace: TraceSource,
        #[serde(default)]
        markers: MarkerMap,
    },
    /// A prescribed lean profile (no trace).
    LeanProfile(LeanProfile),
    /// Walking driven by the clavicle displacement of the trace (seed 000 §4.3).
    Walking {
        trace: TraceSource,
        #[serde(default)]
        markers: MarkerMap,
    },
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DynamicSpec {
    pub subject: SubjectSpec,
    /// Compensation factor (coefficients of the scaled regions = initial / alpha).
    #[serde(default = "one")]
    pub alpha: f64,
    pub motion: MotionSpec,
    #[serde(default)]
    pub dynamics: DynamicsSettings,
    #[serde(default)]
    pub unload: UnloadOptions,
    #[serde(default = "default_filter_window")]
    pub filter_window: usize,
}

fn one() -> f64 {
    1.0
}

/// Default frames of the centred moving average on recorded tracks.
pub(crate) fn default_filter_window() -> usize {
    5
}

/// Checks a `filter_window` (1..=101 frames; 1: no filtering) at `pointer`.
pub(crate) fn check_filter_window(pointer: &str, window: usize) -> Result<(), SpecError> {
    if window == 0 || window > 101 {
        return Err(SpecError::new(pointer, "must be in 1..=101"));
    }
    Ok(())
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct CalibrateSpec {
    pub subject: SubjectSpec,
    pub trace: TraceSource,
    #[serde(default)]
    pub markers: MarkerMap,
    #[serde(default)]
    pub settings: CalibrationSettings,
    /// Optionally, a walking trace predicted with the calibrated material (Table 4).
    #[serde(default)]
    pub walking: Option<WalkingSpec>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WalkingSpec {
    pub trace: TraceSource,
    #[serde(default)]
    pub markers: MarkerMap,
}

fn check_trace(pointer: &str, t: &TraceSource) -> Result<(), SpecError> {
    match t {
        TraceSource::Synthetic { synthetic } => {
            if !(synthetic.alpha > 0.0 && synthetic.alpha.is_finite()) {
                return Err(SpecError::new(
                    format!("{pointer}/synthetic/alpha"),
                    "alpha must be > 0",
                ));
            }
            if !(synthetic.noise_mm >= 0.0 && synthetic.noise_mm < 50.0) {
                return Err(SpecError::new(
                    format!("{pointer}/synthetic/noise_mm"),
                    "noise must be in [0, 50) mm",
                ));
            }
            synthetic
                .profile
                .validate()
                .map_err(|e| SpecError::field(&format!("{pointer}/synthetic/profile"), e))
        }
        TraceSource::Inline { inline } => {
            if inline.times_s.len() < 3 {
                return Err(SpecError::new(
                    format!("{pointer}/inline/times_s"),
                    "a trace needs at least 3 frames",
                ));
            }
            Ok(())
        }
        _ => Ok(()),
    }
}

impl MotionSpec {
    /// The trace this motion reads, its pointer and the pointer of its marker map.
    pub fn trace(&self) -> Option<(&TraceSource, &MarkerMap, &'static str, &'static str)> {
        match self {
            MotionSpec::Lean { trace, markers } => {
                Some((trace, markers, "/motion/lean/trace", "/motion/lean/markers"))
            }
            MotionSpec::Walking { trace, markers } => Some((
                trace,
                markers,
                "/motion/walking/trace",
                "/motion/walking/markers",
            )),
            MotionSpec::LeanProfile(_) => None,
        }
    }
}

impl DynamicSpec {
    /// Checks the fields that need no mesh and no trace.
    pub(crate) fn check(&self) -> Result<(), SpecError> {
        if !(self.alpha > 0.0 && self.alpha.is_finite()) {
            return Err(SpecError::new("/alpha", "alpha must be > 0"));
        }
        self.dynamics
            .validate()
            .map_err(|e| SpecError::field("/dynamics", e))?;
        self.unload
            .validate()
            .map_err(|e| SpecError::field("/unload", e))?;
        check_filter_window("/filter_window", self.filter_window)?;
        match (&self.motion, self.motion.trace()) {
            (_, Some((trace, _, pointer, _))) => check_trace(pointer, trace),
            (MotionSpec::LeanProfile(p), None) => p
                .validate()
                .map_err(|e| SpecError::field("/motion/lean_profile", e)),
            _ => Ok(()),
        }
    }
}

impl CalibrateSpec {
    /// Checks the fields that need no mesh and no trace.
    pub(crate) fn check(&self) -> Result<(), SpecError> {
        check_trace("/trace", &self.trace)?;
        self.settings
            .validate()
            .map_err(|e| SpecError::field("/settings", e))?;
        if let Some(w) = &self.walking {
            check_trace("/walking/trace", &w.trace)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn subject(skin: serde_json::Value) -> Result<(Subject, Vec<String>), SpecError> {
        let spec: SubjectSpec = serde_json::from_value(serde_json::json!({
            "mesh": "phantom_coarse",
            "materials": {
                "breast": {"model": "neo_hookean", "c10_kpa": 0.3, "nu": 0.495},
                "chestwall": {"model": "neo_hookean", "c10_kpa": 5.0, "nu": 0.495}},
            "skin": skin,
        }))
        .unwrap();
        let mesh = crate::builtin::builtin_mesh("phantom_coarse").unwrap();
        spec.to_subject(mesh)
    }

    #[test]
    fn a_lean_subject_may_wear_a_skin_and_its_bad_fields_are_named() {
        let (s, _) = subject(serde_json::json!(
            {"thickness_mm": 1.0, "young_kpa": 650, "poisson": 0.3}))
        .unwrap();
        let skin = &s.model.membranes[0];
        assert_eq!(skin.triangles.len(), s.model.mesh.facet_sets["skin"].len());
        assert_eq!(skin.fabric.young_kpa, 650.0);
        for (bad, pointer) in [
            (
                serde_json::json!({"thickness_mm": 1.0, "young_kpa": -1, "poisson": 0.3}),
                "/subject/skin/young_kpa",
            ),
            (
                serde_json::json!({"surface": "dermis", "thickness_mm": 1.0, "young_kpa": 650,
                                   "poisson": 0.3}),
                "/subject/skin/surface",
            ),
        ] {
            assert_eq!(subject(bad).unwrap_err().pointer, pointer);
        }
    }
}
