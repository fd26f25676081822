//! A fabric membrane: the constant-strain triangle (CST) of a geometrically nonlinear
//! St. Venant–Kirchhoff membrane in plane stress, with an optional pre-stretch.
//!
//! Why St. Venant–Kirchhoff: bra fabric works at small strains (a few per cent, 20 % at most
//! in a pre-tensioned band) but large rotations (it wraps a curved body), which is exactly the
//! range where the Green strain with a linear law is objective and matches the fabric's
//! measured E and nu (seed 001, Table 1) without inventing hyperelastic constants.
//! No bending stiffness here: a membrane carries load only in its plane; a part's bending
//! comes from discrete-shell hinges on its edges ([`super::discrete_shell`]) when asked for.
//!
//! Kinematics. On the reference triangle `X_a` a local orthonormal frame gives in-plane
//! coordinates and constant shape-function gradients `g_a` (2-vectors). The pre-stretch says
//! the reference is itself stretched by `lambda_0` along a direction `d` from the fabric's rest
//! state: `F_0 = I + (lambda_0 - 1) d d^T` (rest -> reference). Measured from rest,
//!
//! ```text
//! F = sum_a x_a G_a^T            (3 x 2), G_a = F_0^T g_a          (1)
//! E = (F^T F - I) / 2            (2 x 2, Green strain from rest)   (2)
//! S = lam (tr E) I + 2 mu E      (plane stress: lam = E nu / (1 - nu^2), mu = E / (2 (1 + nu)))  (3)
//! W = A_0 t (lam/2 (tr E)^2 + mu E:E),  A_0 = A_ref / det F_0                                  (4)
//! r_a = dW/dx_a = A_0 t F S G_a                                                                (5)
//! K_ab = A_0 t [ (G_a . S G_b) I + F (dS/dE : sym(F^T . G_b)) G_a ]                            (6)
//! ```

use super::sheet_law::{self, SheetStress};
use super::ElementOutput;
use nalgebra::{Matrix2, Matrix3x2, Vector2, Vector3};

/// Local unknowns: 3 nodes x 3 displacement components, node-major.
pub const NDOF: usize = 9;

/// Fabric constants of one component.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fabric {
    pub young_kpa: f64,
    pub poisson: f64,
    pub thickness_mm: f64,
    /// An incompressible hyperelastic sheet instead of Eq. 3: the N = 2 polynomial
    /// `(C10, C01, C11, C20, C02)`, kPa ([`super::sheet_law`]; seed 003's skin). `young_kpa`
    /// and `poisson` then only describe its small-strain stiffness (for bending hinges).
    pub polynomial_kpa: Option<[f64; 5]>,
}

impl Fabric {
    /// A St. Venant–Kirchhoff fabric (Eq. 3).
    pub const fn linear(young_kpa: f64, poisson: f64, thickness_mm: f64) -> Self {
        Self {
            young_kpa,
            poisson,
            thickness_mm,
            polynomial_kpa: None,
        }
    }

    /// An incompressible N = 2 polynomial sheet `k = (C10, C01, C11, C20, C02)` kPa, with its
    /// small-strain modulus `E = 6 (C10 + C01)` and `nu` just under 1/2 for the hinges.
    pub fn polynomial(k: [f64; 5], thickness_mm: f64) -> Self {
        Self {
            young_kpa: 6.0 * (k[0] + k[1]),
            poisson: 0.499,
            thickness_mm,
            polynomial_kpa: Some(k),
        }
    }

    /// Plane-stress Lamé constants `(lam, mu)`, kPa (Eq. 3).
    pub fn plane_stress_lame(&self) -> (f64, f64) {
        let (e, nu) = (self.young_kpa, self.poisson);
        (e * nu / (1.0 - nu * nu), e / (2.0 * (1.0 + nu)))
    }

    /// The sheet's energy, stress and tangent at Green strain `e`.
    #[inline]
    pub fn response(&self, e: &Matrix2<f64>) -> SheetStress {
        match &self.polynomial_kpa {
            Some(k) => sheet_law::polynomial(e, k),
            None => {
                let (lam, mu) = self.plane_stress_lame();
                sheet_law::saint_venant(e, lam, mu)
            }
        }
    }
}

/// The reference triangle in its own plane: the constant shape-function gradients, its area,
/// and the in-plane frame (to express a 3D pre-stretch direction in it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MembraneGeometry {
    /// `g_a`, 1/mm, in the frame `(e1, e2)`.
    pub grad: [Vector2<f64>; 3],
    /// Reference area, mm^2.
    pub area: f64,
    pub e1: Vector3<f64>,
    pub e2: Vector3<f64>,
}

impl MembraneGeometry {
    /// `None` for a degenerate triangle.
    pub fn new(x: [[f64; 3]; 3]) -> Option<Self> {
        let p = x.map(Vector3::from);
        let (a, b) = (p[1] - p[0], p[2] - p[0]);
        let n = a.cross(&b);
        let area = 0.5 * n.norm();
        if area.is_nan() || area <= 0.0 || !area.is_finite() {
            return None;
        }
        let e1 = a.normalize();
        let e2 = n.normalize().cross(&e1);
        // in-plane coordinates of the corners: (0,0), (|a|,0), (b.e1, b.e2)
        let (x1, x2, y2) = (a.norm(), b.dot(&e1), b.dot(&e2));
        // gradients of the linear shape functions of the triangle (0,0), (x1,0), (x2,y2)
        let two_a = x1 * y2;
        let grad = [
            Vector2::new(-y2, x2 - x1) / two_a,
            Vector2::new(y2, -x2) / two_a,
            Vector2::new(0.0, x1) / two_a,
        ];
        Some(Self { grad, area, e1, e2 })
    }

    /// The rest-state gradients `G_a = F_0^T g_a` and area `A_0` for a pre-stretch
    /// `lambda_0` along `direction` (3D; only its in-plane part counts, normalised). A
    /// direction with no in-plane part, or `lambda_0 = 1`, leaves the reference as the rest
    /// state.
    pub fn rest(&self, lambda_0: f64, direction: &Vector3<f64>) -> ([Vector2<f64>; 3], f64) {
        let d = Vector2::new(direction.dot(&self.e1), direction.dot(&self.e2));
        let len = d.norm();
        if len < 1e-12 || lambda_0 == 1.0 {
            return (self.grad, self.area);
        }
        let d = d / len;
        // F_0 symmetric: F_0^T = F_0 = I + (lambda_0 - 1) d d^T, det F_0 = lambda_0
        let f0 = Matrix2::identity() + d * d.transpose() * (lambda_0 - 1.0);
        (self.grad.map(|g| f0 * g), self.area / lambda_0)
    }
}

/// `F`, the Green strain `E` and the law's response of Eqs. (1)–(3).
#[inline]
fn kinematics(
    grad: &[Vector2<f64>; 3],
    x: &[Vector3<f64>; 3],
    fabric: &Fabric,
) -> (Matrix3x2<f64>, Matrix2<f64>, SheetStress) {
    let mut f = Matrix3x2::zeros();
    for a in 0..3 {
        f += x[a] * grad[a].transpose();
    }
    let e = (f.transpose() * f - Matrix2::identity()) * 0.5;
    let r = fabric.response(&e);
    (f, e, r)
}

/// Energy, residual (internal force, mN) and tangent of one membrane triangle at current
/// positions `x` (mm), with rest gradients `grad` and rest area `area` (from
/// [`MembraneGeometry::rest`]). Eqs. (1)–(6).
#[inline]
pub fn membrane(
    grad: &[Vector2<f64>; 3],
    area: f64,
    x: &[Vector3<f64>; 3],
    fabric: &Fabric,
    out: &mut ElementOutput<NDOF>,
) {
    let vol = area * fabric.thickness_mm;
    let (f, _, r) = kinematics(grad, x, fabric);
    let s = r.stress;
    // (4)
    out.energy = vol * r.energy;
    // (5)
    let fs = f * s;
    for a in 0..3 {
        let r = fs * grad[a] * vol;
        for i in 0..3 {
            out.residual[3 * a + i] = r[i];
        }
    }
    // (6): dE for a unit move of node b along axis k is sym(F^T e_k g_b^T); dS follows (3)
    for b in 0..3 {
        for k in 0..3 {
            let fk = Vector2::new(f[(k, 0)], f[(k, 1)]);
            let h = fk * grad[b].transpose();
            let de = (h + h.transpose()) * 0.5;
            let ds = r.stress_change(&de);
            let col = 3 * b + k;
            for a in 0..3 {
                let material = f * (ds * grad[a]) * vol;
                let geometric = grad[a].dot(&(s * grad[b])) * vol;
                for i in 0..3 {
                    out.tangent[(3 * a + i, col)] =
                        material[i] + if i == k { geometric } else { 0.0 };
                }
            }
        }
    }
}

/// The membrane stress of one triangle: the Cauchy membrane force per unit current length
/// (`sigma t`, mN/mm = N/m) as its two principal values, largest first, and the Green strain's
/// largest principal value, at current positions `x`.
pub fn membrane_stress(
    grad: &[Vector2<f64>; 3],
    x: &[Vector3<f64>; 3],
    fabric: &Fabric,
) -> ([f64; 2], f64) {
    let (f, e, r) = kinematics(grad, x, fabric);
    let s = r.stress;
    let c = f.transpose() * f;
    // Cauchy membrane force n = F S F^T t / J_s with J_s = sqrt(det C) the area ratio
    let js = c.determinant().max(0.0).sqrt();
    let n = f * s * f.transpose() * (fabric.thickness_mm / js.max(1e-300));
    let eig = n.symmetric_eigenvalues();
    let mut v: Vec<f64> = eig.iter().copied().collect();
    v.sort_by(|a, b| b.total_cmp(a));
    let ee = e.symmetric_eigenvalues();
    ([v[0], v[1]], ee[0].max(ee[1]))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn triangle() -> MembraneGeometry {
        MembraneGeometry::new([[0.0, 0.0, 0.0], [4.0, 0.5, 0.3], [1.0, 3.0, -0.4]]).unwrap()
    }

    const FABRIC: Fabric = Fabric::linear(1318.0, 0.34, 0.75);

    fn positions() -> [Vector3<f64>; 3] {
        // stretched, rotated and slightly sheared
        [
            Vector3::new(0.1, -0.2, 0.05),
            Vector3::new(4.3, 1.2, 0.9),
            Vector3::new(0.4, 3.4, 0.2),
        ]
    }

    /// Residual = dW/dx and tangent = dr/dx by central differences, with and without a
    /// pre-stretch (relative error below 1e-6).
    #[test]
    fn residual_and_tangent_match_finite_differences() {
        let g = triangle();
        let skin = Fabric::polynomial([0.031, 0.030, 0.0225, 0.050, 0.060], 1.0);
        for (lambda_0, dir, fabric) in [
            (1.0, Vector3::x(), FABRIC),
            (1.2, Vector3::new(1.0, 0.3, 0.0), FABRIC),
            (1.0, Vector3::x(), skin),
            (1.2, Vector3::new(1.0, 0.3, 0.0), skin),
        ] {
            let (grad, area) = g.rest(lambda_0, &dir);
            let x0 = positions();
            let mut out = ElementOutput::<NDOF>::zeros();
            membrane(&grad, area, &x0, &fabric, &mut out);
            let scale_r = out.residual.amax();
            let scale_k = out.tangent.amax();
            let h = 1e-6;
            for col in 0..NDOF {
                let (mut xp, mut xm) = (x0, x0);
                xp[col / 3][col % 3] += h;
                xm[col / 3][col % 3] -= h;
                let (mut op, mut om) = (ElementOutput::zeros(), ElementOutput::zeros());
                membrane(&grad, area, &xp, &fabric, &mut op);
                membrane(&grad, area, &xm, &fabric, &mut om);
                let de = (op.energy - om.energy) / (2.0 * h);
                assert!(
                    (de - out.residual[col]).abs() / scale_r < 1e-6,
                    "dW/dx[{col}] {de} vs {}",
                    out.residual[col]
                );
                for row in 0..NDOF {
                    let dr = (op.residual[row] - om.residual[row]) / (2.0 * h);
                    let err = (dr - out.tangent[(row, col)]).abs() / scale_k;
                    assert!(
                        err < 1e-6,
                        "K[{row},{col}] {dr} vs {}",
                        out.tangent[(row, col)]
                    );
                }
            }
            // the tangent of a hyperelastic membrane is symmetric
            assert!((out.tangent - out.tangent.transpose()).amax() / scale_k < 1e-12);
        }
    }

    /// A rigid rotation of the reference is stress free; a uniaxial stretch lambda along e1
    /// with free contraction carries the closed-form force E (lambda^2 - 1) / 2 * lambda t per
    /// unit reference width (S = E E_11 in uniaxial plane stress, P = lambda S).
    #[test]
    fn rigid_rotation_is_stress_free_and_uniaxial_stretch_is_exact() {
        let g = MembraneGeometry::new([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 0.0]]).unwrap();
        let rot = nalgebra::Rotation3::from_euler_angles(0.4, -0.7, 1.1);
        let ref_x = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 0.0]].map(Vector3::from);
        let x = ref_x.map(|p| rot * p + Vector3::new(3.0, -1.0, 2.0));
        let mut out = ElementOutput::<NDOF>::zeros();
        membrane(&g.grad, g.area, &x, &FABRIC, &mut out);
        assert!(out.energy.abs() < 1e-12 && out.residual.amax() < 1e-12);
        // uniaxial: x-stretch lambda, y-contraction from S_22 = 0
        let lambda: f64 = 1.2;
        let e11 = 0.5 * (lambda * lambda - 1.0);
        let e22 = -FABRIC.poisson * e11; // plane stress: S_22 = 0 <=> E_22 = -nu E_11
        let lambda2 = (1.0 + 2.0 * e22).sqrt();
        let x = ref_x.map(|p| Vector3::new(lambda * p[0], lambda2 * p[1], 0.0));
        membrane(&g.grad, g.area, &x, &FABRIC, &mut out);
        // the force at the two x = 2 end nodes... only node 1 is at x = 2 and carries the
        // whole edge's share: sum of x-forces on the right minus left = P t * height
        let p = FABRIC.young_kpa * e11 * lambda;
        let expected = p * FABRIC.thickness_mm * 1.0; // reference height 1 mm at the far end
                                                      // with one CST the force resultant through any section is P t h (h the reference
                                                      // height of the triangle over x, which averages to 1/2 over the element); the nodal
                                                      // x-forces are -P t h / 2 on nodes 0 and 2 together, +P t h / 2 on node 1
        let right = out.residual[3];
        assert!(
            (right - 0.5 * expected).abs() < 1e-9 * expected,
            "{right} vs {}",
            0.5 * expected
        );
        assert!(out.residual[4].abs() < 1e-9 * expected, "no y-force");
    }

    /// A pre-stretch of lambda_0 along e1 makes the reference carry the force of a stretch
    /// lambda_0 from rest: with nothing moved, the residual equals that of the unstretched
    /// triangle stretched by lambda_0 along e1 with its width held (biaxial constraint).
    #[test]
    fn pre_stretch_equals_stretching_from_rest() {
        let ref_x = [[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let g = MembraneGeometry::new(ref_x).unwrap();
        let lambda_0 = 1.2;
        let (grad, area) = g.rest(lambda_0, &Vector3::x());
        let x = ref_x.map(Vector3::from);
        let mut pre = ElementOutput::<NDOF>::zeros();
        membrane(&grad, area, &x, &FABRIC, &mut pre);
        // the rest triangle, shorter by lambda_0 along x, stretched back to the reference
        let rest = [[0.0, 0.0, 0.0], [2.0 / lambda_0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let r = MembraneGeometry::new(rest).unwrap();
        let mut direct = ElementOutput::<NDOF>::zeros();
        membrane(&r.grad, r.area, &x, &FABRIC, &mut direct);
        assert!((pre.residual - direct.residual).amax() < 1e-9 * direct.residual.amax());
        assert!((pre.energy - direct.energy).abs() < 1e-9 * direct.energy);
    }
}
