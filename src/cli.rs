//! The `safezones` command line. `main.rs` only parses and maps errors to exit codes:
//! 0 success, 1 a check failed, 2 a usage or input error.

use crate::report::replay::ReplayRun;
use std::io::Write;
use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

use crate::error::{Error, Result};
use crate::experiment::outputs::{write_reports, write_sweep_reports, write_timing};
use crate::experiment::runner::run_sweep;
use crate::experiment::sweep::{Experiment, Sweep};
use crate::experiment::{run_plan, Plan, RunOptions};
use crate::math::{JointVec, N_JOINTS};
use crate::robot::{forward_kinematics, friction_torque, gravity_vector, inverse_dynamics, RneaData, RobotModel};

/// Command-line arguments.
#[derive(Debug, Parser)]
#[command(
    name = "safezones",
    version,
    about = "Benchmark harness for dynamic safety zones in human-robot collaboration"
)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Run every (simulation, approach) pair of an experiment and write runs.csv, summary.csv,
    /// table2.md, fig10.png, fig11.png, timing.csv and manifest.toml; for a sweep, every point
    /// into points/K/ and sweep.csv with its figures at the top.
    Run {
        /// Experiment file (TOML).
        experiment: PathBuf,
        /// Results folder [default: runs/NAME, NAME from the experiment file; an earlier run
        /// there is moved to runs/NAME.previous].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Worker threads [default: all cores].
        #[arg(long)]
        threads: Option<usize>,
        /// Override the number of simulations.
        #[arg(long)]
        simulations: Option<usize>,
        /// Run only shard K of N (1-based), e.g. 2/4; merge the shards with `merge`.
        #[arg(long, value_parser = parse_shard)]
        shard: Option<(usize, usize)>,
        /// Complete an interrupted batch in the results folder.
        #[arg(long, conflicts_with = "force")]
        resume: bool,
        /// Overwrite an existing results folder.
        #[arg(long)]
        force: bool,
    },
    /// Regenerate summary.csv, table2.md and the plots of a results folder from its runs.csv
    /// (for a sweep: every point's summary, sweep.csv and the sweep figures).
    Report {
        /// Results folder.
        dir: PathBuf,
    },
    /// Merge shard folders of one experiment into one results folder.
    Merge {
        /// Shard folders.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Merged results folder.
        #[arg(long)]
        out: PathBuf,
        /// Overwrite an existing results folder.
        #[arg(long)]
        force: bool,
    },
    /// Simulate one run of an experiment and write its time series (trace.csv) and plots in the
    /// style of the paper's Fig. 6-9.
    Trace {
        /// Experiment file (TOML).
        experiment: PathBuf,
        /// Simulation index.
        #[arg(long)]
        sim: usize,
        /// Approach name (as in the experiment file), or several separated by commas: each is
        /// traced into a subfolder named after it, and --html/--gif show them side by side.
        #[arg(long)]
        approach: String,
        /// Sweep point (for an experiment file with a `[sweep]` table).
        #[arg(long)]
        point: Option<usize>,
        /// Output folder [default: results/NAME/trace-simI-APPROACH (APPROACH: the names joined
        /// by +), or results/NAME/points/K/trace-simI-APPROACH for a sweep point].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Also write replay.html: a self-contained page that plays the run(s) in a browser.
        #[arg(long)]
        html: bool,
        /// Also write replay.gif: the same views as an animated GIF.
        #[arg(long)]
        gif: bool,
    },
    /// Write the replay of a folder written by `trace` (replay.html by default) from its
    /// trace.csv files, without simulating again.
    View {
        /// Trace folder (with trace.toml and trace.csv).
        dir: PathBuf,
        /// Write replay.html (the default when neither is given).
        #[arg(long)]
        html: bool,
        /// Write replay.gif.
        #[arg(long)]
        gif: bool,
    },
    /// Compare a results folder with a regression baseline; exit 1 on a regression.
    Check {
        /// Results folder (with runs.csv).
        dir: PathBuf,
        /// Baseline file (TOML).
        #[arg(long)]
        baseline: PathBuf,
        /// Create or update the baseline from the folder first (tolerances kept or defaulted).
        #[arg(long)]
        write_baseline: bool,
    },
    /// Write a Slurm job array (one `run --shard K/N` per task) and a merge job depending on it;
    /// with --submit, submit both.
    Sbatch {
        /// Experiment file (TOML).
        experiment: PathBuf,
        /// Number of shards (array tasks).
        #[arg(long)]
        shards: usize,
        /// Final results folder [default: runs/NAME]; shards go to its shards/.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Slurm partition [default: the cluster's default].
        #[arg(long)]
        partition: Option<String>,
        /// Time limit per task.
        #[arg(long, default_value = "01:00:00")]
        time: String,
        /// CPUs per array task.
        #[arg(long, default_value_t = 2)]
        cpus_per_task: usize,
        /// Submit with sbatch and print the job ids.
        #[arg(long)]
        submit: bool,
    },
    /// List the registered stopping strategies and their parameters.
    Strategies,
    /// Check an experiment file and print the resolved plan (for a sweep: its grid).
    Validate {
        /// Experiment file (TOML).
        experiment: PathBuf,
    },
    /// Evaluate a robot description numerically: eq. (8) torques, gravity, friction and the
    /// flange position for every state of a CSV file.
    Dynamics {
        /// Robot description (TOML).
        #[arg(long, default_value = "robots/panda.toml")]
        robot: PathBuf,
        /// Input CSV with a header row and columns q1..q7, dq1..dq7, ddq1..ddq7 (rad, rad/s, rad/s²).
        #[arg(long)]
        input: PathBuf,
        /// Output CSV (stdout when absent).
        #[arg(long)]
        output: Option<PathBuf>,
    },
    /// Describe a human file: lap timing and speed bound; optionally draw its top view.
    Human {
        /// Human description (TOML).
        #[arg(long, default_value = "humans/operator-p95.toml")]
        human: PathBuf,
        /// Robot description (its reach is the workspace radius drawn).
        #[arg(long, default_value = "robots/panda.toml")]
        robot: PathBuf,
        /// Write a top-view PNG here.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
}

/// Runs a parsed command line; `Ok(false)` when a check failed (exit code 1).
pub fn run(cli: Cli) -> Result<bool> {
    if let Command::Check { dir, baseline, write_baseline } = &cli.command {
        return crate::check::check_command(dir, baseline, *write_baseline);
    }
    run_other(cli).map(|_| true)
}

fn run_other(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Check { .. } => unreachable!("handled by run"),
        Command::Run { experiment, out, threads, simulations, shard, resume, force } => {
            run_command(&experiment, out, threads, simulations, shard, resume, force)
        }
        Command::Report { dir } => report_command(&dir),
        Command::Merge { shards, out, force } => {
            let runs = crate::experiment::merge::merge(&shards, &out, force)?;
            println!("merged {runs} runs from {} shards into {}", shards.len(), out.display());
            Ok(())
        }
        Command::View { dir, html, gif } => view_command(&dir, Replay { html, gif }),
        Command::Trace { experiment, sim, approach, point, out, html, gif } => {
            trace_command(&experiment, sim, &approach, point, out, Replay { html, gif })
        }
        Command::Sbatch { experiment, shards, out, partition, time, cpus_per_task, submit } => {
            let name = Experiment::load(&experiment)?.name().to_string();
            let out = out.unwrap_or_else(|| Path::new(DEFAULT_RUNS).join(&name));
            let opts = crate::experiment::slurm::SbatchOptions {
                experiment,
                name,
                shards,
                out,
                partition,
                time,
                cpus_per_task,
            };
            let (array, merge) = crate::experiment::slurm::write_scripts(&opts)?;
            if submit {
                let (a, m) = crate::experiment::slurm::submit(&array, &merge)?;
                println!("submitted array job {a} ({shards} shards) and merge job {m} (afterok:{a})");
            } else {
                println!("wrote {} and {}", array.display(), merge.display());
                println!(
                    "submit with:
  a=$(sbatch --parsable {})
  sbatch --dependency=afterok:$a {}",
                    array.display(),
                    merge.display()
                );
            }
            Ok(())
        }
        Command::Strategies => {
            strategies_command();
            Ok(())
        }
        Command::Validate { experiment } => {
            match Experiment::load(&experiment)? {
                Experiment::Single(plan) => print!("{}", plan.manifest()),
                Experiment::Sweep(sweep) => print!("{}", grid_text(&sweep)),
            }
            eprintln!("{}: valid", experiment.display());
            Ok(())
        }
        Command::Dynamics { robot, input, output } => dynamics_command(&robot, &input, output.as_deref()),
        Command::Human { human, robot, plot } => human_command(&human, &robot, plot.as_deref()),
    }
}

/// One input row of `safezones dynamics`.
struct StateRow {
    q: JointVec,
    dq: JointVec,
    ddq: JointVec,
}

fn read_states(path: &Path) -> Result<Vec<StateRow>> {
    let parse_err = |message: String| Error::Parse { file: path.to_path_buf(), message };
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| parse_err(format!("cannot read: {e}")))?;
    let headers = reader.headers().map_err(|e| parse_err(format!("line 1: {e}")))?.clone();
    let mut columns = [[0usize; N_JOINTS]; 3];
    for (g, prefix) in ["q", "dq", "ddq"].iter().enumerate() {
        for j in 0..N_JOINTS {
            let name = format!("{prefix}{}", j + 1);
            columns[g][j] = headers.iter().position(|h| h == name).ok_or_else(|| {
                parse_err(format!("line 1: missing column `{name}`; the header must name q1..q7, dq1..dq7, ddq1..ddq7"))
            })?;
        }
    }
    let mut rows = Vec::new();
    for (k, record) in reader.records().enumerate() {
        let line = k + 2;
        let record = record.map_err(|e| parse_err(format!("line {line}: {e}")))?;
        if record.len() != headers.len() {
            return Err(parse_err(format!("line {line}: {} fields, the header has {}", record.len(), headers.len())));
        }
        let mut groups = [JointVec::zeros(); 3];
        for g in 0..3 {
            for j in 0..N_JOINTS {
                let col = columns[g][j];
                let cell = &record[col];
                groups[g][j] = cell.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| {
                    parse_err(format!("line {line}: column `{}`: `{cell}` is not a finite number", &headers[col]))
                })?;
            }
        }
        rows.push(StateRow { q: groups[0], dq: groups[1], ddq: groups[2] });
    }
    Ok(rows)
}

fn dynamics_command(robot: &Path, input: &Path, output: Option<&Path>) -> Result<()> {
    let model = RobotModel::from_file(robot)?;
    let rows = read_states(input)?;
    let mut text = String::new();
    let names = ["tau", "g", "friction"];
    let mut header: Vec<String> = names.iter().flat_map(|n| (1..=N_JOINTS).map(move |j| format!("{n}{j}"))).collect();
    header.extend(["flange_x", "flange_y", "flange_z"].map(String::from));
    text.push_str(&header.join(","));
    text.push('\n');
    let mut data = RneaData::default();
    for row in &rows {
        let tau = inverse_dynamics(&model, &mut data, &row.q, &row.dq, &row.ddq);
        let g = gravity_vector(&model, &mut data, &row.q);
        let f = friction_torque(&model, &row.dq);
        let p = forward_kinematics(&model, &row.q).flange_position();
        let cells: Vec<String> =
            tau.iter().chain(g.iter()).chain(f.iter()).chain(p.iter()).map(|v| format!("{v:e}")).collect();
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    match output {
        Some(path) => crate::io::write_atomic(path, text.as_bytes()),
        None => std::io::stdout().write_all(text.as_bytes()).map_err(|source| Error::Io {
            file: PathBuf::from("<stdout>"),
            action: "cannot write",
            source,
        }),
    }
}

fn human_command(human: &Path, robot: &Path, plot: Option<&Path>) -> Result<()> {
    let model = crate::human::HumanModel::from_file(human)?;
    let robot = RobotModel::from_file(robot)?;
    println!("{}: {}", human.display(), model.name);
    let horizon = match &model.motion {
        crate::human::Motion::Path(p) => {
            println!(
                "path: {} sides, lap {:.3} s, peak speed {} m/s, acceleration {:.4} m/s², turn {:.2} s",
                p.sides.len(),
                p.lap_time,
                p.speed,
                p.acceleration,
                p.turn_time
            );
            for (k, s) in p.sides.iter().enumerate() {
                println!("  side {k}: {:.3} m in {:.4} s from t = {:.4} s", s.length, s.duration, s.t_start);
            }
            p.lap_time
        }
        crate::human::Motion::Stationary { .. } => {
            println!("stationary");
            1.0
        }
    };
    let (fastest, at) = (0..=(horizon * 1000.0) as usize)
        .map(|i| (model.max_point_speed(i as f64 * 1e-3), i as f64 * 1e-3))
        .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
    let body = model.motion.body_at(at);
    println!(
        "fastest capsule point over one lap (1 ms samples): {fastest:.4} m/s at t = {at:.3} s (body at x = {:.3} m, \
         y = {:.3} m, turning at {:.3} rad/s)",
        body.x, body.y, body.heading_rate
    );
    if let Some(path) = plot {
        let times: Vec<f64> = (0..10).map(|i| i as f64 * horizon / 10.0).collect();
        crate::report::human_plot::draw_human_top_view(&model, robot.reach, &times, path)?;
        println!("wrote {}", path.display());
    }
    Ok(())
}

fn parse_shard(text: &str) -> std::result::Result<(usize, usize), String> {
    let bad = || format!("`{text}` is not K/N with 1 <= K <= N, e.g. 2/4");
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let (k, n): (usize, usize) = (k.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
    if k >= 1 && k <= n {
        Ok((k, n))
    } else {
        Err(bad())
    }
}

/// Nominal simulated time of one run of `plan` (the task's segments, no stops) [s].
fn nominal_run_s(plan: &Plan) -> f64 {
    let t = &plan.spec.task;
    let segments = t.explicit_rad.as_ref().map_or(t.waypoints, |w| w.len() - 1);
    segments as f64 * t.segment_time_s
}

/// What `validate` prints for a sweep: its size and every point's values.
fn grid_text(sweep: &Sweep) -> String {
    let values = |a: &crate::experiment::sweep::Axis| format!("{} ({} values)", a.key, a.values.len());
    let own: Vec<String> = sweep.axes[sweep.listed..].iter().map(values).collect();
    let own = match (own.len(), sweep.zip) {
        (0, _) => None,
        (1, _) => Some(format!("one axis, {}", own[0])),
        (_, true) => Some(format!("zipped axes {}", own.join(", "))),
        (_, false) => Some(format!("the product of {}", own.join(" × "))),
    };
    let listed = (sweep.listed > 0).then(|| {
        let from = sweep.base.sweep.as_ref().and_then(|s| s.from.as_ref()).map_or("", |f| f.folder.as_str());
        format!("{} points listed from {from} ({} keys)", sweep.axes[0].values.len(), sweep.listed)
    });
    let shape = match (listed, own) {
        (Some(l), Some(o)) => format!("{l} × {o}"),
        (l, o) => l.or(o).expect("a sweep has axes"),
    };
    let simulated: f64 = sweep
        .points
        .iter()
        .map(|p| (p.plan.spec.experiment.simulations * p.plan.approaches.len()) as f64 * nominal_run_s(&p.plan))
        .sum();
    let first = &sweep.points[0].plan;
    let mut text = format!(
        "# sweep {}: {} points, {shape}\n# {} simulations × {} approaches per point = {} runs, at least {:.0} simulated s \
         (nominal task time; stops lengthen runs)\n",
        sweep.base.experiment.name,
        sweep.points.len(),
        first.spec.experiment.simulations,
        first.approaches.len(),
        sweep.runs(),
        simulated
    );
    let keys: Vec<String> =
        sweep.axes.iter().map(|a| crate::report::sweep::csv_cell(&toml::Value::String(a.key.clone()))).collect();
    text.push_str(&format!("point,{}\n", keys.join(",")));
    for p in &sweep.points {
        let cells: Vec<String> = p.values.iter().map(crate::report::sweep::csv_cell).collect();
        text.push_str(&format!("{},{}\n", p.index, cells.join(",")));
    }
    text
}

fn run_command(
    experiment: &Path,
    out: Option<PathBuf>,
    threads: Option<usize>,
    simulations: Option<usize>,
    shard: Option<(usize, usize)>,
    resume: bool,
    force: bool,
) -> Result<()> {
    let mut loaded = Experiment::load(experiment)?;
    if let Some(n) = simulations {
        if !(1..=crate::experiment::plan::MAX_SIMULATIONS).contains(&n) {
            return Err(Error::invalid(experiment, "--simulations", format!("is {n}, allowed: 1..=1000000")));
        }
        match &mut loaded {
            Experiment::Single(plan) => plan.spec.experiment.simulations = n,
            Experiment::Sweep(sweep) => {
                sweep.base.experiment.simulations = n;
                for p in &mut sweep.points {
                    p.plan.spec.experiment.simulations = n;
                }
            }
        }
    }
    let name = loaded.name().to_string();
    let (out, kept) = match out {
        Some(out) => (out, None),
        None => default_out(&name, resume || force)?,
    };
    let threads_used = threads.unwrap_or_else(rayon::current_num_threads);
    let opts = RunOptions { out: out.clone(), threads, shard, resume, force };
    let (timings, wall_s, order) = match &loaded {
        Experiment::Single(plan) => {
            let outcome = run_plan(plan, &opts)?;
            (outcome.timing, outcome.wall_s, plan.approaches.iter().map(|a| a.name.clone()).collect::<Vec<_>>())
        }
        Experiment::Sweep(sweep) => {
            let outcomes = run_sweep(sweep, &opts)?;
            let wall_s = outcomes.first().map_or(0.0, |o| o.wall_s);
            let order = sweep.points[0].plan.approaches.iter().map(|a| a.name.clone()).collect();
            (outcomes.into_iter().flat_map(|o| o.timing).collect(), wall_s, order)
        }
    };
    let timing = write_timing(&out, &timings, &order, wall_s, threads_used)?;
    let mut written = Vec::new();
    if shard.is_none() {
        match &loaded {
            Experiment::Single(_) => {
                write_reports(&out, &format!("{name}: Table 2"))?;
            }
            Experiment::Sweep(_) => written = write_sweep_reports(&out)?,
        }
    }
    let simulated: f64 = timings.iter().map(|t| t.simulated_s).sum();
    eprintln!(
        "{} runs in {:.1} s wall on {threads_used} threads ({:.1} simulated s per wall s); results in {}",
        timings.len(),
        wall_s,
        simulated / wall_s.max(1e-9),
        out.display()
    );
    eprint!("{timing}");
    if let Some(previous) = &kept {
        eprintln!("the earlier run's outputs in {} were moved to {}", out.display(), previous.display());
    }
    if shard.is_none() {
        eprintln!("{}", reproduction_report(&loaded, &out, &name));
    }
    match &loaded {
        Experiment::Single(_) if shard.is_none() => {
            println!("{}", std::fs::read_to_string(out.join("table2.md")).unwrap_or_default())
        }
        Experiment::Sweep(sweep) if shard.is_none() => {
            println!("sweep of {} points: points/K/ for each point, and", sweep.points.len());
            for f in &written {
                println!("  {}", f.display());
            }
        }
        _ => {}
    }
    let lost: Vec<String> = timings
        .iter()
        .filter_map(|t| {
            let point = t.point.map_or(String::new(), |p| format!("point {p} "));
            t.lost_tracking.map(|(err, at)| {
                format!("{point}sim {} approach {} ({err:.3} rad at t = {at:.3} s)", t.sim, t.approach)
            })
        })
        .collect();
    if !lost.is_empty() {
        eprintln!(
            "warning: {} run(s) lost tracking (|q - q_d| above {} rad: a stop the torque limits cannot follow; \
             their rows are in runs.csv like the others): {}",
            lost.len(),
            crate::experiment::runner::TRACKING_LOST_RAD,
            lost.join("; ")
        );
    }
    let diverged: Vec<String> = timings
        .iter()
        .filter_map(|t| {
            let point = t.point.map_or(String::new(), |p| format!("point {p} "));
            t.diverged_at.map(|at| format!("{point}sim {} approach {} at t = {at:.3} s", t.sim, t.approach))
        })
        .collect();
    if !diverged.is_empty() {
        return Err(Error::invalid(
            out.join("runs.csv"),
            "status",
            format!(
                "{} run(s) diverged (state not finite): {}; all other runs finished and every output was written",
                diverged.len(),
                diverged.join("; ")
            ),
        ));
    }
    Ok(())
}

/// Where `run` writes when no `--out` is given: `runs/NAME/` (git-ignored), never the committed
/// `results/NAME/`. A folder there that holds an earlier run is moved to `runs/NAME.previous/`
/// (replacing an older one) unless the run resumes or overwrites it (`--resume`, `--force`),
/// so that the main command works again and again and loses nothing; returns the folder and,
/// if one was moved, where to.
fn default_out(name: &str, in_place: bool) -> Result<(PathBuf, Option<PathBuf>)> {
    let out = Path::new(DEFAULT_RUNS).join(name);
    if in_place || !crate::experiment::runner::holds_results(&out) {
        return Ok((out, None));
    }
    let previous = Path::new(DEFAULT_RUNS).join(format!("{name}.previous"));
    // Not while another run writes it: its lock is taken for the move.
    let lock = crate::io::FolderLock::acquire(&out)?;
    if previous.exists() {
        std::fs::remove_dir_all(&previous).map_err(Error::io(&previous, "cannot remove"))?;
    }
    std::fs::rename(&out, &previous).map_err(Error::io(&out, "cannot move the earlier run's outputs"))?;
    drop(lock);
    let _ = std::fs::remove_file(previous.join(crate::io::LOCK));
    Ok((out, Some(previous)))
}

/// Default results folder of `run`, git-ignored.
pub const DEFAULT_RUNS: &str = "runs";
/// Where an experiment's committed reference results live.
pub const COMMITTED_RESULTS: &str = "results";

/// Whether the runs.csv just written in `out` reproduce the committed `results/NAME/` (every
/// point's, for a sweep).
fn reproduction_report(loaded: &Experiment, out: &Path, name: &str) -> String {
    let committed = Path::new(COMMITTED_RESULTS).join(name);
    let same_folder =
        std::fs::canonicalize(out).ok().zip(std::fs::canonicalize(&committed).ok()).is_some_and(|(a, b)| a == b);
    if same_folder {
        return format!("{} regenerated in place", committed.display());
    }
    let files: Vec<PathBuf> = match loaded {
        Experiment::Single(_) => vec![PathBuf::from(crate::experiment::runner::RUNS)],
        Experiment::Sweep(s) => s
            .points
            .iter()
            .map(|p| {
                crate::experiment::outputs::point_dir(Path::new(""), p.index).join(crate::experiment::runner::RUNS)
            })
            .collect(),
    };
    if !committed.join(&files[0]).exists() {
        return format!("no committed results to compare with ({} holds none)", committed.display());
    }
    let differ: Vec<String> = files
        .iter()
        .filter(|f| std::fs::read(out.join(f)).ok() != std::fs::read(committed.join(f)).ok())
        .map(|f| f.display().to_string())
        .collect();
    if differ.is_empty() {
        format!(
            "reproduced {}: {} byte for byte",
            committed.display(),
            files.iter().map(|f| f.display().to_string()).collect::<Vec<_>>().join(", ")
        )
    } else {
        format!("differs from {}: {} not byte-identical", committed.display(), differ.join(", "))
    }
}

fn report_command(dir: &Path) -> Result<()> {
    if crate::experiment::outputs::read_grid(dir)?.is_some() {
        for f in write_sweep_reports(dir)? {
            println!("wrote {}", f.display());
        }
        return Ok(());
    }
    let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    write_reports(dir, &format!("{name}: Table 2"))?;
    println!("{}", std::fs::read_to_string(dir.join("table2.md")).unwrap_or_default());
    Ok(())
}

fn strategies_command() {
    for e in crate::safety::REGISTRY {
        println!("{}: {}", e.name, e.description);
        for (key, doc) in e.parameters {
            println!("    {key}: {doc}");
        }
    }
}

/// The plan of `experiment`, or of its sweep point `point`.
fn plan_for_trace(experiment: &Path, point: Option<usize>) -> Result<crate::experiment::Plan> {
    let plan = match (Experiment::load(experiment)?, point) {
        (Experiment::Single(plan), None) => *plan,
        (Experiment::Single(_), Some(_)) => {
            return Err(Error::invalid(
                experiment,
                "--point",
                "is given, but the file has no [sweep]; allowed: no --point",
            ))
        }
        (Experiment::Sweep(sweep), k) => {
            let n = sweep.points.len();
            match k.filter(|k| *k < n) {
                Some(k) => sweep.points.into_iter().nth(k).expect("k < n").plan,
                None => {
                    return Err(Error::invalid(
                        experiment,
                        "--point",
                        format!(
                            "{}; allowed: 0..{n} (`validate` lists the points)",
                            k.map_or("is missing for a sweep".to_string(), |k| format!("is {k}"))
                        ),
                    ))
                }
            }
        }
    };
    Ok(plan)
}

/// Which replays `trace` writes beside its outputs.
#[derive(Debug, Clone, Copy)]
struct Replay {
    html: bool,
    gif: bool,
}

fn trace_command(
    experiment: &Path,
    sim: usize,
    approach: &str,
    point: Option<usize>,
    out: Option<PathBuf>,
    replay: Replay,
) -> Result<()> {
    let plan = plan_for_trace(experiment, point)?;
    let names: Vec<&str> = approach.split(',').map(str::trim).collect();
    let chosen = approaches_named(&plan, &names, experiment, "--approach")?;
    if sim >= plan.spec.experiment.simulations {
        return Err(Error::invalid(
            experiment,
            "--sim",
            format!("is {sim}, allowed: 0..{}", plan.spec.experiment.simulations),
        ));
    }
    let task = crate::experiment::runner::task_for(&plan, sim)?;
    let out = out.unwrap_or_else(|| {
        let base = Path::new(COMMITTED_RESULTS).join(&plan.spec.experiment.name);
        let base = match &plan.point {
            Some(p) => crate::experiment::outputs::point_dir(&base, p.index),
            None => base,
        };
        base.join(format!("trace-sim{sim}-{}", names.join("+")))
    });
    let several = chosen.len() > 1;
    let mut runs = Vec::with_capacity(chosen.len());
    for a in &chosen {
        let trace = crate::sim::run_episode(&plan.setup(), &task, a.strategy.as_ref());
        let m = crate::metrics::run_metrics(&trace, &plan.robot, &plan.human, &plan.spec.metrics);
        let dir = if several { out.join(&a.name) } else { out.clone() };
        crate::report::timeseries::write_trace(&dir, &trace, &plan.robot, &plan.human)?;
        println!(
            "sim {sim}, approach {} ({}): status {}, T-TIME {}, R-STOPS {}, min clearance while moving {}",
            a.name,
            a.strategy_name,
            m.status.as_str(),
            m.t_time_s.map_or("-".into(), |t| format!("{t:.3} s")),
            m.r_stops,
            m.min_sep_moving_m.map_or("-".into(), |c| format!("{c:.3} m"))
        );
        println!("wrote {}/trace.csv, fig7.png, fig8.png, frames.png", dir.display());
        runs.push(ReplayRun::from_trace(&replay_label(a), trace));
    }
    write_trace_toml(&out, experiment, sim, point, &names)?;
    write_replays(&out, &runs, &plan, &replay_title(&plan, sim, &names), replay)
}

/// The approaches of `plan` named in `names`, in that order; an unknown or repeated name is an
/// error of `key` in `file`.
fn approaches_named<'p>(
    plan: &'p crate::experiment::Plan,
    names: &[&str],
    file: &Path,
    key: &str,
) -> Result<Vec<&'p crate::experiment::plan::Approach>> {
    let mut chosen: Vec<&crate::experiment::plan::Approach> = Vec::with_capacity(names.len());
    for name in names {
        let a = plan.approaches.iter().find(|a| a.name == *name).ok_or_else(|| {
            let known: Vec<&str> = plan.approaches.iter().map(|a| a.name.as_str()).collect();
            Error::invalid(
                file,
                key,
                format!("{name:?} is not an approach of {}; known: {}", plan.file.display(), known.join(", ")),
            )
        })?;
        if chosen.iter().any(|c| c.name == a.name) {
            return Err(Error::invalid(file, key, format!("{name:?} is given twice")));
        }
        chosen.push(a);
    }
    Ok(chosen)
}

/// How a run is named above its views in a replay.
fn replay_label(a: &crate::experiment::plan::Approach) -> String {
    format!("({}) {}", a.name, a.strategy_name)
}

fn replay_title(plan: &crate::experiment::Plan, sim: usize, names: &[&str]) -> String {
    format!("{}: simulation {sim}, approach {}", plan.spec.experiment.name, names.join(", "))
}

fn write_replays(
    out: &Path,
    runs: &[ReplayRun],
    plan: &crate::experiment::Plan,
    title: &str,
    replay: Replay,
) -> Result<()> {
    if replay.html {
        let page = crate::report::replay::replay_html(runs, &plan.robot, &plan.human, title);
        crate::io::write_atomic(&out.join("replay.html"), page.as_bytes())?;
        println!("wrote {}/replay.html ({:.1} MB)", out.display(), page.len() as f64 / 1e6);
    }
    if replay.gif {
        let path = out.join("replay.gif");
        crate::report::replay::draw_replay_gif(&path, runs, &plan.robot, &plan.human)?;
        let bytes = std::fs::metadata(&path).map(|m| m.len()).unwrap_or(0);
        println!("wrote {} ({:.1} MB)", path.display(), bytes as f64 / 1e6);
    }
    Ok(())
}

/// What a trace folder was traced from: `trace.toml`, read back by `view`.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct TraceRecord {
    /// The experiment file, relative to the trace folder.
    experiment: String,
    sim: usize,
    point: Option<usize>,
    approaches: Vec<String>,
}

const TRACE_RECORD: &str = "trace.toml";

fn write_trace_toml(out: &Path, experiment: &Path, sim: usize, point: Option<usize>, names: &[&str]) -> Result<()> {
    let record = TraceRecord {
        experiment: relative_path(out, experiment),
        sim,
        point,
        approaches: names.iter().map(|n| n.to_string()).collect(),
    };
    let text = format!(
        "# Written by `safezones trace`; `safezones view` on this folder rebuilds its replay from the\n\
         # trace.csv files here. `experiment` is relative to this folder.\n{}",
        toml::to_string(&record).expect("a trace record serialises")
    );
    crate::io::write_atomic(&out.join(TRACE_RECORD), text.as_bytes())
}

/// `to` relative to the folder `from` (both made absolute first), with `/` separators.
fn relative_path(from: &Path, to: &Path) -> String {
    let abs = |p: &Path| p.canonicalize().unwrap_or_else(|_| std::env::current_dir().unwrap_or_default().join(p));
    let (from, to) = (abs(from), abs(to));
    let (a, b): (Vec<_>, Vec<_>) = (from.components().collect(), to.components().collect());
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut parts: Vec<String> = vec!["..".to_string(); a.len() - common];
    parts.extend(b[common..].iter().map(|c| c.as_os_str().to_string_lossy().into_owned()));
    parts.join("/")
}

/// `view DIR`: the replay of a trace folder, from its trace.toml and trace.csv files.
fn view_command(dir: &Path, replay: Replay) -> Result<()> {
    let record_path = dir.join(TRACE_RECORD);
    if !dir.is_dir() {
        return Err(Error::invalid(dir, "DIR", "is not a folder; allowed: a folder written by `safezones trace`"));
    }
    let text = std::fs::read_to_string(&record_path).map_err(|_| {
        Error::invalid(
            dir,
            TRACE_RECORD,
            "missing; allowed: a folder written by `safezones trace` (it writes trace.toml)",
        )
    })?;
    let record: TraceRecord = toml::from_str(&text)
        .map_err(|e| Error::invalid(&record_path, "trace", e.to_string().trim_end().to_string()))?;
    let experiment = dir.join(&record.experiment);
    let plan = plan_for_trace(&experiment, record.point)?;
    let names: Vec<&str> = record.approaches.iter().map(String::as_str).collect();
    let chosen = approaches_named(&plan, &names, &record_path, "approaches")?;
    let mut runs = Vec::with_capacity(chosen.len());
    for a in &chosen {
        let csv = if chosen.len() > 1 { dir.join(&a.name).join("trace.csv") } else { dir.join("trace.csv") };
        if !csv.is_file() {
            return Err(Error::invalid(
                dir,
                "trace.csv",
                format!("{} is missing; allowed: a folder written by `safezones trace`", csv.display()),
            ));
        }
        runs.push(ReplayRun::from_csv(&replay_label(a), &csv)?);
    }
    let replay = if replay.html || replay.gif { replay } else { Replay { html: true, gif: false } };
    write_replays(dir, &runs, &plan, &replay_title(&plan, record.sim, &names), replay)
}
