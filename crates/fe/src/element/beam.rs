//! A geometrically exact 3D beam (Simo–Reissner) for the under-wire and the gore: two nodes,
//! each with a position and a total rotation vector `psi` (the rotation `exp(psi)` from the
//! reference frame), one-point (mid-length) integration, which keeps the shear-deformable
//! element free of shear locking.
//!
//! With `Lambda_0` the element's reference frame (columns: axis `t`, section axes `d2`, `d3`),
//! `R = exp(psi_m)` at the midpoint `psi_m = (psi_1 + psi_2) / 2` and `L0` the reference
//! length,
//!
//! ```text
//! Gamma = Lambda_0^T R^T (x_2 - x_1) / L0 - E1        (axial and shear strains)       (1)
//! K     = Lambda_0^T R^T T(psi_m) (psi_2 - psi_1) / L0 (torsion and bending curvatures)(2)
//! W     = L0 / 2 (Gamma . C_N Gamma + K . C_M K)                                        (3)
//! C_N = diag(EA, kGA, kGA),  C_M = diag(GJ, EI_2, EI_3)
//! ```
//!
//! `T(psi) = I + (1 - cos th)/th^2 [psi]x + (th - sin th)/th^3 [psi]x^2` maps `psi'` to the
//! spatial curvature. Residual and tangent are the exact gradient and Hessian of (3), by
//! hyper-dual numbers ([`crate::hyper_dual`]). Interpolating total rotation vectors is exact
//! for rotations about one axis and objective to the order of the element's own rotation
//! increment (Crisfield and Jelenić 1999); a curved wire is meshed with straight elements
//! whose frames differ, and the shared nodal rotation carries the bend across them.

use crate::hyper_dual::{cross, dot, gradient_and_hessian, Real};
use nalgebra::{Matrix3, Vector3};

/// Local unknowns: per node `(u_x, u_y, u_z, psi_x, psi_y, psi_z)`, node 1 then node 2.
pub const NDOF: usize = 12;

/// Section stiffnesses: axial `EA`, shear `kGA` (both section axes), torsion `GJ`, bending
/// `EI_2`, `EI_3` (mN, mN, mN mm^2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamSection {
    pub ea: f64,
    pub kga: f64,
    pub gj: f64,
    pub ei2: f64,
    pub ei3: f64,
}

impl BeamSection {
    /// A solid circular section of diameter `d` (mm), modulus `E` (kPa) and Poisson's
    /// ratio `nu` (shear factor 6(1 + nu)/(7 + 6 nu), Cowper 1966).
    pub fn circular(d: f64, young_kpa: f64, nu: f64) -> Self {
        let g = young_kpa / (2.0 * (1.0 + nu));
        let a = std::f64::consts::PI * d * d / 4.0;
        let i = std::f64::consts::PI * d.powi(4) / 64.0;
        let k = 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu);
        Self {
            ea: young_kpa * a,
            kga: k * g * a,
            gj: g * 2.0 * i,
            ei2: young_kpa * i,
            ei3: young_kpa * i,
        }
    }

    /// A solid rectangle `w x t` (mm; `t` along `d2`, `w` along `d3`): shear factor 5/6,
    /// torsion constant `beta w t^3` with Roark's `beta` for `w >= t`.
    pub fn rectangular(w: f64, t: f64, young_kpa: f64, nu: f64) -> Self {
        let g = young_kpa / (2.0 * (1.0 + nu));
        let (long, short) = if w >= t { (w, t) } else { (t, w) };
        let r = short / long;
        let beta = (1.0 - 0.63 * r + 0.052 * r.powi(5)) / 3.0;
        Self {
            ea: young_kpa * w * t,
            kga: 5.0 / 6.0 * g * w * t,
            gj: g * beta * long * short.powi(3),
            ei2: young_kpa * w * t.powi(3) / 12.0,
            ei3: young_kpa * t * w.powi(3) / 12.0,
        }
    }
}

/// The reference element: length and frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BeamGeometry {
    pub length: f64,
    /// Columns `t, d2, d3` (orthonormal, `t` from node 1 to node 2).
    pub frame: Matrix3<f64>,
}

impl BeamGeometry {
    /// From the end points and a vector `up` that fixes `d2` (its part normal to the axis);
    /// `None` for a zero length or an `up` along the axis.
    pub fn new(x1: [f64; 3], x2: [f64; 3], up: [f64; 3]) -> Option<Self> {
        let axis = Vector3::from(x2) - Vector3::from(x1);
        let length = axis.norm();
        if length.is_nan() || length <= 0.0 {
            return None;
        }
        let t = axis / length;
        let up = Vector3::from(up);
        let d2 = up - t * t.dot(&up);
        if d2.norm() < 1e-9 * up.norm().max(1e-300) {
            return None;
        }
        let d2 = d2.normalize();
        let d3 = t.cross(&d2);
        Some(Self {
            length,
            frame: Matrix3::from_columns(&[t, d2, d3]),
        })
    }
}

type V<S> = [S; 3];

/// `(sin th / th, (1 - cos th) / th^2, (th - sin th) / th^3)` from `th^2`, by series near 0.
fn rotation_coefficients<S: Real>(th2: S) -> (S, S, S) {
    if th2.value() < 1e-2 {
        let c = |k: [f64; 4]| {
            S::from(k[0]) + th2 * (S::from(k[1]) + th2 * (S::from(k[2]) + th2 * S::from(k[3])))
        };
        (
            c([1.0, -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0]),
            c([0.5, -1.0 / 24.0, 1.0 / 720.0, -1.0 / 40320.0]),
            c([1.0 / 6.0, -1.0 / 120.0, 1.0 / 5040.0, -1.0 / 362880.0]),
        )
    } else {
        let th = th2.sqrt();
        let (s, c) = (th.sin(), th.cos());
        (s / th, (S::from(1.0) - c) / th2, (th - s) / (th2 * th))
    }
}

/// `v + a (psi x v) + b psi x (psi x v)`.
#[inline]
fn rodrigues<S: Real>(psi: &V<S>, v: &V<S>, a: S, b: S) -> V<S> {
    let pv = cross(psi, v);
    let ppv = cross(psi, &pv);
    std::array::from_fn(|k| v[k] + a * pv[k] + b * ppv[k])
}

/// Material strains `(Gamma, K)` of Eqs. (1)–(2) for the unknowns `q` (positions, not
/// displacements: `q[0..3] = x_1`, `q[3..6] = psi_1`, `q[6..9] = x_2`, `q[9..12] = psi_2`).
pub fn strains<S: Real>(geom: &BeamGeometry, q: &[S; NDOF]) -> (V<S>, V<S>) {
    let x1 = [q[0], q[1], q[2]];
    let p1 = [q[3], q[4], q[5]];
    let x2 = [q[6], q[7], q[8]];
    let p2 = [q[9], q[10], q[11]];
    let inv_l = S::from(1.0 / geom.length);
    let half = S::from(0.5);
    let pm: V<S> = std::array::from_fn(|k| (p1[k] + p2[k]) * half);
    let dx: V<S> = std::array::from_fn(|k| (x2[k] - x1[k]) * inv_l);
    let dp: V<S> = std::array::from_fn(|k| (p2[k] - p1[k]) * inv_l);
    let (a, b, c) = rotation_coefficients(dot(&pm, &pm));
    // R^T v = exp(-psi) v
    let neg: V<S> = pm.map(|v| -v);
    let rt_dx = rodrigues(&neg, &dx, a, b);
    let k_spatial = rodrigues(&pm, &dp, b, c);
    let rt_k = rodrigues(&neg, &k_spatial, a, b);
    let f = &geom.frame;
    let to_material = |v: &V<S>| -> V<S> {
        std::array::from_fn(|i| {
            S::from(f[(0, i)]) * v[0] + S::from(f[(1, i)]) * v[1] + S::from(f[(2, i)]) * v[2]
        })
    };
    let mut gamma = to_material(&rt_dx);
    gamma[0] = gamma[0] - S::from(1.0);
    (gamma, to_material(&rt_k))
}

/// The strain energy (3), mN mm.
pub fn energy<S: Real>(geom: &BeamGeometry, section: &BeamSection, q: &[S; NDOF]) -> S {
    let (g, k) = strains(geom, q);
    let cn = [section.ea, section.kga, section.kga];
    let cm = [section.gj, section.ei2, section.ei3];
    let mut w = S::from(0.0);
    for i in 0..3 {
        w = w + S::from(cn[i]) * g[i] * g[i] + S::from(cm[i]) * k[i] * k[i];
    }
    w * S::from(0.5 * geom.length)
}

/// Energy, residual (internal force and moment) and tangent of one beam element at the
/// unknowns `q` (current positions and total rotation vectors, node-major).
pub fn beam(
    geom: &BeamGeometry,
    section: &BeamSection,
    q: &[f64; NDOF],
) -> (f64, [f64; NDOF], [[f64; NDOF]; NDOF]) {
    gradient_and_hessian(q, |h| energy(geom, section, h))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn element() -> (BeamGeometry, BeamSection, [f64; NDOF]) {
        let g = BeamGeometry::new([0.0, 0.0, 0.0], [5.0, 1.0, -0.5], [0.0, 0.0, 1.0]).unwrap();
        let s = BeamSection::rectangular(6.0, 1.5, 2e5, 0.3);
        // moved, stretched, bent and twisted; the second rotation large
        let q = [
            0.2, -0.1, 0.3, 0.1, -0.2, 0.05, 5.4, 1.6, -0.1, 0.9, 0.4, -1.2,
        ];
        (g, s, q)
    }

    /// The residual is the energy's gradient and the tangent its Hessian (central
    /// differences, relative error below 1e-6), also through the small-angle series.
    #[test]
    fn residual_and_tangent_match_finite_differences() {
        let (g, s, q0) = element();
        let mut small = q0;
        for k in [3, 4, 5, 9, 10, 11] {
            small[k] *= 0.01;
        }
        for q in [q0, small] {
            let (_, r, k) = beam(&g, &s, &q);
            let rmax = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            let kmax = k.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
            let h = 1e-6;
            for j in 0..NDOF {
                let (mut a, mut b) = (q, q);
                a[j] += h;
                b[j] -= h;
                let fd = (energy(&g, &s, &a) - energy(&g, &s, &b)) / (2.0 * h);
                assert!((fd - r[j]).abs() < 1e-6 * rmax, "r[{j}] {} vs {fd}", r[j]);
                let (ra, rb) = (beam(&g, &s, &a).1, beam(&g, &s, &b).1);
                for i in 0..NDOF {
                    let fk = (ra[i] - rb[i]) / (2.0 * h);
                    assert!(
                        (fk - k[i][j]).abs() < 1e-6 * kmax,
                        "K[{i}][{j}] {} vs {fk}",
                        k[i][j]
                    );
                }
            }
        }
    }

    /// A rigid motion (translation and any rotation of the whole element, its nodes turned
    /// with it) carries no strain.
    #[test]
    fn rigid_motion_is_strain_free() {
        let (g, s, _) = element();
        let psi = Vector3::new(0.7, -1.1, 0.4);
        let r = nalgebra::Rotation3::new(psi);
        let shift = Vector3::new(3.0, -2.0, 1.0);
        let x1 = r * Vector3::zeros() + shift;
        let x2 = r * Vector3::new(5.0, 1.0, -0.5) + shift;
        let q = [
            x1[0], x1[1], x1[2], psi[0], psi[1], psi[2], x2[0], x2[1], x2[2], psi[0], psi[1],
            psi[2],
        ];
        let w = energy(&g, &s, &q);
        assert!(w.abs() < 1e-9 * s.ea, "energy {w}");
    }

    /// A pure bend: node 2 turned by `phi` about `d3` and moved onto the arc of radius
    /// `L / phi` gives the curvature `phi / L` about `d3` and no torsion.
    #[test]
    fn uniform_bend_gives_its_curvature() {
        let g = BeamGeometry::new([0.0; 3], [10.0, 0.0, 0.0], [0.0, 1.0, 0.0]).unwrap();
        let phi: f64 = 0.3;
        let rho = 10.0 / phi;
        let q = [
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            rho * phi.sin(),
            rho * (1.0 - phi.cos()),
            0.0,
            0.0,
            0.0,
            phi,
        ];
        let (_, k) = strains(&g, &q);
        assert!(
            (k[2] - phi / 10.0).abs() < 1e-12 && k[0].abs() < 1e-12 && k[1].abs() < 1e-12,
            "{k:?}"
        );
    }
}
