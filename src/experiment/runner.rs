//! The parallel runner: every (simulation, approach) pair of a plan on a rayon pool, rows
//! appended as runs finish (an interrupted batch keeps them), the final `runs.csv` sorted and
//! byte-identical for any thread count, shard split or resumption.

use std::collections::HashSet;
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use rayon::prelude::*;

use super::plan::Plan;
use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::metrics::run_metrics;
use crate::report::csv::{read_runs, runs_header, runs_text, RunRow};
use crate::rng::run_seed;
use crate::sim::run_episode;
use crate::trajectory::{random_task, Task};

/// Files a results folder holds.
pub const RUNS: &str = "runs.csv";
/// Rows appended while a batch runs.
pub const PARTIAL: &str = "runs.partial.csv";
/// The resolved plan.
pub const MANIFEST: &str = "manifest.toml";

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
    /// Time \[s\] at which the run diverged, if it did.
    pub diverged_at: Option<f64>,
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

/// The task of simulation `sim`: explicit, or random from (master seed, sim).
pub fn task_for(plan: &Plan, sim: usize) -> Result<Task> {
    let t = &plan.spec.task;
    match &t.explicit_rad {
        Some(w) => {
            Ok(Task { waypoints: w.iter().map(|q| crate::JointVec::from(*q)).collect(), segment_s: t.segment_time_s })
        }
        None => random_task(&plan.robot, t, run_seed(plan.spec.experiment.seed, sim as u64))
            .map_err(|m| Error::invalid(&plan.file, "task", format!("simulation {sim}: {m}"))),
    }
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
    let body = |t: &str| t.split_once("[experiment]").map_or(t.to_string(), |(_, rest)| rest.to_string());
    body(a) == body(b)
}

/// Prepares `out`: refuses to overwrite without `force`; with `resume` checks that the folder
/// belongs to the same plan and returns the rows already done.
fn prepare(plan: &Plan, opts: &RunOptions, manifest: &str) -> Result<Vec<RunRow>> {
    let out = &opts.out;
    let existing = [RUNS, PARTIAL, MANIFEST].iter().any(|f| out.join(f).exists());
    if existing && opts.resume {
        let found =
            std::fs::read_to_string(out.join(MANIFEST)).map_err(Error::io(&out.join(MANIFEST), "cannot read"))?;
        if !same_plan(&found, manifest) {
            return Err(Error::invalid(
                out.join(MANIFEST),
                "experiment",
                format!(
                    "was written by a different experiment, robot, human or seed than {}; --resume needs the same one",
                    plan.file.display()
                ),
            ));
        }
        let mut done = Vec::new();
        for f in [RUNS, PARTIAL] {
            let path = out.join(f);
            if path.exists() {
                done.extend(read_runs(&path, f == PARTIAL)?);
            }
        }
        return Ok(done);
    }
    if existing && !opts.force {
        return Err(Error::invalid(
            out,
            "--out",
            "already holds results; allowed: a new folder, --force to overwrite it, or --resume to complete it"
                .to_string(),
        ));
    }
    std::fs::create_dir_all(out).map_err(Error::io(out, "cannot create folder"))?;
    for f in [RUNS, PARTIAL] {
        let _ = std::fs::remove_file(out.join(f));
    }
    Ok(Vec::new())
}

/// Runs a plan into `opts.out`.
pub fn run_plan(plan: &Plan, opts: &RunOptions) -> Result<Outcome> {
    let start = Instant::now();
    let manifest = plan.manifest();
    let done = prepare(plan, opts, &manifest)?;
    write_atomic(&opts.out.join(MANIFEST), manifest.as_bytes())?;
    let done_keys: HashSet<(usize, String)> = done.iter().map(|r| (r.sim, r.approach.clone())).collect();
    let todo: Vec<(usize, usize)> = pairs(plan, opts.shard)
        .into_iter()
        .filter(|(s, a)| !done_keys.contains(&(*s, plan.approaches[*a].name.clone())))
        .collect();

    // Rows go to the partial file as they finish; it is rewritten first with the rows kept.
    let partial_path = opts.out.join(PARTIAL);
    let mut text = runs_header() + "\n";
    for r in &done {
        text.push_str(&r.to_line());
        text.push('\n');
    }
    std::fs::write(&partial_path, text).map_err(Error::io(&partial_path, "cannot write"))?;
    let file = std::fs::OpenOptions::new()
        .append(true)
        .open(&partial_path)
        .map_err(Error::io(&partial_path, "cannot open"))?;
    let sink = Mutex::new(file);
    let progress = Progress::new(todo.len());

    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::invalid(&opts.out, "--threads", e.to_string()))?;
    let setup = plan.setup();
    let results: Vec<Result<(RunRow, RunTiming)>> = pool.install(|| {
        todo.par_iter()
            .map(|&(sim, a)| {
                let approach = &plan.approaches[a];
                let task = task_for(plan, sim)?;
                let clock = Instant::now();
                let trace = run_episode(&setup, &task, approach.strategy.as_ref());
                let metrics = run_metrics(&trace, &plan.robot, &plan.human);
                let seed = run_seed(plan.spec.experiment.seed, sim as u64);
                let row = RunRow::new(sim, &approach.name, &approach.strategy_name, seed, &metrics);
                let timing = RunTiming {
                    approach: approach.name.clone(),
                    strategy: approach.strategy_name.clone(),
                    simulated_s: trace.t.len() as f64 * trace.dt,
                    wall_s: clock.elapsed().as_secs_f64(),
                    decisions_ns: trace.ticks.iter().filter(|t| t.decision.is_some()).map(|t| t.decision_ns).collect(),
                    sim,
                    diverged_at: trace.diverged_at,
                };
                {
                    let mut f = sink.lock().expect("no writer panics while holding the lock");
                    writeln!(f, "{}", row.to_line())
                        .and_then(|_| f.flush())
                        .map_err(Error::io(&partial_path, "cannot append"))?;
                }
                progress.tick(&format!("sim {sim} approach {}", approach.name));
                Ok((row, timing))
            })
            .collect()
    });
    progress.finish();
    let mut rows = done;
    let mut timing = Vec::new();
    for r in results {
        let (row, t) = r?;
        rows.push(row);
        timing.push(t);
    }
    let order: Vec<String> = plan.approaches.iter().map(|a| a.name.clone()).collect();
    let text = runs_text(&mut rows, &order);
    write_atomic(&opts.out.join(RUNS), text.as_bytes())?;
    std::fs::remove_file(&partial_path).map_err(Error::io(&partial_path, "cannot remove"))?;
    Ok(Outcome { rows, timing, wall_s: start.elapsed().as_secs_f64() })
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
