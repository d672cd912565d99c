//! The parallel runner: every (simulation, approach) pair of a plan on a rayon pool, rows
//! appended as runs finish (an interrupted batch keeps them), the final `runs.csv` sorted and
//! byte-identical for any thread count, shard split or resumption.

use std::collections::HashSet;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use rayon::prelude::*;

use super::plan::Plan;
use super::sweep::Sweep;
use crate::error::{Error, Result};
use crate::folder::ResultsFolder as F;
use crate::io::write_atomic;
use crate::metrics::run_metrics;
use crate::report::csv::{read_runs_exact, runs_header, runs_text, RunRow};
use crate::rng::run_seed;
use crate::sim::{run_episode, Trace};
use crate::trajectory::{random_task, Task};

/// Command-line choices of `safezones run`.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Results folder.
    pub out: PathBuf,
    /// Worker threads (None: all cores).
    pub threads: Option<usize>,
    /// Shard (k, n), 1-based: this process runs pairs p with p mod n = k − 1.
    pub shard: Option<(usize, usize)>,
    /// Complete an interrupted batch in `out`.
    pub resume: bool,
    /// Overwrite an existing results folder.
    pub force: bool,
}

impl RunOptions {
    /// Every run of the experiment into `out`, on all cores; `out` must hold no results.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        RunOptions { out: out.into(), threads: None, shard: None, resume: false, force: false }
    }
}

/// Timing of one run (kept out of `runs.csv`).
#[derive(Debug, Clone)]
pub struct RunTiming {
    /// Approach name.
    pub approach: String,
    /// Strategy name.
    pub strategy: String,
    /// Simulated time \[s\].
    pub simulated_s: f64,
    /// Wall time \[s\].
    pub wall_s: f64,
    /// Wall time of each decision \[ns\].
    pub decisions_ns: Vec<u32>,
    /// Simulation index.
    pub sim: usize,
    /// Sweep point, for a point of a sweep.
    pub point: Option<usize>,
    /// Wall time of the loop's stages (plant, supervisor, controller) \[ns\].
    pub stages: crate::sim::StageTimes,
    /// Wall time of the metrics computed from the trace \[ns\].
    pub metrics_ns: u64,
    /// Time \[s\] at which the run diverged, if it did.
    pub diverged_at: Option<f64>,
    /// The largest tracking error max_i |q_i − q_d,i| \[rad\] and when \[s\], where it exceeds
    /// [`TRACKING_LOST_RAD`].
    pub lost_tracking: Option<(f64, f64)>,
    /// The robot safety layer's fault, if it faulted the run.
    pub fault: Option<crate::sim::Fault>,
}

/// A tracking error above which a run is reported as having lost tracking \[rad\]: the
/// controller follows feasible references to ~1e-4 rad, so only a stop that the torque limits
/// cannot follow (the clipped torques let the arm run away from its reference) gets there.
pub const TRACKING_LOST_RAD: f64 = 0.1;

/// The largest tracking error of `trace` and when, if above [`TRACKING_LOST_RAD`].
pub fn lost_tracking(trace: &crate::sim::Trace) -> Option<(f64, f64)> {
    let (err, at) = trace.max_tracking_error_at();
    (err > TRACKING_LOST_RAD).then_some((err, at))
}

/// What a batch produced.
pub struct Outcome {
    /// All rows of the folder, sorted.
    pub rows: Vec<RunRow>,
    /// Timing of the runs done by this invocation.
    pub timing: Vec<RunTiming>,
    /// Wall time of this invocation \[s\].
    pub wall_s: f64,
}

/// The task of simulation `sim`: pinned to it, explicit, or random from (master seed, sim).
pub fn task_for(plan: &Plan, sim: usize) -> Result<Task> {
    let t = &plan.spec.task;
    let pinned = t.pinned.iter().find(|p| p.sim == sim).map(|p| &p.explicit_rad);
    match pinned.or(t.explicit_rad.as_ref()) {
        Some(w) => {
            Ok(Task { waypoints: w.iter().map(|q| crate::JointVec::from(*q)).collect(), segment_s: t.segment_time_s })
        }
        None => random_task(&plan.robot, t, run_seed(plan.spec.experiment.seed, sim as u64))
            .map_err(|m| Error::invalid(&plan.file, "task", format!("simulation {sim}: {m}"))),
    }
}

/// One run of a plan: its trace and its `runs.csv` row.
pub struct OneRun {
    /// The recorded time series.
    pub trace: Trace,
    /// The row of `runs.csv`.
    pub row: RunRow,
    /// Wall time of the metrics computed from the trace \[ns\].
    pub metrics_ns: u64,
}

/// Simulation `sim` of the approach at index `approach` of `plan`: its task, the episode and
/// the metrics, as the runner, `trace` and the tests run it (one pipeline).
///
/// # Panics
/// If `approach` is not an index of `plan.approaches`.
pub fn run_one(plan: &Plan, sim: usize, approach: usize) -> Result<OneRun> {
    let a = &plan.approaches[approach];
    let task = task_for(plan, sim)?;
    // The episode guards the strategy's and the plant's code; anything else that panics (a
    // user's strategy in its construction of a stop, a model routine) ends this run alone:
    // `diverged`, with the panic's message, and the batch goes on.
    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let trace = run_episode(&plan.setup(), &task, a.strategy.as_ref());
        let clock = Instant::now();
        let metrics = run_metrics(&trace, &plan.robot, &plan.human, &plan.spec.metrics);
        (trace, metrics, clock.elapsed().as_nanos() as u64)
    }));
    let (trace, metrics, metrics_ns) = run.unwrap_or_else(|payload| {
        let cause = format!("the run panicked: {}", crate::sim::panic_message(&*payload));
        let trace = Trace::broken_at_start(plan.spec.plant.dt_s, cause);
        let metrics = run_metrics(&trace, &plan.robot, &plan.human, &plan.spec.metrics);
        (trace, metrics, 0)
    });
    let seed = run_seed(plan.spec.experiment.seed, sim as u64);
    let row = RunRow::new(sim, &a.name, &a.strategy_name, seed, &metrics);
    Ok(OneRun { trace, row, metrics_ns })
}

/// The (sim, approach index) pairs of a plan, in canonical order, restricted to a shard.
pub fn pairs(plan: &Plan, shard: Option<(usize, usize)>) -> Vec<(usize, usize)> {
    let n_app = plan.approaches.len();
    (0..plan.spec.experiment.simulations * n_app)
        .filter(|p| shard.is_none_or(|(k, n)| p % n == k - 1))
        .map(|p| (p / n_app, p % n_app))
        .collect()
}

/// Whether two manifests describe the same plan: everything but the provenance (git revision,
/// file path), which may differ between the sessions or shards of one batch.
pub fn same_plan(a: &str, b: &str) -> bool {
    let body = |t: &str| {
        toml::from_str::<toml::Table>(t).ok().map(|mut m| {
            m.remove("provenance");
            m
        })
    };
    matches!((body(a), body(b)), (Some(x), Some(y)) if x == y)
}

/// One results folder of a batch: a plan and where its rows go.
pub struct Job<'a> {
    /// The plan.
    pub plan: &'a Plan,
    /// Its results folder.
    pub out: F,
}

/// Checks the folder `out` against the options before anything is written: a folder with
/// results needs `--force`, or `--resume` with the same plan (`manifest`, written from
/// `source`, "experiment … than FILE" in the message).
fn check_folder(out: &F, manifest: &str, source: &str, opts: &RunOptions) -> Result<()> {
    if !out.holds_results() {
        return Ok(());
    }
    if opts.resume {
        let path = out.manifest();
        let found = std::fs::read_to_string(&path).map_err(Error::io(&path, "cannot read"))?;
        if !same_plan(&found, manifest) {
            return Err(Error::invalid(
                path,
                "experiment",
                format!("was written by a different {source}; --resume needs the same one"),
            ));
        }
        return Ok(());
    }
    if !opts.force {
        return Err(Error::invalid(
            out.dir(),
            "--out",
            "already holds results; allowed: a new folder, --force to overwrite it, or --resume to complete it"
                .to_string(),
        ));
    }
    Ok(())
}

/// Prepares a checked folder: with `resume` returns the rows already done, else clears them.
fn prepare_folder(out: &F, opts: &RunOptions) -> Result<Vec<RunRow>> {
    std::fs::create_dir_all(out.dir()).map_err(Error::io(out.dir(), "cannot create folder"))?;
    let mut done = Vec::new();
    for f in [F::RUNS, F::PARTIAL] {
        let path = out.file(f);
        if opts.resume && path.exists() {
            done.extend(read_runs_exact(&path, f == F::PARTIAL)?);
        } else if !opts.resume {
            let _ = std::fs::remove_file(&path);
        }
    }
    Ok(done)
}

/// Runs a plan into `opts.out`.
pub fn run_plan(plan: &Plan, opts: &RunOptions) -> Result<Outcome> {
    let _lock = F::new(&opts.out).lock()?;
    let jobs = [Job { plan, out: F::new(&opts.out) }];
    Ok(run_jobs(&jobs, opts)?.pop().expect("one job, one outcome"))
}

/// Runs every point of a sweep into `opts.out/points/<k>/`, after writing the sweep's
/// manifest to `opts.out`; the folder is locked throughout. With `--force`, point folders
/// beyond the grid (left by a larger sweep) are removed at the end.
pub fn run_sweep(sweep: &Sweep, opts: &RunOptions) -> Result<Vec<Outcome>> {
    let _lock = F::new(&opts.out).lock()?;
    let manifest = sweep.manifest();
    let top = F::new(&opts.out);
    let source = format!("sweep, experiment, robot, human or seed than {}", sweep.file.display());
    check_folder(&top, &manifest, &source, opts)?;
    let jobs: Vec<Job> = sweep.points.iter().map(|p| Job { plan: &p.plan, out: top.point(p.index) }).collect();
    write_atomic(&top.manifest(), manifest.as_bytes())?;
    let outcomes = run_jobs(&jobs, opts)?;
    if opts.force {
        remove_points_beyond(&opts.out, sweep.points.len())?;
    }
    Ok(outcomes)
}

/// Removes `dir/points/<k>` for every k ≥ `n`.
fn remove_points_beyond(dir: &Path, n: usize) -> Result<()> {
    let points = F::new(dir).points();
    let entries = std::fs::read_dir(&points).map_err(Error::io(&points, "cannot list"))?;
    for entry in entries.flatten() {
        let stale = entry.file_name().to_str().and_then(|k| k.parse::<usize>().ok()).is_some_and(|k| k >= n);
        if stale {
            std::fs::remove_dir_all(entry.path()).map_err(Error::io(&entry.path(), "cannot remove"))?;
        }
    }
    Ok(())
}

/// Runs every job's (simulation, approach) pairs on one pool: the triples (job, simulation,
/// approach) are numbered job by job in canonical order, and a shard K/N takes those whose
/// number is K − 1 modulo N. Every folder is checked before any is written. The caller holds
/// the lock of the folder that contains them.
pub fn run_jobs(jobs: &[Job], opts: &RunOptions) -> Result<Vec<Outcome>> {
    let start = Instant::now();
    let manifests: Vec<String> = jobs.iter().map(|j| j.plan.manifest()).collect();
    for (job, manifest) in jobs.iter().zip(&manifests) {
        let source = format!("experiment, robot, human or seed than {}", job.plan.file.display());
        check_folder(&job.out, manifest, &source, opts)?;
    }
    let mut done = Vec::with_capacity(jobs.len());
    let mut todo: Vec<(usize, usize, usize)> = Vec::new();
    let mut offset = 0;
    for (j, (job, manifest)) in jobs.iter().zip(&manifests).enumerate() {
        let rows = prepare_folder(&job.out, opts)?;
        write_atomic(&job.out.manifest(), manifest.as_bytes())?;
        // Rows go to the partial file as they finish; it is rewritten first with the rows kept.
        let mut text = runs_header() + "\n";
        for r in &rows {
            text.push_str(&r.to_line());
            text.push('\n');
        }
        let partial = job.out.partial();
        std::fs::write(&partial, text).map_err(Error::io(&partial, "cannot write"))?;
        let keys: HashSet<(usize, &str)> = rows.iter().map(|r| (r.sim, r.approach.as_str())).collect();
        let n_app = job.plan.approaches.len();
        for (sim, a) in pairs(job.plan, None) {
            let global = offset + sim * n_app + a;
            let in_shard = opts.shard.is_none_or(|(k, n)| global % n == k - 1);
            if in_shard && !keys.contains(&(sim, job.plan.approaches[a].name.as_str())) {
                todo.push((j, sim, a));
            }
        }
        offset += job.plan.spec.experiment.simulations * n_app;
        done.push(rows);
    }

    // One append at a time; files are opened per row so that a sweep of many points holds
    // no descriptor per point.
    let sink = Mutex::new(());
    let progress = Progress::new(todo.len());
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::invalid(&opts.out, "--threads", e.to_string()))?;
    let results: Vec<Result<(usize, RunRow, RunTiming)>> = pool.install(|| {
        todo.par_iter()
            .map(|&(j, sim, a)| {
                let plan = jobs[j].plan;
                let approach = &plan.approaches[a];
                let clock = Instant::now();
                let one = run_one(plan, sim, a)?;
                let (trace, row) = (&one.trace, one.row);
                let timing = RunTiming {
                    approach: approach.name.clone(),
                    strategy: approach.strategy_name.clone(),
                    simulated_s: trace.t.len() as f64 * trace.dt,
                    wall_s: clock.elapsed().as_secs_f64(),
                    decisions_ns: trace.ticks.iter().filter(|t| t.decision.is_some()).map(|t| t.decision_ns).collect(),
                    sim,
                    point: plan.point.as_ref().map(|p| p.index),
                    stages: trace.stage_ns,
                    metrics_ns: one.metrics_ns,
                    diverged_at: trace.diverged_at,
                    lost_tracking: lost_tracking(trace),
                    fault: trace.fault,
                };
                let partial = jobs[j].out.partial();
                {
                    let _guard = sink.lock().expect("no writer panics while holding the lock");
                    std::fs::OpenOptions::new()
                        .append(true)
                        .open(&partial)
                        .and_then(|mut f| writeln!(f, "{}", row.to_line()))
                        .map_err(Error::io(&partial, "cannot append"))?;
                }
                let point = plan.point.as_ref().map_or(String::new(), |p| format!("point {} ", p.index));
                progress.tick(&format!("{point}sim {sim} approach {}", approach.name));
                Ok((j, row, timing))
            })
            .collect()
    });
    progress.finish();
    let mut outcomes: Vec<Outcome> =
        done.into_iter().map(|rows| Outcome { rows, timing: Vec::new(), wall_s: 0.0 }).collect();
    for r in results {
        let (j, row, t) = r?;
        outcomes[j].rows.push(row);
        outcomes[j].timing.push(t);
    }
    let wall_s = start.elapsed().as_secs_f64();
    for (job, outcome) in jobs.iter().zip(&mut outcomes) {
        let order: Vec<String> = job.plan.approaches.iter().map(|a| a.name.clone()).collect();
        let text = runs_text(&mut outcome.rows, &order);
        write_atomic(&job.out.runs(), text.as_bytes())?;
        let partial = job.out.partial();
        std::fs::remove_file(&partial).map_err(Error::io(&partial, "cannot remove"))?;
        outcome.wall_s = wall_s;
    }
    Ok(outcomes)
}

/// A progress bar on a terminal, plain lines (every 10 %) otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    total: usize,
    done: std::sync::atomic::AtomicUsize,
}

impl Progress {
    fn new(total: usize) -> Self {
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(total as u64);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{elapsed_precise} [{bar:40}] {pos}/{len} runs, eta {eta} {msg}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            b
        });
        Progress { bar, total, done: 0.into() }
    }

    fn tick(&self, msg: &str) {
        let n = self.done.fetch_add(1, std::sync::atomic::Ordering::SeqCst) + 1;
        match &self.bar {
            Some(b) => {
                b.set_message(msg.to_string());
                b.inc(1);
            }
            None => {
                let step = (self.total / 10).max(1);
                if n % step == 0 || n == self.total {
                    eprintln!("progress: {n}/{} runs", self.total);
                }
            }
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::same_plan;

    const MANIFEST: &str = "[provenance]\nexperiment_file = \"a.toml\"\ngit_revision = \"1111\"\nseed = 1\n\n\
                            [experiment.experiment]\nname = \"x\"\nseed = 1\n\n[experiment.plant]\ndt_s = 0.001\n";

    #[test]
    fn same_plan_ignores_provenance_only() {
        let other_checkout = MANIFEST.replace("1111", "2222").replace("a.toml", "/elsewhere/a.toml");
        assert!(same_plan(MANIFEST, &other_checkout), "another git revision or path is the same plan");
        assert!(!same_plan(MANIFEST, &MANIFEST.replace("dt_s = 0.001", "dt_s = 0.002")));
        assert!(!same_plan(MANIFEST, &MANIFEST.replace("name = \"x\"", "name = \"y\"")));
        assert!(!same_plan(MANIFEST, "not toml ["), "an unreadable manifest is never the same plan");
    }
}
