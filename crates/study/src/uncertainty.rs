//! How well a calibration determines `alpha`: the sensitivity of the fitted curve to alpha,
//! the marker noise estimated from the trace itself, and a confidence interval from a
//! parametric bootstrap.
//!
//! # Method
//!
//! The fixed-step stage has simulated the fitted curves at `alpha_1 < ... < alpha_K`. Between
//! them a curve is interpolated linearly in alpha, so the objective is a function of a
//! continuous alpha on `[alpha_1, alpha_K]`, minimised on a grid of `step / 20`.
//!
//! 1. **Noise** (`sigma`, mm per marker coordinate and frame) from the raw tracks by second
//!    differences: for white noise `e_i`, `E (e_{i+1} - 2 e_i + e_{i-1})^2 = 6 sigma^2`, while
//!    the motion itself contributes `(a dt^2)^2`, negligible at motion-capture rates. Pooled over
//!    the five markers and three coordinates. The spread over the standing frames is reported
//!    beside it (it also contains sway and breathing).
//! 2. **Bootstrap**: each draw adds fresh noise of that `sigma` to every marker coordinate of
//!    the measured tracks, processes the perturbed trial exactly as the experiment was
//!    processed, and takes the change of the fitted curve as one realisation of the noise on
//!    the curve (first order in the noise). Added to the curve of the best fit, it is a
//!    synthetic experiment of known alpha, which is refitted.
//! 3. **Drive noise**: the simulations are driven by the lean angle from the same noisy torso
//!    markers, and the torso's angular acceleration (a second derivative of the angle) is
//!    where that noise hurts. A few extra simulations at the best alpha with re-noised torso
//!    markers give the change `d_j` of the simulated curves; draw `b` also shifts its data by
//!    `-d_(b mod J)`, which to first order is refitting against re-driven simulations. (On the
//!    coarse twin this term moved the 3D-trajectory estimate by about one standard deviation
//!    of the measurement-noise term; leaving it out cost the interval its coverage.)
//! 4. **Interval**: the percentiles `(1 - c)/2` and `(1 + c)/2` of the refitted alphas
//!    (percentile interval; the refits cannot leave the refined range, so an interval that
//!    reaches its ends says the data do not bound alpha inside it).
//! 5. **Identifiable** unless the interval is wider than the refinement step or reaches either
//!    end of the refined range (then the data do not pin alpha down inside it).

use super::twin::Gaussian;
use serde::{Deserialize, Serialize};

/// What the fixed-step stage fits.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum Objective {
    /// The paper's relative RMSE of dL over the angle grid (Eq. 19 as written).
    #[default]
    NippleDistance,
    /// Least squares over all frames of the lean of both nipples' 3D displacement in the body
    /// frame (RMS, mm).
    Trajectories,
}

impl Objective {
    pub const ALL: [Objective; 2] = [Objective::NippleDistance, Objective::Trajectories];

    pub fn name(self) -> &'static str {
        match self {
            Objective::NippleDistance => "nipple_distance",
            Objective::Trajectories => "trajectories",
        }
    }

    /// Unit of the objective's value.
    pub fn unit(self) -> &'static str {
        match self {
            Objective::NippleDistance => "%",
            Objective::Trajectories => "mm",
        }
    }
}

/// The curves an evaluation is compared on: dL on the angle grid (percent) and the body-frame
/// nipple displacements per frame of the lean (mm).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Curves {
    pub dl_grid: Vec<f64>,
    pub body: Vec<[f64; 6]>,
}

impl Curves {
    fn axpy(&self, w: f64, other: &Curves, wo: f64) -> Curves {
        Curves {
            dl_grid: self
                .dl_grid
                .iter()
                .zip(&other.dl_grid)
                .map(|(a, b)| w * a + wo * b)
                .collect(),
            body: self
                .body
                .iter()
                .zip(&other.body)
                .map(|(a, b)| std::array::from_fn(|k| w * a[k] + wo * b[k]))
                .collect(),
        }
    }

    /// `self - other`.
    pub fn minus(&self, other: &Curves) -> Curves {
        self.axpy(1.0, other, -1.0)
    }

    /// `self + other`.
    pub fn plus(&self, other: &Curves) -> Curves {
        self.axpy(1.0, other, 1.0)
    }

    /// RMS over the points the objective compares.
    /// RMS over the points `objective` compares: the dL grid, or every body-frame coordinate.
    pub fn rms(&self, objective: Objective) -> f64 {
        match objective {
            Objective::NippleDistance => rms(&self.dl_grid),
            Objective::Trajectories => {
                let flat: Vec<f64> = self.body.iter().flatten().copied().collect();
                rms(&flat)
            }
        }
    }
}

/// Root mean square of `v` (0 for none).
pub fn rms(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    (v.iter().map(|x| x * x).sum::<f64>() / v.len() as f64).sqrt()
}

/// The objective of `fem` against `exp`: Eq. 19 as written (percent) over the grid points
/// with `|dL_exp| >= exclude_fraction * max |dL_exp|`, or the RMS of the 3D displacement
/// difference (mm).
pub fn objective_value(
    objective: Objective,
    exp: &Curves,
    fem: &Curves,
    exclude_fraction: f64,
) -> f64 {
    match objective {
        Objective::NippleDistance => {
            let max_abs = exp.dl_grid.iter().map(|v| v.abs()).fold(0.0, f64::max);
            let floor = exclude_fraction * max_abs;
            // Eq. 19 as written: (1/n) sqrt(sum ((exp - fem)/exp)^2), in percent.
            let (mut sum, mut n) = (0.0, 0usize);
            for (e, f) in exp.dl_grid.iter().zip(&fem.dl_grid) {
                if e.abs() >= floor && e.abs() > 0.0 {
                    sum += ((e - f) / e).powi(2);
                    n += 1;
                }
            }
            if n == 0 {
                f64::INFINITY
            } else {
                100.0 * sum.sqrt() / n as f64
            }
        }
        Objective::Trajectories => fem.minus(exp).rms(Objective::Trajectories),
    }
}

/// Marker noise estimated from the trace.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct NoiseEstimate {
    /// Per coordinate and frame, mm (second differences, pooled over the markers).
    pub sigma_mm: f64,
    pub method: &'static str,
    /// Per marker (second differences), mm.
    pub per_marker_mm: Vec<(String, f64)>,
    /// Standard deviation over the standing frames about their mean (includes sway), mm.
    pub standing_sigma_mm: Option<f64>,
    pub frames: usize,
}

/// Estimates the marker noise of `tracks` (name, per-frame positions).
pub fn estimate_noise(tracks: &[(&str, &[[f64; 3]])], standing_frames: usize) -> NoiseEstimate {
    let mut per_marker = Vec::new();
    let (mut sum, mut count) = (0.0, 0usize);
    let (mut s_sum, mut s_count) = (0.0, 0usize);
    let mut frames = 0;
    for (name, t) in tracks {
        frames = frames.max(t.len());
        let (mut ms, mut mc) = (0.0, 0usize);
        for i in 1..t.len().saturating_sub(1) {
            for k in 0..3 {
                let d2 = t[i + 1][k] - 2.0 * t[i][k] + t[i - 1][k];
                ms += d2 * d2;
                mc += 1;
            }
        }
        if mc > 0 {
            per_marker.push((name.to_string(), (ms / (6.0 * mc as f64)).sqrt()));
        }
        sum += ms;
        count += mc;
        let st = standing_frames.min(t.len());
        if st >= 3 {
            for k in 0..3 {
                let mean = t[..st].iter().map(|p| p[k]).sum::<f64>() / st as f64;
                s_sum += t[..st].iter().map(|p| (p[k] - mean).powi(2)).sum::<f64>();
                s_count += st - 1;
            }
        }
    }
    NoiseEstimate {
        sigma_mm: if count > 0 {
            (sum / (6.0 * count as f64)).sqrt()
        } else {
            0.0
        },
        method: "second differences of the raw tracks",
        per_marker_mm: per_marker,
        standing_sigma_mm: (s_count > 0).then(|| (s_sum / s_count as f64).sqrt()),
        frames,
    }
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields, default)]
pub struct UncertaintySettings {
    /// Bootstrap draws (0 disables the interval).
    pub draws: usize,
    /// Re-simulations at the best alpha under re-noised drives that check the linearized
    /// drive-noise effect every draw carries (0: unchecked; the effect costs no simulation).
    pub drive_draws: usize,
    /// Confidence level of the interval.
    pub confidence: f64,
    pub seed: u64,
}

impl Default for UncertaintySettings {
    fn default() -> Self {
        Self {
            draws: 200,
            drive_draws: 1,
            confidence: 0.95,
            seed: 1,
        }
    }
}

/// The uncertainty of alpha under one objective.
#[derive(Debug, Clone, Serialize, schemars::JsonSchema)]
pub struct Uncertainty {
    pub objective: Objective,
    pub unit: &'static str,
    /// The estimate: `alpha_fit` less the bootstrap's `bias`.
    pub alpha_hat: f64,
    /// Minimiser of the interpolated objective (continuous alpha).
    pub alpha_fit: f64,
    /// Mean offset of the bootstrap refits from `alpha_fit`: the fit's own bias under this
    /// noise.
    pub bias: f64,
    /// Objective at `alpha_fit`.
    pub objective_at_best: f64,
    /// RMS over the compared points of d(curve)/d(alpha) at `alpha_fit` (unit per unit alpha).
    pub sensitivity_per_alpha: f64,
    /// RMS over the compared points of the noise on the measured curve (bootstrap mean).
    pub curve_noise: f64,
    /// Objective value an exact model would score against noisy data (bootstrap mean): the
    /// noise floor of the objective-vs-alpha table.
    pub objective_noise_floor: f64,
    /// `objective_at_best / objective_noise_floor`, at least 1: how far the best fit misses by
    /// more than noise (model-form error); `interval` and `std` are widened by it.
    pub misfit_ratio: f64,
    pub confidence: f64,
    /// Confidence interval of alpha: symmetric about `alpha_hat`, half as wide as the longer
    /// tail of the refits' central `confidence` range, widened by `misfit_ratio`.
    pub interval: [f64; 2],
    /// Standard deviation of the refitted alphas, widened by `misfit_ratio`.
    pub std: f64,
    pub draws: usize,
    /// Fraction of refits at either end of the refined range.
    pub at_bounds_fraction: f64,
    pub identifiable: bool,
    /// Why not, when not.
    pub reason: Option<String>,
}

/// The curves of the evaluated alphas, interpolated linearly in alpha.
pub struct Forward<'a> {
    pub alphas: &'a [f64],
    pub curves: &'a [Curves],
}

impl Forward<'_> {
    pub fn at(&self, alpha: f64) -> Curves {
        let a = self.alphas;
        let j = a.partition_point(|&x| x <= alpha).clamp(1, a.len() - 1);
        let w = ((alpha - a[j - 1]) / (a[j] - a[j - 1])).clamp(0.0, 1.0);
        self.curves[j - 1].axpy(1.0 - w, &self.curves[j], w)
    }

    fn fine_grid(&self, step: f64) -> Vec<f64> {
        let (lo, hi) = (self.alphas[0], self.alphas[self.alphas.len() - 1]);
        let h = step / 20.0;
        let n = ((hi - lo) / h).round().max(1.0) as usize;
        (0..=n)
            .map(|i| lo + (hi - lo) * i as f64 / n as f64)
            .collect()
    }
}

fn argmin(values: &[f64]) -> usize {
    values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .map_or(0, |(i, _)| i)
}

fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let pos = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let i = pos.floor() as usize;
    let f = pos - i as f64;
    if i + 1 < sorted.len() {
        sorted[i] * (1.0 - f) + sorted[i + 1] * f
    } else {
        sorted[i]
    }
}

/// Assesses alpha under `objective`. `noise_draw` returns one realisation of the noise on the
/// measured curves (perturbed minus measured). Needs at least three evaluated alphas.
pub fn assess(
    objective: Objective,
    forward: &Forward,
    measured: &Curves,
    exclude_fraction: f64,
    step: f64,
    settings: &UncertaintySettings,
    noise_draw: &mut dyn FnMut(&mut Gaussian) -> Option<Curves>,
) -> Option<Uncertainty> {
    let k = forward.alphas.len();
    if k < 3 {
        return None;
    }
    let fine = forward.fine_grid(step);
    let curves: Vec<Curves> = fine.iter().map(|&a| forward.at(a)).collect();
    let fit = |data: &Curves| -> usize {
        let v: Vec<f64> = curves
            .iter()
            .map(|c| objective_value(objective, data, c, exclude_fraction))
            .collect();
        argmin(&v)
    };
    let best = fit(measured);
    let alpha_fit = fine[best];
    let objective_at_best = objective_value(objective, measured, &curves[best], exclude_fraction);
    let (lo_a, hi_a) = (forward.alphas[0], forward.alphas[k - 1]);
    let da = step.min(0.5 * (hi_a - lo_a));
    let (a1, a2) = ((alpha_fit - da).max(lo_a), (alpha_fit + da).min(hi_a));
    let slope = forward.at(a2).minus(&forward.at(a1)).rms(objective) / (a2 - a1);
    let mut rng = Gaussian::new(settings.seed);
    let truth = &curves[best];
    let mut refits = Vec::with_capacity(settings.draws);
    let (mut noise_sum, mut floor_sum) = (0.0, 0.0);
    for _ in 0..settings.draws {
        let Some(noise) = noise_draw(&mut rng) else {
            continue;
        };
        noise_sum += noise.rms(objective);
        let data = truth.plus(&noise);
        floor_sum += objective_value(objective, &data, truth, exclude_fraction);
        refits.push(fine[fit(&data)]);
    }
    let n = refits.len();
    let tol = 1e-9 * (hi_a - lo_a);
    let at_bounds = refits
        .iter()
        .filter(|&&a| a <= lo_a + tol || a >= hi_a - tol)
        .count();
    let mut sorted = refits.clone();
    sorted.sort_by(f64::total_cmp);
    let c = settings.confidence;
    let floor = floor_sum / n.max(1) as f64;
    // Model-form error: a best fit worse than an exact model would score against this noise
    // means the curves differ by more than noise; the refits' spread, which knows only the
    // noise, is widened by the ratio (the Birge ratio, sqrt of the reduced chi-square).
    let misfit_ratio = if floor > 0.0 {
        (objective_at_best / floor).max(1.0)
    } else {
        1.0
    };
    let mean = refits.iter().sum::<f64>() / n.max(1) as f64;
    // The refits scatter about alpha_fit as the fit scatters about the truth: a fit biased by
    // the noise (Eq. 19 divides by the noisy measured dL) has refits offset the same way, so
    // the estimate is alpha_fit less that offset.
    let bias = if n == 0 { 0.0 } else { mean - alpha_fit };
    let alpha_hat = (alpha_fit - bias).clamp(lo_a, hi_a);
    let widen = |a: f64| (alpha_hat + misfit_ratio * (a - alpha_hat)).clamp(lo_a, hi_a);
    // Symmetric about alpha_hat with the longer of the refits' two tails: a skewed bootstrap
    // (Eq. 19's, near the end of the range) is not trusted on its short side.
    let half = (mean - percentile(&sorted, 0.5 * (1.0 - c)))
        .max(percentile(&sorted, 0.5 * (1.0 + c)) - mean);
    let interval = if n == 0 {
        [lo_a, hi_a]
    } else {
        [widen(alpha_hat - half), widen(alpha_hat + half)]
    };
    let std = misfit_ratio
        * (refits.iter().map(|a| (a - mean).powi(2)).sum::<f64>()
            / n.max(2).saturating_sub(1) as f64)
            .sqrt();
    let at_bounds_fraction = at_bounds as f64 / n.max(1) as f64;
    let width = interval[1] - interval[0];
    let reaches = interval[0] <= lo_a + tol
        || interval[1] >= hi_a - tol
        || at_bounds_fraction > 0.5 * (1.0 - c);
    let reason = if n == 0 {
        Some("no bootstrap draws".to_string())
    } else if reaches {
        Some(format!(
            "the {:.0}% interval [{:.2}, {:.2}] reaches the end of the refined range [{lo_a}, {hi_a}] ({:.0}% of refits at an end): the data do not determine alpha there",
            100.0 * c,
            interval[0],
            interval[1],
            100.0 * at_bounds_fraction
        ))
    } else if width > step + tol {
        Some(format!(
            "the {:.0}% interval [{:.2}, {:.2}] is wider ({width:.2}) than the refinement step {step}",
            100.0 * c,
            interval[0],
            interval[1]
        ))
    } else {
        None
    };
    Some(Uncertainty {
        objective,
        unit: objective.unit(),
        alpha_hat,
        alpha_fit,
        bias,
        objective_at_best,
        sensitivity_per_alpha: slope,
        curve_noise: noise_sum / n.max(1) as f64,
        objective_noise_floor: floor,
        misfit_ratio,
        confidence: c,
        interval,
        std,
        draws: n,
        at_bounds_fraction,
        identifiable: reason.is_none(),
        reason,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// White noise of known sigma on a smooth motion: the second-difference estimate is within
    /// a few percent of it, and the motion does not bias it.
    #[test]
    fn second_differences_recover_white_noise() {
        let mut g = Gaussian::new(3);
        let n = 2000;
        let track: Vec<[f64; 3]> = (0..n)
            .map(|i| {
                let t = i as f64 * 0.01;
                [
                    300.0 * (0.5 * t).sin() + 0.5 * g.sample(),
                    100.0 * t + 0.5 * g.sample(),
                    0.5 * g.sample(),
                ]
            })
            .collect();
        let e = estimate_noise(&[("m", &track)], 100);
        assert!((e.sigma_mm - 0.5).abs() < 0.02, "{}", e.sigma_mm);
    }

    fn line(alpha: f64) -> Curves {
        // dL on 100 grid points, linear in alpha: slope 0.1 %/alpha at the end of the lean
        Curves {
            dl_grid: (1..=100)
                .map(|i| -(i as f64) * 0.01 * (1.0 + 0.1 * alpha))
                .collect(),
            body: (0..50)
                .map(|i| {
                    let s = i as f64 * 0.1 * (1.0 + 0.05 * alpha);
                    [s, 0.0, s, -s, 0.0, s]
                })
                .collect(),
        }
    }

    /// The evaluated alphas 6..=8 (step 0.25) and their [`line`]s.
    fn lines() -> (Vec<f64>, Vec<Curves>) {
        let alphas: Vec<f64> = (0..=8).map(|i| 6.0 + 0.25 * i as f64).collect();
        let curves = alphas.iter().map(|&a| line(a)).collect();
        (alphas, curves)
    }

    /// Noise of the trajectories' [`SIGMA`] (mm) and 0.02 points on dL.
    const SIGMA: f64 = 0.3;
    fn noise(g: &mut Gaussian) -> Option<Curves> {
        let mut c = line(0.0);
        c.dl_grid.iter_mut().for_each(|v| *v = 0.02 * g.sample());
        c.body
            .iter_mut()
            .for_each(|r| r.iter_mut().for_each(|v| *v = SIGMA * g.sample()));
        Some(c)
    }

    /// A model linear in alpha with Gaussian noise of known size: the 95% interval of the
    /// trajectory objective covers the truth in about 95% of experiments, its width follows
    /// the noise, and a curve that does not depend on alpha is not identifiable.
    #[test]
    fn bootstrap_interval_covers_and_flags_flat_curves() {
        let (alphas, curves) = lines();
        let fwd = Forward {
            alphas: &alphas,
            curves: &curves,
        };
        let settings = UncertaintySettings {
            draws: 100,
            ..Default::default()
        };
        let mut g = Gaussian::new(11);
        let mut covered = 0;
        let trials = 40;
        for _ in 0..trials {
            let exp = line(7.1).plus(&noise(&mut g).unwrap());
            let mut ng = noise;
            let u = assess(
                Objective::Trajectories,
                &fwd,
                &exp,
                0.1,
                0.25,
                &settings,
                &mut ng,
            )
            .unwrap();
            if u.interval[0] <= 7.1 && 7.1 <= u.interval[1] {
                covered += 1;
            }
        }
        assert!(covered >= 34, "coverage {covered}/{trials}");

        // flat: the curves do not change with alpha
        let flat: Vec<Curves> = alphas.iter().map(|_| line(7.0)).collect();
        let fwd = Forward {
            alphas: &alphas,
            curves: &flat,
        };
        let exp = line(7.0).plus(&noise(&mut g).unwrap());
        let mut ng = noise;
        let u = assess(
            Objective::NippleDistance,
            &fwd,
            &exp,
            0.1,
            0.25,
            &settings,
            &mut ng,
        )
        .unwrap();
        assert!(!u.identifiable, "{u:?}");
    }

    /// Data with a shape error the model cannot make (the same in every experiment, twice the
    /// noise): the fit misses by more than the noise, `misfit_ratio` says by how much, and the
    /// interval widened by it covers the truth the noise-only spread misses.
    #[test]
    fn a_model_form_error_widens_the_interval() {
        let (alphas, curves) = lines();
        let fwd = Forward {
            alphas: &alphas,
            curves: &curves,
        };
        // the shape error: one frozen draw of twice the noise, the same in every experiment
        let mut frozen = Gaussian::new(99);
        let mut wave = line(0.0);
        wave.dl_grid.iter_mut().for_each(|v| *v = 0.0);
        for r in wave.body.iter_mut() {
            r.iter_mut()
                .for_each(|v| *v = 2.0 * SIGMA * frozen.sample());
        }
        let settings = UncertaintySettings {
            draws: 100,
            ..Default::default()
        };
        let mut g = Gaussian::new(5);
        let (mut covered, mut covered_unwidened) = (0, 0);
        let trials = 40;
        for _ in 0..trials {
            let exp = line(7.1).plus(&wave).plus(&noise(&mut g).unwrap());
            let mut ng = noise;
            let u = assess(
                Objective::Trajectories,
                &fwd,
                &exp,
                0.1,
                0.25,
                &settings,
                &mut ng,
            )
            .unwrap();
            assert!(u.misfit_ratio > 1.3, "{u:?}");
            if u.interval[0] <= 7.1 && 7.1 <= u.interval[1] {
                covered += 1;
            }
            let half = 0.5 * (u.interval[1] - u.interval[0]) / u.misfit_ratio;
            if (u.alpha_hat - 7.1).abs() <= half {
                covered_unwidened += 1;
            }
        }
        assert!(covered >= 36, "coverage {covered}/{trials}");
        assert!(
            covered_unwidened < 30,
            "without the misfit ratio {covered_unwidened}/{trials}: the test shows nothing"
        );
    }
}
