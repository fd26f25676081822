//! Surface loads on triangles: follower pressure (with its load stiffness) and dead traction.

use nalgebra::{SMatrix, Vector3};

/// Residual contribution (`-f_ext`) and its tangent for a follower pressure `p` (kPa) on the
/// current triangle `x` (outward oriented): `f_ext,a = -p/6 (x2 - x1) x (x3 - x1)` for each of
/// the three nodes, so `r_a = p/6 n2` and `dr_a/dx_b = p/6 [w_b]x` with
/// `w_1 = x3 - x2`, `w_2 = x1 - x3`, `w_3 = x2 - x1`. The block is unsymmetric unless the
/// loaded surface is closed.
#[inline]
pub fn follower_pressure(x: &[Vector3<f64>; 3], p: f64) -> ([Vector3<f64>; 3], SMatrix<f64, 9, 9>) {
    let n2 = (x[1] - x[0]).cross(&(x[2] - x[0]));
    let r = [n2 * (p / 6.0); 3];
    let w = [x[2] - x[1], x[0] - x[2], x[1] - x[0]];
    let mut k = SMatrix::<f64, 9, 9>::zeros();
    for b in 0..3 {
        let blk = w[b].cross_matrix() * (p / 6.0);
        for a in 0..3 {
            k.fixed_view_mut::<3, 3>(3 * a, 3 * b).copy_from(&blk);
        }
    }
    (r, k)
}

/// Nodal forces of a dead traction `t` (kPa) on the reference triangle `x0`: `t A0 / 3` each.
#[inline]
pub fn dead_traction(x0: &[Vector3<f64>; 3], t: &Vector3<f64>) -> Vector3<f64> {
    let area = 0.5 * (x0[1] - x0[0]).cross(&(x0[2] - x0[0])).norm();
    t * (area / 3.0)
}

/// Values and `(xi, eta)` derivatives of the six quadratic triangle shape functions (vertices,
/// then edges (0,1), (1,2), (2,0)) at barycentric `l`, with `xi = l[1]`, `eta = l[2]`.
#[inline]
fn triangle6_shape(l: &[f64; 3]) -> ([f64; 6], [[f64; 2]; 6]) {
    let (a, b, c) = (l[0], l[1], l[2]);
    let n = [
        a * (2.0 * a - 1.0),
        b * (2.0 * b - 1.0),
        c * (2.0 * c - 1.0),
        4.0 * a * b,
        4.0 * b * c,
        4.0 * c * a,
    ];
    let d = [
        [-(4.0 * a - 1.0), -(4.0 * a - 1.0)],
        [4.0 * b - 1.0, 0.0],
        [0.0, 4.0 * c - 1.0],
        [4.0 * (a - b), -4.0 * b],
        [4.0 * c, 4.0 * b],
        [-4.0 * c, 4.0 * (a - c)],
    ];
    (n, d)
}

/// Follower pressure on a curved 6-node triangle, by the degree-4 rule:
/// `r_a = p int N_a (x_xi x x_eta) dxi deta` and
/// `dr_a/dx_b = p int N_a (N_b,eta [x_xi]x - N_b,xi [x_eta]x) dxi deta`.
pub fn follower_pressure6(
    x: &[Vector3<f64>; 6],
    p: f64,
) -> ([Vector3<f64>; 6], SMatrix<f64, 18, 18>) {
    use crate::quadrature::{TRI6_POINTS, TRI6_WEIGHTS};
    let mut r = [Vector3::zeros(); 6];
    let mut k = SMatrix::<f64, 18, 18>::zeros();
    for (l, wq) in TRI6_POINTS.iter().zip(TRI6_WEIGHTS) {
        let w = 0.5 * wq * p;
        let (n, d) = triangle6_shape(l);
        let mut xi = Vector3::zeros();
        let mut eta = Vector3::zeros();
        for a in 0..6 {
            xi += x[a] * d[a][0];
            eta += x[a] * d[a][1];
        }
        let normal = xi.cross(&eta);
        let (sxi, seta) = (xi.cross_matrix(), eta.cross_matrix());
        for a in 0..6 {
            r[a] += normal * (w * n[a]);
            for b in 0..6 {
                let blk = (sxi * d[b][1] - seta * d[b][0]) * (w * n[a]);
                let mut v = k.fixed_view_mut::<3, 3>(3 * a, 3 * b);
                v += blk;
            }
        }
    }
    (r, k)
}

/// Nodal forces of a dead traction on a straight 6-node triangle: 0 at the vertices,
/// `t A0 / 3` at each edge node.
pub fn dead_traction6(x0: &[Vector3<f64>; 6], t: &Vector3<f64>) -> [Vector3<f64>; 6] {
    let area = 0.5 * (x0[1] - x0[0]).cross(&(x0[2] - x0[0])).norm();
    let e = t * (area / 3.0);
    [
        Vector3::zeros(),
        Vector3::zeros(),
        Vector3::zeros(),
        e,
        e,
        e,
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quadratic_follower_pressure_tangent_and_flat_limit() {
        let x3 = [
            Vector3::new(0.1, 0.0, 0.2),
            Vector3::new(1.2, 0.1, -0.1),
            Vector3::new(0.2, 0.9, 0.3),
        ];
        // straight T6: the same total force as the T3, all on the edge nodes
        let mid = |a: usize, b: usize| (x3[a] + x3[b]) * 0.5;
        let flat = [x3[0], x3[1], x3[2], mid(0, 1), mid(1, 2), mid(2, 0)];
        let (r6, _) = follower_pressure6(&flat, 0.7);
        let (r3, _) = follower_pressure(&x3, 0.7);
        let t6: Vector3<f64> = r6.iter().sum();
        let t3: Vector3<f64> = r3.iter().sum();
        assert!((t6 - t3).norm() < 1e-13);
        assert!(
            r6[0].norm() < 1e-13,
            "vertices of a flat T6 carry no pressure load"
        );
        // curved: FD check of the tangent
        let mut x = flat;
        x[3] += Vector3::new(0.05, -0.1, 0.2);
        x[5] += Vector3::new(-0.03, 0.04, 0.1);
        let (_, k) = follower_pressure6(&x, 0.7);
        let h = 1e-6;
        for b in 0..6 {
            for j in 0..3 {
                let (mut xp, mut xm) = (x, x);
                xp[b][j] += h;
                xm[b][j] -= h;
                let (rp, _) = follower_pressure6(&xp, 0.7);
                let (rm, _) = follower_pressure6(&xm, 0.7);
                for a in 0..6 {
                    for i in 0..3 {
                        let fd = (rp[a][i] - rm[a][i]) / (2.0 * h);
                        assert!((fd - k[(3 * a + i, 3 * b + j)]).abs() < 1e-8);
                    }
                }
            }
        }
    }

    #[test]
    fn follower_pressure_tangent_matches_finite_differences() {
        let x = [
            Vector3::new(0.1, 0.0, 0.2),
            Vector3::new(1.2, 0.1, -0.1),
            Vector3::new(0.2, 0.9, 0.3),
        ];
        let p = 0.7;
        let (r0, k) = follower_pressure(&x, p);
        let h = 1e-6;
        for b in 0..3 {
            for j in 0..3 {
                let (mut xp, mut xm) = (x, x);
                xp[b][j] += h;
                xm[b][j] -= h;
                let (rp, _) = follower_pressure(&xp, p);
                let (rm, _) = follower_pressure(&xm, p);
                for a in 0..3 {
                    for i in 0..3 {
                        let fd = (rp[a][i] - rm[a][i]) / (2.0 * h);
                        assert!((fd - k[(3 * a + i, 3 * b + j)]).abs() < 1e-8);
                    }
                }
            }
        }
        // total force = -p * area * normal
        let total: Vector3<f64> = r0.iter().sum();
        let n = (x[1] - x[0]).cross(&(x[2] - x[0]));
        assert!((total - n * (p / 2.0)).norm() < 1e-14);
    }

    #[test]
    fn dead_traction_totals_traction_times_area() {
        let x = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(0.0, 3.0, 0.0),
        ];
        let f = dead_traction(&x, &Vector3::new(0.0, 1.5, 0.0));
        assert!((3.0 * f[1] - 1.5 * 3.0).abs() < 1e-14);
    }
}
