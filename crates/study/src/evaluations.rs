//! A calibration's independent evaluations as tasks: what one evaluation needs besides the
//! job's spec ([`EvaluationTask`]), what it returns ([`EvaluationOutcome`], with a wire form
//! that keeps everything the calibration reads back), and where a stage's tasks run
//! ([`Dispatch`]): here, a few at a time ([`Here`]), or as child tasks of a job queue that
//! workers in other processes claim (the service's dispatcher).
//!
//! Every evaluation is a pure function of the subject, the processed trace, the settings and
//! the task, so it does not matter which process runs it: [`super::calibrate::evaluate`] is
//! the one function that runs a task, wherever it runs.

use super::calibration_error::CalibrationError;
use super::drive_sensitivity::DriveSensitivity;
use super::lean::Prepared;
use super::trace_processing::{process_lean, LeanMarkers, ProcessedLean, RelativeRmse};
use super::unloaded::UnloadReport;
use serde::{Deserialize, Serialize};

/// One static evaluation (a row behind Table 2).
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
pub struct StaticEvaluation {
    pub alpha: f64,
    /// Eq. 6 (signed); the search minimises its magnitude.
    pub objective: f64,
    pub dl_fem_pct: f64,
    pub l0_mm: f64,
    pub le_mm: f64,
    pub unload: UnloadReport,
    pub wall_s: f64,
}

/// One dynamic evaluation (a column of Table 3, a curve of Fig. 7/8).
#[derive(Debug, Clone, Serialize, Deserialize, schemars::JsonSchema)]
pub struct DynamicEvaluation {
    pub alpha: f64,
    pub rmse: RelativeRmse,
    /// RMS over the frames of the lean of both nipples' 3D body-frame displacement error, mm.
    pub trajectory_rms_mm: f64,
    /// Body-frame displacement of both nipples per frame of the lean, mm.
    #[serde(skip)]
    pub body_mm: Vec<[f64; 6]>,
    /// The unloaded subject at this alpha (reused by the drive-noise simulations).
    #[serde(skip)]
    pub prepared: Option<Prepared>,
    /// How this run's curves move with its drive (the linearized drive effect).
    #[serde(skip)]
    pub drive: DriveSensitivity,
    /// dL_fem on the angle grid, percent.
    pub dl_fem_pct: Vec<f64>,
    pub steps: usize,
    pub newton_iterations: usize,
    pub unload: UnloadReport,
    pub wall_s: f64,
}

/// One evaluation of a calibration stage.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "stage", rename_all = "snake_case")]
pub enum EvaluationTask {
    /// The static objective (Eq. 6) at `alpha`: the end postures of the unloaded subject.
    Static { alpha: f64 },
    /// The dynamic lean at `alpha` (Eq. 19 and the 3D trajectories).
    Dynamic { alpha: f64 },
    /// Drive-noise re-simulation `draw` at `alpha`: the dynamic lean driven by the trace's
    /// torso markers re-noised (seeded by the draw), which checks the linearized drive effect.
    DriveCheck { alpha: f64, draw: u64 },
}

impl EvaluationTask {
    /// A name unique within one calibration (a child task's key in a job queue).
    pub fn key(&self) -> String {
        match self {
            EvaluationTask::Static { alpha } => format!("static/{alpha}"),
            EvaluationTask::Dynamic { alpha } => format!("dynamic/{alpha}"),
            EvaluationTask::DriveCheck { alpha, draw } => format!("drive/{alpha}/{draw}"),
        }
    }
}

/// What one evaluation found.
#[derive(Debug, Clone)]
pub enum EvaluationOutcome {
    Static(StaticEvaluation),
    Dynamic(Box<DynamicEvaluation>),
    DriveCheck(DriveRun),
}

/// What a drive-noise re-simulation found: the re-noised drive and the curves it produced
/// (the calibrating process compares them with the linearized effect), or why the draw was
/// left out (a solver failure on a re-noised drive does not fail the calibration).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "result", rename_all = "snake_case")]
pub enum DriveRun {
    Simulated {
        /// The re-noised drive's lean angle per frame of the lean phase, degrees.
        theta_deg: Vec<f64>,
        /// dL on the angle grid, percent.
        dl_grid_pct: Vec<f64>,
        /// Body-frame displacement of both nipples per frame, mm.
        body_mm: Vec<[f64; 6]>,
    },
    LeftOut {
        reason: String,
    },
}

/// The wire form of an outcome (serialize it with any serde format; the service uses JSON):
/// the report's fields and what the report leaves out but the calibration reads back (the
/// body-frame trajectories, the drive sensitivity). The unloaded subject stays behind: the
/// drive checks unload again where they run.
#[derive(Serialize, Deserialize)]
#[serde(tag = "stage", rename_all = "snake_case")]
pub enum OutcomeWire {
    Static {
        #[serde(flatten)]
        evaluation: StaticEvaluation,
    },
    Dynamic {
        #[serde(flatten)]
        evaluation: Box<DynamicEvaluation>,
        body_mm: Vec<[f64; 6]>,
        drive: DriveSensitivity,
    },
    DriveCheck {
        #[serde(flatten)]
        run: DriveRun,
    },
}

impl From<&EvaluationOutcome> for OutcomeWire {
    fn from(outcome: &EvaluationOutcome) -> Self {
        match outcome {
            EvaluationOutcome::Static(e) => OutcomeWire::Static {
                evaluation: e.clone(),
            },
            EvaluationOutcome::Dynamic(e) => OutcomeWire::Dynamic {
                evaluation: Box::new(DynamicEvaluation {
                    prepared: None,
                    ..(**e).clone()
                }),
                body_mm: e.body_mm.clone(),
                drive: e.drive.clone(),
            },
            EvaluationOutcome::DriveCheck(run) => OutcomeWire::DriveCheck { run: run.clone() },
        }
    }
}

impl From<OutcomeWire> for EvaluationOutcome {
    fn from(wire: OutcomeWire) -> Self {
        match wire {
            OutcomeWire::Static { evaluation } => EvaluationOutcome::Static(evaluation),
            OutcomeWire::Dynamic {
                evaluation,
                body_mm,
                drive,
            } => EvaluationOutcome::Dynamic(Box::new(DynamicEvaluation {
                body_mm,
                drive,
                ..*evaluation
            })),
            OutcomeWire::DriveCheck { run } => EvaluationOutcome::DriveCheck(run),
        }
    }
}

/// The processed trace as another process receives it: the frames and the gap-filled
/// markers, processed there again by the same [`process_lean`] (milliseconds, and the same
/// numbers), so that a synthetic trace is not simulated once per evaluation.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LeanWire {
    pub times: Vec<f64>,
    pub markers: LeanMarkers,
    pub filter_window: usize,
}

impl LeanWire {
    pub fn of(lean: &ProcessedLean) -> Self {
        Self {
            times: lean.times.clone(),
            markers: lean.tracks.to_markers(),
            filter_window: lean.filter_window,
        }
    }

    pub fn processed(&self) -> Result<ProcessedLean, CalibrationError> {
        Ok(process_lean(
            &self.times,
            &self.markers,
            self.filter_window,
        )?)
    }
}

/// What a dispatcher evaluates with: a task here, in the calibrating process, and a tally
/// of the tasks that finished elsewhere; both count in the calibration's progress.
pub trait Evaluator: Sync {
    /// Evaluates `task` in this process.
    fn here(&self, task: EvaluationTask) -> Result<EvaluationOutcome, CalibrationError>;
    /// One more of the stage's tasks finished in another process.
    fn finished_elsewhere(&self);
}

/// Runs a stage's evaluations: an implementation returns the outcomes in the order of
/// `tasks`, each task evaluated once (by `local` or elsewhere), or the first failure.
pub trait Dispatch: Sync {
    fn run(
        &self,
        tasks: &[EvaluationTask],
        local: &dyn Evaluator,
    ) -> Result<Vec<EvaluationOutcome>, CalibrationError>;
}

/// Evaluates here, at most `parallel` at a time (threads; `settings.parallel`), each of
/// those side by side on its own share of the solver threads (a pool of
/// `current_num_threads / parallel`, at least one), so that they do not oversubscribe the
/// cores.
pub struct Here {
    pub parallel: usize,
}

impl Dispatch for Here {
    fn run(
        &self,
        tasks: &[EvaluationTask],
        local: &dyn Evaluator,
    ) -> Result<Vec<EvaluationOutcome>, CalibrationError> {
        let mut out = Vec::with_capacity(tasks.len());
        for chunk in tasks.chunks(self.parallel.max(1)) {
            if let [task] = chunk {
                out.push(local.here(*task)?);
                continue;
            }
            let share = (rayon::current_num_threads() / chunk.len()).max(1);
            let results: Vec<Result<EvaluationOutcome, CalibrationError>> =
                std::thread::scope(|s| {
                    let handles: Vec<_> = chunk
                        .iter()
                        .map(|&t| {
                            s.spawn(move || {
                                match rayon::ThreadPoolBuilder::new().num_threads(share).build() {
                                    Ok(pool) => pool.install(|| local.here(t)),
                                    Err(_) => local.here(t),
                                }
                            })
                        })
                        .collect();
                    handles
                        .into_iter()
                        .map(|h| {
                            h.join().unwrap_or_else(|_| {
                                Err(CalibrationError::Invalid("an evaluation panicked".into()))
                            })
                        })
                        .collect()
                });
            for r in results {
                out.push(r?);
            }
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A dynamic outcome read back from its wire form has everything the calibration reads
    /// afterwards (the report drops the trajectories and the drive sensitivity).
    fn from_json(json: &str) -> Result<EvaluationOutcome, serde_json::Error> {
        serde_json::from_str::<OutcomeWire>(json).map(EvaluationOutcome::from)
    }

    fn to_json(outcome: &EvaluationOutcome) -> String {
        serde_json::to_string(&OutcomeWire::from(outcome)).unwrap()
    }

    #[test]
    fn a_dynamic_outcome_survives_its_wire_form() {
        let json = r#"{"stage":"dynamic","alpha":7.25,
            "rmse":{"eq19_pct":0.5,"root_mean_square_pct":10.0,"points_used":4,"points_excluded":0},
            "trajectory_rms_mm":1.5,"dl_fem_pct":[1.0,2.0],"steps":3,"newton_iterations":9,
            "unload":{"method":"inverse_gravity","inverse_gravity_mismatch_mm":null,
                      "exact_mismatch_mm":null,"exact_iterations":0,"history_mm":[],
                      "difference_mm":null,"max_unloading_mm":2.0,"static_solves":1,"wall_s":0.1},
            "wall_s":1.0,"body_mm":[[1,2,3,4,5,6]],"drive":null}"#;
        // a drive of null is not a sensitivity: refused, not defaulted
        assert!(from_json(json).is_err());
        let e = match from_json(&json.replace("\"drive\":null", "\"drive\":{\"times\":[0.0],\"theta_deg\":[1.0],\"scan_angle_deg\":0.0,\"phi\":[0.1],\"dl_pct\":[0.2],\"ddl_dphi\":[0.3],\"dbody_dphi\":[[1,1,1,1,1,1]],\"knot_s\":null}")).unwrap() {
            EvaluationOutcome::Dynamic(e) => e,
            _ => panic!("a dynamic outcome"),
        };
        assert_eq!(e.body_mm, vec![[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]]);
        assert!(!e.drive.is_empty());
        let back = from_json(&to_json(&EvaluationOutcome::Dynamic(e.clone()))).unwrap();
        let EvaluationOutcome::Dynamic(b) = back else {
            panic!("a dynamic outcome")
        };
        assert_eq!(
            (b.body_mm, b.drive, b.dl_fem_pct),
            (e.body_mm, e.drive, e.dl_fem_pct)
        );
        assert_eq!(
            EvaluationTask::Dynamic { alpha: 7.25 }.key(),
            "dynamic/7.25"
        );
    }

    /// A drive-noise check keeps its drive and curves, or its reason, through the wire; its
    /// task is named by alpha and draw.
    #[test]
    fn a_drive_check_survives_its_wire_form() {
        let run = DriveRun::Simulated {
            theta_deg: vec![0.5, 1.5],
            dl_grid_pct: vec![0.25],
            body_mm: vec![[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]],
        };
        let json = to_json(&EvaluationOutcome::DriveCheck(run));
        assert!(json.contains(r#""stage":"drive_check""#), "{json}");
        let EvaluationOutcome::DriveCheck(DriveRun::Simulated {
            theta_deg, body_mm, ..
        }) = from_json(&json).unwrap()
        else {
            panic!("a simulated drive check: {json}")
        };
        assert_eq!((theta_deg, body_mm[0][5]), (vec![0.5, 1.5], 6.0));
        let left = EvaluationOutcome::DriveCheck(DriveRun::LeftOut {
            reason: "diverged".into(),
        });
        let EvaluationOutcome::DriveCheck(DriveRun::LeftOut { reason }) =
            from_json(&to_json(&left)).unwrap()
        else {
            panic!("a left-out drive check")
        };
        assert_eq!(reason, "diverged");
        // a task read back is the task written
        let task = EvaluationTask::DriveCheck {
            alpha: 7.5,
            draw: 2,
        };
        assert_eq!(task.key(), "drive/7.5/2");
        let back: EvaluationTask =
            serde_json::from_str(&serde_json::to_string(&task).unwrap()).unwrap();
        assert_eq!(back, task);
    }
}
