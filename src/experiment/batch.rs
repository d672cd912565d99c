//! A whole batch as `safezones run` does it, for a crate of one's own as much as for the CLI:
//! run every (simulation, approach) pair of a loaded [`Experiment`] into its results folder,
//! write `timing.csv` and (unless the batch is a shard) every report, and say what happened.
//!
//! ```no_run
//! use safezones::experiment::{run_experiment, Experiment, RunOptions};
//! use safezones::safety::Registry;
//! # fn main() -> safezones::Result<()> {
//! let registry = Registry::builtin(); // .with(my_strategy::ENTRY)
//! let experiment = Experiment::load_with("experiments/table2.toml".as_ref(), &registry)?;
//! let finished = run_experiment(&experiment, &RunOptions::new("runs/mine"))?;
//! println!("{}", std::fs::read_to_string(finished.out.table2()).unwrap());
//! # Ok(()) }
//! ```

use std::path::{Path, PathBuf};

use super::load::Experiment;
use super::outputs::{write_reports, write_sweep_reports, write_timing};
use super::runner::{run_plan, run_sweep, RunOptions, TRACKING_LOST_RAD};
use super::timing::{BatchTiming, RunNote, RunProblem};
use crate::error::{Error, Result};
use crate::folder::ResultsFolder;

/// Where `run` writes when no `--out` is given: `runs/NAME/` (git-ignored).
pub const DEFAULT_RUNS: &str = "runs";
/// Where an experiment's committed reference results live: `results/NAME/`.
pub const COMMITTED_RESULTS: &str = "results";

/// What a batch did.
pub struct Finished {
    /// Its results folder.
    pub out: ResultsFolder,
    /// Timing of the runs this batch did (a resumed batch: the new ones), aggregated.
    pub timing: BatchTiming,
    /// Wall time \[s\].
    pub wall_s: f64,
    /// Worker threads.
    pub threads: usize,
    /// The timing table (as in `timing.csv`, for the terminal).
    pub timing_text: String,
    /// The sweep reports written (a sweep that is not a shard), for the terminal.
    pub sweep_reports: Vec<PathBuf>,
}

impl Finished {
    /// Simulated seconds per wall second.
    pub fn speed(&self) -> f64 {
        self.timing.simulated_s() / self.wall_s.max(1e-9)
    }

    /// The notes of one kind, one line each.
    fn lines(&self, line: impl Fn(&RunNote) -> Option<String>) -> Vec<String> {
        self.timing.notes.iter().filter_map(line).collect()
    }

    /// The runs that lost tracking (|q − q_d| above [`TRACKING_LOST_RAD`]), one line each.
    pub fn lost_tracking(&self) -> Vec<String> {
        self.lines(|n| match n.problem {
            RunProblem::LostTracking { error, at } => {
                Some(format!("{}{error:.3} rad at t = {at:.3} s)", run_label(n, " (")))
            }
            _ => None,
        })
    }

    /// The runs that diverged, one line each with the cause.
    pub fn diverged(&self) -> Vec<String> {
        self.lines(|n| match &n.problem {
            RunProblem::Diverged { at, cause } => Some(format!("{}at t = {at:.3} s: {cause}", run_label(n, " "))),
            _ => None,
        })
    }

    /// The runs the robot's safety layer faulted, one line each (reflex, 1-based joint, time).
    pub fn faults(&self) -> Vec<String> {
        self.lines(|n| match n.problem {
            RunProblem::Fault(f) => {
                Some(format!("{}{} of joint {} at t = {:.3} s)", run_label(n, " ("), f.reason, f.joint + 1, f.at_s))
            }
            _ => None,
        })
    }

    /// The note about faulted runs, if any faulted.
    pub fn fault_note(&self) -> Option<String> {
        let faults = self.faults();
        (!faults.is_empty()).then(|| {
            format!(
                "note: the robot's safety layer faulted {} run(s) (status fault in runs.csv, left out of every mean, \
                 counted in summary.csv and table2.md): {}",
                faults.len(),
                faults.join("; ")
            )
        })
    }

    /// The warning about runs that lost tracking, if any did.
    pub fn lost_tracking_warning(&self) -> Option<String> {
        let lost = self.lost_tracking();
        (!lost.is_empty()).then(|| {
            format!(
                "warning: {} run(s) lost tracking (|q - q_d| above {TRACKING_LOST_RAD} rad: a stop the torque limits \
                 cannot follow) with the robot safety layer's tracking bound off or above it; their rows are ok in \
                 runs.csv: {}",
                lost.len(),
                lost.join("; ")
            )
        })
    }

    /// The error to report when runs diverged (every output was written all the same).
    pub fn divergence(&self) -> Option<Error> {
        let diverged = self.diverged();
        (!diverged.is_empty()).then(|| {
            Error::invalid(
                self.out.runs(),
                "status",
                format!(
                    "{} run(s) diverged (a value not finite, or a panic; diverged_cause in runs.csv): {}; all other \
                     runs finished and every output was written",
                    diverged.len(),
                    diverged.join("; ")
                ),
            )
        })
    }
}

/// `point K sim S approach A` then `sep`.
fn run_label(t: &RunNote, sep: &str) -> String {
    let point = t.point.map_or(String::new(), |p| format!("point {p} "));
    format!("{point}sim {} approach {}{sep}", t.sim, t.approach)
}

/// Runs `experiment` into `opts.out` and writes `timing.csv` and, unless `opts.shard` is set,
/// every report (Table 2, figures, paired statistics; a sweep's sweep.csv and figures).
/// Diverged runs do not make this an error: see [`Finished::divergence`].
pub fn run_experiment(experiment: &Experiment, opts: &RunOptions) -> Result<Finished> {
    let threads = opts.threads.unwrap_or_else(rayon::current_num_threads);
    let out = ResultsFolder::new(&opts.out);
    let (outcome, order) = match experiment {
        Experiment::Single(plan) => (run_plan(plan, opts)?, plan.approaches.iter().map(|a| a.name.clone()).collect()),
        Experiment::Sweep(sweep) => {
            let order: Vec<String> = sweep.points[0].plan.approaches.iter().map(|a| a.name.clone()).collect();
            (run_sweep(sweep, opts)?, order)
        }
    };
    let (timing, wall_s) = (outcome.timing, outcome.wall_s);
    let timing_text = write_timing(out.dir(), &timing, &order, wall_s, threads)?;
    let mut sweep_reports = Vec::new();
    if opts.shard.is_none() {
        match experiment {
            Experiment::Single(_) => {
                write_reports(out.dir(), &format!("{}: Table 2", experiment.name()))?;
            }
            Experiment::Sweep(_) => sweep_reports = write_sweep_reports(out.dir())?,
        }
    }
    Ok(Finished { out, timing, wall_s, threads, timing_text, sweep_reports })
}

/// The results folder `run` uses without `--out`: `runs/NAME/`, never the committed
/// `results/NAME/`. An earlier run there is moved to `runs/NAME.previous/` (replacing an older
/// one) unless the run resumes or overwrites it (`in_place`), so that the main command works
/// again and again and loses nothing; returns the folder and, if one was moved, where to.
pub fn default_out(name: &str, in_place: bool) -> Result<(ResultsFolder, Option<PathBuf>)> {
    let out = ResultsFolder::new(Path::new(DEFAULT_RUNS).join(name));
    let moved = if in_place { None } else { out.move_aside()? };
    Ok((out, moved))
}

/// Whether the runs.csv just written in `out` reproduce the committed `results/NAME/` (every
/// point's, for a sweep), as one line for the terminal.
pub fn reproduction_report(experiment: &Experiment, out: &ResultsFolder) -> String {
    let committed = ResultsFolder::new(Path::new(COMMITTED_RESULTS).join(experiment.name()));
    let same_folder = std::fs::canonicalize(out.dir())
        .ok()
        .zip(std::fs::canonicalize(committed.dir()).ok())
        .is_some_and(|(a, b)| a == b);
    if same_folder {
        return format!("{} regenerated in place", committed.dir().display());
    }
    let files: Vec<PathBuf> = match experiment {
        Experiment::Single(_) => vec![PathBuf::from(ResultsFolder::RUNS)],
        Experiment::Sweep(s) => s.points.iter().map(|p| ResultsFolder::point_runs_relative(p.index)).collect(),
    };
    if !committed.dir().join(&files[0]).exists() {
        return format!("no committed results to compare with ({} holds none)", committed.dir().display());
    }
    let differ: Vec<String> = files
        .iter()
        .filter(|f| std::fs::read(out.dir().join(f)).ok() != std::fs::read(committed.dir().join(f)).ok())
        .map(|f| f.display().to_string())
        .collect();
    if differ.is_empty() {
        format!(
            "reproduced {}: {} byte for byte",
            committed.dir().display(),
            files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", ")
        )
    } else {
        format!("differs from {}: {} not byte-identical", committed.dir().display(), differ.join(", "))
    }
}
