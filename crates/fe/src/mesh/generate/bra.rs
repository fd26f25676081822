//! A parametric bra on the torso phantom ([`super::torso`]): cups over the breasts, a band
//! around the chest under them and a strap from each cup to the shoulder line, as triangle
//! surfaces for the fabric parts of a model.
//!
//! # Chart
//!
//! The bra is drawn in the skin's isometric coordinates `(u, v) = (s, y)` (arc length from
//! the front midline, height) and mapped onto the body by the skin chart `P(u, v)`: on the
//! chest, the skin point at `(u, v)`; inside a breast's base disk (radius `R` about
//! `(+-s_c, y_c)`), the breast surface point of the unit half-sphere direction whose polar
//! angle grows linearly with the distance from the disk centre,
//!
//! ```text
//! rho = |(u, v) - (s_c, y_c)| / R,  phi = pi/2 rho,  q = (sin(phi) d, cos(phi)),  P = breast_point(q)
//! ```
//!
//! (`d` the unit direction in the disk), so the chart is continuous at the rim (`phi = pi/2`
//! lands on the base circle) and spreads the lattice evenly up the breast's side. Fabric
//! does not follow the skin into the fold where breast meets chest: the bra's chart
//! ([`bra_chart`]) bridges it straight. Every node is then moved `offset_mm` out along its
//! vertex normal, so the bra starts just clear of the faceted skin.
//!
//! # Layout (chart coordinates, `R_c = R (1 + cup_margin)`)
//!
//! * **cups**: the disk of radius `R_c` about each breast-base centre below the line
//!   `v = y_c + R_c (2 coverage - 1)` (coverage 0.5 reaches the nipple's height);
//! * **band**: `v` from `y_c - R_c - max(band_height/4, 1.5 a)` up `band_height`, the whole arc
//!   `|u| <= S` of the phantom, where no cup is; its ends at `|u| = S` are the hook ends,
//!   held there (the phantom stops at the side cuts; the band's back half is not modelled);
//! * **straps**: from the cups' top edge (above each nipple) to the top cut `y = y_top`,
//!   leaning outward by `strap_angle_deg`, `strap_width_mm` wide; their top ends are held
//!   (the shoulder anchors).
//!
//! The surface is one near-equilateral lattice (rows `sqrt(3)/2 a` apart, alternate rows
//! shifted by `a/2`, ends straightened by half cells) cut into the components by the chart
//! position of each triangle's centroid, so components share the nodes of their seams. A
//! node belongs to the first component (in the order band, cups, straps) that uses it; the
//! later ones tie to it. Triangles are oriented with their normals into the body (the side
//! the skin is on, for contact).
//!
//! # Wires (`wire: true`)
//!
//! An under-wire follows each cup's seam with the band (the lattice nodes the two share, the
//! lower arc of the cup disk), ordered around the cup from its medial to its lateral end;
//! the gore joins the two wires' medial ends straight across the front midline and runs on
//! over each wire's first element (so its chain bends at both ends and cannot spin about its
//! own axis). Both are
//! beams whose nodes sit on the seam's nodes and share their motion (pinned: the fabric
//! carries no moment into them); the gore's interior nodes are its own.

use super::torso::TorsoGeometry;
use std::f64::consts::FRAC_PI_2;

/// Style parameters of the parametric bra.
#[derive(Debug, Clone, PartialEq)]
pub struct BraStyle {
    /// Fraction of the cup disk's height the cup covers, from its bottom (0.3..=0.9; 0.5
    /// reaches the nipple's height).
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
    /// Lattice edge length, mm (3..=30).
    pub edge_mm: f64,
    /// Under-wires along the cups' lower seams, and the gore between them.
    pub wire: bool,
}

impl Default for BraStyle {
    fn default() -> Self {
        Self {
            coverage: 0.6,
            cup_margin: 0.1,
            band_height_mm: 40.0,
            strap_width_mm: 18.0,
            strap_angle_deg: 10.0,
            offset_mm: 2.0,
            edge_mm: 12.0,
            wire: false,
        }
    }
}

/// An out-of-range [`BraStyle`] field, or a layout that leaves a component empty or loose.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("bra `{field}`: {reason}")]
pub struct BraError {
    pub field: &'static str,
    pub reason: String,
}

/// What a component is (its material and pre-tension follow from it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ComponentKind {
    Cup,
    Band,
    Strap,
}

/// One component's surface.
#[derive(Debug, Clone, PartialEq)]
pub struct BraComponent {
    /// `band`, `cup_left`, `cup_right`, `strap_left`, `strap_right`.
    pub name: String,
    pub kind: ComponentKind,
    /// Node positions, mm.
    pub nodes: Vec<[f64; 3]>,
    /// Triangles over `nodes`, normals into the body.
    pub triangles: Vec<[usize; 3]>,
    /// Per triangle, the component's length direction (the band around the body, a strap
    /// along itself; a cup's is its horizontal), unit 3D.
    pub directions: Vec<[f64; 3]>,
    /// `(node, (component, node))`: nodes that are nodes of an earlier component.
    pub tied: Vec<(usize, (usize, usize))>,
    /// Nodes held in place (hook ends, shoulder anchors).
    pub anchors: Vec<usize>,
}

/// What a beam of the bra is (its section follows from it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum WireKind {
    /// Along a cup's lower seam.
    UnderWire,
    /// Between the two under-wires' medial ends.
    Gore,
}

/// One beam of the bra: a chain of nodes, some of which sit on fabric nodes.
#[derive(Debug, Clone, PartialEq)]
pub struct BraWire {
    /// `wire_left`, `wire_right`, `gore`.
    pub name: String,
    pub kind: WireKind,
    /// Node positions along the chain, mm (element `i` joins nodes `i` and `i + 1`).
    pub nodes: Vec<[f64; 3]>,
    /// `(node, (component, node))`: chain nodes on a fabric node (the node's owner).
    pub tied: Vec<(usize, (usize, usize))>,
}

/// The bra: its components in the order band, cups, straps, and its wires.
#[derive(Debug, Clone, PartialEq)]
pub struct BraSurface {
    pub components: Vec<BraComponent>,
    /// Under-wires and gore (empty without `wire`).
    pub wires: Vec<BraWire>,
}

impl BraStyle {
    pub fn validate(&self) -> Result<(), BraError> {
        let check = |field: &'static str, v: f64, lo: f64, hi: f64| {
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(())
            } else {
                Err(BraError {
                    field,
                    reason: format!("{v} is not in {lo}..={hi}"),
                })
            }
        };
        check("coverage", self.coverage, 0.3, 0.9)?;
        check("cup_margin", self.cup_margin, 0.0, 0.3)?;
        check("band_height_mm", self.band_height_mm, 15.0, 80.0)?;
        check("strap_width_mm", self.strap_width_mm, 8.0, 40.0)?;
        check("strap_angle_deg", self.strap_angle_deg, -30.0, 30.0)?;
        check("offset_mm", self.offset_mm, 0.0, 10.0)?;
        check("edge_mm", self.edge_mm, 3.0, 30.0)
    }
}

/// The skin chart `P(u, v)` of the module docs (no offset).
pub fn skin_chart(g: &TorsoGeometry, u: f64, v: f64) -> [f64; 3] {
    let (r, sc, yc) = (g.base_radius, g.breast_arc, g.breast_y);
    let side = if u >= 0.0 { 1.0 } else { -1.0 };
    let (du, dv) = (side * u - sc, v - yc);
    let rho = (du * du + dv * dv).sqrt() / r;
    if rho >= 1.0 {
        return g.chest_point(u, v, g.thickness);
    }
    let phi = FRAC_PI_2 * rho;
    let (sn, cs) = phi.sin_cos();
    let (dx, dy) = if rho > 1e-12 {
        (du / (rho * r), dv / (rho * r))
    } else {
        (0.0, 0.0)
    };
    let p = g.breast_point([sn * dx, sn * dy, cs]);
    [side * p[0], p[1], p[2]]
}

/// Half-width of the annulus `|rho - 1| < FOLD_BRIDGE` (units of the base radius) about the
/// breast's base rim over which the bra bridges the fold between breast and chest.
pub const FOLD_BRIDGE: f64 = 0.2;

/// The bra's chart: [`skin_chart`], except across the fold at the breast's rim, where fabric
/// does not follow the skin into the corner: over the annulus `|rho - 1| < FOLD_BRIDGE` the
/// surface is the straight line (along each radial direction) from the breast at
/// `rho = 1 - FOLD_BRIDGE` to the chest at `rho = 1 + FOLD_BRIDGE`. Both ends lie on the
/// skin and the breast's side is convex, so the bridge lies outside the body.
pub fn bra_chart(g: &TorsoGeometry, u: f64, v: f64) -> [f64; 3] {
    let (r, sc, yc) = (g.base_radius, g.breast_arc, g.breast_y);
    let side = if u >= 0.0 { 1.0 } else { -1.0 };
    let (du, dv) = (side * u - sc, v - yc);
    let rho = (du * du + dv * dv).sqrt() / r;
    if (rho - 1.0).abs() >= FOLD_BRIDGE || rho <= 0.0 {
        return skin_chart(g, u, v);
    }
    let (lo, hi) = (1.0 - FOLD_BRIDGE, 1.0 + FOLD_BRIDGE);
    let at = |q: f64| {
        let f = q / rho;
        skin_chart(g, side * (sc + du * f), yc + dv * f)
    };
    let (a, b) = (at(lo), at(hi));
    let w = (rho - lo) / (hi - lo);
    [0, 1, 2].map(|k| a[k] + w * (b[k] - a[k]))
}

/// The parametric bra on the phantom of geometry `g`.
pub fn parametric_bra(g: &TorsoGeometry, style: &BraStyle) -> Result<BraSurface, BraError> {
    style.validate()?;
    let a = style.edge_mm;
    let (sc, yc) = (g.breast_arc, g.breast_y);
    let rc = g.base_radius * (1.0 + style.cup_margin);
    let big_s = g.arc_extent;
    // the band passes at least 1.5 rows below the cups, so that it is one piece
    let below = (0.25 * style.band_height_mm).max(1.5 * a);
    let v_min = (yc - rc - below).max(g.y_bottom + 0.5 * a);
    let v_band_top = v_min + style.band_height_mm;
    let v_cup_top = yc + rc * (2.0 * style.coverage - 1.0);
    let v_max = g.y_top;
    if v_cup_top >= v_max - a {
        return Err(BraError {
            field: "coverage",
            reason: "the cups reach the top of the phantom; no room for the straps".into(),
        });
    }
    // the lattice
    let rows = (((v_max - v_min) / (a * 3f64.sqrt() / 2.0)).round() as usize).max(2);
    let h = (v_max - v_min) / rows as f64;
    let cols = ((2.0 * big_s / a).round() as usize).max(2);
    let du = 2.0 * big_s / cols as f64;
    let mut chart: Vec<[f64; 2]> = Vec::new();
    let mut row_ids: Vec<Vec<usize>> = Vec::new();
    for j in 0..=rows {
        let v = v_min + j as f64 * h;
        let us: Vec<f64> = if j % 2 == 0 {
            (0..=cols).map(|i| -big_s + i as f64 * du).collect()
        } else {
            std::iter::once(-big_s)
                .chain((0..cols).map(|i| -big_s + (i as f64 + 0.5) * du))
                .chain(std::iter::once(big_s))
                .collect()
        };
        row_ids.push(
            us.iter()
                .map(|&u| {
                    chart.push([u, v]);
                    chart.len() - 1
                })
                .collect(),
        );
    }
    let mut lattice: Vec<[usize; 3]> = Vec::new();
    for j in 0..rows {
        let (lo, up) = (&row_ids[j], &row_ids[j + 1]);
        let (mut i, mut k) = (0, 0);
        while i + 1 < lo.len() || k + 1 < up.len() {
            let lower = k + 1 == up.len()
                || (i + 1 < lo.len() && chart[lo[i + 1]][0] <= chart[up[k + 1]][0]);
            // chart-counter-clockwise (outward normal), reversed below
            if lower {
                lattice.push([lo[i], lo[i + 1], up[k]]);
                i += 1;
            } else {
                lattice.push([lo[i], up[k + 1], up[k]]);
                k += 1;
            }
        }
    }
    // strap centre lines (chart), from the cup top above each nipple to the top cut
    let lean = style.strap_angle_deg.to_radians().tan();
    let strap = |side: f64| {
        let a0 = [side * sc, v_cup_top - a];
        let a1 = [side * (sc + lean * (v_max - v_cup_top)), v_max];
        (a0, a1)
    };
    let near_segment = |p: [f64; 2], (s0, s1): ([f64; 2], [f64; 2]), w: f64| {
        let d = [s1[0] - s0[0], s1[1] - s0[1]];
        let t = (((p[0] - s0[0]) * d[0] + (p[1] - s0[1]) * d[1]) / (d[0] * d[0] + d[1] * d[1]))
            .clamp(0.0, 1.0);
        let q = [s0[0] + t * d[0] - p[0], s0[1] + t * d[1] - p[1]];
        (q[0] * q[0] + q[1] * q[1]).sqrt() <= 0.5 * w
    };
    let names = ["band", "cup_left", "cup_right", "strap_left", "strap_right"];
    let kinds = [
        ComponentKind::Band,
        ComponentKind::Cup,
        ComponentKind::Cup,
        ComponentKind::Strap,
        ComponentKind::Strap,
    ];
    let component_of = |p: [f64; 2]| -> Option<usize> {
        let in_cup = |side: f64| {
            let (x, y) = (p[0] - side * sc, p[1] - yc);
            x * x + y * y < rc * rc && p[1] < v_cup_top
        };
        if in_cup(1.0) {
            Some(1)
        } else if in_cup(-1.0) {
            Some(2)
        } else if p[1] <= v_band_top {
            Some(0)
        } else if near_segment(p, strap(1.0), style.strap_width_mm) {
            Some(3)
        } else if near_segment(p, strap(-1.0), style.strap_width_mm) {
            Some(4)
        } else {
            None
        }
    };
    let mut per: Vec<Vec<[usize; 3]>> = vec![Vec::new(); names.len()];
    for t in &lattice {
        let c = [0, 1].map(|k| (chart[t[0]][k] + chart[t[1]][k] + chart[t[2]][k]) / 3.0);
        if let Some(k) = component_of(c) {
            per[k].push([t[0], t[2], t[1]]);
        }
    }
    for (k, tris) in per.iter().enumerate() {
        if tris.is_empty() {
            return Err(BraError {
                field: "edge_mm",
                reason: format!(
                    "component `{}` has no triangles at this edge length",
                    names[k]
                ),
            });
        }
    }
    // positions: chart, then the offset along the bra's own vertex normals
    let mut x: Vec<[f64; 3]> = chart.iter().map(|c| bra_chart(g, c[0], c[1])).collect();
    let mut normal = vec![[0.0f64; 3]; x.len()];
    for t in per.iter().flatten() {
        let n = area_normal(&x, t);
        for &i in t {
            for k in 0..3 {
                normal[i][k] += n[k];
            }
        }
    }
    for (p, n) in x.iter_mut().zip(&normal) {
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if len > 0.0 {
            // the triangles point into the body: move against their normal
            for k in 0..3 {
                p[k] -= style.offset_mm * n[k] / len;
            }
        }
    }
    // components with their own numbering; a lattice node belongs to its first component
    let mut owner: Vec<Option<(usize, usize)>> = vec![None; x.len()];
    let mut components = Vec::with_capacity(names.len());
    // per cup: its seam with the band, (angle about the cup centre, lattice node)
    let mut seams: Vec<Vec<(f64, usize)>> = vec![Vec::new(); names.len()];
    for (k, tris) in per.iter().enumerate() {
        let mut local: Vec<usize> = vec![usize::MAX; x.len()];
        let mut nodes = Vec::new();
        let mut tied = Vec::new();
        let mut anchors = Vec::new();
        for &n in tris.iter().flatten() {
            if local[n] != usize::MAX {
                continue;
            }
            local[n] = nodes.len();
            nodes.push(x[n]);
            match owner[n] {
                Some(o) => {
                    tied.push((local[n], o));
                    if kinds[k] == ComponentKind::Cup && o.0 == 0 {
                        let side = if k == 1 { 1.0 } else { -1.0 };
                        // medial (angle 0 at the midline side) round the bottom to lateral
                        let (du, dv) = (side * chart[n][0] - sc, chart[n][1] - yc);
                        seams[k].push(((-dv).atan2(-du), n));
                    }
                }
                None => owner[n] = Some((k, local[n])),
            }
            let [u, v] = chart[n];
            let hook = kinds[k] == ComponentKind::Band && u.abs() >= big_s - 1e-9;
            let shoulder = kinds[k] == ComponentKind::Strap && v >= v_max - 1e-9;
            if hook || shoulder {
                anchors.push(local[n]);
            }
        }
        let directions = tris
            .iter()
            .map(|t| {
                let c = [0, 1].map(|i| (chart[t[0]][i] + chart[t[1]][i] + chart[t[2]][i]) / 3.0);
                let d = match kinds[k] {
                    ComponentKind::Strap => {
                        let (s0, s1) = strap(if k == 3 { 1.0 } else { -1.0 });
                        let l = ((s1[0] - s0[0]).powi(2) + (s1[1] - s0[1]).powi(2)).sqrt();
                        [(s1[0] - s0[0]) / l, (s1[1] - s0[1]) / l]
                    }
                    _ => [1.0, 0.0],
                };
                let eps = 0.25 * a;
                let p0 = bra_chart(g, c[0] - eps * d[0], c[1] - eps * d[1]);
                let p1 = bra_chart(g, c[0] + eps * d[0], c[1] + eps * d[1]);
                let t3 = [p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]];
                let l = (t3[0] * t3[0] + t3[1] * t3[1] + t3[2] * t3[2]).sqrt();
                t3.map(|c| c / l)
            })
            .collect();
        components.push(BraComponent {
            name: names[k].to_string(),
            kind: kinds[k],
            nodes,
            triangles: tris.iter().map(|t| t.map(|n| local[n])).collect(),
            directions,
            tied,
            anchors,
        });
    }
    let wires = if style.wire {
        bra_wires(&x, &owner, &mut seams)?
    } else {
        Vec::new()
    };
    let bra = BraSurface { components, wires };
    bra.check_joined().map_err(|(_, reason)| BraError {
        field: "strap_width_mm",
        reason,
    })?;
    Ok(bra)
}

/// Beams of the gore between the wires' medial ends.
const GORE_ELEMENTS: usize = 4;

/// The under-wires along the cups' seams (`seams[k]`: angle and lattice node of cup `k`'s
/// seam nodes) and the gore between their medial ends; `x` the lattice positions, `owner`
/// the component node each lattice node is.
fn bra_wires(
    x: &[[f64; 3]],
    owner: &[Option<(usize, usize)>],
    seams: &mut [Vec<(f64, usize)>],
) -> Result<Vec<BraWire>, BraError> {
    let mut wires = Vec::new();
    let (mut medial, mut second) = (Vec::new(), Vec::new());
    for (k, name) in [(1, "wire_left"), (2, "wire_right")] {
        let seam = &mut seams[k];
        seam.sort_by(|a, b| a.0.total_cmp(&b.0));
        if seam.len() < 3 {
            return Err(BraError {
                field: "wire",
                reason: format!(
                    "the cup's seam with the band has {} nodes at this edge length; `{name}` \
                     needs 3",
                    seam.len()
                ),
            });
        }
        let nodes: Vec<[f64; 3]> = seam.iter().map(|&(_, n)| x[n]).collect();
        let tied = seam
            .iter()
            .enumerate()
            .filter_map(|(i, &(_, n))| owner[n].map(|o| (i, o)))
            .collect();
        medial.push(seam[0].1);
        second.push(seam[1].1);
        wires.push(BraWire {
            name: name.into(),
            kind: WireKind::UnderWire,
            nodes,
            tied,
        });
    }
    // the gore: straight between the medial ends, and on over each wire's first element, so
    // that the chain bends at both ends (a straight chain pinned at its ends would spin
    // freely about its axis)
    let (a, b) = (x[medial[0]], x[medial[1]]);
    let mut nodes = vec![x[second[0]]];
    let mut at = vec![second[0]];
    for i in 0..=GORE_ELEMENTS {
        let f = i as f64 / GORE_ELEMENTS as f64;
        nodes.push([0, 1, 2].map(|c| a[c] + f * (b[c] - a[c])));
        at.push(match i {
            0 => medial[0],
            i if i == GORE_ELEMENTS => medial[1],
            _ => usize::MAX,
        });
    }
    nodes.push(x[second[1]]);
    at.push(second[1]);
    let tied = at
        .iter()
        .enumerate()
        .filter(|(_, &n)| n != usize::MAX)
        .filter_map(|(i, &n)| owner[n].map(|o| (i, o)))
        .collect();
    wires.push(BraWire {
        name: "gore".into(),
        kind: WireKind::Gore,
        nodes,
        tied,
    });
    Ok(wires)
}

fn area_normal(x: &[[f64; 3]], t: &[usize; 3]) -> [f64; 3] {
    let (p, q, r) = (x[t[0]], x[t[1]], x[t[2]]);
    let e1 = [q[0] - p[0], q[1] - p[1], q[2] - p[2]];
    let e2 = [r[0] - p[0], r[1] - p[1], r[2] - p[2]];
    [
        e1[1] * e2[2] - e1[2] * e2[1],
        e1[2] * e2[0] - e1[0] * e2[2],
        e1[0] * e2[1] - e1[1] * e2[0],
    ]
}

impl BraSurface {
    /// Every component is joined to the first (through shared seam nodes) and its triangles
    /// are edge-connected: a strap that misses its cup, or a cup in two pieces, is an error
    /// naming the component (its index and the reason).
    pub fn check_joined(&self) -> Result<(), (usize, String)> {
        let n = self.components.len();
        let mut parent: Vec<usize> = (0..n).collect();
        for (k, c) in self.components.iter().enumerate() {
            if let Some(piece) = pieces(&c.triangles).get(1) {
                return Err((
                    k,
                    format!(
                        "component `{}` is in more than one piece (triangle {} is not joined \
                         to triangle 0)",
                        c.name, piece
                    ),
                ));
            }
            for &(_, (other, _)) in &c.tied {
                let (a, b) = (find(&mut parent, k), find(&mut parent, other));
                parent[a] = b;
            }
        }
        for k in 1..n {
            if find(&mut parent, k) != find(&mut parent, 0) {
                return Err((
                    k,
                    format!(
                        "component `{}` shares no node with the rest of the bra",
                        self.components[k].name
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// The root of `i` in a union-find forest `p` (with path shortening).
fn find(p: &mut [usize], i: usize) -> usize {
    let mut r = i;
    while p[r] != r {
        r = p[r];
    }
    p[i] = r;
    r
}

/// The first triangle of each edge-connected piece of a triangle set.
fn pieces(triangles: &[[usize; 3]]) -> Vec<usize> {
    // union of triangles through shared nodes (a vertex-connected piece is joined enough to
    // carry load through a membrane seam of one node only in bending, so use edges)
    let mut by_edge: std::collections::HashMap<(usize, usize), usize> =
        std::collections::HashMap::new();
    let mut parent: Vec<usize> = (0..triangles.len()).collect();
    for (t, tri) in triangles.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (tri[k], tri[(k + 1) % 3]);
            let key = (a.min(b), a.max(b));
            if let Some(&o) = by_edge.get(&key) {
                let (ra, rb) = (find(&mut parent, t), find(&mut parent, o));
                parent[ra] = rb;
            } else {
                by_edge.insert(key, t);
            }
        }
    }
    let mut firsts = Vec::new();
    let mut seen = std::collections::HashSet::new();
    for t in 0..triangles.len() {
        if seen.insert(find(&mut parent, t)) {
            firsts.push(t);
        }
    }
    firsts
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate::TorsoPhantom;

    #[test]
    fn the_chart_is_continuous_at_the_rim_and_lands_on_the_skin() {
        let g = TorsoPhantom::default().geometry().unwrap();
        let (r, sc, yc) = (g.base_radius, g.breast_arc, g.breast_y);
        for ang in [0.0f64, 1.0, 2.5, 4.0] {
            let (c, s) = (ang.cos(), ang.sin());
            let inside = skin_chart(&g, sc + (r - 1e-7) * c, yc + (r - 1e-7) * s);
            let outside = skin_chart(&g, sc + (r + 1e-7) * c, yc + (r + 1e-7) * s);
            let d: f64 = (0..3)
                .map(|k| (inside[k] - outside[k]).powi(2))
                .sum::<f64>()
                .sqrt();
            assert!(d < 1e-4, "jump {d} at angle {ang}");
        }
        // the centre is the nipple, mirrored on the right
        let nl = skin_chart(&g, sc, yc);
        let apex = g.nipple_left();
        assert!((0..3).all(|k| (nl[k] - apex[k]).abs() < 1e-9));
        let nr = skin_chart(&g, -sc, yc);
        assert!((nr[0] + apex[0]).abs() < 1e-9 && (nr[2] - apex[2]).abs() < 1e-9);
    }

    #[test]
    fn the_parametric_bra_is_joined_anchored_and_points_into_the_body() {
        let g = TorsoPhantom::default().geometry().unwrap();
        let bra = parametric_bra(&g, &BraStyle::default()).unwrap();
        let names: Vec<&str> = bra.components.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(
            names,
            ["band", "cup_left", "cup_right", "strap_left", "strap_right"]
        );
        for c in &bra.components {
            match c.kind {
                ComponentKind::Cup => assert!(c.anchors.is_empty()),
                _ => assert!(c.anchors.len() >= 2, "{} anchors", c.name),
            }
            assert!(
                c.name == "band" || !c.tied.is_empty(),
                "{} is loose",
                c.name
            );
            // normals into the body: towards the torso axis (x, z) from the surface
            let mut inward = 0;
            for t in &c.triangles {
                let n = area_normal(&c.nodes, t);
                let p = c.nodes[t[0]];
                if n[0] * p[0] + n[2] * p[2] < 0.0 {
                    inward += 1;
                }
            }
            assert!(
                inward * 10 >= c.triangles.len() * 9,
                "{}: {inward} of {}",
                c.name,
                c.triangles.len()
            );
        }
        // the cup covers the nipple at coverage 0.6, and nothing covers it at 0.35
        let cup = &bra.components[1];
        let top = cup.nodes.iter().map(|p| p[1]).fold(f64::MIN, f64::max);
        assert!(top > g.nipple_left()[1], "cup top {top}");
        let low = parametric_bra(
            &g,
            &BraStyle {
                coverage: 0.35,
                ..Default::default()
            },
        )
        .unwrap();
        let top = low.components[1]
            .nodes
            .iter()
            .map(|p| p[1])
            .fold(f64::MIN, f64::max);
        assert!(top < g.nipple_left()[1]);
        assert!(bra.wires.is_empty(), "no wires unless asked");
        // with wires: one along each cup's lower seam, every node on a band node, running
        // from the midline outward below the nipple; the gore joins their medial ends
        let wired = parametric_bra(
            &g,
            &BraStyle {
                wire: true,
                ..Default::default()
            },
        )
        .unwrap();
        let names: Vec<&str> = wired.wires.iter().map(|w| w.name.as_str()).collect();
        assert_eq!(names, ["wire_left", "wire_right", "gore"]);
        for (side, w) in [(1.0, &wired.wires[0]), (-1.0, &wired.wires[1])] {
            assert!(w.nodes.len() >= 3);
            assert_eq!(w.tied.len(), w.nodes.len(), "{}: every node sewn", w.name);
            assert!(
                w.tied.iter().all(|&(_, (c, _))| c == 0),
                "on the band's nodes"
            );
            for &(i, (c, n)) in &w.tied {
                assert_eq!(wired.components[c].nodes[n], w.nodes[i]);
            }
            assert!(w.nodes.iter().all(|p| p[1] < g.nipple_left()[1]));
            let (first, last) = (w.nodes[0][0] * side, w.nodes[w.nodes.len() - 1][0] * side);
            assert!(first < last, "{}: medial {first} to lateral {last}", w.name);
            // consecutive nodes are lattice neighbours, not jumps across the cup
            for p in w.nodes.windows(2) {
                let d = (0..3)
                    .map(|k| (p[1][k] - p[0][k]).powi(2))
                    .sum::<f64>()
                    .sqrt();
                assert!(
                    d < 2.0 * BraStyle::default().edge_mm,
                    "{}: a {d} mm step",
                    w.name
                );
            }
        }
        let gore = &wired.wires[2];
        assert_eq!(gore.nodes.len(), GORE_ELEMENTS + 3);
        assert_eq!(gore.nodes[0], wired.wires[0].nodes[1]);
        assert_eq!(gore.nodes[1], wired.wires[0].nodes[0]);
        assert_eq!(gore.nodes[GORE_ELEMENTS + 1], wired.wires[1].nodes[0]);
        assert_eq!(gore.nodes[GORE_ELEMENTS + 2], wired.wires[1].nodes[1]);
        assert_eq!(gore.tied.len(), 4, "pinned at both wires' first two nodes");
        // a strap narrower than the lattice falls apart into pieces, and is named
        let bad = BraStyle {
            edge_mm: 20.0,
            strap_width_mm: 18.0,
            ..Default::default()
        };
        let e = parametric_bra(&g, &bad).unwrap_err();
        assert_eq!(e.field, "strap_width_mm");
        assert!(e.reason.contains("`strap_left`"), "{e}");
        assert_eq!(
            parametric_bra(
                &g,
                &BraStyle {
                    coverage: 1.2,
                    ..Default::default()
                }
            )
            .unwrap_err()
            .field,
            "coverage"
        );
    }
}
