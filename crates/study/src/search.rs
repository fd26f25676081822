//! The one-dimensional searches over the compensation factor α of seed 000 (§3.1–3.2):
//! the golden-section search of the static model (§3.1.1, Table 2), Brent's method as a
//! faster alternative, and the fixed-step refinement of the dynamic model (Eq. 7, Table 3).
//!
//! The iterative searches are ask/tell state machines so that a caller can fan one
//! stage's evaluations out in parallel (each evaluation is a finite-element run): ask
//! [`GoldenSection::pending`] for the points that still need a value, evaluate them in any
//! order, and [`GoldenSection::tell`] the values back. When every pending point has a
//! value the search advances by itself and `pending` returns the next stage's points.

use serde::{Deserialize, Serialize};

/// The golden-section ratio as used in the paper (§3.1.1): 0.618, not (√5 − 1)/2.
pub const PAPER_RATIO: f64 = 0.618;

/// Largest number of points [`fixed_step_points`] produces.
pub const MAX_FIXED_STEP_POINTS: usize = 1_000_000;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SearchError {
    #[error("invalid interval [{a}, {b}]: need finite a < b")]
    InvalidInterval { a: f64, b: f64 },
    #[error("invalid tolerance {tol}: need finite tol > 0")]
    InvalidTolerance { tol: f64 },
    #[error("invalid golden-section ratio {ratio}: need 0.5 < ratio < 1")]
    InvalidRatio { ratio: f64 },
    #[error("invalid step {step} for [{a}, {b}]: need finite step > 0 and at most {MAX_FIXED_STEP_POINTS} points")]
    InvalidStep { a: f64, b: f64, step: f64 },
    #[error("alpha = {alpha} is not a pending point of the search")]
    UnexpectedPoint { alpha: f64 },
    #[error("non-finite objective value at alpha = {alpha}")]
    NonFinite { alpha: f64 },
    #[error("the search is done; no more values are expected")]
    Done,
}

/// One objective value told to a search.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Evaluation {
    pub alpha: f64,
    pub value: f64,
}

/// One row of the golden-section table (Table 2 of the paper).
///
/// Rows are numbered from 1. The last row of a finished search is the interval that met
/// the stopping criterion and has no points or values. While a search is running, the last
/// row is the current step, with `f1`/`f2` `None` for the values not yet told.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct GssStep {
    pub step: usize,
    pub a: f64,
    pub b: f64,
    pub alpha1: Option<f64>,
    pub alpha2: Option<f64>,
    pub f1: Option<f64>,
    pub f2: Option<f64>,
    /// b − a.
    pub width: f64,
}

/// Index of the pending point nearest `alpha` among `candidates`, if it is within a
/// relative 1e-12 (values passed through JSON or a database come back bit-identical, but
/// a caller that recomputes the point should not be rejected for the last ulp).
fn match_point(alpha: f64, candidates: &[(usize, f64)]) -> Option<usize> {
    candidates
        .iter()
        .filter(|(_, p)| (alpha - p).abs() <= 1e-12 * p.abs().max(1.0))
        .min_by(|x, y| (alpha - x.1).abs().total_cmp(&(alpha - y.1).abs()))
        .map(|&(k, _)| k)
}

fn check_interval(a: f64, b: f64) -> Result<(), SearchError> {
    if a.is_finite() && b.is_finite() && a < b {
        Ok(())
    } else {
        Err(SearchError::InvalidInterval { a, b })
    }
}

fn check_tolerance(tol: f64) -> Result<(), SearchError> {
    if tol.is_finite() && tol > 0.0 {
        Ok(())
    } else {
        Err(SearchError::InvalidTolerance { tol })
    }
}

/// Golden-section search for a minimum on [a, b] (§3.1.1, Table 2), ask/tell.
///
/// With ratio r the two interior points are α1 = b − r(b − a), α2 = a + r(b − a). When both
/// values are known:
/// - f(α1) < f(α2): the minimum lies in [a, α2]; b ← α2, α2 ← α1 (keeping its value), and
///   the new α1 = b − r(b − a) is the one point to evaluate;
/// - f(α1) ≥ f(α2): the minimum lies in [α1, b]; a ← α1, α1 ← α2 (keeping its value), and
///   the new α2 = a + r(b − a) is evaluated.
///
/// The search stops when |b − a| ≤ eps (Table 2: [1, 30], eps = 2, six evaluated steps).
/// As in the paper's table the reused point keeps its numeric value — it is renamed, not
/// recomputed from the formula — so after the first step exactly one new point is
/// evaluated per step.
///
/// With r = 0.618 (the paper's value, not exactly (√5 − 1)/2) and reuse by renaming, the
/// reused point drifts from its ideal position by a factor of about 2.6 per step. That is
/// invisible in the paper's six steps, but after ~20 steps the reused point can fall on the
/// wrong side of the new one. The search then discards the reused value and places and
/// evaluates both points afresh (counted by [`refreshes`](Self::refreshes)); if even fresh
/// points cannot be ordered a < α1 < α2 < b in floating point, the search ends at that
/// interval.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct GoldenSection {
    ratio: f64,
    eps: f64,
    a: f64,
    b: f64,
    alpha1: f64,
    alpha2: f64,
    f1: Option<f64>,
    f2: Option<f64>,
    done: bool,
    refreshes: usize,
    steps: Vec<GssStep>,
    evaluations: Vec<Evaluation>,
}

impl GoldenSection {
    /// A search on [a, b] with the paper's ratio 0.618, stopping when |b − a| ≤ eps.
    pub fn new(a: f64, b: f64, eps: f64) -> Result<Self, SearchError> {
        Self::with_ratio(a, b, eps, PAPER_RATIO)
    }

    /// As [`new`](Self::new) with a ratio in (0.5, 1), e.g. (√5 − 1)/2.
    pub fn with_ratio(a: f64, b: f64, eps: f64, ratio: f64) -> Result<Self, SearchError> {
        check_interval(a, b)?;
        check_tolerance(eps)?;
        if !(ratio > 0.5 && ratio < 1.0) {
            return Err(SearchError::InvalidRatio { ratio });
        }
        let mut s = GoldenSection {
            ratio,
            eps,
            a,
            b,
            alpha1: b - ratio * (b - a),
            alpha2: a + ratio * (b - a),
            f1: None,
            f2: None,
            done: false,
            refreshes: 0,
            steps: Vec::new(),
            evaluations: Vec::new(),
        };
        if b - a <= eps || !s.ordered() {
            s.finish();
        } else {
            s.push_row();
        }
        Ok(s)
    }

    fn ordered(&self) -> bool {
        self.a < self.alpha1 && self.alpha1 < self.alpha2 && self.alpha2 < self.b
    }

    fn row(&self) -> GssStep {
        GssStep {
            step: self.steps.len() + 1,
            a: self.a,
            b: self.b,
            alpha1: Some(self.alpha1),
            alpha2: Some(self.alpha2),
            f1: self.f1,
            f2: self.f2,
            width: self.b - self.a,
        }
    }

    fn push_row(&mut self) {
        let row = self.row();
        self.steps.push(row);
    }

    fn sync_row(&mut self) {
        let mut row = self.row();
        if let Some(last) = self.steps.last_mut() {
            row.step = last.step;
            *last = row;
        }
    }

    fn finish(&mut self) {
        self.done = true;
        let row = GssStep {
            alpha1: None,
            alpha2: None,
            f1: None,
            f2: None,
            ..self.row()
        };
        self.steps.push(row);
    }

    /// The points that still need a value: both interior points at the start (and after a
    /// refresh), exactly one afterwards, none when done.
    pub fn pending(&self) -> Vec<f64> {
        if self.done {
            return Vec::new();
        }
        let mut p = Vec::with_capacity(2);
        if self.f1.is_none() {
            p.push(self.alpha1);
        }
        if self.f2.is_none() {
            p.push(self.alpha2);
        }
        p
    }

    /// Records f(`alpha`) = `value` for a pending point (in any order); when both points of
    /// the step have values, applies the update rule and moves to the next step.
    pub fn tell(&mut self, alpha: f64, value: f64) -> Result<(), SearchError> {
        if self.done {
            return Err(SearchError::Done);
        }
        let mut candidates = Vec::with_capacity(2);
        if self.f1.is_none() {
            candidates.push((1, self.alpha1));
        }
        if self.f2.is_none() {
            candidates.push((2, self.alpha2));
        }
        let slot = match_point(alpha, &candidates).ok_or(SearchError::UnexpectedPoint { alpha })?;
        if !value.is_finite() {
            return Err(SearchError::NonFinite { alpha });
        }
        let point = if slot == 1 {
            self.f1 = Some(value);
            self.alpha1
        } else {
            self.f2 = Some(value);
            self.alpha2
        };
        self.evaluations.push(Evaluation {
            alpha: point,
            value,
        });
        self.sync_row();
        if let (Some(f1), Some(f2)) = (self.f1, self.f2) {
            self.advance(f1, f2);
        }
        Ok(())
    }

    fn advance(&mut self, f1: f64, f2: f64) {
        let r = self.ratio;
        if f1 < f2 {
            self.b = self.alpha2;
            self.alpha2 = self.alpha1;
            self.f2 = Some(f1);
            self.alpha1 = self.b - r * (self.b - self.a);
            self.f1 = None;
        } else {
            self.a = self.alpha1;
            self.alpha1 = self.alpha2;
            self.f1 = Some(f2);
            self.alpha2 = self.a + r * (self.b - self.a);
            self.f2 = None;
        }
        if (self.b - self.a).abs() <= self.eps {
            self.finish();
            return;
        }
        if !self.ordered() {
            self.alpha1 = self.b - r * (self.b - self.a);
            self.alpha2 = self.a + r * (self.b - self.a);
            self.f1 = None;
            self.f2 = None;
            self.refreshes += 1;
            if !self.ordered() {
                self.finish();
                return;
            }
        }
        self.push_row();
    }

    pub fn is_done(&self) -> bool {
        self.done
    }

    /// The table so far, one row per step (see [`GssStep`]).
    pub fn steps(&self) -> &[GssStep] {
        &self.steps
    }

    /// The current interval [a, b]; the final interval once done.
    pub fn interval(&self) -> (f64, f64) {
        (self.a, self.b)
    }

    /// Every value told, in order.
    pub fn evaluations(&self) -> &[Evaluation] {
        &self.evaluations
    }

    /// The best evaluation so far.
    pub fn best(&self) -> Option<Evaluation> {
        argmin(&self.evaluations)
    }

    pub fn ratio(&self) -> f64 {
        self.ratio
    }

    /// How often a drifted reused point was discarded and both points re-evaluated.
    pub fn refreshes(&self) -> usize {
        self.refreshes
    }
}

/// Replays a golden-section search from comparison outcomes alone: `outcomes[k]` is
/// whether f(α1) < f(α2) at step k + 1. Synthetic values realising each outcome are told
/// (the reused point keeps its value; the new point is given one more or one less). Stops
/// when the search is done or the outcomes run out (then the last row is the step waiting
/// for values). Returns the table of [`GoldenSection::steps`].
pub fn replay(
    a: f64,
    b: f64,
    eps: f64,
    ratio: f64,
    outcomes: &[bool],
) -> Result<Vec<GssStep>, SearchError> {
    let mut s = GoldenSection::with_ratio(a, b, eps, ratio)?;
    for &first_lower in outcomes {
        if s.is_done() {
            break;
        }
        let (alpha1, alpha2) = (s.alpha1, s.alpha2);
        match (s.f1, s.f2) {
            (None, None) => {
                let (v1, v2) = if first_lower { (0.0, 1.0) } else { (1.0, 0.0) };
                s.tell(alpha1, v1)?;
                s.tell(alpha2, v2)?;
            }
            (None, Some(v2)) => s.tell(alpha1, if first_lower { v2 - 1.0 } else { v2 + 1.0 })?,
            (Some(v1), None) => s.tell(alpha2, if first_lower { v1 + 1.0 } else { v1 - 1.0 })?,
            (Some(_), Some(_)) => unreachable!("a step with both values has advanced"),
        }
    }
    Ok(s.steps)
}

/// (3 − √5)/2, the golden-section fraction of Brent's method.
const CGOLD: f64 = 0.381_966_011_250_105_1;

/// Brent's method for minimisation on [a, b] (Brent 1973, `localmin`): parabolic
/// interpolation through the three best points, with a golden-section step whenever the
/// parabola is unacceptable; same ask/tell interface as [`GoldenSection`] but at most one
/// pending point at a time.
///
/// The tolerance at x is tol = √ε_machine·|x| + xtol/3, and the search stops when
/// max(x − a, b − x) ≤ 2·tol, so for a unimodal function the returned x is within
/// 2·tol ≤ xtol (plus a relative 3·10⁻⁸·|x|) of the minimiser.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Brent {
    xtol: f64,
    a: f64,
    b: f64,
    x: f64,
    w: f64,
    v: f64,
    fx: f64,
    fw: f64,
    fv: f64,
    d: f64,
    e: f64,
    started: bool,
    pending: Option<f64>,
    evaluations: Vec<Evaluation>,
}

impl Brent {
    pub fn new(a: f64, b: f64, xtol: f64) -> Result<Self, SearchError> {
        check_interval(a, b)?;
        check_tolerance(xtol)?;
        let x = a + CGOLD * (b - a);
        Ok(Brent {
            xtol,
            a,
            b,
            x,
            w: x,
            v: x,
            // Placeholders until the first value (`started`); finite so the state serialises
            // to JSON and back.
            fx: 0.0,
            fw: 0.0,
            fv: 0.0,
            d: 0.0,
            e: 0.0,
            started: false,
            pending: Some(x),
            evaluations: Vec::new(),
        })
    }

    /// The point that needs a value (at most one); empty when done.
    pub fn pending(&self) -> Vec<f64> {
        self.pending.into_iter().collect()
    }

    pub fn tell(&mut self, alpha: f64, value: f64) -> Result<(), SearchError> {
        let u = self.pending.ok_or(SearchError::Done)?;
        if match_point(alpha, &[(0, u)]).is_none() {
            return Err(SearchError::UnexpectedPoint { alpha });
        }
        if !value.is_finite() {
            return Err(SearchError::NonFinite { alpha });
        }
        self.evaluations.push(Evaluation { alpha: u, value });
        let fu = value;
        if !self.started {
            self.started = true;
            self.fx = fu;
            self.fw = fu;
            self.fv = fu;
        } else if fu <= self.fx {
            if u < self.x {
                self.b = self.x;
            } else {
                self.a = self.x;
            }
            self.v = self.w;
            self.fv = self.fw;
            self.w = self.x;
            self.fw = self.fx;
            self.x = u;
            self.fx = fu;
        } else {
            if u < self.x {
                self.a = u;
            } else {
                self.b = u;
            }
            if fu <= self.fw || self.w == self.x {
                self.v = self.w;
                self.fv = self.fw;
                self.w = u;
                self.fw = fu;
            } else if fu <= self.fv || self.v == self.x || self.v == self.w {
                self.v = u;
                self.fv = fu;
            }
        }
        self.pending = self.next_point();
        Ok(())
    }

    /// The next trial point, or `None` when the bracket meets the tolerance.
    fn next_point(&mut self) -> Option<f64> {
        let (a, b, x) = (self.a, self.b, self.x);
        let m = 0.5 * (a + b);
        let tol = f64::EPSILON.sqrt() * x.abs() + self.xtol / 3.0;
        let t2 = 2.0 * tol;
        if (x - m).abs() <= t2 - 0.5 * (b - a) {
            return None;
        }
        let mut p = 0.0;
        let mut q = 0.0;
        let mut r = 0.0;
        if self.e.abs() > tol {
            r = (x - self.w) * (self.fx - self.fv);
            q = (x - self.v) * (self.fx - self.fw);
            p = (x - self.v) * q - (x - self.w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            } else {
                q = -q;
            }
            r = self.e;
            self.e = self.d;
        }
        if p.abs() < (0.5 * q * r).abs() && p > q * (a - x) && p < q * (b - x) {
            // Parabolic step, kept at least tol away from the bracket ends.
            self.d = p / q;
            let u = x + self.d;
            if u - a < t2 || b - u < t2 {
                self.d = if x < m { tol } else { -tol };
            }
        } else {
            // Golden-section step into the larger part.
            self.e = if x < m { b - x } else { a - x };
            self.d = CGOLD * self.e;
        }
        let step = if self.d.abs() >= tol {
            self.d
        } else if self.d > 0.0 {
            tol
        } else {
            -tol
        };
        Some(x + step)
    }

    pub fn is_done(&self) -> bool {
        self.pending.is_none()
    }

    /// The current bracket [a, b].
    pub fn interval(&self) -> (f64, f64) {
        (self.a, self.b)
    }

    /// The best point and value so far (the minimiser estimate once done).
    pub fn best(&self) -> Option<Evaluation> {
        self.started.then_some(Evaluation {
            alpha: self.x,
            value: self.fx,
        })
    }

    /// Every value told, in order.
    pub fn evaluations(&self) -> &[Evaluation] {
        &self.evaluations
    }
}

/// The fixed-step points of Eq. 7, α_i = a + iΔα. Eq. 7 lists i = 1, …, |b − a|/Δα, but
/// Table 3 evaluates α = a as well (6.00, 6.25, …, 8.00 for [6, 8], Δα = 0.25), so
/// i = 0, …, N with N = ⌊(b − a)/Δα + 10⁻⁹⌋ (the 10⁻⁹ absorbs floating-point drift so that
/// b is included when it lies on the grid; points never go past b by more than that).
/// Each point is computed as a + iΔα, not by accumulation.
pub fn fixed_step_points(a: f64, b: f64, step: f64) -> Result<Vec<f64>, SearchError> {
    check_interval(a, b)?;
    let count = (b - a) / step;
    if !(step.is_finite() && step > 0.0 && count < MAX_FIXED_STEP_POINTS as f64) {
        return Err(SearchError::InvalidStep { a, b, step });
    }
    let n = (count + 1e-9).floor() as usize;
    Ok((0..=n).map(|i| a + i as f64 * step).collect())
}

/// [a, b] widened outwards to multiples of `step`: (⌊a/step⌋·step, ⌈b/step⌉·step), e.g. the
/// static result [6.23, 7.84] becomes the dynamic search range [6, 8] for Δα = 0.25 (§4).
/// Values within 10⁻⁹ steps of a multiple are treated as on it. Returns (a, b) unchanged
/// when `step` is not finite and positive.
pub fn outward_bracket(a: f64, b: f64, step: f64) -> (f64, f64) {
    if !(step.is_finite() && step > 0.0) {
        return (a, b);
    }
    (
        (a / step + 1e-9).floor() * step,
        (b / step - 1e-9).ceil() * step,
    )
}

/// The evaluation with the smallest value (the first one on ties); `None` if empty.
/// NaN values are never chosen unless every value is NaN.
pub fn argmin(evals: &[Evaluation]) -> Option<Evaluation> {
    evals.iter().copied().fold(None, |best, e| match best {
        None => Some(e),
        Some(b) if e.value < b.value || (b.value.is_nan() && !e.value.is_nan()) => Some(e),
        keep => keep,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Table 2 of the paper (papers.json, calibration_000.gssm.table2):
    /// (step, a, b, alpha1, alpha2, width).
    type Table2Row = (usize, f64, f64, Option<f64>, Option<f64>, f64);

    const TABLE2: [Table2Row; 7] = [
        (1, 1.0, 30.0, Some(12.08), Some(18.92), 29.0),
        (2, 1.0, 18.92, Some(7.85), Some(12.08), 17.9),
        (3, 1.0, 12.08, Some(5.23), Some(7.85), 11.1),
        (4, 1.0, 7.85, Some(3.62), Some(5.23), 6.8),
        (5, 3.62, 7.85, Some(5.23), Some(6.23), 4.2),
        (6, 5.23, 7.84, Some(6.23), Some(6.85), 2.6),
        (7, 6.23, 7.84, None, None, 1.6),
    ];

    /// Outcome f(α1) < f(α2) at each step, read off the table: if the next b is this α2
    /// the interval became [a, α2] (f1 < f2); if the next a is this α1 it became [α1, b].
    fn table2_outcomes() -> Vec<bool> {
        TABLE2
            .windows(2)
            .map(|w| {
                let (cur, next) = (w[0], w[1]);
                let (a1, a2) = (cur.3.unwrap_or(f64::NAN), cur.4.unwrap_or(f64::NAN));
                let b_moved = (next.2 - a2).abs() < 0.011 && next.1 == cur.1;
                let a_moved = (next.1 - a1).abs() < 0.011 && (next.2 - cur.2).abs() < 0.011;
                assert!(b_moved != a_moved, "step {}: ambiguous", cur.0);
                b_moved
            })
            .collect()
    }

    #[test]
    fn golden_section_reproduces_table2() {
        let outcomes = table2_outcomes();
        assert_eq!(outcomes, vec![true, true, true, false, false, false]);
        let rows = replay(1.0, 30.0, 2.0, PAPER_RATIO, &outcomes).expect("replay");
        assert_eq!(rows.len(), TABLE2.len());
        // Two decimals: |Δ| <= 0.005; b at steps 6–7 is 7.8462 (the paper prints 7.84, its
        // text says 7.844; papers.json `_note`: paper rounding), so 0.011 there. Widths are
        // printed with one decimal: |Δ| <= 0.05.
        for (row, &(step, a, b, alpha1, alpha2, width)) in rows.iter().zip(&TABLE2) {
            assert_eq!(row.step, step);
            let tol_b = if step >= 6 { 0.011 } else { 0.005 };
            assert!((row.a - a).abs() <= 0.005, "step {step}: a {}", row.a);
            assert!((row.b - b).abs() <= tol_b, "step {step}: b {}", row.b);
            assert!(
                (row.width - width).abs() <= 0.05,
                "step {step}: width {}",
                row.width
            );
            match (row.alpha1, row.alpha2, alpha1, alpha2) {
                (Some(x1), Some(x2), Some(e1), Some(e2)) => {
                    assert!((x1 - e1).abs() <= 0.005, "step {step}: alpha1 {x1}");
                    assert!((x2 - e2).abs() <= 0.005, "step {step}: alpha2 {x2}");
                    assert!(row.f1.is_some() && row.f2.is_some());
                }
                (None, None, None, None) => assert!(row.f1.is_none() && row.f2.is_none()),
                other => panic!("step {step}: {other:?}"),
            }
        }
        // The final interval of the text, [6.229, 7.844] with width 1.615 (to the paper's
        // rounding of b).
        let last = rows[rows.len() - 1];
        assert!((last.a - 6.2298).abs() < 1e-3);
        assert!((last.b - 7.8462).abs() < 1e-3);
        assert!(last.width <= 2.0);
        // Reuse by renaming: step 2's alpha2 is step 1's alpha1 to the bit, not
        // a + 0.618(b − a) = 12.0758.
        assert_eq!(rows[1].alpha2, rows[0].alpha1);
        assert_eq!(rows[4].alpha1, rows[3].alpha2);
    }

    #[test]
    fn table2_matches_papers_json_when_present() {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../../shared/reference/papers.json"
        );
        let Ok(text) = std::fs::read_to_string(path) else {
            eprintln!("{path} not found; skipping");
            return;
        };
        let doc: serde_json::Value = serde_json::from_str(&text).expect("papers.json parses");
        let gssm = &doc["calibration_000"]["gssm"];
        assert_eq!(gssm["ratio"].as_f64(), Some(PAPER_RATIO));
        assert_eq!(gssm["interval"][0].as_f64(), Some(1.0));
        assert_eq!(gssm["interval"][1].as_f64(), Some(30.0));
        assert_eq!(gssm["stop_when_width_le"].as_f64(), Some(2.0));
        let rows = gssm["table2"].as_array().expect("table2 is an array");
        assert_eq!(rows.len(), TABLE2.len());
        for (row, &(step, a, b, alpha1, alpha2, width)) in rows.iter().zip(&TABLE2) {
            assert_eq!(row["step"].as_u64(), Some(step as u64));
            assert_eq!(row["a"].as_f64(), Some(a), "step {step}");
            assert_eq!(row["b"].as_f64(), Some(b), "step {step}");
            assert_eq!(row["alpha1"].as_f64(), alpha1, "step {step}");
            assert_eq!(row["alpha2"].as_f64(), alpha2, "step {step}");
            assert_eq!(row["width"].as_f64(), Some(width), "step {step}");
        }
        // Table 3 as well (used below).
        let t3 = &doc["calibration_000"]["dynamic_refinement"]["table3_rmse_pct"];
        for (alpha, rmse) in TABLE3 {
            assert_eq!(t3[format!("{alpha:.2}")].as_f64(), Some(rmse), "{alpha}");
        }
    }

    fn drive_gss(s: &mut GoldenSection, f: impl Fn(f64) -> f64) {
        let mut guard = 0;
        while !s.is_done() {
            let p = s.pending();
            assert!(!p.is_empty());
            // Tell in reverse order, as a parallel worker pool might.
            for &x in p.iter().rev() {
                s.tell(x, f(x)).expect("tell");
            }
            guard += 1;
            assert!(guard < 1000);
        }
    }

    #[test]
    fn golden_section_smooth_unimodal() {
        let f = |x: f64| (x - 7.25) * (x - 7.25);
        let mut s = GoldenSection::new(1.0, 30.0, 2.0).expect("valid");
        assert_eq!(s.pending().len(), 2);
        let p = s.pending();
        assert!((p[0] - 12.078).abs() < 1e-12 && (p[1] - 18.922).abs() < 1e-12);
        s.tell(p[1], f(p[1])).expect("alpha2 first");
        assert_eq!(s.pending(), vec![p[0]]);
        s.tell(p[0], f(p[0])).expect("alpha1");
        while !s.is_done() {
            let p = s.pending();
            assert_eq!(p.len(), 1, "one new point per step");
            s.tell(p[0], f(p[0])).expect("tell");
        }
        let (a, b) = s.interval();
        assert!(a <= 7.25 && 7.25 <= b, "[{a}, {b}]");
        assert!(b - a <= 2.0);
        let evaluated_steps = s.steps().iter().filter(|r| r.f1.is_some()).count();
        assert_eq!(s.evaluations().len(), evaluated_steps + 1);
        assert_eq!(s.steps().len(), evaluated_steps + 1);
        assert_eq!(s.refreshes(), 0);
        // Every point evaluated exactly once.
        let mut xs: Vec<f64> = s.evaluations().iter().map(|e| e.alpha).collect();
        xs.sort_by(f64::total_cmp);
        assert!(xs.windows(2).all(|w| w[0] != w[1]));
        let best = s.best().expect("evaluated");
        assert!((best.alpha - 7.25).abs() < 1.0);
        assert!(s.pending().is_empty());
        assert_eq!(s.tell(7.0, 1.0), Err(SearchError::Done));
        serde_json::to_string(s.steps()).expect("serialisable");
    }

    #[test]
    fn golden_section_long_run_survives_ratio_drift() {
        let f = |x: f64| (x - 7.25) * (x - 7.25);
        for ratio in [PAPER_RATIO, (5f64.sqrt() - 1.0) / 2.0] {
            let mut s = GoldenSection::with_ratio(1.0, 30.0, 1e-9, ratio).expect("valid");
            drive_gss(&mut s, f);
            let (a, b) = s.interval();
            assert!(a <= 7.25 && 7.25 <= b, "ratio {ratio}: [{a}, {b}]");
            assert!(b - a <= 1e-9);
            assert_eq!(
                s.evaluations().len(),
                s.steps().len() + s.refreshes(),
                "ratio {ratio}"
            );
        }
        // With 0.618 the drift is large enough to need refreshes within ~25 steps.
        let mut s = GoldenSection::new(1.0, 30.0, 1e-9).expect("valid");
        drive_gss(&mut s, f);
        assert!(s.refreshes() > 0);
        // A tolerance below floating-point resolution still terminates.
        let mut s = GoldenSection::new(1.0, 30.0, 1e-300).expect("valid");
        drive_gss(&mut s, f);
        let (a, b) = s.interval();
        assert!(a <= 7.25 && 7.25 <= b);
    }

    #[test]
    fn golden_section_errors() {
        assert!(matches!(
            GoldenSection::new(3.0, 3.0, 1.0),
            Err(SearchError::InvalidInterval { .. })
        ));
        assert!(matches!(
            GoldenSection::new(f64::NAN, 3.0, 1.0),
            Err(SearchError::InvalidInterval { .. })
        ));
        assert!(matches!(
            GoldenSection::new(1.0, 3.0, 0.0),
            Err(SearchError::InvalidTolerance { .. })
        ));
        assert!(matches!(
            GoldenSection::with_ratio(1.0, 3.0, 0.1, 0.5),
            Err(SearchError::InvalidRatio { .. })
        ));
        assert!(matches!(
            GoldenSection::with_ratio(1.0, 3.0, 0.1, 1.0),
            Err(SearchError::InvalidRatio { .. })
        ));
        let mut s = GoldenSection::new(1.0, 30.0, 2.0).expect("valid");
        assert_eq!(
            s.tell(5.0, 1.0),
            Err(SearchError::UnexpectedPoint { alpha: 5.0 })
        );
        let p = s.pending();
        assert_eq!(
            s.tell(p[0], f64::NAN),
            Err(SearchError::NonFinite { alpha: p[0] })
        );
        s.tell(p[0], 1.0).expect("ok");
        // Telling the same point twice is unexpected.
        assert_eq!(
            s.tell(p[0], 1.0),
            Err(SearchError::UnexpectedPoint { alpha: p[0] })
        );
        assert_eq!(s.evaluations().len(), 1);
        // An interval already within eps is done at once with one final row.
        let s = GoldenSection::new(1.0, 2.0, 2.0).expect("valid");
        assert!(s.is_done() && s.pending().is_empty());
        assert_eq!(s.steps().len(), 1);
        assert_eq!(s.steps()[0].alpha1, None);
    }

    fn drive_brent(s: &mut Brent, f: impl Fn(f64) -> f64) {
        let mut guard = 0;
        while let [x] = s.pending()[..] {
            s.tell(x, f(x)).expect("tell");
            guard += 1;
            assert!(guard < 500);
        }
        assert!(s.is_done());
    }

    #[test]
    fn brent_smooth_beats_golden_section() {
        let f = |x: f64| {
            let d = x - 7.25;
            d * d + 0.1 * d.powi(4)
        };
        let xtol = 1e-5;
        let mut br = Brent::new(1.0, 30.0, xtol).expect("valid");
        assert_eq!(br.pending().len(), 1);
        drive_brent(&mut br, f);
        let best = br.best().expect("evaluated");
        assert!((best.alpha - 7.25).abs() <= xtol, "{}", best.alpha);
        let (a, b) = br.interval();
        assert!(a <= 7.25 && 7.25 <= b);
        assert_eq!(Some(best), argmin(br.evaluations()));
        let mut gs = GoldenSection::new(1.0, 30.0, xtol).expect("valid");
        drive_gss(&mut gs, f);
        eprintln!(
            "evaluations to xtol {xtol}: brent {}, golden section {}",
            br.evaluations().len(),
            gs.evaluations().len()
        );
        assert!(
            br.evaluations().len() < gs.evaluations().len(),
            "brent {} vs golden {}",
            br.evaluations().len(),
            gs.evaluations().len()
        );
        assert_eq!(br.tell(best.alpha, 0.0), Err(SearchError::Done));
    }

    #[test]
    fn brent_non_smooth_and_errors() {
        let xtol = 1e-5;
        let mut br = Brent::new(1.0, 30.0, xtol).expect("valid");
        drive_brent(&mut br, |x| (x - 3.0).abs());
        let best = br.best().expect("evaluated");
        assert!((best.alpha - 3.0).abs() <= xtol, "{}", best.alpha);
        // Minimum at the end of the interval.
        let mut br = Brent::new(1.0, 30.0, xtol).expect("valid");
        drive_brent(&mut br, |x| x);
        let best = br.best().expect("evaluated");
        assert!((best.alpha - 1.0).abs() <= xtol, "{}", best.alpha);

        assert!(matches!(
            Brent::new(2.0, 1.0, 1e-3),
            Err(SearchError::InvalidInterval { .. })
        ));
        assert!(matches!(
            Brent::new(1.0, 2.0, f64::NAN),
            Err(SearchError::InvalidTolerance { .. })
        ));
        let mut br = Brent::new(1.0, 30.0, xtol).expect("valid");
        assert!(br.best().is_none());
        assert_eq!(
            br.tell(2.0, 0.0),
            Err(SearchError::UnexpectedPoint { alpha: 2.0 })
        );
        let x = br.pending()[0];
        assert_eq!(
            br.tell(x, f64::INFINITY),
            Err(SearchError::NonFinite { alpha: x })
        );
        br.tell(x, 1.0).expect("ok");
        assert_eq!(br.evaluations().len(), 1);
    }

    /// Table 3 of the paper: α → relative RMSE (%).
    const TABLE3: [(f64, f64); 9] = [
        (6.00, 7.25),
        (6.25, 5.78),
        (6.50, 4.35),
        (6.75, 2.97),
        (7.00, 1.63),
        (7.25, 0.33),
        (7.50, 0.96),
        (7.75, 2.19),
        (8.00, 3.41),
    ];

    #[test]
    fn fixed_step_points_and_table3() {
        let p = fixed_step_points(6.0, 8.0, 0.25).expect("valid");
        assert_eq!(p.len(), 9);
        for (i, x) in p.iter().enumerate() {
            assert_eq!(*x, 6.0 + 0.25 * i as f64);
            assert_eq!(*x, TABLE3[i].0);
        }
        // Drift-prone step: b is still included, nothing beyond it.
        let p = fixed_step_points(0.0, 0.3, 0.1).expect("valid");
        assert_eq!(p.len(), 4);
        assert!((p[3] - 0.3).abs() < 1e-15);
        // b off the grid: stop before it.
        let p = fixed_step_points(6.0, 8.0, 0.3).expect("valid");
        assert_eq!(p.len(), 7);
        assert!(p[6] <= 8.0);
        assert!(matches!(
            fixed_step_points(6.0, 8.0, 0.0),
            Err(SearchError::InvalidStep { .. })
        ));
        assert!(matches!(
            fixed_step_points(6.0, 8.0, 1e-12),
            Err(SearchError::InvalidStep { .. })
        ));
        assert!(matches!(
            fixed_step_points(8.0, 6.0, 0.25),
            Err(SearchError::InvalidInterval { .. })
        ));
        // The dynamic refinement picks α = 7.25 from Table 3.
        let evals: Vec<Evaluation> = TABLE3
            .iter()
            .map(|&(alpha, value)| Evaluation { alpha, value })
            .collect();
        let best = argmin(&evals).expect("non-empty");
        assert_eq!(best.alpha, 7.25);
        assert_eq!(best.value, 0.33);
    }

    #[test]
    fn outward_bracket_cases() {
        assert_eq!(outward_bracket(6.23, 7.84, 0.25), (6.0, 8.0));
        assert_eq!(outward_bracket(6.2298, 7.8462, 0.25), (6.0, 8.0));
        assert_eq!(outward_bracket(6.0, 8.0, 0.25), (6.0, 8.0));
        let (lo, hi) = outward_bracket(0.3, 0.7, 0.1);
        assert!((lo - 0.3).abs() < 1e-15 && (hi - 0.7).abs() < 1e-15);
        assert_eq!(outward_bracket(1.0, 2.0, 0.0), (1.0, 2.0));
    }

    #[test]
    fn argmin_cases() {
        assert_eq!(argmin(&[]), None);
        let e = |alpha, value| Evaluation { alpha, value };
        assert_eq!(
            argmin(&[e(1.0, 3.0), e(2.0, 1.0), e(3.0, 1.0)]),
            Some(e(2.0, 1.0))
        );
        assert_eq!(argmin(&[e(1.0, f64::NAN), e(2.0, 5.0)]), Some(e(2.0, 5.0)));
    }
}
