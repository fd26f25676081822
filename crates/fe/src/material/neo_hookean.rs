//! Neo-Hookean: `W_iso = C10 (I1_bar - 3)`, initial shear modulus `mu = 2 C10`
//! (seed 003 Eq. 2 with `C1 = mu / 2`).

use super::{Hyperelastic, IsochoricEnergy};

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NeoHookean {
    /// C10 (kPa).
    pub c10: f64,
}

impl Hyperelastic for NeoHookean {
    #[inline]
    fn isochoric(&self, i1_bar: f64, _i2_bar: f64) -> IsochoricEnergy {
        IsochoricEnergy {
            w: self.c10 * (i1_bar - 3.0),
            dw: [self.c10, 0.0],
            d2w: [[0.0; 2]; 2],
        }
    }
    fn initial_shear_modulus(&self) -> f64 {
        2.0 * self.c10
    }
}
