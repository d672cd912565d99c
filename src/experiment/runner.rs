//! The parallel runner: every (simulation, approach) pair of a plan on a rayon pool, rows
//! appended as runs finish (an interrupted batch keeps them), the final `runs.csv` sorted and
//! byte-identical for any thread count, shard split or resumption.

use std::collections::HashSet;
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use super::plan::Plan;
use super::sweep::Sweep;
use super::timing::{BatchTiming, RunRecord};
use crate::error::{Error, Result};
use crate::folder::ResultsFolder as F;
use crate::io::write_atomic;
use crate::metrics::run_metrics;
use crate::report::csv::{read_runs_exact, rows_text, run_order, runs_header, RunRow};
use crate::rng::run_seed;
use crate::sim::{run_episode, Trace};
use crate::trajectory::{random_task, Task};

/// How a batch runs: `safezones run`'s choices. Built with [`RunOptions::new`] and the
/// setters (`RunOptions::new(out).threads(Some(2)).force(true)`); the struct is
/// `#[non_exhaustive]`, so options added later break no caller.
#[derive(Debug, Clone)]
#[non_exhaustive]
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
    /// A caller's hold on the batch (a Python session's Ctrl-C and progress bar): when given,
    /// the runner reports progress through it instead of printing, and stops when it is
    /// cancelled.
    pub control: Option<Arc<BatchControl>>,
}

impl RunOptions {
    /// Every run of the experiment into `out`, on all cores; `out` must hold no results.
    pub fn new(out: impl Into<PathBuf>) -> Self {
        RunOptions { out: out.into(), threads: None, shard: None, resume: false, force: false, control: None }
    }

    /// Worker threads (None: all cores).
    pub fn threads(mut self, threads: Option<usize>) -> Self {
        self.threads = threads;
        self
    }

    /// Runs only shard (k, n), 1-based.
    pub fn shard(mut self, shard: Option<(usize, usize)>) -> Self {
        self.shard = shard;
        self
    }

    /// Completes an interrupted batch in the folder.
    pub fn resume(mut self, resume: bool) -> Self {
        self.resume = resume;
        self
    }

    /// Overwrites a folder that holds results.
    pub fn force(mut self, force: bool) -> Self {
        self.force = force;
        self
    }

    /// Watches and may stop the batch through `control`.
    pub fn control(mut self, control: Arc<BatchControl>) -> Self {
        self.control = Some(control);
        self
    }
}

/// A batch watched and stopped from another thread. Cancelled, the workers take no further
/// run and the runs in flight are *interrupted*: their rows are dropped (a resumed batch runs
/// them again, to the same bytes), the finished rows stay in each folder's `runs.partial.csv`
/// and the batch ends with [`Error::Interrupted`].
#[derive(Debug, Default)]
pub struct BatchControl {
    cancelled: AtomicBool,
    done: AtomicUsize,
    total: AtomicUsize,
}

impl BatchControl {
    /// A control for one batch.
    pub fn new() -> Self {
        Self::default()
    }

    /// Stops the batch: no run starts after this, and the runs in flight are dropped.
    pub fn cancel(&self) {
        self.cancelled.store(true, Ordering::SeqCst);
    }

    /// Whether [`Self::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.cancelled.load(Ordering::SeqCst)
    }

    /// (runs finished, runs this batch has to do); the total is 0 until the batch starts.
    pub fn progress(&self) -> (usize, usize) {
        (self.done.load(Ordering::SeqCst), self.total.load(Ordering::SeqCst))
    }

    /// Counts `total` runs to do (a batch of several folders calls it once).
    pub fn start(&self, total: usize) {
        self.total.store(total, Ordering::SeqCst);
    }

    /// Counts one finished run.
    pub fn finished_one(&self) {
        self.done.fetch_add(1, Ordering::SeqCst);
    }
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

/// What a batch produced: how many rows its folders hold, what its runs took (in memory that
/// does not grow with the batch) and its wall time.
pub struct Outcome {
    /// Rows written to each job's `runs.csv`, in job order.
    pub rows: Vec<usize>,
    /// Timing of the runs done by this invocation.
    pub timing: BatchTiming,
    /// Wall time of this invocation \[s\].
    pub wall_s: f64,
}

/// The task of simulation `sim`: pinned to it, explicit, or random from (master seed, sim).
pub fn task_for(plan: &Plan, sim: usize) -> Result<Task> {
    let t = &plan.spec.task;
    let pinned = t.pinned.iter().find(|p| p.sim == sim).map(|p| &p.explicit_rad);
    match pinned.or(t.explicit_rad.as_ref()) {
        Some(w) => Ok(Task {
            waypoints: w.iter().map(|q| crate::robot::RobotModel::joint_vec(q)).collect(),
            segment_s: t.segment_time_s,
        }),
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
    let seed = run_seed(plan.spec.experiment.seed, sim as u64);
    let run = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let setup = crate::sim::EpisodeSetup { perception_seed: seed, ..plan.setup() };
        // A strategy that keeps state between ticks gives a fresh instance for each run.
        let fresh = a.strategy.for_run();
        let trace = run_episode(&setup, &task, fresh.as_deref().unwrap_or(a.strategy.as_ref()));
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
    // A killed batch leaves its temporary sorted runs.csv behind; the lock is held, so it is stale.
    crate::io::remove_stale_temporaries(out.dir())?;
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
    run_jobs(&jobs, opts)
}

/// Runs every point of a sweep into `opts.out/points/<k>/`, after writing the sweep's
/// manifest to `opts.out`; the folder is locked throughout. With `--force`, point folders
/// beyond the grid (left by a larger sweep) are removed at the end.
pub fn run_sweep(sweep: &Sweep, opts: &RunOptions) -> Result<Outcome> {
    let _lock = F::new(&opts.out).lock()?;
    // What a killed sweep was writing at the top (sweep.csv, figures): stale under the lock.
    crate::io::remove_stale_temporaries(&opts.out)?;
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
///
/// Memory does not grow with the batch: workers take the triples in order from a shared
/// counter, each finished row is appended to its folder's `runs.partial.csv` (what `--resume`
/// reads) and, through a small reorder buffer, to its sorted `runs.csv` (written to a temporary
/// file and renamed when the folder is complete), and the runs' timing is aggregated
/// ([`BatchTiming`]) instead of kept.
pub fn run_jobs(jobs: &[Job], opts: &RunOptions) -> Result<Outcome> {
    let start = Instant::now();
    let manifests: Vec<String> = jobs.iter().map(|j| j.plan.manifest()).collect();
    for (job, manifest) in jobs.iter().zip(&manifests) {
        let source = format!("experiment, robot, human or seed than {}", job.plan.file.display());
        check_folder(&job.out, manifest, &source, opts)?;
    }
    let mut sinks = Vec::with_capacity(jobs.len());
    let mut todo: Vec<(usize, usize, usize)> = Vec::new();
    let mut offset = 0;
    for (j, (job, manifest)) in jobs.iter().zip(&manifests).enumerate() {
        let kept = prepare_folder(&job.out, opts)?;
        write_atomic(&job.out.manifest(), manifest.as_bytes())?;
        let n_app = job.plan.approaches.len();
        let keys: HashSet<(usize, &str)> = kept.iter().map(|r| (r.sim, r.approach.as_str())).collect();
        let mut mine = Vec::new();
        for (sim, a) in pairs(job.plan, None) {
            let global = offset + sim * n_app + a;
            let in_shard = opts.shard.is_none_or(|(k, n)| global % n == k - 1);
            if in_shard && !keys.contains(&(sim, job.plan.approaches[a].name.as_str())) {
                todo.push((j, sim, a));
                mine.push((sim, job.plan.approaches[a].name.clone()));
            }
        }
        offset += job.plan.spec.experiment.simulations * n_app;
        sinks.push(Mutex::new(RowSink::open(&job.out, job.plan, kept, mine)?));
    }

    let control = opts.control.clone();
    if let Some(c) = &control {
        c.start(todo.len());
    }
    let cancelled = || control.as_ref().is_some_and(|c| c.is_cancelled());
    let progress = Progress::new(if control.is_some() { None } else { Some(todo.len()) });
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::invalid(&opts.out, "--threads", e.to_string()))?;
    let next = AtomicUsize::new(0);
    let failed: Mutex<Option<Error>> = Mutex::new(None);
    let timing = Mutex::new(BatchTiming::default());
    pool.broadcast(|_| loop {
        let i = next.fetch_add(1, Ordering::SeqCst);
        if i >= todo.len() || failed.lock().expect("no panic holds it").is_some() || cancelled() {
            return;
        }
        let (j, sim, a) = todo[i];
        let plan = jobs[j].plan;
        let approach = &plan.approaches[a];
        let clock = Instant::now();
        let done = run_one(plan, sim, a).and_then(|one| {
            if cancelled() {
                // In flight when the batch was stopped: interrupted, its row dropped.
                return Ok(false);
            }
            timing.lock().expect("no panic holds it").add(RunRecord {
                approach: &approach.name,
                strategy: &approach.strategy_name,
                point: plan.point.as_ref().map(|p| p.index),
                sim,
                trace: &one.trace,
                wall_s: clock.elapsed().as_secs_f64(),
                metrics_ns: one.metrics_ns,
            });
            sinks[j].lock().expect("no panic holds it").push(one.row).map(|()| true)
        });
        match done {
            Err(e) => {
                failed.lock().expect("no panic holds it").get_or_insert(e);
                return;
            }
            Ok(false) => return,
            Ok(true) => {}
        }
        if let Some(c) = &control {
            c.finished_one();
        }
        let point = plan.point.as_ref().map_or(String::new(), |p| format!("point {} ", p.index));
        progress.tick(&format!("{point}sim {sim} approach {}", approach.name));
    });
    progress.finish();
    if let Some(e) = failed.into_inner().expect("no panic holds it") {
        return Err(e);
    }
    if cancelled() {
        let mut finished = 0;
        for sink in sinks {
            finished += sink.into_inner().expect("no panic holds it").abandon();
        }
        return Err(Error::Interrupted { file: opts.out.clone(), finished });
    }
    let mut rows = Vec::with_capacity(sinks.len());
    for sink in sinks {
        rows.push(sink.into_inner().expect("no panic holds it").finish()?);
    }
    Ok(Outcome { rows, timing: timing.into_inner().expect("no panic holds it"), wall_s: start.elapsed().as_secs_f64() })
}

/// Where one folder's rows go as runs finish: appended to `runs.partial.csv` in the order they
/// finish, and in `runs.csv`'s order to its temporary file as soon as every row before them is
/// there (rows kept from an interrupted batch are merged in their place).
struct RowSink {
    partial: PathBuf,
    sorted: std::io::BufWriter<std::fs::File>,
    sorted_tmp: PathBuf,
    runs: PathBuf,
    /// Every row of the folder by its place in `runs.csv`'s order: kept rows are `Some` from the
    /// start, new ones when they finish.
    slots: Vec<Option<String>>,
    /// The place of each (sim, approach) still to come.
    place: std::collections::HashMap<(usize, String), usize>,
    /// Rows written to the sorted file so far.
    written: usize,
}

impl RowSink {
    fn open(out: &F, plan: &Plan, kept: Vec<RunRow>, new: Vec<(usize, String)>) -> Result<RowSink> {
        // The partial file is rewritten first with the rows kept.
        let partial = out.partial();
        std::fs::write(&partial, rows_text(&kept)).map_err(Error::io(&partial, "cannot write"))?;
        // Every row of the folder, kept and to come, in runs.csv's order.
        let order: Vec<&str> = plan.approaches.iter().map(|a| a.name.as_str()).collect();
        let mut all: Vec<(usize, String, Option<String>)> =
            kept.iter().map(|r| (r.sim, r.approach.clone(), Some(r.to_line()))).collect();
        all.extend(new.into_iter().map(|(sim, a)| (sim, a, None)));
        all.sort_by(|x, y| run_order(x.0, &x.1, &order).cmp(&run_order(y.0, &y.1, &order)));
        let place =
            all.iter().enumerate().filter(|(_, x)| x.2.is_none()).map(|(i, x)| ((x.0, x.1.clone()), i)).collect();
        let slots = all.into_iter().map(|x| x.2).collect();
        let runs = out.runs();
        let sorted_tmp = crate::io::temporary_sibling(&runs, "");
        let file = std::fs::File::create(&sorted_tmp).map_err(Error::io(&sorted_tmp, "cannot create"))?;
        let mut sink =
            RowSink { partial, sorted: std::io::BufWriter::new(file), sorted_tmp, runs, slots, place, written: 0 };
        let header = runs_header() + "\n";
        sink.sorted.write_all(header.as_bytes()).map_err(Error::io(&sink.sorted_tmp, "cannot write"))?;
        sink.flush_ready()?;
        Ok(sink)
    }

    /// Appends a finished row to the partial file, puts it in its place and writes every row
    /// that is now next in order.
    fn push(&mut self, row: RunRow) -> Result<()> {
        let line = row.to_line();
        // Opened per row, so that a sweep of many points holds no descriptor per point.
        std::fs::OpenOptions::new()
            .append(true)
            .open(&self.partial)
            .and_then(|mut f| writeln!(f, "{line}"))
            .map_err(Error::io(&self.partial, "cannot append"))?;
        let at = self.place.remove(&(row.sim, row.approach)).expect("a row the folder expects, once");
        self.slots[at] = Some(line);
        self.flush_ready()
    }

    fn flush_ready(&mut self) -> Result<()> {
        while let Some(line) = self.slots.get_mut(self.written).and_then(Option::take) {
            writeln!(self.sorted, "{line}").map_err(Error::io(&self.sorted_tmp, "cannot write"))?;
            self.written += 1;
        }
        Ok(())
    }

    /// Leaves an interrupted folder as a killed batch leaves it: `runs.partial.csv` with every
    /// finished row (what a resumed batch reads), no `runs.csv`; returns the rows finished.
    fn abandon(self) -> usize {
        let finished = self.slots.iter().filter(|s| s.is_some()).count() + self.written;
        drop(self.sorted);
        let _ = std::fs::remove_file(&self.sorted_tmp);
        finished
    }

    /// Renames the complete sorted file to `runs.csv` and removes the partial file; returns the
    /// rows written.
    fn finish(mut self) -> Result<usize> {
        assert_eq!(self.written, self.slots.len(), "every row of the folder was written");
        self.sorted.flush().map_err(Error::io(&self.sorted_tmp, "cannot write"))?;
        self.sorted.get_ref().sync_all().map_err(Error::io(&self.sorted_tmp, "cannot sync"))?;
        crate::io::rename_into_place(&self.sorted_tmp, &self.runs)?;
        std::fs::remove_file(&self.partial).map_err(Error::io(&self.partial, "cannot remove"))?;
        Ok(self.written)
    }
}

/// A progress bar on a terminal, plain lines (every 10 %) otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    total: usize,
    done: std::sync::atomic::AtomicUsize,
    silent: bool,
}

impl Progress {
    /// `None`: silent (the caller reports progress).
    fn new(total: Option<usize>) -> Self {
        let Some(total) = total else {
            return Progress { bar: None, total: 0, done: 0.into(), silent: true };
        };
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
        Progress { bar, total, done: 0.into(), silent: false }
    }

    fn tick(&self, msg: &str) {
        if self.silent {
            return;
        }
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
