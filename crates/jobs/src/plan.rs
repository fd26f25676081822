//! A compiled job: everything validated and prepared, ready to run by whoever runs it (the
//! command line, a service worker), with the same report and artifacts.

use crate::bra_fit_job::BraFitPlan;
use crate::compression_job::CompressionPlan;
use crate::implant_job::ImplantPlan;
use crate::lean_jobs::{CalibratePlan, DynamicPlan, FanOut};
use crate::outcome::{JobOutput, PlanFacts, RunError};
use crate::static_job::StaticPlan;
use mammasim_fe::solver::Observer;

pub(crate) enum Work {
    Static(Box<StaticPlan>),
    Compression(Box<CompressionPlan>),
    Dynamic(Box<DynamicPlan>),
    Calibrate(Box<CalibratePlan>),
    BraFit(Box<BraFitPlan>),
    Implant(Box<ImplantPlan>),
}

/// A job ready to run ([`crate::JobSpec::compile`]).
pub struct Plan {
    pub(crate) facts: PlanFacts,
    pub(crate) work: Work,
}

impl Plan {
    pub fn facts(&self) -> &PlanFacts {
        &self.facts
    }

    /// Runs the job, reporting progress and honouring cancellation through `observer`.
    pub fn run(self, observer: &dyn Observer) -> Result<JobOutput, RunError> {
        let span = tracing::info_span!("plan", kind = %self.facts.kind, tets = self.facts.tets);
        let _guard = span.enter();
        match self.work {
            Work::Static(p) => p.run(observer),
            Work::Compression(p) => p.run(observer, None),
            Work::Dynamic(p) => p.run(observer),
            Work::Calibrate(p) => p.run(observer, None),
            Work::BraFit(p) => p.run(observer),
            Work::Implant(p) => p.run(observer, None),
        }
    }

    /// Runs the job with its independent evaluations (a calibration's stages) handed to
    /// `fan_out`, which may send them to other processes; other kinds run as [`Plan::run`].
    pub fn run_fanned_out(
        self,
        observer: &dyn Observer,
        fan_out: &dyn FanOut,
    ) -> Result<JobOutput, RunError> {
        match self.work {
            Work::Calibrate(p) => {
                let span = tracing::info_span!("plan", kind = "calibrate", fanned_out = true);
                let _guard = span.enter();
                p.run(observer, Some(fan_out))
            }
            _ => self.run(observer),
        }
    }

    /// Whether the job has independent evaluations to fan out (a calibration).
    pub fn fans_out(&self) -> bool {
        matches!(self.work, Work::Calibrate(_))
    }

    /// One evaluation of a calibration job, as its child task runs it (see
    /// [`FanOut`]): `task` on the trace `lean` its parent stored, the outcome as JSON.
    pub fn evaluate(
        &self,
        lean: &str,
        task: &str,
        observer: &dyn Observer,
    ) -> Result<String, RunError> {
        match &self.work {
            Work::Calibrate(p) => p.evaluate(lean, task, observer),
            _ => Err(RunError::Failed(format!(
                "a {} job has no evaluations to run apart",
                self.facts.kind
            ))),
        }
    }

    /// A compression plan run with its wall-clock stop at `budget_s` seconds instead of the
    /// spec's budget (tests of the budget stop); other kinds run as [`Plan::run`].
    pub fn run_within(self, observer: &dyn Observer, budget_s: f64) -> Result<JobOutput, RunError> {
        match self.work {
            Work::Compression(p) => p.run(observer, Some(budget_s)),
            Work::Implant(p) => p.run(observer, Some(budget_s)),
            _ => self.run(observer),
        }
    }
}
