//! Drucker stability check of an isochoric law, as commercial codes do for polynomial
//! models with negative coefficients: along incompressible uniaxial, equibiaxial and planar
//! (pure shear) paths the nominal stress must increase with stretch.

use super::Hyperelastic;

/// A stretch range on a loading path where the law loses Drucker stability.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, schemars::JsonSchema))]
pub struct StabilityWarning {
    /// "uniaxial", "equibiaxial" or "planar".
    pub path: &'static str,
    /// First stretch (tension > 1, compression < 1) at which stability is lost.
    pub stretch: f64,
}

impl std::fmt::Display for StabilityWarning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "material is not Drucker-stable in {} deformation at stretch {:.2}",
            self.path, self.stretch
        )
    }
}

/// Principal Cauchy stress difference `sigma_1 - sigma_3` for an incompressible path with
/// principal stretches `(l, l^m, l^(-1-m))`, where the third direction is traction free.
fn nominal_stress<L: Hyperelastic + ?Sized>(law: &L, l: f64, m: f64) -> f64 {
    let l1 = l;
    let l2 = l.powf(m);
    let l3 = 1.0 / (l1 * l2);
    let (a, b, c) = (l1 * l1, l2 * l2, l3 * l3);
    let i1 = a + b + c;
    let i2 = a * b + b * c + c * a;
    let e = law.isochoric(i1, i2);
    // sigma_i = 2 (W1 + W2 (I1 - l_i^2)) l_i^2 - p; eliminate p with sigma_3 = 0.
    let s1 = 2.0 * (e.dw[0] + e.dw[1] * (i1 - a)) * a;
    let s3 = 2.0 * (e.dw[0] + e.dw[1] * (i1 - c)) * c;
    (s1 - s3) / l1
}

/// Checks the three paths for stretches in [0.1, 10] (the range commercial codes check) and
/// returns the first loss of stability on each path and direction.
pub fn drucker_check<L: Hyperelastic + ?Sized>(law: &L) -> Vec<StabilityWarning> {
    let paths: [(&'static str, f64); 3] =
        [("uniaxial", -0.5), ("equibiaxial", 1.0), ("planar", 0.0)];
    let mut out = Vec::new();
    for (name, m) in paths {
        let n = 400;
        'dir: for dir in [1.0f64, -1.0] {
            let mut prev = nominal_stress(law, 1.0, m);
            for k in 1..=n {
                let l = (dir * (k as f64) / (n as f64) * 10f64.ln()).exp();
                let t = nominal_stress(law, l, m);
                let increasing = if dir > 0.0 { t > prev } else { t < prev };
                if !increasing {
                    out.push(StabilityWarning {
                        path: name,
                        stretch: l,
                    });
                    continue 'dir;
                }
                prev = t;
            }
        }
    }
    out
}
