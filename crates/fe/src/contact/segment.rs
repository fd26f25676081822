//! Node-to-segment penalty contact between two deformable surfaces: a slave node `x_s` and a
//! master triangle `(x_1, x_2, x_3)`, frictionless.
//!
//! The gap is the signed distance of the slave node from the master triangle's plane,
//! positive on the side its (outward) normal points to:
//!
//! ```text
//! a = e_1 x e_2,  e_1 = x_2 - x_1,  e_2 = x_3 - x_1,  n = a / |a|,  d = x_s - x_1      (1)
//! g = d . n                                                                            (2)
//! W = k/2 g^2  where g < 0 (penetration), 0 otherwise                                  (3)
//! r = k g dg/dx,   K = k (dg/dx dg/dx^T + g d2g/dx2)                                   (4)
//! ```
//!
//! Because the energy depends on all four nodes, (4) is its exact gradient and Hessian: the
//! master nodes receive the reaction with the moment the normal's turning carries, and the
//! tangent is consistent (symmetric). With `w = (I - n n^T) d / |a|` the gradient is
//!
//! ```text
//! dg/dd = n,  dg/de_1 = e_2 x w,  dg/de_2 = w x e_1                                    (5)
//! ```
//!
//! and the Hessian follows from `d2g/da2 = -(d a^T + a d^T)/|a|^3 - (d.a) I/|a|^3
//! + 3 (d.a) a a^T/|a|^5`, `d2g/(dd da) = (I - n n^T)/|a|` and the bilinear `a(e_1, e_2)`.
//! The pairing (which master triangle a slave node projects into) is decided outside, from the
//! barycentric coordinates of the projection returned by [`project`].

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Local unknowns: the slave node, then the three master nodes, 3 components each.
pub const NDOF: usize = 12;

/// The slave node's closest point on the master triangle's plane: the gap (Eq. 2, mm) and the
/// barycentric coordinates of the projection (all in `[0, 1]` when it falls inside).
pub fn project(xs: &Vector3<f64>, xm: &[Vector3<f64>; 3]) -> Option<(f64, [f64; 3])> {
    let (e1, e2) = (xm[1] - xm[0], xm[2] - xm[0]);
    let a = e1.cross(&e2);
    let a2 = a.norm_squared();
    if a2.is_nan() || a2 <= 0.0 {
        return None;
    }
    let n = a / a2.sqrt();
    let d = xs - xm[0];
    let g = d.dot(&n);
    let p = d - n * g;
    // barycentric of p in (e1, e2): l1 = (p x e2).n / |a|, l2 = (e1 x p).n / |a|
    let l1 = p.cross(&e2).dot(&a) / a2;
    let l2 = e1.cross(&p).dot(&a) / a2;
    Some((g, [1.0 - l1 - l2, l1, l2]))
}

/// The gap (Eq. 2), its gradient (Eq. 5) and Hessian with respect to
/// `(x_s, x_1, x_2, x_3)`, or `None` for a degenerate master triangle.
pub fn gap_derivatives(
    xs: &Vector3<f64>,
    xm: &[Vector3<f64>; 3],
) -> Option<(f64, SVector<f64, NDOF>, SMatrix<f64, NDOF, NDOF>)> {
    let (e1, e2) = (xm[1] - xm[0], xm[2] - xm[0]);
    let a = e1.cross(&e2);
    let r = a.norm();
    if r.is_nan() || r <= 0.0 {
        return None;
    }
    let n = a / r;
    let d = xs - xm[0];
    let g = d.dot(&n);
    let proj = (Matrix3::identity() - n * n.transpose()) / r;
    let w = proj * d;
    // derivatives in (d, e1, e2): da = A1 de1 + A2 de2
    let a1 = -e2.cross_matrix();
    let a2 = e1.cross_matrix();
    let grad_y: [Vector3<f64>; 3] = [n, e2.cross(&w), w.cross(&e1)];
    let da = d.dot(&a);
    let r3 = r * r * r;
    let haa = -(d * a.transpose() + a * d.transpose()) / r3 - Matrix3::identity() * (da / r3)
        + a * a.transpose() * (3.0 * da / (r3 * r * r));
    let mut hy = SMatrix::<f64, 9, 9>::zeros();
    let blocks_da = [proj * a1, proj * a2];
    let am = [a1, a2];
    for i in 0..2 {
        hy.fixed_view_mut::<3, 3>(0, 3 + 3 * i)
            .copy_from(&blocks_da[i]);
        hy.fixed_view_mut::<3, 3>(3 + 3 * i, 0)
            .copy_from(&blocks_da[i].transpose());
        for j in 0..2 {
            let blk = am[i].transpose() * haa * am[j];
            hy.fixed_view_mut::<3, 3>(3 + 3 * i, 3 + 3 * j)
                .copy_from(&blk);
        }
    }
    // the bilinear a(e1, e2): w . (de1 x de2)
    let ws = w.cross_matrix();
    let mut b12 = hy.fixed_view::<3, 3>(3, 6).into_owned();
    b12 -= ws;
    hy.fixed_view_mut::<3, 3>(3, 6).copy_from(&b12);
    let mut b21 = hy.fixed_view::<3, 3>(6, 3).into_owned();
    b21 += ws;
    hy.fixed_view_mut::<3, 3>(6, 3).copy_from(&b21);
    // (d, e1, e2) = T (x_s, x_1, x_2, x_3): d = x_s - x_1, e1 = x_2 - x_1, e2 = x_3 - x_1
    let mut t = SMatrix::<f64, 9, NDOF>::zeros();
    for k in 0..3 {
        t[(k, k)] = 1.0;
        t[(k, 3 + k)] = -1.0;
        t[(3 + k, 6 + k)] = 1.0;
        t[(3 + k, 3 + k)] = -1.0;
        t[(6 + k, 9 + k)] = 1.0;
        t[(6 + k, 3 + k)] = -1.0;
    }
    let mut gy = SVector::<f64, 9>::zeros();
    for i in 0..3 {
        for k in 0..3 {
            gy[3 * i + k] = grad_y[i][k];
        }
    }
    let grad = t.transpose() * gy;
    let hess = t.transpose() * hy * t;
    Some((g, grad, hess))
}

/// One slave–master pair's penalty response (Eqs. 3–4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairResponse {
    pub gap: f64,
    pub energy: f64,
    pub residual: SVector<f64, NDOF>,
    pub tangent: SMatrix<f64, NDOF, NDOF>,
}

/// The penalty `k` (mN/mm per slave node) response of a touching pair; `None` when the node
/// is on the free side (`g + allowance > 0`) or the triangle is degenerate. A node exactly on
/// the plane (`g = 0`, surfaces meshed in contact) carries no force but the contact
/// stiffness, so a body that only contact holds has a regular tangent from the first
/// iteration. `allowance` (mm, >= 0) is penetration that costs nothing (an interference the
/// surfaces were generated with, being removed over the load ramp): Eqs. 3–4 with
/// `g + allowance` for `g`. The reported `gap` is `g + allowance`.
pub fn pair_response(
    xs: &Vector3<f64>,
    xm: &[Vector3<f64>; 3],
    k: f64,
    allowance: f64,
) -> Option<PairResponse> {
    let (g, dg, hg) = gap_derivatives(xs, xm)?;
    let g = g + allowance;
    if g > 0.0 || !g.is_finite() {
        return None;
    }
    Some(PairResponse {
        gap: g,
        energy: 0.5 * k * g * g,
        residual: dg * (k * g),
        tangent: (dg * dg.transpose() + hg * g) * k,
    })
}

/// Local unknowns of a slave point: the three nodes of its slave facet, then the three
/// master nodes.
pub const POINT_NDOF: usize = 18;

/// One slave point's penalty response ([`point_response`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointResponse {
    pub gap: f64,
    pub energy: f64,
    pub residual: SVector<f64, POINT_NDOF>,
    pub tangent: SMatrix<f64, POINT_NDOF, POINT_NDOF>,
}

/// The penalty response of a point `x_p = sum_a N_a x_a` of a slave facet (nodes `xa`,
/// shape values `shape`) against a master triangle: [`pair_response`] at `x_p`, carried to
/// the facet's nodes by `dx_p / dx_a = N_a I`. A node-to-segment pair is the point
/// `shape = (1, 0, 0)` at the node.
pub fn point_response(
    xa: &[Vector3<f64>; 3],
    shape: &[f64; 3],
    xm: &[Vector3<f64>; 3],
    k: f64,
    allowance: f64,
) -> Option<PointResponse> {
    let xp: Vector3<f64> = (0..3).map(|a| xa[a] * shape[a]).sum();
    let c = pair_response(&xp, xm, k, allowance)?;
    // T (12 x 18): rows (x_p, x_m), columns (x_a, x_m)
    let mut t = SMatrix::<f64, NDOF, POINT_NDOF>::zeros();
    for a in 0..3 {
        for i in 0..3 {
            t[(i, 3 * a + i)] = shape[a];
        }
    }
    for j in 0..9 {
        t[(3 + j, 9 + j)] = 1.0;
    }
    Some(PointResponse {
        gap: c.gap,
        energy: c.energy,
        residual: t.transpose() * c.residual,
        tangent: t.transpose() * c.tangent * t,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pair() -> (Vector3<f64>, [Vector3<f64>; 3]) {
        (
            Vector3::new(0.9, 0.8, -0.3),
            [
                Vector3::new(0.0, 0.1, 0.05),
                Vector3::new(2.1, -0.2, 0.3),
                Vector3::new(0.2, 1.9, -0.2),
            ],
        )
    }

    fn unpack(v: &SVector<f64, NDOF>) -> (Vector3<f64>, [Vector3<f64>; 3]) {
        let p = |i: usize| Vector3::new(v[3 * i], v[3 * i + 1], v[3 * i + 2]);
        (p(0), [p(1), p(2), p(3)])
    }

    fn pack(xs: &Vector3<f64>, xm: &[Vector3<f64>; 3]) -> SVector<f64, NDOF> {
        SVector::from_fn(|i, _| if i < 3 { xs[i] } else { xm[i / 3 - 1][i % 3] })
    }

    /// Gradient and Hessian of the gap, and residual and tangent of the penalty, against
    /// central differences (relative error below 1e-6).
    #[test]
    fn gap_and_penalty_derivatives_match_finite_differences() {
        let (xs, xm) = pair();
        let x0 = pack(&xs, &xm);
        let k = 37.0;
        let (g, dg, hg) = gap_derivatives(&xs, &xm).unwrap();
        assert!(g < 0.0, "the test pair penetrates");
        let c = pair_response(&xs, &xm, k, 0.1).unwrap();
        let h = 1e-6;
        for j in 0..NDOF {
            let (mut xp, mut xm_) = (x0, x0);
            xp[j] += h;
            xm_[j] -= h;
            let (sp, mp) = unpack(&xp);
            let (sm, mm) = unpack(&xm_);
            let (gp, dgp, _) = gap_derivatives(&sp, &mp).unwrap();
            let (gm, dgm, _) = gap_derivatives(&sm, &mm).unwrap();
            let fd = (gp - gm) / (2.0 * h);
            assert!(
                (fd - dg[j]).abs() < 1e-6 * dg.amax(),
                "dg[{j}] {fd} vs {}",
                dg[j]
            );
            let (cp, cm) = (
                pair_response(&sp, &mp, k, 0.1).unwrap(),
                pair_response(&sm, &mm, k, 0.1).unwrap(),
            );
            let de = (cp.energy - cm.energy) / (2.0 * h);
            assert!((de - c.residual[j]).abs() < 1e-6 * c.residual.amax());
            for i in 0..NDOF {
                let fh = (dgp[i] - dgm[i]) / (2.0 * h);
                assert!(
                    (fh - hg[(i, j)]).abs() < 1e-6 * hg.amax(),
                    "H[{i},{j}] {fh} vs {}",
                    hg[(i, j)]
                );
                let fk = (cp.residual[i] - cm.residual[i]) / (2.0 * h);
                assert!((fk - c.tangent[(i, j)]).abs() < 1e-6 * c.tangent.amax());
            }
        }
    }

    /// A facet point's residual and tangent against central differences over all 18
    /// unknowns.
    #[test]
    fn point_derivatives_match_finite_differences() {
        let (_, xm) = pair();
        let xa = [
            Vector3::new(0.2, 0.3, -0.5),
            Vector3::new(1.9, 0.6, -0.1),
            Vector3::new(0.7, 1.5, -0.4),
        ];
        let shape = [0.2, 0.5, 0.3];
        let k = 11.0;
        let c = point_response(&xa, &shape, &xm, k, 0.05).unwrap();
        let h = 1e-6;
        let at = |j: usize, d: f64| {
            let (mut a, mut m) = (xa, xm);
            if j < 9 {
                a[j / 3][j % 3] += d;
            } else {
                m[(j - 9) / 3][j % 3] += d;
            }
            point_response(&a, &shape, &m, k, 0.05).unwrap()
        };
        for j in 0..POINT_NDOF {
            let (p, m) = (at(j, h), at(j, -h));
            let de = (p.energy - m.energy) / (2.0 * h);
            assert!(
                (de - c.residual[j]).abs() < 1e-6 * c.residual.amax(),
                "r[{j}]"
            );
            for i in 0..POINT_NDOF {
                let fk = (p.residual[i] - m.residual[i]) / (2.0 * h);
                assert!(
                    (fk - c.tangent[(i, j)]).abs() < 1e-6 * c.tangent.amax(),
                    "K[{i},{j}] {fk} vs {}",
                    c.tangent[(i, j)]
                );
            }
        }
    }

    /// The pair's forces balance (no net force or moment on the pair: the penalty is an
    /// internal interaction), and a node above the triangle feels nothing.
    #[test]
    fn forces_balance_and_the_free_side_is_free() {
        let (xs, xm) = pair();
        let c = pair_response(&xs, &xm, 10.0, 0.0).unwrap();
        let (fs, fm) = unpack(&c.residual);
        let net = fs + fm[0] + fm[1] + fm[2];
        assert!(net.norm() < 1e-12 * fs.norm(), "net force {net}");
        let moment = xs.cross(&fs) + (0..3).map(|i| xm[i].cross(&fm[i])).sum::<Vector3<f64>>();
        assert!(
            moment.norm() < 1e-12 * fs.norm() * 3.0,
            "net moment {moment}"
        );
        let above = Vector3::new(0.9, 0.8, 1.0);
        assert!(pair_response(&above, &xm, 10.0, 0.0).is_none());
        // an allowance deeper than the penetration frees the node
        let (g, _) = project(&xs, &xm).unwrap();
        assert!(pair_response(&xs, &xm, 10.0, -g + 1e-9).is_none());
        let (g, l) = project(&xs, &xm).unwrap();
        assert!((g - gap_derivatives(&xs, &xm).unwrap().0).abs() < 1e-14);
        assert!(l.iter().all(|&v| (0.0..=1.0).contains(&v)));
        assert!((l.iter().sum::<f64>() - 1.0).abs() < 1e-14);
        // the projection reproduces the point: sum l_a x_a + g n = x_s
        let n = (xm[1] - xm[0]).cross(&(xm[2] - xm[0])).normalize();
        let p: Vector3<f64> = (0..3).map(|i| xm[i] * l[i]).sum::<Vector3<f64>>() + n * g;
        assert!((p - xs).norm() < 1e-12);
    }
}
