//! A cavity held at a prescribed volume (a surgical pocket inflated to an implant's volume),
//! or filled with a compressible fluid (an implant's gel): its pressure is an unknown of the
//! global system, and its equation is that the volume the cavity's triangles enclose follows
//! the target, exactly or through the fluid's compliance `C` (mm³/kPa, `V_t / K` for a gel of
//! bulk modulus `K`; `0` holds the volume exactly). With `V(x)` that volume and `p` the
//! pressure, the solution is the stationary point of
//!
//! ```text
//! Π(u, p) = W(u) − p (V(x) − V_t) − C p² / 2,   V_t = V_0 + (V_target − V_0) curve(t)   (1)
//! ```
//!
//! (`W` the body's potential, `V_0` the reference volume): `V = V_t − C p`, the fluid's
//! `p = K (V_t − V) / V_t`. Each Newton iteration solves the bordered system
//!
//! ```text
//! [ K − p ∂²V/∂x²   −∂V/∂x ] [Δu]     [ R − p ∂V/∂x        ]
//! [ −∂V/∂xᵀ          −C    ] [Δp] = − [ −(V − V_t) − C p   ]                          (2)
//! ```
//!
//! `−p ∂V/∂x` is the follower pressure on the cavity wall (over a closed surface the nodal
//! forces of `loads::follower_pressure`) and `−p ∂²V/∂x²` its load stiffness: the system is
//! symmetric. The volume is the sum of the signed cone volumes of the triangles from an apex
//! `c`,
//!
//! ```text
//! V = Σ (x₀ − c) · ((x₁ − c) × (x₂ − c)) / 6,                                          (3)
//! ```
//!
//! exact for a closed surface wherever `c` lies (a point near the cavity keeps round-off
//! small), and for a surface closed by symmetry planes when `c` lies on all of them. The
//! triangles are oriented out of the cavity (into the body), so that `V > 0` for an open one.

use crate::load_curve::LoadCurve;
use nalgebra::{Matrix3, SMatrix, Vector3};

/// A cavity of the model: its wall triangles (mesh vertices, oriented out of the cavity), the
/// apex of its cone volumes and its target volume, reached as `curve` goes from 0 to 1.
#[derive(Debug, Clone, PartialEq)]
pub struct Cavity {
    pub name: String,
    pub facets: Vec<[usize; 3]>,
    /// Apex `c` of Eq. 3, mm.
    pub apex_mm: [f64; 3],
    /// Enclosed volume at `curve = 1`, mm³.
    pub target_mm3: f64,
    pub curve: LoadCurve,
    /// The fill's compliance `C` of Eq. 1, mm³/kPa (`0`: the volume held exactly).
    pub compliance_mm3_per_kpa: f64,
}

impl Cavity {
    /// A closed cavity: the apex at the mean of its wall's reference nodes.
    pub fn closed(
        name: &str,
        facets: Vec<[usize; 3]>,
        nodes: &[[f64; 3]],
        target_mm3: f64,
    ) -> Self {
        let mut c = [0.0; 3];
        let mut n = 0usize;
        for f in &facets {
            for &a in f {
                if let Some(x) = nodes.get(a) {
                    for k in 0..3 {
                        c[k] += x[k];
                    }
                    n += 1;
                }
            }
        }
        if n > 0 {
            c = c.map(|s| s / n as f64);
        }
        Self {
            name: name.to_string(),
            facets,
            apex_mm: c,
            target_mm3,
            curve: LoadCurve::ramp(),
            compliance_mm3_per_kpa: 0.0,
        }
    }

    /// The volume the wall encloses with nodes at `x(node)` (Eq. 3), mm³.
    pub fn volume(&self, x: impl Fn(usize) -> Vector3<f64>) -> f64 {
        let c = Vector3::from(self.apex_mm);
        self.facets
            .iter()
            .map(|f| cone_volume(&f.map(|a| x(a) - c)))
            .sum()
    }

    /// The target volume `V_t` at pseudo-time `t` (Eq. 1), from the reference volume `v0`.
    pub fn target_at(&self, v0: f64, t: f64) -> f64 {
        v0 + (self.target_mm3 - v0) * self.curve.value(t)
    }
}

/// The signed volume of the cone from the origin over the triangle `x` (Eq. 3's term), mm³.
#[inline]
pub fn cone_volume(x: &[Vector3<f64>; 3]) -> f64 {
    x[0].dot(&x[1].cross(&x[2])) / 6.0
}

/// `∂v/∂x_a` of [`cone_volume`]: `(x₁ × x₂, x₂ × x₀, x₀ × x₁) / 6`.
#[inline]
pub fn cone_volume_gradient(x: &[Vector3<f64>; 3]) -> [Vector3<f64>; 3] {
    [
        x[1].cross(&x[2]) / 6.0,
        x[2].cross(&x[0]) / 6.0,
        x[0].cross(&x[1]) / 6.0,
    ]
}

/// `[v]×`, the matrix of `w ↦ v × w`.
fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v[2], v[1], v[2], 0.0, -v[0], -v[1], v[0], 0.0)
}

/// `∂²v/∂x_a∂x_b` of [`cone_volume`], node-major (symmetric, zero diagonal blocks): the block
/// `(a, b)` with `c` the third corner is `±[x_c]× / 6`, `+` when `(a, b, c)` is an even
/// permutation of `(0, 1, 2)` read as `∂/∂x_b ∂v/∂x_a = [x_c]× / 6 · sign`.
pub fn cone_volume_hessian(x: &[Vector3<f64>; 3]) -> SMatrix<f64, 9, 9> {
    let mut h = SMatrix::<f64, 9, 9>::zeros();
    // ∂/∂x_b of (x_b' × x_c'): d(u × w)/du = −[w]×, d(u × w)/dw = [u]×
    let mut put = |a: usize, b: usize, m: Matrix3<f64>| {
        h.fixed_view_mut::<3, 3>(3 * a, 3 * b).copy_from(&(m / 6.0));
    };
    // ∂v/∂x₀ = x₁ × x₂
    put(0, 1, -skew(&x[2]));
    put(0, 2, skew(&x[1]));
    // ∂v/∂x₁ = x₂ × x₀
    put(1, 2, -skew(&x[0]));
    put(1, 0, skew(&x[2]));
    // ∂v/∂x₂ = x₀ × x₁
    put(2, 0, -skew(&x[1]));
    put(2, 1, skew(&x[0]));
    h
}

/// What a cavity holds at a solution: its pressure and volume.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, schemars::JsonSchema))]
pub struct CavityState {
    pub name: String,
    /// The cavity's pressure (its unknown), kPa; positive pushes the wall into the body.
    pub pressure_kpa: f64,
    /// The volume its wall encloses, mm³.
    pub volume_mm3: f64,
    /// The target it was held to, mm³.
    pub target_mm3: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::loads::follower_pressure;

    fn triangle() -> [Vector3<f64>; 3] {
        [
            Vector3::new(1.3, -0.2, 0.4),
            Vector3::new(-0.1, 1.7, 0.3),
            Vector3::new(0.2, 0.5, 2.1),
        ]
    }

    #[test]
    fn the_gradient_and_hessian_are_the_derivatives_of_the_cone_volume() {
        let x = triangle();
        let g = cone_volume_gradient(&x);
        let h = cone_volume_hessian(&x);
        let eps = 1e-6;
        let mut worst: f64 = 0.0;
        for a in 0..3 {
            for k in 0..3 {
                let mut xp = x;
                let mut xm = x;
                xp[a][k] += eps;
                xm[a][k] -= eps;
                let fd = (cone_volume(&xp) - cone_volume(&xm)) / (2.0 * eps);
                assert!(
                    (fd - g[a][k]).abs() < 1e-9,
                    "gradient {a} {k}: {fd} vs {}",
                    g[a][k]
                );
                let (gp, gm) = (cone_volume_gradient(&xp), cone_volume_gradient(&xm));
                for b in 0..3 {
                    for l in 0..3 {
                        let fd = (gp[b][l] - gm[b][l]) / (2.0 * eps);
                        let err = (fd - h[(3 * b + l, 3 * a + k)]).abs();
                        worst = worst.max(err / h.amax().max(1e-300));
                    }
                }
            }
        }
        assert!(worst < 1e-6, "relative Hessian error {worst}");
        assert_eq!(h, h.transpose(), "the Hessian is symmetric");
    }

    #[test]
    fn a_closed_surface_gives_its_volume_from_any_apex_and_the_follower_forces() {
        // a tetrahedron's four faces, oriented outward
        let p = [
            [0.0, 0.0, 0.0],
            [3.0, 0.0, 0.0],
            [0.0, 2.0, 0.0],
            [0.0, 0.0, 1.5],
        ];
        let faces = vec![[1, 2, 3], [0, 3, 2], [0, 1, 3], [0, 2, 1]];
        let exact = 3.0 * 2.0 * 1.5 / 6.0;
        let mut cavity = Cavity::closed("tet", faces.clone(), &p, 1.0);
        let at = |a: usize| Vector3::from(p[a]);
        assert!((cavity.volume(at) - exact).abs() < 1e-12);
        cavity.apex_mm = [40.0, -7.0, 3.0];
        assert!((cavity.volume(at) - exact).abs() < 1e-10);
        // summed over the closed surface, -p dV/dx are the nodal forces of the follower
        // pressure on the wall seen from the body (the triangles reversed: the body's outward
        // normal points into the cavity)
        let pressure = 0.8;
        let mut from_volume = [Vector3::zeros(); 4];
        let mut follower = [Vector3::zeros(); 4];
        let c = Vector3::from(cavity.apex_mm);
        for f in &faces {
            let x = f.map(|a| at(a) - c);
            let g = cone_volume_gradient(&x);
            let body_side = [f[0], f[2], f[1]];
            let (r, _) = follower_pressure(&body_side.map(at), pressure);
            for j in 0..3 {
                from_volume[f[j]] -= pressure * g[j];
                follower[body_side[j]] += r[j];
            }
        }
        for a in 0..4 {
            assert!(
                (from_volume[a] - follower[a]).norm() < 1e-12,
                "node {a}: {:?} vs {:?}",
                from_volume[a],
                follower[a]
            );
        }
        assert_eq!(cavity.target_at(exact, 0.0), exact);
        assert!((cavity.target_at(exact, 1.0) - 1.0).abs() < 1e-15);
    }
}
