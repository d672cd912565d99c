//! Power and force limiting: the body regions' limits as the shipped file gives them, a
//! regions file's errors, contacts judged by harm against an oracle of the test's own (finite
//! differences for the velocities and the Jacobian, an explicit inverse for M), the gate's rule,
//! and the `ssm-pfl` strategy's admission.
mod common;

use std::path::Path;

use safezones::check::{check_rows, Baseline};
use safezones::geometry::segment_distance;
use safezones::geometry::segment_distance::closest_parameters;
use safezones::human::HumanModel;
use safezones::metrics::{run_metrics, Metric, MetricsSpec};
use safezones::report::csv::RunRow;
use safezones::robot::{capsule_segments, crba, forward_kinematics, CrbaData, RobotModel};
use safezones::safety::pfl::{Gate, PflLimits};
use safezones::safety::supervisor::outside_contract;
use safezones::safety::{HumanSpeedModel, SupervisorParams};
use safezones::sim::{RunStatus, StepMode, Trace};
use safezones::trajectory::JointState;
use safezones::{JointVec, Vec3};

use common::{standing_at, LITERAL};

#[test]
fn the_shipped_regions_give_each_part_its_sourced_limit() {
    let limits = PflLimits::default();
    // The torso is the chest: m_H 40 kg, E_max 1.6 J. Against an infinite robot mass μ = m_H:
    // v_rel,max = √(2 · 1.6 / 40).
    assert_eq!(limits.permissible_speed(0, f64::INFINITY), (2.0 * 1.6 / 40.0_f64).sqrt());
    // Against 4 kg: μ = 1/(1/40 + 1/4).
    let mu: f64 = 1.0 / (1.0 / 40.0 + 1.0 / 4.0);
    assert!((limits.permissible_speed(0, 4.0) - (3.2 / mu).sqrt()).abs() < 1e-15);
    // No transient contact with the head is permitted.
    assert_eq!(limits.permissible_speed(1, 3.0), 0.0);
    // The upper arms: 3 kg, 1.5 J.
    for j in [2, 3] {
        assert_eq!(limits.permissible_speed(j, f64::INFINITY), 1.0);
    }
    // The forearm-hand capsules take the stricter of the lower arm (2 kg, 1.3 J) and the hand
    // (0.6 kg, 0.49 J) at each robot mass.
    for m_r in [0.5, 2.0, 10.0, f64::INFINITY] {
        let v = |m_h: f64, e: f64| (2.0 * e * (1.0 / m_h + 1.0 / m_r)).sqrt();
        let expected = v(2.0, 1.3).min(v(0.6, 0.49));
        assert!((limits.permissible_speed(4, m_r) - expected).abs() < 1e-14, "m_R {m_r}");
    }
    // The force the chest's energy and spring imply, √(2 k E): 283 N.
    let chest = limits.part(0).regions()[0];
    assert!((chest.force_limit_n().unwrap() - (2.0 * 25e3 * 1.6_f64).sqrt()).abs() < 1e-9);
}

#[test]
fn a_bad_regions_file_names_its_key() {
    let text = include_str!("../data/pfl-regions.toml");
    let load = |t: &str| PflLimits::from_toml_str(Path::new("humans/bad-regions.toml"), t).unwrap_err().to_string();
    for (from, to, expected) in [
        ("torso = [\"chest\"]\n", "", "capsules.torso"),
        ("torso = [\"chest\"]", "torso = [\"belly\"]", "`belly`, which is not in the file"),
        ("transient = \"not-permitted\"", "transient = \"not-permitted\"\ntransient_energy_j = 0.1", "one of the two"),
        ("effective_mass_kg = 40.0", "effective_mass_kg = -40.0", "region[0].effective_mass_kg"),
        ("transient_energy_j = 1.6 ", "", "region[0].transient_energy_j"),
        ("[capsules]\n", "[capsules]\nknee = [\"chest\"]\n", "capsules.knee"),
    ] {
        assert!(text.contains(from), "{from}");
        let err = load(&text.replacen(from, to, 1));
        assert!(err.contains("bad-regions.toml") && err.contains(expected), "{from} -> {to}: {err}");
    }
}

/// The arm moving at constant joint speed `dq` from `q0` into a standing human, `n` steps of 1 ms,
/// every step tracking.
fn moving_trace(q0: JointVec, dq: JointVec, n: usize) -> Trace {
    let mut trace = Trace::with_capacity(1e-3, n);
    for k in 0..n {
        let t = k as f64 * 1e-3;
        trace.t.push(t);
        trace.q.push(q0 + dq * t);
        trace.dq.push(dq);
        trace.tau_cmd.push(JointVec::zeros());
        trace.q_d.push(q0 + dq * t);
        trace.mode.push(StepMode::Tracking);
        trace.speed.push(1.0);
    }
    trace
}

/// The contact's harm by the test's own means: the closest pair by brute force, the robot point's
/// velocity and Jacobian by central differences of the forward kinematics, M⁻¹ by an explicit
/// inverse.
fn oracle_ratio(robot: &RobotModel, human: &HumanModel, q: &JointVec, dq: &JointVec) -> f64 {
    let segs = capsule_segments(robot, &forward_kinematics(robot, q));
    let h = human.state_at(0.0);
    let mut best = (f64::INFINITY, 0, 0);
    for (k, s) in segs.iter().enumerate() {
        for (j, c) in h.capsules().iter().enumerate() {
            let d = segment_distance(s, &c.segment) - robot.capsules[k].radius - c.radius;
            if d < best.0 {
                best = (d, k, j);
            }
        }
    }
    let (_, k, j) = best;
    let (s, s_h) = closest_parameters(&segs[k], &h.capsules()[j].segment);
    let at = |q: &JointVec| {
        let g = capsule_segments(robot, &forward_kinematics(robot, q))[k];
        g.a + (g.b - g.a) * s
    };
    let hs = h.capsules()[j].segment;
    let p_r = at(q);
    let u = (hs.a + (hs.b - hs.a) * s_h - p_r).normalize();
    let eps = 1e-6;
    let v_r = (at(&(q + dq * eps)) - at(&(q - dq * eps))) / (2.0 * eps);
    // J_v of the point fixed to the capsule's distal frame (the library's choice; here the
    // wrist-hand capsule, on the flange, against the torso): by differences per joint.
    let c = &robot.capsules[k];
    let frame = c.a.frame.max(c.b.frame);
    let poses = forward_kinematics(robot, q);
    let local = poses.rot[frame].transpose() * (p_r - poses.pos[frame]);
    let jac: Vec<Vec3> = (0..7)
        .map(|i| {
            let step = |sign: f64| {
                let mut q2 = *q;
                q2[i] += sign * eps;
                let p2 = forward_kinematics(robot, &q2);
                p2.pos[frame] + p2.rot[frame] * local
            };
            (step(1.0) - step(-1.0)) / (2.0 * eps)
        })
        .collect();
    let w = JointVec::from_fn(|i, _| jac[i].dot(&u));
    let m_inv = crba(robot, &mut CrbaData::default(), q).try_inverse().unwrap();
    let m_r = 1.0 / (w.transpose() * m_inv * w)[0];
    let v_rel = v_r.dot(&u);
    v_rel / PflLimits::default().permissible_speed(safezones::human::pose::part_of(j), m_r)
}

#[test]
fn a_contact_is_judged_by_harm_where_it_begins() {
    let robot = RobotModel::panda();
    let q0 = JointVec::from(common::TABLE1[0]);
    // The arm turning about its base towards a human standing in its way, 0.6 rad/s.
    let dq = JointVec::from_fn(|i, _| if i == 0 { 0.6 } else { 0.0 });
    // Stand him 1.2 rad ahead, as near the base as leaves the arm clear at q0 but in contact
    // once it has turned the 1.2 rad.
    let mut turned = q0;
    turned[0] += 1.2;
    let heading = forward_kinematics(&robot, &turned).flange_position();
    let angle = heading.y.atan2(heading.x);
    let start = LITERAL.find("[motion]").unwrap();
    let at = |r: f64| {
        let text = format!(
            "{}[motion]\ntype = \"stationary\"\nposition_m = [{}, {}]\nheading_rad = {}\n",
            &LITERAL[..start],
            r * angle.cos(),
            r * angle.sin(),
            angle + std::f64::consts::PI
        );
        HumanModel::from_toml_str(Path::new("humans/in-the-way.toml"), &text).unwrap()
    };
    let clearance = |q: &JointVec, h: &HumanModel| {
        let segs = capsule_segments(&robot, &forward_kinematics(&robot, q));
        safezones::safety::zones::min_clearance(&robot, &segs, &h.state_at(0.0))
    };
    let mut r = 2.5;
    while clearance(&turned, &at(r)) > -0.01 {
        r -= 0.005;
        assert!(r > 0.2, "no standing place the turned arm reaches");
    }
    let human = at(r);
    assert!(clearance(&q0, &human) > 0.0, "clear before the turn");
    let trace = moving_trace(q0, dq, 2500);
    let m = run_metrics(&trace, &robot, &human, &MetricsSpec::default());
    let first =
        (0..trace.t.len()).find(|&i| clearance(&trace.q[i], &human) <= 0.0).expect("the turning arm reaches him");
    let expected = oracle_ratio(&robot, &human, &trace.q[first], &dq);
    let got = m.pfl_ratio_max.expect("a contact");
    assert!(expected > 0.0, "the arm approaches him: {expected}");
    assert!((got - expected).abs() <= 1e-5 * expected, "ratio {got}, oracle {expected}");
    assert_eq!(m.pfl_over_limit, usize::from(expected > 1.0));
    // Faster by f, the ratio by f (v_rel scales, the limit does not): past 1 the contact counts.
    let f = 1.5 / got;
    let steps = (1.3 / (0.6 * f) / 1e-3) as usize;
    let fast = run_metrics(&moving_trace(q0, dq * f, steps), &robot, &human, &MetricsSpec::default());
    let fast_ratio = fast.pfl_ratio_max.unwrap();
    assert!((fast_ratio - 1.5).abs() < 0.1, "{fast_ratio} at {f} x");
    assert_eq!(fast.pfl_over_limit, 1);
    // A human already touching a robot at rest: no approach, no energy (ratio 0), one contact.
    let still = moving_trace(trace.q[first + 20], JointVec::zeros(), 50);
    let m = run_metrics(&still, &robot, &human, &MetricsSpec::default());
    assert_eq!((m.pfl_ratio_max, m.pfl_over_limit), (Some(0.0), 0));
    // No contact: no ratio.
    let far = run_metrics(&moving_trace(q0, JointVec::zeros(), 50), &robot, &standing_at(3.0), &MetricsSpec::default());
    assert_eq!((far.pfl_ratio_max, far.pfl_over_limit), (None, 0));
}

fn gate_rows(over: f64) -> Vec<RunRow> {
    (0..3)
        .map(|sim| {
            let mut row = RunRow {
                sim,
                approach: "1".into(),
                strategy: "optimal".into(),
                seed: sim as u64,
                status: RunStatus::Ok,
                fault: None,
                diverged_cause: None,
                values: vec![None; Metric::ALL.len()],
            };
            row.set(Metric::HumanSpeedRatio, Some(0.5));
            row.set(Metric::MinSepMoving, Some(if sim == 1 { -0.01 } else { 0.2 }));
            row.set(
                Metric::ContactDepth(safezones::metrics::fluency::ContactClass::WithinVh),
                (sim == 1).then_some(-0.01),
            );
            row.set(Metric::PflRatioMax, (sim == 1).then_some(if over > 0.0 { 1.5 } else { 0.4 }));
            row.set(Metric::PflOverLimit, Some(if sim == 1 { over } else { 0.0 }));
            row
        })
        .collect()
}

#[test]
fn the_gate_fails_the_contacts_its_rule_names_and_reports_the_others() {
    let baseline: Baseline = toml::from_str("").unwrap();
    let verdict = |rows: &[RunRow], gate: Gate, what: &str| {
        check_rows(rows, &baseline, gate).into_iter().find(|v| v.check.contains(what)).unwrap()
    };
    let ssm = "min clearance while moving";
    let pfl = "within its body region's limit";
    // A contact while moving within v_h, within its limit: fails SSM only.
    let harmless = gate_rows(0.0);
    assert!(!verdict(&harmless, Gate::Ssm, ssm).pass && verdict(&harmless, Gate::Ssm, pfl).pass);
    assert!(verdict(&harmless, Gate::Pfl, ssm).pass && verdict(&harmless, Gate::Pfl, pfl).pass);
    assert!(verdict(&harmless, Gate::Pfl, ssm).check.contains("reported: the gate is pfl"));
    assert!(!verdict(&harmless, Gate::Both, ssm).pass);
    // The same contact above its limit: fails PFL too, and is listed.
    let harmful = gate_rows(1.0);
    let v = verdict(&harmful, Gate::Pfl, pfl);
    assert!(!v.pass && v.measured.contains("sim 1 approach 1: 1 (worst ratio 1.50)"), "{}", v.measured);
    assert!(verdict(&harmful, Gate::Ssm, pfl).pass, "reported, not failed, under SSM");
    // A run without the figure cannot show its contacts within their limits.
    let mut missing = gate_rows(0.0);
    missing[0].set(Metric::PflOverLimit, None);
    assert!(!verdict(&missing, Gate::Pfl, pfl).pass);
}

/// A context for the Panda at rest at `q` (no motion ahead) with `human`.
fn decide_with(
    name: &str,
    q: JointVec,
    human: &HumanModel,
    params: &SupervisorParams,
) -> safezones::safety::strategies::Decision {
    let robot = RobotModel::panda();
    let state = JointState { q, dq: JointVec::zeros(), ddq: JointVec::zeros() };
    let reaction = [state; 3];
    let h = human.state_at(0.0);
    let mut rnea = safezones::robot::RneaData::default();
    let mut ctx = safezones::safety::DecisionContext::new(&robot, params, &reaction, &h, &mut rnea);
    common::strategy(name).decide(&mut ctx)
}

#[test]
fn ssm_pfl_admits_only_the_parts_whose_contacts_stay_within_their_limits() {
    let robot = RobotModel::panda();
    let q = JointVec::from(common::TABLE1[0]);
    let params = SupervisorParams::default();
    // Far from the robot: nothing is near, ssm-pfl decides as (1) does.
    let far = standing_at(3.0);
    let (a, b) = (decide_with("optimal", q, &far, &params), decide_with("ssm-pfl", q, &far, &params));
    assert_eq!((a.stop, a.radii_m, a.speed), (b.stop, b.radii_m, b.speed));
    // Close, under Table 2's v_h = 1.6 m/s for every part: the head is never admitted (no transient
    // contact permitted) and the torso's own bound exceeds the chest's limit (√(2·1.6/μ) < 1.6 for
    // μ above 1.25 kg: the base's points reflect far more), so neither is.
    let mut x = 2.0;
    while safezones::safety::zones::min_clearance(
        &robot,
        &capsule_segments(&robot, &forward_kinematics(&robot, &q)),
        &standing_at(x).state_at(0.0),
    ) > 0.05
    {
        x -= 0.01;
    }
    let near = standing_at(x);
    let d = decide_with("ssm-pfl", q, &near, &params);
    assert!(!d.admitted[0] && !d.admitted[1], "{:?}", d.admitted);
    // Arms bounded at 0.1 m/s (per part): slow enough for the arm regions at an arm at rest.
    let slow_arms = SupervisorParams {
        human_speed_model: HumanSpeedModel::PerPart,
        human_part_speeds_mps: [1.6, 1.6, 0.1, 0.1, 0.1, 0.1],
        ..SupervisorParams::default()
    };
    let d = decide_with("ssm-pfl", q, &near, &slow_arms);
    assert!(d.admitted[2..].iter().all(|a| *a), "{:?}", d.admitted);
    assert!(!d.admitted[1], "never the head");
    // The contract holds for the parts it keeps away; the admitted ones are left out of the zone
    // test (an infinite negative margin).
    assert_eq!(outside_contract(&robot, &slow_arms, &d), None);
    assert!(d.zone_margins()[2..].iter().all(|m| *m == f64::NEG_INFINITY));
    assert!(d.zone_margins()[..2].iter().all(|m| m.is_finite()));
}
