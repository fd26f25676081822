//! Implants as a surgeon chooses them: volume, base width, projection, profile (a catalogue's
//! entry: `mammasim_jobs::implant_catalogue`). An implant's rest shape is the dome
//!
//! ```text
//! z(r) = P (1 − (r / R)²)^k,   R = W / 2,   V = π R² P / (k + 1)                       (1)
//! ```
//!
//! whose exponent `k` makes its volume the entry's (`k = 1/2` for the catalogue's).

use serde::{Deserialize, Serialize};

/// One implant: its volume, base width and projection.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ImplantShape {
    pub id: String,
    pub profile: String,
    pub volume_ml: f64,
    pub width_mm: f64,
    pub projection_mm: f64,
}

/// The smallest and largest exponent `k` of Eq. 1 taken: from a flat-topped disc to a
/// pointed cone's volume.
pub const EXPONENT_RANGE: (f64, f64) = (0.05, 3.0);

impl ImplantShape {
    /// `k` of Eq. 1.
    pub fn exponent(&self) -> f64 {
        let r = 0.5 * self.width_mm;
        std::f64::consts::PI * r * r * self.projection_mm / (1000.0 * self.volume_ml) - 1.0
    }

    /// Why these dimensions are not an implant's, if they are not: positive and finite, and a
    /// volume a dome of that width and projection can hold (Eq. 1 with `k` in
    /// [`EXPONENT_RANGE`]).
    pub fn check(&self) -> Result<(), String> {
        let dims = [self.volume_ml, self.width_mm, self.projection_mm];
        if !dims.iter().all(|v| v.is_finite() && *v > 0.0) {
            return Err("volume, width and projection must be positive".into());
        }
        let k = self.exponent();
        let (lo, hi) = EXPONENT_RANGE;
        if !(lo..=hi).contains(&k) {
            let r = 0.5 * self.width_mm;
            let cylinder = std::f64::consts::PI * r * r * self.projection_mm / 1000.0;
            return Err(format!(
                "{} mL does not fit a dome {} mm wide and {} mm high (between {:.0} and {:.0} mL)",
                self.volume_ml,
                self.width_mm,
                self.projection_mm,
                cylinder / (1.0 + hi),
                cylinder / (1.0 + lo)
            ));
        }
        Ok(())
    }

    /// The dome's height at `r` mm from its axis (Eq. 1), mm.
    pub fn height(&self, r: f64) -> f64 {
        let rr = r / (0.5 * self.width_mm);
        if rr >= 1.0 {
            return 0.0;
        }
        self.projection_mm * (1.0 - rr * rr).powf(self.exponent())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A dome's volume by quadrature in r, `2 π ∫ z r dr`, mL.
    pub fn dome_volume_ml(e: &ImplantShape) -> f64 {
        let n = 20000;
        let r = 0.5 * e.width_mm;
        (0..n)
            .map(|i| {
                let x = (i as f64 + 0.5) / n as f64 * r;
                2.0 * std::f64::consts::PI * e.height(x) * x * r / n as f64
            })
            .sum::<f64>()
            / 1000.0
    }

    #[test]
    fn a_dome_holds_its_volume_and_an_impossible_one_is_refused() {
        for (w, p, v) in [
            (130.0, 40.0, 350.0),
            (110.0, 50.0, 300.0),
            (140.0, 30.0, 240.0),
        ] {
            let e = ImplantShape {
                id: "test".into(),
                profile: "moderate".into(),
                volume_ml: v,
                width_mm: w,
                projection_mm: p,
            };
            e.check().unwrap();
            assert!((dome_volume_ml(&e) - v).abs() < 0.005 * v, "{e:?}");
            assert_eq!(e.height(0.0), p);
            assert_eq!(e.height(0.5 * w), 0.0);
        }
        let flat = ImplantShape {
            id: "flat".into(),
            profile: "low".into(),
            volume_ml: 350.0,
            width_mm: 130.0,
            projection_mm: 5.0,
        };
        assert!(flat.check().unwrap_err().contains("does not fit"));
    }
}
