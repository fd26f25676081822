//! Motion-capture trace processing for the forward-lean calibration of seed 000
//! (§2.4, §3.2.2 and §3.3 of the paper; numbers in `papers.json`, key `calibration_000`).
//!
//! Axes as in the paper (text after Eq. 4): x medial–lateral (+left), y superior–inferior
//! (+up), z anterior–posterior (+front). Positions are in mm, times in s; the public API
//! takes and returns angles in degrees.
//!
//! The pipeline is [`process_lean`]: marker gaps are filled, the lean angle (Eqs. 3–4) is
//! computed per frame and smoothed with the moving average of Eq. 18 (centred variant,
//! see [`moving_average_centred`]), differentiated twice for the angular velocity and
//! acceleration, and the nipple distance is turned into the incremental change of Eq. 5.
//! [`resample_on_angle`] puts a per-frame series on the angle grid of §3.3
//! ([`AngleGrid`]) and [`relative_rmse`] compares experiment and simulation (Eq. 19).

use serde::{Deserialize, Serialize};

/// Longest run of consecutive missing frames of one marker that [`process_lean`] fills by
/// linear interpolation; longer gaps are an error.
pub const MAX_GAP_FRAMES: usize = 10;

/// Tolerance (degrees) on the filtered lean angle that delimits the initial standing phase
/// used for L0 (see [`process_lean`]).
pub const STANDING_TOLERANCE_DEG: f64 = 0.5;

/// Largest number of points an [`AngleGrid`] may produce.
pub const MAX_GRID_POINTS: usize = 10_000_000;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TraceProcessingError {
    #[error("{what} is empty")]
    Empty { what: &'static str },
    #[error("{what} has {found} entries, expected {expected} (one per frame)")]
    LengthMismatch {
        what: &'static str,
        expected: usize,
        found: usize,
    },
    #[error("{what}: non-finite value at index {index}")]
    NonFinite { what: &'static str, index: usize },
    #[error("times must increase strictly: frame {frame} is at {t} s, frame {} at {prev} s", frame.saturating_sub(1))]
    NonIncreasingTime { frame: usize, t: f64, prev: f64 },
    #[error("marker {marker}: gap at frame {frame} touches the first or last frame and cannot be interpolated")]
    GapAtEnd { marker: &'static str, frame: usize },
    #[error("marker {marker}: gap of {len} frames starting at frame {first_frame} is longer than {max} frames")]
    GapTooLong {
        marker: &'static str,
        first_frame: usize,
        len: usize,
        max: usize,
    },
    #[error("angle {angle} deg is outside the lean range covered by the trace, [{lo}, {hi}] deg")]
    AngleOutOfRange { angle: f64, lo: f64, hi: f64 },
    #[error("invalid angle grid: {reason}")]
    InvalidGrid { reason: String },
    #[error("exclusion threshold must be finite and >= 0, got {value}")]
    InvalidThreshold { value: f64 },
    #[error("no point has |exp| >= {exclude_below} (all {excluded} excluded)")]
    NoPointsUsed { exclude_below: f64, excluded: usize },
    #[error("initial nipple distance L0 = {l0_mm} mm must be finite and > 0")]
    InvalidL0 { l0_mm: f64 },
}

type Result<T> = std::result::Result<T, TraceProcessingError>;

/// Lean angle θ in degrees, Eqs. 3–4: L1 is the midpoint of LPSIS and RPSIS (only its y and
/// z enter), θ = atan((z_T7 − z_L1)/(y_T7 − y_L1)), the angle between the y axis and the back
/// centre line L1→T7 in the sagittal (yz) plane; forward lean (T7 in front of L1) is
/// positive. Computed as `atan2(dz, dy)`, which equals Eq. 4 for dy > 0 and stays defined
/// (and continuous up to ±180°) when the back line is horizontal or beyond. x is ignored,
/// as in the paper ("the relatively small motion in the x-direction was neglected").
pub fn lean_angle_deg(lpsis: [f64; 3], rpsis: [f64; 3], t7: [f64; 3]) -> f64 {
    let y_l1 = 0.5 * (lpsis[1] + rpsis[1]);
    let z_l1 = 0.5 * (lpsis[2] + rpsis[2]);
    (t7[2] - z_l1).atan2(t7[1] - y_l1).to_degrees()
}

/// The moving average of Eq. 18 exactly as written: y[i] = (1/M) Σ_{j=0}^{M−1} x[i+j] for
/// i = 0..=n−M, i.e. a forward window returning n − M + 1 points (empty when M > n). Output
/// sample i describes input samples i..i+M−1, so against the input time axis it lags by
/// (M − 1)/2 samples; [`moving_average_centred`] is the variant the pipeline uses.
/// `m = 0` is treated as `m = 1` (identity).
pub fn moving_average(x: &[f64], m: usize) -> Vec<f64> {
    let m = m.max(1);
    if m > x.len() {
        return Vec::new();
    }
    x.windows(m)
        .map(|w| w.iter().sum::<f64>() / m as f64)
        .collect()
}

/// Centred moving average (the filter the pipeline applies; Eq. 18 with the window moved
/// to be centred on the output sample so that the filtered angle is not shifted in time
/// relative to the nipple positions — Eq. 18's forward form is [`moving_average`]).
///
/// Returns n points. For odd M the window at i is i−h..=i+h with h = (M−1)/2; for even M
/// it is rounded forward, i−(M/2−1)..=i+M/2. Near the ends, where that window does not fit,
/// the window shrinks symmetrically to half-width min(h, i, n−1−i) (h = M/2 − 1 for even M),
/// so the first and last samples are kept as they are and a linear signal passes unchanged
/// (for odd M everywhere). `m = 0` is treated as `m = 1`; `m = 1` is the identity.
pub fn moving_average_centred(x: &[f64], m: usize) -> Vec<f64> {
    let m = m.max(1);
    let n = x.len();
    let (hl, hr) = if m % 2 == 1 {
        ((m - 1) / 2, (m - 1) / 2)
    } else {
        (m / 2 - 1, m / 2)
    };
    (0..n)
        .map(|i| {
            let (lo, hi) = if i >= hl && i + hr < n {
                (i - hl, i + hr)
            } else {
                let k = hl.min(i).min(n - 1 - i);
                (i - k, i + k)
            };
            x[lo..=hi].iter().sum::<f64>() / (hi - lo + 1) as f64
        })
        .collect()
}

/// Time derivative of `x(t)` on a possibly non-uniform grid: the three-point second-order
/// formula for unequal spacing h1 = t_i − t_{i−1}, h2 = t_{i+1} − t_i in the interior,
///   x'_i = −h2/(h1(h1+h2)) x_{i−1} + (h2−h1)/(h1 h2) x_i + h1/(h2(h1+h2)) x_{i+1},
/// and the one-sided second-order three-point formulas at the two ends (exact for
/// quadratics). Two samples give the first-order difference, one sample gives 0.
/// Used twice on the filtered lean angle for ω and α (§3.2.2).
///
/// Preconditions (checked by [`process_lean`]): `t` strictly increasing and finite. If the
/// lengths differ only the common prefix is differentiated (output length = min of both).
pub fn derivative(t: &[f64], x: &[f64]) -> Vec<f64> {
    let n = t.len().min(x.len());
    match n {
        0 => return Vec::new(),
        1 => return vec![0.0],
        2 => {
            let d = (x[1] - x[0]) / (t[1] - t[0]);
            return vec![d, d];
        }
        _ => {}
    }
    let mut d = vec![0.0; n];
    {
        let h1 = t[1] - t[0];
        let h2 = t[2] - t[1];
        d[0] = -(2.0 * h1 + h2) / (h1 * (h1 + h2)) * x[0] + (h1 + h2) / (h1 * h2) * x[1]
            - h1 / (h2 * (h1 + h2)) * x[2];
    }
    for i in 1..n - 1 {
        let h1 = t[i] - t[i - 1];
        let h2 = t[i + 1] - t[i];
        d[i] = -h2 / (h1 * (h1 + h2)) * x[i - 1]
            + (h2 - h1) / (h1 * h2) * x[i]
            + h1 / (h2 * (h1 + h2)) * x[i + 1];
    }
    {
        let h1 = t[n - 2] - t[n - 3];
        let h2 = t[n - 1] - t[n - 2];
        d[n - 1] = h2 / (h1 * (h1 + h2)) * x[n - 3] - (h1 + h2) / (h1 * h2) * x[n - 2]
            + (2.0 * h2 + h1) / (h2 * (h1 + h2)) * x[n - 1];
    }
    d
}

/// Nipple distance L (mm): the straight distance between the two nipple points (§3.1.2).
pub fn nipple_distance(left: [f64; 3], right: [f64; 3]) -> f64 {
    let d = [left[0] - right[0], left[1] - right[1], left[2] - right[2]];
    (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt()
}

/// Incremental change in nipple distance, Eq. 5: ΔL = (L − L0)/L0 × 100 (percent).
pub fn nipple_distance_change_pct(l: f64, l0: f64) -> f64 {
    (l - l0) / l0 * 100.0
}

/// The lean-angle sample grid of §3.3: from the initial upright angle (1.87°) to the end
/// position (45°) in steps of 0.1°, 432 points (the last is 44.97°, since 45 − 1.87 is not
/// a multiple of 0.1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct AngleGrid {
    pub from_deg: f64,
    pub to_deg: f64,
    pub step_deg: f64,
}

impl Default for AngleGrid {
    fn default() -> Self {
        AngleGrid {
            from_deg: 1.87,
            to_deg: 45.0,
            step_deg: 0.1,
        }
    }
}

impl AngleGrid {
    /// Errors for non-finite values, `step_deg <= 0`, `to_deg <= from_deg`, or a grid of
    /// more than [`MAX_GRID_POINTS`] points.
    pub fn validate(&self) -> Result<()> {
        let invalid = |reason: String| Err(TraceProcessingError::InvalidGrid { reason });
        if !(self.from_deg.is_finite() && self.to_deg.is_finite() && self.step_deg.is_finite()) {
            return invalid(format!("non-finite value in {self:?}"));
        }
        if self.step_deg <= 0.0 {
            return invalid(format!("step_deg = {} must be > 0", self.step_deg));
        }
        if self.to_deg <= self.from_deg {
            return invalid(format!(
                "to_deg = {} must exceed from_deg = {}",
                self.to_deg, self.from_deg
            ));
        }
        let count = (self.to_deg - self.from_deg) / self.step_deg;
        if count >= MAX_GRID_POINTS as f64 {
            return invalid(format!("more than {MAX_GRID_POINTS} points"));
        }
        Ok(())
    }

    /// from + i·step for i = 0, 1, … while the value is <= to + 1e-9·step (the tolerance
    /// keeps `to` when it is a multiple of the step despite rounding). Each point is computed
    /// as from + i·step, not by accumulation. Empty if [`validate`](Self::validate) fails.
    pub fn points(&self) -> Vec<f64> {
        if self.validate().is_err() {
            return Vec::new();
        }
        let limit = self.to_deg + 1e-9 * self.step_deg;
        (0..)
            .map(|i: usize| self.from_deg + i as f64 * self.step_deg)
            .take_while(|&p| p <= limit)
            .collect()
    }
}

/// Resamples a per-frame series `values` onto lean angles `grid` (degrees).
///
/// `theta_deg` is the (filtered) lean angle per frame of a lean trial. Only the
/// forward-leaning phase is used: from the first sample up to the first sample at which
/// θ reaches its maximum. Within it θ is made monotone by a running maximum — a sample is
/// kept only if its θ exceeds every earlier kept θ (samples where the trunk pauses or sways
/// back are skipped) — and `values` is interpolated linearly in θ at each grid angle. Grid
/// angles between the lowest θ of the phase and the first sample's (a standing trace's noise)
/// take the first sample's value.
///
/// Errors: length mismatch, empty input, non-finite θ or values in the used phase, or a
/// grid angle outside the covered range [θ_min, θ_max] (naming the angle and the range).
pub fn resample_on_angle(theta_deg: &[f64], values: &[f64], grid: &[f64]) -> Result<Vec<f64>> {
    resample_on_angle_within(theta_deg, values, grid, 0.0)
}

/// How far a repeated trial's curve may be placed outside the angles it covers, degrees (its
/// filtered angle's noise is a few hundredths; see [`resample_on_angle_within`]).
pub const ANGLE_TOLERANCE_DEG: f64 = 0.1;

/// [`resample_on_angle`], a grid angle up to `tolerance_deg` outside the covered range taking
/// the value at its end: a repeated trial's first angle differs by its noise, so a grid that
/// starts at one trial's first frame may start a hundredth of a degree before another's.
pub fn resample_on_angle_within(
    theta_deg: &[f64],
    values: &[f64],
    grid: &[f64],
    tolerance_deg: f64,
) -> Result<Vec<f64>> {
    if theta_deg.is_empty() {
        return Err(TraceProcessingError::Empty { what: "theta_deg" });
    }
    if values.len() != theta_deg.len() {
        return Err(TraceProcessingError::LengthMismatch {
            what: "values",
            expected: theta_deg.len(),
            found: values.len(),
        });
    }
    if let Some(i) = theta_deg.iter().position(|v| !v.is_finite()) {
        return Err(TraceProcessingError::NonFinite {
            what: "theta_deg",
            index: i,
        });
    }
    let mut i_max = 0;
    for (i, &th) in theta_deg.iter().enumerate() {
        if th > theta_deg[i_max] {
            i_max = i;
        }
    }
    let mut th_kept = Vec::new();
    let mut v_kept = Vec::new();
    for i in 0..=i_max {
        if th_kept.last().is_none_or(|&last| theta_deg[i] > last) {
            if !values[i].is_finite() {
                return Err(TraceProcessingError::NonFinite {
                    what: "values",
                    index: i,
                });
            }
            th_kept.push(theta_deg[i]);
            v_kept.push(values[i]);
        }
    }
    // The trace covers its angles from the lowest before the peak: below the first kept
    // sample (a first frame raised by noise) the curve keeps its first value, the posture the
    // trace stands in.
    let lo = theta_deg[..=i_max]
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    let hi = theta_deg[i_max];
    let tol = tolerance_deg.max(0.0);
    grid.iter()
        .map(|&g| {
            if !(g >= lo - tol && g <= hi + tol) {
                return Err(TraceProcessingError::AngleOutOfRange { angle: g, lo, hi });
            }
            let g = g.clamp(th_kept[0], hi);
            // First kept index with θ >= g; θ_kept is strictly increasing.
            let j = th_kept.partition_point(|&th| th < g);
            if j == 0 || th_kept[j] == g {
                return Ok(v_kept[j]);
            }
            let (t0, t1) = (th_kept[j - 1], th_kept[j]);
            let w = (g - t0) / (t1 - t0);
            Ok(v_kept[j - 1] + w * (v_kept[j] - v_kept[j - 1]))
        })
        .collect()
}

/// The marker trajectories of a lean trial, one entry per frame; `None` is a frame in which
/// the marker was not seen.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct LeanMarkers {
    pub lpsis: Vec<Option<[f64; 3]>>,
    pub rpsis: Vec<Option<[f64; 3]>>,
    pub t7: Vec<Option<[f64; 3]>>,
    pub nipple_left: Vec<Option<[f64; 3]>>,
    pub nipple_right: Vec<Option<[f64; 3]>>,
}

/// The five marker trajectories of a lean trial after gap filling (laboratory frame, mm).
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct LeanTracks {
    pub lpsis: Vec<[f64; 3]>,
    pub rpsis: Vec<[f64; 3]>,
    pub t7: Vec<[f64; 3]>,
    pub nipple_left: Vec<[f64; 3]>,
    pub nipple_right: Vec<[f64; 3]>,
}

impl LeanTracks {
    /// The tracks as complete marker lists (every frame present), for re-processing.
    pub fn to_markers(&self) -> LeanMarkers {
        let some = |v: &[[f64; 3]]| v.iter().map(|p| Some(*p)).collect();
        LeanMarkers {
            lpsis: some(&self.lpsis),
            rpsis: some(&self.rpsis),
            t7: some(&self.t7),
            nipple_left: some(&self.nipple_left),
            nipple_right: some(&self.nipple_right),
        }
    }

    /// The five tracks, named.
    pub fn named(&self) -> [(&'static str, &[[f64; 3]]); 5] {
        [
            ("LPSIS", &self.lpsis),
            ("RPSIS", &self.rpsis),
            ("T7", &self.t7),
            ("nipple_left", &self.nipple_left),
            ("nipple_right", &self.nipple_right),
        ]
    }
}

/// The processed lean trial (output of [`process_lean`]); all vectors have one entry per
/// frame.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct ProcessedLean {
    pub times: Vec<f64>,
    /// Lean angle of Eqs. 3–4 from the (gap-filled) markers.
    pub theta_raw_deg: Vec<f64>,
    /// `theta_raw_deg` smoothed by the centred moving average (Eq. 18, window M).
    pub theta_deg: Vec<f64>,
    /// dθ/dt of the filtered angle.
    pub omega_deg_s: Vec<f64>,
    /// d²θ/dt² of the filtered angle (derivative of `omega_deg_s`).
    pub alpha_deg_s2: Vec<f64>,
    /// Nipple distance before filtering.
    pub nipple_distance_raw_mm: Vec<f64>,
    /// Nipple distance smoothed by the same moving average as the angle.
    pub nipple_distance_mm: Vec<f64>,
    /// L0 of Eq. 5: mean filtered nipple distance over the initial standing phase.
    pub l0_mm: f64,
    /// Number of leading frames averaged for L0.
    pub standing_frames: usize,
    /// ΔL of Eq. 5 per frame against `l0_mm`, percent.
    pub dl_pct: Vec<f64>,
    /// Number of marker-frames filled by interpolation (summed over the five markers).
    pub gaps_filled: usize,
    /// Moving-average window used (M of Eq. 18).
    pub filter_window: usize,
    /// The gap-filled, unfiltered marker tracks.
    #[serde(skip)]
    pub tracks: LeanTracks,
}

/// Fills interior gaps of at most [`MAX_GAP_FRAMES`] frames by linear interpolation in time
/// and returns the filled trajectory and the number of frames filled.
fn fill_gaps(
    marker: &'static str,
    times: &[f64],
    track: &[Option<[f64; 3]>],
) -> Result<(Vec<[f64; 3]>, usize)> {
    let n = times.len();
    if track.len() != n {
        return Err(TraceProcessingError::LengthMismatch {
            what: marker,
            expected: n,
            found: track.len(),
        });
    }
    let mut out = vec![[0.0; 3]; n];
    let mut filled = 0;
    let mut i = 0;
    while i < n {
        match track[i] {
            Some(p) => {
                if p.iter().any(|c| !c.is_finite()) {
                    return Err(TraceProcessingError::NonFinite {
                        what: marker,
                        index: i,
                    });
                }
                out[i] = p;
                i += 1;
            }
            None => {
                let start = i;
                let mut end = i;
                while end < n && track[end].is_none() {
                    end += 1;
                }
                // Gap is start..end (exclusive).
                if start == 0 {
                    return Err(TraceProcessingError::GapAtEnd { marker, frame: 0 });
                }
                if end == n {
                    return Err(TraceProcessingError::GapAtEnd {
                        marker,
                        frame: n - 1,
                    });
                }
                let len = end - start;
                if len > MAX_GAP_FRAMES {
                    return Err(TraceProcessingError::GapTooLong {
                        marker,
                        first_frame: start,
                        len,
                        max: MAX_GAP_FRAMES,
                    });
                }
                let p0 = out[start - 1];
                let (t0, t1) = (times[start - 1], times[end]);
                // `end` is Some; its finiteness is checked on the next iteration, but the
                // interpolation needs it now.
                let p1 = match track[end] {
                    Some(p) if p.iter().all(|c| c.is_finite()) => p,
                    _ => {
                        return Err(TraceProcessingError::NonFinite {
                            what: marker,
                            index: end,
                        })
                    }
                };
                for k in start..end {
                    let w = (times[k] - t0) / (t1 - t0);
                    out[k] = [
                        p0[0] + w * (p1[0] - p0[0]),
                        p0[1] + w * (p1[1] - p0[1]),
                        p0[2] + w * (p1[2] - p0[2]),
                    ];
                }
                filled += len;
                i = end;
            }
        }
    }
    Ok((out, filled))
}

/// Processes a forward-lean marker trace (§2.4, §3.2.2, Eq. 5).
///
/// 1. Checks `times` (finite, strictly increasing) and that every marker has one entry per
///    frame; fills interior marker gaps of up to [`MAX_GAP_FRAMES`] frames by linear
///    interpolation in time. Gaps at the first or last frame, longer gaps and non-finite
///    coordinates are errors naming the marker and the frame.
/// 2. θ per frame by Eqs. 3–4 ([`lean_angle_deg`]), filtered by the centred moving average
///    with window `m` (Eq. 18, M = 5 in the paper; `m = 0` is treated as 1), then ω and α by
///    differentiating the filtered angle once and twice ([`derivative`]).
/// 3. Nipple distance per frame, filtered with the same moving average; L0 is its mean over
///    the initial standing phase, taken as the leading frames whose filtered angle is
///    within [`STANDING_TOLERANCE_DEG`] of the first filtered angle (at least one frame);
///    ΔL per frame by Eq. 5 against L0.
pub fn process_lean(times: &[f64], markers: &LeanMarkers, m: usize) -> Result<ProcessedLean> {
    let n = times.len();
    if n == 0 {
        return Err(TraceProcessingError::Empty { what: "times" });
    }
    for (i, &t) in times.iter().enumerate() {
        if !t.is_finite() {
            return Err(TraceProcessingError::NonFinite {
                what: "times",
                index: i,
            });
        }
        if i > 0 && t <= times[i - 1] {
            return Err(TraceProcessingError::NonIncreasingTime {
                frame: i,
                t,
                prev: times[i - 1],
            });
        }
    }
    let (lpsis, g1) = fill_gaps("LPSIS", times, &markers.lpsis)?;
    let (rpsis, g2) = fill_gaps("RPSIS", times, &markers.rpsis)?;
    let (t7, g3) = fill_gaps("T7", times, &markers.t7)?;
    let (nl, g4) = fill_gaps("nipple_left", times, &markers.nipple_left)?;
    let (nr, g5) = fill_gaps("nipple_right", times, &markers.nipple_right)?;

    let theta_raw_deg: Vec<f64> = (0..n)
        .map(|i| lean_angle_deg(lpsis[i], rpsis[i], t7[i]))
        .collect();
    let theta_deg = moving_average_centred(&theta_raw_deg, m);
    let omega_deg_s = derivative(times, &theta_deg);
    let alpha_deg_s2 = derivative(times, &omega_deg_s);

    let nipple_distance_raw_mm: Vec<f64> = (0..n).map(|i| nipple_distance(nl[i], nr[i])).collect();
    let nipple_distance_mm = moving_average_centred(&nipple_distance_raw_mm, m);

    let standing_frames = theta_deg
        .iter()
        .take_while(|&&th| (th - theta_deg[0]).abs() <= STANDING_TOLERANCE_DEG)
        .count()
        .max(1);
    let l0_mm = nipple_distance_mm[..standing_frames].iter().sum::<f64>() / standing_frames as f64;
    if !(l0_mm.is_finite() && l0_mm > 0.0) {
        return Err(TraceProcessingError::InvalidL0 { l0_mm });
    }
    let dl_pct = nipple_distance_mm
        .iter()
        .map(|&l| nipple_distance_change_pct(l, l0_mm))
        .collect();

    Ok(ProcessedLean {
        times: times.to_vec(),
        theta_raw_deg,
        theta_deg,
        omega_deg_s,
        alpha_deg_s2,
        nipple_distance_raw_mm,
        nipple_distance_mm,
        l0_mm,
        standing_frames,
        dl_pct,
        gaps_filled: g1 + g2 + g3 + g4 + g5,
        filter_window: m,
        tracks: LeanTracks {
            lpsis,
            rpsis,
            t7,
            nipple_left: nl,
            nipple_right: nr,
        },
    })
}

/// Relative RMSE between experiment and simulation (§3.3, Eq. 19), in percent.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct RelativeRmse {
    /// Eq. 19 as written: (1/n) √(Σ e_i²) × 100 — the 1/n is outside the root, so this is
    /// `root_mean_square_pct / √n` (≈ 1/20.8 of it for the paper's n = 432).
    pub eq19_pct: f64,
    /// The usual root mean square, √(Σ e_i² / n) × 100.
    pub root_mean_square_pct: f64,
    /// n: points entering the sums.
    pub points_used: usize,
    /// Points left out because |exp_i| < `exclude_below` (or exp_i = 0).
    pub points_excluded: usize,
}

/// Relative errors e_i = (exp_i − fem_i)/exp_i of Eq. 19 (and Eq. 6 per point), reduced
/// both as Eq. 19 is written and as the usual RMS (see [`RelativeRmse`]).
///
/// Points with |exp_i| < `exclude_below` are excluded: at the start of the lean ΔL_exp is
/// close to zero (it is zero at L0 by definition) and the relative error is undefined or
/// dominated by noise there. The threshold is absolute, in the units of `exp` (percent
/// points of ΔL). Points with exp_i = 0 are always excluded, even for a threshold of 0.
///
/// Errors: lengths differ, non-finite input, invalid threshold, or no point used.
pub fn relative_rmse(exp: &[f64], fem: &[f64], exclude_below: f64) -> Result<RelativeRmse> {
    if fem.len() != exp.len() {
        return Err(TraceProcessingError::LengthMismatch {
            what: "fem",
            expected: exp.len(),
            found: fem.len(),
        });
    }
    if !(exclude_below.is_finite() && exclude_below >= 0.0) {
        return Err(TraceProcessingError::InvalidThreshold {
            value: exclude_below,
        });
    }
    let mut sum_sq = 0.0;
    let mut used = 0usize;
    for (i, (&e, &f)) in exp.iter().zip(fem).enumerate() {
        if !e.is_finite() {
            return Err(TraceProcessingError::NonFinite {
                what: "exp",
                index: i,
            });
        }
        if !f.is_finite() {
            return Err(TraceProcessingError::NonFinite {
                what: "fem",
                index: i,
            });
        }
        if e == 0.0 || e.abs() < exclude_below {
            continue;
        }
        let r = (e - f) / e;
        sum_sq += r * r;
        used += 1;
    }
    let excluded = exp.len() - used;
    if used == 0 {
        return Err(TraceProcessingError::NoPointsUsed {
            exclude_below,
            excluded,
        });
    }
    let n = used as f64;
    Ok(RelativeRmse {
        eq19_pct: sum_sq.sqrt() / n * 100.0,
        root_mean_square_pct: (sum_sq / n).sqrt() * 100.0,
        points_used: used,
        points_excluded: excluded,
    })
}

/// RMS of (exp − fem) divided by the peak-to-peak range max(exp) − min(exp), × 100: the
/// walking comparison per displacement direction. Table 4 of the paper reports RMSE
/// percentages without defining them; this normalisation by the experiment's range is ours.
/// Returns NaN when the inputs are empty, differ in length, or the range is zero or not
/// finite.
pub fn rmse_pct_of_range(exp: &[f64], fem: &[f64]) -> f64 {
    if exp.is_empty() || exp.len() != fem.len() {
        return f64::NAN;
    }
    let max = exp.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = exp.iter().copied().fold(f64::INFINITY, f64::min);
    let range = max - min;
    if !(range.is_finite() && range > 0.0) {
        return f64::NAN;
    }
    let ms = exp
        .iter()
        .zip(fem)
        .map(|(e, f)| (e - f) * (e - f))
        .sum::<f64>()
        / exp.len() as f64;
    ms.sqrt() / range * 100.0
}

/// Seed 001's Eq. 1 for one direction (`N_d = 1`):
/// `RMS = 100 / N_t · sqrt(Σ_j ((D^E_j − D^F_j) / D^E_j)²)`, a relative error per sample.
/// Samples whose measured displacement is under [`RELATIVE_RMS_FLOOR`] of the measured
/// peak-to-peak range are left out (the ratio is undefined where the marker passes its
/// starting point); `N_t` counts the samples kept. NaN when nothing is kept or the inputs
/// differ in length.
pub fn relative_rms_pct(exp: &[f64], fem: &[f64]) -> f64 {
    if exp.is_empty() || exp.len() != fem.len() {
        return f64::NAN;
    }
    let max = exp.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let min = exp.iter().copied().fold(f64::INFINITY, f64::min);
    let floor = RELATIVE_RMS_FLOOR * (max - min);
    let (mut sum, mut kept) = (0.0, 0usize);
    for (e, f) in exp.iter().zip(fem) {
        if e.abs() > floor && e.abs() > 0.0 {
            sum += ((e - f) / e).powi(2);
            kept += 1;
        }
    }
    if kept == 0 {
        return f64::NAN;
    }
    100.0 / kept as f64 * sum.sqrt()
}

/// Measured displacements below this fraction of their peak-to-peak range are left out of
/// [`relative_rms_pct`].
pub const RELATIVE_RMS_FLOOR: f64 = 0.1;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seed_001_rms_is_the_relative_error_over_the_samples_kept() {
        // every kept sample off by 2 %: 100 / N sqrt(N 0.02^2) = 2 / sqrt(N)
        let exp = [0.0, 5.0, 10.0, -10.0, -5.0];
        let fem: Vec<f64> = exp.iter().map(|e| e * 0.98).collect();
        let rms = relative_rms_pct(&exp, &fem);
        assert!(close(rms, 2.0 / 2.0, 1e-12), "{rms}");
        // the sample at 0 is left out, not divided by
        assert!(relative_rms_pct(&exp, &exp) == 0.0);
        assert!(relative_rms_pct(&[0.0, 0.0], &[1.0, 1.0]).is_nan());
        assert!(relative_rms_pct(&exp, &fem[..3]).is_nan());
    }

    fn close(a: f64, b: f64, tol: f64) -> bool {
        (a - b).abs() <= tol
    }

    /// T7 = L1 + R_x(θ)·(vx, len, 0): the back line rotated forward (towards +z) by θ.
    fn t7_for(l1: [f64; 3], theta_deg: f64, len: f64, vx: f64) -> [f64; 3] {
        let (s, c) = theta_deg.to_radians().sin_cos();
        [l1[0] + vx, l1[1] + len * c, l1[2] + len * s]
    }

    #[test]
    fn lean_angle_known_rotations() {
        for &theta in &[0.0, 10.0, 45.0, 80.0] {
            // L1 at the origin, symmetric PSIS.
            let t7 = t7_for([0.0; 3], theta, 350.0, 0.0);
            let got = lean_angle_deg([60.0, 0.0, 0.0], [-60.0, 0.0, 0.0], t7);
            assert!(close(got, theta, 1e-12), "theta {theta}: got {got}");

            // L1 away from the origin, PSIS asymmetric in x (and in y, z around L1).
            let lpsis = [85.0, 1012.0, -47.0];
            let rpsis = [-31.0, 1008.0, -53.0];
            let l1 = [27.0, 1010.0, -50.0];
            let t7 = t7_for(l1, theta, 412.5, 13.0);
            let got = lean_angle_deg(lpsis, rpsis, t7);
            assert!(close(got, theta, 1e-12), "theta {theta}: got {got}");
        }
        // Backward lean is negative; atan2 equals Eq. 4's atan for dy > 0.
        let t7 = t7_for([0.0; 3], -12.0, 300.0, 0.0);
        assert!(close(lean_angle_deg([0.0; 3], [0.0; 3], t7), -12.0, 1e-12));
        let (dy, dz) = (300.0_f64, 123.0_f64);
        let eq4 = (dz / dy).atan().to_degrees();
        assert!(close(
            lean_angle_deg([0.0; 3], [0.0; 3], [0.0, dy, dz]),
            eq4,
            1e-12
        ));
    }

    #[test]
    fn moving_average_forward_shape_and_values() {
        let x = [1.0, 2.0, 4.0, 8.0, 16.0, 32.0];
        let y = moving_average(&x, 3);
        assert_eq!(y.len(), x.len() - 3 + 1);
        assert!(close(y[0], 7.0 / 3.0, 1e-15));
        assert!(close(y[3], 56.0 / 3.0, 1e-13));
        assert_eq!(moving_average(&x, 1), x.to_vec());
        assert_eq!(moving_average(&x, 0), x.to_vec());
        assert!(moving_average(&x, 7).is_empty());
        assert_eq!(moving_average(&x, 6).len(), 1);
        // On a linear signal the forward window lags by (M - 1)/2 samples.
        let lin: Vec<f64> = (0..20).map(|i| 2.0 * i as f64 + 1.0).collect();
        let y = moving_average(&lin, 5);
        for (i, v) in y.iter().enumerate() {
            assert!(close(*v, 2.0 * (i as f64 + 2.0) + 1.0, 1e-12));
        }
    }

    #[test]
    fn moving_average_centred_linear_exact_and_ends() {
        let lin: Vec<f64> = (0..30).map(|i| 0.7 * i as f64 - 3.0).collect();
        for m in [1, 3, 5, 7] {
            let y = moving_average_centred(&lin, m);
            assert_eq!(y.len(), lin.len());
            for (a, b) in y.iter().zip(&lin) {
                assert!(close(*a, *b, 1e-12), "m {m}");
            }
        }
        // Ends kept, symmetric shrinking near them.
        let x = [5.0, 1.0, 9.0, 3.0, 7.0, 2.0, 8.0];
        let y = moving_average_centred(&x, 5);
        assert_eq!(y[0], 5.0);
        assert!(close(y[1], (5.0 + 1.0 + 9.0) / 3.0, 1e-15));
        assert!(close(y[2], (5.0 + 1.0 + 9.0 + 3.0 + 7.0) / 5.0, 1e-15));
        assert!(close(y[5], (7.0 + 2.0 + 8.0) / 3.0, 1e-15));
        assert_eq!(y[6], 8.0);
        assert_eq!(moving_average_centred(&x, 1), x.to_vec());
        assert_eq!(moving_average_centred(&x, 0), x.to_vec());
        // Even M rounds the window forward: i-1..=i+2 for M = 4.
        let y = moving_average_centred(&x, 4);
        assert!(close(y[1], (5.0 + 1.0 + 9.0 + 3.0) / 4.0, 1e-15));
        assert!(close(y[4], (3.0 + 7.0 + 2.0 + 8.0) / 4.0, 1e-15));
        assert!(close(y[5], (7.0 + 2.0 + 8.0) / 3.0, 1e-15));
        assert!(moving_average_centred(&[], 5).is_empty());
        // Window longer than the signal.
        let y = moving_average_centred(&[1.0, 2.0, 6.0], 9);
        assert_eq!(y, vec![1.0, 3.0, 6.0]);
    }

    /// splitmix64 + Box–Muller: a small deterministic Gaussian generator for tests.
    struct Gauss(u64);
    impl Gauss {
        fn uniform(&mut self) -> f64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^= z >> 31;
            ((z >> 11) as f64 + 0.5) / (1u64 << 53) as f64 // in (0, 1)
        }
        fn normal(&mut self) -> f64 {
            let (u1, u2) = (self.uniform(), self.uniform());
            (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
        }
    }

    fn std_dev(x: &[f64]) -> f64 {
        let n = x.len() as f64;
        let mean = x.iter().sum::<f64>() / n;
        (x.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0)).sqrt()
    }

    #[test]
    fn moving_average_centred_reduces_white_noise_by_sqrt_m() {
        let mut g = Gauss(0x5EED_0000);
        let x: Vec<f64> = (0..20_000).map(|_| 10.0 + g.normal()).collect();
        let s_in = std_dev(&x);
        assert!(close(s_in, 1.0, 0.03), "input std {s_in}");
        let y = moving_average_centred(&x, 5);
        let ratio = s_in / std_dev(&y[2..y.len() - 2]);
        assert!(
            (ratio / 5f64.sqrt() - 1.0).abs() < 0.15,
            "reduction {ratio}, expected about {}",
            5f64.sqrt()
        );
    }

    #[test]
    fn derivative_exact_for_quadratic_on_non_uniform_grid() {
        let mut t = vec![0.3];
        for k in 0..40 {
            let h = 0.01 + 0.007 * ((k * 7) % 5) as f64;
            t.push(t[t.len() - 1] + h);
        }
        let x: Vec<f64> = t.iter().map(|&t| 3.0 * t * t - 2.0 * t + 1.0).collect();
        let d = derivative(&t, &x);
        assert_eq!(d.len(), t.len());
        for (i, (&ti, &di)) in t.iter().zip(&d).enumerate() {
            assert!(close(di, 6.0 * ti - 2.0, 1e-9), "i {i}: {di}");
        }
        let dd = derivative(&t, &d);
        for &v in &dd {
            assert!(close(v, 6.0, 1e-9), "{v}");
        }
        assert!(derivative(&[], &[]).is_empty());
        assert_eq!(derivative(&[1.0], &[4.0]), vec![0.0]);
        assert_eq!(derivative(&[1.0, 3.0], &[4.0, 8.0]), vec![2.0, 2.0]);
        assert_eq!(derivative(&[0.0, 1.0, 2.0], &[0.0, 1.0]).len(), 2);
    }

    #[test]
    fn nipple_distance_and_change() {
        assert!(close(
            nipple_distance([100.0, 0.0, 3.0], [-100.0, 0.0, 3.0]),
            200.0,
            1e-12
        ));
        assert!(close(
            nipple_distance([3.0, 4.0, 12.0], [0.0, 0.0, 0.0]),
            13.0,
            1e-12
        ));
        assert!(close(nipple_distance_change_pct(210.0, 200.0), 5.0, 1e-12));
        assert!(close(nipple_distance_change_pct(190.0, 200.0), -5.0, 1e-12));
    }

    #[test]
    fn angle_grid_paper_has_432_points() {
        let g = AngleGrid::default();
        assert_eq!(
            g,
            AngleGrid {
                from_deg: 1.87,
                to_deg: 45.0,
                step_deg: 0.1
            }
        );
        g.validate().expect("default grid is valid");
        let p = g.points();
        assert_eq!(p.len(), 432);
        assert_eq!(p[0], 1.87);
        assert!(close(p[431], 44.97, 1e-12));
        // `to` on the grid is kept despite rounding.
        let p = AngleGrid {
            from_deg: 0.0,
            to_deg: 0.3,
            step_deg: 0.1,
        }
        .points();
        assert_eq!(p.len(), 4);
        for bad in [
            AngleGrid { step_deg: 0.0, ..g },
            AngleGrid {
                step_deg: -0.1,
                ..g
            },
            AngleGrid { to_deg: 1.0, ..g },
            AngleGrid {
                from_deg: f64::NAN,
                ..g
            },
            AngleGrid {
                to_deg: f64::INFINITY,
                ..g
            },
            AngleGrid {
                step_deg: 1e-300,
                ..g
            },
        ] {
            assert!(
                matches!(
                    bad.validate(),
                    Err(TraceProcessingError::InvalidGrid { .. })
                ),
                "{bad:?}"
            );
            assert!(bad.points().is_empty());
        }
        let json = serde_json::to_string(&g).expect("serialise");
        let back: AngleGrid = serde_json::from_str(&json).expect("deserialise");
        assert_eq!(back, g);
    }

    #[test]
    fn resample_monotone_series() {
        let theta: Vec<f64> = (0..=100).map(|i| 0.5 * i as f64).collect(); // 0..50
        let values: Vec<f64> = theta.iter().map(|t| 2.0 * t + 1.0).collect();
        let grid = AngleGrid::default().points();
        let r = resample_on_angle(&theta, &values, &grid).expect("covered");
        assert_eq!(r.len(), 432);
        for (g, v) in grid.iter().zip(&r) {
            assert!(close(*v, 2.0 * g + 1.0, 1e-12));
        }
        // Ends of the covered range are inclusive.
        let r = resample_on_angle(&theta, &values, &[0.0, 50.0]).expect("ends");
        assert_eq!(r, vec![1.0, 101.0]);
    }

    /// A standing start whose first frame noise put above the others: the angles it stood at
    /// are covered, with the standing value, and the lean is placed as before.
    #[test]
    fn resample_covers_a_standing_start_below_its_first_frame() {
        let theta = [2.3, 1.9, 1.85, 1.88, 2.5, 3.0, 4.0];
        let values = [0.0, 0.01, -0.01, 0.0, 0.1, 0.2, 0.4];
        let r = resample_on_angle(&theta, &values, &[1.85, 2.0, 2.75, 4.0]).expect("covered");
        let expect = [0.0, 0.0, 0.15, 0.4];
        for (a, b) in r.iter().zip(&expect) {
            assert!(close(*a, *b, 1e-12), "{a} vs {b}");
        }
        let err = resample_on_angle(&theta, &values, &[1.8]).unwrap_err();
        assert!(matches!(err, TraceProcessingError::AngleOutOfRange { lo, .. } if lo == 1.85));
        // within a tolerance the end value is taken
        let r = resample_on_angle_within(&theta, &values, &[1.8, 4.05], 0.1).expect("within");
        assert_eq!(r, vec![0.0, 0.4]);
    }

    #[test]
    fn resample_non_monotone_series_uses_running_max_up_to_first_peak() {
        // Rises to 20, sways back to 15/18, rises to the peak 30, then comes back to 28.
        let theta = [0.0, 10.0, 20.0, 15.0, 18.0, 25.0, 30.0, 28.0, 30.0];
        // Skipped samples carry garbage to prove they are not used.
        let values = [0.0, 30.0, 60.0, 1e3, -1e3, 75.0, 90.0, 5e3, 7e3];
        let r = resample_on_angle(&theta, &values, &[5.0, 19.0, 22.0, 30.0]).expect("ok");
        let expect = [15.0, 57.0, 66.0, 90.0];
        for (a, b) in r.iter().zip(&expect) {
            assert!(close(*a, *b, 1e-12), "{a} vs {b}");
        }
        let err = resample_on_angle(&theta, &values, &[10.0, 30.5]).unwrap_err();
        assert_eq!(
            err,
            TraceProcessingError::AngleOutOfRange {
                angle: 30.5,
                lo: 0.0,
                hi: 30.0
            }
        );
        assert!(err.to_string().contains("30.5"));
        let err = resample_on_angle(&theta[1..], &values[1..], &[5.0]).unwrap_err();
        assert!(matches!(err, TraceProcessingError::AngleOutOfRange { lo, .. } if lo == 10.0));
        assert!(matches!(
            resample_on_angle(&theta, &values[1..], &[5.0]),
            Err(TraceProcessingError::LengthMismatch { .. })
        ));
        assert!(matches!(
            resample_on_angle(&[], &[], &[5.0]),
            Err(TraceProcessingError::Empty { .. })
        ));
        assert!(matches!(
            resample_on_angle(&[0.0, f64::NAN], &[0.0, 1.0], &[0.0]),
            Err(TraceProcessingError::NonFinite { index: 1, .. })
        ));
    }

    /// A synthetic lean: standing at 1.87° for 50 frames, a cosine ramp to 45° over 2 s,
    /// then holding; 100 Hz. Nipples at ±L/2 in x with L = 200 + 0.5·θ mm, so ΔL is known.
    fn synthetic_lean() -> (Vec<f64>, LeanMarkers, Vec<f64>) {
        let n = 400;
        let times: Vec<f64> = (0..n).map(|i| 0.01 * i as f64).collect();
        let (t0, dur, th0, th1) = (0.5, 2.0, 1.87, 45.0);
        let theta: Vec<f64> = times
            .iter()
            .map(|&t| {
                let s = ((t - t0) / dur).clamp(0.0, 1.0);
                th0 + (th1 - th0) * 0.5 * (1.0 - (std::f64::consts::PI * s).cos())
            })
            .collect();
        let lpsis = [70.0, 1000.0, -40.0];
        let rpsis = [-70.0, 1004.0, -44.0];
        let l1 = [0.0, 1002.0, -42.0];
        let mut m = LeanMarkers::default();
        for &th in &theta {
            m.lpsis.push(Some(lpsis));
            m.rpsis.push(Some(rpsis));
            m.t7.push(Some(t7_for(l1, th, 380.0, 0.0)));
            let half = 0.5 * (200.0 + 0.5 * th);
            m.nipple_left.push(Some([half, 1250.0, 80.0]));
            m.nipple_right.push(Some([-half, 1250.0, 80.0]));
        }
        (times, m, theta)
    }

    #[test]
    fn process_lean_synthetic_trial() {
        let (times, markers, theta) = synthetic_lean();
        let p = process_lean(&times, &markers, 5).expect("processed");
        assert_eq!(p.gaps_filled, 0);
        assert_eq!(p.theta_deg.len(), times.len());
        for (a, b) in p.theta_raw_deg.iter().zip(&theta) {
            assert!(close(*a, *b, 1e-10));
        }
        // Standing and hold phases are constant: the filter leaves them unchanged.
        assert!(close(p.theta_deg[10], 1.87, 1e-10));
        assert!(close(p.theta_deg[390], 45.0, 1e-10));
        assert!(p.omega_deg_s[10].abs() < 1e-8);
        // Mid-ramp angular velocity: (Δθ/2)(π/T) at s = 1/2, filtered (small bias).
        let w_peak = (45.0 - 1.87) * 0.5 * std::f64::consts::PI / 2.0;
        assert!(
            (p.omega_deg_s[150] / w_peak - 1.0).abs() < 0.01,
            "{}",
            p.omega_deg_s[150]
        );
        // α is zero at mid-ramp and positive early in the ramp.
        assert!(p.alpha_deg_s2[150].abs() < 0.02 * w_peak);
        assert!(p.alpha_deg_s2[80] > 0.0);
        // L0 from the standing phase; ΔL at the end of the lean by Eq. 5.
        let l0 = 200.0 + 0.5 * 1.87;
        // The 0.5° band takes in the first frames of the ramp (ramp starts at frame 50; the
        // filtered angle leaves the band near frame 63), so L0 is slightly above l0.
        assert!(
            (55..75).contains(&p.standing_frames),
            "{}",
            p.standing_frames
        );
        let k = p.standing_frames;
        let mean = p.nipple_distance_mm[..k].iter().sum::<f64>() / k as f64;
        assert!(close(p.l0_mm, mean, 1e-12));
        assert!(p.l0_mm >= l0 && p.l0_mm - l0 < 0.05, "{}", p.l0_mm);
        assert!((p.theta_deg[k] - 1.87).abs() > STANDING_TOLERANCE_DEG);
        assert!((p.theta_deg[k - 1] - 1.87).abs() <= STANDING_TOLERANCE_DEG);
        let dl_end = (200.0 + 0.5 * 45.0 - p.l0_mm) / p.l0_mm * 100.0;
        assert!(close(p.dl_pct[399], dl_end, 1e-9));
        assert!(close(p.dl_pct[0], (l0 - p.l0_mm) / p.l0_mm * 100.0, 1e-9));
        // And on the paper's angle grid.
        let grid = AngleGrid::default().points();
        let dl = resample_on_angle(&p.theta_deg, &p.dl_pct, &grid).expect("covered");
        assert_eq!(dl.len(), 432);
        assert!(dl.windows(2).all(|w| w[1] >= w[0]));
        serde_json::to_string(&p).expect("serialisable");
    }

    #[test]
    fn process_lean_fills_short_gaps() {
        let (times, mut markers, _) = synthetic_lean();
        let full = process_lean(&times, &markers, 5).expect("full");
        // Nipples move linearly in x with θ, which is not linear in time: use the raw
        // distance at frames where the trajectory is constant (standing, frames 5..15) and a
        // linear-in-time marker (PSIS constant) elsewhere.
        for k in 5..15 {
            markers.nipple_left[k] = None; // 10 frames: the maximum
        }
        for k in 200..203 {
            markers.lpsis[k] = None;
        }
        markers.rpsis[300] = None;
        let p = process_lean(&times, &markers, 5).expect("filled");
        assert_eq!(p.gaps_filled, 10 + 3 + 1);
        for k in 0..times.len() {
            assert!(close(
                p.nipple_distance_raw_mm[k],
                full.nipple_distance_raw_mm[k],
                1e-9
            ));
            assert!(close(p.theta_raw_deg[k], full.theta_raw_deg[k], 1e-9));
        }
        // A gap in the moving part: filled by linear interpolation in time.
        let mut m2 = markers.clone();
        m2.t7[150] = None;
        let p2 = process_lean(&times, &m2, 5).expect("filled");
        let mid = |a: Option<[f64; 3]>, b: Option<[f64; 3]>| -> [f64; 3] {
            let (a, b) = (a.expect("present"), b.expect("present"));
            [
                0.5 * (a[0] + b[0]),
                0.5 * (a[1] + b[1]),
                0.5 * (a[2] + b[2]),
            ]
        };
        let t7 = mid(m2.t7[149], m2.t7[151]);
        let expect = lean_angle_deg([70.0, 1000.0, -40.0], [-70.0, 1004.0, -44.0], t7);
        assert!(close(p2.theta_raw_deg[150], expect, 1e-12));
        assert_eq!(p2.gaps_filled, 15);
    }

    #[test]
    fn process_lean_errors_name_marker_and_frame() {
        let (times, markers, _) = synthetic_lean();
        let mut m = markers.clone();
        for k in 100..111 {
            m.nipple_left[k] = None; // 11 frames
        }
        assert_eq!(
            process_lean(&times, &m, 5).unwrap_err(),
            TraceProcessingError::GapTooLong {
                marker: "nipple_left",
                first_frame: 100,
                len: 11,
                max: MAX_GAP_FRAMES
            }
        );
        let mut m = markers.clone();
        m.t7[0] = None;
        assert_eq!(
            process_lean(&times, &m, 5).unwrap_err(),
            TraceProcessingError::GapAtEnd {
                marker: "T7",
                frame: 0
            }
        );
        let mut m = markers.clone();
        let last = times.len() - 1;
        m.rpsis[last - 1] = None;
        m.rpsis[last] = None;
        assert_eq!(
            process_lean(&times, &m, 5).unwrap_err(),
            TraceProcessingError::GapAtEnd {
                marker: "RPSIS",
                frame: last
            }
        );
        let mut m = markers.clone();
        m.nipple_right[37] = Some([f64::NAN, 0.0, 0.0]);
        assert_eq!(
            process_lean(&times, &m, 5).unwrap_err(),
            TraceProcessingError::NonFinite {
                what: "nipple_right",
                index: 37
            }
        );
        let mut m = markers.clone();
        m.lpsis[20] = None;
        m.lpsis[21] = Some([f64::INFINITY, 0.0, 0.0]);
        assert_eq!(
            process_lean(&times, &m, 5).unwrap_err(),
            TraceProcessingError::NonFinite {
                what: "LPSIS",
                index: 21
            }
        );
        let mut m = markers.clone();
        m.lpsis.pop();
        assert!(matches!(
            process_lean(&times, &m, 5).unwrap_err(),
            TraceProcessingError::LengthMismatch { what: "LPSIS", .. }
        ));
        let mut t = times.clone();
        t[42] = t[41];
        assert!(matches!(
            process_lean(&t, &markers, 5).unwrap_err(),
            TraceProcessingError::NonIncreasingTime { frame: 42, .. }
        ));
        assert!(matches!(
            process_lean(&[], &LeanMarkers::default(), 5).unwrap_err(),
            TraceProcessingError::Empty { .. }
        ));
        let mut m = markers.clone();
        for k in 0..times.len() {
            m.nipple_right[k] = m.nipple_left[k];
        }
        assert!(matches!(
            process_lean(&times, &m, 5).unwrap_err(),
            TraceProcessingError::InvalidL0 { .. }
        ));
    }

    #[test]
    fn relative_rmse_both_forms_by_hand() {
        let exp = [0.05, 2.0, 4.0, -5.0, 10.0];
        let fem = [1.0, 1.8, 4.4, -4.0, 10.0];
        let r = relative_rmse(&exp, &fem, 0.1).expect("ok");
        // e = 0.1, -0.1, 0.2, 0: Σe² = 0.06, n = 4.
        assert_eq!(r.points_used, 4);
        assert_eq!(r.points_excluded, 1);
        assert!(close(r.eq19_pct, 0.06f64.sqrt() / 4.0 * 100.0, 1e-12));
        assert!(close(
            r.root_mean_square_pct,
            0.015f64.sqrt() * 100.0,
            1e-12
        ));
        assert!(close(r.eq19_pct * 2.0, r.root_mean_square_pct, 1e-12));
        // Threshold 0: only exact zeros are excluded.
        let r = relative_rmse(&[0.0, 2.0], &[1.0, 1.0], 0.0).expect("ok");
        assert_eq!((r.points_used, r.points_excluded), (1, 1));
        assert!(close(r.eq19_pct, 50.0, 1e-12));
        let r = relative_rmse(&exp, &exp, 0.0).expect("ok");
        assert_eq!(r.eq19_pct, 0.0);
        assert!(matches!(
            relative_rmse(&exp, &fem[1..], 0.1),
            Err(TraceProcessingError::LengthMismatch { .. })
        ));
        assert_eq!(
            relative_rmse(&exp, &fem, 100.0).unwrap_err(),
            TraceProcessingError::NoPointsUsed {
                exclude_below: 100.0,
                excluded: 5
            }
        );
        assert!(relative_rmse(&[], &[], 0.1).is_err());
        assert!(matches!(
            relative_rmse(&exp, &fem, -1.0),
            Err(TraceProcessingError::InvalidThreshold { .. })
        ));
        assert!(matches!(
            relative_rmse(&[1.0, f64::NAN], &[1.0, 1.0], 0.1),
            Err(TraceProcessingError::NonFinite {
                what: "exp",
                index: 1
            })
        ));
    }

    #[test]
    fn rmse_pct_of_range_by_hand() {
        let exp = [0.0, 1.0, 2.0, 3.0, 4.0];
        let fem = [0.1, 0.9, 2.1, 2.9, 4.1];
        assert!(close(rmse_pct_of_range(&exp, &fem), 2.5, 1e-12));
        assert!(rmse_pct_of_range(&[], &[]).is_nan());
        assert!(rmse_pct_of_range(&exp, &fem[1..]).is_nan());
        assert!(rmse_pct_of_range(&[1.0, 1.0], &[1.0, 2.0]).is_nan());
    }
}
