//! What a batch's runs took, kept in memory that does not grow with the batch: per approach the
//! sums of simulated and wall time and of the loop's stages, and a streaming histogram of the
//! supervisor's decision times (three significant digits); beside them the few runs that went
//! wrong (diverged, faulted, lost tracking), one note each. Machine-dependent: `timing.csv` and
//! the terminal only, never `runs.csv`.

use hdrhistogram::Histogram;

use crate::sim::{Fault, StageTimes, Trace};

/// Highest decision time a histogram records \[ns\] (a decision's time is a `u32` of ns).
const MAX_DECISION_NS: u64 = u32::MAX as u64;

/// The timing of one approach's runs.
#[derive(Debug, Clone)]
pub struct ApproachTiming {
    /// Approach name.
    pub approach: String,
    /// Strategy name.
    pub strategy: String,
    /// Runs.
    pub runs: usize,
    /// Simulated time \[s\].
    pub simulated_s: f64,
    /// Wall time of the runs \[s\] (summed over threads).
    pub wall_s: f64,
    /// Wall time of the loop's stages, summed \[ns\].
    pub stages: StageTimes,
    /// Wall time of the metrics, summed \[ns\].
    pub metrics_ns: u64,
    /// Every decision's wall time \[ns\], to three significant digits.
    pub decisions_ns: Histogram<u64>,
}

impl ApproachTiming {
    fn new(approach: &str, strategy: &str) -> Self {
        ApproachTiming {
            approach: approach.to_string(),
            strategy: strategy.to_string(),
            runs: 0,
            simulated_s: 0.0,
            wall_s: 0.0,
            stages: StageTimes::default(),
            metrics_ns: 0,
            decisions_ns: Histogram::new_with_bounds(1, MAX_DECISION_NS, 3).expect("valid histogram bounds"),
        }
    }

    /// The decision time at quantile `q` ∈ [0, 1] \[µs\] (NaN without decisions).
    pub fn decision_us(&self, q: f64) -> f64 {
        if self.decisions_ns.is_empty() {
            return f64::NAN;
        }
        self.decisions_ns.value_at_quantile(q) as f64 / 1000.0
    }
}

/// What went wrong in one run, for the terminal.
#[derive(Debug, Clone, PartialEq)]
pub enum RunProblem {
    /// The run ended `diverged` at `at` \[s\] for `cause`.
    Diverged {
        /// When \[s\].
        at: f64,
        /// What was not finite, or the panic.
        cause: String,
    },
    /// The robot's safety layer faulted it.
    Fault(Fault),
    /// |q − q_d| reached `error` \[rad\] at `at` \[s\], above [`super::runner::TRACKING_LOST_RAD`].
    LostTracking {
        /// \[rad\]
        error: f64,
        /// \[s\]
        at: f64,
    },
}

/// One run that went wrong: which, and how.
#[derive(Debug, Clone, PartialEq)]
pub struct RunNote {
    /// Sweep point, for a point of a sweep.
    pub point: Option<usize>,
    /// Simulation index.
    pub sim: usize,
    /// Approach name.
    pub approach: String,
    /// What went wrong.
    pub problem: RunProblem,
}

/// The timing of a batch: per approach, in the order first seen, and the notes of the runs that
/// went wrong.
#[derive(Debug, Clone, Default)]
pub struct BatchTiming {
    /// Per approach.
    pub approaches: Vec<ApproachTiming>,
    /// The runs that went wrong, in the order they finished.
    pub notes: Vec<RunNote>,
}

impl BatchTiming {
    /// Adds one run: its trace's decisions and stages, its wall time and its metrics' time.
    pub fn add(&mut self, run: RunRecord<'_>) {
        let at = match self.approaches.iter().position(|a| a.approach == run.approach) {
            Some(i) => i,
            None => {
                self.approaches.push(ApproachTiming::new(run.approach, run.strategy));
                self.approaches.len() - 1
            }
        };
        let a = &mut self.approaches[at];
        let t = run.trace;
        a.runs += 1;
        a.simulated_s += t.t.len() as f64 * t.dt;
        a.wall_s += run.wall_s;
        a.stages.plant += t.stage_ns.plant;
        a.stages.supervisor += t.stage_ns.supervisor;
        a.stages.controller += t.stage_ns.controller;
        a.metrics_ns += run.metrics_ns;
        for tick in t.ticks.iter().filter(|k| k.decision.is_some()) {
            a.decisions_ns.saturating_record(u64::from(tick.decision_ns).max(1));
        }
        let note = |problem| RunNote { point: run.point, sim: run.sim, approach: run.approach.to_string(), problem };
        if let (Some(at), Some(cause)) = (t.diverged_at, &t.diverged_cause) {
            self.notes.push(note(RunProblem::Diverged { at, cause: cause.clone() }));
        }
        if let Some(f) = t.fault {
            self.notes.push(note(RunProblem::Fault(f)));
        }
        if let Some((error, at)) = super::runner::lost_tracking(t) {
            self.notes.push(note(RunProblem::LostTracking { error, at }));
        }
    }

    /// Runs, summed over the approaches.
    pub fn runs(&self) -> usize {
        self.approaches.iter().map(|a| a.runs).sum()
    }

    /// Simulated time, summed \[s\].
    pub fn simulated_s(&self) -> f64 {
        self.approaches.iter().map(|a| a.simulated_s).sum()
    }
}

/// One finished run as [`BatchTiming::add`] takes it.
pub struct RunRecord<'a> {
    /// Approach name.
    pub approach: &'a str,
    /// Strategy name.
    pub strategy: &'a str,
    /// Sweep point, for a point of a sweep.
    pub point: Option<usize>,
    /// Simulation index.
    pub sim: usize,
    /// The run's trace.
    pub trace: &'a Trace,
    /// Its wall time \[s\].
    pub wall_s: f64,
    /// The wall time of its metrics \[ns\].
    pub metrics_ns: u64,
}
