//! Seed 003: a breast augmentation planned before surgery. A pocket is cut under each breast
//! (sub-glandular: between the gland and the chest wall; [`mammasim_fe::mesh::pocket`]) and
//! inflated by volume control to its implant's volume ([`mammasim_fe::cavity`]): the pocket's
//! pressure is an unknown of the solve, so the volume is reached exactly, not by an outer loop
//! on the pressure, and the breast takes the shape the implant gives it. The paper found 0.25
//! and 0.24 kPa for two 365 cc implants (`implant_003` in shared/reference/papers.json).

use super::implant_shape::ImplantShape;
use super::share::Share;
use super::static_posture::{run_static, run_static_from, PostureSettings, StaticOutcome};
use super::surface_comparison::{
    align, compare, landmark_table, LandmarkDistance, SurfaceComparison,
};
use super::target_surface::TargetSurfaceError;
use mammasim_fe::assembly::current_position;
use mammasim_fe::cavity::Cavity;
use mammasim_fe::dofs::DofMap;
use mammasim_fe::load_curve::LoadCurve;
use mammasim_fe::material::Material;
use mammasim_fe::mesh::generate::TorsoGeometry;
use mammasim_fe::mesh::pocket::{open_pocket, Pocket, PocketError};
use mammasim_fe::mesh::pocket_fill::{fill_pocket, layers_for, FillError, PocketFill};
use mammasim_fe::mesh::Mesh;
use mammasim_fe::mesh::{boundary_faces, signed_volume};
use mammasim_fe::placement::Placement;
use mammasim_fe::solver::{Observer, Progress, SolveError};
use mammasim_fe::surface::Surface;
use mammasim_fe::Model;
use mammasim_fe::Pressure;
use nalgebra::Vector3;
use serde::Serialize;
use std::collections::{BTreeSet, HashMap, HashSet};
use std::sync::Mutex;
use std::time::Instant;

/// Where a pocket is cut: the faces between two regions whose centroid, seen along the
/// footprint's normal, falls inside its ellipse and lies within `depth_mm` of its plane.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Footprint {
    /// Centre of the ellipse, mm.
    pub centre_mm: [f64; 3],
    /// Normal of its plane (towards the breast).
    pub normal: [f64; 3],
    /// Semi-axes, mm: the first along the horizontal direction of the plane (its cross
    /// product with the body's long axis y), the second across it.
    pub radii_mm: [f64; 2],
    /// How far from the plane a face may lie, mm (the chest is curved under the footprint).
    pub depth_mm: f64,
}

impl Footprint {
    /// The plane's unit normal and its two in-plane axes.
    pub fn frame(&self) -> Option<[Vector3<f64>; 3]> {
        let n = Vector3::from(self.normal).try_normalize(1e-12)?;
        let u = n
            .cross(&Vector3::y())
            .try_normalize(1e-9)
            .unwrap_or_else(Vector3::x);
        Some([n, u, n.cross(&u)])
    }

    pub fn contains(&self, c: [f64; 3]) -> bool {
        let Some([n, u, v]) = self.frame() else {
            return false;
        };
        let d = Vector3::from(c) - Vector3::from(self.centre_mm);
        let (a, b) = (d.dot(&u) / self.radii_mm[0], d.dot(&v) / self.radii_mm[1]);
        a * a + b * b <= 1.0 && d.dot(&n).abs() <= self.depth_mm
    }

    /// The footprint of a cut pocket: the area-weighted centre and normal (towards the upper
    /// region) of its lower wall, the radius of a disc of its area, its depth the radius.
    pub fn of_cut(mesh: &Mesh, pocket: &Pocket) -> Option<Self> {
        let half = pocket.wall.len() / 2;
        let (mut area, mut centre, mut normal) = (0.0, Vector3::zeros(), Vector3::zeros());
        for t in &pocket.wall[..half] {
            let [a, b, c] = t.map(|n| Vector3::from(mesh.nodes[n]));
            // the lower wall points into the lower region: its reverse into the upper
            let n = (c - a).cross(&(b - a)) * 0.5;
            let w = n.norm();
            area += w;
            centre += (a + b + c) * (w / 3.0);
            normal += n;
        }
        if area <= 0.0 {
            return None;
        }
        let r = (area / std::f64::consts::PI).sqrt();
        Some(Self {
            centre_mm: (centre / area).into(),
            normal: normal.try_normalize(1e-12)?.into(),
            radii_mm: [r, r],
            depth_mm: r,
        })
    }

    /// Under a breast of the torso phantom (`left`: at `+s_c`): the centre of its base on
    /// the chest, the chest's normal there, `fraction` of the base radius.
    pub fn under_phantom_breast(g: &TorsoGeometry, left: bool, fraction: f64) -> Self {
        let s = if left { g.breast_arc } else { -g.breast_arc };
        // the breast sits on the chest wall's outer surface (depth T from the rib cage)
        let on = Vector3::from(g.chest_point(s, g.breast_y, g.thickness));
        let below = Vector3::from(g.chest_point(s, g.breast_y, g.thickness - 1.0));
        let r = fraction * g.base_radius;
        Self {
            centre_mm: on.into(),
            normal: (on - below).into(),
            radii_mm: [r, r],
            depth_mm: 0.5 * g.base_radius,
        }
    }
}

/// One planned pocket: where it is cut and the volume its implant fills.
#[derive(Debug, Clone, PartialEq)]
pub struct PocketPlan {
    pub name: String,
    /// The region under the cut (the chest wall) and the one moved off it (the breast).
    pub lower: String,
    pub upper: String,
    pub footprint: Footprint,
    /// The implant's volume, mL (cc).
    pub volume_ml: f64,
    /// The implant's own shape (a catalogue entry), which a solid implant settles towards;
    /// `None`: it rests in the shape of the inflated pocket.
    pub shape: Option<ImplantShape>,
    /// The faces to cut, as a facet set of the mesh names them, instead of the footprint's
    /// ellipse; the footprint is then measured on the cut ([`Footprint::of_cut`]).
    pub faces: Option<Vec<[usize; 3]>>,
}

/// Sub-glandular pockets under both breasts of a torso phantom (`left` and `right`, the
/// footprint 0.8 of the base radius), each for an implant of `volume_ml`.
pub fn phantom_pockets(g: &TorsoGeometry, volume_ml: f64) -> Vec<PocketPlan> {
    [("left", true), ("right", false)]
        .into_iter()
        .map(|(name, left)| PocketPlan {
            name: name.into(),
            lower: "chestwall".into(),
            upper: "breast".into(),
            footprint: Footprint::under_phantom_breast(g, left, 0.8),
            volume_ml,
            shape: None,
            faces: None,
        })
        .collect()
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ImplantError {
    #[error("pocket '{name}': {source}")]
    Pocket {
        name: String,
        #[source]
        source: PocketError,
    },
    #[error("pocket '{name}': its volume {volume_ml} mL is not a volume (above 0, finite)")]
    Volume { name: String, volume_ml: f64 },
    #[error("pockets '{0}' and '{1}' overlap")]
    Overlap(String, String),
}

impl ImplantError {
    /// The pocket the error concerns.
    pub fn pocket(&self) -> &str {
        match self {
            ImplantError::Pocket { name, .. } | ImplantError::Volume { name, .. } => name,
            ImplantError::Overlap(a, _) => a,
        }
    }
}

/// Cuts each planned pocket into `mesh` (before a model is built on it) and returns them, in
/// plan order; a pocket cut along named faces gets the footprint of its cut.
pub fn open_pockets(
    mesh: &mut Mesh,
    plans: &mut [PocketPlan],
) -> Result<Vec<Pocket>, ImplantError> {
    let mut out: Vec<Pocket> = Vec::with_capacity(plans.len());
    for i in 0..plans.len() {
        let p = &plans[i];
        if !(p.volume_ml.is_finite() && p.volume_ml > 0.0) {
            return Err(ImplantError::Volume {
                name: p.name.clone(),
                volume_ml: p.volume_ml,
            });
        }
        let faces: Option<HashSet<[usize; 3]>> = p.faces.as_ref().map(|f| {
            f.iter()
                .map(|t| {
                    let mut k = *t;
                    k.sort_unstable();
                    k
                })
                .collect()
        });
        let pocket = open_pocket(mesh, &p.lower, &p.upper, |key, c| match &faces {
            Some(set) => set.contains(key),
            None => p.footprint.contains(c),
        })
        .map_err(|source| ImplantError::Pocket {
            name: p.name.clone(),
            source,
        })?;
        // a second cut over the same faces finds them already split and so empty; one over
        // part of them shares rim nodes with the first only
        for (q, other) in plans.iter().zip(&out) {
            if pocket
                .split
                .iter()
                .any(|(n, _)| other.split.iter().any(|(m, _)| m == n))
            {
                return Err(ImplantError::Overlap(q.name.clone(), p.name.clone()));
            }
        }
        if faces.is_some() {
            if let Some(f) = Footprint::of_cut(mesh, &pocket) {
                plans[i].footprint = f;
            }
        }
        out.push(pocket);
    }
    Ok(out)
}

/// What goes into the opened pockets (seed 003 §2.3).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Fill {
    /// Nothing: each pocket held open at its implant's volume by its pressure (Ω₁).
    Empty,
    /// A silicone gel of bulk modulus `K`, kPa: the volume gives way under the pressure,
    /// `V = V_t (1 − p / K)` (the cavity's compliance `V_t / K`).
    Gel { bulk_modulus_kpa: f64 },
    /// A solid implant meshed in each inflated pocket (`layers` layers of tets between its
    /// walls), tied to them and stress-free there; then the pockets' pressure is released
    /// and the breast and the implants settle together (Ω₁ → Ω₂).
    Solid { material: Material, layers: usize },
}

/// The cavities of opened pockets, each inflated from empty to its implant's volume (with a
/// gel fill, through the gel's compliance).
pub fn pocket_cavities(
    mesh: &Mesh,
    plans: &[PocketPlan],
    pockets: &[Pocket],
    fill: &Fill,
) -> Vec<Cavity> {
    plans
        .iter()
        .zip(pockets)
        .map(|(p, k)| {
            let mut c = Cavity::closed(&p.name, k.wall.clone(), &mesh.nodes, 1000.0 * p.volume_ml);
            if let Fill::Gel { bulk_modulus_kpa } = fill {
                c.compliance_mm3_per_kpa = c.target_mm3 / bulk_modulus_kpa;
            }
            c
        })
        .collect()
}

/// A pocket at one converged increment.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, schemars::JsonSchema)]
pub struct PressureVolume {
    /// Load fraction.
    pub t: f64,
    pub volume_ml: f64,
    pub pressure_kpa: f64,
}

/// What one pocket reached: its pressure, its volume against the target, and the pressure
/// against the volume on the way.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct PocketResult {
    pub name: String,
    /// The pressure that holds the implant's volume, kPa.
    pub pressure_kpa: f64,
    pub volume_ml: f64,
    pub target_ml: f64,
    /// `(volume - target) / target`.
    pub volume_error: f64,
    /// Nodes copied to open the pocket.
    pub split_nodes: usize,
    /// Wall triangles (both sides).
    pub wall_triangles: usize,
    pub curve: Vec<PressureVolume>,
}

/// The `implant` job's report: each pocket; each solid implant set into it; the solve of the
/// final shape (the inflation, or with solid implants the settling after it, whose report the
/// inflation's precedes); and the prediction against the patient's surface after surgery
/// when one was given.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct ImplantReport {
    pub pockets: Vec<PocketResult>,
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub implants: Vec<ImplantResult>,
    pub solve: super::StaticReport,
    /// The inflation of the pockets (Ω₁), when solid implants then settled in them.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub inflation: Option<super::StaticReport>,
    pub post_op: Option<PostOpReport>,
}

/// A solid implant set into its inflated pocket, after the pocket's pressure was released.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct ImplantResult {
    pub name: String,
    pub tets: usize,
    /// Nodes of its own (its surface's are the pocket's).
    pub nodes: usize,
    /// Its volume where it was set in (the inflated pocket's), mL.
    pub placed_volume_ml: f64,
    /// Its volume once settled, mL.
    pub volume_ml: f64,
    /// Its mean pressure once settled, volume-weighted (what holds the pocket open), kPa.
    pub mean_pressure_kpa: f64,
    /// How far the pocket's wall moved as it settled: largest and RMS over its nodes, mm.
    pub settle_max_mm: f64,
    pub settle_rms_mm: f64,
    /// Its height once settled along the footprint's normal, from the footprint's centre on the
    /// chest to the implant's highest point, mm (against a catalogue entry's projection).
    pub projection_mm: f64,
    /// The implant's own shape, when it was given by its dimensions.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shape: Option<ImplantShape>,
}

/// The prediction against the patient's surface after surgery (seed 003 §2.5): the scan
/// aligned on the chest wall, each breast's distance to it (Eq. 3) and the landmark table.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct PostOpReport {
    pub comparison: SurfaceComparison,
    pub landmarks: Vec<LandmarkDistance>,
    /// Mean and RMS of the landmark distances, mm.
    pub landmark_mean_mm: f64,
    pub landmark_rms_mm: f64,
}

/// What the patient looked like after surgery: the surface (any frame), landmarks measured
/// on it in the same frame, and the nodes to align on (default: the skin off the breasts).
pub struct PostOp<'a> {
    pub surface: &'a Surface,
    pub landmarks: &'a [(String, [f64; 3])],
    pub align_nodes: Option<&'a [usize]>,
}

/// Compares the inflated prediction `outcome` with `post`: aligns the scan on the
/// chest-wall skin (or `align_nodes`), measures each pocket's breast skin (the skin nodes of
/// the pockets' upper regions, each given to the pocket whose footprint centre is nearest)
/// and the landmarks the prediction reports.
pub fn compare_post_op(
    outcome: &StaticOutcome,
    plans: &[PocketPlan],
    pockets: &[Pocket],
    post: &PostOp,
) -> Result<PostOpReport, TargetSurfaceError> {
    let mesh = &outcome.model.mesh;
    let u = &outcome.solution.displacement;
    let x: Vec<[f64; 3]> = mesh
        .nodes
        .iter()
        .zip(u)
        .map(|(p, d)| [p[0] + d[0], p[1] + d[1], p[2] + d[2]])
        .collect();
    let sorted = |f: [usize; 3]| {
        let mut k = f;
        k.sort_unstable();
        k
    };
    let wall: HashSet<[usize; 3]> = pockets
        .iter()
        .flat_map(|p| p.wall.iter().map(|&f| sorted(f)))
        .collect();
    let skin: BTreeSet<usize> = boundary_faces(mesh)
        .iter()
        .filter(|f| !wall.contains(&sorted(f.nodes)))
        .flat_map(|f| f.nodes)
        .collect();
    let upper: HashSet<usize> = plans
        .iter()
        .filter_map(|p| mesh.regions.iter().position(|r| *r == p.upper))
        .collect();
    let mut on_upper = vec![false; mesh.n_nodes()];
    for (e, t) in mesh.tets.iter().enumerate() {
        if upper.contains(&mesh.tet_region[e]) {
            for &n in t {
                on_upper[n] = true;
            }
        }
    }
    let points: Vec<[f64; 3]> = match post.align_nodes {
        Some(nodes) => nodes.iter().filter_map(|&n| x.get(n).copied()).collect(),
        None => skin
            .iter()
            .filter(|&&n| !on_upper[n])
            .map(|&n| x[n])
            .collect(),
    };
    let alignment = align(&points, post.surface)?;
    let mut groups: Vec<(String, Vec<usize>)> =
        plans.iter().map(|p| (p.name.clone(), Vec::new())).collect();
    for &n in skin.iter().filter(|&&n| on_upper[n]) {
        let d = |p: &PocketPlan| {
            (Vector3::from(mesh.nodes[n]) - Vector3::from(p.footprint.centre_mm)).norm()
        };
        if let Some(k) = (0..plans.len()).min_by(|&a, &b| d(&plans[a]).total_cmp(&d(&plans[b]))) {
            groups[k].1.push(n);
        }
    }
    let comparison = compare(&x, &groups, post.surface, alignment.clone())?;
    let predicted: Vec<(String, [f64; 3])> = outcome
        .report
        .landmarks
        .iter()
        .map(|(name, l)| (name.clone(), l.final_mm))
        .collect();
    let (landmarks, landmark_mean_mm, landmark_rms_mm) =
        landmark_table(&predicted, post.landmarks, &alignment);
    Ok(PostOpReport {
        comparison,
        landmarks,
        landmark_mean_mm,
        landmark_rms_mm,
    })
}

/// Records each cavity's pressure and volume at every converged increment.
struct PocketRecorder<'a> {
    inner: &'a dyn Observer,
    cavities: Vec<Cavity>,
    nodes: Vec<[f64; 3]>,
    n_cavities: usize,
    history: Mutex<Vec<Vec<PressureVolume>>>,
}

impl Observer for PocketRecorder<'_> {
    fn progress(&self, p: &Progress) {
        self.inner.progress(p)
    }
    fn increment_converged(&self, t: f64, state: &[f64]) {
        let first = state.len().saturating_sub(self.n_cavities);
        let at = |n: usize| current_position(&self.nodes, state, n);
        if let Ok(mut h) = self.history.lock() {
            for (i, c) in self.cavities.iter().enumerate() {
                h[i].push(PressureVolume {
                    t,
                    volume_ml: c.volume(at) / 1000.0,
                    pressure_kpa: state.get(first + i).copied().unwrap_or(f64::NAN),
                });
            }
        }
        self.inner.increment_converged(t, state)
    }
    fn cancelled(&self) -> bool {
        self.inner.cancelled()
    }
}

/// The pockets as planned and as cut into the mesh, in the same order.
#[derive(Debug, Clone, Copy)]
pub struct Planned<'a> {
    pub plans: &'a [PocketPlan],
    pub pockets: &'a [Pocket],
}

/// An implant job's outcome: each pocket, each solid implant, the inflation's report when
/// solid implants settled after it, and the final state.
pub struct ImplantRun {
    pub pockets: Vec<PocketResult>,
    pub implants: Vec<ImplantResult>,
    pub inflation: Option<super::StaticReport>,
    pub outcome: StaticOutcome,
}

/// Solves `model` (whose cavities are the pockets, last): inflates them and, for a solid
/// fill, sets the implants in and lets them settle ([`place_implants`]); reports each pocket
/// and implant. The progress runs over both solves.
pub fn run_implant(
    model: Model,
    planned: Planned,
    fill: &Fill,
    settings: &PostureSettings,
    warnings: Vec<String>,
    start: Instant,
    observer: &dyn Observer,
) -> Result<ImplantRun, ImplantRunError> {
    let Planned { pockets, .. } = planned;
    let share = Share::new(
        observer,
        if matches!(fill, Fill::Solid { .. }) {
            2
        } else {
            1
        },
    );
    let recorder = PocketRecorder {
        inner: &share,
        cavities: model.cavities.clone(),
        nodes: model.mesh.nodes.clone(),
        n_cavities: model.cavities.len(),
        history: Mutex::new(vec![Vec::new(); model.cavities.len()]),
    };
    let inflated = run_static(model, settings, warnings, start, &recorder)
        .map_err(ImplantRunError::Inflate)?;
    let history = recorder.history.into_inner().unwrap_or_default();
    let results = inflated
        .solution
        .cavities
        .iter()
        .zip(pockets)
        .zip(history)
        .map(|((s, k), curve)| PocketResult {
            name: s.name.clone(),
            pressure_kpa: s.pressure_kpa,
            volume_ml: s.volume_mm3 / 1000.0,
            target_ml: s.target_mm3 / 1000.0,
            volume_error: (s.volume_mm3 - s.target_mm3) / s.target_mm3,
            split_nodes: k.split.len(),
            wall_triangles: k.wall.len(),
            curve,
        })
        .collect();
    let Fill::Solid { material, layers } = *fill else {
        return Ok(ImplantRun {
            pockets: results,
            implants: Vec::new(),
            inflation: None,
            outcome: inflated,
        });
    };
    share.finish_one();
    let (implants, mut outcome) = place_implants(
        &inflated, planned, material, layers, settings, start, &share,
    )?;
    let mut warnings = inflated.report.warnings.clone();
    warnings.append(&mut outcome.report.warnings);
    outcome.report.warnings = warnings;
    Ok(ImplantRun {
        pockets: results,
        implants,
        inflation: Some(inflated.report),
        outcome,
    })
}

/// Why an implant job's solve stopped: a solve, or a solid implant that could not be set in.
#[derive(Debug, thiserror::Error)]
pub enum ImplantRunError {
    #[error("implant '{name}': {source}")]
    Fill {
        name: String,
        #[source]
        source: FillError,
    },
    /// The inflation of the pockets failed.
    #[error("inflating the pockets: {0}")]
    Inflate(SolveError),
    /// The solid implants' settling failed.
    #[error("the implants settling: {0}")]
    Settle(SolveError),
}

impl ImplantRunError {
    /// The solve's error, whichever stage.
    pub fn solve(&self) -> Option<&SolveError> {
        match self {
            ImplantRunError::Inflate(e) | ImplantRunError::Settle(e) => Some(e),
            ImplantRunError::Fill { .. } => None,
        }
    }
}

/// The region the solid implants take.
pub const IMPLANT_REGION: &str = "implant";

/// Seed 003's Ω₁ → Ω₂: meshes a solid implant of `material` in every pocket of `inflated`
/// (`layers` layers of tets between its walls, stress-free at Ω₁ and tied to them), replaces
/// each pocket's volume constraint by the follower pressure it held, `p₁ (1 − t)`, holds every
/// other load at its full value, and solves from Ω₁ while the pressure is released: the
/// implants then carry the pockets open. Returns each implant and the settled outcome
/// (displacements from the reference before surgery; an implant's own nodes from where they
/// were set in).
pub fn place_implants(
    inflated: &StaticOutcome,
    planned: Planned,
    material: Material,
    layers: usize,
    settings: &PostureSettings,
    start: Instant,
    observer: &dyn Observer,
) -> Result<(Vec<ImplantResult>, StaticOutcome), ImplantRunError> {
    let Planned { plans, pockets } = planned;
    let (model, initial, fills) = implant_model(inflated, planned, material, layers)?;
    let outcome = run_static_from(model, Some(&initial), settings, Vec::new(), start, observer)
        .map_err(ImplantRunError::Settle)?;
    Ok((
        implant_results(inflated, plans, pockets, &fills, &outcome),
        outcome,
    ))
}

/// The settling model of [`place_implants`], the state to start it from (Ω₁) and each fill.
pub fn implant_model(
    inflated: &StaticOutcome,
    Planned { plans, pockets }: Planned,
    material: Material,
    layers: usize,
) -> Result<(Model, Vec<f64>, Vec<PocketFill>), ImplantRunError> {
    let old = &inflated.model;
    let mut model = old.clone();
    let mut u = inflated.solution.displacement.clone();
    let mut fills = Vec::with_capacity(pockets.len());
    for ((cavity, pocket), plan) in old.cavities.iter().zip(pockets).zip(plans) {
        let layers = match layers {
            0 => layers_for(&model.mesh, pocket, &u),
            n => n,
        };
        let fill =
            fill_pocket(&mut model.mesh, pocket, &u, layers, IMPLANT_REGION).map_err(|source| {
                ImplantRunError::Fill {
                    name: cavity.name.clone(),
                    source,
                }
            })?;
        u.resize(model.mesh.n_nodes(), [0.0; 3]);
        let mut placement =
            Placement::built(&cavity.name, fill.tets.clone(), fill.shift_mm.clone());
        if let Some(shape) = &plan.shape {
            placement.rest_shift_mm =
                Some(rest_shifts(&model.mesh, pocket, &fill, &u, plan, shape));
        }
        model.placements.push(placement);
        fills.push(fill);
    }
    if model.materials.len() < model.mesh.regions.len() {
        model.materials.push(material);
    }
    // the loads that brought Ω₁ are held; the pockets' pressure goes
    model.hold_loads();
    for (cavity, state) in old.cavities.iter().zip(&inflated.solution.cavities) {
        model.pressures.push(Pressure {
            name: format!("{} pocket", cavity.name),
            facets: cavity.facets.clone(),
            pressure_kpa: state.pressure_kpa,
            curve: LoadCurve {
                points: vec![[0.0, 1.0], [1.0, 0.0]],
            },
        });
    }
    model.cavities.clear();
    // Ω₁: the inflated displacements and the tissue's pressures (numbered as before: the
    // implants' tets come after the tissue's), the implants' nodes and pressures at rest
    let (before, after) = (DofMap::new(old), DofMap::new(&model));
    let mut x = vec![0.0; after.n_dofs];
    let state = &inflated.solution.state;
    for n in 0..before.n_nodes {
        for k in 0..3 {
            x[3 * n + k] = state.get(3 * n + k).copied().unwrap_or(0.0);
        }
    }
    for q in 0..before.pressure_node.len() {
        x[after.pressure_dof(q)] = state.get(before.pressure_dof(q)).copied().unwrap_or(0.0);
    }
    Ok((model, x, fills))
}

/// Each filling tet's corners in the implant's own shape (the dome of Eq. 1 of
/// [`crate::implant_shape`] standing on the pocket's lower wall at Ω₁, its columns along
/// the footprint's normal), as shifts from their reference positions. A column where the dome
/// has no height keeps a fifth of its depth at Ω₁, so that no tet of the rest shape is flat.
fn rest_shifts(
    mesh: &Mesh,
    pocket: &Pocket,
    fill: &PocketFill,
    u: &[[f64; 3]],
    plan: &PocketPlan,
    shape: &ImplantShape,
) -> Vec<[[f64; 3]; 4]> {
    let Some([n, a, b]) = plan.footprint.frame() else {
        return fill.shift_mm.clone();
    };
    let c = Vector3::from(plan.footprint.centre_mm);
    let at = |m: usize| Vector3::from(mesh.nodes[m]) + Vector3::from(u[m]);
    let layers = fill.layers.max(1) as f64;
    // each column's base (its lower wall node at Ω₁) and height in the rest shape
    let top: HashMap<usize, usize> = pocket.split.iter().copied().collect();
    let column = |m: usize| -> (Vector3<f64>, f64) {
        let base = at(m);
        let d = base - c;
        let depth = top.get(&m).map_or(0.0, |&t| (at(t) - base).norm());
        (base, shape.height_at(d.dot(&a), d.dot(&b)).max(0.2 * depth))
    };
    // each column once: a surface's height is a cast through all its triangles
    let columns: HashMap<usize, (Vector3<f64>, f64)> = pocket
        .split
        .iter()
        .map(|&(m, _)| m)
        .chain(fill.levels.iter().map(|&(m, _)| m))
        .map(|m| (m, column(m)))
        .collect();
    // where every node of the filling rests: a lower node stays, a copy tops its column, a
    // new node sits at its level; the heights scaled so that the rest shape holds the
    // implant's volume on this mesh (the volume is linear in the heights over a flat base:
    // two passes reach it on a curved one)
    let place = |scale: f64| -> HashMap<usize, Vector3<f64>> {
        let mut rest: HashMap<usize, Vector3<f64>> = HashMap::new();
        for &(m, t) in &pocket.split {
            let (base, h) = columns[&m];
            rest.insert(m, base);
            rest.insert(t, base + n * (scale * h));
        }
        for (&node, &(m, k)) in fill.nodes.iter().zip(&fill.levels) {
            let (base, h) = columns[&m];
            rest.insert(node, base + n * (scale * h * k as f64 / layers));
        }
        rest
    };
    let volume = |rest: &HashMap<usize, Vector3<f64>>| -> f64 {
        fill.tets
            .iter()
            .map(|&e| {
                let [p, q, r, w] =
                    mesh.tets[e].map(|m| rest.get(&m).copied().unwrap_or_else(|| at(m)).into());
                signed_volume(p, q, r, w)
            })
            .sum()
    };
    let mut scale = 1.0;
    for _ in 0..3 {
        let v = volume(&place(scale));
        if v > 0.0 {
            scale *= 1000.0 * plan.volume_ml / v;
        }
    }
    let rest = place(scale);
    fill.tets
        .iter()
        .map(|&e| {
            mesh.tets[e].map(|m| {
                let y = rest.get(&m).copied().unwrap_or_else(|| at(m));
                (y - Vector3::from(mesh.nodes[m])).into()
            })
        })
        .collect()
}

fn implant_results(
    inflated: &StaticOutcome,
    plans: &[PocketPlan],
    pockets: &[Pocket],
    fills: &[PocketFill],
    settled: &StaticOutcome,
) -> Vec<ImplantResult> {
    let mesh = &settled.model.mesh;
    let (u1, u2) = (
        &inflated.solution.displacement,
        &settled.solution.displacement,
    );
    let x = |n: usize| Vector3::from(mesh.nodes[n]) + Vector3::from(u2[n]);
    inflated
        .model
        .cavities
        .iter()
        .zip(pockets)
        .zip(fills)
        .zip(plans)
        .map(|(((cavity, pocket), fill), plan)| {
            let (mut volume, mut pv) = (0.0, 0.0);
            for &e in &fill.tets {
                let [a, b, c, d] = mesh.tets[e].map(|n| x(n).into());
                let v = signed_volume(a, b, c, d);
                let s = settled.fields.cauchy_kpa[e];
                volume += v;
                pv -= v * (s[0] + s[1] + s[2]) / 3.0;
            }
            let wall: BTreeSet<usize> = pocket.wall.iter().flatten().copied().collect();
            let moved: Vec<f64> = wall
                .iter()
                .map(|&n| (Vector3::from(u2[n]) - Vector3::from(u1[n])).norm())
                .collect();
            let normal = plan.footprint.frame().map_or(Vector3::z(), |[n, _, _]| n);
            let height = |n: usize| x(n).dot(&normal);
            let base = Vector3::from(plan.footprint.centre_mm).dot(&normal);
            let top = wall
                .iter()
                .copied()
                .chain(fill.nodes.iter().copied())
                .map(height)
                .fold(f64::NEG_INFINITY, f64::max);
            ImplantResult {
                name: cavity.name.clone(),
                projection_mm: top - base,
                shape: plan.shape.clone(),
                tets: fill.tets.len(),
                nodes: fill.nodes.len(),
                placed_volume_ml: fill.volume_mm3 / 1000.0,
                volume_ml: volume / 1000.0,
                mean_pressure_kpa: pv / volume,
                settle_max_mm: moved.iter().copied().fold(0.0, f64::max),
                settle_rms_mm: (moved.iter().map(|m| m * m).sum::<f64>()
                    / moved.len().max(1) as f64)
                    .sqrt(),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_footprint_holds_its_ellipse_and_depth() {
        let f = Footprint {
            centre_mm: [0.0, 0.0, 100.0],
            normal: [0.0, 0.0, 2.0],
            radii_mm: [30.0, 20.0],
            depth_mm: 5.0,
        };
        // u = n x y = -x, v = n x u = -y: the semi-axes along x then y
        assert!(f.contains([29.0, 0.0, 100.0]));
        assert!(!f.contains([31.0, 0.0, 100.0]));
        assert!(f.contains([0.0, -19.0, 103.0]));
        assert!(!f.contains([0.0, 21.0, 100.0]));
        assert!(!f.contains([0.0, 0.0, 106.0]));
        let bad = Footprint {
            normal: [0.0; 3],
            ..f
        };
        assert!(!bad.contains([0.0, 0.0, 100.0]));
    }
}
