//! Bending of a fabric: the discrete-shell hinge (Grinspun, Hirani, Desbrun and Schröder
//! 2003), a rotation-free bending energy on the edges of a triangle membrane.
//!
//! A hinge is an interior edge `(x_0, x_1)` and the two triangles `(x_0, x_1, x_2)` and
//! `(x_1, x_0, x_3)` that share it (consistently oriented). With the triangles' area normals
//! and the edge
//!
//! ```text
//! a_1 = (x_1 - x_0) x (x_2 - x_0),  a_2 = (x_0 - x_1) x (x_3 - x_1),  e = x_1 - x_0      (1)
//! tan(theta / 2) = ((a_1 x a_2) . e / |e|) / (|a_1| |a_2| + a_1 . a_2)                   (2)
//! W = c D/2 (theta - theta_0)^2 |E|^2 / (A_1 + A_2),   D = E_Y t^3 / (12 (1 - nu^2))      (3)
//! ```
//!
//! `theta` is the signed angle between the normals (the fold of the hinge), `theta_0`,
//! `|E|` and `A_1 + A_2` its reference angle, edge length and the two triangles' areas, so
//! the rest shape is the reference (a cup moulded curved is stress-free curved). Eq. 2 is the
//! half-angle form of `atan2`, smooth for `|theta| < pi`.
//!
//! With `c = 1` Eq. 3 is exact for a mesh of equilateral triangles whose nodes are put on a
//! cylinder (`D kappa^2 / 2` per unit area, whatever the bending direction: the flat facets
//! fold `kappa a / sqrt(3)` across the edges oblique to the axis and `kappa a sqrt(3) / 2`
//! across those along it, and the sum over a cell is direction-free). Left free, the lattice
//! relieves part of those folds by moving alternate rows, and bends about 11 % more easily
//! than that, the same along and across its rows and at half the edge length; `c`
//! ([`LATTICE_RELAXATION`]) is calibrated on a simply supported strip against beam theory
//! (`tests/parts/plate_bending.rs`). On other meshes a discrete shell is stiffer or softer
//! along some directions, which is why the bra generator meshes its fabric with
//! near-equilateral triangles. The Poisson coupling of plate bending
//! (`2 (1 - nu) kappa_1 kappa_2`) is not represented. Gradient and Hessian are exact, by
//! hyper-dual numbers ([`crate::hyper_dual`]).

use super::ElementOutput;
use crate::hyper_dual::{cross, dot, gradient_and_hessian, sub, Real};
use nalgebra::Vector3;

/// `c` of Eq. 3: the free equilateral lattice's bending stiffness relative to the same
/// lattice held on a cylinder (measured 1.115 along its rows and 1.104 across them on a
/// simply supported strip, mesh-size independent).
pub const LATTICE_RELAXATION: f64 = 1.11;

/// Local unknowns: the four hinge nodes, 3 displacement components each, node-major.
pub const NDOF: usize = 12;

/// One hinge's reference state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hinge {
    /// `c D |E|^2 / (2 (A_1 + A_2))` of Eq. 3, mN mm.
    pub stiffness: f64,
    /// `theta_0`, rad.
    pub rest_angle: f64,
}

impl Hinge {
    /// The hinge of reference nodes `x` (order of Eq. 1) for plate stiffness `d` (kPa mm^3);
    /// `None` when a triangle is degenerate or the hinge is folded flat.
    pub fn new(x: [[f64; 3]; 4], d: f64) -> Option<Self> {
        let v = x.map(Vector3::from);
        let (a1, a2) = (
            (v[1] - v[0]).cross(&(v[2] - v[0])),
            (v[0] - v[1]).cross(&(v[3] - v[1])),
        );
        // A_1 + A_2
        let area = 0.5 * (a1.norm() + a2.norm());
        let e2 = (v[1] - v[0]).norm_squared();
        let flat: [f64; NDOF] = std::array::from_fn(|i| x[i / 3][i % 3]);
        let theta = dihedral_angle(&flat);
        (area > 0.0 && e2 > 0.0 && theta.is_finite() && a1.dot(&a2) > -a1.norm() * a2.norm())
            .then_some(Self {
                stiffness: 0.5 * LATTICE_RELAXATION * d * e2 / area,
                rest_angle: theta,
            })
    }
}

/// The plate bending stiffness `D` of Eq. 3, kPa mm^3 (= mN mm).
pub fn plate_stiffness(young_kpa: f64, poisson: f64, thickness_mm: f64) -> f64 {
    young_kpa * thickness_mm.powi(3) / (12.0 * (1.0 - poisson * poisson))
}

/// `theta` of Eq. 2 for nodes `x` (node-major).
pub fn dihedral_angle<S: Real>(x: &[S; NDOF]) -> S {
    let p = |a: usize| [x[3 * a], x[3 * a + 1], x[3 * a + 2]];
    let (x0, x1, x2, x3) = (p(0), p(1), p(2), p(3));
    let e = sub(&x1, &x0);
    let a1 = cross(&e, &sub(&x2, &x0));
    let a2 = cross(&sub(&x0, &x1), &sub(&x3, &x1));
    let sin = dot(&cross(&a1, &a2), &e) / dot(&e, &e).sqrt();
    let cos = dot(&a1, &a2);
    let norms = (dot(&a1, &a1) * dot(&a2, &a2)).sqrt();
    S::from(2.0) * (sin / (norms + cos)).atan()
}

/// Energy (Eq. 3), residual and tangent of one hinge at current nodes `x`.
pub fn hinge(h: &Hinge, x: &[Vector3<f64>; 4], out: &mut ElementOutput<NDOF>) {
    let flat: [f64; NDOF] = std::array::from_fn(|i| x[i / 3][i % 3]);
    let (k, t0) = (h.stiffness, h.rest_angle);
    let (w, g, hs) = gradient_and_hessian(&flat, |q| {
        let d = dihedral_angle(q) - t0.into();
        d * d * k.into()
    });
    out.energy = w;
    for i in 0..NDOF {
        out.residual[i] = g[i];
        for j in 0..NDOF {
            out.tangent[(i, j)] = hs[i][j];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nodes() -> [Vector3<f64>; 4] {
        [
            Vector3::new(0.0, 0.0, 0.0),
            Vector3::new(2.0, 0.1, 0.0),
            Vector3::new(0.9, 1.6, 0.3),
            Vector3::new(1.1, -1.7, 0.5),
        ]
    }

    #[test]
    fn the_angle_is_the_fold_between_the_normals() {
        // a hinge along x, the two wings at +-alpha out of the plane
        for alpha in [0.0, 0.3, -0.8, 1.4] {
            let (s, c) = f64::sin_cos(alpha);
            let x = [0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.5, c, s, 0.5, -c, s];
            let theta = dihedral_angle(&x);
            // normals: (0, -s, c) and (0, s, c) rotated by 2 alpha about the edge
            assert!(
                (theta.abs() - 2.0 * alpha.abs()).abs() < 1e-12,
                "{alpha}: {theta}"
            );
        }
    }

    #[test]
    fn residual_and_tangent_match_finite_differences() {
        let x = nodes();
        let flat: [[f64; 3]; 4] = x.map(|v| [v[0], v[1], v[2]]);
        let h = Hinge::new(flat, 3.7).unwrap();
        // a bent state
        let mut y = x;
        y[2].z += 0.4;
        y[3].z -= 0.2;
        y[1].y += 0.1;
        let mut out = ElementOutput::<NDOF>::zeros();
        hinge(&h, &y, &mut out);
        assert!(out.energy > 0.0);
        let eps = 1e-6;
        let eval = |z: &[Vector3<f64>; 4]| {
            let mut o = ElementOutput::<NDOF>::zeros();
            hinge(&h, z, &mut o);
            o
        };
        for j in 0..NDOF {
            let (mut p, mut m) = (y, y);
            p[j / 3][j % 3] += eps;
            m[j / 3][j % 3] -= eps;
            let (op, om) = (eval(&p), eval(&m));
            let fd = (op.energy - om.energy) / (2.0 * eps);
            let r = out.residual.amax();
            assert!((fd - out.residual[j]).abs() < 1e-6 * r, "r[{j}]");
            for i in 0..NDOF {
                let fk = (op.residual[i] - om.residual[i]) / (2.0 * eps);
                assert!(
                    (fk - out.tangent[(i, j)]).abs() < 1e-6 * out.tangent.amax(),
                    "K[{i},{j}] {fk} vs {}",
                    out.tangent[(i, j)]
                );
            }
        }
        // rigid motions cost nothing: the energy of a rotated and shifted reference is zero
        let rot = nalgebra::Rotation3::from_euler_angles(0.3, -0.7, 1.1);
        let moved = x.map(|v| rot * v + Vector3::new(5.0, -2.0, 1.0));
        let mut o = ElementOutput::<NDOF>::zeros();
        hinge(&h, &moved, &mut o);
        assert!(o.energy.abs() < 1e-20 && o.residual.amax() < 1e-9);
    }
}
