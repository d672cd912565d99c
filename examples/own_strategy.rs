//! A stopping strategy written outside the crate, run on Table 2's tasks beside the paper's
//! approaches (1)–(3) through the same code path as `safezones run`, and compared with them
//! task by task.
//!
//! The strategy, `speed-time`, sizes its stop by the robot's speed instead of searching for
//! the shortest one. It stops along the glide (`free-final`'s stop family: every joint brakes
//! monotonically to rest at q + dq·T/2), whose velocity term peaks at a deceleration of
//! 1.5 |dq| / T (derived at `StopFamily::final_configuration`), so
//! T = 1.5 max_i |dq_i| / ddq_max,i is the shortest glide that keeps every joint within its
//! datasheet acceleration (for that term). T is clamped to [t_s,min, t_s,wc], checked against
//! the torque and joint limits (eq. 7) and lengthened in 10 ms steps until it is feasible
//! (t_s,wc if none is); the zones are sized for that stop, directed at the human (eq. 9).
//!
//! The strategy reads the robot's joint count and limits from the model, so it runs unchanged
//! on any robot: `--robot` puts another robot file in Table 2's place (its tasks are then
//! generated for that robot; approach (3) keeps Table 2's 1.7 m/s robot speed).
//!
//! ```text
//! cargo run --release --example own_strategy -- [--simulations N] [--threads K] [--out DIR]
//!     [--robot robots/ur5.toml]
//! ```

use std::path::PathBuf;

// Only the prelude: a change to it that breaks a user's crate breaks this example in CI.
use safezones::prelude::*;

/// The registry entry: its name, what it is, its parameters and how to build it.
pub const SPEED_TIME: StrategyEntry = StrategyEntry {
    name: "speed-time",
    description: "example: a glide stop timed by the robot's speed and acceleration limits, lengthened until feasible",
    parameters: &[("peak_factor", "peak deceleration of the stop per unit |dq|/T (default 1.5, the glide's)")],
    build,
};

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    #[serde(default = "glide_peak")]
    peak_factor: f64,
}

fn glide_peak() -> f64 {
    1.5
}

fn build(table: &toml::Table) -> Result<Box<dyn StopStrategy>, String> {
    let p: Params = parse_params(table)?;
    if !(p.peak_factor.is_finite() && p.peak_factor > 0.0) {
        return Err(format!("key `peak_factor`: is {}, allowed: a finite value > 0", p.peak_factor));
    }
    Ok(Box::new(SpeedTime { peak_factor: p.peak_factor }))
}

struct SpeedTime {
    peak_factor: f64,
}

impl StopStrategy for SpeedTime {
    fn decide(&self, ctx: &mut DecisionContext<'_>) -> Decision {
        let (t_min, t_wc) = (ctx.params.stop_time_min_s, ctx.params.stop_time_worst_case_s);
        let start = ctx.stop_start();
        let limits = &ctx.model.limits;
        let need = (0..ctx.model.dof()).map(|i| start.dq[i].abs() / limits.ddq_max[i]).fold(0.0, f64::max);
        let mut t_s = (self.peak_factor * need).clamp(t_min, t_wc);
        let mut feasible = ctx.feasible_in(StopFamily::Glide, t_s);
        while !feasible && t_s < t_wc {
            t_s = (t_s + 0.01).min(t_wc);
            feasible = ctx.feasible_in(StopFamily::Glide, t_s);
        }
        let stop = ctx.stop(StopFamily::Glide, t_s);
        ctx.decision(stop, ctx.zone_radii(&stop, true), Some(feasible))
    }
}

fn main() -> anyhow::Result<()> {
    let mut simulations = None;
    let mut threads = None;
    let mut out = PathBuf::from("runs/own-strategy");
    let mut robot: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = || args.next().ok_or_else(|| anyhow::anyhow!("{a} needs a value"));
        match a.as_str() {
            "--simulations" => simulations = Some(value()?.parse()?),
            "--threads" => threads = Some(value()?.parse()?),
            "--out" => out = value()?.into(),
            "--robot" => robot = Some(value()?.into()),
            other => {
                anyhow::bail!(
                    "unknown argument {other}; allowed: --simulations N, --threads K, --out DIR, --robot FILE"
                )
            }
        }
    }

    // The built-in strategies and ours; the experiment file names only built-in ones, and ours
    // is added as a fourth approach, so it runs on exactly Table 2's tasks.
    let registry = Registry::builtin().with(SPEED_TIME);
    let file = std::path::Path::new("experiments/table2.toml");
    let mut spec: ExperimentFile = read_toml(file)?;
    if let Some(robot) = &robot {
        // The experiment's paths are relative to its folder; an absolute one is taken as it is.
        spec.experiment.robot = std::fs::canonicalize(robot)?.display().to_string();
        // Table 2 lists its gains for the Panda's seven joints; they are the defaults, which
        // the plan gives every joint of any robot.
        spec.controller = Default::default();
    }
    let mut experiment = Experiment::Single(Box::new(Plan::from_spec(file, spec, None, None, &registry)?));
    let Experiment::Single(plan) = &mut experiment else { unreachable!("built as one experiment") };
    let mine = ApproachSpec::new("speed", SPEED_TIME.name, toml::Table::new());
    plan.add_approach(mine, &registry)?;
    if let Some(n) = simulations {
        experiment.set_simulations(n)?;
    }

    let opts = RunOptions::new(&out).threads(threads).force(true);
    let finished = run_experiment(&experiment, &opts)?;
    eprintln!("{} runs in {:.1} s wall; results in {}", finished.timing.runs(), finished.wall_s, out.display());
    if let Some(e) = finished.divergence() {
        return Err(e.into());
    }

    let folder = ResultsFolder::new(&out);
    let rows = read_runs(&folder.runs(), false)?;
    // Ours first, so that every difference reads (speed) − (k).
    let order: Vec<String> = ["speed", "1", "2", "3"].map(String::from).to_vec();
    let ours: Vec<_> = pair_rows(&rows, &order).into_iter().filter(|p| p.first == "speed").collect();
    let summary = std::fs::read_to_string(folder.table2())?;
    let table = summary.split("\nPaired over").next().unwrap_or(&summary);
    println!("{table}");
    print!("{}", paired_markdown(&ours));
    Ok(())
}
