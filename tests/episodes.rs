//! Complete simulations: scenarios with a stationary human (far, overlapping the start pose,
//! just outside the rest zones under every restart rule, dwell and stop count), a human
//! walking past (lookahead, hold's clear window), the paper's
//! Table 1 task, and random tasks under every strategy and restart rule (safety guarantee, no
//! divergence, stops on the trace).
mod common;
use common::{table1, TABLE1};

use std::path::Path;

use safezones::human::HumanModel;
use safezones::metrics::fluency::ContactClass;
use safezones::metrics::MetricsSpec;
use safezones::metrics::{run_metrics, RunMetrics};
use safezones::robot::RobotModel;
use safezones::robot::{capsule_segments, forward_kinematics};
use safezones::safety::zones::min_clearance;
use safezones::safety::{Mode, RestartRule, SupervisorParams};
use safezones::sim::{run_episode, EpisodeSetup, PlantSpec, RunStatus, Trace};
use safezones::trajectory::{random_task, Task, TaskSpec};
use safezones::JointVec;

/// The literal human (arms hanging) standing still at (x, y), facing the base: scenarios that
/// do not move with the identified default.
fn stationary_human(x: f64, y: f64) -> HumanModel {
    let text = include_str!("../humans/operator-p95-literal.toml");
    let start = text.find("[motion]").unwrap();
    let text =
        format!("{}[motion]\ntype = \"stationary\"\nposition_m = [{x}, {y}]\nheading_rad = 3.14159\n", &text[..start]);
    HumanModel::from_toml_str(Path::new("humans/stationary.toml"), &text).unwrap()
}

fn run(human: &HumanModel, task: &Task, strategy: &str, timeout_s: f64) -> (Trace, RunMetrics) {
    run_with(human, task, strategy, timeout_s, RestartRule::Receding)
}

fn run_with(human: &HumanModel, task: &Task, strategy: &str, timeout_s: f64, rule: RestartRule) -> (Trace, RunMetrics) {
    let params = SupervisorParams { restart: rule, ..SupervisorParams::default() };
    run_params(human, task, strategy, timeout_s, params, &MetricsSpec::default())
}

fn run_params(
    human: &HumanModel,
    task: &Task,
    strategy: &str,
    timeout_s: f64,
    supervisor: SupervisorParams,
    metrics: &MetricsSpec,
) -> (Trace, RunMetrics) {
    let robot = RobotModel::panda();
    let setup = EpisodeSetup::with_defaults(&robot, human, supervisor, timeout_s);
    let s = common::strategy(strategy);
    let trace = run_episode(&setup, task, s.as_ref());
    let m = run_metrics(&trace, &robot, human, metrics);
    (trace, m)
}

/// How long after reaching rest each released stop was released \[s\].
fn waits_at_rest(trace: &Trace) -> Vec<f64> {
    trace.stops.iter().filter_map(|s| s.restarted_s.map(|r| r - (s.engaged_s + s.stop_time_s))).collect()
}

#[test]
fn hold_and_dwell_release_a_rested_robot_only_after_their_time() {
    // The chattering scenario: a human standing 6 cm from the start pose, outside (1)'s zones at
    // rest, inside them as soon as the robot moves, so each release runs into him again.
    let human = stationary_human(human_at_clearance(0.06), 0.0);
    let metrics = MetricsSpec::default();
    let base = SupervisorParams::default();
    let (receding, m_receding) = run_params(&human, &table1(), "optimal", 5.0, base, &metrics);
    let hold = |s: f64| SupervisorParams { restart: RestartRule::Hold, restart_hold_s: s, ..base };
    // A hold of 0 is today's rule, step for step.
    let (hold0, _) = run_params(&human, &table1(), "optimal", 5.0, hold(0.0), &metrics);
    assert_eq!((&hold0.q, &hold0.stops), (&receding.q, &receding.stops));
    let tr = base.reaction_time_s;
    // Receding releases at the first tick at rest.
    // A tick sees the stop ended at the first tick after the plant step that ended it: within
    // t_r + dt of its end.
    let next_tick = tr + PlantSpec::default().dt_s + 1e-9;
    let w = waits_at_rest(&receding);
    assert!(m_receding.r_stops > 2 && w.iter().all(|w| *w < next_tick), "{m_receding:?}: waits {w:?}");
    let dwell = SupervisorParams { restart_dwell_s: 0.2, ..base };
    for (label, params) in [("hold 0.2 s", hold(0.2)), ("dwell 0.2 s", dwell)] {
        let (trace, m) = run_params(&human, &table1(), "optimal", 5.0, params, &metrics);
        let waits = waits_at_rest(&trace);
        assert!(waits.len() >= 2, "{label}: still released, and stopped again: {m:?}");
        // The human stands clear of the rest zones: released at the first tick 0.2 s into the rest.
        for w in &waits {
            assert!(*w >= 0.2 - 1e-9 && *w < 0.2 + next_tick, "{label}: released {w} s after reaching rest");
        }
        assert!(
            m.r_stops < m_receding.r_stops,
            "{label}: {} stops against receding's {}",
            m.r_stops,
            m_receding.r_stops
        );
        assert!(m.r_idle_pct > m_receding.r_idle_pct + 5.0, "{label}: idle {} %", m.r_idle_pct);
        assert!(m.min_sep_moving_m.unwrap() > 0.0, "{label}");
    }
}

#[test]
fn hold_releases_only_after_its_window_was_clear_at_every_tick() {
    // The walking human on random tasks: before every release under `hold`, each tick of the
    // last restart_hold_s found the restart clear, with the robot at rest throughout.
    let robot = RobotModel::panda();
    let human = HumanModel::operator_p95();
    let tau = 0.15;
    let params = SupervisorParams { restart: RestartRule::Hold, restart_hold_s: tau, ..SupervisorParams::default() };
    let mut releases = 0;
    for sim in 0..6u64 {
        let task = random_task(&robot, &TaskSpec::default(), 9100 + sim).unwrap();
        let (trace, m) = run_params(&human, &task, "optimal", 120.0, params, &MetricsSpec::default());
        assert_eq!(m.status, RunStatus::Ok, "sim {sim}");
        assert!(m.min_sep_moving_m.unwrap() > 0.0, "sim {sim}");
        for release in trace.stops.iter().filter_map(|s| s.restarted_s) {
            let window: Vec<_> =
                trace.ticks.iter().filter(|t| t.t >= release - tau - 1e-9 && t.t <= release + 1e-9).collect();
            assert!(window.len() as f64 >= tau / params.reaction_time_s, "sim {sim}: {} ticks", window.len());
            for t in window {
                assert!(
                    t.mode == Mode::Stopped && t.decision.is_some() && !t.danger,
                    "sim {sim}: release at {release}, tick {t:?}"
                );
            }
            releases += 1;
        }
    }
    assert!(releases >= 3, "only {releases} releases: the test sees too few stops");
}

#[test]
fn r_stops_counts_engaged_stops_or_the_falling_edges_of_beta() {
    use safezones::metrics::StopCount;
    let edges = MetricsSpec { stop_count: StopCount::BetaEdges, ..MetricsSpec::default() };
    let engaged = MetricsSpec::default();
    let base = SupervisorParams::default();
    let lookahead = SupervisorParams { restart: RestartRule::Lookahead, ..base };
    // (human, supervisor, engaged stops, β's falling edges or None where equal to the stops)
    let far = stationary_human(5.0, 0.0);
    let overlapping = stationary_human(human_at_clearance(-0.02), 0.0);
    let chatter = stationary_human(human_at_clearance(0.06), 0.0);
    for (label, human, params, expect) in [
        ("far", &far, base, Some((0, 0))),
        // Danger at the first tick: β falls from 1 once, no stop is engaged (never started).
        ("overlapping", &overlapping, base, Some((0, 1))),
        // Lookahead keeps the robot at rest by a danger at every tick.
        ("chatter, lookahead", &chatter, lookahead, Some((0, 1))),
        // Receding: every stop follows a tick that released the robot, so each is one edge.
        ("chatter, receding", &chatter, base, None),
    ] {
        let (trace, a) = run_params(human, &table1(), "optimal", 5.0, params, &engaged);
        let b = run_metrics(&trace, &RobotModel::panda(), human, &edges);
        assert_eq!(a.r_stops, trace.stops.len(), "{label}");
        match expect {
            Some(e) => assert_eq!((a.r_stops, b.r_stops), e, "{label}"),
            None => assert!(a.r_stops > 2 && b.r_stops == a.r_stops, "{label}: {} and {}", a.r_stops, b.r_stops),
        }
        assert_eq!(b.idle_per_stop_s.is_some(), b.r_stops > 0, "{label}: idle per stop follows the count");
    }
}

/// The clearance between the robot at the Table 1 start pose and a stationary human at (x, 0).
fn start_clearance(x: f64) -> f64 {
    let robot = RobotModel::panda();
    let h = stationary_human(x, 0.0).state_at(0.0);
    min_clearance(&robot, &capsule_segments(&robot, &forward_kinematics(&robot, &JointVec::from(TABLE1[0]))), &h)
}

/// x at which a stationary human is `clearance` from the start pose (bisection; the clearance
/// grows with x beyond the base).
fn human_at_clearance(clearance: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 3.0);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if start_clearance(mid) < clearance {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

#[test]
fn a_stationary_human_far_away_never_stops_the_robot() {
    let human = stationary_human(5.0, 0.0);
    for strategy in ["optimal", "tentative", "iso-static"] {
        let (trace, m) = run(&human, &table1(), strategy, 30.0);
        assert_eq!(m.status, RunStatus::Ok, "{strategy}");
        assert_eq!(m.r_stops, 0, "{strategy}");
        assert!((m.t_time_s.unwrap() - 10.0).abs() < 1e-9, "{strategy}: T-TIME {:?}", m.t_time_s);
        assert_eq!(m.c_act_ws_pct, None, "{strategy}: the human never enters the workspace");
        assert_eq!(trace.waypoint_times.len(), 5);
        // The robot ends at the last waypoint.
        let q_end = trace.q.last().unwrap();
        assert!((q_end - JointVec::from(TABLE1[5])).amax() < 1e-3);
    }
}

#[test]
fn a_human_overlapping_the_start_pose_keeps_the_robot_at_rest_from_the_start() {
    // The start is certified like a restart: the robot never moves, so nothing is "while moving".
    let x = human_at_clearance(-0.02);
    let human = stationary_human(x, 0.0);
    for strategy in ["optimal", "tentative", "iso-static"] {
        let (trace, m) = run(&human, &table1(), strategy, 5.0);
        assert_eq!(m.status, RunStatus::Timeout, "{strategy}");
        assert_eq!(m.r_stops, 0, "{strategy}: never started, so never stopped");
        assert!(trace.mode.iter().all(|m| *m == Mode::Stopped), "{strategy}: at rest throughout");
        assert!(trace.dq.iter().all(|dq| dq.norm() < 1e-9), "{strategy}: the robot never moves");
        assert!(m.min_sep_moving_m.is_none(), "{strategy}: never moved, so no clearance while moving");
        assert!(m.min_sep_m.unwrap() < 0.0, "{strategy}: the human does overlap the robot");
        let standing = m.contacts.of(ContactClass::Standing);
        assert!((standing.duration_s - 5.0).abs() < 0.01, "{strategy}: contact standing {standing:?}");
        assert!(ContactClass::ALL.iter().all(|c| *c == ContactClass::Standing || m.contacts.of(*c).depth_m.is_none()));
    }
}

#[test]
fn a_human_just_outside_the_rest_zones_chatters_under_receding_and_waits_under_lookahead() {
    // 6 cm from the start pose: outside the zones at rest (r_v + v_h (t_r + t_s,min) ≈ r_v + 2.4 cm)
    // but inside them as soon as the robot moves.
    // Tentative's zones at rest are larger (its shortest candidate is t_s,wc/10 = 0.04 s: + 7.2 cm).
    for (strategy, clearance) in [("optimal", 0.06), ("tentative", 0.10)] {
        let human = stationary_human(human_at_clearance(clearance), 0.0);
        let (_, receding) = run_with(&human, &table1(), strategy, 5.0, RestartRule::Receding);
        assert!(receding.r_stops > 1 && receding.re_stops > 0, "{strategy}: receding {receding:?}");
        assert!(receding.min_sep_moving_m.unwrap() > 0.0, "{strategy}: safe even so");
        let (trace, lookahead) = run_with(&human, &table1(), strategy, 5.0, RestartRule::Lookahead);
        assert_eq!((lookahead.r_stops, lookahead.re_stops), (0, 0), "{strategy}: lookahead {lookahead:?}");
        assert!(trace.dq.iter().all(|dq| dq.norm() < 1e-9), "{strategy}: lookahead never releases the robot");
    }
}

#[test]
fn lookahead_releases_the_robot_once_a_walking_human_has_passed() {
    // Random tasks that the walking human interrupts: every stop of (1) and (2) is released
    // again and the task completes, safely. Approach (3)'s static 1.58 m zones grown by v_h·τ can
    // leave no free window on a lap (47 of Table 2's 100 runs time out under lookahead,
    // results/sweep-restart-rule), so for it only safety is asserted.
    let robot = RobotModel::panda();
    let human = HumanModel::operator_p95();
    for strategy in ["optimal", "tentative", "iso-static"] {
        let mut stopped_runs = 0;
        for sim in 0..6u64 {
            let task = random_task(&robot, &TaskSpec::default(), 9100 + sim).unwrap();
            let (trace, m) = run_with(&human, &task, strategy, 120.0, RestartRule::Lookahead);
            if strategy != "iso-static" {
                assert_eq!(m.status, RunStatus::Ok, "{strategy}, sim {sim}: the task completes");
                let released = trace.stops.iter().all(|s| s.restarted_s.is_some());
                assert!(released, "{strategy}, sim {sim}: every stop released");
            }
            // (3) may never have been released at all: nothing moved, nothing to protect.
            assert!(m.min_sep_moving_m.unwrap_or(f64::INFINITY) > 0.0, "{strategy}, sim {sim}");
            stopped_runs += (m.r_stops > 0) as usize;
        }
        assert!(stopped_runs >= 2, "{strategy}: the human stopped the robot in {stopped_runs} of 6 runs");
    }
}

fn assert_stops_are_clean(trace: &Trace, label: &str) {
    let robot = RobotModel::panda();
    for stop in &trace.stops {
        let i0 = (stop.engaged_s / trace.dt).round() as usize;
        // The end of the stop trajectory; the robot may be released right after it.
        let i1 = ((stop.engaged_s + stop.stop_time_s) / trace.dt).ceil() as usize + 1;
        // A stop the robot's safety layer cut short (the arm ran away from it) is braked, not
        // followed to its end.
        let cut = trace.fault.is_some_and(|f| f.at_s <= trace.t.get(i1).copied().unwrap_or(f64::INFINITY));
        if i1 >= trace.t.len() || cut {
            continue;
        }
        let q_start = trace.q_d[i0];
        assert!((trace.q_d[i1] - q_start).amax() < 1e-9, "{label}: the stop trajectory returns to its start");
        // A stop beyond the torque limits (a worst-case fallback) is clipped at tau_max and tracks
        // worse: its end state is checked only for feasible stops; every stop stays within the
        // joint limits.
        if stop.feasible {
            let err = (trace.q[i1] - q_start).amax();
            assert!(err < 2e-3, "{label}: stop at {} ends {err:e} rad from its start configuration", stop.engaged_s);
            // The computed-torque loop (50 rad/s) lags the hardest feasible stops by a few
            // hundredths of rad/s at their end (0.057 rad/s after 54 ms from 3.2 rad/s); the lag
            // decays with the loop's 20 ms time constant, so a robot still stopped two time
            // constants later has settled.
            assert!(trace.dq[i1].norm() < 0.1, "{label}: at rest after the stop: |dq| = {}", trace.dq[i1].norm());
            let i2 = i1 + (0.04 / trace.dt).round() as usize;
            if i2 < trace.t.len() && trace.mode[i1..=i2].iter().all(|m| *m == Mode::Stopped) {
                assert!(
                    trace.dq[i2].norm() < 0.01,
                    "{label}: settled 40 ms after the stop: |dq| = {}",
                    trace.dq[i2].norm()
                );
            }
        }
        for i in i0..i1 {
            assert!(
                robot.within_position_limits(&trace.q[i]),
                "{label}: joint limits during the stop at {}",
                stop.engaged_s
            );
        }
    }
}

#[test]
fn table1_task_with_the_walking_human() {
    let human = HumanModel::operator_p95();
    let mut t_times = Vec::new();
    for strategy in ["optimal", "tentative", "iso-static"] {
        let (trace, m) = run(&human, &table1(), strategy, 120.0);
        assert_eq!(m.status, RunStatus::Ok, "{strategy}");
        let sep = m.min_sep_moving_m.unwrap();
        assert!(sep > 0.0, "{strategy}: minimum clearance while moving {sep}");
        assert_eq!(trace.saturated_steps, 0, "{strategy}: no torque saturation");
        assert_stops_are_clean(&trace, strategy);
        println!(
            "Table 1, {strategy}: T-TIME {:.3} s, R-STOPS {}, min clearance {sep:.3} m",
            m.t_time_s.unwrap(),
            m.r_stops
        );
        t_times.push(m.t_time_s.unwrap());
    }
    assert!(t_times[2] > t_times[0] && t_times[2] > t_times[1], "approach 3 is slowest: {t_times:?}");
}

#[test]
fn random_tasks_keep_the_human_safe_under_every_strategy_and_restart_rule() {
    use rayon::prelude::*;
    let robot = RobotModel::panda();
    let human = HumanModel::operator_p95();
    let strategies = ["optimal", "tentative", "iso-static"];
    for rule in [RestartRule::Receding, RestartRule::Lookahead] {
        // 102 runs per rule: 34 random tasks under each strategy.
        let infeasible: (usize, usize) = (0..102u64)
            .into_par_iter()
            .map(|run| {
                let (sim, strategy) = (run / 3, strategies[(run % 3) as usize]);
                let label = format!("{rule:?}, {strategy}, sim {sim}");
                let task = random_task(&robot, &TaskSpec::default(), 9000 + sim).unwrap();
                // The experiments' release dwell (stage 5's, 0.15 s): with none, the default human
                // of stage 5 on task 9032 re-stops approach (1) 0.19 s into a restart with an
                // 11.6 ms stop that eq. (7) certifies with its 5 % torque margin and that the
                // controller's feedback on the restart's tracking error then clips for one step at
                // 100.65 % of tau_max on joint 3 (the margin is headroom, not a bound on the
                // feedback; docs/src/fidelity.md).
                let params = SupervisorParams { restart: rule, restart_dwell_s: 0.15, ..SupervisorParams::default() };
                let (trace, m) = run_params(&human, &task, strategy, 120.0, params, &MetricsSpec::default());
                // A run may time out (lookahead can keep approach 3's static zones waiting for a
                // free window that never comes), never diverge; it is safe whenever it moves.
                assert_ne!(m.status, RunStatus::Diverged, "{label}");
                if rule == RestartRule::Receding {
                    assert!(matches!(m.status, RunStatus::Ok | RunStatus::Fault), "{label}: {:?}", m.status);
                }
                // The robot's safety layer faults a run only where a stop the torque limits
                // cannot follow let the arm run away.
                if m.status == RunStatus::Fault {
                    assert!(trace.stops.iter().any(|s| !s.feasible), "{label}: faulted without an infeasible stop");
                }
                let sep = m.min_sep_moving_m.unwrap_or(f64::INFINITY);
                assert!(sep > 0.0, "{label}: minimum clearance while moving {sep}");
                // Every engaged stop ends at rest where it began, within the limits.
                assert_stops_are_clean(&trace, &label);
                // Stops the strategy found feasible need no torque beyond the limits at all; a
                // worst-case fallback (no feasible t_s existed) may be clipped at them.
                let engaged_feasible = trace.stops.iter().all(|s| s.feasible);
                if engaged_feasible {
                    assert_eq!(trace.saturated_steps, 0, "{label}: a feasible stop saturated");
                }
                ((!engaged_feasible) as usize, (m.status == RunStatus::Timeout) as usize)
            })
            .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1));
        println!(
            "{rule:?}: of 102 runs, {} engaged a worst-case fallback stop, {} timed out",
            infeasible.0, infeasible.1
        );
    }
}

/// The clearance minima and the contact times computed at every step, as the metrics would
/// without skipping any: (min while moving, min overall, contact with the robot standing [s],
/// contact while moving [s]). Standing: stopped or done, whatever the joint speed.
fn clearances_step_by_step(trace: &Trace, human: &HumanModel) -> (Option<f64>, Option<f64>, f64, f64) {
    let robot = RobotModel::panda();
    let (mut moving, mut all, mut standing_contact, mut moving_contact) = (None::<f64>, None::<f64>, 0usize, 0usize);
    for i in 0..trace.t.len() {
        let segs = capsule_segments(&robot, &forward_kinematics(&robot, &trace.q[i]));
        let c = min_clearance(&robot, &segs, &human.state_at(trace.t[i]));
        all = Some(all.map_or(c, |m| m.min(c)));
        let standing = trace.mode[i] == Mode::Stopped || trace.mode[i] == Mode::Done;
        if !standing {
            moving = Some(moving.map_or(c, |m| m.min(c)));
        }
        standing_contact += (standing && c <= 0.0) as usize;
        moving_contact += (!standing && c <= 0.0) as usize;
    }
    (moving, all, standing_contact as f64 * trace.dt, moving_contact as f64 * trace.dt)
}

#[test]
fn the_metrics_skip_only_steps_that_cannot_change_the_clearances() {
    // Walking human (approach 3 waits while he walks into the resting robot), random tasks, and a
    // stationary human overlapping the start pose (never moving: no clearance while moving).
    let walking = HumanModel::operator_p95();
    let robot = RobotModel::panda();
    let mut cases: Vec<(HumanModel, Task, &str)> = vec![
        (walking.clone(), table1(), "iso-static"),
        (walking.clone(), table1(), "optimal"),
        (stationary_human(human_at_clearance(-0.02), 0.0), table1(), "tentative"),
    ];
    for sim in 0..8 {
        cases.push((walking.clone(), random_task(&robot, &TaskSpec::default(), 700 + sim).unwrap(), "iso-static"));
    }
    let mut contact_runs = 0;
    for (human, task, strategy) in &cases {
        let (trace, m) = run(human, task, strategy, 40.0);
        let (moving, all, contact, moving_contact) = clearances_step_by_step(&trace, human);
        assert_eq!(m.min_sep_moving_m, moving, "{strategy}");
        assert_eq!(m.min_sep_m, all, "{strategy}");
        assert_eq!(m.contacts.of(ContactClass::Standing).duration_s, contact, "{strategy}");
        let classed: f64 = [ContactClass::WithinVh, ContactClass::BeyondVh, ContactClass::Sensing]
            .iter()
            .map(|c| m.contacts.of(*c).duration_s)
            .sum();
        assert!(
            (classed - moving_contact).abs() < 1e-9,
            "{strategy}: {classed} s classed of {moving_contact} s while moving"
        );
        contact_runs += (contact > 0.0) as usize;
    }
    assert!(contact_runs >= 2, "only {contact_runs} runs with contact at rest: the test sees no overlap");
}

/// `progress_pct` is the share of the nominal task done: 100 for a finished run; for a run cut
/// short by its timeout the share of the segments' nominal time its reference got through,
/// which grows with the timeout; with nobody near, exactly the elapsed share of the nominal
/// task (the reference follows it from t = 0).
#[test]
fn progress_is_the_share_of_the_nominal_task_done() {
    let far = stationary_human(6.0, 0.0);
    let task = table1();
    let nominal: f64 = task.segments().iter().map(|s| s.duration()).sum();
    let (_, finished) = run(&far, &task, "optimal", 60.0);
    assert_eq!((finished.status, finished.progress_pct), (RunStatus::Ok, 100.0));
    let (_, cut) = run(&far, &task, "optimal", 3.0);
    assert_eq!(cut.status, RunStatus::Timeout);
    // The last tick at or before 3 s sees the reference 3 s into the task (ticks every 5 ms).
    let expected = 100.0 * 3.0 / nominal;
    assert!((cut.progress_pct - expected).abs() < 100.0 * 0.0051 / nominal, "{} vs {expected}", cut.progress_pct);
    // A human 6 cm from the arm: it starts, stops for good and stays there, so its progress is
    // where the stop left it — above 0, below the free run's at the same time, and the same
    // whether the run is cut at 2 or at 4 s (a later timeout never moves it back).
    let near = stationary_human(human_at_clearance(0.06), 0.0);
    let (_, short) = run(&near, &task, "optimal", 2.0);
    let (_, long) = run(&near, &task, "optimal", 4.0);
    assert!(short.status == RunStatus::Timeout && long.status == RunStatus::Timeout);
    assert!(short.progress_pct > 0.0 && short.progress_pct < 100.0 * 2.0 / nominal, "{short:?}");
    assert_eq!(short.progress_pct, long.progress_pct, "no progress while stopped");
}
