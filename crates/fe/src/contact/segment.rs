//! Node-to-segment penalty contact between two deformable surfaces: a slave node `x_s` and a
//! master triangle `(x_1, x_2, x_3)`; the normal penalty (Eqs. 1–5) and Coulomb friction
//! (Eqs. 6–8, [`friction_response`]).
//!
//! The gap is the signed distance of the slave node from the master triangle's plane,
//! positive on the side its (outward) normal points to:
//!
//! ```text
//! a = e_1 x e_2,  e_1 = x_2 - x_1,  e_2 = x_3 - x_1,  n = a / |a|,  d = x_s - x_1      (1)
//! g = d . n                                                                            (2)
//! W = k/2 g^2  where g < 0 (penetration), 0 otherwise (smoothed: Eq. 3a, [`Penalty`])  (3)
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

use crate::hyper_dual::{cross, dot, sub, Real};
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

/// The penalty law of one slave point: stiffness `k` (mN/mm), an `allowance` of
/// penetration that costs nothing (mm, >= 0: an interference the surfaces were generated
/// with, being removed over the load ramp) and a `smoothing` width `eps` (mm, >= 0). With
/// the penetration `h = -(g + allowance)` the energy is
///
/// ```text
/// phi(h) = 0                          h <= -eps
///        = k (h + eps)^3 / (12 eps)   |h| < eps                                   (3a)
///        = k h^2 / 2 + k eps^2 / 6    h >= eps
/// ```
///
/// which is Eq. 3 shifted by a constant beyond `eps`, and twice continuously differentiable:
/// the stiffness `phi''` ramps from 0 to `k` over `|h| < eps` instead of jumping, so Newton
/// does not cycle between a node's touching and free states. `eps = 0` is Eq. 3 itself; a
/// node exactly on the plane (`h = 0`, surfaces meshed in contact) then carries no force
/// but the contact stiffness, so a body that only contact holds has a regular tangent from
/// the first iteration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Penalty {
    pub k: f64,
    pub allowance: f64,
    pub smoothing: f64,
}

impl Penalty {
    /// `(phi, phi', phi'')` at penetration `h`, or `None` where the point is free.
    pub fn law(&self, h: f64) -> Option<(f64, f64, f64)> {
        let (k, e) = (self.k, self.smoothing);
        if !h.is_finite() || h < -e || (e == 0.0 && h < 0.0) {
            return None;
        }
        if h >= e {
            return Some((0.5 * k * h * h + k * e * e / 6.0, k * h, k));
        }
        let s = h + e;
        Some((
            k * s * s * s / (12.0 * e),
            k * s * s / (4.0 * e),
            k * s / (2.0 * e),
        ))
    }
}

/// The penalty response of a pair (Eqs. 3a, 4): `W = phi(h)`, `r = -phi'(h) dg/dx`,
/// `K = phi''(h) dg/dx dg/dx^T - phi'(h) d2g/dx2`; `None` when the point is free or the
/// triangle is degenerate. The reported `gap` is `g + allowance`.
pub fn pair_response(
    xs: &Vector3<f64>,
    xm: &[Vector3<f64>; 3],
    law: &Penalty,
) -> Option<PairResponse> {
    let (g, dg, hg) = gap_derivatives(xs, xm)?;
    let g = g + law.allowance;
    let (w, w1, w2) = law.law(-g)?;
    Some(PairResponse {
        gap: g,
        energy: w,
        residual: dg * (-w1),
        tangent: dg * dg.transpose() * w2 - hg * w1,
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

/// `T` (12 x 18) carrying a pair's unknowns `(x_p, x_m)` to a facet point's `(x_a, x_m)`:
/// `dx_p / dx_a = N_a I`, the master nodes unchanged.
fn facet_map(shape: &[f64; 3]) -> SMatrix<f64, NDOF, POINT_NDOF> {
    let mut t = SMatrix::<f64, NDOF, POINT_NDOF>::zeros();
    for a in 0..3 {
        for i in 0..3 {
            t[(i, 3 * a + i)] = shape[a];
        }
    }
    for j in 0..9 {
        t[(3 + j, 9 + j)] = 1.0;
    }
    t
}

/// The penalty response of a point `x_p = sum_a N_a x_a` of a slave facet (nodes `xa`,
/// shape values `shape`) against a master triangle: [`pair_response`] at `x_p`, carried to
/// the facet's nodes by `dx_p / dx_a = N_a I`. A node-to-segment pair is the point
/// `shape = (1, 0, 0)` at the node.
pub fn point_response(
    xa: &[Vector3<f64>; 3],
    shape: &[f64; 3],
    xm: &[Vector3<f64>; 3],
    law: &Penalty,
) -> Option<PointResponse> {
    let xp: Vector3<f64> = (0..3).map(|a| xa[a] * shape[a]).sum();
    let c = pair_response(&xp, xm, law)?;
    // T (12 x 18): rows (x_p, x_m), columns (x_a, x_m)
    let t = facet_map(shape);
    Some(PointResponse {
        gap: c.gap,
        energy: c.energy,
        residual: t.transpose() * c.residual,
        tangent: t.transpose() * c.tangent * t,
    })
}

/// Half-width, in barycentric coordinates, of the band across a master triangle's edges over
/// which a point's contact with it fades ([`blended_point_response`]).
pub const EDGE_BLEND: f64 = 0.1;

/// The weight of a point whose projection has smallest barycentric coordinate `l`: 0 below
/// `-EDGE_BLEND`, 1 above it, the quintic smoothstep between (twice differentiable, and
/// `w(l) + w(-l) = 1`, so across an edge shared by two coplanar triangles the weights add
/// up to one).
pub(crate) fn edge_weight<S: Real>(l: S) -> S {
    let lv = l.value();
    if lv <= -EDGE_BLEND {
        return S::from(0.0);
    }
    if lv >= EDGE_BLEND {
        return S::from(1.0);
    }
    let s = (l + S::from(EDGE_BLEND)) / S::from(2.0 * EDGE_BLEND);
    s * s * s * (s * (s * S::from(6.0) - S::from(15.0)) + S::from(10.0))
}

/// `phi(h)` of Eq. 3a for any [`Real`].
fn penalty_energy<S: Real>(law: &Penalty, h: S) -> S {
    let (k, e) = (S::from(law.k), law.smoothing);
    let hv = h.value();
    if hv >= e {
        k * h * h * S::from(0.5) + S::from(law.k * e * e / 6.0)
    } else if e > 0.0 && hv > -e {
        let s = h + S::from(e);
        k * s * s * s / S::from(12.0 * e)
    } else {
        S::from(0.0)
    }
}

/// The blended energy `w(l_min) phi(-(g + allowance))` of a point `q[0..3]` against the
/// triangle `q[3..12]`, for any [`Real`].
fn blended_energy<S: Real>(q: &[S; 12], law: &Penalty) -> S {
    let v = |i: usize| [q[3 * i], q[3 * i + 1], q[3 * i + 2]];
    let (xp, x1) = (v(0), v(1));
    let (e1, e2) = (sub(&v(2), &x1), sub(&v(3), &x1));
    let a = cross(&e1, &e2);
    let a2 = dot(&a, &a);
    let d = sub(&xp, &x1);
    let da = dot(&d, &a);
    let g = da / a2.sqrt();
    // the projection p = d - a (d.a)/|a|^2 and its barycentric coordinates
    let f = da / a2;
    let pr = [d[0] - a[0] * f, d[1] - a[1] * f, d[2] - a[2] * f];
    let l1 = dot(&cross(&pr, &e2), &a) / a2;
    let l2 = dot(&cross(&e1, &pr), &a) / a2;
    let l0 = S::from(1.0) - l1 - l2;
    let mut lmin = l0;
    for l in [l1, l2] {
        if l.value() < lmin.value() {
            lmin = l;
        }
    }
    edge_weight(lmin) * penalty_energy(law, -(g + S::from(law.allowance)))
}

/// [`point_response`] with the contact faded out across the master triangle's edges: the
/// energy is `w(l_min) phi(h)` ([`edge_weight`] of the projection's smallest barycentric
/// coordinate), so a point sliding off a free edge of the master (a band's rim) lets go
/// smoothly instead of at once, and one sliding across an edge to the neighbouring triangle
/// hands over from one to the other. Inside the band (`|l_min| < EDGE_BLEND`) the exact
/// gradient and Hessian come from hyper-dual numbers; beyond it this is [`point_response`].
pub fn blended_point_response(
    xa: &[Vector3<f64>; 3],
    shape: &[f64; 3],
    xm: &[Vector3<f64>; 3],
    law: &Penalty,
) -> Option<PointResponse> {
    let xp: Vector3<f64> = (0..3).map(|a| xa[a] * shape[a]).sum();
    let (g, l) = project(&xp, xm)?;
    let lmin = l.iter().copied().fold(f64::INFINITY, f64::min);
    if lmin <= -EDGE_BLEND {
        return None;
    }
    if lmin >= EDGE_BLEND {
        return point_response(xa, shape, xm, law);
    }
    law.law(-(g + law.allowance))?;
    let q: [f64; 12] = std::array::from_fn(|i| if i < 3 { xp[i] } else { xm[(i - 3) / 3][i % 3] });
    let (w, r12, k12) = crate::hyper_dual::gradient_and_hessian(&q, |z| blended_energy(z, law));
    let t = facet_map(shape);
    let r = SVector::<f64, NDOF>::from_fn(|i, _| r12[i]);
    let k = SMatrix::<f64, NDOF, NDOF>::from_fn(|i, j| k12[i][j]);
    Some(PointResponse {
        gap: g + law.allowance,
        energy: w,
        residual: t.transpose() * r,
        tangent: t.transpose() * k * t,
    })
}

/// The state of Coulomb friction at one slave point over one increment, held fixed while
/// Newton solves it (the normal force and the slip plane lagged, the return mapping done at
/// the increment's end: [`super::pairing::ContactSet::commit`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Friction {
    /// Coulomb coefficient.
    pub mu: f64,
    /// Tangential penalty, mN/mm (the point's normal penalty).
    pub k: f64,
    /// Normal force of the last converged state, mN.
    pub normal_force: f64,
    /// Where the point sticks, as barycentric coordinates on the master triangle.
    pub anchor: [f64; 3],
    /// The master triangle's unit normal at the last converged state.
    pub normal: Vector3<f64>,
}

/// Regularized Coulomb friction of a facet point against the master triangle it is anchored
/// on. With the anchor `X_a = sum_i xi_i x_i` moving with the master and the lagged normal
/// `n`, the slip since the anchor and the increment's friction potential are
///
/// ```text
/// s = (I - n n^T) (x_p - X_a)                                                         (6)
/// W = k/2 |s|^2                       |s| <= s_c = mu F_N / k   (stick)               (7)
///   = mu F_N (|s| - s_c / 2)          |s| >  s_c                (slip)
/// r = B^T W'(s),  K = B^T W''(s) B,  B = ds/dx = (I - n n^T) [I, -xi_1 I, -xi_2 I, -xi_3 I] (8)
/// ```
///
/// with `W' = k s` or `mu F_N s/|s|`, `W'' = k I` or `(mu F_N / |s|) (I - s s^T/|s|^2)`:
/// the traction is the elastic one while it is below `mu F_N` and `mu F_N` along the slip
/// beyond (the return mapping of Coulomb's law with a tangential penalty, in potential
/// form, so the tangent is symmetric and the line search sees an energy). The normal force
/// and plane are lagged by one increment, the usual staggering for penalty friction.
pub fn friction_response(
    xa: &[Vector3<f64>; 3],
    shape: &[f64; 3],
    xm: &[Vector3<f64>; 3],
    f: &Friction,
) -> Option<PointResponse> {
    if !(f.mu > 0.0 && f.k > 0.0 && f.normal_force > 0.0) {
        return None;
    }
    let xp: Vector3<f64> = (0..3).map(|a| xa[a] * shape[a]).sum();
    let anchor: Vector3<f64> = (0..3).map(|i| xm[i] * f.anchor[i]).sum();
    let proj = Matrix3::identity() - f.normal * f.normal.transpose();
    let s = proj * (xp - anchor);
    let norm = s.norm();
    let limit = f.mu * f.normal_force;
    let sc = limit / f.k;
    let (energy, w1, w2) = if norm <= sc {
        (0.5 * f.k * norm * norm, s * f.k, Matrix3::identity() * f.k)
    } else {
        let u = s / norm;
        (
            limit * (norm - 0.5 * sc),
            u * limit,
            (Matrix3::identity() - u * u.transpose()) * (limit / norm),
        )
    };
    let mut b = SMatrix::<f64, 3, NDOF>::zeros();
    b.fixed_view_mut::<3, 3>(0, 0).copy_from(&proj);
    for i in 0..3 {
        b.fixed_view_mut::<3, 3>(0, 3 + 3 * i)
            .copy_from(&(proj * -f.anchor[i]));
    }
    let t = facet_map(shape);
    let bt = b * t;
    let g = project(&xp, xm).map_or(0.0, |(g, _)| g);
    Some(PointResponse {
        gap: g,
        energy,
        residual: bt.transpose() * w1,
        tangent: bt.transpose() * w2 * bt,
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
        let law = |allowance: f64| Penalty {
            k,
            allowance,
            smoothing: 0.0,
        };
        let c = pair_response(&xs, &xm, &law(0.1)).unwrap();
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
                pair_response(&sp, &mp, &law(0.1)).unwrap(),
                pair_response(&sm, &mm, &law(0.1)).unwrap(),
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

    /// A point response `c` at `(xa, xm)` against central differences of `eval` over all 18
    /// unknowns: the residual is the energy's gradient and the tangent the residual's
    /// (relative error below 1e-6).
    fn assert_matches_finite_differences(
        label: &str,
        xa: &[Vector3<f64>; 3],
        xm: &[Vector3<f64>; 3],
        c: &PointResponse,
        eval: impl Fn(&[Vector3<f64>; 3], &[Vector3<f64>; 3]) -> PointResponse,
    ) {
        let h = 1e-6;
        let at = |j: usize, d: f64| {
            let (mut a, mut m) = (*xa, *xm);
            if j < 9 {
                a[j / 3][j % 3] += d;
            } else {
                m[(j - 9) / 3][j % 3] += d;
            }
            eval(&a, &m)
        };
        for j in 0..POINT_NDOF {
            let (p, m) = (at(j, h), at(j, -h));
            let de = (p.energy - m.energy) / (2.0 * h);
            assert!(
                (de - c.residual[j]).abs() < 1e-6 * c.residual.amax(),
                "{label} r[{j}]"
            );
            for i in 0..POINT_NDOF {
                let fk = (p.residual[i] - m.residual[i]) / (2.0 * h);
                assert!(
                    (fk - c.tangent[(i, j)]).abs() < 1e-6 * c.tangent.amax(),
                    "{label} K[{i},{j}] {fk} vs {}",
                    c.tangent[(i, j)]
                );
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
        // inside the smoothing band: the ramped stiffness is exact too
        let law = Penalty {
            k,
            allowance: 0.05,
            smoothing: 0.5,
        };
        let c = point_response(&xa, &shape, &xm, &law).unwrap();
        let (g, _) = project(&xa.iter().zip(shape).map(|(x, n)| x * n).sum(), &xm).unwrap();
        assert!(
            (g + 0.05).abs() < 0.5,
            "the test point sits in the smoothing band: {g}"
        );
        assert_matches_finite_differences("point", &xa, &xm, &c, |a, m| {
            point_response(a, &shape, m, &law).unwrap()
        });
    }

    /// The blended response across an edge: FD-exact, continuous with the plain one where
    /// the band ends, fading to nothing past the edge, and summing to the plain response
    /// across an edge shared by two coplanar triangles.
    #[test]
    fn blended_contact_fades_across_edges_and_matches_finite_differences() {
        let xm = [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(0.0, 2.0, 0.0),
        ];
        // the neighbour across the edge x1-x2
        let xn = [
            Vector3::new(2.0, 0.0, 0.0),
            Vector3::new(2.0, 2.0, 0.0),
            Vector3::new(0.0, 2.0, 0.0),
        ];
        let law = Penalty {
            k: 5.0,
            allowance: 0.0,
            smoothing: 0.05,
        };
        let node = |x: f64, y: f64| [Vector3::new(x, y, -0.2); 3];
        let shape = [1.0, 0.0, 0.0];
        // in the band of the hypotenuse (l0 = 1 - (x + y)/2 small)
        let xa = node(0.98, 0.97);
        let c = blended_point_response(&xa, &shape, &xm, &law).unwrap();
        let h = 1e-6;
        for j in 0..POINT_NDOF {
            let (mut ap, mut mp, mut am, mut mm) = (xa, xm, xa, xm);
            if j < 9 {
                ap[j / 3][j % 3] += h;
                am[j / 3][j % 3] -= h;
            } else {
                mp[(j - 9) / 3][j % 3] += h;
                mm[(j - 9) / 3][j % 3] -= h;
            }
            let p = blended_point_response(&ap, &shape, &mp, &law).unwrap();
            let m = blended_point_response(&am, &shape, &mm, &law).unwrap();
            let de = (p.energy - m.energy) / (2.0 * h);
            assert!(
                (de - c.residual[j]).abs() < 1e-6 * c.residual.amax(),
                "r[{j}]"
            );
            for i in 0..POINT_NDOF {
                let fk = (p.residual[i] - m.residual[i]) / (2.0 * h);
                assert!(
                    (fk - c.tangent[(i, j)]).abs() < 1e-6 * c.tangent.amax(),
                    "K[{i},{j}]"
                );
            }
        }
        // the two triangles' shares add up to the plain response at any point of the band
        for s in [0.9, 0.95, 1.0, 1.04] {
            let xa = node(s, s);
            let a = blended_point_response(&xa, &shape, &xm, &law).map_or(0.0, |c| c.energy);
            let b = blended_point_response(&xa, &shape, &xn, &law).map_or(0.0, |c| c.energy);
            let plain = point_response(&xa, &shape, &xm, &law).unwrap().energy;
            assert!(
                (a + b - plain).abs() < 1e-12 * plain,
                "{s}: {a} + {b} vs {plain}"
            );
        }
        // past the edge's band the point is free
        assert!(blended_point_response(&node(1.2, 1.2), &shape, &xm, &law).is_none());
    }

    /// Friction: residual and tangent against central differences in stick and in slip,
    /// the traction bounded by `mu F_N`, and the forces balanced between the two sides.
    #[test]
    fn friction_matches_finite_differences_and_coulomb() {
        let (_, xm) = pair();
        let xa = [
            Vector3::new(0.2, 0.3, -0.5),
            Vector3::new(1.9, 0.6, -0.1),
            Vector3::new(0.7, 1.5, -0.4),
        ];
        let shape = [0.2, 0.5, 0.3];
        let n = (xm[1] - xm[0]).cross(&(xm[2] - xm[0])).normalize();
        for (label, mu) in [("stick", 50.0), ("slip", 0.3)] {
            let f = Friction {
                mu,
                k: 7.0,
                normal_force: 2.0,
                anchor: [0.5, 0.2, 0.3],
                normal: n,
            };
            let c = friction_response(&xa, &shape, &xm, &f).unwrap();
            assert_matches_finite_differences(label, &xa, &xm, &c, |a, m| {
                friction_response(a, &shape, m, &f).unwrap()
            });
            // the force on the point (the sum over its facet's nodes) is tangential, at most
            // mu F_N, and the master carries its opposite
            let on = |r: &SVector<f64, POINT_NDOF>, from: usize| {
                (from..from + 3).fold(Vector3::zeros(), |acc, a| {
                    acc + Vector3::new(r[3 * a], r[3 * a + 1], r[3 * a + 2])
                })
            };
            let (fp, fm) = (on(&c.residual, 0), on(&c.residual, 3));
            assert!((fp + fm).norm() < 1e-12 * fp.norm());
            assert!(fp.dot(&n).abs() < 1e-12 * fp.norm());
            let limit = mu * f.normal_force;
            if label == "slip" {
                assert!((fp.norm() - limit).abs() < 1e-12 * limit, "{}", fp.norm());
            } else {
                assert!(fp.norm() < limit);
            }
        }
    }

    /// The pair's forces balance (no net force or moment on the pair: the penalty is an
    /// internal interaction), and a node above the triangle feels nothing.
    #[test]
    fn forces_balance_and_the_free_side_is_free() {
        let (xs, xm) = pair();
        let sharp = |allowance: f64| Penalty {
            k: 10.0,
            allowance,
            smoothing: 0.0,
        };
        let c = pair_response(&xs, &xm, &sharp(0.0)).unwrap();
        let (fs, fm) = unpack(&c.residual);
        let net = fs + fm[0] + fm[1] + fm[2];
        assert!(net.norm() < 1e-12 * fs.norm(), "net force {net}");
        let moment = xs.cross(&fs) + (0..3).map(|i| xm[i].cross(&fm[i])).sum::<Vector3<f64>>();
        assert!(
            moment.norm() < 1e-12 * fs.norm() * 3.0,
            "net moment {moment}"
        );
        let above = Vector3::new(0.9, 0.8, 1.0);
        assert!(pair_response(&above, &xm, &sharp(0.0)).is_none());
        // an allowance deeper than the penetration frees the node
        let (g, _) = project(&xs, &xm).unwrap();
        assert!(pair_response(&xs, &xm, &sharp(-g + 1e-9)).is_none());
        // the smoothed law is C2 and equals Eq. 3 (plus a constant) beyond the band
        let law = Penalty {
            k: 10.0,
            allowance: 0.0,
            smoothing: 0.2,
        };
        for h in [-0.2, 0.2] {
            let (a, b) = (law.law(h - 1e-12), law.law(h + 1e-12));
            if let (Some(a), Some(b)) = (a, b) {
                assert!(
                    (a.0 - b.0).abs() < 1e-9
                        && (a.1 - b.1).abs() < 1e-9
                        && (a.2 - b.2).abs() < 1e-9
                );
            }
        }
        assert!(law.law(-0.2 - 1e-9).is_none());
        let (w, w1, w2) = law.law(0.7).unwrap();
        assert!((w1 - 7.0).abs() < 1e-12 && (w2 - 10.0).abs() < 1e-12);
        assert!((w - (0.5 * 10.0 * 0.49 + 10.0 * 0.04 / 6.0)).abs() < 1e-12);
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
