//! Piecewise-linear load curves over the pseudo-time `t` in [0, 1] of a static solve.

/// `(t, scale)` points, `t` increasing; constant extrapolation outside. The default is the
/// ramp `(0, 0) -> (1, 1)`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize, schemars::JsonSchema)
)]
#[cfg_attr(feature = "serde", serde(transparent))]
pub struct LoadCurve {
    pub points: Vec<[f64; 2]>,
}

impl Default for LoadCurve {
    fn default() -> Self {
        Self::ramp()
    }
}

impl LoadCurve {
    pub fn ramp() -> Self {
        Self {
            points: vec![[0.0, 0.0], [1.0, 1.0]],
        }
    }

    pub fn constant(v: f64) -> Self {
        Self {
            points: vec![[0.0, v]],
        }
    }

    /// True when the times increase strictly and all values are finite.
    pub fn is_valid(&self) -> bool {
        !self.points.is_empty()
            && self
                .points
                .iter()
                .all(|p| p[0].is_finite() && p[1].is_finite())
            && self.points.windows(2).all(|w| w[1][0] > w[0][0])
    }

    pub fn value(&self, t: f64) -> f64 {
        let p = &self.points;
        match p.len() {
            0 => 0.0,
            1 => p[0][1],
            _ => {
                if t <= p[0][0] {
                    return p[0][1];
                }
                for w in p.windows(2) {
                    if t <= w[1][0] {
                        let s = (t - w[0][0]) / (w[1][0] - w[0][0]);
                        return w[0][1] + s * (w[1][1] - w[0][1]);
                    }
                }
                p[p.len() - 1][1]
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn interpolates_and_extrapolates() {
        let c = LoadCurve {
            points: vec![[0.0, 0.0], [0.5, 2.0], [1.0, 1.0]],
        };
        assert_eq!(c.value(-1.0), 0.0);
        assert_eq!(c.value(0.25), 1.0);
        assert_eq!(c.value(0.75), 1.5);
        assert_eq!(c.value(2.0), 1.0);
        assert!(c.is_valid());
        assert!(!LoadCurve {
            points: vec![[0.5, 0.0], [0.5, 1.0]]
        }
        .is_valid());
        assert_eq!(LoadCurve::ramp().value(0.3), 0.3);
    }
}
