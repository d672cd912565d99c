//! Complete simulations: scenarios with a stationary human, the paper's Table 1 task, and
//! random tasks under every strategy (safety guarantee, no divergence, stops on the trace).
mod common;
use common::TABLE1;

use std::path::Path;

use safezones::human::HumanModel;
use safezones::metrics::{run_metrics, RunMetrics, IDLE_SPEED_RADPS};
use safezones::robot::RobotModel;
use safezones::safety::strategies::find_strategy;
use safezones::safety::{Mode, SupervisorParams};
use safezones::sim::{run_episode, ControllerSpec, EpisodeSetup, PlantSpec, RunStatus, Trace};
use safezones::trajectory::{random_task, Task, TaskSpec};
use safezones::JointVec;

fn table1() -> Task {
    Task { waypoints: TABLE1.iter().map(|w| JointVec::from(*w)).collect(), segment_s: 2.0 }
}

fn stationary_human(x: f64, y: f64) -> HumanModel {
    let text = include_str!("../humans/operator-p95.toml");
    let start = text.find("[motion]").unwrap();
    let text =
        format!("{}[motion]\ntype = \"stationary\"\nposition_m = [{x}, {y}]\nheading_rad = 3.14159\n", &text[..start]);
    HumanModel::from_toml_str(Path::new("humans/stationary.toml"), &text).unwrap()
}

fn run(human: &HumanModel, task: &Task, strategy: &str, timeout_s: f64) -> (Trace, RunMetrics) {
    let robot = RobotModel::panda();
    let setup = EpisodeSetup {
        robot: &robot,
        human,
        plant: PlantSpec::default(),
        controller: ControllerSpec::default(),
        supervisor: SupervisorParams::default(),
        timeout_s,
    };
    let s = (find_strategy(strategy).unwrap().build)(&toml::Table::new()).unwrap();
    let trace = run_episode(&setup, task, s.as_ref());
    let m = run_metrics(&trace, &robot, human);
    (trace, m)
}

#[test]
fn a_stationary_human_far_away_never_stops_the_robot() {
    let human = stationary_human(3.0, 0.0);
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
fn a_stationary_human_beside_the_base_keeps_the_robot_stopped() {
    // Torso surface 2 cm from the base capsule: inside every strategy's zones at rest.
    let human = stationary_human(0.24, 0.0);
    for strategy in ["optimal", "tentative", "iso-static"] {
        let (trace, m) = run(&human, &table1(), strategy, 20.0);
        assert_eq!(m.status, RunStatus::Timeout, "{strategy}");
        assert_eq!(m.t_time_s, None);
        assert_eq!(m.r_stops, 1, "{strategy}: one stop, never released");
        let stopped_at = trace.mode.iter().position(|m| *m == Mode::Stopped).expect("the robot stops");
        assert!(trace.mode[stopped_at..].iter().all(|m| *m == Mode::Stopped), "{strategy}: never restarts");
        let settled = stopped_at + 200;
        assert!(trace.dq[settled..].iter().all(|dq| dq.norm() < IDLE_SPEED_RADPS), "{strategy}: idle after the stop");
    }
}

fn assert_stops_are_clean(trace: &Trace, label: &str) {
    let robot = RobotModel::panda();
    for stop in &trace.stops {
        let i0 = (stop.engaged_s / trace.dt).round() as usize;
        // The end of the stop trajectory; the robot may be released right after it.
        let i1 = ((stop.engaged_s + stop.stop_time_s) / trace.dt).ceil() as usize + 1;
        if i1 >= trace.t.len() {
            continue;
        }
        let q_start = trace.q_d[i0];
        assert!((trace.q_d[i1] - q_start).amax() < 1e-9, "{label}: the stop trajectory returns to its start");
        let err = (trace.q[i1] - q_start).amax();
        assert!(err < 2e-3, "{label}: stop at {} ends {err:e} rad from its start configuration", stop.engaged_s);
        assert!(trace.dq[i1].norm() < 0.05, "{label}: at rest after the stop: |dq| = {}", trace.dq[i1].norm());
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
fn random_tasks_keep_the_human_safe_under_every_strategy() {
    let robot = RobotModel::panda();
    let human = HumanModel::operator_p95();
    for strategy in ["optimal", "tentative", "iso-static"] {
        let mut infeasible_stops = 0;
        for sim in 0..20u64 {
            let task = random_task(&robot, &TaskSpec::default(), 9000 + sim).unwrap();
            let (trace, m) = run(&human, &task, strategy, 120.0);
            assert_ne!(m.status, RunStatus::Diverged, "{strategy}, sim {sim}");
            assert_eq!(m.status, RunStatus::Ok, "{strategy}, sim {sim}");
            let sep = m.min_sep_moving_m.unwrap();
            assert!(sep > 0.0, "{strategy}, sim {sim}: minimum clearance while moving {sep}");
            // Every engaged stop ends at rest where it began, within the limits.
            assert_stops_are_clean(&trace, &format!("{strategy}, sim {sim}"));
            // Stops the strategy found feasible need no torque beyond the limits at all; a
            // worst-case fallback (no feasible t_s existed) may be clipped at them.
            let engaged_feasible = trace
                .ticks
                .iter()
                .filter(|t| t.danger && t.mode != Mode::Stopped)
                .all(|t| t.decision.is_some_and(|d| d.feasible));
            if engaged_feasible {
                assert_eq!(trace.saturated_steps, 0, "{strategy}, sim {sim}: a feasible stop saturated");
            } else {
                infeasible_stops += 1;
            }
        }
        println!("{strategy}: {infeasible_stops} of 20 runs engaged a worst-case fallback stop");
    }
}
