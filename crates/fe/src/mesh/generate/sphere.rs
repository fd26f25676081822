//! One octant of a thick spherical shell `A <= r <= B`, from three cube-sphere patches
//! (equiangular map), each a structured block. Node sets `x0`, `y0`, `z0` (symmetry planes),
//! facet sets `inner`, `outer`.

use super::{facets_where, merge_blocks, nodes_where, structured_block};
use crate::mesh::Mesh;
use std::f64::consts::FRAC_PI_4;

/// `n` cells along each patch edge, `nr` through the thickness.
pub fn sphere_shell_octant(inner: f64, outer: f64, n: usize, nr: usize) -> Mesh {
    let point = |d: [f64; 3], w: f64| {
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        let r = inner + (outer - inner) * w;
        d.map(|c| c / len * r)
    };
    let t = |s: f64| (FRAC_PI_4 * s).tan();
    // Patch parameter order keeps shared edges in the same index direction (see module doc
    // of `generate`): X uses (y, z), Y uses (x, z), Z uses (x, y).
    let px = structured_block(n, n, nr, |u, v, w| point([1.0, t(u), t(v)], w));
    let py = structured_block(n, n, nr, |u, v, w| point([t(u), 1.0, t(v)], w));
    let pz = structured_block(n, n, nr, |u, v, w| point([t(u), t(v), 1.0], w));
    let mut mesh = merge_blocks(vec![px, py, pz], 1e-7 * inner);
    let tol = 1e-7 * inner;
    for (name, axis) in [("x0", 0), ("y0", 1), ("z0", 2)] {
        let set = nodes_where(&mesh, |p| p[axis].abs() < tol);
        mesh.node_sets.insert(name.into(), set);
    }
    let r = |p: &[f64; 3]| (p[0] * p[0] + p[1] * p[1] + p[2] * p[2]).sqrt();
    let inner_f = facets_where(&mesh, |p| (r(p) - inner).abs() < 1e-6 * inner);
    let outer_f = facets_where(&mesh, |p| (r(p) - outer).abs() < 1e-6 * outer);
    let inner_n = nodes_where(&mesh, |p| (r(p) - inner).abs() < 1e-6 * inner);
    mesh.facet_sets.insert("inner".into(), inner_f);
    mesh.facet_sets.insert("outer".into(), outer_f);
    mesh.node_sets.insert("inner".into(), inner_n);
    mesh
}
