//! The `bra_fit` experiment (seed 001): a subject standing under gravity in a bra whose band
//! and straps are pre-tensioned; where and how hard the bra presses, and how it holds the
//! breasts, against the same subject without a bra.
//!
//! ```json
//! {"kind": "bra_fit",
//!  "subject": {"mesh": {"phantom": {"band_cm": 80, "cup": "C", "edge_mm": 20}},
//!              "materials": {"breast": {...}, "chestwall": {...}}},
//!  "bra": {"style": {"coverage": 0.6, "strap_width_mm": 18, "edge_mm": 12},
//!          "pre_tension": 0.2},
//!  "steps": 5,
//!  "motion": {"walking": {"trace": {"file": "walk.trc"}}, "dynamics": {"dt_s": 0.01}}}
//! ```
//!
//! With `motion`, both fits then walk under the trace's clavicle track (seed 000 §4.3's
//! drive; a running trace drives it the same way): the nipple's bounce per axis without and
//! with the bra, and against the measured nipple (seed 001's Eq. 1) when the trace has it.
//!
//! `subject.mesh` is a torso phantom (`"phantom"`, `"phantom_coarse"` or `{"phantom": ...}`):
//! the parametric bra is generated on its analytic shape. The subject stands (gravity along
//! -y) with the set `posterior` (the rib cage) fixed; its bust points are the sets
//! `nipple_left` and `nipple_right`, its skin the facet set `skin`. `bra.fabrics` defaults to
//! seed 001's Table 1; `contact` to a frictionless penalty of 10 kPa/mm.

use crate::lean_spec::{check_filter_window, default_filter_window, WalkingSpec};
use crate::material_spec::MaterialSpec;
use crate::source::{GroupedSurfaceSource, MeshSource, TraceSource};
use crate::spec_error::SpecError;
use crate::static_spec::{ElementChoice, SkinSpec, SolverSpec};
use mammasim_fe::element::membrane::Fabric;
use mammasim_fe::mesh::generate::{BraStyle, ComponentKind};
use mammasim_study::bra_fit::{BraFabrics, BraFitSettings, BRA_FIT_STABILIZATION};
use mammasim_study::lean::DynamicsSettings;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BraFitSpec {
    pub subject: BraSubjectSpec,
    #[serde(default)]
    pub bra: BraSpec,
    #[serde(default)]
    pub contact: BraContactSpec,
    /// Initial load steps of the ramp that brings in gravity and the pre-tension together.
    #[serde(default = "default_steps")]
    pub steps: usize,
    #[serde(default)]
    pub solver: SolverSpec,
    /// The bra in motion: the subject walking (or running) under a recorded clavicle track,
    /// without and with the bra, from the two standing fits.
    #[serde(default)]
    pub motion: Option<BraMotionSpec>,
}

/// The `motion` section of a bra fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BraMotionSpec {
    /// The drive: a trace with the clavicle marker (and the right nipple's, for the
    /// comparison with the measured motion).
    pub walking: WalkingSpec,
    #[serde(default)]
    pub dynamics: DynamicsSettings,
    /// Frames of the centred moving average on the recorded tracks (1: none).
    #[serde(default = "default_filter_window")]
    pub filter_window: usize,
}

impl BraMotionSpec {
    /// Checks what needs no trace; pointers below `/motion`.
    pub(crate) fn check(&self) -> Result<(), SpecError> {
        self.dynamics
            .validate()
            .map_err(|e| SpecError::field("/motion/dynamics", e))?;
        check_filter_window("/motion/filter_window", self.filter_window)?;
        if let TraceSource::Synthetic { .. } = self.walking.trace {
            return Err(SpecError::new(
                "/motion/walking/trace/synthetic",
                "a synthetic trace is a lean; walking needs a recorded clavicle track",
            ));
        }
        Ok(())
    }
}

/// Default initial load steps of a bra fit (the solver cuts them where contact needs it).
pub const DEFAULT_BRA_FIT_STEPS: usize = 5;

fn default_steps() -> usize {
    DEFAULT_BRA_FIT_STEPS
}

/// The standing subject.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BraSubjectSpec {
    pub mesh: MeshSource,
    #[serde(default)]
    pub element: ElementChoice,
    /// Materials keyed by region name.
    pub materials: BTreeMap<String, MaterialSpec>,
    /// A skin membrane over a surface of the mesh (default surface `skin`, the one the bra
    /// touches), as in a `static` job.
    #[serde(default)]
    pub skin: Option<SkinSpec>,
}

/// The bra: the parametric design's style (or a designer's surface), its fabrics and the
/// pre-tension.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct BraSpec {
    pub style: BraStyleSpec,
    pub fabrics: BraFabricsSpec,
    /// Initial strain of band and straps, along their length (seed 001: 0.2), 0..=0.5.
    pub pre_tension: f64,
    /// Discrete-shell bending in the fabric (off: membranes only).
    pub bending: bool,
    /// A designer's bra instead of the parametric one: a surface with a group per component
    /// (`{"file": "bra.obj"}` on the command line, or inline `vertices`, `triangles` and a
    /// group name per triangle), drawn on the subject as it is meshed, normals into the body.
    pub surface: Option<GroupedSurfaceSource>,
    /// The kind of each group of `surface`: `band`, `cup` or `strap` (its fabric and
    /// pre-tension follow).
    pub components: BTreeMap<String, ComponentKindSpec>,
    /// Held points of each component (hook ends, shoulder points), mm: each the component's
    /// node nearest to it.
    pub anchors: BTreeMap<String, Vec<[f64; 3]>>,
}

/// What a component of an uploaded bra is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ComponentKindSpec {
    Band,
    Cup,
    Strap,
}

impl From<ComponentKindSpec> for ComponentKind {
    fn from(k: ComponentKindSpec) -> Self {
        match k {
            ComponentKindSpec::Band => ComponentKind::Band,
            ComponentKindSpec::Cup => ComponentKind::Cup,
            ComponentKindSpec::Strap => ComponentKind::Strap,
        }
    }
}

impl Default for BraSpec {
    fn default() -> Self {
        let s = BraFitSettings::default();
        Self {
            style: BraStyleSpec::default(),
            fabrics: BraFabricsSpec::default(),
            pre_tension: s.pre_tension,
            bending: s.bending,
            surface: None,
            components: BTreeMap::new(),
            anchors: BTreeMap::new(),
        }
    }
}

/// The parametric bra's style ([`BraStyle`]; each field defaults to its default).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct BraStyleSpec {
    /// Fraction of the cup disk's height the cup covers from its bottom (0.3..=0.9).
    pub coverage: f64,
    /// How far the cup extends past the breast's base rim, fraction of its radius (0..=0.3).
    pub cup_margin: f64,
    /// Band height, mm (15..=80).
    pub band_height_mm: f64,
    /// Strap width, mm (8..=40).
    pub strap_width_mm: f64,
    /// Outward lean of the straps from vertical, degrees (-30..=30).
    pub strap_angle_deg: f64,
    /// Distance the bra starts outside the skin, mm (0..=10).
    pub offset_mm: f64,
    /// Fabric lattice edge length, mm (3..=30).
    pub edge_mm: f64,
    /// Under-wires along the cups' lower seams and the gore between them (seed 001: steel,
    /// 3 mm, 200 GPa).
    pub wire: bool,
}

impl Default for BraStyleSpec {
    fn default() -> Self {
        let s = BraStyle::default();
        Self {
            coverage: s.coverage,
            cup_margin: s.cup_margin,
            band_height_mm: s.band_height_mm,
            strap_width_mm: s.strap_width_mm,
            strap_angle_deg: s.strap_angle_deg,
            offset_mm: s.offset_mm,
            edge_mm: s.edge_mm,
            wire: s.wire,
        }
    }
}

impl From<BraStyleSpec> for BraStyle {
    fn from(s: BraStyleSpec) -> Self {
        BraStyle {
            coverage: s.coverage,
            cup_margin: s.cup_margin,
            band_height_mm: s.band_height_mm,
            strap_width_mm: s.strap_width_mm,
            strap_angle_deg: s.strap_angle_deg,
            offset_mm: s.offset_mm,
            edge_mm: s.edge_mm,
            wire: s.wire,
        }
    }
}

/// One fabric: thickness, Young's modulus and Poisson's ratio (a St. Venant–Kirchhoff
/// membrane).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FabricSpec {
    pub thickness_mm: f64,
    pub young_kpa: f64,
    pub poisson: f64,
}

impl From<Fabric> for FabricSpec {
    fn from(f: Fabric) -> Self {
        Self {
            thickness_mm: f.thickness_mm,
            young_kpa: f.young_kpa,
            poisson: f.poisson,
        }
    }
}

impl FabricSpec {
    /// The fabric, each constant checked under `at`.
    fn fabric(&self, at: &str) -> Result<Fabric, SpecError> {
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(SpecError::new(
                    format!("{at}/{field}"),
                    format!("{v} must be a positive number"),
                ))
            }
        };
        let thickness_mm = positive("thickness_mm", self.thickness_mm)?;
        let young_kpa = positive("young_kpa", self.young_kpa)?;
        if !(self.poisson.is_finite() && (0.0..0.5).contains(&self.poisson)) {
            return Err(SpecError::new(
                format!("{at}/poisson"),
                format!("{} is not in 0..0.5", self.poisson),
            ));
        }
        Ok(Fabric {
            young_kpa,
            poisson: self.poisson,
            thickness_mm,
            polynomial_kpa: None,
        })
    }
}

/// The fabric of each kind of component (default: seed 001's Table 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct BraFabricsSpec {
    pub cup: FabricSpec,
    pub band: FabricSpec,
    pub strap: FabricSpec,
}

impl Default for BraFabricsSpec {
    fn default() -> Self {
        let f = BraFabrics::default();
        Self {
            cup: f.cup.into(),
            band: f.band.into(),
            strap: f.strap.into(),
        }
    }
}

/// Skin–bra contact: penalty at points over the skin's facets, frictionless unless a Coulomb
/// coefficient is given.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(default, deny_unknown_fields)]
pub struct BraContactSpec {
    /// Contact pressure per mm of penetration, kPa/mm.
    pub penalty_kpa_per_mm: f64,
    /// How far skin and bra may slide along each other, mm.
    pub search_radius_mm: f64,
    /// Also keep the bra's nodes out of the skin (two-pass contact).
    pub two_pass: bool,
    /// Coulomb friction coefficient between skin and fabric (0: frictionless).
    pub friction: f64,
    /// Augmented Lagrangian at full load: re-solved until no skin point sinks deeper into the
    /// bra than this, mm (0: penalty only).
    pub augmentation_tol_mm: f64,
}

impl Default for BraContactSpec {
    fn default() -> Self {
        let s = BraFitSettings::default();
        Self {
            penalty_kpa_per_mm: s.penalty_kpa_per_mm,
            search_radius_mm: s.search_radius_mm,
            two_pass: s.two_pass,
            friction: s.friction,
            augmentation_tol_mm: s.augmentation_tol_mm,
        }
    }
}

impl BraFitSpec {
    /// The study's settings of this spec, each field checked under its pointer.
    pub fn settings(&self) -> Result<BraFitSettings, SpecError> {
        if self.steps == 0 || self.steps > 10_000 {
            return Err(SpecError::new("/steps", "steps must be in 1..=10000"));
        }
        self.solver.check()?;
        if let Some(m) = &self.motion {
            m.check()?;
        }
        let b = &self.bra;
        if !(b.pre_tension.is_finite() && (0.0..=0.5).contains(&b.pre_tension)) {
            return Err(SpecError::new(
                "/bra/pre_tension",
                format!("{} is not in 0..=0.5", b.pre_tension),
            ));
        }
        let c = &self.contact;
        if !(c.penalty_kpa_per_mm.is_finite() && c.penalty_kpa_per_mm > 0.0) {
            return Err(SpecError::new(
                "/contact/penalty_kpa_per_mm",
                "the penalty must be a positive number of kPa per mm",
            ));
        }
        if !(c.search_radius_mm.is_finite() && c.search_radius_mm > 0.0) {
            return Err(SpecError::new(
                "/contact/search_radius_mm",
                "the search radius must be a positive number of mm",
            ));
        }
        if !(c.augmentation_tol_mm.is_finite() && (0.0..=1.0).contains(&c.augmentation_tol_mm)) {
            return Err(SpecError::new(
                "/contact/augmentation_tol_mm",
                format!(
                    "{} is not a penetration in 0..=1 mm (0: penalty only)",
                    c.augmentation_tol_mm
                ),
            ));
        }
        if !(c.friction.is_finite() && (0.0..=2.0).contains(&c.friction)) {
            return Err(SpecError::new(
                "/contact/friction",
                format!("{} is not a friction coefficient in 0..=2", c.friction),
            ));
        }
        Ok(BraFitSettings {
            solver: self.solver.options_with(self.steps, BRA_FIT_STABILIZATION),
            fabrics: BraFabrics {
                cup: b.fabrics.cup.fabric("/bra/fabrics/cup")?,
                band: b.fabrics.band.fabric("/bra/fabrics/band")?,
                strap: b.fabrics.strap.fabric("/bra/fabrics/strap")?,
            },
            pre_tension: b.pre_tension,
            penalty_kpa_per_mm: c.penalty_kpa_per_mm,
            search_radius_mm: c.search_radius_mm,
            two_pass: c.two_pass,
            friction: c.friction,
            augmentation_tol_mm: c.augmentation_tol_mm,
            bending: b.bending,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(extra: serde_json::Value) -> BraFitSpec {
        let mut j = serde_json::json!({
            "subject": {"mesh": "phantom_coarse", "materials": {
                "breast": {"model": "neo_hookean", "c10_kpa": 0.54, "nu": 0.495}}},
        });
        for (k, v) in extra.as_object().unwrap() {
            j[k] = v.clone();
        }
        serde_json::from_value(j).unwrap()
    }

    #[test]
    fn the_defaults_are_seed_001s() {
        let s = spec(serde_json::json!({})).settings().unwrap();
        assert_eq!(s.pre_tension, 0.2);
        assert_eq!(s.fabrics.cup.young_kpa, 3500.0);
        assert_eq!(s.fabrics.band.thickness_mm, 0.75);
        assert_eq!(s.solver.steps, DEFAULT_BRA_FIT_STEPS);
        // slack fabric: stabilized unless the spec says otherwise, also under a partial
        // `solver` section
        assert_eq!(s.solver.stabilization, BRA_FIT_STABILIZATION);
        let partial = spec(serde_json::json!({"solver": {"tangent": "full"}}));
        assert_eq!(
            partial.settings().unwrap().solver.stabilization,
            BRA_FIT_STABILIZATION
        );
        let off = spec(serde_json::json!({"solver": {"stabilization": 0.0}}));
        assert_eq!(off.settings().unwrap().solver.stabilization, 0.0);
    }

    #[test]
    fn each_bad_setting_is_named_by_its_pointer() {
        let cases = [
            (serde_json::json!({"steps": 0}), "/steps"),
            (
                serde_json::json!({"bra": {"pre_tension": 0.9}}),
                "/bra/pre_tension",
            ),
            (
                serde_json::json!({"bra": {"fabrics": {"cup": {
                    "thickness_mm": 1.0, "young_kpa": -5.0, "poisson": 0.3}}}}),
                "/bra/fabrics/cup/young_kpa",
            ),
            (
                serde_json::json!({"bra": {"fabrics": {"strap": {
                    "thickness_mm": 1.0, "young_kpa": 5.0, "poisson": 0.5}}}}),
                "/bra/fabrics/strap/poisson",
            ),
            (
                serde_json::json!({"contact": {"penalty_kpa_per_mm": 0.0}}),
                "/contact/penalty_kpa_per_mm",
            ),
            (
                serde_json::json!({"contact": {"augmentation_tol_mm": -0.1}}),
                "/contact/augmentation_tol_mm",
            ),
            (
                serde_json::json!({"motion": {"walking": {"trace": {"id": "t"}},
                    "dynamics": {"dt_s": 0.0}}}),
                "/motion/dynamics/dt_s",
            ),
            (
                serde_json::json!({"motion": {"walking": {"trace": {"id": "t"}},
                    "filter_window": 0}}),
                "/motion/filter_window",
            ),
            (
                serde_json::json!({"motion": {"walking": {"trace": {"synthetic": {"alpha": 2.0}}}}}),
                "/motion/walking/trace/synthetic",
            ),
        ];
        for (extra, pointer) in cases {
            let e = spec(extra.clone()).settings().unwrap_err();
            assert_eq!(e.pointer, pointer, "{extra}: {e}");
        }
    }
}
