//! The NiftySim model as read ([`NiftySimModel`]): system parameters, nodes, tets, element sets
//! with their materials, constraints and contact plates (units and conventions in the
//! `niftysim` module docs).

use std::collections::BTreeMap;

use serde::Serialize;

use mammasim_fe::mesh::{cross, dot, sub};

/// A NiftySim model as read (see the module docs). Units mm, kg, s; indices 0-based.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NiftySimModel {
    /// `<SystemParams>`.
    pub system: SystemParams,
    /// The `Type` of `<Elements>`: `"T4"` or `"T4ANP"` (both 4-node linear tets).
    pub element_type: String,
    /// Node coordinates, mm, in file order.
    pub nodes: Vec<[f64; 3]>,
    /// Tets as node indices, in file order and file node order (not reoriented).
    pub tets: Vec<[usize; 4]>,
    /// The `<ElementSet>`s, in file order.
    pub element_sets: Vec<ElementSet>,
    /// The `<Constraint>`s, in file order.
    pub constraints: Vec<Constraint>,
    /// The `<ContactPlate>`s, in file order.
    pub plates: Vec<ContactPlate>,
    /// Names of the children of `<Model>` that were not read (each name once, in file order).
    pub ignored: Vec<String>,
}

/// `<SystemParams>`: the explicit-dynamics settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SystemParams {
    /// Time step of the central-difference integration, s.
    pub time_step: f64,
    /// Total simulated time, s (loads follow their load shape over it).
    pub total_time: f64,
    /// Mass-proportional damping coefficient (damping matrix `C = alpha M`), 1/s.
    pub damping_coeff: Option<f64>,
    /// Default mass density, kg/mm^3 (1e-6 kg/mm^3 = 1000 kg/m^3); an element set's own
    /// density ([`ElementSet::density`]) overrides it.
    pub density: Option<f64>,
    /// Whether deformable-deformable (self) contact is handled (`<DoDeformableCollision>`
    /// nonzero), `None` when absent.
    pub do_deformable_collision: Option<bool>,
    /// Other children by name, with their text (whitespace-normalised).
    pub other: BTreeMap<String, String>,
}

/// An `<ElementSet>`: elements sharing a material.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ElementSet {
    pub material: NiftyMaterial,
    /// Mass density of the set, kg/mm^3, when its `<Material>` has a `<Density>`; otherwise
    /// [`SystemParams::density`] applies.
    pub density: Option<f64>,
    /// 0-based element (tet) indices, in file order.
    pub elements: Vec<usize>,
}

/// The `<Material>` of an element set.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "type")]
pub enum NiftyMaterial {
    /// `Type="NH"`: neo-Hookean, `W = mu/2 (I1bar - 3) + K/2 (J - 1)^2`.
    NeoHookean {
        /// Shear modulus, kPa.
        mu: f64,
        /// Bulk modulus, kPa.
        k: f64,
    },
    /// Any other material type, kept as written (units depend on the model).
    Other {
        /// The `Type` attribute, e.g. `"LE"`, `"NHV"`, `"TI"`.
        name: String,
        /// The `<ElasticParams>` values.
        elastic_params: Vec<f64>,
        /// The `<ViscoParams>` values (empty when absent).
        visco_params: Vec<f64>,
    },
}

/// A `<Constraint>`: what it does and the nodes it acts on.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Constraint {
    pub kind: ConstraintKind,
    /// 0-based node indices, in file order (empty for face-based constraints).
    pub nodes: Vec<usize>,
    /// The `LoadShape` attribute (`"RAMP"`, `"STEP"`, `"POLY345"`, ...), when present.
    pub load_shape: Option<String>,
}

/// The `Type` of a constraint with its parameters.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "type")]
pub enum ConstraintKind {
    /// `Type="Fix"`: zero displacement of `dof` at the nodes.
    Fix { dof: Dof },
    /// `Type="Disp"`: prescribed displacement of `dof`, mm, reached at the end of the analysis.
    Disp {
        dof: Dof,
        /// One value per node (a `UNIFORM` value repeated), mm; `None` without `<Magnitudes>`.
        /// With `dof` [`Dof::All`] the same value applies to each component.
        magnitudes: Option<Vec<f64>>,
    },
    /// `Type="Force"`: nodal force along `dof`.
    Force {
        dof: Dof,
        /// One value per node (a `UNIFORM` value repeated), mN; `None` without `<Magnitudes>`.
        magnitudes: Option<Vec<f64>>,
    },
    /// `Type="Gravity"`: body acceleration on the nodes (NiftySim applies it to the lumped
    /// nodal masses).
    Gravity {
        /// Acceleration magnitude, mm/s^2.
        magnitude: f64,
        /// Unit direction (the file's `<AccelerationDirection>`, normalised).
        direction: [f64; 3],
    },
    /// Any other type (`Pressure`, `Traction`, ...), not interpreted.
    Other {
        /// The `Type` attribute.
        name: String,
    },
}

impl ConstraintKind {
    /// The `Type` attribute this kind was read from.
    pub fn type_name(&self) -> &str {
        match self {
            ConstraintKind::Fix { .. } => "Fix",
            ConstraintKind::Disp { .. } => "Disp",
            ConstraintKind::Force { .. } => "Force",
            ConstraintKind::Gravity { .. } => "Gravity",
            ConstraintKind::Other { name } => name,
        }
    }
}

/// The `DOF` attribute of a constraint: one displacement component or all three.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Dof {
    /// `DOF="0"`.
    X,
    /// `DOF="1"`.
    Y,
    /// `DOF="2"`.
    Z,
    /// `DOF="all"` or no `DOF` attribute.
    All,
}

impl Dof {
    /// The components (0 = x, 1 = y, 2 = z) this DOF covers.
    pub fn components(self) -> &'static [usize] {
        match self {
            Dof::X => &[0],
            Dof::Y => &[1],
            Dof::Z => &[2],
            Dof::All => &[0, 1, 2],
        }
    }
}

/// A `<ContactPlate>`: a rigid, moving parallelogram `a + s (b - a) + t (c - a)`, `s, t <= 1`,
/// in frictionless contact with its slave nodes. Coordinates mm.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ContactPlate {
    /// Corner `<a>`, mm.
    pub a: [f64; 3],
    /// Corner `<b>`, mm.
    pub b: [f64; 3],
    /// Corner `<c>`, mm.
    pub c: [f64; 3],
    /// Displacement of the plate over the analysis (`<Disp>`), mm.
    pub disp: [f64; 3],
    /// 0-based indices of the slave nodes (`<SlvNodes>`; empty when absent).
    pub slaves: Vec<usize>,
}

impl ContactPlate {
    /// Unit normal `(b - a) x (c - a) / |(b - a) x (c - a)|` of the plate's plane. In
    /// NiftySim's convention it points from the plate into the body (toward the side the slave
    /// nodes stay on); see the module docs. The zero vector for collinear corners (the reader
    /// rejects such plates).
    pub fn normal(&self) -> [f64; 3] {
        let n = cross(sub(self.b, self.a), sub(self.c, self.a));
        let len = dot(n, n).sqrt();
        if len > 0.0 && len.is_finite() {
            [n[0] / len, n[1] / len, n[2] / len]
        } else {
            [0.0; 3]
        }
    }

    /// [`ContactPlate::normal`], flipped if needed so that it points toward `p` (e.g. the
    /// centroid of the body); unchanged when `p` is on the plane.
    pub fn normal_toward(&self, p: [f64; 3]) -> [f64; 3] {
        let n = self.normal();
        if dot(n, sub(p, self.a)) < 0.0 {
            [-n[0], -n[1], -n[2]]
        } else {
            n
        }
    }

    /// Signed distance of `p` from the plate's plane, mm, positive on the side
    /// [`ContactPlate::normal`] points to (where slave nodes must stay).
    pub fn signed_distance(&self, p: [f64; 3]) -> f64 {
        dot(self.normal(), sub(p, self.a))
    }
}

impl NiftySimModel {
    /// The `(node, component)` pairs fixed by `Fix` constraints (component 0 = x, 1 = y,
    /// 2 = z), sorted, without duplicates.
    pub fn fixed_dofs(&self) -> Vec<(usize, usize)> {
        let mut out: Vec<(usize, usize)> = self
            .constraints
            .iter()
            .filter_map(|c| match c.kind {
                ConstraintKind::Fix { dof } => Some((c, dof)),
                _ => None,
            })
            .flat_map(|(c, dof)| {
                c.nodes
                    .iter()
                    .flat_map(move |&n| dof.components().iter().map(move |&d| (n, d)))
            })
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }
}
