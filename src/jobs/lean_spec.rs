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

use super::spec::{pointer_key, MeshSource, SpecError};
use super::static_spec::{ElementChoice, MaterialSpec};
use crate::fe::mesh::Mesh;
use crate::fe::{Constraint, Model};
use crate::study::calibrate::CalibrationSettings;
use crate::study::lean::{DynamicsSettings, Subject};
use crate::study::trace_processing::{lean_angle_deg, LeanMarkers};
use crate::study::twin::LeanProfile;
use crate::study::unloaded::UnloadOptions;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The body of a lean or walking study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    pub fn validate(&self) -> Result<(), SpecError> {
        if self.materials.is_empty() {
            return Err(SpecError::new(
                "/subject/materials",
                "at least one material is needed",
            ));
        }
        for (name, m) in &self.materials {
            m.to_material(&format!("/subject/materials/{}", pointer_key(name)))?;
        }
        Ok(())
    }

    /// The subject on `mesh`, with warnings.
    pub fn to_subject(&self, mesh: Mesh) -> Result<(Subject, Vec<String>), SpecError> {
        self.validate()?;
        let mut warnings = Vec::new();
        let mut materials = Vec::new();
        for r in &mesh.regions {
            let m = self.materials.get(r).ok_or_else(|| {
                SpecError::new(
                    format!("/subject/materials/{}", pointer_key(r)),
                    format!("region '{r}' of the mesh has no material"),
                )
            })?;
            let (mat, w) = m.to_material(&format!("/subject/materials/{}", pointer_key(r)))?;
            warnings.extend(w);
            materials.push(mat);
        }
        for name in self.materials.keys() {
            if !mesh.regions.contains(name) {
                return Err(SpecError::new(
                    format!("/subject/materials/{}", pointer_key(name)),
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
        let mut model = Model::new(mesh, materials, self.element.formulation());
        if model.formulation == crate::fe::Formulation::Tet10 {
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
                torso_axes: crate::study::body_frame::torso_axes(lpsis, rpsis, t7),
            },
            warnings,
        ))
    }
}

/// Where a trace comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum TraceSource {
    /// `{"file": "lean.trc"}` (TRC or CSV), relative to the spec file (CLI only).
    File { file: String },
    /// `{"id": "…"}`: a trace uploaded with `POST /v1/traces`.
    Uploaded { id: String },
    /// `{"inline": {"times_s": [...], "markers": {"name": [[x, y, z] | null, ...]}}}`.
    Inline { inline: InlineTrace },
    /// `{"synthetic": {...}}`: a twin-experiment trace generated by the model at a known
    /// alpha, with Gaussian marker noise.
    Synthetic { synthetic: SyntheticSpec },
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InlineTrace {
    pub times_s: Vec<f64>,
    pub markers: BTreeMap<String, Vec<Option<[f64; 3]>>>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

/// Which trace marker plays which role.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

/// A trace in memory: frame times and named marker tracks (`None` = missing).
#[derive(Debug, Clone, PartialEq)]
pub struct MarkerTrace {
    pub times_s: Vec<f64>,
    pub markers: BTreeMap<String, Vec<Option<[f64; 3]>>>,
}

impl MarkerTrace {
    pub fn from_io(t: &crate::io::trace::Trace) -> Self {
        let markers = t
            .markers
            .iter()
            .zip(&t.positions_mm)
            .map(|(name, pos)| {
                let track = pos
                    .iter()
                    .map(|p| p.iter().all(|v| v.is_finite()).then_some(*p))
                    .collect();
                (name.clone(), track)
            })
            .collect();
        Self {
            times_s: t.time_s.clone(),
            markers,
        }
    }

    fn track(&self, pointer: &str, name: &str) -> Result<Vec<Option<[f64; 3]>>, SpecError> {
        let t = self.markers.get(name).ok_or_else(|| {
            SpecError::new(
                pointer,
                format!(
                    "the trace has no marker '{name}' (markers: {:?})",
                    self.markers.keys().collect::<Vec<_>>()
                ),
            )
        })?;
        if t.len() != self.times_s.len() {
            return Err(SpecError::new(
                pointer,
                format!(
                    "marker '{name}' has {} frames, the trace {}",
                    t.len(),
                    self.times_s.len()
                ),
            ));
        }
        Ok(t.clone())
    }

    /// The five markers of the lean analysis.
    pub fn lean_markers(&self, map: &MarkerMap) -> Result<LeanMarkers, SpecError> {
        Ok(LeanMarkers {
            lpsis: self.track("/markers/LPSIS", &map.lpsis)?,
            rpsis: self.track("/markers/RPSIS", &map.rpsis)?,
            t7: self.track("/markers/T7", &map.t7)?,
            nipple_left: self.track("/markers/nipple_left", &map.nipple_left)?,
            nipple_right: self.track("/markers/nipple_right", &map.nipple_right)?,
        })
    }

    /// Clavicle and (if present) right-nipple tracks for walking; gaps are not allowed in
    /// the clavicle (it drives the torso) and are reported by frame.
    pub fn walking(
        &self,
        map: &MarkerMap,
    ) -> Result<crate::study::walking::WalkingTrace, SpecError> {
        let clav = self.track("/markers/clavicle", &map.clavicle)?;
        let mut clavicle = Vec::with_capacity(clav.len());
        for (i, p) in clav.iter().enumerate() {
            clavicle.push(p.ok_or_else(|| {
                SpecError::new(
                    "/markers/clavicle",
                    format!(
                        "marker '{}' is missing at frame {i}; it drives the torso",
                        map.clavicle
                    ),
                )
            })?);
        }
        let nipple = match self.markers.get(&map.nipple_right) {
            Some(t) if t.len() == self.times_s.len() && t.iter().all(|p| p.is_some()) => {
                Some((1, t.iter().flatten().copied().collect()))
            }
            _ => None,
        };
        Ok(crate::study::walking::WalkingTrace {
            times: self.times_s.clone(),
            clavicle_mm: clavicle,
            nipple,
        })
    }
}

/// The motion of a `dynamic` job.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    #[serde(default = "five")]
    pub filter_window: usize,
}

fn one() -> f64 {
    1.0
}
fn five() -> usize {
    5
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WalkingSpec {
    pub trace: TraceSource,
    #[serde(default)]
    pub markers: MarkerMap,
}

pub fn validate_dynamics(pointer: &str, d: &DynamicsSettings) -> Result<(), SpecError> {
    if !(d.dt_s > 0.0 && d.dt_s <= 1.0) {
        return Err(SpecError::new(
            format!("{pointer}/dt_s"),
            "time step must be in (0, 1] s",
        ));
    }
    if !(d.damping_ratio >= 0.0 && d.damping_ratio < 2.0) {
        return Err(SpecError::new(
            format!("{pointer}/damping_ratio"),
            "damping ratio must be in [0, 2)",
        ));
    }
    let [f1, f2] = d.damping_band_hz;
    if !(f1 > 0.0 && f2 > f1 && f2.is_finite()) {
        return Err(SpecError::new(
            format!("{pointer}/damping_band_hz"),
            "need 0 < f1 < f2 (Hz)",
        ));
    }
    if !(d.residual_tol > 0.0 && d.residual_tol < 1e-2) {
        return Err(SpecError::new(
            format!("{pointer}/residual_tol"),
            "must be in (0, 0.01)",
        ));
    }
    if !(d.drive_knot_s >= 0.0 && d.drive_knot_s <= 1.0) {
        return Err(SpecError::new(
            format!("{pointer}/drive_knot_s"),
            "must be in [0, 1] s",
        ));
    }
    if !(d.gamma >= 0.5 && d.gamma < 1.0 && d.beta >= 0.25 * (0.5 + d.gamma).powi(2) - 1e-12) {
        return Err(SpecError::new(
            format!("{pointer}/gamma"),
            "Newmark needs gamma in [1/2, 1) and beta >= (gamma + 1/2)^2 / 4 (unconditional stability)",
        ));
    }
    Ok(())
}

fn validate_trace(pointer: &str, t: &TraceSource) -> Result<(), SpecError> {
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
            validate_profile(&format!("{pointer}/synthetic/profile"), &synthetic.profile)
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

pub fn validate_profile(pointer: &str, p: &LeanProfile) -> Result<(), SpecError> {
    let ok = |v: f64| v.is_finite();
    if !(ok(p.theta_start_deg) && ok(p.theta_end_deg) && p.theta_end_deg > p.theta_start_deg) {
        return Err(SpecError::new(
            format!("{pointer}/theta_end_deg"),
            "the lean needs theta_end_deg > theta_start_deg",
        ));
    }
    if p.theta_end_deg > 90.0 || p.theta_start_deg < -30.0 {
        return Err(SpecError::new(
            format!("{pointer}/theta_end_deg"),
            "lean angles must lie in [-30, 90] degrees",
        ));
    }
    if !(p.lean_s > 0.0 && p.standing_s >= 0.0 && p.hold_s >= 0.0)
        || p.standing_s + p.lean_s + p.hold_s > 600.0
    {
        return Err(SpecError::new(
            format!("{pointer}/lean_s"),
            "durations must be >= 0 (lean > 0) and total at most 600 s",
        ));
    }
    if !(p.frame_rate_hz >= 10.0 && p.frame_rate_hz <= 2000.0) {
        return Err(SpecError::new(
            format!("{pointer}/frame_rate_hz"),
            "frame rate must be in [10, 2000] Hz",
        ));
    }
    Ok(())
}

impl DynamicSpec {
    pub fn validate(&self) -> Result<(), SpecError> {
        self.subject.validate()?;
        if !(self.alpha > 0.0 && self.alpha.is_finite()) {
            return Err(SpecError::new("/alpha", "alpha must be > 0"));
        }
        validate_dynamics("/dynamics", &self.dynamics)?;
        if self.filter_window == 0 || self.filter_window > 101 {
            return Err(SpecError::new("/filter_window", "must be in 1..=101"));
        }
        match &self.motion {
            MotionSpec::Lean { trace, .. } | MotionSpec::Walking { trace, .. } => {
                validate_trace("/motion/trace", trace)
            }
            MotionSpec::LeanProfile(p) => validate_profile("/motion/lean_profile", p),
        }
    }
}

impl CalibrateSpec {
    pub fn validate(&self) -> Result<(), SpecError> {
        self.subject.validate()?;
        validate_trace("/trace", &self.trace)?;
        let s = &self.settings;
        let [a, b] = s.interval;
        if !(a > 0.0 && b > a && b.is_finite()) {
            return Err(SpecError::new(
                "/settings/interval",
                "need 0 < a < b for the alpha interval",
            ));
        }
        if !(s.epsilon > 0.0 && s.epsilon < b - a) {
            return Err(SpecError::new(
                "/settings/epsilon",
                "epsilon must be > 0 and smaller than the interval",
            ));
        }
        if !(s.ratio > 0.5 && s.ratio < 1.0) {
            return Err(SpecError::new("/settings/ratio", "must be in (0.5, 1)"));
        }
        if s.refinement_step.is_nan()
            || s.refinement_step <= 0.0
            || (b - a) / s.refinement_step > 1000.0
        {
            return Err(SpecError::new(
                "/settings/refinement_step",
                "must be > 0 and give at most 1000 points over the interval",
            ));
        }
        if let Some([ra, rb]) = s.refinement_interval {
            if !(ra > 0.0 && rb > ra && rb.is_finite()) {
                return Err(SpecError::new(
                    "/settings/refinement_interval",
                    "need 0 < a < b",
                ));
            }
        }
        s.angle_grid
            .validate()
            .map_err(|e| SpecError::new("/settings/angle_grid", e.to_string()))?;
        if s.filter_window == 0 || s.filter_window > 101 {
            return Err(SpecError::new(
                "/settings/filter_window",
                "must be in 1..=101",
            ));
        }
        if !(0.0..1.0).contains(&s.exclude_below_fraction) {
            return Err(SpecError::new(
                "/settings/exclude_below_fraction",
                "must be in [0, 1)",
            ));
        }
        if s.parallel == 0 || s.parallel > 64 {
            return Err(SpecError::new("/settings/parallel", "must be in 1..=64"));
        }
        if s.uncertainty.draws > 10_000 {
            return Err(SpecError::new(
                "/settings/uncertainty/draws",
                "must be at most 10000",
            ));
        }
        if s.uncertainty.drive_draws > 64 {
            return Err(SpecError::new(
                "/settings/uncertainty/drive_draws",
                "must be at most 64",
            ));
        }
        if !(s.uncertainty.confidence > 0.0 && s.uncertainty.confidence < 1.0) {
            return Err(SpecError::new(
                "/settings/uncertainty/confidence",
                "must be in (0, 1)",
            ));
        }
        validate_dynamics("/settings/dynamics", &s.dynamics)?;
        if let Some(w) = &self.walking {
            validate_trace("/walking/trace", &w.trace)?;
        }
        Ok(())
    }
}

/// A trace a job reads: the JSON pointer of its source, the source, and the marker names it
/// needs (with the pointer of each role in the marker map).
pub struct TraceUse<'a> {
    pub pointer: String,
    pub source: &'a TraceSource,
    pub needs: Vec<(String, String)>,
}

impl MarkerMap {
    fn lean_needs(&self, at: &str) -> Vec<(String, String)> {
        vec![
            (format!("{at}/LPSIS"), self.lpsis.clone()),
            (format!("{at}/RPSIS"), self.rpsis.clone()),
            (format!("{at}/T7"), self.t7.clone()),
            (format!("{at}/nipple_left"), self.nipple_left.clone()),
            (format!("{at}/nipple_right"), self.nipple_right.clone()),
        ]
    }
    fn walking_needs(&self, at: &str) -> Vec<(String, String)> {
        vec![(format!("{at}/clavicle"), self.clavicle.clone())]
    }
}

impl super::spec::JobSpec {
    /// Every trace the job reads.
    pub fn trace_sources(&self) -> Vec<TraceUse<'_>> {
        let use_ = |pointer: &str, source, needs| TraceUse {
            pointer: pointer.to_string(),
            source,
            needs,
        };
        match self {
            super::spec::JobSpec::Static(_) | super::spec::JobSpec::Compression(_) => Vec::new(),
            super::spec::JobSpec::Dynamic(d) => match &d.motion {
                MotionSpec::Lean { trace, markers } => vec![use_(
                    "/motion/lean/trace",
                    trace,
                    markers.lean_needs("/motion/lean/markers"),
                )],
                MotionSpec::Walking { trace, markers } => vec![use_(
                    "/motion/walking/trace",
                    trace,
                    markers.walking_needs("/motion/walking/markers"),
                )],
                MotionSpec::LeanProfile(_) => Vec::new(),
            },
            super::spec::JobSpec::Calibrate(c) => {
                let mut v = vec![use_("/trace", &c.trace, c.markers.lean_needs("/markers"))];
                if let Some(w) = &c.walking {
                    v.push(use_(
                        "/walking/trace",
                        &w.trace,
                        w.markers.walking_needs("/walking/markers"),
                    ));
                }
                v
            }
        }
    }
}

/// A trace from stored CSV bytes (deflated), as the service keeps uploads.
pub fn trace_from_stored(data: &[u8]) -> Result<MarkerTrace, String> {
    let csv = crate::store::inflate(data).map_err(|e| e.to_string())?;
    let t = crate::io::trace::read_trace_csv(&csv).map_err(|e| e.to_string())?;
    Ok(MarkerTrace::from_io(&t))
}
