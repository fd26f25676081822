//! The `static` experiment definition: gravity posture (and any prescribed displacements or
//! surface loads) on a meshed subject, solved to equilibrium.
//!
//! ```json
//! {"kind": "static", "mesh": {"file": "mesh.json"}, "element": "default",
//!  "materials": {"breast": {"model": "neo_hookean", "c10_kpa": 0.54, "nu": 0.495,
//!                           "density_kg_m3": 1000}},
//!  "gravity_m_s2": [0, -9.81, 0], "fixed": ["posterior"],
//!  "landmarks": ["nipple_left"], "steps": 10}
//! ```

use crate::material_spec::{convert_materials, finite, MaterialSpec};
use crate::source::MeshSource;
use crate::spec_error::{pointer_key, SpecError};
use mammasim_fe::load_curve::LoadCurve;
use mammasim_fe::mesh::Mesh;
use mammasim_fe::model::MembranePart;
use mammasim_fe::solver::TangentUpdate;
use mammasim_fe::{Constraint, Formulation, Model, Pressure, StaticOptions, Traction};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct StaticSpec {
    pub mesh: MeshSource,
    #[serde(default)]
    pub element: ElementChoice,
    /// Materials keyed by region name.
    pub materials: BTreeMap<String, MaterialSpec>,
    #[serde(default)]
    pub gravity_m_s2: [f64; 3],
    /// Fixed node sets: a set name (all components) or `{"set", "components"}`.
    #[serde(default)]
    pub fixed: Vec<FixedSpec>,
    #[serde(default)]
    pub prescribed: Vec<PrescribedSpec>,
    #[serde(default)]
    pub pressures: Vec<SurfaceLoadSpec>,
    #[serde(default)]
    pub tractions: Vec<TractionSpec>,
    /// Frictionless rigid plates (compression paddles) acting on node sets.
    #[serde(default)]
    pub plates: Vec<PlateSpec>,
    /// A skin membrane over a surface of the mesh (seed 001 puts the skin over the breast as
    /// shells; seed 003 as a thin layer): in-plane stiffness only, tied to the surface nodes.
    #[serde(default)]
    pub skin: Option<SkinSpec>,
    /// Landmarks to report: one-node sets or named points of the mesh.
    #[serde(default)]
    pub landmarks: Vec<String>,
    #[serde(default = "default_steps")]
    pub steps: usize,
    #[serde(default)]
    pub solver: SolverSpec,
}

fn default_steps() -> usize {
    mammasim_fe::solver::options::DEFAULT_STEPS
}

#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum ElementChoice {
    /// The locking-free default for tissue: the Herrmann/MINI mixed tet; in a compression,
    /// the quadratic tet10 where the lesion model and the budget allow it (under compression
    /// MINI's lesion travel is 2.5 times as far off on the same mesh).
    #[default]
    Default,
    Mini,
    Tet4,
    Tet10,
}

impl ElementChoice {
    pub fn formulation(self) -> Formulation {
        match self {
            ElementChoice::Default | ElementChoice::Mini => Formulation::Mini,
            ElementChoice::Tet4 => Formulation::Tet4,
            ElementChoice::Tet10 => Formulation::Tet10,
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(untagged)]
pub enum FixedSpec {
    Set(String),
    Components {
        set: String,
        components: Vec<Axis>,
    },
    /// Nodes by index (0-based), e.g. the minimal supports that remove rigid-body modes.
    Nodes {
        name: String,
        nodes: Vec<usize>,
        components: Vec<Axis>,
    },
    /// `{"mass_centre": ["x"]}`: hold the body's mass centre in place along these axes, the
    /// translation that nothing but inertia holds in the dynamic problem (a breast fixed
    /// only in z at the chest wall between plates normal to y slides freely in x). One node
    /// is pinned during the solve and the converged body translated back; valid only when
    /// nothing else acts along the axis (checked). See [`mammasim_fe::mass_centre`].
    MassCentre {
        mass_centre: Vec<Axis>,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    X,
    Y,
    Z,
}

fn component_mask(components: &[Axis]) -> [bool; 3] {
    let mut m = [false; 3];
    for c in components {
        m[*c as usize] = true;
    }
    m
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PrescribedSpec {
    pub set: String,
    pub displacement_mm: [f64; 3],
    /// Components that follow the displacement (default all).
    #[serde(default)]
    pub components: Option<Vec<Axis>>,
    #[serde(default)]
    pub curve: Option<LoadCurve>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SurfaceLoadSpec {
    /// Facet set name.
    pub surface: String,
    pub pressure_kpa: f64,
    #[serde(default)]
    pub curve: Option<LoadCurve>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TractionSpec {
    pub surface: String,
    pub traction_kpa: [f64; 3],
    #[serde(default)]
    pub curve: Option<LoadCurve>,
}

/// A rigid plate: the plane through `point_mm` with `normal` pointing towards the body, moved
/// by `travel_mm` along its load curve (default: a ramp), touching the nodes of `nodes`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlateSpec {
    pub name: String,
    /// Node set the plate may touch (e.g. the skin).
    pub nodes: String,
    pub point_mm: [f64; 3],
    pub normal: [f64; 3],
    pub travel_mm: [f64; 3],
    #[serde(default)]
    pub curve: Option<LoadCurve>,
    /// Penalty per node, mN/mm (default `100 mu_max h`, `h` the mean edge length of the
    /// mesh: a penetration of about h/100 under a nodal force mu h^2).
    #[serde(default)]
    pub penalty_mn_per_mm: Option<f64>,
    /// Width of the smoothed penalty, mm: the stiffness ramps from 0 at contact to the
    /// penalty at this penetration (default 0: the sharp penalty, which converged in fewer
    /// iterations on the NiftySim breast than `h / 100` or a band either side of the plane).
    #[serde(default)]
    pub smoothing_mm: Option<f64>,
}

/// `{"surface": "skin", "thickness_mm": 1.0, "young_kpa": 650, "poisson": 0.3}`: a
/// St. Venant–Kirchhoff membrane on the facet set `surface` (default `skin`), sharing its
/// nodes (no bending stiffness); or with `"polynomial_kpa": {"c10_kpa": 0.031, "c01_kpa":
/// 0.030, "c11_kpa": 0.0225, "c20_kpa": 0.050, "c02_kpa": 0.060}` in place of `young_kpa` and
/// `poisson`, an incompressible hyperelastic sheet with the N = 2 polynomial (seed 003's skin).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SkinSpec {
    #[serde(default = "default_skin_surface")]
    pub surface: String,
    pub thickness_mm: f64,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub young_kpa: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub poisson: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub polynomial_kpa: Option<SkinPolynomial>,
}

/// The N = 2 polynomial of an incompressible skin sheet, kPa (seed 003: C10 31, C01 30,
/// C11 22.5, C20 50, C02 60 Pa).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SkinPolynomial {
    pub c10_kpa: f64,
    #[serde(default)]
    pub c01_kpa: f64,
    #[serde(default)]
    pub c11_kpa: f64,
    #[serde(default)]
    pub c20_kpa: f64,
    #[serde(default)]
    pub c02_kpa: f64,
}

fn default_skin_surface() -> String {
    "skin".to_string()
}

impl SkinSpec {
    /// The membrane's constants, each checked under its own field.
    pub fn fabric(&self) -> Result<mammasim_fe::model::Fabric, SpecError> {
        let positive = |field: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(SpecError::new(
                    format!("/skin/{field}"),
                    format!("{v} must be a positive number"),
                ))
            }
        };
        let thickness = positive("thickness_mm", self.thickness_mm)?;
        match (self.young_kpa, self.poisson, &self.polynomial_kpa) {
            (None, None, Some(k)) => {
                let c = [k.c10_kpa, k.c01_kpa, k.c11_kpa, k.c20_kpa, k.c02_kpa];
                for (name, v) in ["c10_kpa", "c01_kpa", "c11_kpa", "c20_kpa", "c02_kpa"]
                    .iter()
                    .zip(c)
                {
                    if !v.is_finite() || v.abs() > crate::material_spec::MAX_COEFFICIENT_KPA {
                        return Err(SpecError::new(
                            format!("/skin/polynomial_kpa/{name}"),
                            format!("{v} is not a coefficient in kPa"),
                        ));
                    }
                }
                if k.c10_kpa + k.c01_kpa <= 0.0 {
                    return Err(SpecError::new(
                        "/skin/polynomial_kpa/c10_kpa",
                        "c10_kpa + c01_kpa (half the shear modulus) must be positive",
                    ));
                }
                Ok(mammasim_fe::model::Fabric::polynomial(c, thickness))
            }
            (Some(young), Some(poisson), None) => {
                if !(poisson.is_finite() && (0.0..0.5).contains(&poisson)) {
                    return Err(SpecError::new(
                        "/skin/poisson",
                        format!("{poisson} is not in [0, 0.5)"),
                    ));
                }
                Ok(mammasim_fe::model::Fabric::linear(
                    positive("young_kpa", young)?,
                    poisson,
                    thickness,
                ))
            }
            (_, _, Some(_)) => Err(SpecError::new(
                "/skin/polynomial_kpa",
                "give either young_kpa and poisson (a linear sheet) or polynomial_kpa, not both",
            )),
            (None, _, None) => Err(SpecError::new(
                "/skin/young_kpa",
                "give young_kpa and poisson, or polynomial_kpa",
            )),
            (Some(_), None, None) => Err(SpecError::new(
                "/skin/poisson",
                "a linear sheet needs poisson with young_kpa",
            )),
        }
    }

    /// The skin membrane on `mesh`; errors at their pointer below `at` (the pointer of the
    /// value that holds `skin`: `""` in a static job, `/subject` in a lean or bra fit).
    pub fn membrane(&self, mesh: &Mesh, at: &str) -> Result<MembranePart, SpecError> {
        let fabric = self.fabric().map_err(|e| e.within(at))?;
        let surface = mesh
            .facet_sets
            .get(&self.surface)
            .filter(|f| !f.is_empty())
            .ok_or_else(|| {
                SpecError::new(
                    format!("{at}/skin/surface"),
                    format!(
                        "unknown facet set '{}'; the mesh has {:?}",
                        self.surface,
                        mesh.facet_sets.keys().collect::<Vec<_>>()
                    ),
                )
            })?;
        Ok(MembranePart::on_surface("skin", mesh, surface, fabric))
    }
}

/// The largest gravity component taken, m/s^2.
pub const MAX_GRAVITY_M_S2: f64 = 1000.0;

/// The `solver` section: every knob of the static solver but `steps` (which sits at the top
/// of the spec). Each one's default, unit and when it matters are the solver's table
/// ([`mammasim_fe::solver::KNOBS`], rendered in README.md); the defaults come from
/// [`StaticOptions::default`] and nowhere else.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct SolverSpec {
    pub max_increment: Option<f64>,
    pub min_increment: f64,
    pub max_iterations: usize,
    pub residual_tol: f64,
    pub energy_tol: f64,
    pub displacement_tol: f64,
    pub line_search: bool,
    pub divergence_ratio: f64,
    pub tangent: TangentUpdate,
    /// Absent: the job kind's default (`bra_fit`:
    /// [`mammasim_study::bra_fit::BRA_FIT_STABILIZATION`], otherwise the solver's).
    pub stabilization: Option<f64>,
    pub predictor: bool,
}

impl Default for SolverSpec {
    fn default() -> Self {
        let o = StaticOptions::default();
        Self {
            max_increment: o.max_increment,
            min_increment: o.min_increment,
            max_iterations: o.max_iterations,
            residual_tol: o.residual_tol,
            energy_tol: o.energy_tol,
            displacement_tol: o.displacement_tol,
            line_search: o.line_search,
            divergence_ratio: o.divergence_ratio,
            tangent: o.tangent,
            stabilization: None,
            predictor: o.predictor,
        }
    }
}

impl SolverSpec {
    /// The solver's options with `steps` initial increments.
    pub fn options(&self, steps: usize) -> StaticOptions {
        self.options_with(steps, StaticOptions::default().stabilization)
    }

    /// [`Self::options`] with the kind's default `stabilization` where the spec has none.
    pub fn options_with(&self, steps: usize, stabilization: f64) -> StaticOptions {
        StaticOptions {
            steps,
            max_increment: self.max_increment,
            min_increment: self.min_increment,
            max_iterations: self.max_iterations,
            residual_tol: self.residual_tol,
            energy_tol: self.energy_tol,
            displacement_tol: self.displacement_tol,
            line_search: self.line_search,
            divergence_ratio: self.divergence_ratio,
            tangent: self.tangent,
            stabilization: self.stabilization.unwrap_or(stabilization),
            predictor: self.predictor,
        }
    }

    /// Checks every knob's range; pointers below `/solver`.
    pub(crate) fn check(&self) -> Result<(), SpecError> {
        let bad = |field: &str, msg: &str| Err(SpecError::new(format!("/solver/{field}"), msg));
        if self
            .stabilization
            .is_some_and(|c| !(0.0..=1.0).contains(&c))
        {
            return bad(
                "stabilization",
                "must be in 0..=1 (a fraction of the element stiffness mu h)",
            );
        }
        if self.max_iterations == 0 || self.max_iterations > 200 {
            return bad("max_iterations", "must be in 1..=200");
        }
        if !(self.residual_tol > 0.0 && self.residual_tol < 1.0) {
            return bad("residual_tol", "must be in (0, 1)");
        }
        if !(self.energy_tol > 0.0 && self.energy_tol < 1.0) {
            return bad("energy_tol", "must be in (0, 1)");
        }
        if !(0.0..1.0).contains(&self.displacement_tol) {
            return bad(
                "displacement_tol",
                "must be in [0, 1) (a fraction of the mean edge length; 0 is off)",
            );
        }
        if let Some(m) = self.max_increment {
            if !(m > 0.0 && m <= 1.0) {
                return bad("max_increment", "must be in (0, 1]");
            }
        }
        if !(self.min_increment > 0.0 && self.min_increment < 1.0) {
            return bad("min_increment", "must be in (0, 1)");
        }
        if !(self.divergence_ratio > 1.0 && self.divergence_ratio.is_finite()) {
            return bad("divergence_ratio", "must be a finite number > 1");
        }
        Ok(())
    }
}

fn curve(pointer: &str, c: &Option<LoadCurve>) -> Result<LoadCurve, SpecError> {
    match c {
        None => Ok(LoadCurve::ramp()),
        Some(c) if c.is_valid() => Ok(c.clone()),
        Some(_) => Err(SpecError::new(
            pointer,
            "a load curve needs [t, value] points with increasing t",
        )),
    }
}

impl StaticSpec {
    pub fn solver_options(&self) -> StaticOptions {
        self.solver.options(self.steps)
    }

    /// Checks the settings that need neither the mesh nor the materials.
    fn check(&self) -> Result<(), SpecError> {
        if self.steps == 0 || self.steps > 10_000 {
            return Err(SpecError::new("/steps", "steps must be in 1..=10000"));
        }
        for (i, g) in self.gravity_m_s2.iter().enumerate() {
            let g = finite(&format!("/gravity_m_s2/{i}"), *g)?;
            // a hundred times the Earth's: beyond any posture or motion a body survives
            if g.abs() > MAX_GRAVITY_M_S2 {
                return Err(SpecError::new(
                    format!("/gravity_m_s2/{i}"),
                    format!("{g} m/s^2 is beyond {MAX_GRAVITY_M_S2} m/s^2"),
                ));
            }
        }
        if self.fixed.is_empty() && self.prescribed.is_empty() {
            return Err(SpecError::new(
                "/fixed",
                "no fixed or prescribed node set: the body is free to move",
            ));
        }
        self.solver.check()?;
        Ok(())
    }

    /// The model on `mesh`, with warnings. Every region needs a material; every named set
    /// must exist.
    pub fn to_model(&self, mesh: Mesh) -> Result<(Model, Vec<String>), SpecError> {
        self.check()?;
        let (by_name, warnings) = convert_materials("/materials", &self.materials)?;
        let mut materials = Vec::with_capacity(mesh.regions.len());
        for region in &mesh.regions {
            let m = by_name.get(region).ok_or_else(|| {
                SpecError::new(
                    "/materials",
                    format!("no material for mesh region '{region}'"),
                )
            })?;
            materials.push(*m);
        }
        for name in self.materials.keys() {
            if mesh.region_index(name).is_none() {
                return Err(SpecError::new(
                    format!("/materials/{}", pointer_key(name)),
                    format!("unknown region '{name}'; the mesh has {:?}", mesh.regions),
                ));
            }
        }
        let set = |pointer: String, name: &str| -> Result<Vec<usize>, SpecError> {
            mesh.node_sets.get(name).cloned().ok_or_else(|| {
                SpecError::new(
                    pointer,
                    format!(
                        "unknown node set '{name}'; the mesh has {:?}",
                        mesh.node_sets.keys().collect::<Vec<_>>()
                    ),
                )
            })
        };
        let facets = |pointer: String, name: &str| -> Result<Vec<[usize; 3]>, SpecError> {
            mesh.facet_sets.get(name).cloned().ok_or_else(|| {
                SpecError::new(
                    pointer,
                    format!(
                        "unknown facet set '{name}'; the mesh has {:?}",
                        mesh.facet_sets.keys().collect::<Vec<_>>()
                    ),
                )
            })
        };
        let mut constraints = Vec::new();
        let mut mass_centre: Option<(usize, [bool; 3])> = None;
        for (i, f) in self.fixed.iter().enumerate() {
            let (name, mask, ptr) = match f {
                FixedSpec::MassCentre { mass_centre: axes } => {
                    if axes.is_empty() {
                        return Err(SpecError::new(format!("/fixed/{i}/mass_centre"), "no axes"));
                    }
                    let held = mass_centre.map_or([false; 3], |(_, m)| m);
                    let mut mask = component_mask(axes);
                    for k in 0..3 {
                        mask[k] |= held[k];
                    }
                    mass_centre = Some((i, mask));
                    continue;
                }
                FixedSpec::Set(s) => (s.clone(), [true; 3], format!("/fixed/{i}")),
                FixedSpec::Components { set, components } => {
                    if components.is_empty() {
                        return Err(SpecError::new(
                            format!("/fixed/{i}/components"),
                            "no components",
                        ));
                    }
                    (
                        set.clone(),
                        component_mask(components),
                        format!("/fixed/{i}/set"),
                    )
                }
                FixedSpec::Nodes {
                    name, components, ..
                } => {
                    if components.is_empty() {
                        return Err(SpecError::new(
                            format!("/fixed/{i}/components"),
                            "no components",
                        ));
                    }
                    (
                        name.clone(),
                        component_mask(components),
                        format!("/fixed/{i}"),
                    )
                }
            };
            let nodes = match f {
                FixedSpec::MassCentre { .. } => continue,
                FixedSpec::Nodes { nodes, .. } => {
                    if let Some(&bad) = nodes.iter().find(|&&n| n >= mesh.n_nodes()) {
                        return Err(SpecError::new(
                            format!("/fixed/{i}/nodes"),
                            format!(
                                "node {bad} does not exist (the mesh has {} nodes)",
                                mesh.n_nodes()
                            ),
                        ));
                    }
                    nodes.clone()
                }
                _ => set(ptr, &name)?,
            };
            let mut c = Constraint::fixed(&name, nodes);
            c.components = mask;
            constraints.push(c);
        }
        for (i, p) in self.prescribed.iter().enumerate() {
            for (k, d) in p.displacement_mm.iter().enumerate() {
                finite(&format!("/prescribed/{i}/displacement_mm/{k}"), *d)?;
            }
            constraints.push(Constraint {
                name: p.set.clone(),
                nodes: set(format!("/prescribed/{i}/set"), &p.set)?,
                components: p
                    .components
                    .as_deref()
                    .map(component_mask)
                    .unwrap_or([true; 3]),
                displacement_mm: p.displacement_mm,
                curve: curve(&format!("/prescribed/{i}/curve"), &p.curve)?,
            });
        }
        let mut pressures = Vec::new();
        for (i, p) in self.pressures.iter().enumerate() {
            pressures.push(Pressure {
                name: p.surface.clone(),
                facets: facets(format!("/pressures/{i}/surface"), &p.surface)?,
                pressure_kpa: finite(&format!("/pressures/{i}/pressure_kpa"), p.pressure_kpa)?,
                curve: curve(&format!("/pressures/{i}/curve"), &p.curve)?,
            });
        }
        let mut tractions = Vec::new();
        for (i, t) in self.tractions.iter().enumerate() {
            for (k, v) in t.traction_kpa.iter().enumerate() {
                finite(&format!("/tractions/{i}/traction_kpa/{k}"), *v)?;
            }
            tractions.push(Traction {
                name: t.surface.clone(),
                facets: facets(format!("/tractions/{i}/surface"), &t.surface)?,
                traction_kpa: t.traction_kpa,
                curve: curve(&format!("/tractions/{i}/curve"), &t.curve)?,
            });
        }
        let mut plates = Vec::new();
        if !self.plates.is_empty() {
            let mu_max = materials
                .iter()
                .map(|m| m.initial_shear_modulus())
                .fold(0.0, f64::max);
            let h = mesh.mean_edge_length();
            for (i, p) in self.plates.iter().enumerate() {
                let ptr = |f: &str| format!("/plates/{i}/{f}");
                for k in 0..3 {
                    finite(&format!("{}/{k}", ptr("point_mm")), p.point_mm[k])?;
                    finite(&format!("{}/{k}", ptr("normal")), p.normal[k])?;
                    finite(&format!("{}/{k}", ptr("travel_mm")), p.travel_mm[k])?;
                }
                let len = p.normal.iter().map(|v| v * v).sum::<f64>().sqrt();
                if len < 1e-12 {
                    return Err(SpecError::new(ptr("normal"), "the normal is zero"));
                }
                let penalty = match p.penalty_mn_per_mm {
                    Some(k) if k.is_finite() && k > 0.0 => k,
                    Some(_) => return Err(SpecError::new(ptr("penalty_mn_per_mm"), "must be > 0")),
                    None => mammasim_fe::contact::auto_penalty(mu_max, h, 100.0),
                };
                let smoothing_mm = match p.smoothing_mm {
                    Some(e) if e.is_finite() && e >= 0.0 => e,
                    Some(_) => return Err(SpecError::new(ptr("smoothing_mm"), "must be >= 0")),
                    None => 0.0,
                };
                plates.push(mammasim_fe::RigidPlate {
                    name: p.name.clone(),
                    nodes: set(ptr("nodes"), &p.nodes)?,
                    point_mm: p.point_mm,
                    normal: p.normal.map(|v| v / len),
                    travel_mm: p.travel_mm,
                    curve: curve(&ptr("curve"), &p.curve)?,
                    penalty_mn_per_mm: penalty,
                    smoothing_mm,
                });
            }
        }
        for (i, l) in self.landmarks.iter().enumerate() {
            if mesh.landmark(l).is_none() {
                return Err(SpecError::new(
                    format!("/landmarks/{i}"),
                    format!("unknown landmark '{l}': neither a one-node set nor a named point"),
                ));
            }
        }
        let skin = match &self.skin {
            Some(sk) => Some(sk.membrane(&mesh, "")?),
            None => None,
        };
        let mut model = Model::new(mesh, materials, self.element.formulation());
        model.membranes.extend(skin);
        model.gravity_m_s2 = self.gravity_m_s2;
        model.constraints = constraints;
        model.pressures = pressures;
        model.tractions = tractions;
        model.plates = plates;
        if let Some((i, held)) = mass_centre {
            check_free_translation(&model, held, i)?;
            let pin = mammasim_fe::mass_centre::pin_node(&model);
            let mut c = Constraint::fixed("mass_centre_pin", vec![pin]);
            c.components = held;
            model.constraints.push(c);
            model.mass_centre_held = held;
        }
        Ok((model, warnings))
    }
}

/// Nothing but inertia may act along a held axis, or translating the converged body would
/// not leave it in equilibrium: no support or prescribed motion along it, no gravity along
/// it, plate normals orthogonal to it, no surface loads. (Supports and prescribed motions
/// along other axes exert no force along it.)
fn check_free_translation(model: &Model, held: [bool; 3], index: usize) -> Result<(), SpecError> {
    let ptr = format!("/fixed/{index}/mass_centre");
    let axis = |k: usize| ["x", "y", "z"][k];
    for k in (0..3).filter(|&k| held[k]) {
        if let Some(c) = model.constraints.iter().find(|c| c.components[k]) {
            return Err(SpecError::new(
                ptr,
                format!(
                    "'{}' already holds {}: the body is not free along it",
                    c.name,
                    axis(k)
                ),
            ));
        }
        if model.gravity_m_s2[k] != 0.0 {
            return Err(SpecError::new(
                ptr,
                format!("gravity acts along {}: nothing would balance it", axis(k)),
            ));
        }
        if let Some(p) = model.plates.iter().find(|p| p.normal[k].abs() > 1e-12) {
            return Err(SpecError::new(
                ptr,
                format!("plate '{}' pushes along {}", p.name, axis(k)),
            ));
        }
    }
    if !model.pressures.is_empty() || !model.tractions.is_empty() {
        return Err(SpecError::new(
            ptr,
            "a held mass centre needs a body loaded by gravity, supports and plates only (no \
             pressure or traction)",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::JobSpec;
    use mammasim_fe::mesh::generate::{breast_on_slab, BreastOnSlab};

    fn spec(json: &str) -> StaticSpec {
        match serde_json::from_str::<JobSpec>(json).unwrap() {
            JobSpec::Static(s) => s,
            other => panic!("not a static spec: {}", other.kind()),
        }
    }

    const GOOD: &str = r#"{"kind": "static", "mesh": "phantom", "element": "default",
        "materials": {"breast": {"model": "neo_hookean", "c10_kpa": 0.54, "nu": 0.495, "density_kg_m3": 1000},
                      "chestwall": {"model": "mooney_rivlin", "c10_kpa": 0.3, "c01_kpa": 0.31, "c11_kpa": 2.25,
                                    "c20_kpa": 4.72, "c02_kpa": 3.8, "nu": 0.495, "density_kg_m3": 1000}},
        "gravity_m_s2": [0, -9.81, 0], "fixed": ["posterior"], "landmarks": ["nipple"], "steps": 10}"#;

    fn mesh() -> Mesh {
        breast_on_slab(&BreastOnSlab {
            n: 4,
            n_slab: 1,
            n_breast: 2,
            ..Default::default()
        })
    }

    fn err_pointer(json: &str) -> String {
        let s = spec(json);
        match s.to_model(mesh()) {
            Ok(_) => panic!("accepted"),
            Err(e) => e.pointer,
        }
    }

    #[test]
    fn the_issue_example_builds_a_model() {
        let (m, warnings) = spec(GOOD).to_model(mesh()).unwrap();
        assert_eq!(m.formulation, Formulation::Mini);
        assert_eq!(m.materials.len(), 2);
        assert!(warnings.is_empty(), "{warnings:?}");
        let mu = m.materials[0].initial_shear_modulus();
        assert!((m.materials[0].poisson_ratio() - 0.495).abs() < 1e-12);
        assert!((mu - 1.08).abs() < 1e-12);
        assert_eq!(m.gravity_m_s2, [0.0, -9.81, 0.0]);
    }

    #[test]
    fn bad_fields_are_named_by_pointer() {
        assert_eq!(
            err_pointer(&GOOD.replace(
                "\"nu\": 0.495, \"density_kg_m3\": 1000},\n",
                "\"nu\": 0.5, \"density_kg_m3\": 1000},\n"
            )),
            "/materials/breast/nu"
        );
        assert_eq!(
            err_pointer(&GOOD.replace("\"fixed\": [\"posterior\"]", "\"fixed\": [\"back\"]")),
            "/fixed/0"
        );
        assert_eq!(
            err_pointer(&GOOD.replace("\"fixed\": [\"posterior\"]", "\"fixed\": []")),
            "/fixed"
        );
        assert_eq!(
            err_pointer(
                &GOOD.replace("\"landmarks\": [\"nipple\"]", "\"landmarks\": [\"areola\"]")
            ),
            "/landmarks/0"
        );
        assert_eq!(
            err_pointer(&GOOD.replace("\"chestwall\"", "\"ribs\"")),
            "/materials"
        );
        assert_eq!(
            err_pointer(&GOOD.replace("\"density_kg_m3\": 1000},\n", "\"density_kg_m3\": -5},\n")),
            "/materials/breast/density_kg_m3"
        );
        assert_eq!(
            err_pointer(&GOOD.replace("\"steps\": 10", "\"steps\": 0")),
            "/steps"
        );
        let both = GOOD.replace(
            "\"nu\": 0.495, \"density_kg_m3\": 1000},\n",
            "\"nu\": 0.495, \"d1_per_kpa\": 0.1},\n",
        );
        assert_eq!(err_pointer(&both), "/materials/breast");
    }

    #[test]
    fn a_plate_s_penalty_and_smoothing_default_and_are_checked() {
        let with = |extra: &str| {
            GOOD.replace(
                "\"steps\": 10",
                &format!(
                    "\"steps\": 10, \"plates\": [{{\"name\": \"paddle\", \"nodes\": \"posterior\", \
                     \"point_mm\": [0, 0, 0], \"normal\": [0, 1, 0], \"travel_mm\": [0, 5, 0]{extra}}}]"
                ),
            )
        };
        let (m, _) = spec(&with("")).to_model(mesh()).unwrap();
        assert_eq!(
            m.plates[0].smoothing_mm, 0.0,
            "the sharp penalty by default"
        );
        assert!(m.plates[0].penalty_mn_per_mm > 0.0);
        let (m, _) = spec(&with(", \"smoothing_mm\": 0.05"))
            .to_model(mesh())
            .unwrap();
        assert_eq!(m.plates[0].smoothing_mm, 0.05);
        assert_eq!(
            err_pointer(&with(", \"smoothing_mm\": -1")),
            "/plates/0/smoothing_mm"
        );
        assert_eq!(
            err_pointer(&with(", \"penalty_mn_per_mm\": 0")),
            "/plates/0/penalty_mn_per_mm"
        );
    }

    #[test]
    fn a_skin_membrane_covers_the_named_surface_and_its_bad_fields_are_named() {
        let with =
            |skin: &str| GOOD.replace("\"steps\": 10", &format!("\"steps\": 10, \"skin\": {skin}"));
        let mut m = mesh();
        let outer: Vec<[usize; 3]> = mammasim_fe::mesh::boundary_faces(&m)
            .into_iter()
            .map(|f| f.nodes)
            .collect();
        let skin_facets = outer.len();
        m.facet_sets.insert("skin".into(), outer);
        let (model, _) = spec(&with(
            r#"{"thickness_mm": 1, "young_kpa": 650, "poisson": 0.3}"#,
        ))
        .to_model(m)
        .unwrap();
        assert_eq!(model.membranes.len(), 1);
        assert_eq!(model.membranes[0].triangles.len(), skin_facets);
        assert_eq!(
            model.membranes[0].tied.len(),
            model.membranes[0].nodes.len()
        );
        assert_eq!(model.membranes[0].fabric.polynomial_kpa, None);
        // seed 003's skin: the N = 2 polynomial sheet
        let mut m = mesh();
        let outer: Vec<[usize; 3]> = mammasim_fe::mesh::boundary_faces(&m)
            .into_iter()
            .map(|f| f.nodes)
            .collect();
        m.facet_sets.insert("skin".into(), outer);
        let (model, _) = spec(&with(
            r#"{"thickness_mm": 1, "polynomial_kpa": {"c10_kpa": 0.031, "c01_kpa": 0.030,
                "c11_kpa": 0.0225, "c20_kpa": 0.050, "c02_kpa": 0.060}}"#,
        ))
        .to_model(m)
        .unwrap();
        assert_eq!(
            model.membranes[0].fabric.polynomial_kpa,
            Some([0.031, 0.030, 0.0225, 0.050, 0.060])
        );
        for (skin, pointer) in [
            (r#"{"thickness_mm": 1, "young_kpa": 650}"#, "/skin/poisson"),
            (r#"{"thickness_mm": 1}"#, "/skin/young_kpa"),
            (
                r#"{"thickness_mm": 1, "young_kpa": 650, "poisson": 0.3,
                    "polynomial_kpa": {"c10_kpa": 0.03}}"#,
                "/skin/polynomial_kpa",
            ),
            (
                r#"{"thickness_mm": 1, "polynomial_kpa": {"c10_kpa": -0.03}}"#,
                "/skin/polynomial_kpa/c10_kpa",
            ),
            (
                r#"{"thickness_mm": 1, "polynomial_kpa": {"c10_kpa": 0.03, "c02_kpa": 1e9}}"#,
                "/skin/polynomial_kpa/c02_kpa",
            ),
            (
                r#"{"thickness_mm": 0, "young_kpa": 650, "poisson": 0.3}"#,
                "/skin/thickness_mm",
            ),
            (
                r#"{"thickness_mm": 1, "young_kpa": -1, "poisson": 0.3}"#,
                "/skin/young_kpa",
            ),
            (
                r#"{"thickness_mm": 1, "young_kpa": 650, "poisson": 0.5}"#,
                "/skin/poisson",
            ),
            (
                r#"{"surface": "dermis", "thickness_mm": 1, "young_kpa": 650, "poisson": 0.3}"#,
                "/skin/surface",
            ),
        ] {
            assert_eq!(err_pointer(&with(skin)), pointer, "{skin}");
        }
    }

    #[test]
    fn unknown_region_in_materials_is_rejected() {
        let s = GOOD.replace(
            "\"breast\": {",
            "\"lesion\": {\"model\": \"neo_hookean\", \"c10_kpa\": 4.2, \"nu\": 0.495}, \"breast\": {",
        );
        assert_eq!(err_pointer(&s), "/materials/lesion");
    }

    #[test]
    fn negative_coefficients_warn() {
        let s = GOOD.replace(
            "\"c10_kpa\": 0.3, \"c01_kpa\": 0.31, \"c11_kpa\": 2.25,\n                                    \"c20_kpa\": 4.72, \"c02_kpa\": 3.8, \"nu\": 0.495",
            "\"c10_kpa\": 0.09, \"c01_kpa\": -0.06, \"c11_kpa\": -0.02,\n                                    \"c20_kpa\": 0.04, \"c02_kpa\": 0.01, \"d1_per_kpa\": 3.65",
        );
        let (_, warnings) = spec(&s).to_model(mesh()).unwrap();
        assert!(
            warnings.iter().any(|w| w.contains("negative")),
            "{warnings:?}"
        );
    }

    #[test]
    fn unknown_fields_are_rejected_by_serde() {
        let s = GOOD.replace("\"steps\": 10", "\"stepz\": 10");
        assert!(serde_json::from_str::<JobSpec>(&s).is_err());
    }
}
