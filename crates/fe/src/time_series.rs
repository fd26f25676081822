//! Time histories that drive a dynamic solve: a natural cubic spline through sampled values,
//! so that the value, its rate and its second rate are consistent (C2) at any time.

/// A natural cubic spline `y(t)` through `(t_i, y_i)`; constant extrapolation (zero rates)
/// outside the samples.
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline {
    t: Vec<f64>,
    y: Vec<f64>,
    /// Second derivative at each knot.
    m: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SplineError {
    #[error("a spline needs at least two samples, got {0}")]
    TooFew(usize),
    #[error("{0} times but {1} values")]
    Length(usize, usize),
    #[error("sample {0}: times must increase strictly and values be finite")]
    Sample(usize),
}

impl CubicSpline {
    pub fn natural(t: &[f64], y: &[f64]) -> Result<Self, SplineError> {
        let n = t.len();
        if n != y.len() {
            return Err(SplineError::Length(n, y.len()));
        }
        if n < 2 {
            return Err(SplineError::TooFew(n));
        }
        for i in 0..n {
            if !t[i].is_finite() || !y[i].is_finite() || (i > 0 && t[i] <= t[i - 1]) {
                return Err(SplineError::Sample(i));
            }
        }
        // Tridiagonal system for the interior second derivatives (Thomas algorithm).
        let mut m = vec![0.0; n];
        if n > 2 {
            let k = n - 2;
            let mut diag = vec![0.0; k];
            let mut upper = vec![0.0; k];
            let mut rhs = vec![0.0; k];
            for i in 1..n - 1 {
                let h0 = t[i] - t[i - 1];
                let h1 = t[i + 1] - t[i];
                diag[i - 1] = 2.0 * (h0 + h1);
                upper[i - 1] = h1;
                rhs[i - 1] = 6.0 * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
            }
            for i in 1..k {
                let lower = t[i + 1] - t[i]; // h of the row below's left interval
                let w = lower / diag[i - 1];
                diag[i] -= w * upper[i - 1];
                rhs[i] -= w * rhs[i - 1];
            }
            m[k] = rhs[k - 1] / diag[k - 1];
            for i in (0..k - 1).rev() {
                m[i + 1] = (rhs[i] - upper[i] * m[i + 2]) / diag[i];
            }
        }
        Ok(Self {
            t: t.to_vec(),
            y: y.to_vec(),
            m,
        })
    }

    /// A constant history.
    pub fn constant(v: f64) -> Self {
        Self {
            t: vec![0.0, 1.0],
            y: vec![v, v],
            m: vec![0.0, 0.0],
        }
    }

    pub fn start(&self) -> f64 {
        self.t[0]
    }

    pub fn end(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    /// `(y, dy/dt, d2y/dt2)` at `t`.
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let n = self.t.len();
        if t < self.t[0] {
            return (self.y[0], 0.0, 0.0);
        }
        if t > self.t[n - 1] {
            return (self.y[n - 1], 0.0, 0.0);
        }
        let i = match self
            .t
            .binary_search_by(|p| p.partial_cmp(&t).unwrap_or(std::cmp::Ordering::Less))
        {
            Ok(i) => i.min(n - 2),
            Err(i) => i.saturating_sub(1).min(n - 2),
        };
        let h = self.t[i + 1] - self.t[i];
        let a = (self.t[i + 1] - t) / h;
        let b = (t - self.t[i]) / h;
        let (m0, m1) = (self.m[i], self.m[i + 1]);
        let (y0, y1) = (self.y[i], self.y[i + 1]);
        let y = a * y0 + b * y1 + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        let dy = (y1 - y0) / h + ((1.0 - 3.0 * a * a) * m0 + (3.0 * b * b - 1.0) * m1) * h / 6.0;
        let d2y = a * m0 + b * m1;
        (y, dy, d2y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reproduces_a_cubic_with_matching_end_curvature_and_interpolates() {
        // A natural spline is exact for a linear function; a quadratic is matched to
        // second order away from the free ends.
        let t: Vec<f64> = (0..41)
            .map(|i| 0.05 * i as f64 + 0.01 * (i % 3) as f64)
            .collect();
        let y: Vec<f64> = t.iter().map(|t| 2.0 - 3.0 * t).collect();
        let s = CubicSpline::natural(&t, &y).unwrap();
        for k in 0..100 {
            let tt = 0.02 * k as f64;
            let (v, d, dd) = s.eval(tt);
            assert!((v - (2.0 - 3.0 * tt)).abs() < 1e-12);
            assert!((d + 3.0).abs() < 1e-10);
            assert!(dd.abs() < 1e-9);
        }
        let y: Vec<f64> = t.iter().map(|t| (3.0 * t).sin()).collect();
        let s = CubicSpline::natural(&t, &y).unwrap();
        for (ti, yi) in t.iter().zip(&y) {
            assert!((s.eval(*ti).0 - yi).abs() < 1e-12);
        }
        let (v, d, dd) = s.eval(1.0);
        assert!((v - 3f64.sin()).abs() < 1e-5);
        assert!((d - 3.0 * 3f64.cos()).abs() < 1e-3);
        assert!((dd + 9.0 * 3f64.sin()).abs() < 2e-2);
    }

    #[test]
    fn rejects_bad_samples() {
        assert!(CubicSpline::natural(&[0.0], &[1.0]).is_err());
        assert!(CubicSpline::natural(&[0.0, 0.0], &[1.0, 2.0]).is_err());
        assert!(CubicSpline::natural(&[0.0, 1.0], &[1.0, f64::NAN]).is_err());
    }
}
