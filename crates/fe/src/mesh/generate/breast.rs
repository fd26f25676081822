//! A breast-shaped test body: an elliptic dome (the breast) on a rectangular slab (the chest
//! wall), one structured grid over the slab footprint. The slab occupies `-T <= z <= 0`; the
//! breast region spans `0 <= z <= skin + h (1 - rho^2)^alpha` (`rho^2 = (x/a)^2 + (y/b)^2`,
//! zero outside the footprint), so a layer of breast tissue also covers the slab outside the
//! dome, as subcutaneous fat does. `alpha = 1/2` (the default) is a hemi-ellipsoid;
//! `alpha = 3/2` blends the dome into the chest with zero slope.
//!
//! The top surface is sampled at the grid nodes, so meshes with different `n` approximate
//! the smooth dome differently: for a mesh-convergence study on one geometry refine a mesh
//! with `refine::refine_uniform` instead of raising `n`. Axes: x medial–lateral, y
//! superior–inferior (+up), z anterior (+front). Regions `breast`, `chestwall`; node sets
//! `posterior` (z = -T) and `nipple` (the apex).

use super::{merge_blocks, nodes_where, structured_block};
use crate::mesh::Mesh;

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BreastOnSlab {
    /// Semi-axes of the breast footprint (x, y) and its projection h, mm.
    pub a: f64,
    pub b: f64,
    pub h: f64,
    /// Profile exponent `alpha` (1/2: hemi-ellipsoid, the default; 3/2: smooth blend).
    pub alpha: f64,
    /// Half-widths of the slab footprint and its thickness, mm.
    pub half_width: f64,
    pub half_height: f64,
    pub thickness: f64,
    /// Thickness of breast tissue over the slab outside the dome, mm.
    pub skin: f64,
    /// Cells across the footprint in x and y (even, so the apex is a node).
    pub n: usize,
    /// Cell layers in the slab and in the breast.
    pub n_slab: usize,
    pub n_breast: usize,
}

impl Default for BreastOnSlab {
    fn default() -> Self {
        Self {
            a: 60.0,
            b: 55.0,
            h: 60.0,
            alpha: 0.5,
            half_width: 80.0,
            half_height: 75.0,
            thickness: 20.0,
            skin: 4.0,
            n: 10,
            n_slab: 2,
            n_breast: 5,
        }
    }
}

impl BreastOnSlab {
    /// The same body with every cell count multiplied by `k`.
    pub fn refined(&self, k: usize) -> Self {
        Self {
            n: self.n * k,
            n_slab: self.n_slab * k,
            n_breast: self.n_breast * k,
            ..*self
        }
    }

    pub fn dome(&self, x: f64, y: f64) -> f64 {
        let q = 1.0 - (x / self.a).powi(2) - (y / self.b).powi(2);
        self.skin + self.h * q.max(0.0).powf(self.alpha)
    }
}

/// `n` equal cells over `[lo, hi]`: the `n + 1` grid lines.
pub(super) fn uniform_lines(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..=n)
        .map(|i| lo + (hi - lo) * i as f64 / n as f64)
        .collect()
}

/// The slab (`chestwall`) under a breast layer of height `top(x, y)` (`breast`), on an
/// `nx` x `ny` grid of the footprint `|x| <= half_x`, `|y| <= p.half_height`.
fn slab_and_breast(
    p: &BreastOnSlab,
    nx: usize,
    ny: usize,
    half_x: f64,
    top: impl Fn(f64, f64) -> f64,
) -> Mesh {
    let xs = uniform_lines(-half_x, half_x, nx);
    let ys = uniform_lines(-p.half_height, p.half_height, ny);
    let ws = uniform_lines(0.0, 1.0, p.n_breast);
    slab_and_breast_on_lines(p, &xs, &ys, &ws, top)
}

/// [`slab_and_breast`] on given grid lines: `xs`, `ys` over the footprint and `ws` in
/// `[0, 1]` through the breast layer (`z = w top(x, y)`).
pub(super) fn slab_and_breast_on_lines(
    p: &BreastOnSlab,
    xs: &[f64],
    ys: &[f64],
    ws: &[f64],
    top: impl Fn(f64, f64) -> f64,
) -> Mesh {
    let (nx, ny, nw) = (xs.len() - 1, ys.len() - 1, ws.len() - 1);
    let at = |lines: &[f64], u: f64| lines[(u * (lines.len() - 1) as f64).round() as usize];
    let slab = structured_block(nx, ny, p.n_slab, |u, v, w| {
        [at(xs, u), at(ys, v), -p.thickness * (1.0 - w)]
    });
    let breast = structured_block(nx, ny, nw, |u, v, w| {
        let (x, y) = (at(xs, u), at(ys, v));
        [x, y, at(ws, w) * top(x, y)]
    });
    let n_slab_tets = slab.1.len();
    let mut mesh = merge_blocks(vec![slab, breast], 1e-6);
    mesh.regions = vec!["breast".into(), "chestwall".into()];
    mesh.tet_region = (0..mesh.n_tets())
        .map(|e| if e < n_slab_tets { 1 } else { 0 })
        .collect();
    mesh
}

pub fn breast_on_slab(p: &BreastOnSlab) -> Mesh {
    let n = p.n + p.n % 2;
    let mut mesh = slab_and_breast(p, n, n, p.half_width, |x, y| p.dome(x, y));
    let posterior = nodes_where(&mesh, |q| (q[2] + p.thickness).abs() < 1e-9);
    let nipple = nodes_where(&mesh, |q| {
        q[0].abs() < 1e-9 && q[1].abs() < 1e-9 && (q[2] - p.h - p.skin).abs() < 1e-9
    });
    mesh.node_sets.insert("posterior".into(), posterior);
    mesh.node_sets.insert("nipple".into(), nipple);
    mesh
}

/// Two breasts on one flat slab: the footprint of [`breast_on_slab`] twice side by side
/// (`x` in `[-2 W, 2 W]`, `2n` cells across), a dome centred at `x = +W` (left breast) and its
/// mirror image at `x = -W`, both pointing straight forward (+z). By symmetry a lean about x
/// moves each nipple only in y and z, so the nipple distance hardly changes: the phantom on
/// which a calibration from nipple distance cannot determine the material. Node sets
/// `posterior`, `nipple_left`, `nipple_right`; landmarks `LPSIS`, `RPSIS`, `T7` on a vertical
/// back line 100 mm behind the slab (L1, their midpoint, 300 mm below the nipples).
pub fn twin_breasts_on_slab(p: &BreastOnSlab) -> Mesh {
    let n = p.n + p.n % 2;
    let w = p.half_width;
    let dome2 = |x: f64, y: f64| p.dome(x - w, y) + p.dome(x + w, y) - p.skin;
    let mut mesh = slab_and_breast(p, 2 * n, n, 2.0 * w, dome2);
    let apex = |sx: f64| {
        nodes_where(&mesh, |q| {
            (q[0] - sx * w).abs() < 1e-9 && q[1].abs() < 1e-9 && (q[2] - p.h - p.skin).abs() < 1e-9
        })
    };
    let (left, right) = (apex(1.0), apex(-1.0));
    let posterior = nodes_where(&mesh, |q| (q[2] + p.thickness).abs() < 1e-9);
    mesh.node_sets.insert("posterior".into(), posterior);
    mesh.node_sets.insert("nipple_left".into(), left);
    mesh.node_sets.insert("nipple_right".into(), right);
    let back = -p.thickness - 100.0;
    for (name, q) in [
        ("LPSIS", [60.0, -300.0, back]),
        ("RPSIS", [-60.0, -300.0, back]),
        ("T7", [0.0, 150.0, back]),
    ] {
        mesh.landmarks.insert(name.into(), q);
    }
    mesh
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn twin_breasts_are_mirror_images_with_one_apex_each() {
        let m = twin_breasts_on_slab(&BreastOnSlab::default());
        m.validate().unwrap();
        let l = &m.node_sets["nipple_left"];
        let r = &m.node_sets["nipple_right"];
        assert_eq!((l.len(), r.len()), (1, 1));
        let (pl, pr) = (m.nodes[l[0]], m.nodes[r[0]]);
        assert_eq!(pl, [80.0, 0.0, 64.0]);
        assert_eq!(pr, [-80.0, 0.0, 64.0]);
        // the node cloud is symmetric about x = 0
        let mut a: Vec<[i64; 3]> = m
            .nodes
            .iter()
            .map(|p| p.map(|c| (c * 1e6).round() as i64))
            .collect();
        let mut b: Vec<[i64; 3]> = a.iter().map(|p| [-p[0], p[1], p[2]]).collect();
        a.sort();
        b.sort();
        assert_eq!(a, b);
    }

    #[test]
    fn phantom_is_valid_with_the_expected_volumes() {
        let p = BreastOnSlab::default();
        let m = breast_on_slab(&p);
        assert!(m.validate().is_ok());
        assert_eq!(m.node_sets["nipple"].len(), 1);
        let slab = 4.0 * p.half_width * p.half_height * p.thickness;
        assert!((m.region_volume("chestwall") - slab).abs() < 1e-6 * slab);
        // breast: dome pi a b h / (alpha + 1) plus the skin layer, within discretisation error
        let exact = std::f64::consts::PI * p.a * p.b * p.h / (p.alpha + 1.0)
            + 4.0 * p.half_width * p.half_height * p.skin;
        let fine = breast_on_slab(&p.refined(3));
        let v_coarse = m.region_volume("breast");
        let v_fine = fine.region_volume("breast");
        assert!((v_fine - exact).abs() < 0.01 * exact, "{v_fine} vs {exact}");
        assert!(
            (v_coarse - exact).abs() < 0.05 * exact,
            "{v_coarse} vs {exact}"
        );
    }
}
