//! The `implant` experiment (seed 003): breast augmentation planned before surgery. A pocket
//! is cut under each breast (sub-glandular: between the breast and the chest wall) and
//! inflated by volume control to its implant's volume; the report gives the pocket pressure
//! that holds it, the pressure against the volume on the way, and the breast's new shape.
//!
//! ```json
//! {"kind": "implant",
//!  "subject": {"mesh": "phantom", "materials": {...}, "fixed": ["posterior"],
//!              "gravity_m_s2": [0, 0, -9.81], "landmarks": ["nipple_left"], "steps": 10},
//!  "implants": [{"name": "left", "footprint": {"breast": "left"}, "volume_ml": 365},
//!               {"name": "right", "footprint": {"breast": "right"}, "volume_ml": 365}]}
//! ```
//!
//! `fill` (default `{"type": "solid"}`: seed 003's implants, set into the inflated pockets
//! and settled there; `{"type": "gel", "bulk_modulus_kpa": ...}`; `{"type": "none"}`: the
//! pockets only).
//!
//! `subject` is a `static` job without its `kind` (its gravity is the posture: supine
//! `[0, 0, -9.81]`, standing `[0, -9.81, 0]`). A footprint is `{"breast": "left" | "right"}`
//! under a torso phantom's breast (`fraction` of its base radius, 0.8 by default), an
//! ellipse on any mesh: `{"centre_mm", "normal", "radii_mm", "depth_mm"}`, or the faces of a
//! facet set: `{"facet_set": "pocket_left"}`.

use crate::material_spec::MaterialSpec;
use crate::source::SurfaceSource;
use crate::spec_error::SpecError;
use crate::static_spec::StaticSpec;
use serde::{Deserialize, Serialize};

/// The largest implant a job takes, mL (catalogues end near 800).
pub const MAX_IMPLANT_ML: f64 = 1500.0;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ImplantSpec {
    pub subject: StaticSpec,
    /// One pocket per implant (at most one per breast is usual).
    pub implants: Vec<ImplantPocketSpec>,
    /// The patient's surface after surgery, to measure the prediction against.
    #[serde(default)]
    pub post_op: Option<PostOpSpec>,
    /// The clinical budget, minutes: a job whose estimate exceeds it is refused (422 with the
    /// estimate), and a run that exceeds it stops with the state it reached.
    #[serde(default = "default_budget")]
    pub budget_minutes: f64,
    /// What fills the pockets: solid implants set into them (seed 003, the default), a gel,
    /// or nothing (the pockets held open at the implants' volume).
    #[serde(default)]
    pub fill: FillSpec,
}

fn default_budget() -> f64 {
    30.0
}

/// What fills the pockets once they are inflated to the implants' volume.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum FillSpec {
    /// Nothing: each pocket held open at its implant's volume by its pressure (Ω₁).
    None,
    /// A silicone gel of bulk modulus `bulk_modulus_kpa`: the volume gives way under the
    /// pressure, `V = V_t (1 − p / K)`.
    Gel { bulk_modulus_kpa: f64 },
    /// Seed 003's implants: meshed in the inflated pockets, tied to their walls and
    /// stress-free there; then the pockets' pressure is released and breast and implants
    /// settle together (Ω₁ → Ω₂). `material` default: neo-Hookean C10 0.71 kPa, nu 0.495,
    /// 1000 kg/m³; `layers` of tets between the walls, 0 (default): as many as the pocket's
    /// depth takes, up to 8.
    Solid {
        #[serde(default = "implant_material")]
        material: MaterialSpec,
        #[serde(default)]
        #[schemars(range(max = 8))]
        layers: usize,
    },
}

impl Default for FillSpec {
    fn default() -> Self {
        FillSpec::Solid {
            material: implant_material(),
            layers: 0,
        }
    }
}

/// Seed 003's implant: neo-Hookean, C1 = 0.71 kPa.
fn implant_material() -> MaterialSpec {
    MaterialSpec::NeoHookean {
        c10_kpa: 0.71,
        nu: Some(0.495),
        d1_per_kpa: None,
        density_kg_m3: 1000.0,
    }
}

/// The patient after surgery (seed 003 §2.5): the scanned surface (STL, OBJ; any frame: it
/// is aligned rigidly on the chest wall), landmarks measured on it in its frame, and the node
/// set to align on (default: the skin off the breasts).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PostOpSpec {
    pub surface: SurfaceSource,
    /// Measured landmarks by name, mm (seed 003's: left_nipple, right_nipple,
    /// upper_left_pole, upper_right_pole, lower_left_pole, lower_right_pole, medial_left,
    /// medial_right, axilar_left, axilar_right, sternum); each is compared with the subject's
    /// landmark of the same name.
    #[serde(default)]
    pub landmarks: std::collections::BTreeMap<String, [f64; 3]>,
    #[serde(default)]
    pub align_set: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ImplantPocketSpec {
    pub name: String,
    pub footprint: FootprintSpec,
    /// The implant's volume, mL (cc), above 0 and at most 1500; or `implant`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(range(min = 0.0, max = 1500.0))]
    pub volume_ml: Option<f64>,
    /// The implant by its dimensions: a catalogue id (`"round_moderate_350"`; the built-in
    /// catalogue is generic: `mammasim_jobs::implant_catalogue`) or `{"volume_ml", "width_mm",
    /// "projection_mm"}`. Its volume is the pocket's, its width the footprint's (under a
    /// phantom's breast, unless `fraction` is given) and a solid implant settles towards its
    /// dome. Instead of `volume_ml`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub implant: Option<ImplantChoice>,
    /// The region under the pocket.
    #[serde(default = "default_lower")]
    pub lower_region: String,
    /// The region the pocket lifts off it.
    #[serde(default = "default_upper")]
    pub upper_region: String,
}

fn default_lower() -> String {
    "chestwall".into()
}

fn default_upper() -> String {
    "breast".into()
}

/// An implant by catalogue id, by its dimensions, or by its closed surface (a scan or a
/// design: STL, OBJ, inline) in its own frame, base on z = 0 and axis +z.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum ImplantChoice {
    Catalogue(String),
    Dimensions {
        volume_ml: f64,
        width_mm: f64,
        projection_mm: f64,
    },
    Surface {
        surface: SurfaceSource,
    },
}

impl ImplantChoice {
    /// The implant's shape, or why there is none (the message for `/implants/{i}/implant`);
    /// a surface is read through `inputs` (`None`: not yet, `Ok(None)`).
    pub fn resolve(
        &self,
        inputs: Option<&dyn crate::inputs::Inputs>,
        pointer: &str,
    ) -> Result<Option<mammasim_study::implant_shape::ImplantShape>, SpecError> {
        if let ImplantChoice::Surface { surface } = self {
            let Some(inputs) = inputs else {
                return Ok(None);
            };
            let s = inputs.surface(surface, &format!("{pointer}/surface"))?;
            let shape = mammasim_study::implant_shape::ImplantShape::from_surface("surface", s)
                .map_err(|m| SpecError::new(format!("{pointer}/surface"), m))?;
            return Ok(Some(shape));
        }
        self.shape()
            .map(Some)
            .map_err(|m| SpecError::new(pointer, m))
    }

    /// The shape of a catalogue id or of dimensions, or why there is none.
    pub fn shape(&self) -> Result<mammasim_study::implant_shape::ImplantShape, String> {
        let shape = match self {
            ImplantChoice::Surface { .. } => {
                return Err("an implant's surface is read when the job is planned".into())
            }
            ImplantChoice::Catalogue(id) => crate::implant_catalogue::catalogue_entry(id)
                .ok_or_else(|| {
                    format!("no implant '{id}' in the catalogue (ids like round_moderate_350)")
                })?,
            ImplantChoice::Dimensions {
                volume_ml,
                width_mm,
                projection_mm,
            } => mammasim_study::implant_shape::ImplantShape {
                id: "custom".into(),
                profile: "custom".into(),
                volume_ml: *volume_ml,
                width_mm: *width_mm,
                projection_mm: *projection_mm,
                surface: None,
            },
        };
        shape.check()?;
        Ok(shape)
    }
}

impl ImplantPocketSpec {
    /// The implant's volume, mL: `volume_ml`, or that of `shape` (the `implant` resolved);
    /// NaN with neither.
    pub fn volume(&self, shape: Option<&mammasim_study::implant_shape::ImplantShape>) -> f64 {
        match (&self.volume_ml, shape) {
            (Some(v), _) => *v,
            (None, Some(s)) => s.volume_ml,
            (None, None) => f64::NAN,
        }
    }
}

/// An implant's volume, mL: above 0 and at most [`MAX_IMPLANT_ML`].
pub(crate) fn check_volume(volume: f64, pointer: &str) -> Result<(), SpecError> {
    if volume.is_finite() && volume > 0.0 && volume <= MAX_IMPLANT_ML {
        return Ok(());
    }
    Err(SpecError::new(
        pointer,
        format!("{volume} mL is not an implant's volume (above 0, at most {MAX_IMPLANT_ML})"),
    ))
}

/// Which breast of a torso phantom.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Breast {
    Left,
    Right,
}

/// Where a pocket is cut.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum FootprintSpec {
    /// Under a torso phantom's breast: `fraction` (0.2 to 1, default 0.8) of its base radius.
    Breast {
        breast: Breast,
        /// Default 0.8, or with an `implant` its width.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        #[schemars(range(min = 0.2, max = 1.0))]
        fraction: Option<f64>,
    },
    /// An ellipse on any mesh: centre, normal of its plane, semi-axes (the first horizontal)
    /// and how far from the plane a cut face may lie, mm.
    Ellipse {
        centre_mm: [f64; 3],
        normal: [f64; 3],
        radii_mm: [f64; 2],
        #[serde(default = "default_depth")]
        depth_mm: f64,
    },
    /// The faces of a facet set of the mesh (a planner's marked pocket surface), those of
    /// them between the two regions.
    FacetSet { facet_set: String },
}

/// The footprint's share of a phantom breast's base radius when no implant width says.
pub const DEFAULT_FRACTION: f64 = 0.8;

fn default_depth() -> f64 {
    20.0
}

impl ImplantSpec {
    pub(crate) fn check(&self) -> Result<(), SpecError> {
        if !(self.budget_minutes.is_finite() && self.budget_minutes > 0.0) {
            return Err(SpecError::new(
                "/budget_minutes",
                "the budget must be a positive number of minutes",
            ));
        }
        if let Some(p) = &self.post_op {
            for (name, x) in &p.landmarks {
                if !x.iter().all(|v| v.is_finite()) {
                    return Err(SpecError::new(
                        format!(
                            "/post_op/landmarks/{}",
                            crate::spec_error::pointer_key(name)
                        ),
                        "not finite",
                    ));
                }
            }
        }
        match &self.fill {
            FillSpec::None => {}
            FillSpec::Gel { bulk_modulus_kpa } => {
                if !(bulk_modulus_kpa.is_finite() && *bulk_modulus_kpa > 0.0) {
                    return Err(SpecError::new(
                        "/fill/bulk_modulus_kpa",
                        "a bulk modulus is a positive number of kPa",
                    ));
                }
            }
            FillSpec::Solid { material, layers } => {
                material.to_material("/fill/material")?;
                if *layers > mammasim_fe::mesh::pocket_fill::MAX_LAYERS {
                    return Err(SpecError::new(
                        "/fill/layers",
                        format!(
                            "at most {} layers (0: chosen by the pocket's depth)",
                            mammasim_fe::mesh::pocket_fill::MAX_LAYERS
                        ),
                    ));
                }
            }
        }
        if self.implants.is_empty() {
            return Err(SpecError::new("/implants", "name at least one implant"));
        }
        for (i, p) in self.implants.iter().enumerate() {
            let at = |f: &str| format!("/implants/{i}/{f}");
            if p.name.trim().is_empty() {
                return Err(SpecError::new(at("name"), "an implant needs a name"));
            }
            if self.implants[..i].iter().any(|q| q.name == p.name) {
                return Err(SpecError::new(
                    at("name"),
                    format!("a second implant named '{}'", p.name),
                ));
            }
            let shape = match (&p.volume_ml, &p.implant) {
                (Some(_), Some(_)) => {
                    return Err(SpecError::new(
                        at("volume_ml"),
                        "give the volume or the implant (whose volume it is), not both",
                    ))
                }
                (None, None) => {
                    return Err(SpecError::new(
                        at("volume_ml"),
                        "give the implant's volume_ml or the implant (a catalogue id or its \
                         volume_ml, width_mm, projection_mm)",
                    ))
                }
                // a surface (`None` here) is read, and its volume checked, when the job is
                // planned
                (None, Some(i)) => i.resolve(None, &at("implant"))?,
                (Some(_), None) => None,
            };
            // a surface's volume is checked when it is read
            let surface = matches!(p.implant, Some(ImplantChoice::Surface { .. }));
            if !surface {
                let field = if p.volume_ml.is_some() {
                    "volume_ml"
                } else {
                    "implant"
                };
                check_volume(p.volume(shape.as_ref()), &at(field))?;
            }
            for (field, region) in [
                ("lower_region", &p.lower_region),
                ("upper_region", &p.upper_region),
            ] {
                if !self.subject.materials.contains_key(region) {
                    return Err(SpecError::new(
                        at(field),
                        format!("region '{region}' has no material in /subject/materials"),
                    ));
                }
            }
            match &p.footprint {
                FootprintSpec::Breast {
                    fraction: Some(fraction),
                    ..
                } => {
                    if !(fraction.is_finite() && (0.2..=1.0).contains(fraction)) {
                        return Err(SpecError::new(
                            at("footprint/fraction"),
                            format!("{fraction} is not in 0.2..=1"),
                        ));
                    }
                }
                FootprintSpec::Breast { fraction: None, .. } => {}
                FootprintSpec::FacetSet { facet_set } => {
                    if facet_set.trim().is_empty() {
                        return Err(SpecError::new(
                            at("footprint/facet_set"),
                            "name a facet set of the subject's mesh",
                        ));
                    }
                }
                FootprintSpec::Ellipse {
                    centre_mm,
                    normal,
                    radii_mm,
                    depth_mm,
                } => {
                    if !centre_mm.iter().all(|x| x.is_finite()) {
                        return Err(SpecError::new(at("footprint/centre_mm"), "not finite"));
                    }
                    let n2: f64 = normal.iter().map(|x| x * x).sum();
                    if !(n2.is_finite() && n2 > 1e-12) {
                        return Err(SpecError::new(
                            at("footprint/normal"),
                            "a normal is a nonzero direction",
                        ));
                    }
                    if !radii_mm.iter().all(|r| r.is_finite() && *r > 0.0) {
                        return Err(SpecError::new(
                            at("footprint/radii_mm"),
                            "the semi-axes must be positive",
                        ));
                    }
                    if !(depth_mm.is_finite() && *depth_mm > 0.0) {
                        return Err(SpecError::new(
                            at("footprint/depth_mm"),
                            "the depth must be positive",
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}
