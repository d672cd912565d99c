//! The `safezones` command line: arguments (clap) and their dispatch to the library, and what
//! is printed. `main.rs` maps errors to exit codes: 0 success, 1 a check failed, 2 a usage or
//! input error.

use crate::metrics::Metric;
use std::io::Write;
use std::path::{Path, PathBuf};

use clap::{Parser, Subcommand};

use crate::error::{Error, Result};
use crate::experiment::batch::{default_out, reproduction_report, run_experiment, DEFAULT_RUNS};
use crate::experiment::outputs::{read_grid, write_reports, write_sweep_reports};
use crate::experiment::trace::{default_trace_dir, plan_for_trace, trace_runs, view_trace, Replay};
use crate::experiment::{Experiment, RunOptions};
use crate::folder::ResultsFolder;
use crate::robot::RobotModel;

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
    /// Evaluate a sweep file's objective over the committed runs of a sweep results folder with
    /// the same grid, without simulating (objective.csv, objective.png, README.md in --out).
    Rescore {
        /// Sweep results folder whose runs are scored.
        dir: PathBuf,
        /// Sweep experiment file (TOML) whose `[sweep.objective]` scores them; its grid must be
        /// the folder's.
        #[arg(long)]
        objective: PathBuf,
        /// Folder the objective's files are written to.
        #[arg(long)]
        out: PathBuf,
    },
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
        /// Input CSV with a header row and columns q1..qn, dq1..dqn, ddq1..ddqn for an n-joint robot
        /// (rad, rad/s, rad/s²).
        #[arg(long)]
        input: PathBuf,
        /// Output CSV (stdout when absent).
        #[arg(long)]
        output: Option<PathBuf>,
    },
    /// Power and force limiting (ISO/TS 15066 Annex A): the robot's reflected mass.
    Pfl {
        /// What to compute.
        #[command(subcommand)]
        action: PflCommand,
    },
    /// Robot files: fit the safety capsules of a URDF robot to its collision meshes.
    Robot {
        /// What to do with a robot file.
        #[command(subcommand)]
        action: RobotCommand,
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

/// `safezones pfl …` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum PflCommand {
    /// The reflected mass m_R = 1 / (uᵀ J_v M⁻¹ J_vᵀ u) at the flange's origin for every row of a
    /// CSV of configurations and unit directions u (base frame): one output row per input row,
    /// the input's columns and `effective_mass_kg`.
    Mass {
        /// Robot description (TOML).
        #[arg(long, default_value = "robots/panda.toml")]
        robot: PathBuf,
        /// Input CSV with a header row and columns q1..qn (rad), ux, uy, uz for an n-joint robot.
        #[arg(long)]
        input: PathBuf,
        /// Output CSV (stdout when absent).
        #[arg(long)]
        output: Option<PathBuf>,
    },
}

/// `safezones robot` subcommands.
#[derive(Debug, Subcommand)]
pub enum RobotCommand {
    /// Write a complete robot file from a URDF: its chain and limits, the limits it lacks
    /// derived by written rules (each marked in the file), four fitted capsules, the
    /// self-collision pairs, the table and the reach (docs/src/robots.md). The file is
    /// checked as `validate` checks a robot before it is written.
    New {
        /// The URDF file.
        #[arg(long)]
        urdf: PathBuf,
        /// The robot file to write (TOML); its `[urdf]` file is relative to its folder.
        #[arg(long)]
        out: PathBuf,
        /// The flange link [default: the child link of the last moving joint of the longest chain].
        #[arg(long)]
        flange: Option<String>,
        /// The base link [default: the URDF's root link].
        #[arg(long)]
        base: Option<String>,
        /// Hold a joint fixed at a value (rad, or m for a prismatic joint), e.g. a gripper:
        /// JOINT=VALUE, repeatable.
        #[arg(long, value_parser = parse_lock)]
        lock: Vec<(String, f64)>,
        /// The maker's acceleration limits, one per joint, comma-separated [rad/s²]
        /// [default: derived from the dynamics].
        #[arg(long, value_delimiter = ',')]
        ddq_max: Option<Vec<f64>>,
        /// The robot's name [default: the URDF's].
        #[arg(long)]
        name: Option<String>,
        /// Replace an existing file.
        #[arg(long)]
        force: bool,
    },
    /// Fit each capsule that lists `encloses` to those links' collision meshes (end offsets
    /// that make it small, the radius that holds every vertex at q = 0 and 512 seeded
    /// configurations, to the millimetre) and write them into the robot file, its comments
    /// kept; print each capsule's volume against its meshes'.
    FitCapsules {
        /// Robot description (TOML) with an `[urdf]` chain.
        #[arg(long)]
        robot: PathBuf,
        /// Only compare: exit 1 when a radius in the file differs from the fit.
        #[arg(long)]
        check: bool,
    },
}

/// Runs a parsed command line; `Ok(false)` when a check failed (exit code 1).
pub fn run(cli: Cli) -> Result<bool> {
    if let Command::Check { dir, baseline, write_baseline } = &cli.command {
        return crate::check::check_command(dir, baseline, *write_baseline);
    }
    if let Command::Robot { action: RobotCommand::FitCapsules { robot, check } } = &cli.command {
        return fit_capsules_command(robot, *check);
    }
    if let Command::Robot { action: RobotCommand::New { urdf, out, flange, base, lock, ddq_max, name, force } } =
        &cli.command
    {
        if out.exists() && !force {
            return Err(Error::invalid(out, "--out", "already exists; allowed: a new file, or --force to replace it"));
        }
        let opts = crate::robot::new::NewRobot {
            urdf: urdf.clone(),
            out: out.clone(),
            base: base.clone(),
            flange: flange.clone(),
            lock: lock.iter().cloned().collect(),
            ddq_max: ddq_max.clone(),
            name: name.clone(),
        };
        let (text, table) = crate::robot::new::new_robot(&opts)?;
        print!("{table}");
        crate::io::write_atomic(out, text.as_bytes())?;
        println!("wrote {}", out.display());
        return Ok(true);
    }
    run_other(cli).map(|_| true)
}

fn run_other(cli: Cli) -> Result<()> {
    match cli.command {
        Command::Check { .. } | Command::Robot { .. } => unreachable!("handled by run"),
        Command::Run { experiment, out, threads, simulations, shard, resume, force } => {
            run_command(&experiment, out, RunArgs { threads, simulations, shard, resume, force })
        }
        Command::Report { dir } => report_command(&dir),
        Command::Merge { shards, out, force } => {
            let runs = crate::experiment::merge::merge(&shards, &out, force)?;
            println!("merged {runs} runs from {} shards into {}", shards.len(), out.display());
            Ok(())
        }
        Command::View { dir, html, gif } => {
            print_written(&view_trace(&dir, Replay { html, gif })?);
            Ok(())
        }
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
            for e in crate::safety::Registry::builtin().entries() {
                println!("{}: {}", e.name, e.description);
                for (key, doc) in e.parameters {
                    println!("    {key}: {doc}");
                }
            }
            Ok(())
        }
        Command::Rescore { dir, objective, out } => {
            let Experiment::Sweep(sweep) = Experiment::load(&objective)? else {
                return Err(Error::invalid(&objective, "sweep", "is missing; allowed: a sweep file with an objective"));
            };
            print_written(&crate::experiment::outputs::rescore(&dir, &sweep, &out)?);
            Ok(())
        }
        Command::Validate { experiment } => {
            let loaded = Experiment::load(&experiment)?;
            match &loaded {
                Experiment::Single(plan) => print!("{}", plan.manifest()),
                Experiment::Sweep(sweep) => print!("{}", sweep.describe()),
            }
            if let Some(w) = loaded.human_speed_warning() {
                eprintln!("warning: {w}");
            }
            eprintln!("{}: valid", experiment.display());
            Ok(())
        }
        Command::Dynamics { robot, input, output } => {
            let model = RobotModel::from_file(&robot)?;
            let rows = crate::report::dynamics_csv::read_states(&input, model.dof())?;
            write_or_print(output.as_deref(), &crate::report::dynamics_csv::dynamics_csv(&model, &rows))
        }
        Command::Pfl { action: PflCommand::Mass { robot, input, output } } => {
            let model = RobotModel::from_file(&robot)?;
            let rows = crate::report::dynamics_csv::read_directions(&input, model.dof())?;
            write_or_print(output.as_deref(), &crate::report::dynamics_csv::reflected_mass_csv(&model, &rows))
        }
        Command::Human { human, robot, plot } => {
            let model = crate::human::HumanModel::from_file(&human)?;
            let robot = RobotModel::from_file(&robot)?;
            print!("{}", crate::report::describe::human_description(&model, &human));
            if let Some(path) = plot {
                let horizon = model.lap_time();
                let times: Vec<f64> = (0..10).map(|i| i as f64 * horizon / 10.0).collect();
                crate::report::human_plot::draw_human_top_view(&model, robot.reach, &times, &path)?;
                println!("wrote {}", path.display());
            }
            Ok(())
        }
    }
}

fn parse_lock(text: &str) -> std::result::Result<(String, f64), String> {
    let bad = || format!("`{text}` is not JOINT=VALUE with a finite number, e.g. jointGripper=0");
    let (joint, value) = text.split_once('=').ok_or_else(bad)?;
    let value: f64 = value.trim().parse().map_err(|_| bad())?;
    if joint.trim().is_empty() || !value.is_finite() {
        return Err(bad());
    }
    Ok((joint.trim().to_string(), value))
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

/// The options of `run` besides the experiment and the folder.
struct RunArgs {
    threads: Option<usize>,
    simulations: Option<usize>,
    shard: Option<(usize, usize)>,
    resume: bool,
    force: bool,
}

fn run_command(experiment: &Path, out: Option<PathBuf>, args: RunArgs) -> Result<()> {
    let mut loaded = Experiment::load(experiment)?;
    if let Some(n) = args.simulations {
        loaded.set_simulations(n)?;
    }
    if let Some(w) = loaded.human_speed_warning() {
        eprintln!("warning: {w}");
    }
    let (out, kept) = match out {
        Some(out) => (ResultsFolder::new(out), None),
        None => default_out(loaded.name(), args.resume || args.force)?,
    };
    let opts = RunOptions {
        out: out.dir().to_path_buf(),
        threads: args.threads,
        shard: args.shard,
        resume: args.resume,
        force: args.force,
        control: None,
    };
    let finished = run_experiment(&loaded, &opts)?;
    eprintln!(
        "{} runs in {:.1} s wall on {} threads ({:.1} simulated s per wall s); results in {}",
        finished.timing.runs(),
        finished.wall_s,
        finished.threads,
        finished.speed(),
        out.dir().display()
    );
    eprint!("{}", finished.timing_text);
    if let Some(previous) = &kept {
        eprintln!("the earlier run's outputs in {} were moved to {}", out.dir().display(), previous.display());
    }
    if args.shard.is_none() {
        eprintln!("{}", reproduction_report(&loaded, &out));
        match &loaded {
            Experiment::Single(_) => println!("{}", std::fs::read_to_string(out.table2()).unwrap_or_default()),
            Experiment::Sweep(sweep) => {
                println!("sweep of {} points: points/K/ for each point, and", sweep.points.len());
                for f in &finished.sweep_reports {
                    println!("  {}", f.display());
                }
            }
        }
    }
    if let Some(note) = finished.fault_note() {
        eprintln!("{note}");
    }
    if let Some(warning) = finished.lost_tracking_warning() {
        eprintln!("{warning}");
    }
    finished.divergence().map_or(Ok(()), Err)
}

fn report_command(dir: &Path) -> Result<()> {
    if read_grid(dir)?.is_some() {
        for f in write_sweep_reports(dir)? {
            println!("wrote {}", f.display());
        }
        return Ok(());
    }
    let name = dir.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    write_reports(dir, &format!("{name}: Table 2"))?;
    println!("{}", std::fs::read_to_string(ResultsFolder::new(dir).table2()).unwrap_or_default());
    Ok(())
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
    let out = out.unwrap_or_else(|| default_trace_dir(&plan, sim, &names));
    let (traced, replays) = trace_runs(experiment, &plan, sim, &names, &out, replay)?;
    for t in traced {
        let strategy = &t.row.strategy;
        let value = |c: Metric| t.row.get(c);
        println!(
            "sim {sim}, approach {} ({strategy}): status {}, T-TIME {}, R-STOPS {}, min clearance while moving {}",
            t.approach,
            t.row.status,
            value(Metric::TTime).map_or("-".into(), |v| format!("{v:.3} s")),
            value(Metric::RStops).map_or("-".into(), |v| format!("{v}")),
            value(Metric::MinSepMoving).map_or("-".into(), |v| format!("{v:.3} m"))
        );
        println!("wrote {}/trace.csv, fig7.png, fig8.png, frames.png", t.dir.display());
    }
    print_written(&replays);
    Ok(())
}

/// `wrote FILE (N MB)` for each file.
fn print_written(files: &[PathBuf]) {
    for f in files {
        let bytes = std::fs::metadata(f).map(|m| m.len()).unwrap_or(0);
        println!("wrote {} ({:.1} MB)", f.display(), bytes as f64 / 1e6);
    }
}

/// `safezones robot fit-capsules`: `Ok(false)` when `check` finds a radius that differs.
fn fit_capsules_command(robot: &std::path::Path, check: bool) -> Result<bool> {
    use crate::robot::capsule_fit;
    let text = std::fs::read_to_string(robot).map_err(Error::io(robot, "cannot read"))?;
    let model = RobotModel::from_toml_str(robot, &text)?;
    capsule_fit::check_fittable(robot, &model.spec)?;
    let fitted = capsule_fit::fit_capsules(robot, &model)?;
    print!("{}", capsule_fit::fit_table(&fitted));
    let differing: Vec<&str> = fitted
        .iter()
        .zip(&model.capsules)
        .filter(|(f, c)| f.radius != c.radius || f.offsets != [c.a.offset, c.b.offset])
        .map(|(f, _)| f.name.as_str())
        .collect();
    if check {
        if differing.is_empty() {
            println!("{}: every capsule is the fit", robot.display());
            return Ok(true);
        }
        eprintln!("{}: capsule differs from the fit: {}", robot.display(), differing.join(", "));
        return Ok(false);
    }
    let updated = capsule_fit::with_fit(robot, &text, &model.spec, &fitted)?;
    // The written file must load as the fitted model (nothing else changed).
    RobotModel::from_toml_str(robot, &updated)?;
    crate::io::write_atomic(robot, updated.as_bytes())?;
    println!("wrote {} ({} capsules changed)", robot.display(), differing.len());
    Ok(true)
}

/// Writes `text` to `output` (atomically), or to stdout when there is none.
fn write_or_print(output: Option<&Path>, text: &str) -> Result<()> {
    match output {
        Some(path) => crate::io::write_atomic(path, text.as_bytes()),
        None => std::io::stdout().write_all(text.as_bytes()).map_err(|source| Error::Io {
            file: PathBuf::from("<stdout>"),
            action: "cannot write",
            source,
        }),
    }
}
