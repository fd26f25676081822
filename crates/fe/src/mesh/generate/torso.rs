//! A parametric two-breast torso phantom: the soft tissue in front of a rigid rib cage, a
//! chest-wall layer (region `chestwall`, 23 mm thick, McLean et al. via seed 000) covering the
//! front of the torso and two breasts on it (region `breast`).
//!
//! Axes (seed 000): x medial–lateral (+ = the subject's left), y superior–inferior (+ up),
//! z anterior–posterior (+ front). Origin: on the torso axis at the height of the breast-base
//! centres of the non-ptotic body. Lengths in mm.
//!
//! # Shape
//!
//! * **Skin of the chest**: the elliptic cylinder `x = W sin(theta)`, `z = D cos(theta)` with
//!   half-width `W = band_cm * 10 / (2 pi) * 1.25` and `D = 0.7 W`, parametrised by its arc
//!   length `s` from the front midline (`s(theta) = int_0^theta sqrt(W^2 cos^2 + D^2 sin^2)`),
//!   so `(s, y)` are isometric (developable) coordinates of the skin.
//! * **Chest wall**: the points `skin(s, y) - t n(s)`, `0 <= t <= T = 23`, `|s| <= S`,
//!   `y_bottom <= y <= y_top` (`n` = outward unit normal). The inner surface (the inward
//!   offset of the ellipse, the rib cage) is the node/facet set `posterior`; the three cut
//!   planes `|s| = S`, `y = y_bottom`, `y = y_top` form the facet set `cut` (free surfaces).
//! * **Breasts**: over the geodesic disk `(s - s_c)^2 + (y - y_c)^2 <= R^2` of the skin, the
//!   half-spheroid `h <= H sqrt(1 - rho^2 / R^2)` measured along the skin normal `n(s)`, then
//!   sheared down along y by `sag (h / H)^2` (ptosis). The right breast is the mirror image
//!   (`s -> -s`). The shear has unit Jacobian and the offset map has Jacobian `1 + kappa h`, so
//!   the exact volumes are
//!   `V_chest = 2 (y_top - y_bottom) (T S - T^2/2 phi(S))` with `phi` the turning angle of the
//!   normal from the midline to `s = S`, and per breast
//!   `V_breast = int int_disk (h + kappa(s) h^2 / 2) ds dy` (`kappa` = curvature of the skin
//!   ellipse). The tests evaluate both by independent quadrature.
//!
//! Cup volumes (per breast): A 250, B 350, C 450, D 600, E 750 mL ([`CUP_VOLUMES_ML`]). The
//! projection is `H0 = 0.8 R0`; `R0` starts from the flat-base half-spheroid
//! `2/3 pi R0^2 H0 = V` and is then scaled until the exact volume on the curved chest
//! ([`TorsoGeometry::breast_volume`]) equals `V`. Ptosis `p` elongates the breast at constant
//! volume, `H = H0 (1 + 0.3 p)`, `R = R0 / sqrt(1 + 0.3 p)`, lowers the base centre by
//! `0.2 R0 p` and drops the apex by `sag = 0.4 p H` (the shear tilts the breast downward).
//! Breast centres sit at `x = +-0.3 * 2W` on the chest (at least `1.2 R` of arc from the
//! midline).
//!
//! # Mesh
//!
//! Multi-block structured hexahedra split into six Kuhn tets each ([`structured_block`]):
//!
//! * The chest skin `(s, y)` of the left half (`s >= 0`) is a tensor grid of up to 3 x 3
//!   rectangles whose centre rectangle is a square patch `[s_c +- P] x [y_c +- P]` around the
//!   breast. The patch is an O-grid: an inner square (half-size `c R`, `c = 0.5`, its sides
//!   bulged half-way towards the circle of radius `c R`), a ring from the square
//!   to the breast rim circle and a ring from the circle out to the patch square. Every
//!   rectangle and patch block is extruded through the thickness (`nt` layers).
//! * The breast is a multi-block O-grid half-ball (a core box on the inner square, four side
//!   blocks on the first ring and a top block, cube-sphere fashion with equiangular
//!   projection), mapped onto the sheared half-spheroid; its base conforms with the patch.
//!   So no element thickness goes to zero at the breast rim: skin and chest meet at a right
//!   angle there.
//! * The right half is the exact mirror of the left half (node x negated), so both nipples
//!   are mirror images; the two halves share the midline plane `s = 0`.
//!
//! All blocks keep the index orientation of shared faces (radial index outward, tangential
//! indices increasing with +s/+y resp. the reference x/y, thickness index outward), so the
//! Kuhn split is conforming; coincident nodes are merged. The patch size `P` and the cell
//! counts depend on `edge_mm`, the shape does not. Every patch side has `m` cells with
//! `2P / m <= 1.25 edge_mm`, but at least 10, so the breast keeps at least 40 cells around the
//! rim and its faceting deficit of the volume stays near 1 % even at 30 mm (the breasts of a
//! 20 or 30 mm mesh are finer than `edge_mm`; the inner square cells are the smallest).
//!
//! Named sets: node sets `posterior`, `skin`, `nipple_left`, `nipple_right` (one node each,
//! the apex); facet sets `skin`, `posterior`, `cut` (outward); landmarks `L1`, `T7`, `LPSIS`,
//! `RPSIS`, `clavicle`, `sternum`, `upper_pole_*`, `lower_pole_*`, `medial_*`, `lateral_*`
//! (`*` = `left`, `right`).

use super::structured_block;
use crate::mesh::{boundary_faces, Mesh};
use std::collections::HashMap;
use std::f64::consts::{FRAC_PI_4, PI};

/// Per-breast volume (mL) of each cup letter (the exact volume of the shape).
pub const CUP_VOLUMES_ML: [(char, f64); 5] = [
    ('A', 250.0),
    ('B', 350.0),
    ('C', 450.0),
    ('D', 600.0),
    ('E', 750.0),
];

/// Chest-wall soft-tissue thickness, mm (seed 000: 2.3 cm).
const CHEST_WALL_MM: f64 = 23.0;

/// 8-point Gauss–Legendre nodes (positive half) and weights on [-1, 1].
const GL_X: [f64; 4] = [
    0.183_434_642_495_649_8,
    0.525_532_409_916_329,
    0.796_666_477_413_626_7,
    0.960_289_856_497_536_3,
];
const GL_W: [f64; 4] = [
    0.362_683_783_378_362,
    0.313_706_645_877_887_3,
    0.222_381_034_453_374_5,
    0.101_228_536_290_376_3,
];

/// Parameters of the two-breast torso phantom.
#[derive(Debug, Clone, PartialEq)]
pub struct TorsoPhantom {
    /// Underbust band circumference, cm (65..=100).
    pub band_cm: f64,
    /// Cup letter 'A'..='E'.
    pub cup: char,
    /// Ptosis 0..=1: lowers and elongates the breasts.
    pub ptosis: f64,
    /// Target element edge length, mm (2.5..=40; 10, 20 and 30 are the tested sizes).
    pub edge_mm: f64,
}

impl Default for TorsoPhantom {
    fn default() -> Self {
        Self {
            band_cm: 80.0,
            cup: 'C',
            ptosis: 0.3,
            edge_mm: 20.0,
        }
    }
}

/// An out-of-range [`TorsoPhantom`] field.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("invalid torso phantom parameter `{field}`: {reason}")]
pub struct PhantomError {
    /// Name of the offending field (`band_cm`, `cup`, `ptosis`, `edge_mm`, `rim_cells`).
    pub field: &'static str,
    pub reason: String,
}

impl TorsoPhantom {
    /// Checks every field's range.
    pub fn validate(&self) -> Result<(), PhantomError> {
        let bad = |field, reason: String| Err(PhantomError { field, reason });
        if !(self.band_cm.is_finite() && (65.0..=100.0).contains(&self.band_cm)) {
            return bad("band_cm", format!("{} is not in 65..=100", self.band_cm));
        }
        if !CUP_VOLUMES_ML.iter().any(|(c, _)| *c == self.cup) {
            return bad("cup", format!("{:?} is not one of 'A'..='E'", self.cup));
        }
        if !(self.ptosis.is_finite() && (0.0..=1.0).contains(&self.ptosis)) {
            return bad("ptosis", format!("{} is not in 0..=1", self.ptosis));
        }
        if !(self.edge_mm.is_finite() && (2.5..=40.0).contains(&self.edge_mm)) {
            return bad("edge_mm", format!("{} is not in 2.5..=40", self.edge_mm));
        }
        Ok(())
    }

    /// The shape defined by these parameters (independent of `edge_mm`).
    pub fn geometry(&self) -> Result<TorsoGeometry, PhantomError> {
        self.validate()?;
        Ok(TorsoGeometry::new(self))
    }

    /// The mesh, or the validation error.
    pub fn mesh(&self) -> Result<Mesh, PhantomError> {
        let g = self.geometry()?;
        Ok(build(&g, self.edge_mm, M_MIN))
    }

    /// A deliberately coarse mesh for fast tests and twin experiments: `rim_cells`
    /// (4..=10, rounded down to even) cells along each side of the breast patch instead of
    /// the regular mesh's at least 10, so the breast volume misses by a few percent
    /// (faceting).
    pub fn coarse_mesh(&self, rim_cells: usize) -> Result<Mesh, PhantomError> {
        if !(4..=M_MIN).contains(&rim_cells) {
            return Err(PhantomError {
                field: "rim_cells",
                reason: format!("{rim_cells} is not in 4..={M_MIN}"),
            });
        }
        let g = self.geometry()?;
        Ok(build(&g, self.edge_mm, rim_cells & !1))
    }
}

/// The two-breast torso phantom (see the module docs).
///
/// # Panics
/// If `p` is out of range ([`TorsoPhantom::validate`]); use [`TorsoPhantom::mesh`] for a
/// `Result`.
pub fn torso_phantom(p: &TorsoPhantom) -> Mesh {
    match p.mesh() {
        Ok(m) => m,
        Err(e) => panic!("{e}"),
    }
}

/// The analytic shape of the phantom (see the module docs for the defining functions).
#[derive(Debug, Clone, PartialEq)]
pub struct TorsoGeometry {
    /// Skin ellipse semi-axes `W` (x) and `D` (z), mm.
    pub half_width: f64,
    pub half_depth: f64,
    /// Chest-wall thickness `T`, mm.
    pub thickness: f64,
    /// The chest wall covers the skin arc lengths `|s| <= S` from the front midline, mm.
    pub arc_extent: f64,
    /// Bottom and top cut planes of the chest wall, mm.
    pub y_bottom: f64,
    pub y_top: f64,
    /// Arc length `s_c` (left breast at `+s_c`, right at `-s_c`) and height `y_c` of the
    /// breast-base centres, mm.
    pub breast_arc: f64,
    pub breast_y: f64,
    /// Breast base radius `R` (geodesic, on the skin) and projection `H`, mm.
    pub base_radius: f64,
    pub projection: f64,
    /// Downward shift of the apex by the ptosis shear, mm (`sag (h / H)^2` at height `h`).
    pub sag: f64,
    /// Nominal (flat-base) volume of one breast, mL.
    pub nominal_volume_ml: f64,
}

impl TorsoGeometry {
    fn new(p: &TorsoPhantom) -> Self {
        let w = p.band_cm * 10.0 / (2.0 * PI) * 1.25;
        let vol = CUP_VOLUMES_ML
            .iter()
            .find(|(c, _)| *c == p.cup)
            .map(|(_, v)| *v)
            .unwrap_or(450.0);
        // Flat-base size first, then scale the breast until the exact volume on the curved
        // chest equals the nominal one.
        let mut r0 = (vol * 1000.0 / (2.0 / 3.0 * PI * 0.8)).cbrt();
        let mut g = Self::with_r0(w, r0, p.ptosis, vol);
        for _ in 0..30 {
            let f = (vol * 1000.0 / g.breast_volume()).cbrt();
            r0 *= f;
            g = Self::with_r0(w, r0, p.ptosis, vol);
            if (f - 1.0).abs() < 1e-12 {
                break;
            }
        }
        g
    }

    /// The shape for torso half-width `w` and flat-base breast radius `r0`.
    fn with_r0(w: f64, r0: f64, ptosis: f64, vol: f64) -> Self {
        let elong = 1.0 + 0.3 * ptosis;
        let h = 0.8 * r0 * elong;
        let r = r0 / elong.sqrt();
        let mut g = Self {
            half_width: w,
            half_depth: 0.7 * w,
            thickness: CHEST_WALL_MM,
            arc_extent: 0.0,
            y_bottom: 0.0,
            y_top: 0.0,
            breast_arc: 0.0,
            breast_y: -0.2 * r0 * ptosis,
            base_radius: r,
            projection: h,
            sag: 0.4 * ptosis * h,
            nominal_volume_ml: vol,
        };
        g.breast_arc = g.arc_length((0.6f64).asin()).max(1.2 * r);
        g.arc_extent = g
            .arc_length(100f64.to_radians())
            .max(g.breast_arc + 1.6 * r);
        g.y_bottom = g.breast_y - 2.0 * r;
        g.y_top = (1.25 * w).max(g.breast_y + 1.8 * r);
        g
    }

    /// Exact volume of one breast, mm^3: `int_disk (h + kappa h^2 / 2) ds dy`, the y integral
    /// in closed form, the s integral by Gauss–Legendre in `s = s_c + R sin(psi)`.
    pub fn breast_volume(&self) -> f64 {
        let (r, h) = (self.base_radius, self.projection);
        let panels = 16;
        let dpsi = PI / panels as f64;
        let mut sum = 0.0;
        for k in 0..panels {
            let mid = -0.5 * PI + (k as f64 + 0.5) * dpsi;
            for (x, wt) in GL_X.iter().zip(GL_W) {
                for psi in [mid - 0.5 * dpsi * x, mid + 0.5 * dpsi * x] {
                    let a = r * psi.cos();
                    let t = self.theta_at(self.breast_arc + r * psi.sin());
                    let kappa = self.half_width * self.half_depth / self.speed(t).powi(3);
                    let f = PI * h * a * a / (2.0 * r)
                        + kappa * (2.0 / 3.0) * (h * h / (r * r)) * a.powi(3);
                    sum += wt * f * a;
                }
            }
        }
        0.5 * dpsi * sum
    }

    /// `|d skin / d theta|` (also the norm of the unnormalised normal).
    fn speed(&self, theta: f64) -> f64 {
        let (sn, cs) = theta.sin_cos();
        (self.half_width * self.half_width * cs * cs + self.half_depth * self.half_depth * sn * sn)
            .sqrt()
    }

    /// Skin arc length from the front midline to the ellipse angle `theta`.
    pub fn arc_length(&self, theta: f64) -> f64 {
        let panels = 16;
        let h = theta / panels as f64;
        let mut sum = 0.0;
        for k in 0..panels {
            let mid = (k as f64 + 0.5) * h;
            for (x, wt) in GL_X.iter().zip(GL_W) {
                sum += wt * (self.speed(mid + 0.5 * h * x) + self.speed(mid - 0.5 * h * x));
            }
        }
        0.5 * h * sum
    }

    /// Ellipse angle at skin arc length `s` (Newton on [`Self::arc_length`]).
    pub fn theta_at(&self, s: f64) -> f64 {
        let mut t = s / self.half_width;
        for _ in 0..50 {
            let dt = (self.arc_length(t) - s) / self.speed(t);
            t -= dt;
            if dt.abs() < 1e-15 {
                break;
            }
        }
        t
    }

    /// Skin point and outward unit normal at `(s, y)`.
    fn skin_frame(&self, s: f64, y: f64) -> ([f64; 3], [f64; 3]) {
        let t = self.theta_at(s);
        let (sn, cs) = t.sin_cos();
        let sp = self.speed(t);
        (
            [self.half_width * sn, y, self.half_depth * cs],
            [self.half_depth * sn / sp, 0.0, self.half_width * cs / sp],
        )
    }

    /// Point of the chest wall at skin coordinates `(s, y)` and distance `depth` out from the
    /// rib cage (`0` = rib cage, `T` = skin).
    pub fn chest_point(&self, s: f64, y: f64, depth: f64) -> [f64; 3] {
        let (p, n) = self.skin_frame(s, y);
        let off = depth - self.thickness;
        [p[0] + off * n[0], p[1], p[2] + off * n[2]]
    }

    /// Point of the left breast for a point `q` of the unit half-ball (`|q| <= 1`,
    /// `q[2] >= 0`): `s = s_c + R q0`, `y = y_c + R q1 - sag q2^2`, height `H q2` along the
    /// skin normal. The right breast is the mirror image (x negated).
    pub fn breast_point(&self, q: [f64; 3]) -> [f64; 3] {
        let s = self.breast_arc + self.base_radius * q[0];
        let y = self.breast_y + self.base_radius * q[1] - self.sag * q[2] * q[2];
        let h = self.projection * q[2];
        let (p, n) = self.skin_frame(s, y);
        [p[0] + h * n[0], p[1], p[2] + h * n[2]]
    }

    /// The apex of the left breast (the left nipple).
    pub fn nipple_left(&self) -> [f64; 3] {
        self.breast_point([0.0, 0.0, 1.0])
    }
}

/// Minimum number of cells along a quarter of the breast rim (40 around it): keeps the
/// faceting deficit of the breast volume near 1 % at any edge length.
const M_MIN: usize = 10;
const CORE: f64 = 0.5;
const BULGE: f64 = 0.5;

const POST: u8 = 1;
const SKIN: u8 = 2;
const CUT: u8 = 4;
const NIP_L: u8 = 8;
const NIP_R: u8 = 16;

struct TBlock {
    nodes: Vec<[f64; 3]>,
    tets: Vec<[usize; 4]>,
    tags: Vec<u8>,
    region: usize,
}

const BREAST: usize = 0;
const CHEST: usize = 1;

fn tblock(
    n: [usize; 3],
    region: usize,
    map: impl Fn(f64, f64, f64) -> [f64; 3],
    tag: impl Fn(usize, usize, usize) -> u8,
) -> TBlock {
    let (nodes, tets) = structured_block(n[0], n[1], n[2], map);
    let mut tags = Vec::with_capacity(nodes.len());
    for k in 0..=n[2] {
        for j in 0..=n[1] {
            for i in 0..=n[0] {
                tags.push(tag(i, j, k));
            }
        }
    }
    TBlock {
        nodes,
        tets,
        tags,
        region,
    }
}

/// Equiangular projection of a point of the unit half-cube surface onto the unit sphere.
fn sphere(q: [f64; 3]) -> [f64; 3] {
    let w = q.map(|c| (FRAC_PI_4 * c).tan());
    let l = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
    w.map(|c| c / l)
}

/// The four O-grid sides: a point of the unit square boundary for tangential parameter `t`
/// (increasing with the reference x or y).
#[derive(Clone, Copy)]
enum Side {
    E,
    W,
    N,
    S,
}

impl Side {
    fn q(self, t: f64) -> [f64; 2] {
        let a = 2.0 * t - 1.0;
        match self {
            Side::E => [1.0, a],
            Side::W => [-1.0, a],
            Side::N => [a, 1.0],
            Side::S => [a, -1.0],
        }
    }
}

/// Point of the O-grid inner box for a point `q` of the unit half-cube: the box of half-size
/// `core`, bulged towards the sphere of that radius by `bulge` (0 = flat faces) level set by
/// level set (`L = max |q_i|`).
fn core_point(q: [f64; 3], core: f64, bulge: f64) -> [f64; 3] {
    let l = q.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    if l < 1e-300 {
        return [0.0; 3];
    }
    let sp = sphere(q.map(|x| x / l));
    [0, 1, 2].map(|i| core * ((1.0 - bulge) * q[i] + bulge * l * sp[i]))
}

fn lerp3(a: [f64; 3], b: [f64; 3], r: f64) -> [f64; 3] {
    [
        a[0] + r * (b[0] - a[0]),
        a[1] + r * (b[1] - a[1]),
        a[2] + r * (b[2] - a[2]),
    ]
}

/// Mesh parameters for one edge length.
struct Counts {
    /// Inner-square half-size (units of R) and patch half-size (mm).
    core: f64,
    bulge: f64,
    patch: f64,
    /// Cells along each patch side / core side, radial cells of the first and second ring,
    /// cell layers through the chest wall.
    m: usize,
    n1: usize,
    n2: usize,
    nt: usize,
}

fn counts(g: &TorsoGeometry, e: f64, m_min: usize) -> Counts {
    let r = g.base_radius;
    let core = CORE;
    // Patch half-size: leave a medial strip of at least 0.6 e or none.
    let mut patch = 1.35 * r;
    if g.breast_arc - patch < 0.6 * e {
        patch = if g.breast_arc <= 1.55 * r {
            g.breast_arc
        } else {
            g.breast_arc - 0.6 * e
        };
    }
    let patch = patch
        .max(1.15 * r)
        .min(g.breast_arc)
        .min(g.arc_extent - g.breast_arc - 0.25 * r);
    // Cells per patch side: the patch side (the coarsest spacing of the O-grid) at most
    // 1.25 e, and at least M_MIN.
    let m = if m_min < M_MIN {
        m_min
    } else {
        (2 * (patch / (1.25 * e)).ceil() as usize).max(m_min)
    };
    let tangential = 0.5 * PI * r / m as f64;
    let n1 = (((1.0 - core) * r / tangential).round() as usize).max(1);
    let ring2 = 0.5 * ((patch - r) + (patch - r / 2f64.sqrt()) * 2f64.sqrt());
    let n2 = ((ring2 / (0.5 * (tangential + 2.0 * patch / m as f64))).round() as usize).max(1);
    let nt = ((g.thickness / e - 0.2).ceil() as usize).max(2);
    Counts {
        core,
        bulge: BULGE,
        patch,
        m,
        n1,
        n2,
        nt,
    }
}

fn cells(len: f64, e: f64) -> usize {
    ((len / e).round() as usize).max(1)
}

/// The O-grid half-ball (core box, four side blocks, top block) of the unit half-ball mapped
/// by `map`; the apex node is tagged `NIP_L`, the outer surface `SKIN`.
fn half_ball(
    map: &dyn Fn([f64; 3]) -> [f64; 3],
    core: f64,
    bulge: f64,
    m: usize,
    n1: usize,
) -> Vec<TBlock> {
    let mz = m / 2;
    let mut blocks = vec![tblock(
        [m, m, mz],
        BREAST,
        |u, v, w| map(core_point([2.0 * u - 1.0, 2.0 * v - 1.0, w], core, bulge)),
        |_, _, _| 0,
    )];
    for side in [Side::E, Side::W, Side::N, Side::S] {
        blocks.push(tblock(
            [n1, m, mz],
            BREAST,
            |rr, tt, w| {
                let q = side.q(tt);
                let q3 = [q[0], q[1], w];
                map(lerp3(core_point(q3, core, bulge), sphere(q3), rr))
            },
            |i, _, _| if i == n1 { SKIN } else { 0 },
        ));
    }
    blocks.push(tblock(
        [m, m, n1],
        BREAST,
        |a, b, rr| {
            let q3 = [2.0 * a - 1.0, 2.0 * b - 1.0, 1.0];
            map(lerp3(core_point(q3, core, bulge), sphere(q3), rr))
        },
        |i, j, k| {
            if k == n1 {
                SKIN | if i == m / 2 && j == m / 2 { NIP_L } else { 0 }
            } else {
                0
            }
        },
    ));
    blocks
}

fn build(g: &TorsoGeometry, e: f64, m_min: usize) -> Mesh {
    let c = counts(g, e, m_min);
    let (r, big_s, t) = (g.base_radius, g.arc_extent, g.thickness);
    let (sc, yc, pp) = (g.breast_arc, g.breast_y, c.patch);
    let (m, n1, n2, nt) = (c.m, c.n1, c.n2, c.nt);
    let lam = pp / r;
    let mut blocks: Vec<TBlock> = Vec::new();

    // Chest-wall rectangles around the patch.
    let mut s_int: Vec<(f64, f64, usize)> = Vec::new();
    if sc - pp > 1e-9 * sc {
        s_int.push((0.0, sc - pp, cells(sc - pp, e)));
    }
    s_int.push((sc - pp, sc + pp, m));
    s_int.push((sc + pp, big_s, cells(big_s - sc - pp, e)));
    let y_int = [
        (g.y_bottom, yc - pp, cells(yc - pp - g.y_bottom, e)),
        (yc - pp, yc + pp, m),
        (yc + pp, g.y_top, cells(g.y_top - yc - pp, e)),
    ];
    for (is, &(s0, s1, ns)) in s_int.iter().enumerate() {
        for (jy, &(y0, y1, ny)) in y_int.iter().enumerate() {
            if jy == 1 && (s0 - (sc - pp)).abs() < 1e-9 * sc {
                continue; // the patch
            }
            let last_s = is + 1 == s_int.len();
            blocks.push(tblock(
                [ns, ny, nt],
                CHEST,
                |u, v, w| g.chest_point(s0 + (s1 - s0) * u, y0 + (y1 - y0) * v, t * w),
                |i, j, k| {
                    let mut f = 0;
                    if k == 0 {
                        f |= POST;
                    }
                    if k == nt {
                        f |= SKIN;
                    }
                    if (last_s && i == ns) || (jy == 0 && j == 0) || (jy == 2 && j == ny) {
                        f |= CUT;
                    }
                    f
                },
            ));
        }
    }

    // The patch O-grid (reference coordinates in units of R around the breast centre).
    let at = |x: [f64; 2], w: f64| g.chest_point(sc + r * x[0], yc + r * x[1], t * w);
    let layer_tag = |k: usize| if k == 0 { POST } else { 0 };
    blocks.push(tblock(
        [m, m, nt],
        CHEST,
        |u, v, w| {
            let p = core_point([2.0 * u - 1.0, 2.0 * v - 1.0, 0.0], c.core, c.bulge);
            at([p[0], p[1]], w)
        },
        |_, _, k| layer_tag(k),
    ));
    for side in [Side::E, Side::W, Side::N, Side::S] {
        let ring1 = |rr: f64, tt: f64| {
            let q = side.q(tt);
            let q3 = [q[0], q[1], 0.0];
            let p = lerp3(core_point(q3, c.core, c.bulge), sphere(q3), rr);
            [p[0], p[1]]
        };
        blocks.push(tblock(
            [n1, m, nt],
            CHEST,
            |rr, tt, w| at(ring1(rr, tt), w),
            |i, _, k| layer_tag(k) | if k == nt && i == n1 { SKIN } else { 0 },
        ));
        let ring2 = |rr: f64, tt: f64| {
            let q = side.q(tt);
            let q3 = [q[0], q[1], 0.0];
            let p = lerp3(sphere(q3), q3.map(|x| lam * x), rr);
            [p[0], p[1]]
        };
        blocks.push(tblock(
            [n2, m, nt],
            CHEST,
            |rr, tt, w| at(ring2(rr, tt), w),
            |_, _, k| layer_tag(k) | if k == nt { SKIN } else { 0 },
        ));
    }

    // The breast half-ball O-grid.
    blocks.extend(half_ball(&|q| g.breast_point(q), c.core, c.bulge, m, n1));

    // Mirror: the right half.
    let left = blocks.len();
    for b in 0..left {
        let src = &blocks[b];
        let mirrored = TBlock {
            nodes: src.nodes.iter().map(|p| [-p[0], p[1], p[2]]).collect(),
            tets: src.tets.iter().map(|t| [t[0], t[1], t[3], t[2]]).collect(),
            tags: src
                .tags
                .iter()
                .map(|&f| {
                    if f & NIP_L != 0 {
                        (f & !NIP_L) | NIP_R
                    } else {
                        f
                    }
                })
                .collect(),
            region: src.region,
        };
        blocks.push(mirrored);
    }

    // Merge coincident nodes.
    let tol = 1e-5;
    let key = |p: &[f64; 3]| p.map(|x| (x / tol).round() as i64);
    let mut index: HashMap<[i64; 3], usize> = HashMap::new();
    let mut nodes: Vec<[f64; 3]> = Vec::new();
    let mut tags: Vec<u8> = Vec::new();
    let mut tets = Vec::new();
    let mut tet_region = Vec::new();
    for b in &blocks {
        let map: Vec<usize> = b
            .nodes
            .iter()
            .zip(&b.tags)
            .map(|(p, &f)| {
                let id = *index.entry(key(p)).or_insert_with(|| {
                    nodes.push(*p);
                    tags.push(0);
                    nodes.len() - 1
                });
                tags[id] |= f;
                id
            })
            .collect();
        tets.extend(b.tets.iter().map(|t| t.map(|n| map[n])));
        tet_region.extend(std::iter::repeat_n(b.region, b.tets.len()));
    }
    let mut mesh = Mesh {
        nodes,
        tets,
        regions: vec!["breast".into(), "chestwall".into()],
        tet_region,
        ..Default::default()
    };

    let with =
        |flag: u8| -> Vec<usize> { (0..tags.len()).filter(|&i| tags[i] & flag != 0).collect() };
    mesh.node_sets.insert("posterior".into(), with(POST));
    mesh.node_sets.insert("skin".into(), with(SKIN));
    mesh.node_sets.insert("nipple_left".into(), with(NIP_L));
    mesh.node_sets.insert("nipple_right".into(), with(NIP_R));
    let (mut skin, mut post, mut cut) = (Vec::new(), Vec::new(), Vec::new());
    for f in boundary_faces(&mesh) {
        let all = |flag: u8| f.nodes.iter().all(|&n| tags[n] & flag != 0);
        if all(CUT) {
            cut.push(f.nodes);
        } else if all(POST) {
            post.push(f.nodes);
        } else if all(SKIN) {
            skin.push(f.nodes);
        }
        // Anything else would be an interior face exposed by a non-conforming split; the
        // tests check that the three sets cover the whole boundary.
    }
    mesh.facet_sets.insert("skin".into(), skin);
    mesh.facet_sets.insert("posterior".into(), post);
    mesh.facet_sets.insert("cut".into(), cut);

    // Landmarks.
    let (w, d) = (g.half_width, g.half_depth);
    let mut lm = |name: &str, p: [f64; 3]| {
        mesh.landmarks.insert(name.into(), p);
    };
    let y_t7 = 0.2 * w;
    let psis = [0.28 * w, y_t7 - 1.8 * w, -0.85 * d];
    lm("T7", [0.0, y_t7, -d]);
    lm("LPSIS", psis);
    lm("RPSIS", [-psis[0], psis[1], psis[2]]);
    lm("L1", [0.0, psis[1], psis[2]]);
    lm("sternum", g.chest_point(0.0, g.y_top, t));
    lm("clavicle", g.chest_point(0.0, g.y_top, 0.0));
    let (sa, ca) = 60f64.to_radians().sin_cos();
    for (name, q) in [
        ("upper_pole", [0.0, sa, ca]),
        ("lower_pole", [0.0, -sa, ca]),
        ("medial", [-sa, 0.0, ca]),
        ("lateral", [sa, 0.0, ca]),
    ] {
        let p = g.breast_point(q);
        lm(&format!("{name}_left"), p);
        lm(&format!("{name}_right"), [-p[0], p[1], p[2]]);
    }
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_phantom_is_valid() {
        let p = TorsoPhantom::default();
        let m = torso_phantom(&p);
        m.validate().unwrap();
        assert_eq!(m.node_sets["nipple_left"].len(), 1);
        assert_eq!(m.node_sets["nipple_right"].len(), 1);
        let nb = boundary_faces(&m).len();
        let covered: usize = ["skin", "posterior", "cut"]
            .iter()
            .map(|s| m.facet_sets[*s].len())
            .sum();
        assert_eq!(nb, covered);
    }

    #[test]
    fn validate_names_the_bad_field() {
        let p = TorsoPhantom {
            cup: 'F',
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "cup");
        let p = TorsoPhantom {
            band_cm: 50.0,
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "band_cm");
        let p = TorsoPhantom {
            ptosis: 1.5,
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "ptosis");
        let p = TorsoPhantom {
            edge_mm: 0.0,
            ..Default::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "edge_mm");
    }
}
