//! The static solver's knobs: [`StaticOptions`], their defaults (one constant each, used by
//! both [`StaticOptions::default`] and the table [`KNOBS`]) and the table rendered for the
//! README ([`knob_table_markdown`]).

use super::rules::LAGGED_FROM_EQUATIONS;
use std::fmt;

/// Default of [`StaticOptions::steps`].
pub const DEFAULT_STEPS: usize = 10;
/// Default of [`StaticOptions::max_increment`]: none, i.e. `1 / steps`.
pub const DEFAULT_MAX_INCREMENT: Option<f64> = None;
/// Default of [`StaticOptions::min_increment`].
pub const DEFAULT_MIN_INCREMENT: f64 = 1e-4;
/// Default of [`StaticOptions::max_iterations`].
pub const DEFAULT_MAX_ITERATIONS: usize = 20;
/// Default of [`StaticOptions::residual_tol`].
pub const DEFAULT_RESIDUAL_TOL: f64 = 1e-8;
/// Default of [`StaticOptions::energy_tol`]: the residual criterion decides; at 1e-14 the
/// energy was met one iteration after the residual in nearly every increment.
pub const DEFAULT_ENERGY_TOL: f64 = 1e-6;
/// Default of [`StaticOptions::displacement_tol`] (and of the dynamic solver's): a
/// ten-thousandth of the mean edge length, far below the discretization error of any mesh
/// (which is of the order of the element size times the strain's variation across it).
pub const DEFAULT_DISPLACEMENT_TOL: f64 = 1e-4;
/// Default of [`StaticOptions::line_search`].
pub const DEFAULT_LINE_SEARCH: bool = true;
/// Default of [`StaticOptions::divergence_ratio`].
pub const DEFAULT_DIVERGENCE_RATIO: f64 = 1e8;
/// Default of [`StaticOptions::tangent`].
pub const DEFAULT_TANGENT: TangentUpdate = TangentUpdate::Auto;
/// Default of [`StaticOptions::stabilization`] (off).
pub const DEFAULT_STABILIZATION: f64 = 0.0;
/// Default of [`StaticOptions::predictor`]: on (measured: the conformal lesion compression
/// 207 -> 69 Newton iterations, the embedded one 141 -> 54, the coarse bra fit 363 -> 282,
/// each to the same equilibrium within 1e-9 mm).
pub const DEFAULT_PREDICTOR: bool = true;

/// The knobs of the static solver. Every field, its default, unit and when it matters are
/// listed in [`KNOBS`].
#[derive(Debug, Clone, PartialEq)]
pub struct StaticOptions {
    /// Initial number of increments: the first increment is `1 / steps`.
    pub steps: usize,
    /// Largest increment (default `1 / steps`).
    pub max_increment: Option<f64>,
    /// Smallest increment before giving up.
    pub min_increment: f64,
    /// Newton iterations of one increment before it is cut back.
    pub max_iterations: usize,
    /// Force residual relative to the first residual of the increment.
    pub residual_tol: f64,
    /// Energy norm `|du . R|` relative to that of the first iteration of the increment.
    pub energy_tol: f64,
    /// Converged also once the force residual is below `sqrt(residual_tol)` and the iterate
    /// is predicted to lie within `displacement_tol` times the mesh's mean edge length of
    /// the solution (see [`displacement_converged`](super::rules::displacement_converged));
    /// `0` is off.
    pub displacement_tol: f64,
    /// The secant line search on `du . R(x + eta du)` (off: full Newton steps).
    pub line_search: bool,
    /// Residual norm past which an increment is considered diverging (relative to its first).
    pub divergence_ratio: f64,
    /// How the tangent's factorization is kept between iterations.
    pub tangent: TangentUpdate,
    /// Incremental stabilization: each node is tied to its last converged position by a
    /// spring `stabilization * mu_max * h` (mN/mm, `h` the mean edge length), which holds
    /// modes that only contact holds once the contact has grown. `0` is off. Settling
    /// increments at full load remove it, or reduce it to a tenth when the body is not
    /// stable without it (see [`solve_static_from`](super::solve_static_from)).
    pub stabilization: f64,
    /// Start each increment from the last one extrapolated linearly in the load (a secant
    /// predictor) instead of from the last converged state.
    pub predictor: bool,
}

impl Default for StaticOptions {
    fn default() -> Self {
        Self {
            steps: DEFAULT_STEPS,
            max_increment: DEFAULT_MAX_INCREMENT,
            min_increment: DEFAULT_MIN_INCREMENT,
            max_iterations: DEFAULT_MAX_ITERATIONS,
            residual_tol: DEFAULT_RESIDUAL_TOL,
            energy_tol: DEFAULT_ENERGY_TOL,
            displacement_tol: DEFAULT_DISPLACEMENT_TOL,
            line_search: DEFAULT_LINE_SEARCH,
            divergence_ratio: DEFAULT_DIVERGENCE_RATIO,
            tangent: DEFAULT_TANGENT,
            stabilization: DEFAULT_STABILIZATION,
            predictor: DEFAULT_PREDICTOR,
        }
    }
}

/// When the tangent is factorized.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(
    feature = "serde",
    derive(serde::Serialize, serde::Deserialize, schemars::JsonSchema)
)]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum TangentUpdate {
    /// `Full` below [`LAGGED_FROM_EQUATIONS`] free unknowns, `Lagged` from there on.
    Auto,
    /// Factorize the current tangent at every iteration.
    Full,
    /// Solve the current tangent by GMRES preconditioned with the last factorization;
    /// factorize again when GMRES needs more than half its budget
    /// ([`krylov_refresh`](super::rules::krylov_refresh)) or fails.
    Lagged,
}

impl TangentUpdate {
    /// Whether a system of `n_eq` free unknowns is solved with the lagged tangent.
    /// `deformable_contact`: the model has contact pairs between deformable surfaces, whose
    /// tangent changes with the set of touching points from one iteration to the next, so
    /// that the last factorization preconditions GMRES poorly (measured on the 20 mm bra
    /// fit: `auto` lagged 303 s, full 255 s, the same equilibrium).
    pub fn is_lagged(self, n_eq: usize, deformable_contact: bool) -> bool {
        match self {
            TangentUpdate::Full => false,
            TangentUpdate::Lagged => true,
            TangentUpdate::Auto => n_eq >= LAGGED_FROM_EQUATIONS && !deformable_contact,
        }
    }

    /// The name in job specs (`auto`, `full`, `lagged`).
    pub fn name(self) -> &'static str {
        match self {
            TangentUpdate::Auto => "auto",
            TangentUpdate::Full => "full",
            TangentUpdate::Lagged => "lagged",
        }
    }
}

/// One knob of [`StaticOptions`] as the table shows it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Knob {
    /// The field of [`StaticOptions`] (and of the job spec's `solver` section).
    pub name: &'static str,
    /// The default, from the same constant as [`StaticOptions::default`].
    pub default: KnobDefault,
    /// `1` for counts and ratios, `flag`, a physical unit or what the number is a fraction of.
    pub unit: &'static str,
    /// When it matters, in one line.
    pub doc: &'static str,
}

/// A knob's default value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum KnobDefault {
    Count(usize),
    Real(f64),
    Flag(bool),
    Tangent(TangentUpdate),
    /// Not set (`None`): the text says what is used instead.
    Unset(&'static str),
}

impl fmt::Display for KnobDefault {
    /// As written in a job spec: `10`, `1e-8`, `0.01`, `true`, `auto`; an unset knob by what
    /// stands in for it.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            KnobDefault::Count(n) => write!(f, "{n}"),
            KnobDefault::Real(v) if v == 0.0 || (1e-3..1e4).contains(&v.abs()) => write!(f, "{v}"),
            KnobDefault::Real(v) => write!(f, "{v:e}"),
            KnobDefault::Flag(b) => write!(f, "{b}"),
            KnobDefault::Tangent(t) => f.write_str(t.name()),
            KnobDefault::Unset(instead) => f.write_str(instead),
        }
    }
}

/// Every field of [`StaticOptions`], in declaration order, with its default, unit and when it
/// matters.
pub const KNOBS: &[Knob] = &[
    Knob {
        name: "steps",
        default: KnobDefault::Count(DEFAULT_STEPS),
        unit: "1",
        doc: "Paths hard from the start (contact onset, large strain) need more; a warm start \
              needs 1.",
    },
    Knob {
        name: "max_increment",
        default: KnobDefault::Unset("1 / steps"),
        unit: "fraction of the load path",
        doc: "Paths that get hard late (a contact set growing at the end): caps the growth of \
              easy increments.",
    },
    Knob {
        name: "min_increment",
        default: KnobDefault::Real(DEFAULT_MIN_INCREMENT),
        unit: "fraction of the load path",
        doc: "When increments keep failing: the solve gives up (inversion or non-convergence) \
              below it.",
    },
    Knob {
        name: "max_iterations",
        default: KnobDefault::Count(DEFAULT_MAX_ITERATIONS),
        unit: "1",
        doc: "When contact changes slowly within an increment: the iterations before it is cut \
              back.",
    },
    Knob {
        name: "residual_tol",
        default: KnobDefault::Real(DEFAULT_RESIDUAL_TOL),
        unit: "1 (of the increment's first residual)",
        doc: "The equilibrium accuracy: force (and volumetric) residual relative to the \
              increment's first.",
    },
    Knob {
        name: "energy_tol",
        default: KnobDefault::Real(DEFAULT_ENERGY_TOL),
        unit: "1 (of the first iteration's)",
        doc: "Checked with residual_tol: the energy norm du . R relative to the first \
              iteration's; tighten both.",
    },
    Knob {
        name: "displacement_tol",
        default: KnobDefault::Real(DEFAULT_DISPLACEMENT_TOL),
        unit: "1 (of the mean edge length)",
        doc: "Also converged when the residual is below sqrt(residual_tol) and the next \
              correction would move no node farther than this; 0 off (exact comparisons).",
    },
    Knob {
        name: "line_search",
        default: KnobDefault::Flag(DEFAULT_LINE_SEARCH),
        unit: "flag",
        doc: "Contact and large strain: keeps Newton from overshooting; off only to study plain \
              Newton.",
    },
    Knob {
        name: "divergence_ratio",
        default: KnobDefault::Real(DEFAULT_DIVERGENCE_RATIO),
        unit: "1 (of the increment's first residual)",
        doc: "Blow-ups: a residual past it (or not finite) ends the increment at once, which is \
              cut back.",
    },
    Knob {
        name: "tangent",
        default: KnobDefault::Tangent(DEFAULT_TANGENT),
        unit: "auto, full or lagged",
        doc: "Large systems: lagged (GMRES on the last factorization) saves factorizations; auto \
              picks it from 20 000 equations unless surfaces are in deformable contact.",
    },
    Knob {
        name: "stabilization",
        default: KnobDefault::Real(DEFAULT_STABILIZATION),
        unit: "mu_max * h per node (mN/mm)",
        doc: "Bodies held only by contact (between frictionless plates), slack fabric: springs to \
              the last increment hold what contact does not yet; 0 is off (bra_fit: 0.01).",
    },
    Knob {
        name: "predictor",
        default: KnobDefault::Flag(DEFAULT_PREDICTOR),
        unit: "flag",
        doc: "Smooth paths: each increment starts from the last one extrapolated, saving \
              iterations; dropped for a retry.",
    },
];

/// [`KNOBS`] as a markdown table (`| knob | default | unit | when it matters |`), for the
/// README.
pub fn knob_table_markdown() -> String {
    let mut s = String::from("| knob | default | unit | when it matters |\n|---|---|---|---|\n");
    for k in KNOBS {
        s += &format!(
            "| `{}` | {} | {} | {} |\n",
            k.name, k.default, k.unit, k.doc
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shown(name: &str) -> KnobDefault {
        KNOBS
            .iter()
            .find(|k| k.name == name)
            .unwrap_or_else(|| panic!("{name} is not in the table"))
            .default
    }

    #[test]
    fn the_table_shows_the_defaults_field_by_field() {
        // destructured in full: a new field does not compile until it is checked here
        let StaticOptions {
            steps,
            max_increment,
            min_increment,
            max_iterations,
            residual_tol,
            energy_tol,
            displacement_tol,
            line_search,
            divergence_ratio,
            tangent,
            stabilization,
            predictor,
        } = StaticOptions::default();
        assert_eq!(shown("steps"), KnobDefault::Count(steps));
        assert_eq!(max_increment, None);
        assert_eq!(shown("max_increment"), KnobDefault::Unset("1 / steps"));
        assert_eq!(shown("min_increment"), KnobDefault::Real(min_increment));
        assert_eq!(shown("max_iterations"), KnobDefault::Count(max_iterations));
        assert_eq!(shown("residual_tol"), KnobDefault::Real(residual_tol));
        assert_eq!(shown("energy_tol"), KnobDefault::Real(energy_tol));
        assert_eq!(
            shown("displacement_tol"),
            KnobDefault::Real(displacement_tol)
        );
        assert_eq!(shown("line_search"), KnobDefault::Flag(line_search));
        assert_eq!(
            shown("divergence_ratio"),
            KnobDefault::Real(divergence_ratio)
        );
        assert_eq!(shown("tangent"), KnobDefault::Tangent(tangent));
        assert_eq!(shown("stabilization"), KnobDefault::Real(stabilization));
        assert_eq!(shown("predictor"), KnobDefault::Flag(predictor));
        assert_eq!(KNOBS.len(), 12, "one row per field, no more");
    }

    #[test]
    fn the_markdown_table_has_a_row_per_knob_with_the_default_as_written_in_a_spec() {
        let md = knob_table_markdown();
        let lines: Vec<&str> = md.lines().collect();
        assert_eq!(lines[0], "| knob | default | unit | when it matters |");
        assert_eq!(lines.len(), 2 + KNOBS.len());
        assert!(lines[2].starts_with("| `steps` | 10 | 1 |"));
        assert!(md.contains("| `residual_tol` | 1e-8 |"));
        assert!(md.contains("| `divergence_ratio` | 1e8 |"));
        assert!(md.contains("| `stabilization` | 0 |"));
        assert!(md.contains("| `tangent` | auto |"));
        assert!(md.contains("| `max_increment` | 1 / steps |"));
        for k in KNOBS {
            assert!(
                !k.doc.contains('|') && !k.unit.contains('|'),
                "{} breaks the table",
                k.name
            );
        }
    }

    #[test]
    fn auto_lags_the_tangent_from_the_threshold_on() {
        assert!(!TangentUpdate::Auto.is_lagged(LAGGED_FROM_EQUATIONS - 1, false));
        assert!(TangentUpdate::Auto.is_lagged(LAGGED_FROM_EQUATIONS, false));
        assert!(!TangentUpdate::Auto.is_lagged(LAGGED_FROM_EQUATIONS, true));
        assert!(TangentUpdate::Lagged.is_lagged(1, true));
        // the table states the threshold in words
        assert_eq!(LAGGED_FROM_EQUATIONS, 20_000);
        assert!(KNOBS
            .iter()
            .any(|k| k.name == "tangent" && k.doc.contains("20 000")));
        assert!(!TangentUpdate::Full.is_lagged(1_000_000, false));
    }
}
