//! Five-term Mooney–Rivlin (second-order polynomial) on the modified invariants
//! (seed 000 Eq. 1; seed 001 Table 4):
//! `W_iso = C10 (I1b-3) + C01 (I2b-3) + C11 (I1b-3)(I2b-3) + C20 (I1b-3)^2 + C02 (I2b-3)^2`,
//! initial shear modulus `mu = 2 (C10 + C01)`.

use super::{Hyperelastic, IsochoricEnergy};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MooneyRivlin {
    pub c10: f64,
    pub c01: f64,
    pub c11: f64,
    pub c20: f64,
    pub c02: f64,
}

impl MooneyRivlin {
    /// True when any coefficient is negative (allowed, but stability must be checked).
    pub fn has_negative_coefficient(&self) -> bool {
        [self.c10, self.c01, self.c11, self.c20, self.c02]
            .iter()
            .any(|&c| c < 0.0)
    }
}

impl Hyperelastic for MooneyRivlin {
    #[inline]
    fn isochoric(&self, i1_bar: f64, i2_bar: f64) -> IsochoricEnergy {
        let x = i1_bar - 3.0;
        let y = i2_bar - 3.0;
        IsochoricEnergy {
            w: self.c10 * x + self.c01 * y + self.c11 * x * y + self.c20 * x * x + self.c02 * y * y,
            dw: [
                self.c10 + self.c11 * y + 2.0 * self.c20 * x,
                self.c01 + self.c11 * x + 2.0 * self.c02 * y,
            ],
            d2w: [[2.0 * self.c20, self.c11], [self.c11, 2.0 * self.c02]],
        }
    }
    fn initial_shear_modulus(&self) -> f64 {
        2.0 * (self.c10 + self.c01)
    }
}
