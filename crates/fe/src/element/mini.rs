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

use super::kinematics::strain_displacement;
use super::mixed_point::mixed_point;
use super::{ElementFailure, ElementOutput, TetGeometry};
use crate::material::Material;
use crate::quadrature::{BUBBLE_MEAN, TET4_POINTS, TET4_WEIGHTS};
use crate::tensor::from_voigt;
use multiversion::multiversion;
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
#[inline(always)]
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

impl Uncondensed {
    pub fn zeros() -> Self {
        Self {
            energy: 0.0,
            r_a: SVector::zeros(),
            r_b: Vector3::zeros(),
            k_aa: SMatrix::zeros(),
            k_ab: SMatrix::zeros(),
            k_bb: Matrix3::zeros(),
        }
    }
}

/// Evaluates the element with explicit bubble displacement `b` into `out` (overwritten; in
/// place, so the hot loop moves no 2.7 kB result around).
///
/// At each quadrature point, with `B_m` the strain–displacement matrix of "node" `m` (the four
/// corners and the bubble), `CC` the material tangent, `S` the stress and `w` the weight:
/// `K_mn = B_m^T CC B_n w + (g_m . S g_n) w I`, the pressure coupling
/// `G_mc = B_m^T (J C^-1) w L_c` and the pressure block `-L_c L_d w / K`. The blocks are
/// summed over the points in a 5 x 5 grid of 3 x 3 blocks (the upper triangle) and placed into
/// the node-major corner layout once, after the loop.
#[multiversion(targets("x86_64+avx2+fma"))]
pub fn uncondensed_into(
    geom: &TetGeometry,
    u: &[Vector3<f64>; 4],
    p: &[f64; 4],
    b: &Vector3<f64>,
    material: &Material,
    body_force: &Vector3<f64>,
    out: &mut Uncondensed,
) -> Result<(), ElementFailure> {
    let v = geom.volume;
    let inv_k = 1.0 / material.bulk_modulus;
    // Linear part of F is constant over the element.
    let mut f_lin = Matrix3::identity();
    for a in 0..4 {
        f_lin += u[a] * geom.grad[a].transpose();
    }
    let mut energy = 0.0;
    // displacement blocks (m <= n), displacement residuals, pressure couplings (node m,
    // pressure c), pressure residuals and the pressure block
    let mut k_uu = [[Matrix3::<f64>::zeros(); 5]; 5];
    let mut r_u = [Vector3::<f64>::zeros(); 5];
    let mut g_up = [[Vector3::<f64>::zeros(); 4]; 5];
    let mut r_p = [0.0; 4];
    let mut k_pp = nalgebra::Matrix4::<f64>::zeros();
    for (l, wq) in TET4_POINTS.iter().zip(TET4_WEIGHTS) {
        let w = wq * v;
        let gb = bubble_gradient(geom, l);
        let f = f_lin + b * gb.transpose();
        let pq: f64 = (0..4).map(|a| l[a] * p[a]).sum();
        let mp = mixed_point(material, &f, pq)?;
        let j = mp.jacobian;
        energy += w * mp.energy;

        let grads = [geom.grad[0], geom.grad[1], geom.grad[2], geom.grad[3], gb];
        let cc_w = mp.tangent * w;
        let s_w = mp.stress * w;
        let sm_w = from_voigt(&s_w);
        let jc_w = mp.j_cinv * w;
        // (explicit loops: `[T; 5]::map` copies its elements through memcpy here)
        let mut bm = [SMatrix::<f64, 6, 3>::zeros(); 5];
        let mut cb = [SMatrix::<f64, 6, 3>::zeros(); 5];
        let mut s_grads = [Vector3::<f64>::zeros(); 5];
        for m in 0..5 {
            bm[m] = strain_displacement(&f, &grads[m]);
            cb[m] = cc_w * bm[m];
            s_grads[m] = sm_w * grads[m];
        }
        for m in 0..5 {
            let bt = bm[m].transpose();
            r_u[m] += bt * s_w;
            for n in m..5 {
                let geo = grads[m].dot(&s_grads[n]);
                let kmn = &mut k_uu[m][n];
                kmn.gemm(1.0, &bt, &cb[n], 1.0);
                kmn[(0, 0)] += geo;
                kmn[(1, 1)] += geo;
                kmn[(2, 2)] += geo;
            }
            // d r_m / d p_c
            let pm = bt * jc_w;
            for c in 0..4 {
                g_up[m][c] += pm * l[c];
            }
        }
        for c in 0..4 {
            r_p[c] += w * l[c] * ((j - 1.0) - pq * inv_k);
            for d in 0..4 {
                k_pp[(c, d)] -= w * l[c] * l[d] * inv_k;
            }
        }
    }
    // Dead body force, integrated exactly: int N_a = V/4, int bubble = 32/105 V.
    for a in 0..4 {
        r_u[a] -= body_force * (0.25 * v);
        energy -= 0.25 * v * body_force.dot(&u[a]);
    }
    r_u[4] -= body_force * (BUBBLE_MEAN * v);
    energy -= BUBBLE_MEAN * v * body_force.dot(b);

    // Into the node-major corner layout `4 a + (x, y, z, p)` and the bubble blocks.
    out.energy = energy;
    for a in 0..4 {
        for i in 0..3 {
            out.r_a[4 * a + i] = r_u[a][i];
        }
        out.r_a[4 * a + 3] = r_p[a];
    }
    out.r_b = r_u[4];
    for m in 0..4 {
        for n in m..4 {
            for i in 0..3 {
                for k in 0..3 {
                    let val = k_uu[m][n][(i, k)];
                    out.k_aa[(4 * m + i, 4 * n + k)] = val;
                    out.k_aa[(4 * n + k, 4 * m + i)] = val;
                }
            }
        }
        for i in 0..3 {
            for k in 0..3 {
                out.k_ab[(4 * m + i, k)] = k_uu[m][4][(i, k)];
            }
        }
        for c in 0..4 {
            for i in 0..3 {
                out.k_aa[(4 * m + i, 4 * c + 3)] = g_up[m][c][i];
                out.k_aa[(4 * c + 3, 4 * m + i)] = g_up[m][c][i];
            }
        }
    }
    for c in 0..4 {
        for i in 0..3 {
            out.k_ab[(4 * c + 3, i)] = g_up[4][c][i];
        }
        for d in 0..4 {
            out.k_aa[(4 * c + 3, 4 * d + 3)] = k_pp[(c, d)];
        }
    }
    out.k_bb = k_uu[4][4];
    Ok(())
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
    let mut e = Uncondensed::zeros();
    let kinv = solve_bubble(geom, u, p, bubble, material, body_force, &mut e)?;
    condense(&e, &kinv, out);
    Ok(())
}

/// The local Newton solve of the bubble equation `r_b = 0` for fixed corner unknowns
/// (updating `bubble` in place); leaves the element at the solution in `e` and returns
/// `K_bb^-1` there.
fn solve_bubble(
    geom: &TetGeometry,
    u: &[Vector3<f64>; 4],
    p: &[f64; 4],
    bubble: &mut Vector3<f64>,
    material: &Material,
    body_force: &Vector3<f64>,
    e: &mut Uncondensed,
) -> Result<Matrix3<f64>, ElementFailure> {
    let h = geom.volume.abs().cbrt();
    let scale = material.initial_shear_modulus().abs().max(1e-30) * h * h;
    uncondensed_into(geom, u, p, bubble, material, body_force, e)?;
    for _ in 0..25 {
        let kinv = e.k_bb.try_inverse().ok_or(ElementFailure::Condensation)?;
        if e.r_b.norm() <= 1e-11 * scale {
            return Ok(kinv);
        }
        let db = -(kinv * e.r_b);
        *bubble += db;
        uncondensed_into(geom, u, p, bubble, material, body_force, e)?;
        if db.norm() <= 1e-14 * h {
            return e.k_bb.try_inverse().ok_or(ElementFailure::Condensation);
        }
    }
    Err(ElementFailure::Condensation)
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
    let mut e = Uncondensed::zeros();
    let mut kinv = None;
    if state.linearized {
        let da = corners - state.corners;
        let predicted = state.bubble - state.kinv_rb - state.kinv_kba * da;
        if uncondensed_into(geom, u, p, &predicted, material, body_force, &mut e).is_ok() {
            kinv = e.k_bb.try_inverse();
            if kinv.is_some() {
                state.bubble = predicted;
            }
        }
    }
    let kinv = match kinv {
        Some(k) => k,
        None => {
            state.linearized = false;
            solve_bubble(geom, u, p, &mut state.bubble, material, body_force, &mut e)?
        }
    };
    condense(&e, &kinv, out);
    state.corners = corners;
    state.kinv_rb = kinv * e.r_b;
    state.kinv_kba = kinv * e.k_ab.transpose();
    state.linearized = true;
    Ok(())
}

#[multiversion(targets("x86_64+avx2+fma"))]
fn condense(e: &Uncondensed, k_bb_inv: &Matrix3<f64>, out: &mut ElementOutput<NDOF>) {
    let kab_kinv = e.k_ab * k_bb_inv;
    out.energy = e.energy;
    out.residual.copy_from(&e.r_a);
    out.residual.gemv(-1.0, &kab_kinv, &e.r_b, 1.0);
    // K* = K_aa - (K_ab K_bb^-1) K_ab^T, column by column (contiguous in i)
    for j in 0..NDOF {
        let (c0, c1, c2) = (e.k_ab[(j, 0)], e.k_ab[(j, 1)], e.k_ab[(j, 2)]);
        for i in 0..NDOF {
            out.tangent[(i, j)] = e.k_aa[(i, j)]
                - (kab_kinv[(i, 0)] * c0 + kab_kinv[(i, 1)] * c1 + kab_kinv[(i, 2)] * c2);
        }
    }
}
