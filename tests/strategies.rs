//! Stopping strategies against brute force: `optimal` vs a dense scan (along random tasks, and
//! held out near the joint limits with feasible intervals narrower than its grid), the exact
//! joint-limit set vs sampling, `tentative` vs its candidates, fallbacks, and the ordering of
//! the zones of approaches 1–3 at identical states.
mod common;
use common::{dense_scan_with, with_ctx};

use safezones::human::HumanModel;
use safezones::robot::{capsule_segments, forward_kinematics, RneaData, RobotModel};
use safezones::safety::stop::{
    check_stop, joint_limit_intervals, sample_load, sample_order, stop_is_feasible, stop_trajectory, StopFamily,
};
use safezones::safety::strategies::iso_static::IsoStatic;
use safezones::safety::strategies::optimal::Optimal;
use safezones::safety::strategies::tentative::Tentative;
use safezones::safety::strategies::StopStrategy;
use safezones::safety::zones::stop_distances;
use safezones::safety::SupervisorParams;
use safezones::trajectory::{random_task, JointState, TaskSpec};
use safezones::JointVec;

/// Reaction states (t0, t0 + t_r/2, t0 + t_r) along the nominal trajectories of random tasks.
fn sample_states(n_tasks: u64, per_task: usize) -> Vec<[JointState; 3]> {
    let robot = RobotModel::panda();
    let mut out = Vec::new();
    for seed in 0..n_tasks {
        let nominal = random_task(&robot, &TaskSpec::default(), 7000 + seed).unwrap().nominal();
        for k in 0..per_task {
            let t = nominal.duration() * (k as f64 + 0.37) / per_task as f64;
            out.push([nominal.eval(t), nominal.eval(t + 0.0025), nominal.eval(t + 0.005)]);
        }
    }
    out
}

/// The smallest feasible stop time by scanning [t_min, t_wc] in 1 ms steps, refined in 0.05 ms
/// steps below the first feasible point.
fn dense_scan(start: &JointState, params: &SupervisorParams) -> Option<f64> {
    let robot = RobotModel::panda();
    let mut rnea = RneaData::default();
    let feasible = |t: f64| {
        stop_is_feasible(
            &robot,
            &mut rnea,
            &stop_trajectory(start, t),
            params.feasibility_samples,
            params.torque_margin,
        )
    };
    dense_scan_with(feasible, params.stop_time_min_s, params.stop_time_worst_case_s)
}

#[test]
fn optimal_finds_the_smallest_feasible_stop_time() {
    let params = SupervisorParams::default();
    let optimal = Optimal::default();
    let states = sample_states(50, 20);
    assert!(states.len() >= 1000);
    let (mut compared, mut none) = (0, 0);
    for reaction in &states {
        let found = with_ctx(reaction, 0.0, &params, |ctx| optimal.minimise(ctx, params.stop_time_worst_case_s));
        let truth = dense_scan(&reaction[2], &params);
        match (found, truth) {
            (Some(a), Some(b)) => {
                // Tolerance: bisection 1e-4 s plus the scan's own 5e-5 s resolution.
                assert!((a - b).abs() <= 1.5e-4, "optimal {a} vs dense scan {b} at {:?}", reaction[2]);
                compared += 1;
            }
            (None, None) => none += 1,
            (a, b) => panic!("optimal {a:?} vs dense scan {b:?} at {:?}", reaction[2]),
        }
    }
    assert!(compared > 900, "{compared} states with a feasible stop, {none} without");
}

/// The search a run makes: warm-started from the previous tick's stop time, just below, just
/// above and farther from the answer on either side (the secant from t_s,prev, its
/// certification and its fallbacks), against the same dense scan; every stop it returns is
/// feasible.
#[test]
fn optimal_warm_started_near_the_answer_finds_the_smallest_feasible_stop_time() {
    let params = SupervisorParams::default();
    let optimal = Optimal::default();
    let robot = RobotModel::panda();
    let mut rnea = RneaData::default();
    let states = sample_states(20, 20);
    let offsets = [-2e-2, -3e-3, -6e-4, -5e-5, 5e-5, 7e-4, 3e-3, 2e-2];
    let mut compared = 0;
    for reaction in &states {
        let Some(truth) = dense_scan(&reaction[2], &params) else { continue };
        for off in offsets {
            let t_prev = (truth + off).clamp(params.stop_time_min_s, params.stop_time_worst_case_s);
            let found = with_ctx(reaction, 0.0, &params, |ctx| optimal.minimise(ctx, t_prev))
                .unwrap_or_else(|| panic!("nothing found from t_prev {t_prev}, dense scan {truth}"));
            assert!((found - truth).abs() <= 1.5e-4, "optimal {found} from t_prev {t_prev} vs dense scan {truth}");
            let stop = stop_trajectory(&reaction[2], found);
            assert!(stop_is_feasible(&robot, &mut rnea, &stop, params.feasibility_samples, params.torque_margin));
            compared += 1;
        }
    }
    assert!(compared > 2500, "{compared} searches compared");
}

/// `check_stop` gives `stop_is_feasible`'s verdict whichever sample it starts from, and the
/// violation it reports is the one a sample-by-sample scan in its order finds first (the
/// samples after the first are evaluated four at a time): the same sample and the same load to
/// the bit, for sample counts that leave every remainder of four.
#[test]
fn the_stop_check_names_the_first_violating_sample_and_its_verdict_ignores_the_order() {
    let params = SupervisorParams::default();
    let robot = RobotModel::panda();
    let mut rnea = RneaData::default();
    let (mut violations, mut later, mut feasible) = (0, 0, 0);
    for reaction in sample_states(10, 10) {
        for t_s in [0.01, 0.03, 0.06, 0.1, 0.2, 0.4] {
            let stop = stop_trajectory(&reaction[2], t_s);
            for n in [2, 3, 4, 5, 20, 23] {
                let verdict = stop_is_feasible(&robot, &mut rnea, &stop, n, params.torque_margin);
                for first in [None, Some(0), Some(7), Some(n - 1), Some(n + 3)] {
                    let r = check_stop(&robot, &mut rnea, &stop, n, params.torque_margin, first);
                    assert_eq!(r.is_ok(), verdict, "t_s {t_s} n {n} first {first:?}");
                    let peak = first.filter(|&k| k < n).map_or(stop.braking_peak(), |k| k as f64 / (n - 1) as f64);
                    let scan = sample_order(n, peak).enumerate().find_map(|(i, k)| {
                        let load = sample_load(&robot, &mut rnea, &stop, k, n, params.torque_margin);
                        load.violated.then_some((i, k, load.ratio))
                    });
                    let found = r.err().map(|v| (v.sample, v.load.to_bits()));
                    assert_eq!(found, scan.map(|(_, k, x)| (k, x.to_bits())), "t_s {t_s} n {n} first {first:?}");
                    if let Some((i, _, ratio)) = scan {
                        assert!(ratio > 1.0);
                        violations += 1;
                        later += (i > 0) as usize;
                    }
                }
                feasible += verdict as usize;
            }
        }
    }
    // Violations beyond the first sample visited are the ones evaluated in lanes.
    assert!(
        violations > 500 && later > 50 && feasible > 300,
        "{violations} violations ({later} later), {feasible} feasible"
    );
}

#[test]
fn optimal_with_a_heavy_smoothness_weight_stays_at_the_previous_stop_time() {
    // With w1 > w0 the objective decreases towards t_s,prev: a feasible t_s,prev is optimal.
    let params = SupervisorParams::default();
    let sticky = Optimal { w0: 1.0, w1: 2.0, ..Optimal::default() };
    let states = sample_states(5, 10);
    let mut sticking = 0;
    for reaction in &states {
        let smallest = with_ctx(reaction, 0.0, &params, |ctx| Optimal::default().minimise(ctx, 0.4));
        let Some(smallest) = smallest else { continue };
        let prev = (smallest + 0.05).min(0.4);
        let feasible_prev = with_ctx(reaction, 0.0, &params, |ctx| ctx.feasible(prev));
        let chosen = with_ctx(reaction, 0.0, &params, |ctx| sticky.minimise(ctx, prev)).unwrap();
        if feasible_prev {
            assert!((chosen - prev).abs() < 1e-12, "chose {chosen}, t_prev {prev} is feasible");
            sticking += 1;
        }
        assert!(chosen >= smallest - 1e-4);
    }
    assert!(sticking >= 25, "only {sticking} of {} states had a feasible t_s,prev to stick to", states.len());
}

#[test]
fn tentative_returns_the_first_feasible_candidate() {
    let params = SupervisorParams::default();
    let tentative = Tentative { candidates: 10 };
    for reaction in &sample_states(20, 10) {
        let chosen = with_ctx(reaction, 0.0, &params, |ctx| tentative.first_feasible(ctx));
        let robot = RobotModel::panda();
        let mut rnea = RneaData::default();
        let brute = (1..=10).map(|j| 0.4 * j as f64 / 10.0).find(|&t| {
            stop_is_feasible(
                &robot,
                &mut rnea,
                &stop_trajectory(&reaction[2], t),
                params.feasibility_samples,
                params.torque_margin,
            )
        });
        assert_eq!(chosen, brute);
    }
}

#[test]
fn both_fall_back_to_the_worst_case_when_nothing_is_feasible() {
    // Far beyond the velocity limits no stop within 0.4 s meets the torque limits.
    let q = JointVec::from([0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0]);
    let fast = JointState { q, dq: JointVec::repeat(30.0), ddq: JointVec::zeros() };
    let reaction = [fast; 3];
    let params = SupervisorParams::default();
    for name in ["optimal", "tentative"] {
        let s = common::strategy(name);
        let d = with_ctx(&reaction, 0.0, &params, |ctx| s.decide(ctx));
        assert_eq!(d.stop_time_s(), 0.4, "{name}");
        assert_eq!(d.feasible, Some(false), "{name}");
    }
}

#[test]
fn directed_stop_distances_never_exceed_undirected_ones_and_radii_cover_the_capsules() {
    let robot = RobotModel::panda();
    let human = HumanModel::operator_p95();
    let params = SupervisorParams::default();
    for (i, reaction) in sample_states(20, 10).iter().enumerate() {
        let h = human.state_at(0.05 * i as f64);
        for t_s in [0.02, 0.1, 0.4] {
            let stop = stop_trajectory(&reaction[2], t_s);
            let directed = stop_distances(&robot, &stop, params.zone_samples, Some((&h, &params)));
            let undirected = stop_distances(&robot, &stop, params.zone_samples, None);
            for k in 0..4 {
                assert!(directed[k] <= undirected[k] + 1e-12, "capsule {k}: {} > {}", directed[k], undirected[k]);
            }
            // The base capsule (frame 0 to frame 2's origin, on the fixed axis) never moves; the
            // others do in a stop from a moving state, towards the human or not.
            assert_eq!((directed[0], undirected[0]), (0.0, 0.0), "state {i}, t_s {t_s}: the base capsule moved");
            assert!(undirected[1..].iter().sum::<f64>() > 0.0, "state {i}, t_s {t_s}: the arm did not move");
        }
        let radii = with_ctx(reaction, 0.05 * i as f64, &params, |ctx| ctx.dynamic_radii(0.1, true));
        for k in 0..4 {
            assert!(radii[k] >= robot.capsules[k].radius, "r_SZ,{k} = {} < r_v", radii[k]);
        }
    }
}

#[test]
fn iso_static_radius_is_the_papers_value() {
    let robot = RobotModel::panda();
    let r = IsoStatic { human_speed_mps: 2.0, robot_speed_mps: 1.7 }.radius(&robot, &SupervisorParams::default());
    // 0.085 + (2.0 + 1.7)(0.005 + 0.4) = 1.5835 m; the paper prints 1.583.
    assert!((r - 1.5835).abs() < 1e-12, "{r}");
    assert_eq!((r * 1000.0).floor() / 1000.0, 1.583);
}

#[test]
fn zones_of_approach_1_are_never_larger_than_approach_2_and_both_below_approach_3() {
    let params = SupervisorParams::default();
    let names = ["optimal", "tentative", "iso-static"];
    let strategies: Vec<Box<dyn StopStrategy>> = names.iter().map(|n| common::strategy(n)).collect();
    let mut checked = 0;
    for (i, reaction) in sample_states(30, 10).iter().enumerate() {
        let t_h = 0.033 * i as f64;
        let d: Vec<_> = strategies.iter().map(|s| with_ctx(reaction, t_h, &params, |ctx| s.decide(ctx))).collect();
        if !(d[0].feasible == Some(true) && d[1].feasible == Some(true)) {
            continue;
        }
        checked += 1;
        assert!(d[0].stop_time_s() <= d[1].stop_time_s() + 1e-12);
        for k in 0..4 {
            assert!(d[0].radii_m[k] <= d[1].radii_m[k] + 1e-12, "state {i}, capsule {k}: {:?} vs {:?}", d[0], d[1]);
            assert!(d[1].radii_m[k] < d[2].radii_m[k], "state {i}, capsule {k}");
        }
    }
    assert!(checked > 250, "{checked} states compared");
}

/// Whether every sampled position of the stop of `t_s` lies within the joint limits.
fn joints_within_limits(robot: &RobotModel, start: &JointState, t_s: f64, samples: usize) -> bool {
    let stop = stop_trajectory(start, t_s);
    (0..samples).all(|k| {
        let q = stop.eval(t_s * k as f64 / (samples - 1) as f64).q;
        (0..7).all(|i| q[i] >= robot.limits.q_min[i] && q[i] <= robot.limits.q_max[i])
    })
}

/// Random states anywhere within the joint limits, a third of them next to a limit and moving
/// towards it, with velocities and accelerations up to their limits.
fn states_near_limits(n: usize, seed: u64) -> Vec<JointState> {
    let robot = RobotModel::panda();
    let (lo, hi) = (robot.limits.q_min, robot.limits.q_max);
    let mut rng = common::Rng(seed);
    (0..n)
        .map(|k| {
            let mut q = rng.joint_vec(&lo, &hi);
            let dq = rng.symmetric(&robot.limits.dq_max);
            let ddq = rng.symmetric(&robot.limits.ddq_max) * 0.5;
            if k % 3 == 0 {
                let i = (rng.next_u64() % 7) as usize;
                let gap = rng.uniform(0.0, 0.08);
                q[i] = if dq[i] > 0.0 { hi[i] - gap } else { lo[i] + gap };
            }
            JointState { q, dq, ddq }
        })
        .collect()
}

#[test]
fn the_joint_limit_set_is_exactly_what_sampling_the_stop_finds() {
    let robot = RobotModel::panda();
    let params = SupervisorParams::default();
    let (t_lo, t_hi, n) = (params.stop_time_min_s, params.stop_time_worst_case_s, params.feasibility_samples);
    let mut capped = 0;
    for start in states_near_limits(600, 11) {
        let set = joint_limit_intervals(&robot, StopFamily::ReturnToStart, &start, t_lo, t_hi, n);
        assert!(set.windows(2).all(|w| w[0].1 < w[1].0), "ascending and disjoint: {set:?}");
        capped += set.last().is_some_and(|l| l.1 < t_hi) as usize;
        for j in 0..=3900 {
            let t = t_lo + (t_hi - t_lo) * j as f64 / 3900.0;
            let near_end = set.iter().any(|&(a, b)| (t - a).abs() < 1e-9 || (t - b).abs() < 1e-9);
            if near_end {
                continue;
            }
            let inside = set.iter().any(|&(a, b)| a <= t && t <= b);
            assert_eq!(inside, joints_within_limits(&robot, &start, t, n), "t = {t} in {set:?} at {start:?}");
        }
    }
    assert!(capped > 50, "the set is often capped from above ({capped} states)");
}

#[test]
fn optimal_finds_every_feasible_interval_near_the_joint_limits() {
    let params = SupervisorParams::default();
    let optimal = Optimal::default();
    let robot = RobotModel::panda();
    let mut unlimited = robot.clone();
    unlimited.limits.q_min = JointVec::repeat(-100.0);
    unlimited.limits.q_max = JointVec::repeat(100.0);
    let (lo, hi, n, margin) =
        (params.stop_time_min_s, params.stop_time_worst_case_s, params.feasibility_samples, params.torque_margin);
    let mut rnea = RneaData::default();
    // Held-out states: random ones near the limits, and constructed ones along random tasks
    // whose fastest joint is moved towards its limit until the stops that respect it end 2-50 ms
    // after the shortest torque-feasible stop (narrower than the 56 ms bracketing grid).
    let mut states = states_near_limits(1200, 29);
    let mut rng = common::Rng(5);
    for r in sample_states(40, 25) {
        let start = r[2];
        let Some(t_tau) = dense_scan_with(
            |t| stop_is_feasible(&unlimited, &mut rnea, &stop_trajectory(&start, t), n, margin),
            lo,
            hi,
        ) else {
            continue;
        };
        let i = (0..7).max_by(|&a, &b| start.dq[a].abs().total_cmp(&start.dq[b].abs())).unwrap();
        let width = rng.uniform(0.002, 0.05);
        // The stop's largest excursion is ≈ 0.196·|dq_i|·T (the peak of s − 6s³ + 8s⁴ − 3s⁵).
        let reach = 0.196 * start.dq[i].abs() * (t_tau + width);
        let mut q = start.q;
        q[i] = if start.dq[i] > 0.0 { robot.limits.q_max[i] - reach } else { robot.limits.q_min[i] + reach };
        if q[i] > robot.limits.q_min[i] && q[i] < robot.limits.q_max[i] {
            states.push(JointState { q, ..start });
        }
    }
    assert!(states.len() >= 2000, "{} states", states.len());
    let (mut found, mut narrow) = (0, 0);
    for start in &states {
        let reaction = [*start; 3];
        let got = with_ctx(&reaction, 0.0, &params, |ctx| optimal.minimise(ctx, hi));
        let truth =
            dense_scan_with(|t| stop_is_feasible(&robot, &mut rnea, &stop_trajectory(start, t), n, margin), lo, hi);
        let set = joint_limit_intervals(&robot, StopFamily::ReturnToStart, start, lo, hi, n);
        narrow += set.iter().any(|&(a, b)| b - a < (hi - lo) / 7.0 && b - a > 1e-3) as usize;
        match (got, truth) {
            (_, None) => {}
            (None, Some(b)) => panic!("optimal found nothing, the scan {b} at {start:?} (joint-limit set {set:?})"),
            (Some(a), Some(b)) => {
                assert!(a <= b + 1.5e-4, "optimal {a} vs dense scan {b} at {start:?}");
                assert!(
                    stop_is_feasible(&robot, &mut rnea, &stop_trajectory(start, a), n, margin),
                    "optimal's {a} is not feasible"
                );
                found += 1;
            }
        }
        if let Some(a) = got {
            assert!(
                stop_is_feasible(&robot, &mut rnea, &stop_trajectory(start, a), n, margin),
                "optimal's {a} is not feasible"
            );
        }
    }
    assert!(found > 400 && narrow > 300, "{found} states with a feasible stop, {narrow} with a narrow interval");
}

#[test]
fn the_stop_distance_never_falls_below_a_fine_reference_and_stays_within_its_bound() {
    // The conservative integral of eq. (3) over the default 10 samples against the same integral
    // over 1,000 samples (converged to ~1e-6), directed and undirected, on 1,200 stops along
    // random tasks with the human at varying places. The bound stated in the README: undirected,
    // at most 10 % above the reference; directed, at most the undirected value.
    let robot = RobotModel::panda();
    let human = HumanModel::operator_p95();
    let params = SupervisorParams::default();
    let (mut stops, mut worst) = (0, 0.0f64);
    for (i, reaction) in sample_states(60, 10).iter().enumerate() {
        let h = human.state_at(0.17 * i as f64);
        for t_s in [0.05, 0.2] {
            let stop = stop_trajectory(&reaction[2], t_s);
            let undirected = stop_distances(&robot, &stop, params.zone_samples, None);
            let undirected_ref = stop_distances(&robot, &stop, 1000, None);
            let directed = stop_distances(&robot, &stop, params.zone_samples, Some((&h, &params)));
            let directed_ref = stop_distances(&robot, &stop, 1000, Some((&h, &params)));
            for k in 0..4 {
                let (u, u_ref, d, d_ref) = (undirected[k], undirected_ref[k], directed[k], directed_ref[k]);
                assert!(u >= u_ref - 1e-12, "undirected, capsule {k}, t_s {t_s}: {u} < {u_ref}");
                assert!(u <= 1.10 * u_ref + 1e-12, "undirected, capsule {k}, t_s {t_s}: {u} vs {u_ref}");
                assert!(d >= d_ref - 1e-12, "directed, capsule {k}, t_s {t_s}: {d} < {d_ref}");
                assert!(d <= u + 1e-12, "directed, capsule {k}, t_s {t_s}: {d} > undirected {u}");
                worst = worst.max(u / u_ref.max(1e-9) - 1.0);
            }
            stops += 1;
        }
    }
    assert!(stops >= 1000, "{stops} stops");
    assert!(worst > 0.02, "the undirected bound is not vacuous: worst excess {worst}");
}

#[test]
fn iso_dynamic_radius_is_the_iso_formula_with_the_robots_speed_now() {
    let robot = RobotModel::panda();
    let params = SupervisorParams::default();
    let s = common::strategy("iso-dynamic");
    // At rest: r_v,k + v_h (t_r + t_s,wc) = r_v,k + 1.6 · 0.405 m.
    let rest = JointState::at_rest(JointVec::from([0.0, -0.3, 0.0, -2.0, 0.0, 1.8, 0.8]));
    let d = with_ctx(&[rest; 3], 0.0, &params, |ctx| s.decide(ctx));
    for (k, r) in d.radii_m.iter().enumerate() {
        assert!((r - (robot.capsules[k].radius + 0.648)).abs() < 1e-12, "capsule {k}: {r}");
    }
    assert_eq!((d.stop_time_s(), d.feasible), (0.4, None));
    // Moving: v_r from central differences of the end caps' positions (a − r u, b + r u), an
    // independent path from the analytic velocities the strategy uses.
    let cap_points = |q: &JointVec| -> Vec<safezones::math::Vec3> {
        let segs = capsule_segments(&robot, &forward_kinematics(&robot, q));
        segs.iter()
            .enumerate()
            .flat_map(|(k, s)| {
                let u = (s.b - s.a).normalize();
                let r = robot.capsules[k].radius;
                [s.a - u * r, s.b + u * r]
            })
            .collect()
    };
    for reaction in sample_states(4, 5) {
        let (q, dq) = (reaction[0].q, reaction[0].dq);
        let h = 1e-6;
        let (after, before) = (cap_points(&(q + dq * h)), cap_points(&(q - dq * h)));
        let v_r = after.iter().zip(&before).map(|(a, b)| (a - b).norm() / (2.0 * h)).fold(0.0, f64::max);
        let expected = 1.6 * 0.405 + v_r * (0.005 + 0.2);
        let d = with_ctx(&reaction, 0.0, &params, |ctx| s.decide(ctx));
        for (k, r) in d.radii_m.iter().enumerate() {
            let want = robot.capsules[k].radius + expected;
            assert!((r - want).abs() < 1e-6, "capsule {k}: {r} vs {want} (v_r {v_r})");
        }
    }
}

#[test]
fn iso_dynamic_zones_lie_between_approach_1_and_approach_3_along_a_traced_run() {
    use safezones::safety::Mode;
    use safezones::sim::{run_episode, EpisodeSetup};
    let (robot, human) = (RobotModel::panda(), HumanModel::operator_p95());
    let params = SupervisorParams::default();
    let build = |n: &str| common::strategy(n);
    let (optimal, dynamic, fixed) = (build("optimal"), build("iso-dynamic"), build("iso-static"));
    let (mut between, mut total) = (0, 0);
    for seed in [7100, 7101, 7102] {
        let task = random_task(&robot, &TaskSpec::default(), seed).unwrap();
        let setup = EpisodeSetup::with_defaults(&robot, &human, params, 60.0);
        let trace = run_episode(&setup, &task, dynamic.as_ref());
        // Until the first stop the robot follows the nominal task from its release at t = 0, so
        // every tick's decision context is the nominal reaction states and the human then.
        assert!(!trace.ticks[0].danger, "seed {seed}: released at the first tick");
        let nominal = task.nominal();
        let first_stop = trace.stops.first().map_or(f64::INFINITY, |s| s.engaged_s);
        for tick in trace.ticks.iter().filter(|k| k.mode == Mode::Tracking && k.t + params.reaction_time_s < first_stop)
        {
            let t = tick.t;
            let reaction = [nominal.eval(t), nominal.eval(t + 0.0025), nominal.eval(t + 0.005)];
            let d: Vec<_> = [&optimal, &dynamic, &fixed]
                .iter()
                .map(|s| with_ctx(&reaction, t, &params, |ctx| s.decide(ctx)))
                .collect();
            assert_eq!(Some(d[1]), tick.decision, "seed {seed}, t = {t}: the context is the run's");
            for k in 0..4 {
                total += 1;
                between += (d[0].radii_m[k] <= d[1].radii_m[k] && d[1].radii_m[k] <= d[2].radii_m[k]) as usize;
            }
        }
    }
    assert!(total >= 1000, "only {total} capsule-ticks before the first stops");
    assert!(between * 100 >= 95 * total, "between (1) and (3) in {between} of {total} capsule-ticks");
    println!("iso-dynamic between (1) and (3) in {between} of {total} capsule-ticks of traced runs");
}

/// A strategy's documented parameters (`safezones strategies`) are exactly the keys its own
/// parameter type accepts: serde's refusal of an unknown key lists them.
#[test]
fn documented_parameters_are_the_ones_each_strategy_accepts() {
    let registry = safezones::safety::Registry::builtin();
    for e in registry.entries() {
        let mut table = toml::Table::new();
        table.insert("no_such_key".into(), toml::Value::Integer(1));
        let err = (e.build)(&table).err().unwrap_or_else(|| panic!("{} accepts an unknown key", e.name));
        // serde says "expected `a`", "expected `a` or `b`", "expected one of `a`, `b`, `c`" or
        // "there are no fields": the accepted keys are the quoted words after "expected".
        let accepted: Vec<String> = match err.split_once("expected ") {
            Some((_, list)) => list.split('`').skip(1).step_by(2).map(String::from).collect(),
            None => {
                assert!(err.contains("there are no fields"), "{}: {err}", e.name);
                Vec::new()
            }
        };
        let documented: Vec<String> = e.parameters.iter().map(|(k, _)| k.to_string()).collect();
        assert_eq!(accepted, documented, "{}: serde accepts {accepted:?}, documented {documented:?}", e.name);
    }
}

/// `[supervisor] fallback`: on every state of the dense scan where no stop of the paper's
/// family within [t_s,min, t_s,wc] meets eq. (7), `optimal` and `tentative` engage the fallback
/// chosen: `worst-case` the paper's stop at t_s,wc (infeasible there, by the scan), `glide` and
/// `brake` their own stop at its shortest feasible time, which a dense scan of that family
/// confirms (to the search's tolerance) and which is feasible.
#[test]
fn each_fallback_engages_its_stop_and_glide_and_brake_are_feasible_where_the_worst_case_is_not() {
    use safezones::safety::stop::StopFamily;
    use safezones::safety::Fallback;
    let robot = RobotModel::panda();
    let mut rnea = RneaData::default();
    let base = SupervisorParams::default();
    let t_wc = base.stop_time_worst_case_s;
    let strategies = [("optimal", common::strategy("optimal")), ("tentative", common::strategy("tentative"))];
    let (mut states, mut scan_feasible) = (0, [0usize; 2]);
    // The dense scan's states, on more tasks (about one state in 75 has no feasible stop).
    for reaction in &sample_states(250, 20) {
        let start = &reaction[2];
        if with_ctx(reaction, 0.0, &base, |ctx| Optimal::default().minimise(ctx, t_wc)).is_some() {
            continue;
        }
        assert!(dense_scan(start, &base).is_none(), "the scan agrees that nothing is feasible");
        states += 1;
        for (fallback, family) in [
            (Fallback::WorstCase, None),
            (Fallback::Glide, Some(StopFamily::Glide)),
            (Fallback::Brake, Some(StopFamily::Brake)),
        ] {
            let params = SupervisorParams { fallback, ..base };
            let mut feasible = |f: StopFamily, t: f64| {
                let stop = safezones::safety::stop::StopTrajectory::of(f, start, t);
                stop_is_feasible(&robot, &mut rnea, &stop, params.feasibility_samples, params.torque_margin)
            };
            let truth = family.and_then(|f| dense_scan_with(|t| feasible(f, t), params.stop_time_min_s, t_wc));
            for (name, s) in &strategies {
                let d = with_ctx(reaction, 0.0, &params, |ctx| s.decide(ctx));
                assert_eq!(d.feasible, Some(false), "{name}: the search fell back");
                match (family, truth) {
                    (Some(f), Some(t)) => {
                        let expected = f.final_configuration(start, d.stop_time_s());
                        assert_eq!(d.stop.final_configuration(), expected, "{name} {fallback:?}: its own stop");
                        assert!(
                            (d.stop_time_s() - t).abs() <= 1.5e-4,
                            "{name} {fallback:?}: t_s {} vs scan {t}",
                            d.stop_time_s()
                        );
                        assert!(feasible(f, d.stop_time_s()), "{name} {fallback:?}: its stop is feasible");
                        scan_feasible[(f == StopFamily::Brake) as usize] += (*name == "optimal") as usize;
                    }
                    _ => {
                        assert_eq!(d.stop_time_s(), t_wc, "{name} {fallback:?}: the worst case");
                        assert_eq!(d.stop.final_configuration(), start.q, "{name} {fallback:?}: the paper's stop");
                        assert!(
                            !feasible(StopFamily::ReturnToStart, t_wc),
                            "{name}: the worst case is infeasible here"
                        );
                    }
                }
            }
        }
    }
    eprintln!(
        "{states} states without a feasible paper's stop; glide feasible on {}, brake on {}",
        scan_feasible[0], scan_feasible[1]
    );
    assert!(states >= 50, "{states} states where the worst case is not feasible");
    assert_eq!(scan_feasible, [states, states], "glide and brake are feasible on every one of them");
}

/// A strategy registered as a closure (as the Python package registers its strategies) is
/// named in an experiment file like a built-in one, runs through the same pipeline and, built
/// from the same code, gives the same row; names are checked as for `Registry::with`.
#[test]
fn a_strategy_registered_as_a_closure_runs_like_a_built_in_one() {
    use safezones::experiment::{run_one, Experiment};
    use safezones::safety::strategies::{optimal, Registry};
    let build: safezones::safety::strategies::Builder = std::sync::Arc::new(|t| (optimal::ENTRY.build)(t));
    let registry = Registry::builtin().with_builder("optimal-again", build);
    assert!(registry.knows("optimal-again") && registry.names().ends_with(", optimal-again"));
    let dir = common::temp_dir("closure-strategy");
    let text = std::fs::read_to_string(std::path::Path::new(common::ROOT).join("experiments/table1.toml")).unwrap();
    let text = text
        .replace("\"../robots/", &format!("\"{}/robots/", common::ROOT))
        .replace("\"../humans/", &format!("\"{}/humans/", common::ROOT))
        .replace(
            "name = \"2\"\nstrategy = \"tentative\"\n[approach.params]\ncandidates = 10",
            "name = \"again\"\nstrategy = \"optimal-again\"\n[approach.params]\nw0 = 1.0\nw1 = 0.5\ntolerance_s = 1e-4\nbracket_points = 8",
        );
    assert!(text.contains("optimal-again"), "experiments/table1.toml changed shape");
    let file = dir.join("table1-again.toml");
    std::fs::write(&file, text).unwrap();
    assert!(Experiment::load(&file).is_err(), "the built-in registry does not know the closure's name");
    let Experiment::Single(plan) = Experiment::load_with(&file, &registry).unwrap() else { panic!("one plan") };
    let (a, b) = (run_one(&plan, 0, 0).unwrap().row, run_one(&plan, 0, 1).unwrap().row);
    assert_eq!((b.approach.as_str(), b.strategy.as_str()), ("again", "optimal-again"));
    assert_eq!(a.values, b.values);
    assert_eq!(a.status, b.status);
    let twice = std::panic::catch_unwind(|| {
        Registry::builtin().with_builder("optimal", std::sync::Arc::new(|t| (optimal::ENTRY.build)(t)))
    });
    assert!(twice.is_err(), "a second strategy named optimal is refused");
}
