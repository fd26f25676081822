//! Quadratic mixed tet (Taylor–Hood P2–P1): quadratic displacement on the 10-node tet,
//! linear continuous pressure on the vertices, four-point integration (exact for the
//! linearised stiffness, coupling and pressure-mass terms on straight-sided tets). Inf–sup
//! stable and second-order accurate: the high-accuracy choice for nearly incompressible
//! tissue, at about 6x the unknowns of the MINI element on the same mesh.
//!
//! Energy as for the MINI element:
//! `Pi_e(u, p) = int [ W_iso(C_bar) + p (J - 1) - p^2 / (2K) ] dV - int rho g . u dV`.

use super::kinematics::{geometric_factor, strain_displacement};
use super::mixed_point::mixed_point;
use super::{ElementFailure, ElementOutput, TetGeometry};
use crate::material::Material;
use crate::mesh::quadratic::TET10_EDGES;
use crate::quadrature::{TET4_POINTS, TET4_WEIGHTS};
use multiversion::multiversion;
use nalgebra::{Matrix3, SMatrix, Vector3};

/// Local unknowns: 10 nodes x 3 displacement components (node-major), then 4 pressures.
pub const NDOF: usize = 34;

/// Values and reference gradients of the ten quadratic shape functions at barycentric `l`.
#[inline]
pub fn shape_functions(geom: &TetGeometry, l: &[f64; 4]) -> ([f64; 10], [Vector3<f64>; 10]) {
    let mut n = [0.0; 10];
    let mut g = [Vector3::zeros(); 10];
    for i in 0..4 {
        n[i] = l[i] * (2.0 * l[i] - 1.0);
        g[i] = geom.grad[i] * (4.0 * l[i] - 1.0);
    }
    for (e, &[a, b]) in TET10_EDGES.iter().enumerate() {
        n[4 + e] = 4.0 * l[a] * l[b];
        g[4 + e] = (geom.grad[b] * l[a] + geom.grad[a] * l[b]) * 4.0;
    }
    (n, g)
}

#[multiversion(targets("x86_64+avx2+fma"))]
pub fn tet10(
    geom: &TetGeometry,
    u: &[Vector3<f64>; 10],
    p: &[f64; 4],
    material: &Material,
    body_force: &Vector3<f64>,
    out: &mut ElementOutput<NDOF>,
) -> Result<(), ElementFailure> {
    out.energy = 0.0;
    out.residual.fill(0.0);
    out.tangent.fill(0.0);
    let v = geom.volume;
    let inv_k = 1.0 / material.bulk_modulus;
    for (l, wq) in TET4_POINTS.iter().zip(TET4_WEIGHTS) {
        let w = wq * v;
        let (n, g) = shape_functions(geom, l);
        let mut f = Matrix3::identity();
        for a in 0..10 {
            f += u[a] * g[a].transpose();
        }
        let pq: f64 = (0..4).map(|c| l[c] * p[c]).sum();
        let mp = mixed_point(material, &f, pq)?;
        let (j, s, cc, jc) = (mp.jacobian, mp.stress, mp.tangent, mp.j_cinv);
        out.energy += w * mp.energy;
        let bm: [SMatrix<f64, 6, 3>; 10] = std::array::from_fn(|a| strain_displacement(&f, &g[a]));
        for a in 0..10 {
            out.energy -= w * n[a] * body_force.dot(&u[a]);
            let ra = bm[a].transpose() * s * w - body_force * (w * n[a]);
            let pa = bm[a].transpose() * jc * w;
            let cba = cc * bm[a];
            for k in 0..3 {
                out.residual[3 * a + k] += ra[k];
                for cn in 0..4 {
                    out.tangent[(3 * a + k, 30 + cn)] += pa[k] * l[cn];
                    out.tangent[(30 + cn, 3 * a + k)] += pa[k] * l[cn];
                }
            }
            for b in a..10 {
                let kab = bm[b].transpose() * cba * w; // rows: b, columns: a
                let geo = w * geometric_factor(&g[b], &s, &g[a]);
                for i in 0..3 {
                    for k in 0..3 {
                        let val = kab[(i, k)] + if i == k { geo } else { 0.0 };
                        out.tangent[(3 * b + i, 3 * a + k)] += val;
                        if b != a {
                            out.tangent[(3 * a + k, 3 * b + i)] += val;
                        }
                    }
                }
            }
        }
        for cn in 0..4 {
            out.residual[30 + cn] += w * l[cn] * ((j - 1.0) - pq * inv_k);
            for dn in 0..4 {
                out.tangent[(30 + cn, 30 + dn)] -= w * l[cn] * l[dn] * inv_k;
            }
        }
    }
    Ok(())
}
