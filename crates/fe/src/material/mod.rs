//! Hyperelastic materials in the decoupled form `W(C) = W_iso(I1_bar, I2_bar) + U(J)`
//! (seed 003 Eq. 1; seed 000 Eq. 1–2), with `I1_bar = J^(-2/3) I1` and `I2_bar = J^(-4/3) I2`.
//!
//! A model supplies only its isochoric energy and the first and second derivatives with
//! respect to the modified invariants ([`Hyperelastic::isochoric`]); the chain rule to the
//! second Piola–Kirchhoff stress and the material tangent lives once, in [`invariants`].
//! Units: kPa for moduli, 1/kPa for D1.

mod invariants;
mod mooney_rivlin;
mod neo_hookean;
mod stability;

pub use invariants::{decoupled_point, decoupled_response, isochoric_response, Response};
pub use mooney_rivlin::MooneyRivlin;
pub use neo_hookean::NeoHookean;
pub use stability::{drucker_check, StabilityWarning};

use nalgebra::Matrix3;

/// The isochoric energy and its derivatives with respect to `(I1_bar, I2_bar)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IsochoricEnergy {
    pub w: f64,
    /// `[dW/dI1_bar, dW/dI2_bar]`
    pub dw: [f64; 2],
    /// `d2W/dIi_bar dIj_bar`
    pub d2w: [[f64; 2]; 2],
}

/// A hyperelastic law written on the modified invariants.
pub trait Hyperelastic: Send + Sync {
    /// Isochoric strain energy density (kPa) and its derivatives.
    fn isochoric(&self, i1_bar: f64, i2_bar: f64) -> IsochoricEnergy;
    /// Initial shear modulus mu (kPa).
    fn initial_shear_modulus(&self) -> f64;
}

/// The isochoric laws mammasim knows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Law {
    NeoHookean(NeoHookean),
    MooneyRivlin(MooneyRivlin),
}

impl Hyperelastic for Law {
    #[inline(always)]
    fn isochoric(&self, i1_bar: f64, i2_bar: f64) -> IsochoricEnergy {
        match self {
            Law::NeoHookean(m) => m.isochoric(i1_bar, i2_bar),
            Law::MooneyRivlin(m) => m.isochoric(i1_bar, i2_bar),
        }
    }
    fn initial_shear_modulus(&self) -> f64 {
        match self {
            Law::NeoHookean(m) => m.initial_shear_modulus(),
            Law::MooneyRivlin(m) => m.initial_shear_modulus(),
        }
    }
}

/// Bulk modulus K (kPa) from the initial shear modulus and Poisson's ratio:
/// `K = 2 mu (1 + nu) / (3 (1 - 2 nu))`.
pub fn bulk_modulus_from_nu(mu: f64, nu: f64) -> f64 {
    2.0 * mu * (1.0 + nu) / (3.0 * (1.0 - 2.0 * nu))
}

/// Bulk modulus K (kPa) from the Abaqus-style D1 (1/kPa), `U = (J - 1)^2 / D1`, so `K = 2 / D1`.
pub fn bulk_modulus_from_d1(d1: f64) -> f64 {
    2.0 / d1
}

/// A material point: an isochoric law, the volumetric energy `U(J) = K/2 (J - 1)^2`, and a
/// mass density.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    pub law: Law,
    /// Bulk modulus K, kPa.
    pub bulk_modulus: f64,
    /// Density, kg/m^3.
    pub density_kg_m3: f64,
}

impl Material {
    pub fn new(law: Law, bulk_modulus: f64, density_kg_m3: f64) -> Self {
        Self {
            law,
            bulk_modulus,
            density_kg_m3,
        }
    }

    /// Small-strain-equivalent elastic material (thorax, skin layers): a neo-Hookean with
    /// `mu = E / (2 (1 + nu))` and `K = E / (3 (1 - 2 nu))`; it reduces to Hooke's law for
    /// small strains and stays polyconvex-ish and frame-indifferent for large ones.
    pub fn elastic(e_kpa: f64, nu: f64, density_kg_m3: f64) -> Self {
        let mu = e_kpa / (2.0 * (1.0 + nu));
        let k = e_kpa / (3.0 * (1.0 - 2.0 * nu));
        Self::new(
            Law::NeoHookean(NeoHookean { c10: 0.5 * mu }),
            k,
            density_kg_m3,
        )
    }

    pub fn initial_shear_modulus(&self) -> f64 {
        self.law.initial_shear_modulus()
    }

    /// Every stiffness coefficient (the law's and the bulk modulus) times `factor`: the
    /// compensation factor of seed 000 is `scaled(1 / alpha)`. Poisson's ratio and the
    /// density are unchanged.
    pub fn scaled(&self, factor: f64) -> Self {
        let law = match self.law {
            Law::NeoHookean(m) => Law::NeoHookean(NeoHookean {
                c10: m.c10 * factor,
            }),
            Law::MooneyRivlin(m) => Law::MooneyRivlin(MooneyRivlin {
                c10: m.c10 * factor,
                c01: m.c01 * factor,
                c11: m.c11 * factor,
                c20: m.c20 * factor,
                c02: m.c02 * factor,
            }),
        };
        Self::new(law, self.bulk_modulus * factor, self.density_kg_m3)
    }

    /// Initial Poisson's ratio implied by mu and K.
    pub fn poisson_ratio(&self) -> f64 {
        let mu = self.initial_shear_modulus();
        let k = self.bulk_modulus;
        (3.0 * k - 2.0 * mu) / (2.0 * (3.0 * k + mu))
    }

    /// Volumetric energy `U(J) = K/2 (J - 1)^2` and its first two derivatives.
    #[inline]
    pub fn volumetric(&self, j: f64) -> (f64, f64, f64) {
        let k = self.bulk_modulus;
        (0.5 * k * (j - 1.0) * (j - 1.0), k * (j - 1.0), k)
    }

    /// Full response (energy, S, material tangent) for the right Cauchy–Green tensor `c`.
    #[inline(always)]
    pub fn response(&self, c: &Matrix3<f64>) -> Response {
        let j = c.determinant().max(0.0).sqrt();
        let (u, du, d2u) = self.volumetric(j);
        let r = decoupled_response(&self.law, c, du, d2u);
        Response {
            energy: r.energy + u,
            ..r
        }
    }

    /// Strain energy density W(C), kPa.
    pub fn strain_energy(&self, c: &Matrix3<f64>) -> f64 {
        self.response(c).energy
    }

    /// Second Piola–Kirchhoff stress `S = 2 dW/dC`, kPa.
    pub fn second_piola_kirchhoff(&self, c: &Matrix3<f64>) -> Matrix3<f64> {
        crate::tensor::from_voigt(&self.response(c).stress)
    }

    /// Cauchy stress `sigma = F S F^T / J` for a deformation gradient `f`, kPa.
    pub fn cauchy_stress(&self, f: &Matrix3<f64>) -> Matrix3<f64> {
        let c = f.transpose() * f;
        let s = self.second_piola_kirchhoff(&c);
        f * s * f.transpose() / f.determinant()
    }
}

#[cfg(test)]
mod tests;
