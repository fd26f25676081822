//! A breast phantom with a lesion, in the two meshings of seed 002's Table 1 that need one:
//!
//! * [`conformal_lesion_phantom`]: the lesion is its own region, its faces element faces. The
//!   grid of [`breast_on_slab`] is graded so that grid lines pass through the lesion's
//!   boundary, with `cells` elements across the lesion and cells growing by `growth` away
//!   from it up to the phantom's own size. As in the paper the conformal mesh is the larger
//!   one: the fine lines cross the whole body.
//! * [`lesion_mesh`]: the same lesion meshed on its own (for the embedded model, tied into
//!   the plain [`breast_on_slab`] host).
//!
//! The lesion is the curved box `x in [cx - s/2, cx + s/2]`, `y in [cy - s/2, cy + s/2]`,
//! `w in [w0, w1]` of the breast layer's coordinates (`z = w top(x, y)`), with `w0, w1`
//! chosen so that its z-extent at `(cx, cy)` is `[cz - s/2, cz + s/2]`: a 10 mm lesion is
//! about a 10 mm cube whose top and bottom follow the breast's layers.

use super::breast::{slab_and_breast_on_lines, uniform_lines};
use super::{breast_on_slab, nodes_where, structured_block, BreastOnSlab};
use crate::mesh::Mesh;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LesionPhantom {
    pub breast: BreastOnSlab,
    /// Lesion centre, mm (inside the dome).
    pub center: [f64; 3],
    /// Lesion edge length, mm.
    pub size: f64,
    /// Elements across the lesion in the conformal mesh.
    pub cells: usize,
    /// Growth of the cell size away from the lesion in the conformal mesh.
    pub growth: f64,
}

impl Default for LesionPhantom {
    fn default() -> Self {
        Self {
            // the host: about 11 mm cells, 10.6k tets (seed 002's breast mesh had 10,915)
            breast: BreastOnSlab {
                n: 14,
                n_breast: 7,
                ..Default::default()
            },
            center: [0.0, 5.0, 25.0],
            size: 10.0,
            cells: 4,
            growth: 1.5,
        }
    }
}

impl LesionPhantom {
    /// The coarse phantom of the elements' convergence study (`benches/convergence.rs`):
    /// 16 mm cells on the slab, the lesion two cells across, cells doubling away from it;
    /// its conformal mesh has 4,200 tets.
    pub fn coarse() -> Self {
        Self {
            breast: BreastOnSlab {
                n: 8,
                n_slab: 1,
                n_breast: 4,
                ..Default::default()
            },
            cells: 2,
            growth: 2.0,
            ..Default::default()
        }
    }

    fn w_range(&self) -> (f64, f64) {
        let top = self.breast.dome(self.center[0], self.center[1]);
        let h = 0.5 * self.size;
        ((self.center[2] - h) / top, (self.center[2] + h) / top)
    }

    fn x_range(&self) -> (f64, f64) {
        (
            self.center[0] - 0.5 * self.size,
            self.center[0] + 0.5 * self.size,
        )
    }

    fn y_range(&self) -> (f64, f64) {
        (
            self.center[1] - 0.5 * self.size,
            self.center[1] + 0.5 * self.size,
        )
    }
}

/// Grid lines over `[lo, hi]`: `m` equal cells over `[a, b]` and cells growing by `growth`
/// from the fine size up to `coarse` on either side, the outermost stretched to end at the
/// interval's ends.
pub fn graded_lines(
    lo: f64,
    hi: f64,
    a: f64,
    b: f64,
    m: usize,
    coarse: f64,
    growth: f64,
) -> Vec<f64> {
    let h = (b - a) / m as f64;
    let side = |length: f64| -> Vec<f64> {
        // cell sizes from the lesion outwards
        let mut sizes = Vec::new();
        let mut size = h;
        let mut total = 0.0;
        while total < length - 1e-9 {
            size = (size * growth).min(coarse);
            sizes.push(size);
            total += size;
        }
        if sizes.len() > 1 && total - length > 0.5 * sizes[sizes.len() - 1] {
            // drop a last cell that overshoots by more than half of it
            total -= sizes.pop().unwrap_or(0.0);
        }
        let scale = if total > 0.0 { length / total } else { 1.0 };
        sizes.iter().map(|s| s * scale).collect()
    };
    let mut lines = Vec::new();
    let left = side(a - lo);
    let mut x = a;
    let mut rev = vec![a];
    for s in &left {
        x -= s;
        rev.push(x);
    }
    rev.reverse();
    if let Some(first) = rev.first_mut() {
        *first = lo;
    }
    lines.extend_from_slice(&rev[..rev.len() - 1]);
    lines.extend(uniform_lines(a, b, m));
    let mut x = b;
    for s in side(hi - b) {
        x += s;
        lines.push(x);
    }
    if let Some(last) = lines.last_mut() {
        *last = hi;
    }
    lines
}

/// The phantom with a conformal lesion: regions `breast`, `chestwall`, `lesion`; node sets
/// `posterior` and `breast_surface_nodes` (breast nodes more than 1 mm in front of the skin layer over the slab,
/// the plates' slaves).
pub fn conformal_lesion_phantom(p: &LesionPhantom) -> Mesh {
    let b = &p.breast;
    let n = b.n + b.n % 2;
    let (x0, x1) = p.x_range();
    let (y0, y1) = p.y_range();
    let (w0, w1) = p.w_range();
    let xs = graded_lines(
        -b.half_width,
        b.half_width,
        x0,
        x1,
        p.cells,
        2.0 * b.half_width / n as f64,
        p.growth,
    );
    let ys = graded_lines(
        -b.half_height,
        b.half_height,
        y0,
        y1,
        p.cells,
        2.0 * b.half_height / n as f64,
        p.growth,
    );
    let ws = graded_lines(0.0, 1.0, w0, w1, p.cells, 1.0 / b.n_breast as f64, p.growth);
    let mut mesh = slab_and_breast_on_lines(b, &xs, &ys, &ws, |x, y| b.dome(x, y));
    // the lesion: breast tets inside the curved box (their centroids are, exactly)
    let lesion = mesh.regions.len();
    for e in 0..mesh.n_tets() {
        if mesh.tet_region[e] != 0 {
            continue;
        }
        let c: [f64; 3] = std::array::from_fn(|k| {
            mesh.tets[e].iter().map(|&v| mesh.nodes[v][k]).sum::<f64>() / 4.0
        });
        let w = c[2] / b.dome(c[0], c[1]);
        if c[0] > x0 && c[0] < x1 && c[1] > y0 && c[1] < y1 && w > w0 && w < w1 {
            mesh.tet_region[e] = lesion;
        }
    }
    mesh.regions.push("lesion".into());
    add_sets(&mut mesh, b);
    mesh
}

/// The plain phantom ([`breast_on_slab`]) with the node sets of [`conformal_lesion_phantom`]:
/// the host of the embedded lesion.
pub fn lesion_host_phantom(p: &LesionPhantom) -> Mesh {
    let mut mesh = breast_on_slab(&p.breast);
    add_sets(&mut mesh, &p.breast);
    mesh
}

fn add_sets(mesh: &mut Mesh, b: &BreastOnSlab) {
    let posterior = nodes_where(mesh, |q| (q[2] + b.thickness).abs() < 1e-9);
    let front = nodes_where(mesh, |q| q[2] > b.skin + 1.0);
    mesh.node_sets.insert("posterior".into(), posterior);
    mesh.node_sets.insert("breast_surface_nodes".into(), front);
}

/// The lesion of `p` meshed on its own with `cells` elements across (region `lesion`).
pub fn lesion_mesh(p: &LesionPhantom, cells: usize) -> Mesh {
    let b = &p.breast;
    let (x0, x1) = p.x_range();
    let (y0, y1) = p.y_range();
    let (w0, w1) = p.w_range();
    let block = structured_block(cells, cells, cells, |u, v, w| {
        let x = x0 + (x1 - x0) * u;
        let y = y0 + (y1 - y0) * v;
        [x, y, (w0 + (w1 - w0) * w) * b.dome(x, y)]
    });
    let mut mesh = super::merge_blocks(vec![block], 1e-9);
    mesh.regions = vec!["lesion".into()];
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn graded_lines_resolve_the_lesion_and_end_at_the_interval() {
        let l = graded_lines(-80.0, 80.0, 15.0, 25.0, 4, 16.0, 1.5);
        assert_eq!((l[0], *l.last().unwrap()), (-80.0, 80.0));
        assert!(l.windows(2).all(|w| w[1] > w[0]));
        for x in [15.0, 17.5, 20.0, 22.5, 25.0] {
            assert!(l.iter().any(|&v| (v - x).abs() < 1e-12), "{x} in {l:?}");
        }
        assert!(l.windows(2).all(|w| w[1] - w[0] < 16.0 * 1.5 + 1e-9));
    }

    #[test]
    fn the_conformal_and_independent_lesions_are_the_same_body() {
        let p = LesionPhantom::default();
        let conformal = conformal_lesion_phantom(&p);
        conformal.validate().unwrap();
        let host = lesion_host_phantom(&p);
        let own = lesion_mesh(&p, 6);
        own.validate().unwrap();
        let v_conf = conformal.region_volume("lesion");
        let v_own = own.volume();
        // about a 10 mm cube; the two samplings of the curved faces agree closely
        assert!((v_conf - 1000.0).abs() < 60.0, "{v_conf}");
        assert!(
            (v_conf - v_own).abs() < 2e-3 * v_conf,
            "{v_conf} vs {v_own}"
        );
        // the breast keeps its volume whatever the grid
        let total = |m: &Mesh| m.region_volume("breast") + m.region_volume("lesion");
        assert!(
            (total(&conformal) - host.region_volume("breast")).abs() < 0.02 * total(&conformal)
        );
        assert!(conformal.n_tets() > 2 * (host.n_tets() + own.n_tets()));
    }
}
