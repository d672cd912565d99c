//! Speed scaling and path-consistent stops (docs/src/beyond.md):
//! κ ≡ 1 is the unscaled supervisor to the last bit; a commanded path speed keeps its rate limit
//! and the torque limits and the arm on its path; a path stop ends at rest on the path within the
//! torque limits and the restart resumes the path; `iso-speed-scaling` commands the ISO/TS 15066
//! allowed speed, recomputed here from the trace.
mod common;

use safezones::metrics::Metric;
use std::path::Path;

use safezones::experiment::runner::{run_one, task_for};
use safezones::experiment::spec::ApproachSpec;
use safezones::experiment::{Experiment, Plan};
use safezones::geometry::Segment;
use safezones::human::HumanState;
use safezones::math::{JointVec, Vec3, MAX_JOINTS};
use safezones::report::csv::parse_line;
use safezones::robot::{capsule_segments, forward_kinematics, rnea, RneaData, RobotModel, Terms};
use safezones::safety::strategies::optimal::Optimal;
use safezones::safety::strategies::{no_params, Decision, DecisionContext, StopStrategy, StrategyEntry};
use safezones::safety::zones::end_caps;
use safezones::safety::{Mode, Registry, Supervisor, SupervisorParams};
use safezones::trajectory::{random_task, JointState, Task, TaskSpec};

fn table2() -> Plan {
    Plan::load(&Path::new(common::ROOT).join("experiments/table2.toml")).unwrap()
}

/// `optimal` deciding inside `at_speed(1.0)`: the scaled code path with κ ≡ 1.
struct FullSpeed;

impl StopStrategy for FullSpeed {
    fn decide(&self, ctx: &mut DecisionContext<'_>) -> Decision {
        ctx.at_speed(1.0, |ctx| Optimal::default().decide(ctx))
    }
}

const FULL_SPEED: StrategyEntry = StrategyEntry {
    name: "full-speed",
    description: "optimal under a commanded path speed of 1 (test only)",
    parameters: &[],
    build: build_full_speed,
};

fn build_full_speed(table: &toml::Table) -> Result<Box<dyn StopStrategy>, String> {
    no_params(table)?;
    Ok(Box::new(FullSpeed))
}

/// The cells after `approach,strategy` of a runs.csv line.
fn after_names(line: &str) -> String {
    let cells: Vec<&str> = line.split(',').collect();
    format!("{},{}", cells[0], cells[3..].join(","))
}

#[test]
fn kappa_one_reproduces_table_2s_first_simulations_byte_for_byte() {
    let registry = Registry::builtin().with(FULL_SPEED);
    let file = Path::new(common::ROOT).join("experiments/table2.toml");
    let Experiment::Single(mut plan) = Experiment::load_with(&file, &registry).unwrap() else {
        panic!("one experiment")
    };
    let spec = ApproachSpec::new("full", "full-speed", toml::Table::new());
    plan.add_approach(spec, &registry).unwrap();
    let committed = common::read_rel("results/table2/runs.csv");
    for sim in 0..3 {
        for approach in 0..3 {
            let row = run_one(&plan, sim, approach).unwrap().row.to_line();
            assert!(committed.lines().any(|l| l == row), "sim {sim} approach {approach}: {row}");
        }
        // Approach (1) through DecisionContext::at_speed(1.0): the same row.
        let one = committed.lines().find(|l| l.starts_with(&format!("{sim},1,optimal,"))).unwrap();
        let full = run_one(&plan, sim, 3).unwrap().row.to_line();
        assert_eq!(after_names(&full), after_names(one), "sim {sim}");
    }
}

/// The human of `state` moved 100 m away along x (no zone ever meets him).
fn far_away(mut state: HumanState) -> HumanState {
    for c in state.capsules_mut() {
        c.segment = Segment::new(c.segment.a + Vec3::new(100.0, 0.0, 0.0), c.segment.b + Vec3::new(100.0, 0.0, 0.0));
    }
    state
}

/// How far `q` lies from the task's path: for each rest-to-rest segment q0 → q1 every joint is
/// q0 + (q1 − q0) p for one p ∈ [0, 1]; p taken from the joint that moves most, the largest
/// joint residual; the least over the segments \[rad\].
fn off_path(task: &Task, q: &JointVec) -> f64 {
    task.waypoints
        .windows(2)
        .map(|w| {
            let span = w[1] - w[0];
            let i = span.iamax();
            let p = ((q[i] - w[0][i]) / span[i]).clamp(0.0, 1.0);
            (w[0] + span * p - q).amax()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Runs the supervisor alone (the arm at its reference) for `task` with `strategy` against
/// `human(t)` until done or `t_max`; calls `sample(t, mode, reference, κ)` at every 1 ms step and
/// `tick(record, reference at t0, κ at t0)` after every tick.
fn supervise(
    robot: &RobotModel,
    params: SupervisorParams,
    task: &Task,
    strategy: &dyn StopStrategy,
    human: impl Fn(f64) -> HumanState,
    t_max: f64,
    mut sample: impl FnMut(f64, Mode, &JointState, f64),
    mut tick: impl FnMut(&safezones::safety::TickRecord, &JointState, f64),
) -> Supervisor {
    let mut sup = Supervisor::new(task.waypoints.clone(), task.segments(), params, 1e-3);
    let mut q = task.waypoints[0];
    let every = (params.reaction_time_s / 1e-3).round() as usize;
    for k in 0..(t_max / 1e-3) as usize {
        let t = k as f64 * 1e-3;
        let record = (k % every == 0 && sup.mode() != Mode::Done)
            .then(|| sup.tick(robot, strategy, k as u64, &q, &human(t)).expect("finite decisions"));
        let r = sup.reference(k as u64);
        if let Some(record) = record {
            tick(&record, &r, sup.speed());
        }
        sample(t, sup.mode(), &r, sup.speed());
        if sup.mode() == Mode::Done {
            break;
        }
        q = r.q;
    }
    sup
}

/// Commands a path speed that swings between 0 and 1 and jumps (0.3 s at 0, then 1).
struct Swinging;

impl StopStrategy for Swinging {
    fn decide(&self, ctx: &mut DecisionContext<'_>) -> Decision {
        let t = ctx.ahead.unwrap().t0;
        let speed = if t % 3.0 < 0.3 { 0.0 } else { 0.5 + 0.5 * (t * 7.0).sin() };
        ctx.at_speed(speed, |ctx| ctx.paper_decision(0.4, ctx.least_radii(0.4), None))
    }
}

#[test]
fn a_commanded_path_speed_keeps_its_rate_limit_the_torque_limits_and_the_path_on_50_random_tasks() {
    let robot = RobotModel::panda();
    let params = SupervisorParams::default();
    let model = safezones::human::HumanModel::operator_p95();
    let mut rnea_data = RneaData::default();
    let rate = params.speed_rate_max_per_s;
    let (mut worst_ratio, mut worst_rate, mut worst_path, mut slowed): (f64, f64, f64, usize) = (0.0, 0.0, 0.0, 0);
    for seed in 0..50u64 {
        let task = random_task(&robot, &TaskSpec::default(), 9000 + seed).unwrap();
        let mut last: Option<f64> = None;
        let sup = supervise(
            &robot,
            params,
            &task,
            &Swinging,
            |t| far_away(model.state_at(t)),
            80.0,
            |_, mode, r, kappa| {
                if mode != Mode::Tracking {
                    last = None;
                    return;
                }
                assert!((0.0..=1.0 + 1e-12).contains(&kappa), "κ = {kappa}");
                if let Some(k) = last {
                    worst_rate = worst_rate.max((kappa - k).abs() / 1e-3);
                }
                last = Some(kappa);
                slowed += usize::from(kappa < 0.999);
                let tau = rnea(&robot, &mut rnea_data, &r.q, &r.dq, &r.ddq, Terms::ALL);
                for i in 0..MAX_JOINTS {
                    worst_ratio = worst_ratio.max(tau[i].abs() / robot.limits.tau_max[i]);
                }
                worst_path = worst_path.max(off_path(&task, &r.q));
            },
            |_, _, _| {},
        );
        assert_eq!(sup.mode(), Mode::Done, "task {seed} finished under the swinging speed");
        assert!(sup.stops.is_empty(), "no zone meets a human 100 m away");
    }
    println!("worst |dκ/dt| {worst_rate:.4}/s, worst torque ratio {worst_ratio:.4}, off path {worst_path:.2e} rad");
    assert!(slowed > 100_000, "the speed was reduced in {slowed} samples only");
    assert!(worst_rate <= rate * (1.0 + 1e-9), "κ changed at {worst_rate}/s, limit {rate}/s");
    assert!(worst_ratio <= 1.0, "torque ratio {worst_ratio}");
    assert!(worst_path < 1e-9, "the scaled reference left the path by {worst_path} rad");
}

#[test]
fn a_path_stop_ends_at_rest_on_the_path_within_the_torque_limits_and_the_restart_resumes_it() {
    let plan = table2();
    let robot = &plan.robot;
    let strategy = common::strategy("path-stop");
    let mut rnea_data = RneaData::default();
    let (mut stops, mut restarts, mut worst_ratio, mut worst_path) = (0, 0, 0.0_f64, 0.0_f64);
    for sim in 0..12 {
        let task = task_for(&plan, sim).unwrap();
        let mut previous = Mode::Stopped;
        let sup = supervise(
            robot,
            plan.spec.supervisor,
            &task,
            strategy.as_ref(),
            |t| plan.human.state_at(t),
            60.0,
            |_, mode, r, _| {
                worst_path = worst_path.max(off_path(&task, &r.q));
                if mode == Mode::Stopping {
                    let tau = rnea(robot, &mut rnea_data, &r.q, &r.dq, &r.ddq, Terms::ALL);
                    for i in 0..MAX_JOINTS {
                        worst_ratio = worst_ratio.max(tau[i].abs() / robot.limits.tau_max[i]);
                    }
                }
                if previous == Mode::Stopping && mode == Mode::Stopped {
                    assert_eq!(r.dq, JointVec::zeros(), "sim {sim}: at rest after the stop");
                    assert!(off_path(&task, &r.q) < 1e-6, "sim {sim}: the stop ended off the path");
                }
                restarts += usize::from(previous == Mode::Stopped && mode == Mode::Restarting);
                previous = mode;
            },
            |_, _, _| {},
        );
        assert_eq!(sup.mode(), Mode::Done, "sim {sim} finished");
        for s in &sup.stops {
            assert!(off_path(&task, &JointVec::from(s.final_q)) < 1e-6, "sim {sim}: q_f of {s:?}");
        }
        stops += sup.stops.len();
    }
    println!("{stops} path stops, worst torque ratio {worst_ratio:.4}, off path {worst_path:.2e} rad");
    assert!(stops >= 10, "only {stops} stops in 12 of Table 2's tasks");
    // Every sample on the path, restarts included: they resume it (no restart quintic).
    assert!(restarts >= 10, "only {restarts} restarts");
    assert!(worst_ratio <= 1.0, "a path stop's torque ratio {worst_ratio}");
    assert!(worst_path < 1e-6, "the reference left the path by {worst_path} rad");
}

/// ISO/TS 15066 5.5.4's allowed speed, written out again: the positive root v of
/// v_h (T_r + v/a) + v T_r + v²/(2a) + C = d, 0 if there is none.
fn iso_allowed(d: f64, v_h: f64, a: f64, t_r: f64, c: f64) -> f64 {
    // v²/(2a) + v (T_r + v_h/a) + (v_h T_r + C − d) = 0.
    let (qa, qb, qc) = (0.5 / a, t_r + v_h / a, v_h * t_r + c - d);
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        return 0.0;
    }
    ((-qb + disc.sqrt()) / (2.0 * qa)).max(0.0)
}

/// Nearest point of segment `s` to `p`.
fn nearest_on(s: &Segment, p: &Vec3) -> Vec3 {
    let ab = s.b - s.a;
    let len2 = ab.dot(&ab);
    let u = if len2 > 0.0 { ((p - s.a).dot(&ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    s.a + ab * u
}

#[test]
fn iso_speed_scaling_commands_the_iso_allowed_speed_at_every_tick_of_a_traced_run() {
    let plan = table2();
    let robot = &plan.robot;
    let p = plan.spec.supervisor;
    let a = 5.0;
    let strategy = common::strategy("iso-speed-scaling");
    let (mut checked, mut slowed, mut worst) = (0, 0, 0.0_f64);
    for sim in [0, 1] {
        let task = task_for(&plan, sim).unwrap();
        supervise(
            robot,
            p,
            &task,
            strategy.as_ref(),
            |t| plan.human.state_at(t),
            60.0,
            |_, _, _, _| {},
            |record, r, kappa| {
                let (Some(decision), Mode::Tracking | Mode::Restarting, true) =
                    (record.decision, record.mode, kappa > 1e-3)
                else {
                    return;
                };
                let human = plan.human.state_at(record.t);
                // The path's tangent from the reference: dq = q'(σ) κ.
                let tangent = JointState { q: r.q, dq: r.dq / kappa, ddq: JointVec::zeros() };
                let segments = capsule_segments(robot, &forward_kinematics(robot, &r.q));
                let mut d = f64::INFINITY;
                for (k, s) in segments.iter().enumerate() {
                    for h in human.capsules() {
                        d = d.min(
                            safezones::geometry::segment_distance(s, &h.segment) - robot.capsules[k].radius - h.radius,
                        );
                    }
                }
                let caps = end_caps(robot, &tangent.q, &tangent.dq);
                let mut v_nom: f64 = 0.0;
                for (k, s) in caps.segments.iter().enumerate() {
                    let u = (s.b - s.a).normalize();
                    let r_v = robot.capsules[k].radius;
                    for (point, v) in [(s.a - u * r_v, caps.velocities[k].0), (s.b + u * r_v, caps.velocities[k].1)] {
                        let (c, _) = human
                            .capsules()
                            .iter()
                            .map(|h| {
                                let c = nearest_on(&h.segment, &point);
                                (c, (c - point).norm() - h.radius)
                            })
                            .min_by(|x, y| x.1.total_cmp(&y.1))
                            .unwrap();
                        v_nom = v_nom.max(v.dot(&(c - point).normalize()));
                    }
                }
                let allowed = iso_allowed(d, p.human_speed_mps, a, p.reaction_time_s, p.xi());
                let expected = if v_nom > 0.0 { (allowed / v_nom).min(1.0) } else { 1.0 };
                worst = worst.max((decision.speed - expected).abs());
                checked += 1;
                slowed += usize::from(expected < 1.0);
            },
        );
    }
    println!("{checked} ticks checked, {slowed} slowed, worst |κ − formula| {worst:.2e}");
    assert!(checked > 2000 && slowed > 100, "{checked} ticks, {slowed} slowed");
    assert!(worst < 1e-9, "κ differs from the formula by {worst}");
}

#[test]
fn the_path_speed_is_recorded_in_the_trace() {
    let mut plan = table2();
    let registry = Registry::builtin();
    let spec = ApproachSpec::new("opt-scaling", "optimal-scaling", toml::Table::new());
    plan.add_approach(spec, &registry).unwrap();
    let one = run_one(&plan, 0, 3).unwrap();
    let trace = &one.trace;
    assert_eq!(trace.speed.len(), trace.t.len());
    let slowed = trace.speed.iter().zip(&trace.mode).filter(|(k, m)| **m == Mode::Tracking && **k < 1.0).count();
    assert!(slowed > 0, "optimal-scaling never slowed in Table 2's task 0");
    let csv = safezones::report::timeseries::trace_csv(trace, &plan.human, plan.robot.dof());
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(header.last(), Some(&"path_speed"));
    // The two speed metrics, recomputed from the trace.
    let n = trace.t.len() as f64;
    let progressing: Vec<f64> = (0..trace.t.len())
        .filter(|&i| trace.mode[i] == Mode::Tracking || trace.mode[i] == Mode::Restarting)
        .map(|i| trace.speed[i])
        .collect();
    let reduced = 100.0 * progressing.iter().filter(|k| **k < 1.0).count() as f64 / n;
    let mean = progressing.iter().sum::<f64>() / progressing.len() as f64;
    let row = parse_line(&one.row.to_line()).unwrap();
    assert_eq!(row.strategy, "optimal-scaling");
    assert_eq!(row.get(Metric::ReducedSpeed), Some(reduced));
    assert_eq!(row.get(Metric::MeanPathSpeed), Some(mean));
    assert!(reduced > 0.0 && mean < 1.0, "{reduced} % at reduced speed, mean {mean}");
    // A strategy that only stops never slows the path.
    let optimal = run_one(&plan, 0, 0).unwrap().row;
    assert_eq!((optimal.get(Metric::ReducedSpeed), optimal.get(Metric::MeanPathSpeed)), (Some(0.0), Some(1.0)));
}

/// results/scaling: approaches 1–3 ran Table 2's tasks (their rows are results/table2's), the
/// new strategies' rows re-simulate byte for byte, and every run of every strategy kept a
/// positive clearance while moving.
#[test]
fn the_committed_scaling_results_regenerate_and_keep_their_clearance() {
    let committed = common::read_rel("results/scaling/runs.csv");
    let table2 = common::read_rel("results/table2/runs.csv");
    let paper: String = committed
        .lines()
        .filter(|l| {
            [",1,optimal,", ",2,tentative,", ",3,iso-static,"].iter().any(|a| l.contains(a)) || l.starts_with("sim,")
        })
        .map(|l| format!("{l}\n"))
        .collect();
    assert_eq!(paper, table2, "approaches 1-3 of results/scaling are results/table2");
    let rows: Vec<_> = committed.lines().skip(1).map(|l| parse_line(l).unwrap()).collect();
    assert_eq!(rows.len(), 700);
    for row in &rows {
        let clearance = row.get(Metric::MinSepMoving).unwrap();
        assert!(clearance > 0.0, "sim {} {}: clearance while moving {clearance}", row.sim, row.approach);
    }
    let plan = match Experiment::load(&Path::new(common::ROOT).join("experiments/scaling.toml")).unwrap() {
        Experiment::Single(plan) => plan,
        Experiment::Sweep(_) => panic!("one experiment"),
    };
    common::assert_reproduces(&plan, "results/scaling/runs.csv", &[(11, 3), (5, 4), (42, 5), (77, 6)]);
}

/// Commands a path speed that is not a number once the robot is under way (before the first fix
/// the NaN end time of the piece sent the supervisor through every remaining segment to `done`
/// and the safety layer faulted the arm for straying 2.7 rad from that reference; before the
/// second, the NaN reference ran on until the plant broke, as `fault` or `diverged`).
struct NanSpeed;

impl StopStrategy for NanSpeed {
    fn decide(&self, ctx: &mut DecisionContext<'_>) -> Decision {
        let speed = if ctx.ahead.unwrap().t0 > 1.0 { f64::NAN } else { 1.0 };
        ctx.at_speed(speed, |ctx| ctx.paper_decision(0.4, ctx.least_radii(0.4), None))
    }
}

#[test]
fn a_path_speed_that_is_not_a_number_ends_the_run_diverged_at_once() {
    let plan = table2();
    let task = task_for(&plan, 0).unwrap();
    let trace = safezones::sim::run_episode(&plan.setup(), &task, &NanSpeed);
    assert_eq!(trace.status, safezones::sim::RunStatus::Diverged);
    // At the first decision after 1 s (the ticks between, if any, ran while the least zones the
    // contract allows had the robot stopping, and decided nothing).
    let after: Vec<_> = trace.ticks.iter().filter(|k| k.t > 1.0).collect();
    assert!(after.iter().all(|k| k.decision.is_none()), "no decision after 1 s before the broken one");
    let last = trace.ticks.last().unwrap().t;
    assert_eq!(trace.diverged_at, Some(((last + 0.005) * 1000.0).round() / 1000.0), "the tick after the last recorded");
    assert!(trace.diverged_at.unwrap() > 1.0);
    let cause = trace.diverged_cause.as_deref().unwrap();
    assert!(cause.contains("the strategy's decision: path speed is NaN"), "{cause}");
    assert!(
        trace.q_d.iter().all(|q| q.iter().all(|v| v.is_finite())),
        "no reference that is not a number was followed"
    );
    assert_eq!(trace.fault, None);
}
