//! The Herrmann / MINI mixed tetrahedron (seed 002 §2, Fig. 1): linear displacement plus a
//! cubic bubble `256 L1 L2 L3 L4` at the centre, linear continuous pressure at the corners,
//! four-point integration, bubble condensed out before assembly.
//!
//! Two-field energy (seed 002 Eq. 1, with `U(J) = K/2 (J-1)^2`):
//! `Pi_e(u, b, p) = int [ W_iso(C_bar) + p (J - 1) - p^2 / (2K) ] dV - int rho g . u dV`.
//! Stationarity in `p` gives `p = K (J - 1)` in the weak sense; the bubble stabilises the
//! equal-order pair (inf–sup stable). For given corner unknowns the bubble is found by a
//! local Newton solve (warm-started from its last value), and the condensed tangent
//! `K* = K_aa - K_ab K_bb^-1 K_ba` is the exact derivative of the condensed residual, so the
//! global problem is a function of the corner unknowns alone.
//!
//! The global solvers use [`mini_linearized`] instead: the bubble is an element-local unknown
//! of the full `(a, b)` Newton iteration, eliminated by static condensation. Each evaluation
//! first moves the bubble by the increment that the last linearization implies for the change
//! of the corner unknowns, `db = -K_bb^-1 (r_b + K_ba da)` (the bubble row of the full Newton
//! system), then evaluates once and condenses with `r* = r_a - K_ab K_bb^-1 r_b`. That is
//! Newton's method on the uncondensed system, so it converges as fast, while each element
//! costs one evaluation instead of the two or three of a local solve to round-off.

use super::kinematics::{geometric_factor, strain_displacement};
use super::mixed_point::mixed_point;
use super::{ElementFailure, ElementOutput, TetGeometry};
use crate::material::Material;
use crate::quadrature::{BUBBLE_MEAN, TET4_POINTS, TET4_WEIGHTS};
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Local unknowns: 4 nodes x (ux, uy, uz, p), node-major.
pub const NDOF: usize = 16;

/// The element before condensation: corner unknowns `a` (16) and bubble `b` (3).
#[derive(Debug, Clone, Copy)]
pub struct Uncondensed {
    pub energy: f64,
    pub r_a: SVector<f64, 16>,
    pub r_b: Vector3<f64>,
    pub k_aa: SMatrix<f64, 16, 16>,
    pub k_ab: SMatrix<f64, 16, 3>,
    pub k_bb: Matrix3<f64>,
}

/// Gradient of the bubble `256 L1 L2 L3 L4` at barycentric point `l`.
#[inline]
fn bubble_gradient(geom: &TetGeometry, l: &[f64; 4]) -> Vector3<f64> {
    let mut g = Vector3::zeros();
    for i in 0..4 {
        let mut prod = 256.0;
        for (j, lj) in l.iter().enumerate() {
            if j != i {
                prod *= lj;
            }
        }
        g += geom.grad[i] * prod;
    }
    g
}

/// Evaluates the element with explicit bubble displacement `b`.
pub fn uncondensed(
    geom: &TetGeometry,
    u: &[Vector3<f64>; 4],
    p: &[f64; 4],
    b: &Vector3<f64>,
    material: &Material,
    body_force: &Vector3<f64>,
) -> Result<Uncondensed, ElementFailure> {
    let mut out = Uncondensed {
        energy: 0.0,
        r_a: SVector::zeros(),
        r_b: Vector3::zeros(),
        k_aa: SMatrix::zeros(),
        k_ab: SMatrix::zeros(),
        k_bb: Matrix3::zeros(),
    };
    let v = geom.volume;
    let inv_k = 1.0 / material.bulk_modulus;
    // Linear part of F is constant over the element.
    let mut f_lin = Matrix3::identity();
    for a in 0..4 {
        f_lin += u[a] * geom.grad[a].transpose();
    }
    for (l, wq) in TET4_POINTS.iter().zip(TET4_WEIGHTS) {
        let w = wq * v;
        let gb = bubble_gradient(geom, l);
        let f = f_lin + b * gb.transpose();
        let pq: f64 = (0..4).map(|a| l[a] * p[a]).sum();
        let mp = mixed_point(material, &f, pq)?;
        let (j, s, cc, jc) = (mp.jacobian, mp.stress, mp.tangent, mp.j_cinv);
        out.energy += w * mp.energy;

        let grads = [geom.grad[0], geom.grad[1], geom.grad[2], geom.grad[3], gb];
        let bm = grads.map(|g| strain_displacement(&f, &g));
        let cb = bm.map(|bmat| cc * bmat);
        // index of the first displacement unknown of "node" m in the local (a | b) vector
        for m in 0..5 {
            let rm = bm[m].transpose() * s * w;
            let pm = bm[m].transpose() * jc * w; // d r_m / d p_q (per unit p_q)
                                                 // the block (m, n) for n >= m; (n, m) is its transpose
            for n in m..5 {
                let kmn = bm[m].transpose() * cb[n] * w;
                let geo = w * geometric_factor(&grads[m], &s, &grads[n]);
                for i in 0..3 {
                    for k in 0..3 {
                        let val = kmn[(i, k)] + if i == k { geo } else { 0.0 };
                        match (m < 4, n < 4) {
                            (true, true) => {
                                out.k_aa[(4 * m + i, 4 * n + k)] += val;
                                if n != m {
                                    out.k_aa[(4 * n + k, 4 * m + i)] += val;
                                }
                            }
                            (true, false) => out.k_ab[(4 * m + i, k)] += val,
                            (false, true) => {} // not reached: n >= m
                            (false, false) => out.k_bb[(i, k)] += val,
                        }
                    }
                }
            }
            for k in 0..3 {
                if m < 4 {
                    out.r_a[4 * m + k] += rm[k];
                } else {
                    out.r_b[k] += rm[k];
                }
            }
            for (c_node, lc) in l.iter().enumerate() {
                for k in 0..3 {
                    if m < 4 {
                        out.k_aa[(4 * m + k, 4 * c_node + 3)] += pm[k] * lc;
                        out.k_aa[(4 * c_node + 3, 4 * m + k)] += pm[k] * lc;
                    } else {
                        out.k_ab[(4 * c_node + 3, k)] += pm[k] * lc;
                    }
                }
            }
        }
        for (c_node, lc) in l.iter().enumerate() {
            out.r_a[4 * c_node + 3] += w * lc * ((j - 1.0) - pq * inv_k);
            for (d_node, ld) in l.iter().enumerate() {
                out.k_aa[(4 * c_node + 3, 4 * d_node + 3)] -= w * lc * ld * inv_k;
            }
        }
    }
    // Dead body force, integrated exactly: int N_a = V/4, int bubble = 32/105 V.
    for a in 0..4 {
        for k in 0..3 {
            out.r_a[4 * a + k] -= 0.25 * v * body_force[k];
        }
        out.energy -= 0.25 * v * body_force.dot(&u[a]);
    }
    out.r_b -= body_force * (BUBBLE_MEAN * v);
    out.energy -= BUBBLE_MEAN * v * body_force.dot(b);
    Ok(out)
}

/// Condensed element: solves the bubble equation locally (updating `bubble` in place) and
/// returns the energy, residual and tangent in the 16 corner unknowns.
pub fn mini(
    geom: &TetGeometry,
    u: &[Vector3<f64>; 4],
    p: &[f64; 4],
    bubble: &mut Vector3<f64>,
    material: &Material,
    body_force: &Vector3<f64>,
    out: &mut ElementOutput<NDOF>,
) -> Result<(), ElementFailure> {
    let h = geom.volume.abs().cbrt();
    let scale = material.initial_shear_modulus().abs().max(1e-30) * h * h;
    let mut e = uncondensed(geom, u, p, bubble, material, body_force)?;
    let mut converged = false;
    for _ in 0..25 {
        let kinv = e.k_bb.try_inverse().ok_or(ElementFailure::Condensation)?;
        if e.r_b.norm() <= 1e-11 * scale {
            converged = true;
            condense(&e, &kinv, out);
            break;
        }
        let db = -(kinv * e.r_b);
        *bubble += db;
        let next = uncondensed(geom, u, p, bubble, material, body_force);
        match next {
            Ok(n) => e = n,
            Err(err) => return Err(err),
        }
        if db.norm() <= 1e-14 * h {
            let kinv = e.k_bb.try_inverse().ok_or(ElementFailure::Condensation)?;
            converged = true;
            condense(&e, &kinv, out);
            break;
        }
    }
    if converged {
        Ok(())
    } else {
        Err(ElementFailure::Condensation)
    }
}

/// The bubble of one element and the linearization of its equation at the last evaluation.
#[derive(Debug, Clone, Copy)]
pub struct BubbleState {
    /// Bubble displacement, mm.
    pub bubble: Vector3<f64>,
    /// Corner unknowns at the last evaluation.
    corners: SVector<f64, 16>,
    /// `K_bb^-1 r_b` at the last evaluation.
    kinv_rb: Vector3<f64>,
    /// `K_bb^-1 K_ba` at the last evaluation.
    kinv_kba: SMatrix<f64, 3, 16>,
    /// False until the first evaluation (and after a failed one).
    linearized: bool,
}

impl Default for BubbleState {
    fn default() -> Self {
        Self {
            bubble: Vector3::zeros(),
            corners: SVector::zeros(),
            kinv_rb: Vector3::zeros(),
            kinv_kba: SMatrix::zeros(),
            linearized: false,
        }
    }
}

fn corner_vector(u: &[Vector3<f64>; 4], p: &[f64; 4]) -> SVector<f64, 16> {
    SVector::from_fn(|i, _| {
        if i % 4 == 3 {
            p[i / 4]
        } else {
            u[i / 4][i % 4]
        }
    })
}

/// The condensed element for the global Newton iteration: the bubble follows the linearized
/// update of the last evaluation and is evaluated once (see the module docs). The first
/// evaluation, and any evaluation at which the predicted bubble fails (an inverted quadrature
/// point), falls back to the local solve of [`mini`].
pub fn mini_linearized(
    geom: &TetGeometry,
    u: &[Vector3<f64>; 4],
    p: &[f64; 4],
    state: &mut BubbleState,
    material: &Material,
    body_force: &Vector3<f64>,
    out: &mut ElementOutput<NDOF>,
) -> Result<(), ElementFailure> {
    let corners = corner_vector(u, p);
    let mut evaluated = None;
    if state.linearized {
        let da = corners - state.corners;
        let predicted = state.bubble - state.kinv_rb - state.kinv_kba * da;
        if let Ok(e) = uncondensed(geom, u, p, &predicted, material, body_force) {
            if let Some(kinv) = e.k_bb.try_inverse() {
                state.bubble = predicted;
                evaluated = Some((e, kinv));
            }
        }
    }
    let (e, kinv) = match evaluated {
        Some(ek) => ek,
        None => {
            state.linearized = false;
            mini(geom, u, p, &mut state.bubble, material, body_force, out)?;
            let e = uncondensed(geom, u, p, &state.bubble, material, body_force)?;
            let kinv = e.k_bb.try_inverse().ok_or(ElementFailure::Condensation)?;
            (e, kinv)
        }
    };
    condense(&e, &kinv, out);
    state.corners = corners;
    state.kinv_rb = kinv * e.r_b;
    state.kinv_kba = kinv * e.k_ab.transpose();
    state.linearized = true;
    Ok(())
}

#[inline]
fn condense(e: &Uncondensed, k_bb_inv: &Matrix3<f64>, out: &mut ElementOutput<NDOF>) {
    let kab_kinv = e.k_ab * k_bb_inv;
    out.energy = e.energy;
    out.residual = e.r_a - kab_kinv * e.r_b;
    out.tangent = e.k_aa - kab_kinv * e.k_ab.transpose();
}
