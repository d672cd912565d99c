//! `free-final` and its glide stop: the closed-form choice of q_f (its braking bound, its
//! monotone velocity), its search against a dense scan, its exact joint-limit set, and every
//! stop it chooses tracked through controller and plant within the torque and joint limits,
//! on random states that include ones where approach (1) can only fall back; and a user's
//! strategy with a stop of its own, run end to end.
mod common;
use common::strategy;

use safezones::human::HumanModel;
use safezones::metrics::{run_metrics, MetricsSpec};
use safezones::robot::{RneaData, RobotModel};
use safezones::safety::stop::{joint_limit_intervals, stop_is_feasible, StopFamily, StopTrajectory};
use safezones::safety::strategies::{Decision, DecisionContext, StopStrategy};
use safezones::safety::Mode;
use safezones::safety::SupervisorParams;
use safezones::sim::{
    build_plant, run_episode, track_reference, ControllerSpec, EpisodeSetup, PlantEffects, PlantSpec, RunStatus,
    TrackingController,
};
use safezones::trajectory::JointState;
use safezones::JointVec;

fn decide(s: &dyn StopStrategy, start: &JointState, params: &SupervisorParams, t_human: f64) -> Decision {
    common::with_ctx(&[*start; 3], t_human, params, |ctx| s.decide(ctx))
}

/// Random states at least `inset` \[rad\] inside the joint limits, with velocities up to their
/// limits and accelerations up to half theirs.
fn random_states(n: usize, seed: u64, inset: f64) -> Vec<JointState> {
    let robot = RobotModel::panda();
    let inset = JointVec::repeat(inset);
    let (lo, hi) = (robot.limits.q_min + inset, robot.limits.q_max - inset);
    let mut rng = common::Rng(seed);
    (0..n)
        .map(|_| {
            let q = rng.joint_vec(&lo, &hi);
            let dq = rng.symmetric(&robot.limits.dq_max);
            let ddq = rng.symmetric(&robot.limits.ddq_max) * 0.5;
            JointState { q, dq, ddq }
        })
        .collect()
}

/// max over 2,001 instants of |ddq_i| for joint `i`.
fn peak_acceleration(stop: &StopTrajectory, i: usize) -> f64 {
    (0..=2000).map(|k| stop.eval(stop.duration() * k as f64 / 2000.0).ddq[i].abs()).fold(0.0, f64::max)
}

#[test]
fn the_glide_meets_the_braking_bound_every_final_configuration_obeys_and_never_reverses() {
    let mut rng = common::Rng(41);
    let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-9 * scale.max(1.0);
    for start in random_states(200, 3, 0.0) {
        let t_s = rng.uniform(0.02, 0.4);
        let glide = StopTrajectory::of(StopFamily::Glide, &start, t_s);
        let q_f = start.q + start.dq * (t_s / 2.0) + start.ddq * (t_s * t_s / 20.0);
        assert_eq!(glide.final_configuration(), q_f);
        assert_eq!(glide.eval(0.0), start, "the quintic starts at the predicted state, to the bit");
        let end = glide.eval(t_s);
        let half = glide.eval(t_s / 2.0);
        for i in 0..7 {
            assert!(close(end.q[i], q_f[i], 1.0) && end.dq[i].abs() < 1e-9 && end.ddq[i].abs() < 1e-7, "{end:?}");
            // At s = 1/2 every quintic to rest has this acceleration, whatever its q_f.
            let bound = -1.5 * start.dq[i] / t_s - start.ddq[i] / 4.0;
            assert!(close(half.ddq[i], bound, bound.abs()), "joint {i}: {} vs {bound}", half.ddq[i]);
        }
        // So no other final configuration brakes less hard at its peak: perturb q_f.
        let other_q = q_f + rng.symmetric(&JointVec::repeat(0.2));
        let other = StopTrajectory::to_rest_at(&start, other_q, t_s, 0.5);
        for i in 0..7 {
            let bound = (1.5 * start.dq[i] / t_s + start.ddq[i] / 4.0).abs();
            assert!(peak_acceleration(&other, i) >= bound * (1.0 - 1e-9), "joint {i}");
        }
        // Without an initial acceleration the glide brakes at most 1.5 |dq|/t_s (the bound
        // itself) and each joint's velocity keeps its sign to rest; the paper's stop peaks near
        // 3.94 |dq|/t_s and reverses.
        let coasting = JointState { ddq: JointVec::zeros(), ..start };
        let glide = StopTrajectory::of(StopFamily::Glide, &coasting, t_s);
        let back = StopTrajectory::of(StopFamily::ReturnToStart, &coasting, t_s);
        for i in 0..7 {
            let v = coasting.dq[i];
            let peak = peak_acceleration(&glide, i);
            assert!(close(peak, 1.5 * v.abs() / t_s, peak), "joint {i}: {peak} vs {}", 1.5 * v.abs() / t_s);
            assert!((0..=2000).all(|k| glide.eval(t_s * k as f64 / 2000.0).dq[i] * v >= -1e-12));
            let back_peak = peak_acceleration(&back, i);
            assert!((back_peak - 3.94 * v.abs() / t_s).abs() <= 0.01 * v.abs() / t_s, "joint {i}: {back_peak}");
        }
    }
}

#[test]
fn the_glides_joint_limit_set_is_exactly_what_sampling_it_finds() {
    // joint_limit_intervals uses the glide's position polynomials in closed form; here they meet
    // the quintic itself, at the samples the feasibility check uses, on states next to a limit.
    let robot = RobotModel::panda();
    let params = SupervisorParams::default();
    let (t_lo, t_hi, n) = (params.stop_time_min_s, params.stop_time_worst_case_s, params.feasibility_samples);
    let mut rng = common::Rng(77);
    let (mut capped, mut states) = (0, 0);
    for mut start in random_states(600, 13, 0.0) {
        // Put the fastest joint 0–0.1 rad before the limit it is heading to.
        let i = (0..7).max_by(|&a, &b| start.dq[a].abs().total_cmp(&start.dq[b].abs())).unwrap();
        let gap = rng.uniform(0.0, 0.1);
        start.q[i] = if start.dq[i] > 0.0 { robot.limits.q_max[i] - gap } else { robot.limits.q_min[i] + gap };
        let set = joint_limit_intervals(&robot, StopFamily::Glide, &start, t_lo, t_hi, n);
        assert!(set.windows(2).all(|w| w[0].1 < w[1].0), "ascending and disjoint: {set:?}");
        capped += set.last().is_some_and(|l| l.1 < t_hi) as usize;
        for j in 0..=1950 {
            let t = t_lo + (t_hi - t_lo) * j as f64 / 1950.0;
            if set.iter().any(|&(a, b)| (t - a).abs() < 1e-9 || (t - b).abs() < 1e-9) {
                continue;
            }
            let stop = StopTrajectory::of(StopFamily::Glide, &start, t);
            let within = (0..n).all(|k| {
                let q = stop.eval(t * k as f64 / (n - 1) as f64).q;
                (0..7).all(|i| q[i] >= robot.limits.q_min[i] && q[i] <= robot.limits.q_max[i])
            });
            assert_eq!(set.iter().any(|&(a, b)| a <= t && t <= b), within, "t = {t} in {set:?} at {start:?}");
        }
        states += 1;
    }
    assert!(states == 600 && capped > 200, "the glide runs into the limit it heads to: {capped} capped sets");
}

#[test]
fn free_final_finds_the_smallest_feasible_glide() {
    let robot = RobotModel::panda();
    let params = SupervisorParams::default();
    let free = strategy("free-final");
    let mut rnea = RneaData::default();
    let (lo, hi, n, margin) =
        (params.stop_time_min_s, params.stop_time_worst_case_s, params.feasibility_samples, params.torque_margin);
    let mut compared = 0;
    for (k, start) in random_states(300, 17, 0.05).iter().enumerate() {
        let d = decide(free.as_ref(), start, &params, 0.1 * k as f64);
        let mut feasible =
            |t: f64| stop_is_feasible(&robot, &mut rnea, &StopTrajectory::of(StopFamily::Glide, start, t), n, margin);
        let truth = common::dense_scan_with(&mut feasible, lo, hi);
        assert_eq!(d.stop, StopTrajectory::of(StopFamily::Glide, start, d.stop_time_s()), "the glide of its t_s");
        match truth {
            Some(b) => {
                assert_eq!(d.feasible, Some(true), "the scan found {b}");
                assert!((d.stop_time_s() - b).abs() <= 1.5e-4, "free-final {} vs dense scan {b}", d.stop_time_s());
                assert!(feasible(d.stop_time_s()));
                compared += 1;
            }
            None => assert_eq!((d.feasible, d.stop_time_s()), (Some(false), hi), "falls back to t_s,wc"),
        }
    }
    assert!(compared >= 295, "{compared} of 300 states have a feasible glide");
}

#[test]
fn every_stop_free_final_chooses_is_tracked_within_the_torque_and_joint_limits_even_where_optimal_falls_back() {
    let robot = RobotModel::panda();
    let params = SupervisorParams::default();
    let (free, optimal) = (strategy("free-final"), strategy("optimal"));
    let (mut tracked, mut optimal_fell_back) = (0, 0);
    for (k, start) in random_states(400, 23, 0.3).iter().enumerate() {
        let d1 = decide(optimal.as_ref(), start, &params, 0.1 * k as f64);
        let d = decide(free.as_ref(), start, &params, 0.1 * k as f64);
        let fell_back = d1.feasible == Some(false);
        // All of (1)'s fallbacks, and every eighth state besides.
        if !(fell_back || k % 8 == 0) {
            continue;
        }
        assert_eq!(d.feasible, Some(true), "free-final found no feasible stop at {start:?}");
        assert!(d.stop_time_s() < d1.stop_time_s(), "{} vs optimal {}", d.stop_time_s(), d1.stop_time_s());
        optimal_fell_back += fell_back as usize;
        // The stop tracked on the rapier plant from the state it starts at, then held at rest.
        let mut plant = build_plant(&PlantSpec::default(), &robot, PlantEffects::ALL);
        let mut controller = TrackingController::new(&ControllerSpec::default());
        let stop = d.stop;
        let trace = track_reference(&robot, plant.as_mut(), &mut controller, |t| stop.eval(t), stop.duration() + 0.1);
        assert!(controller.peak_demand_ratio <= 1.0, "demanded {} of tau_max", controller.peak_demand_ratio);
        assert_eq!(trace.saturated_steps, 0);
        for q in &trace.q {
            assert!((0..7).all(|i| q[i] >= robot.limits.q_min[i] && q[i] <= robot.limits.q_max[i]), "{q:?}");
        }
        let end = trace.t.iter().position(|&t| t >= stop.duration()).unwrap();
        let (q_last, dq_last) = (trace.q.last().unwrap(), trace.dq.last().unwrap());
        assert!(trace.dq[end].amax() < 0.1, "at the end of the stop |dq| = {}", trace.dq[end].amax());
        assert!(dq_last.amax() < 0.01, "at rest 0.1 s later: |dq| = {}", dq_last.amax());
        assert!((q_last - stop.final_configuration()).amax() < 1e-3, "came to rest at its q_f");
        tracked += 1;
    }
    assert!(
        tracked >= 50 && optimal_fell_back >= 10,
        "{tracked} stops tracked, {optimal_fell_back} where (1) fell back"
    );
}

/// The paper's Table 1 task with the default walking human, on the default set-up.
fn table1_episode(strategy: &dyn StopStrategy, timeout_s: f64) -> safezones::sim::Trace {
    let (robot, human) = (RobotModel::panda(), HumanModel::operator_p95());
    let setup = EpisodeSetup::with_defaults(&robot, &human, SupervisorParams::default(), timeout_s);
    run_episode(&setup, &common::table1(), strategy)
}

/// A user's strategy with a stop of its own (the README's example): a fixed 0.15 s stop that
/// coasts to rest at q + dq·t_s/2, feasibility checked, directed zones.
struct Coast;

impl StopStrategy for Coast {
    fn decide(&self, ctx: &mut DecisionContext<'_>) -> Decision {
        let t_s = 0.15;
        let start = *ctx.stop_start();
        let stop = StopTrajectory::to_rest_at(&start, start.q + start.dq * (0.5 * t_s), t_s, 0.5);
        let feasible = ctx.stop_feasible(&stop);
        ctx.decision(stop, ctx.zone_radii(&stop, true), Some(feasible))
    }
}

#[test]
fn a_users_strategy_with_its_own_stop_is_engaged_rested_at_its_final_configuration_and_restarted() {
    let (robot, human) = (RobotModel::panda(), HumanModel::operator_p95());
    let trace = table1_episode(&Coast, 60.0);
    assert_eq!(trace.status, RunStatus::Ok);
    assert!(trace.stops.len() >= 2, "{} stops", trace.stops.len());
    let mut moved_on = 0;
    for s in &trace.stops {
        assert_eq!(s.stop_time_s, 0.15);
        let q_f = JointVec::from(s.final_q);
        // The first step of the stop: its engagement time is a tick's, which may lie a rounding
        // error after the plant step of the same instant.
        let engaged = trace.t.iter().position(|&t| t >= s.engaged_s - 1e-9).unwrap();
        let engaged = (engaged..trace.t.len()).find(|&k| trace.mode[k] == Mode::Stopping).unwrap();
        // Where the stop began (its reference), and where it rests: q_f, not the start.
        moved_on += ((q_f - trace.q_d[engaged]).amax() > 1e-3) as usize;
        let rest: Vec<usize> = (engaged..trace.t.len())
            .take_while(|&k| trace.mode[k] != Mode::Restarting && trace.mode[k] != Mode::Tracking)
            .filter(|&k| trace.mode[k] == Mode::Stopped)
            .collect();
        assert!(!rest.is_empty(), "the stop at {} s comes to rest", s.engaged_s);
        for &k in &rest {
            assert_eq!(trace.q_d[k], q_f, "at rest the reference is the stop's q_f");
        }
        let last = *rest.last().unwrap();
        assert!((trace.q[last] - q_f).amax() < 1e-3, "the arm rests at q_f: {}", (trace.q[last] - q_f).amax());
        assert!(s.restarted_s.is_some(), "and is restarted from there");
    }
    assert!(moved_on >= 2, "the stops end where the strategy chose, away from their start");
    let m = run_metrics(&trace, &robot, &human, &MetricsSpec::default());
    assert!(m.min_sep_moving_m.is_some_and(|d| d > 0.0), "clearance while moving {:?}", m.min_sep_moving_m);
}

/// A strategy whose stop starts at t0 instead of t0 + t_r: a programming error the supervisor
/// refuses (the run ends `diverged` with the message).
struct Elsewhere;

impl StopStrategy for Elsewhere {
    fn decide(&self, ctx: &mut DecisionContext<'_>) -> Decision {
        let stop = StopTrajectory::of(StopFamily::ReturnToStart, &ctx.reaction[0], 0.2);
        ctx.decision(stop, ctx.zone_radii(&stop, true), None)
    }
}

#[test]
fn a_stop_that_does_not_start_at_the_predicted_state_is_refused() {
    let trace = table1_episode(&Elsewhere, 5.0);
    assert_eq!(trace.status, safezones::sim::RunStatus::Diverged);
    let cause = trace.diverged_cause.unwrap();
    assert!(cause.contains("the strategy chose a stop that does not start at the predicted state"), "{cause}");
}
