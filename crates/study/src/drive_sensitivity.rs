//! How a simulated lean's curves move when its drive moves: the linearized drive effect.
//!
//! The dynamic stage drives the torso by the lean angle measured from torso markers, so the
//! markers' noise moves the simulations as well as the data. Re-simulating under re-noised
//! drives costs a full dynamic run per draw; instead the curves' first-order change is taken
//! from the reference run itself. With `y(t)` a simulated output (the nipple distance, a
//! body-frame nipple coordinate) and `phi(t)` the drive,
//!
//! ```text
//!   y_p(t) - y(t) ≈ S(t) (phi_p(t) - phi(t)) - S(t0) (phi_p(t0) - phi(t0)),     (1)
//!   S(t) = dy/dphi, the slope of y against phi over the samples within ±1° of phi(t),  (2)
//! ```
//!
//! the second term of (1) because both outputs are relative to the lean's first sample. (2)
//! is exact for a quasi-static lean (`y` a function of the pose); for a fast one it averages
//! the lag and ring of the breast, which is why [`super::calibrate`] checks (1) against full
//! re-simulations (`uncertainty.drive_draws`) and reports the misfit. The drive `phi_p` is
//! the perturbed angle through the same spline the solver uses ([`super::lean::drive_spline`]),
//! so noise the solver never sees is not counted.

use super::lean::{drive_spline, simulated_nipple_displacements, DynamicsSettings, LeanHistory};
use super::lean::{LeanError, Subject};
use super::trace_processing::TraceProcessingError;
use super::trace_processing::{
    nipple_distance_change_pct, resample_on_angle_within, ANGLE_TOLERANCE_DEG,
};
use super::uncertainty::Curves;

/// Half-width of the angle window of the slope (2), rad (1°); widened where the drive stands
/// still over it.
const SLOPE_WINDOW_RAD: f64 = 0.017_453_292_519_943_295;

/// The reference run's outputs and slopes (2) at the trace's frames of the lean (serialized
/// only to carry an evaluation to the process that aggregates it).
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct DriveSensitivity {
    /// Frame times, s.
    times: Vec<f64>,
    /// Measured lean angle at the frames (the curve's placement on the angle grid), degrees.
    theta_deg: Vec<f64>,
    /// The subject's scan angle, degrees (`phi = theta - scan`).
    scan_angle_deg: f64,
    /// The reference drive at the frames, rad.
    phi: Vec<f64>,
    /// The reference simulated dL at the frames, percent.
    dl_pct: Vec<f64>,
    /// Slopes (2) of dL (percent per rad) and of the body-frame displacements (mm per rad).
    ddl_dphi: Vec<f64>,
    dbody_dphi: Vec<[f64; 6]>,
    /// The drive's knot setting of the reference run (`None`: automatic).
    knot_s: Option<f64>,
}

impl DriveSensitivity {
    /// The sensitivity of the run `history`, driven by `theta_deg(times)` (the frames of the
    /// lean) with `settings`.
    pub fn of_run(
        subject: &Subject,
        history: &LeanHistory,
        times: &[f64],
        theta_deg: &[f64],
        settings: &DynamicsSettings,
    ) -> Self {
        let n = history.times.len();
        let body = simulated_nipple_displacements(subject, history, &history.times);
        let dl: Vec<f64> = history.nipples.iter().map(|s| s.distance_mm).collect();
        let phi = &history.phi_rad;
        // per sample of the run: [distance, body x6]
        let outputs: Vec<[f64; 7]> = (0..n)
            .map(|k| {
                let b = body.get(k).copied().unwrap_or([0.0; 6]);
                [dl[k], b[0], b[1], b[2], b[3], b[4], b[5]]
            })
            .collect();
        let slopes: Vec<[f64; 7]> = (0..n).map(|k| slope_at(phi, &outputs, k)).collect();
        let l0 = dl.first().copied().unwrap_or(1.0);
        let at = |t: f64| -> [f64; 7] { interpolate(&history.times, &slopes, t) };
        let mut ddl_dphi = Vec::with_capacity(times.len());
        let mut dbody_dphi = Vec::with_capacity(times.len());
        let mut dl_pct = Vec::with_capacity(times.len());
        let mut phi_ref = Vec::with_capacity(times.len());
        for &t in times {
            let s = at(t);
            // dL = 100 (d - l0) / l0: its slope is 100/l0 that of the distance
            ddl_dphi.push(100.0 * s[0] / l0);
            dbody_dphi.push([s[1], s[2], s[3], s[4], s[5], s[6]]);
            dl_pct.push(nipple_distance_change_pct(history.at(t).distance_mm, l0));
            phi_ref.push(history.drive.eval(t).0);
        }
        Self {
            times: times.to_vec(),
            theta_deg: theta_deg[..times.len().min(theta_deg.len())].to_vec(),
            scan_angle_deg: subject.scan_angle_deg,
            phi: phi_ref,
            dl_pct,
            ddl_dphi,
            dbody_dphi,
            knot_s: settings.drive_knot_s,
        }
    }

    /// True when there is no reference run (the drive's effect is then taken as zero).
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// The change (1) of the simulated curves on `grid` when the lean is driven and placed by
    /// the angles `theta_deg` (degrees, at the same frames) instead of the reference's.
    pub fn effect(&self, theta_deg: &[f64], grid: &[f64]) -> Result<Curves, LeanError> {
        let n = self.times.len();
        if theta_deg.len() < n {
            return Err(LeanError::History(format!(
                "a drive of {} frames for a reference of {n}",
                theta_deg.len()
            )));
        }
        let phi_p: Vec<f64> = theta_deg[..n]
            .iter()
            .map(|t| (t - self.scan_angle_deg).to_radians())
            .collect();
        let knot = match self.knot_s {
            Some(h) => h,
            None => super::lean::auto_knot_spacing(&self.times, &phi_p),
        };
        let spline = drive_spline(&self.times, &phi_p, knot)
            .map_err(|e| LeanError::History(e.to_string()))?;
        let d_phi: Vec<f64> = self
            .times
            .iter()
            .zip(&self.phi)
            .map(|(&t, &p)| spline.eval(t).0 - p)
            .collect();
        let (d0, s0, b0) = (d_phi[0], self.ddl_dphi[0], self.dbody_dphi[0]);
        let dl_p: Vec<f64> = (0..n)
            .map(|i| self.dl_pct[i] + self.ddl_dphi[i] * d_phi[i] - s0 * d0)
            .collect();
        let placed = |theta: &[f64], v: &[f64]| -> Result<Vec<f64>, TraceProcessingError> {
            resample_on_angle_within(theta, v, grid, ANGLE_TOLERANCE_DEG)
        };
        let moved = placed(&theta_deg[..n], &dl_p).map_err(history_error)?;
        let reference = placed(&self.theta_deg, &self.dl_pct).map_err(history_error)?;
        Ok(Curves {
            dl_grid: moved.iter().zip(&reference).map(|(a, b)| a - b).collect(),
            body: (0..n)
                .map(|i| std::array::from_fn(|k| self.dbody_dphi[i][k] * d_phi[i] - b0[k] * d0))
                .collect(),
        })
    }
}

fn history_error(e: TraceProcessingError) -> LeanError {
    LeanError::History(e.to_string())
}

/// The least-squares slope (2) of every output against `phi` over the samples within the
/// window of `phi[k]`, the window doubled (up to 16°) until the angles in it spread.
fn slope_at(phi: &[f64], outputs: &[[f64; 7]], k: usize) -> [f64; 7] {
    let mut h = SLOPE_WINDOW_RAD;
    for _ in 0..5 {
        let mut sums = (0.0, 0.0, 0.0, [0.0f64; 7], [0.0f64; 7]);
        for (p, y) in phi.iter().zip(outputs) {
            if (p - phi[k]).abs() <= h {
                sums.0 += 1.0;
                sums.1 += p;
                sums.2 += p * p;
                for j in 0..7 {
                    sums.3[j] += y[j];
                    sums.4[j] += p * y[j];
                }
            }
        }
        let (c, sp, spp, sy, spy) = sums;
        let var = spp / c - (sp / c).powi(2);
        // a spread of at least a tenth of the window
        if c >= 3.0 && var > (0.1 * h).powi(2) {
            return std::array::from_fn(|j| (spy[j] / c - sp / c * sy[j] / c) / var);
        }
        h *= 2.0;
    }
    [0.0; 7]
}

/// `values` (at `times`) linearly interpolated at `t`, clamped to the ends.
fn interpolate(times: &[f64], values: &[[f64; 7]], t: f64) -> [f64; 7] {
    let n = times.len().min(values.len());
    if n == 0 {
        return [0.0; 7];
    }
    if n == 1 || t <= times[0] {
        return values[0];
    }
    if t >= times[n - 1] {
        return values[n - 1];
    }
    let j = times[..n].partition_point(|&s| s <= t).clamp(1, n - 1);
    let w = ((t - times[j - 1]) / (times[j] - times[j - 1])).clamp(0.0, 1.0);
    std::array::from_fn(|k| (1.0 - w) * values[j - 1][k] + w * values[j][k])
}

#[cfg(test)]
mod tests {
    use super::{interpolate, slope_at};

    /// On a quasi-static curve y = sin(phi) the slope is the derivative, also where the
    /// drive stands still (the window widens into the motion).
    #[test]
    fn the_slope_is_the_derivative_of_a_function_of_the_pose() {
        // stand at 0.1 rad for 20 samples, then lean to 0.8 rad
        let mut phi: Vec<f64> = vec![0.1; 20];
        phi.extend((1..=140).map(|i| 0.1 + 0.005 * i as f64));
        let outputs: Vec<[f64; 7]> = phi
            .iter()
            .map(|&p| std::array::from_fn(|j| (j as f64 + 1.0) * p.sin()))
            .collect();
        for k in [0, 19, 60, 159] {
            let s = slope_at(&phi, &outputs, k);
            for (j, v) in s.iter().enumerate() {
                let exact = (j as f64 + 1.0) * phi[k].cos();
                assert!(
                    (v - exact).abs() < 0.01 * exact.abs(),
                    "k {k}, j {j}: {v} vs {exact}"
                );
            }
        }
    }

    #[test]
    fn interpolation_is_linear_and_clamped() {
        let t = [0.0, 1.0, 3.0];
        let v = [[0.0; 7], [1.0; 7], [5.0; 7]];
        assert_eq!(interpolate(&t, &v, -1.0)[3], 0.0);
        assert_eq!(interpolate(&t, &v, 0.5)[3], 0.5);
        assert_eq!(interpolate(&t, &v, 2.0)[6], 3.0);
        assert_eq!(interpolate(&t, &v, 9.0)[0], 5.0);
    }
}
