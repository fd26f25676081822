//! The stress of a membrane sheet from its in-plane right Cauchy–Green tensor `C` (2 × 2,
//! from rest), for the two laws a sheet may have:
//!
//! - St. Venant–Kirchhoff in plane stress (fabric, [`super::membrane`] Eq. 3);
//! - an incompressible hyperelastic sheet with the N = 2 polynomial (seed 003's skin: C10 31,
//!   C01 30, C11 22.5, C20 50, C02 60 Pa),
//!
//! ```text
//! W = C10 (I1 − 3) + C01 (I2 − 3) + C11 (I1 − 3)(I2 − 3) + C20 (I1 − 3)² + C02 (I2 − 3)²   (1)
//! λ3² = 1 / det C,   I1 = tr C + λ3²,   I2 = det C + λ3² tr C                                (2)
//! S = 2 ∂W/∂C   (the thickness stretch eliminated by incompressibility and σ33 = 0)          (3)
//! ```
//!
//! per unit reference volume. The polynomial's derivatives are exact, by hyper-dual numbers
//! ([`crate::hyper_dual`]) on `W(C11, C22, C12)`.

use crate::hyper_dual::{gradient_and_hessian, Real};
use nalgebra::{Matrix2, Matrix3};

/// What a sheet's law gives at one strain: the energy per unit reference volume (kPa), the
/// second Piola–Kirchhoff stress `S` (kPa), and `D` with `[dS11, dS22, dS12] = D [dE11, dE22,
/// dE12]` (tensor components of the Green strain `E = (C − I) / 2`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SheetStress {
    pub energy: f64,
    pub stress: Matrix2<f64>,
    pub tangent: Matrix3<f64>,
}

/// St. Venant–Kirchhoff in plane stress with Lamé constants `lam`, `mu` (kPa).
#[inline]
pub fn saint_venant(e: &Matrix2<f64>, lam: f64, mu: f64) -> SheetStress {
    let tr = e.trace();
    SheetStress {
        energy: 0.5 * lam * tr * tr + mu * e.component_mul(e).sum(),
        stress: Matrix2::identity() * (lam * tr) + e * (2.0 * mu),
        tangent: Matrix3::new(
            lam + 2.0 * mu,
            lam,
            0.0,
            lam,
            lam + 2.0 * mu,
            0.0,
            0.0,
            0.0,
            2.0 * mu,
        ),
    }
}

/// Eq. 1–2 at `c = (C11, C22, C12)`, `k = (C10, C01, C11, C20, C02)` in kPa.
pub fn polynomial_energy<S: Real>(c: &[S; 3], k: &[f64; 5]) -> S {
    let det = c[0] * c[1] - c[2] * c[2];
    let tr = c[0] + c[1];
    let l3 = S::from(1.0) / det;
    let i1 = tr + l3 - S::from(3.0);
    let i2 = det + l3 * tr - S::from(3.0);
    S::from(k[0]) * i1
        + S::from(k[1]) * i2
        + S::from(k[2]) * i1 * i2
        + S::from(k[3]) * i1 * i1
        + S::from(k[4]) * i2 * i2
}

/// The incompressible N = 2 polynomial sheet (Eq. 3) at Green strain `e`.
pub fn polynomial(e: &Matrix2<f64>, k: &[f64; 5]) -> SheetStress {
    let c = [
        1.0 + 2.0 * e[(0, 0)],
        1.0 + 2.0 * e[(1, 1)],
        e[(0, 1)] + e[(1, 0)],
    ];
    let (w, g, h) = gradient_and_hessian(&c, |c| polynomial_energy(c, k));
    // S = 2 ∂W/∂C; the shear component C12 = C21 appears once in `c`, so S12 = ∂W/∂c12
    let stress = Matrix2::new(2.0 * g[0], g[2], g[2], 2.0 * g[1]);
    // dc = (2 dE11, 2 dE22, 2 dE12)
    let tangent = Matrix3::new(
        4.0 * h[0][0],
        4.0 * h[0][1],
        4.0 * h[0][2],
        4.0 * h[1][0],
        4.0 * h[1][1],
        4.0 * h[1][2],
        2.0 * h[2][0],
        2.0 * h[2][1],
        2.0 * h[2][2],
    );
    SheetStress {
        energy: w,
        stress,
        tangent,
    }
}

impl SheetStress {
    /// `dS` for a strain change `de` (symmetric).
    #[inline]
    pub fn stress_change(&self, de: &Matrix2<f64>) -> Matrix2<f64> {
        let d = self.tangent * nalgebra::Vector3::new(de[(0, 0)], de[(1, 1)], de[(0, 1)]);
        Matrix2::new(d[0], d[2], d[2], d[1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seed 003's skin, kPa.
    const SKIN: [f64; 5] = [0.031, 0.030, 0.0225, 0.050, 0.060];

    /// Unstretched: no energy, no stress; the small-strain shear modulus is 2 (C10 + C01).
    #[test]
    fn the_polynomial_sheet_is_stress_free_at_rest_with_its_shear_modulus() {
        let r = polynomial(&Matrix2::zeros(), &SKIN);
        assert!(r.energy.abs() < 1e-15 && r.stress.amax() < 1e-15);
        // a small in-plane shear gamma: S12 = mu gamma, mu = 2 (C10 + C01)
        let g = 1e-6;
        let s = polynomial(&Matrix2::new(0.0, g / 2.0, g / 2.0, 0.0), &SKIN).stress;
        let mu = 2.0 * (SKIN[0] + SKIN[1]);
        assert!(
            (s[(0, 1)] / g - mu).abs() < 1e-6 * mu,
            "{} vs {mu}",
            s[(0, 1)] / g
        );
    }

    /// The incompressible uniaxial closed form: stretched by `λ` with the other in-plane
    /// stretch `λ^-1/2` (as the thickness), `S22 = 0` and the nominal stress is
    /// `P = 2 (λ − λ⁻²)(W1 + W2 / λ)`.
    #[test]
    fn uniaxial_stretch_follows_the_incompressible_closed_form() {
        for lambda in [1.1f64, 1.5, 2.0] {
            let l2 = 1.0 / lambda.sqrt();
            let e = Matrix2::new(
                0.5 * (lambda * lambda - 1.0),
                0.0,
                0.0,
                0.5 * (l2 * l2 - 1.0),
            );
            let s = polynomial(&e, &SKIN).stress;
            let i1 = lambda * lambda + 2.0 / lambda;
            let i2 = 2.0 * lambda + 1.0 / (lambda * lambda);
            let w1 = SKIN[0] + SKIN[2] * (i2 - 3.0) + 2.0 * SKIN[3] * (i1 - 3.0);
            let w2 = SKIN[1] + SKIN[2] * (i1 - 3.0) + 2.0 * SKIN[4] * (i2 - 3.0);
            let p = 2.0 * (lambda - lambda.powi(-2)) * (w1 + w2 / lambda);
            assert!(s[(1, 1)].abs() < 1e-12, "S22 {}", s[(1, 1)]);
            assert!(
                (lambda * s[(0, 0)] - p).abs() < 1e-12 * p,
                "{} vs {p}",
                lambda * s[(0, 0)]
            );
        }
    }

    /// The tangent is dS/dE by central differences, for both laws.
    #[test]
    fn the_tangents_match_finite_differences() {
        let e0 = Matrix2::new(0.21, -0.07, -0.07, 0.12);
        type Law<'a> = &'a dyn Fn(&Matrix2<f64>) -> SheetStress;
        let svk = |e: &Matrix2<f64>| saint_venant(e, 300.0, 200.0);
        let skin = |e: &Matrix2<f64>| polynomial(e, &SKIN);
        let laws: [Law; 2] = [&skin, &svk];
        for law in laws {
            let r = law(&e0);
            let h = 1e-6;
            for (k, unit) in [
                Matrix2::new(1.0, 0.0, 0.0, 0.0),
                Matrix2::new(0.0, 0.0, 0.0, 1.0),
                Matrix2::new(0.0, 0.5, 0.5, 0.0),
            ]
            .iter()
            .enumerate()
            {
                let (p, m) = (law(&(e0 + unit * h)), law(&(e0 - unit * h)));
                let ds = (p.stress - m.stress) / (2.0 * h);
                // dE12 = 1/2 for the shear unit: D's third column is per unit dE12
                let mut de = nalgebra::Vector3::zeros();
                de[k] = if k == 2 { 0.5 } else { 1.0 };
                let d = r.tangent * de;
                let exact = Matrix2::new(d[0], d[2], d[2], d[1]);
                assert!(
                    (ds - exact).amax() < 1e-6 * r.tangent.amax(),
                    "{ds} vs {exact}"
                );
                // and S = dW/dE
                let dw = (p.energy - m.energy) / (2.0 * h);
                let s = r.stress.component_mul(unit).sum();
                assert!(
                    (dw - s).abs() < 1e-6 * r.stress.amax().max(1e-3),
                    "{dw} vs {s}"
                );
            }
        }
    }
}
