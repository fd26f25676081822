//! The bra fit of seed 001: a subject standing under gravity in a bra whose band and straps
//! are pre-tensioned, the bra's fabric in frictionless contact with the skin, compared with
//! the same subject without a bra.
//!
//! The bra's components become membrane parts of the model ([`add_bra`]): the band first,
//! then the cups and straps, each tied to the earlier components along its seams, the hook
//! ends and shoulder anchors held, band and straps pre-stretched along their length by
//! `1 + pre_tension` (seed 001: 20 %) over the same load ramp as gravity. The whole bra is
//! one master surface of a contact pair whose slaves are the skin's nodes, so a skin node
//! at a seam meets one triangle, not one per component. Two solves: without the bra (the
//! reference shape) and with it; [`BraFitReport`] holds what a designer reads off them.

use super::lean::{DynamicsSettings, LeanError};
use super::walking::{walk, WalkingBody, WalkingReport, WalkingTrace};
use mammasim_fe::contact::NodeTouch;
use mammasim_fe::element::beam::BeamSection;
use mammasim_fe::element::membrane::Fabric;
use mammasim_fe::material::Material;
use mammasim_fe::mesh::generate::{BraSurface, ComponentKind, WireKind};
use mammasim_fe::mesh::Mesh;
use mammasim_fe::model::{BeamPart, ContactPair, ContactSurface, MembranePart, NodeRef};
use mammasim_fe::solver::{solve_static, Observer, SolveError, StaticOptions, StaticSolution};
use mammasim_fe::{Formulation, Model};
use nalgebra::Vector3;
use serde::Serialize;
use std::collections::BTreeMap;

/// Fabric of each component kind.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BraFabrics {
    pub cup: Fabric,
    pub band: Fabric,
    pub strap: Fabric,
}

impl Default for BraFabrics {
    /// Seed 001, Table 1: straps and band 0.75 mm, 1318 kPa, 0.34; cups 1.05 mm, 3500 kPa,
    /// 0.32.
    fn default() -> Self {
        let band = Fabric {
            young_kpa: 1318.0,
            poisson: 0.34,
            thickness_mm: 0.75,
            polynomial_kpa: None,
        };
        Self {
            cup: Fabric {
                young_kpa: 3500.0,
                poisson: 0.32,
                thickness_mm: 1.05,
                polynomial_kpa: None,
            },
            band,
            strap: band,
        }
    }
}

/// Everything a bra fit needs besides the body and the bra.
#[derive(Debug, Clone)]
pub struct BraFitSettings {
    pub solver: StaticOptions,
    pub fabrics: BraFabrics,
    /// Initial strain of band and straps (seed 001: 0.2).
    pub pre_tension: f64,
    /// Contact pressure per mm of penetration, kPa/mm.
    pub penalty_kpa_per_mm: f64,
    /// How far skin and bra may slide along each other, mm.
    pub search_radius_mm: f64,
    /// Also keep the bra's nodes out of the skin (two-pass contact).
    pub two_pass: bool,
    /// Coulomb coefficient between skin and fabric (0: frictionless).
    pub friction: f64,
    /// Augmented Lagrangian at full load: re-solved until no skin point is deeper in the
    /// bra than this, mm (0: penalty only, the skin sinking `pressure / penalty`).
    pub augmentation_tol_mm: f64,
    /// Discrete-shell bending in the fabric (cups, band and straps).
    pub bending: bool,
}

/// Default contact pressure per mm of penetration, kPa/mm: 0.1 mm at a kPa, stiff beside
/// breast tissue (a few kPa per unit strain over elements of about 10 mm).
pub const DEFAULT_BRA_PENALTY_KPA_PER_MM: f64 = 10.0;
/// How deep skin may sink behind the bra before it counts as the far side, mm: ten times
/// the penetration of a 5 kPa contact at the default penalty (a band presses a few kPa on
/// the sides of the chest).
pub const BRA_DEPTH_LIMIT_MM: f64 = 5.0;
/// Width of the penalty's smoothing, mm: the contact stiffness ramps up over the last
/// tenth of a millimetre of approach, so Newton does not cycle between touching and free.
pub const BRA_SMOOTHING_MM: f64 = 0.1;
/// The `bra_fit` kind's default stabilization: a slack fabric is held by nothing until the
/// pre-tension and the breast's weight stretch it (measured on the 20 mm fit: 309 -> 92 Newton
/// iterations, 255 -> 83 s, the same equilibrium within 0.006 mm of uplift and 1e-4 of the
/// peak pressure).
pub const BRA_FIT_STABILIZATION: f64 = 0.01;
/// Default sliding range of the bra over the skin, mm.
pub const DEFAULT_BRA_SEARCH_RADIUS_MM: f64 = 25.0;

impl Default for BraFitSettings {
    fn default() -> Self {
        Self {
            solver: StaticOptions {
                stabilization: BRA_FIT_STABILIZATION,
                ..Default::default()
            },
            fabrics: BraFabrics::default(),
            pre_tension: 0.2,
            penalty_kpa_per_mm: DEFAULT_BRA_PENALTY_KPA_PER_MM,
            search_radius_mm: DEFAULT_BRA_SEARCH_RADIUS_MM,
            two_pass: false,
            friction: 0.0,
            augmentation_tol_mm: 0.0,
            bending: true,
        }
    }
}

/// A subject standing under gravity, with what a bra fit reads off it.
#[derive(Debug, Clone)]
pub struct StandingBody {
    /// One material per region, the set `posterior` (the rib cage) fixed, gravity along -y.
    pub model: Model,
    /// The outer skin (facet set `skin`), outward.
    pub skin: Vec<[usize; 3]>,
    /// The bust points (one-node sets `nipple_left`, `nipple_right`).
    pub nipples: [usize; 2],
}

/// The standing subject of a mesh with the named sets above; `material_of` gives each
/// region's material by name. The error names what is missing.
pub fn standing_body(
    mesh: Mesh,
    material_of: impl Fn(&str) -> Option<Material>,
    formulation: Formulation,
) -> Result<StandingBody, String> {
    let set = |name: &str| {
        mesh.node_sets
            .get(name)
            .filter(|s| !s.is_empty())
            .cloned()
            .ok_or_else(|| format!("the mesh has no node set `{name}`"))
    };
    let posterior = set("posterior")?;
    let nipples = [set("nipple_left")?[0], set("nipple_right")?[0]];
    let skin = mesh
        .facet_sets
        .get("skin")
        .filter(|s| !s.is_empty())
        .cloned()
        .ok_or("the mesh has no facet set `skin`")?;
    let materials = mesh
        .regions
        .iter()
        .map(|r| material_of(r).ok_or_else(|| format!("no material for region `{r}`")))
        .collect::<Result<Vec<_>, _>>()?;
    let mut model = Model::new(mesh, materials, formulation);
    model
        .constraints
        .push(mammasim_fe::Constraint::fixed("posterior", posterior));
    model.gravity_m_s2 = [0.0, -9.81, 0.0];
    Ok(StandingBody {
        model,
        skin,
        nipples,
    })
}

/// Where the bra's parts are in a model.
#[derive(Debug, Clone, PartialEq)]
pub struct BraParts {
    /// Membrane part of each component, in the bra's order.
    pub parts: Vec<usize>,
    /// Component name of each part.
    pub names: Vec<String>,
    pub kinds: Vec<ComponentKind>,
    /// The contact pair skin–bra.
    pub pair: usize,
    /// Beam part of each wire (under-wires, gore) and its name.
    pub wires: Vec<usize>,
    pub wire_names: Vec<String>,
}

/// The under-wire (seed 001, Table 1): a steel rod, mm, kPa.
pub const WIRE_DIAMETER_MM: f64 = 3.0;
pub const WIRE_YOUNG_KPA: f64 = 2.0e8;
pub const WIRE_POISSON: f64 = 0.3;
/// The gore: seed 001 gives its width (6 mm at the top, 16 at the bottom) and steel; its
/// thickness is not given, 1 mm is a plausible stiffener, and the 16 mm width is taken (the
/// gore is far stiffer than the fabric either way: a rigid-enough link).
pub const GORE_WIDTH_MM: f64 = 16.0;
pub const GORE_THICKNESS_MM: f64 = 1.0;

/// Axial and shear stiffness of the bra's beams, mN: a rigid-enough link. Steel's (1.4e9 mN
/// for the 3 mm wire) is a million times the fabric's; at 1e6 mN the wire still stretches
/// less than 1e-3 under the bra's forces (about 1 N), while the bending and torsion stay
/// steel's, and Newton is not thrown by the geometric stiffness of a slack start.
pub const WIRE_LINK_MN: f64 = 1.0e6;

/// The section of a bra beam (bending and torsion from the cross-section, axial and shear
/// capped at [`WIRE_LINK_MN`]).
pub fn wire_section(kind: WireKind) -> BeamSection {
    let s = match kind {
        WireKind::UnderWire => {
            BeamSection::circular(WIRE_DIAMETER_MM, WIRE_YOUNG_KPA, WIRE_POISSON)
        }
        WireKind::Gore => BeamSection::rectangular(
            GORE_WIDTH_MM,
            GORE_THICKNESS_MM,
            WIRE_YOUNG_KPA,
            WIRE_POISSON,
        ),
    };
    BeamSection {
        ea: s.ea.min(WIRE_LINK_MN),
        kga: s.kga.min(WIRE_LINK_MN),
        ..s
    }
}

/// Ties `(node, (component, node))` of the bra as ties to the membrane parts of the
/// components, the first of which is part `first` of the model.
fn sewn_to(first: usize, tied: &[(usize, (usize, usize))]) -> Vec<(usize, NodeRef)> {
    tied.iter()
        .map(|&(i, (k, n))| {
            (
                i,
                NodeRef::Membrane {
                    part: first + k,
                    node: n,
                },
            )
        })
        .collect()
}

/// Adds the bra's components as membrane parts of `model` and the skin–bra contact pair
/// (`skin`: the outward skin facets of the mesh).
pub fn add_bra(
    model: &mut Model,
    skin: &[[usize; 3]],
    bra: &BraSurface,
    s: &BraFitSettings,
) -> BraParts {
    let first = model.membranes.len();
    let mut parts = Vec::new();
    for c in &bra.components {
        let (fabric, stretch) = match c.kind {
            ComponentKind::Cup => (s.fabrics.cup, 1.0),
            ComponentKind::Band => (s.fabrics.band, 1.0 + s.pre_tension),
            ComponentKind::Strap => (s.fabrics.strap, 1.0 + s.pre_tension),
        };
        parts.push(model.membranes.len());
        model.membranes.push(MembranePart {
            name: c.name.clone(),
            nodes: c.nodes.clone(),
            triangles: c.triangles.clone(),
            fabric,
            pre_stretch: stretch,
            pre_stretch_directions: c.directions.clone(),
            pre_stretch_curve: model.gravity_curve.clone(),
            fixed: c.anchors.clone(),
            tied: sewn_to(first, &c.tied),
            bending: s.bending,
        });
    }
    let pair = model.contacts.len();
    model.contacts.push(ContactPair {
        name: "skin-bra".into(),
        slave: ContactSurface::Mesh(skin.to_vec()),
        master: ContactSurface::Membranes(parts.clone()),
        penalty_kpa_per_mm: s.penalty_kpa_per_mm,
        search_radius_mm: s.search_radius_mm,
        slave_points: mammasim_fe::model::SlavePoints::Facets(2),
        depth_limit_mm: BRA_DEPTH_LIMIT_MM,
        smoothing_mm: BRA_SMOOTHING_MM,
        two_pass: s.two_pass,
        friction: s.friction,
        augmentation_tol_mm: s.augmentation_tol_mm,
    });
    let mut wires = Vec::new();
    for w in &bra.wires {
        wires.push(model.beams.len());
        model.beams.push(BeamPart {
            name: w.name.clone(),
            nodes: w.nodes.clone(),
            elements: (0..w.nodes.len().saturating_sub(1))
                .map(|i| [i, i + 1])
                .collect(),
            section: wire_section(w.kind),
            // the section's axis d2 toward the front (the wires lie about the chest's plane)
            up: [0.0, 0.0, 1.0],
            fixed: Vec::new(),
            tied: sewn_to(first, &w.tied),
        });
    }
    BraParts {
        parts,
        names: bra.components.iter().map(|c| c.name.clone()).collect(),
        kinds: bra.components.iter().map(|c| c.kind).collect(),
        pair,
        wires,
        wire_names: bra.wires.iter().map(|w| w.name.clone()).collect(),
    }
}

/// One component's numbers.
#[derive(Debug, Clone, Default, Serialize, PartialEq, schemars::JsonSchema)]
pub struct ComponentReport {
    /// Skin area it presses on, cm^2.
    pub contact_area_cm2: f64,
    /// Largest skin pressure under it, kPa.
    pub max_pressure_kpa: f64,
    /// Total normal force it puts on the skin, N.
    pub normal_force_n: f64,
    /// Largest principal fabric strain from rest (Green), and largest membrane force, N/m.
    pub max_strain: f64,
    pub max_force_n_per_m: f64,
}

/// One wire's numbers (section forces at element middles).
#[derive(Debug, Clone, Default, Serialize, PartialEq, schemars::JsonSchema)]
pub struct WireReport {
    /// Largest axial force, N (tension positive) and largest compression, N.
    pub max_tension_n: f64,
    pub max_compression_n: f64,
    /// Largest bending moment, N mm.
    pub max_moment_n_mm: f64,
}

/// The largest skin pressure and where it is.
#[derive(Debug, Clone, Serialize, PartialEq, schemars::JsonSchema)]
pub struct PeakPressure {
    pub pressure_kpa: f64,
    pub component: String,
    /// Skin node and its deformed position, mm.
    pub node: usize,
    pub position_mm: [f64; 3],
}

/// The bust points (nipples) with and without the bra.
#[derive(Debug, Clone, Serialize, PartialEq, schemars::JsonSchema)]
pub struct BustPoints {
    pub left_mm: [f64; 3],
    pub right_mm: [f64; 3],
    pub left_without_bra_mm: [f64; 3],
    pub right_without_bra_mm: [f64; 3],
    /// Rise of each nipple over its height without the bra, mm (left, right).
    pub uplift_mm: [f64; 2],
    /// Nipple-to-nipple distance (seed 000's east–west spread), mm, with and without.
    pub nipple_distance_mm: f64,
    pub nipple_distance_without_bra_mm: f64,
}

/// What `run_bra_fit` reports (`result.json` of a `bra_fit` job).
#[derive(Debug, Clone, Serialize, PartialEq, schemars::JsonSchema)]
pub struct BraFitReport {
    pub max_pressure: PeakPressure,
    /// Per component, by name.
    pub components: BTreeMap<String, ComponentReport>,
    /// Per wire (under-wires, gore), by name; empty without wires.
    pub wires: BTreeMap<String, WireReport>,
    pub bust: BustPoints,
    /// Largest distance between a cup and the skin where the cup does not touch, mm, per
    /// cup.
    pub cup_gap_mm: BTreeMap<String, f64>,
    /// Skin nodes in contact.
    pub nodes_in_contact: usize,
    /// The deepest a skin node sinks into the bra, mm: about `pressure / penalty`, less with
    /// the augmentation on (a node past a free edge of the bra, where the contact fades out
    /// by design, may sit deeper than its tolerance).
    pub max_penetration_mm: f64,
    pub newton_iterations: usize,
    pub increments: usize,
    pub without_bra_newton_iterations: usize,
    /// Wall-clock time of both solves, s.
    pub seconds: f64,
    /// What the inputs' conversion noted (materials clamped, defaults assumed).
    pub warnings: Vec<String>,
    /// The bra in motion ([`walk_in_bra`]), when asked for.
    pub motion: Option<BraMotionReport>,
}

/// Both solves and the report.
pub struct BraFitOutcome {
    pub report: BraFitReport,
    pub with_bra: StaticSolution,
    pub without_bra: StaticSolution,
    /// The model with the bra.
    pub model: Model,
    pub bra: BraParts,
    /// Contact pressure per mesh vertex, kPa (0 where the skin is free).
    pub skin_pressure_kpa: Vec<f64>,
}

/// Solves the body without and with the bra and reports the fit. `nipples`: the left and
/// right bust-point vertices.
pub fn run_bra_fit(
    body: Model,
    skin: &[[usize; 3]],
    bra: &BraSurface,
    nipples: [usize; 2],
    settings: &BraFitSettings,
    observer: &dyn Observer,
) -> Result<BraFitOutcome, SolveError> {
    let span = tracing::info_span!("bra_fit", tets = body.mesh.n_tets());
    let _guard = span.enter();
    let start = std::time::Instant::now();
    let without_bra = solve_static(&body, &settings.solver, observer)?;
    let mut model = body;
    let parts = add_bra(&mut model, skin, bra, settings);
    let with_bra = solve_static(&model, &settings.solver, observer)?;
    let n = model.mesh.n_nodes();
    let at = |sol: &StaticSolution, v: usize| -> [f64; 3] {
        std::array::from_fn(|k| model.mesh.nodes[v][k] + sol.displacement[v][k])
    };
    // pressure per skin vertex and per component
    let mut skin_pressure_kpa = vec![0.0f64; n];
    let mut components: BTreeMap<String, ComponentReport> = BTreeMap::new();
    for name in &parts.names {
        components.insert(name.clone(), ComponentReport::default());
    }
    let mut peak: Option<&NodeTouch> = None;
    let component_of = |t: &NodeTouch| {
        t.master_part
            .and_then(|p| parts.parts.iter().position(|&q| q == p))
            .map(|k| parts.names[k].clone())
    };
    for t in with_bra
        .contact
        .iter()
        .filter(|t| t.pair == parts.pair && t.node < n)
    {
        skin_pressure_kpa[t.node] = skin_pressure_kpa[t.node].max(t.pressure_kpa);
        if let Some(c) = component_of(t).and_then(|name| components.get_mut(&name)) {
            // the normal part of the force (friction, when on, is the rest)
            let total = Vector3::from(t.force_mn).norm();
            let f = if t.shear_kpa > 0.0 {
                total * t.pressure_kpa / t.pressure_kpa.hypot(t.shear_kpa)
            } else {
                total
            };
            if t.pressure_kpa > 0.0 {
                c.contact_area_cm2 += f / t.pressure_kpa / 100.0;
            }
            c.normal_force_n += f / 1000.0;
            c.max_pressure_kpa = c.max_pressure_kpa.max(t.pressure_kpa);
        }
        if peak.is_none_or(|p| t.pressure_kpa > p.pressure_kpa) {
            peak = Some(t);
        }
    }
    let max_pressure = match peak {
        Some(t) => PeakPressure {
            pressure_kpa: t.pressure_kpa,
            component: component_of(t).unwrap_or_default(),
            node: t.node,
            position_mm: at(&with_bra, t.node),
        },
        None => PeakPressure {
            pressure_kpa: 0.0,
            component: String::new(),
            node: 0,
            position_mm: [0.0; 3],
        },
    };
    // fabric strains and forces per component (triangles in part order)
    let mut offset = 0;
    for (p, part) in model.membranes.iter().enumerate() {
        let count = part.triangles.len();
        if let Some(k) = parts.parts.iter().position(|&q| q == p) {
            if let Some(c) = components.get_mut(&parts.names[k]) {
                for s in with_bra.fabric.iter().skip(offset).take(count) {
                    c.max_strain = c.max_strain.max(s.strain);
                    c.max_force_n_per_m = c.max_force_n_per_m.max(s.force_n_per_m[0]);
                }
            }
        }
        offset += count;
    }
    // wires: section forces (elements in part order)
    let mut wires = BTreeMap::new();
    let mut offset = 0;
    for (p, part) in model.beams.iter().enumerate() {
        let count = part.elements.len();
        if let Some(k) = parts.wires.iter().position(|&q| q == p) {
            let mut w = WireReport::default();
            for f in with_bra.beam_forces.iter().skip(offset).take(count) {
                let axial = f.force_mn[0] / 1000.0;
                w.max_tension_n = w.max_tension_n.max(axial);
                w.max_compression_n = w.max_compression_n.max(-axial);
                let m = f.moment_mn_mm[1].hypot(f.moment_mn_mm[2]) / 1000.0;
                w.max_moment_n_mm = w.max_moment_n_mm.max(m);
            }
            wires.insert(parts.wire_names[k].clone(), w);
        }
        offset += count;
    }
    // the cups' largest gap to the deformed skin
    let skin_now: Vec<[Vector3<f64>; 3]> = skin
        .iter()
        .map(|f| f.map(|v| Vector3::from(at(&with_bra, v))))
        .collect();
    let mut cup_gap_mm = BTreeMap::new();
    for (k, &p) in parts.parts.iter().enumerate() {
        if parts.kinds[k] != ComponentKind::Cup {
            continue;
        }
        let part = &model.membranes[p];
        let mut gap = 0.0f64;
        for (i, x0) in part.nodes.iter().enumerate() {
            let u = with_bra.part_displacement[p][i];
            let x = Vector3::new(x0[0] + u[0], x0[1] + u[1], x0[2] + u[2]);
            if let Some(g) = distance_to_surface(&x, &skin_now) {
                gap = gap.max(g);
            }
        }
        cup_gap_mm.insert(parts.names[k].clone(), gap);
    }
    let (l, r) = (at(&with_bra, nipples[0]), at(&with_bra, nipples[1]));
    let (l0, r0) = (at(&without_bra, nipples[0]), at(&without_bra, nipples[1]));
    let dist = |a: [f64; 3], b: [f64; 3]| (Vector3::from(a) - Vector3::from(b)).norm();
    let bust = BustPoints {
        left_mm: l,
        right_mm: r,
        left_without_bra_mm: l0,
        right_without_bra_mm: r0,
        uplift_mm: [l[1] - l0[1], r[1] - r0[1]],
        nipple_distance_mm: dist(l, r),
        nipple_distance_without_bra_mm: dist(l0, r0),
    };
    let report = BraFitReport {
        max_pressure,
        components,
        wires,
        bust,
        cup_gap_mm,
        nodes_in_contact: skin_pressure_kpa.iter().filter(|&&p| p > 0.0).count(),
        max_penetration_mm: with_bra
            .contact
            .iter()
            .filter(|t| t.pair == parts.pair && t.node < n)
            .map(|t| t.penetration_mm)
            .fold(0.0, f64::max),
        newton_iterations: with_bra.newton_iterations,
        increments: with_bra.increments,
        without_bra_newton_iterations: without_bra.newton_iterations,
        seconds: start.elapsed().as_secs_f64(),
        warnings: Vec::new(),
        motion: None,
    };
    Ok(BraFitOutcome {
        report,
        with_bra,
        without_bra,
        model,
        bra: parts,
        skin_pressure_kpa,
    })
}

/// Distance from `x` to the nearest point of `surface` (closest points on the triangles,
/// edges and corners included), signed positive on the side the nearest triangle's normal
/// points to; `None` for an empty surface.
fn distance_to_surface(x: &Vector3<f64>, surface: &[[Vector3<f64>; 3]]) -> Option<f64> {
    let mut best: Option<(f64, f64)> = None; // (distance, signed)
    for t in surface {
        let c = closest_point_on_triangle(x, t);
        let d = (x - c).norm();
        if best.is_none_or(|b| d < b.0) {
            let n = (t[1] - t[0]).cross(&(t[2] - t[0]));
            let sign = if (x - c).dot(&n) >= 0.0 { 1.0 } else { -1.0 };
            best = Some((d, sign * d));
        }
    }
    best.map(|b| b.1)
}

/// The point of triangle `t` closest to `p` (by the Voronoi regions of its corners, edges
/// and face).
fn closest_point_on_triangle(p: &Vector3<f64>, t: &[Vector3<f64>; 3]) -> Vector3<f64> {
    let (a, b, c) = (t[0], t[1], t[2]);
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(&ap), ac.dot(&ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(&bp), ac.dot(&bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(&cp), ac.dot(&cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_closest_point_is_on_the_face_an_edge_or_a_corner() {
        let t = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(0.0, 2.0, 0.0),
        ];
        let cases = [
            ([0.5, 0.5, 3.0], [0.5, 0.5, 0.0]),
            ([-1.0, -1.0, 1.0], [0.0, 0.0, 0.0]),
            ([1.0, -2.0, 0.0], [1.0, 0.0, 0.0]),
            ([2.0, 2.0, 0.0], [1.0, 1.0, 0.0]),
            ([5.0, -1.0, 0.0], [2.0, 0.0, 0.0]),
        ];
        for (p, c) in cases {
            let got = closest_point_on_triangle(&Vector3::from(p), &t);
            assert!((got - Vector3::from(c)).norm() < 1e-12, "{p:?}: {got}");
        }
        let d = distance_to_surface(&Vector3::new(0.5, 0.5, -3.0), &[t]).unwrap();
        assert!((d + 3.0).abs() < 1e-12);
    }
}

/// The same bra in motion: the body walking without and with it (seed 001's question, which
/// its paper does not answer: how much does the bra hold the breast).
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct BraMotionReport {
    pub without_bra: WalkingReport,
    pub with_bra: WalkingReport,
    /// Peak-to-peak displacement of the nipple relative to the torso (its motion minus the
    /// drive's) per axis (x, y, z), mm: the breast's own bounce, as bra studies measure it.
    pub amplitude_without_bra_mm: [f64; 3],
    pub amplitude_with_bra_mm: [f64; 3],
    /// How much less the nipple moves in the bra, per axis, % of its motion without.
    pub reduction_pct: [f64; 3],
}

/// The nipple's displacement relative to the torso at each sample of a walk (its motion
/// minus the drive's), mm: the breast's own bounce, what the amplitudes are taken of.
pub fn nipple_relative_to_torso(w: &WalkingReport) -> Vec<[f64; 3]> {
    w.nipple_fem_displacement_mm
        .iter()
        .zip(&w.clavicle_displacement_mm)
        .map(|(n, c)| std::array::from_fn(|k| n[k] - c[k]))
        .collect()
}

/// Peak-to-peak of each axis of a displacement history.
pub fn peak_to_peak(d: &[[f64; 3]]) -> [f64; 3] {
    std::array::from_fn(|k| {
        let (lo, hi) = d
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[k]), hi.max(p[k]))
            });
        if hi >= lo {
            hi - lo
        } else {
            0.0
        }
    })
}

/// Walks the standing body (`body`, its `posterior` set the torso) under `trace` without
/// and with the bra of `fit` (a [`run_bra_fit`] of that body): each from its standing
/// equilibrium (the bra's pre-tension and contact on), the bra's anchors riding on the
/// torso. Reports the nipple's motion per axis and how much the bra reduces it.
pub fn walk_in_bra(
    body: &Model,
    fit: &BraFitOutcome,
    nipples: [usize; 2],
    trace: &WalkingTrace,
    filter_window: usize,
    dynamics: &DynamicsSettings,
    observer: &dyn Observer,
) -> Result<BraMotionReport, LeanError> {
    let base: Vec<usize> = body
        .constraints
        .iter()
        .find(|c| c.name == "posterior")
        .map(|c| c.nodes.clone())
        .unwrap_or_default();
    let without_bra = walk(
        &WalkingBody {
            model: body,
            upright: &fit.without_bra.state,
            base_nodes: &base,
            nipples,
        },
        trace,
        filter_window,
        dynamics,
        observer,
    )?;
    let with_bra = walk(
        &WalkingBody {
            model: &fit.model,
            upright: &fit.with_bra.state,
            base_nodes: &base,
            nipples,
        },
        trace,
        filter_window,
        dynamics,
        observer,
    )?;
    let a0 = peak_to_peak(&nipple_relative_to_torso(&without_bra));
    let a1 = peak_to_peak(&nipple_relative_to_torso(&with_bra));
    Ok(BraMotionReport {
        reduction_pct: std::array::from_fn(|k| {
            if a0[k] > 0.0 {
                100.0 * (a0[k] - a1[k]) / a0[k]
            } else {
                0.0
            }
        }),
        amplitude_without_bra_mm: a0,
        amplitude_with_bra_mm: a1,
        without_bra,
        with_bra,
    })
}
