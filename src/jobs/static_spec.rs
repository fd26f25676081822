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

use super::spec::{pointer_key, MeshSource, SpecError};
use crate::fe::load_curve::LoadCurve;
use crate::fe::material::{
    bulk_modulus_from_d1, bulk_modulus_from_nu, drucker_check, Law, Material, MooneyRivlin,
    NeoHookean,
};
use crate::fe::mesh::Mesh;
use crate::fe::solver::TangentUpdate;
use crate::fe::{Constraint, Formulation, Model, Pressure, StaticOptions, Traction};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// Landmarks to report: one-node sets or named points of the mesh.
    #[serde(default)]
    pub landmarks: Vec<String>,
    #[serde(default = "default_steps")]
    pub steps: usize,
    #[serde(default)]
    pub solver: SolverSpec,
}

fn default_steps() -> usize {
    10
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ElementChoice {
    /// The locking-free default for tissue: the Herrmann/MINI mixed tet.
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

/// A material; volumetric stiffness by `nu` or `d1_per_kpa` (exactly one, for the
/// hyperelastic models).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum MaterialSpec {
    NeoHookean {
        c10_kpa: f64,
        nu: Option<f64>,
        d1_per_kpa: Option<f64>,
        #[serde(default = "default_density")]
        density_kg_m3: f64,
    },
    MooneyRivlin {
        c10_kpa: f64,
        #[serde(default)]
        c01_kpa: f64,
        #[serde(default)]
        c11_kpa: f64,
        #[serde(default)]
        c20_kpa: f64,
        #[serde(default)]
        c02_kpa: f64,
        nu: Option<f64>,
        d1_per_kpa: Option<f64>,
        #[serde(default = "default_density")]
        density_kg_m3: f64,
    },
    Elastic {
        e_kpa: f64,
        nu: f64,
        #[serde(default = "default_density")]
        density_kg_m3: f64,
    },
}

fn default_density() -> f64 {
    1000.0
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
    /// nothing else acts along the axis (checked). See [`crate::fe::mass_centre`].
    MassCentre {
        mass_centre: Vec<Axis>,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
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

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceLoadSpec {
    /// Facet set name.
    pub surface: String,
    pub pressure_kpa: f64,
    #[serde(default)]
    pub curve: Option<LoadCurve>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TractionSpec {
    pub surface: String,
    pub traction_kpa: [f64; 3],
    #[serde(default)]
    pub curve: Option<LoadCurve>,
}

/// A rigid plate: the plane through `point_mm` with `normal` pointing towards the body, moved
/// by `travel_mm` along its load curve (default: a ramp), touching the nodes of `nodes`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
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
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolverSpec {
    #[serde(default = "d_max_iter")]
    pub max_iterations: usize,
    #[serde(default = "d_rtol")]
    pub residual_tol: f64,
    #[serde(default = "d_etol")]
    pub energy_tol: f64,
    #[serde(default = "d_true")]
    pub line_search: bool,
    /// Largest load increment as a fraction of the load path (default `1 / steps`).
    #[serde(default)]
    pub max_increment: Option<f64>,
    /// `auto` (default), `full` (factorize every iteration) or `lagged` (GMRES on the
    /// current tangent preconditioned by the last factorization).
    #[serde(default = "d_tangent")]
    pub tangent: TangentUpdate,
    /// Incremental stabilization (default 0, off): a spring of `stabilization * mu * h` per
    /// node to its position at the last converged increment, for bodies that only contact
    /// holds at first (a breast between plates that touch it at a point). Removed by a final
    /// settling increment, so the answer is the unstabilized equilibrium.
    #[serde(default)]
    pub stabilization: f64,
    /// Start each increment from the last one extrapolated (default off).
    #[serde(default)]
    pub predictor: bool,
}

fn d_tangent() -> TangentUpdate {
    TangentUpdate::Auto
}

fn d_max_iter() -> usize {
    20
}
fn d_rtol() -> f64 {
    1e-8
}
fn d_etol() -> f64 {
    1e-14
}
fn d_true() -> bool {
    true
}

impl Default for SolverSpec {
    fn default() -> Self {
        Self {
            max_iterations: d_max_iter(),
            residual_tol: d_rtol(),
            energy_tol: d_etol(),
            line_search: true,
            max_increment: None,
            tangent: TangentUpdate::Auto,
            stabilization: 0.0,
            predictor: false,
        }
    }
}

fn finite(pointer: &str, v: f64) -> Result<f64, SpecError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(SpecError::new(pointer, "must be a finite number"))
    }
}

fn poisson(pointer: &str, nu: f64) -> Result<f64, SpecError> {
    if nu.is_finite() && nu > 0.0 && nu < 0.5 {
        Ok(nu)
    } else {
        Err(SpecError::new(
            pointer,
            format!("Poisson's ratio {nu} is outside (0, 0.5)"),
        ))
    }
}

fn density(pointer: &str, rho: f64) -> Result<f64, SpecError> {
    if rho.is_finite() && rho >= 0.0 {
        Ok(rho)
    } else {
        Err(SpecError::new(
            pointer,
            format!("density {rho} must be >= 0"),
        ))
    }
}

impl MaterialSpec {
    /// The material, with warnings (negative coefficients, Drucker instability).
    pub fn to_material(&self, pointer: &str) -> Result<(Material, Vec<String>), SpecError> {
        let mut warnings = Vec::new();
        let bulk = |mu: f64, nu: Option<f64>, d1: Option<f64>| -> Result<f64, SpecError> {
            match (nu, d1) {
                (Some(nu), None) => Ok(bulk_modulus_from_nu(
                    mu,
                    poisson(&format!("{pointer}/nu"), nu)?,
                )),
                (None, Some(d1)) if d1.is_finite() && d1 > 0.0 => Ok(bulk_modulus_from_d1(d1)),
                (None, Some(d1)) => Err(SpecError::new(
                    format!("{pointer}/d1_per_kpa"),
                    format!("D1 = {d1} must be > 0"),
                )),
                (Some(_), Some(_)) => Err(SpecError::new(
                    pointer,
                    "give either nu or d1_per_kpa, not both",
                )),
                (None, None) => Err(SpecError::new(
                    format!("{pointer}/nu"),
                    "volumetric stiffness missing: give nu or d1_per_kpa",
                )),
            }
        };
        let m = match self {
            MaterialSpec::NeoHookean {
                c10_kpa,
                nu,
                d1_per_kpa,
                density_kg_m3,
            } => {
                let c10 = finite(&format!("{pointer}/c10_kpa"), *c10_kpa)?;
                if c10 <= 0.0 {
                    return Err(SpecError::new(
                        format!("{pointer}/c10_kpa"),
                        "C10 must be > 0",
                    ));
                }
                let law = Law::NeoHookean(NeoHookean { c10 });
                Material::new(
                    law,
                    bulk(2.0 * c10, *nu, *d1_per_kpa)?,
                    density(&format!("{pointer}/density_kg_m3"), *density_kg_m3)?,
                )
            }
            MaterialSpec::MooneyRivlin {
                c10_kpa,
                c01_kpa,
                c11_kpa,
                c20_kpa,
                c02_kpa,
                nu,
                d1_per_kpa,
                density_kg_m3,
            } => {
                let names = ["c10_kpa", "c01_kpa", "c11_kpa", "c20_kpa", "c02_kpa"];
                let vals = [*c10_kpa, *c01_kpa, *c11_kpa, *c20_kpa, *c02_kpa];
                for (n, v) in names.iter().zip(vals) {
                    finite(&format!("{pointer}/{n}"), v)?;
                }
                let mr = MooneyRivlin {
                    c10: vals[0],
                    c01: vals[1],
                    c11: vals[2],
                    c20: vals[3],
                    c02: vals[4],
                };
                let mu = 2.0 * (mr.c10 + mr.c01);
                if mu <= 0.0 {
                    return Err(SpecError::new(
                        format!("{pointer}/c10_kpa"),
                        format!("initial shear modulus 2 (C10 + C01) = {mu} must be > 0"),
                    ));
                }
                if mr.has_negative_coefficient() {
                    warnings.push(format!(
                        "{pointer}: negative Mooney–Rivlin coefficients; check stability"
                    ));
                }
                for w in drucker_check(&Law::MooneyRivlin(mr)) {
                    warnings.push(format!("{pointer}: {w}"));
                }
                Material::new(
                    Law::MooneyRivlin(mr),
                    bulk(mu, *nu, *d1_per_kpa)?,
                    density(&format!("{pointer}/density_kg_m3"), *density_kg_m3)?,
                )
            }
            MaterialSpec::Elastic {
                e_kpa,
                nu,
                density_kg_m3,
            } => {
                let e = finite(&format!("{pointer}/e_kpa"), *e_kpa)?;
                if e <= 0.0 {
                    return Err(SpecError::new(format!("{pointer}/e_kpa"), "E must be > 0"));
                }
                Material::elastic(
                    e,
                    poisson(&format!("{pointer}/nu"), *nu)?,
                    density(&format!("{pointer}/density_kg_m3"), *density_kg_m3)?,
                )
            }
        };
        Ok((m, warnings))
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
        StaticOptions {
            steps: self.steps,
            max_increment: self.solver.max_increment,
            max_iterations: self.solver.max_iterations,
            residual_tol: self.solver.residual_tol,
            energy_tol: self.solver.energy_tol,
            line_search: self.solver.line_search,
            tangent: self.solver.tangent,
            stabilization: self.solver.stabilization,
            predictor: self.solver.predictor,
            ..Default::default()
        }
    }

    /// Checks everything that does not need the mesh.
    pub fn validate(&self) -> Result<(), SpecError> {
        if !(0.0..=1.0).contains(&self.solver.stabilization) {
            return Err(SpecError::new(
                "/solver/stabilization",
                "must be in 0..=1 (a fraction of the element stiffness mu h)",
            ));
        }
        if self.steps == 0 || self.steps > 10_000 {
            return Err(SpecError::new("/steps", "steps must be in 1..=10000"));
        }
        for (i, g) in self.gravity_m_s2.iter().enumerate() {
            finite(&format!("/gravity_m_s2/{i}"), *g)?;
        }
        if self.materials.is_empty() {
            return Err(SpecError::new(
                "/materials",
                "at least one material is needed",
            ));
        }
        for (name, m) in &self.materials {
            m.to_material(&format!("/materials/{}", pointer_key(name)))?;
        }
        if self.fixed.is_empty() && self.prescribed.is_empty() {
            return Err(SpecError::new(
                "/fixed",
                "no fixed or prescribed node set: the body is free to move",
            ));
        }
        let s = &self.solver;
        if s.max_iterations == 0 || s.max_iterations > 200 {
            return Err(SpecError::new(
                "/solver/max_iterations",
                "must be in 1..=200",
            ));
        }
        if !(s.residual_tol > 0.0 && s.residual_tol < 1.0) {
            return Err(SpecError::new("/solver/residual_tol", "must be in (0, 1)"));
        }
        if !(s.energy_tol > 0.0 && s.energy_tol < 1.0) {
            return Err(SpecError::new("/solver/energy_tol", "must be in (0, 1)"));
        }
        if let Some(m) = s.max_increment {
            if !(m > 0.0 && m <= 1.0) {
                return Err(SpecError::new("/solver/max_increment", "must be in (0, 1]"));
            }
        }
        Ok(())
    }

    /// The model on `mesh`, with warnings. Every region needs a material; every named set
    /// must exist.
    pub fn to_model(&self, mesh: Mesh) -> Result<(Model, Vec<String>), SpecError> {
        self.validate()?;
        let mut warnings = Vec::new();
        let mut materials = Vec::with_capacity(mesh.regions.len());
        for region in &mesh.regions {
            let spec = self.materials.get(region).ok_or_else(|| {
                SpecError::new(
                    "/materials",
                    format!("no material for mesh region '{region}'"),
                )
            })?;
            let (m, w) = spec.to_material(&format!("/materials/{}", pointer_key(region)))?;
            materials.push(m);
            warnings.extend(w);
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
                    None => crate::fe::contact::auto_penalty(mu_max, h, 100.0),
                };
                plates.push(crate::fe::RigidPlate {
                    name: p.name.clone(),
                    nodes: set(ptr("nodes"), &p.nodes)?,
                    point_mm: p.point_mm,
                    normal: p.normal.map(|v| v / len),
                    travel_mm: p.travel_mm,
                    curve: curve(&ptr("curve"), &p.curve)?,
                    penalty_mn_per_mm: penalty,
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
        let mut model = Model::new(mesh, materials, self.element.formulation());
        model.gravity_m_s2 = self.gravity_m_s2;
        model.constraints = constraints;
        model.pressures = pressures;
        model.tractions = tractions;
        model.plates = plates;
        if let Some((i, held)) = mass_centre {
            check_free_translation(&model, held, i)?;
            let pin = crate::fe::mass_centre::pin_node(&model);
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
    use crate::fe::mesh::generate::{breast_on_slab, BreastOnSlab};
    use crate::jobs::JobSpec;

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
