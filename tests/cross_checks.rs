//! Cross-checks: algorithms that must agree with each other (CRBA vs RNEA, analytic vs
//! finite-difference velocities, power balance, quintic boundary conditions, the capsules'
//! extent bound against sampled configurations).
mod common;

use common::Rng;
use safezones::math::Vec3;
use safezones::robot::{
    capsule_endpoint_velocities, capsule_segments, crba, forward_kinematics, friction_torque, inverse_dynamics,
    point_velocity, rnea, CrbaData, RneaData, RobotModel, Terms,
};
use safezones::trajectory::quintic::{
    acceleration_limited_duration, velocity_limited_duration, REST_TO_REST_PEAK_ACCELERATION,
    REST_TO_REST_PEAK_VELOCITY,
};
use safezones::trajectory::{JointState, Quintic};
use safezones::JointVec;

fn random_state(rng: &mut Rng, model: &RobotModel) -> (JointVec, JointVec, JointVec) {
    let l = &model.limits;
    (rng.joint_vec(&l.q_min, &l.q_max), rng.symmetric(&l.dq_max), rng.symmetric(&l.ddq_max))
}

#[test]
fn mass_matrix_columns_equal_rnea_with_unit_accelerations() {
    let model = RobotModel::panda();
    let (mut data, mut cd) = (RneaData::default(), CrbaData::default());
    let mut rng = Rng(1);
    for _ in 0..200 {
        let (q, _, _) = random_state(&mut rng, &model);
        let zero = JointVec::zeros();
        let g = *rnea(&model, &mut data, &q, &zero, &zero, Terms::RIGID);
        let m = *crba(&model, &mut cd, &q);
        for j in 0..7 {
            let mut e = JointVec::zeros();
            e[j] = 1.0;
            let col = rnea(&model, &mut data, &q, &zero, &e, Terms::RIGID) - g;
            let diff = (col - m.column(j)).amax();
            assert!(diff < 1e-12, "column {j} differs by {diff:e} at q = {q:?}");
        }
        assert!((m - m.transpose()).amax() == 0.0, "M is built symmetric");
        assert!(m.cholesky().is_some(), "M is positive definite");
    }
}

#[test]
fn point_velocities_equal_finite_differences_of_fk() {
    let model = RobotModel::panda();
    let mut rng = Rng(2);
    let h = 1e-6;
    for _ in 0..200 {
        let (q, dq, _) = random_state(&mut rng, &model);
        let poses = forward_kinematics(&model, &q);
        let plus = capsule_segments(&model, &forward_kinematics(&model, &(q + dq * h)));
        let minus = capsule_segments(&model, &forward_kinematics(&model, &(q - dq * h)));
        let analytic = capsule_endpoint_velocities(&model, &poses, &dq);
        for k in 0..4 {
            let fd_a = (plus[k].a - minus[k].a) / (2.0 * h);
            let fd_b = (plus[k].b - minus[k].b) / (2.0 * h);
            // Central differences: truncation O(h² |d³x/dt³|) ~ 1e-11, round-off ~ 1e-16/h = 1e-10.
            assert!((fd_a - analytic[k].0).norm() < 1e-7, "capsule {k} end a: {fd_a:?} vs {:?}", analytic[k].0);
            assert!((fd_b - analytic[k].1).norm() < 1e-7, "capsule {k} end b: {fd_b:?} vs {:?}", analytic[k].1);
        }
        // A point attached to every frame (the flange included), with an offset.
        for frame in 0..=8 {
            let offset = Vec3::new(0.03, -0.02, 0.05);
            let at = |q: &JointVec| {
                let p = forward_kinematics(&model, q);
                p.pos[frame] + p.rot[frame] * offset
            };
            let fd = (at(&(q + dq * h)) - at(&(q - dq * h))) / (2.0 * h);
            let v = point_velocity(&poses, frame, &at(&q), &dq);
            assert!((fd - v).norm() < 1e-7, "frame {frame}: {fd:?} vs {v:?}");
        }
    }
}

/// Kinetic plus potential energy at (q, dq) [J].
fn energy(model: &RobotModel, cd: &mut CrbaData, q: &JointVec, dq: &JointVec) -> f64 {
    let m = crba(model, cd, q);
    let kinetic = 0.5 * dq.dot(&(m * dq));
    let poses = forward_kinematics(model, q);
    let potential: f64 = (0..7)
        .map(|i| model.links[i].mass * model.gravity * (poses.pos[i + 1] + poses.rot[i + 1] * model.links[i].com).z)
        .sum();
    kinetic + potential
}

#[test]
fn power_balance_holds_at_random_states() {
    // d/dt (T + U) along q(t) = q + dq t + ddq t²/2 equals dqᵀ (tau − tau_f) at t = 0.
    let model = RobotModel::panda();
    let (mut data, mut cd) = (RneaData::default(), CrbaData::default());
    let mut rng = Rng(3);
    let h = 1e-5;
    for _ in 0..200 {
        let (q, dq, ddq) = random_state(&mut rng, &model);
        let tau = inverse_dynamics(&model, &mut data, &q, &dq, &ddq);
        let power = dq.dot(&(tau - friction_torque(&model, &dq)));
        let mut e = |t: f64| energy(&model, &mut cd, &(q + dq * t + ddq * (0.5 * t * t)), &(dq + ddq * t));
        let de_dt = (e(h) - e(-h)) / (2.0 * h);
        // Truncation O(h²·d³E/dt³) ≲ 1e-7 W; round-off ~ 1e-16·E/h ≲ 1e-10 W; powers reach ~1e3 W.
        let tol = 1e-6 * (1.0 + power.abs());
        assert!((de_dt - power).abs() < tol, "dE/dt = {de_dt} W, dqᵀ(tau − tau_f) = {power} W");
    }
}

#[test]
fn friction_dissipates_and_vanishes_at_rest() {
    let model = RobotModel::panda();
    assert_eq!(friction_torque(&model, &JointVec::zeros()).amax(), 0.0);
    let mut rng = Rng(4);
    for _ in 0..1000 {
        let dq = rng.symmetric(&model.limits.dq_max);
        let f = friction_torque(&model, &dq);
        for j in 0..7 {
            // The sigmoid is increasing and zero at dq = 0, so f_j has the sign of dq_j.
            assert!(f[j] * dq[j] >= 0.0, "joint {j}: tau_f = {} at dq = {}", f[j], dq[j]);
        }
    }
}

#[test]
fn quintic_meets_all_six_boundary_conditions() {
    let mut rng = Rng(5);
    let b = JointVec::repeat(2.0);
    for _ in 0..500 {
        let start = JointState { q: rng.symmetric(&b), dq: rng.symmetric(&b), ddq: rng.symmetric(&b) };
        let end = JointState { q: rng.symmetric(&b), dq: rng.symmetric(&b), ddq: rng.symmetric(&b) };
        let t = rng.uniform(0.01, 3.0);
        let p = Quintic::new(&start, &end, t);
        let (s, e) = (p.eval(0.0), p.eval(t));
        let scale = 1.0 + 1.0 / (t * t);
        for (x, y, what) in [
            (s.q, start.q, "q(0)"),
            (s.dq, start.dq, "dq(0)"),
            (s.ddq, start.ddq, "ddq(0)"),
            (e.q, end.q, "q(T)"),
            (e.dq, end.dq, "dq(T)"),
            (e.ddq, end.ddq, "ddq(T)"),
        ] {
            assert!((x - y).amax() < 1e-9 * scale, "{what}: {x:?} vs {y:?} (T = {t})");
        }
        // Derivatives are consistent: dq and ddq equal finite differences of q and dq.
        let (tm, h) = (0.37 * t, 1e-6 * t);
        let fd_dq = (p.eval(tm + h).q - p.eval(tm - h).q) / (2.0 * h);
        let fd_ddq = (p.eval(tm + h).dq - p.eval(tm - h).dq) / (2.0 * h);
        let mid = p.eval(tm);
        assert!((fd_dq - mid.dq).amax() < 1e-5 * (1.0 + mid.dq.amax()), "dq is the derivative of q");
        assert!((fd_ddq - mid.ddq).amax() < 1e-5 * (1.0 + mid.ddq.amax()), "ddq is the derivative of dq");
    }
}

#[test]
fn rest_to_rest_peaks_match_the_closed_forms() {
    let q0 = JointVec::from([0.1, -0.5, 1.0, -2.0, 0.3, 1.5, 2.5]);
    let q1 = JointVec::from([2.3, 0.7, -1.0, -0.5, -0.2, 0.4, -2.5]);
    let t = 2.0;
    let p = Quintic::rest_to_rest(&q0, &q1, t);
    let n = 200_000;
    let (mut vmax, mut amax) = (JointVec::zeros(), JointVec::zeros());
    for k in 0..=n {
        let s = p.eval(t * k as f64 / n as f64);
        vmax = vmax.zip_map(&s.dq, |m, v| m.max(v.abs()));
        amax = amax.zip_map(&s.ddq, |m, a| m.max(a.abs()));
    }
    let span = q1 - q0;
    for j in 0..7 {
        let v = REST_TO_REST_PEAK_VELOCITY * span[j].abs() / t;
        let a = REST_TO_REST_PEAK_ACCELERATION * span[j].abs() / (t * t);
        assert!((vmax[j] - v).abs() < 1e-9, "joint {j}: peak velocity {} vs 1.875 Δq/T = {v}", vmax[j]);
        assert!((amax[j] - a).abs() < 1e-6, "joint {j}: peak acceleration {} vs 5.7735 Δq/T² = {a}", amax[j]);
    }
    // The limit-based durations bring exactly one joint to its limit.
    let model = RobotModel::panda();
    let tv = velocity_limited_duration(&span, &model.limits.dq_max);
    let pv = Quintic::rest_to_rest(&q0, &q1, tv);
    let peak = (0..7).map(|j| pv.eval(tv / 2.0).dq[j].abs() / model.limits.dq_max[j]).fold(0.0, f64::max);
    assert!((peak - 1.0).abs() < 1e-12, "velocity-limited duration: peak ratio {peak}");
    let ta = acceleration_limited_duration(&span, &model.limits.ddq_max);
    let t_peak = ta / 2.0 - ta / (2.0 * 3f64.sqrt());
    let pa = Quintic::rest_to_rest(&q0, &q1, ta);
    let peak = (0..7).map(|j| pa.eval(t_peak).ddq[j].abs() / model.limits.ddq_max[j]).fold(0.0, f64::max);
    assert!((peak - 1.0).abs() < 1e-9, "acceleration-limited duration: peak ratio {peak}");
}

#[test]
fn the_capsule_extent_bound_holds_in_every_sampled_configuration() {
    // The metrics skip clearance computations with this bound, so it must never be exceeded,
    // beyond the joint limits too.
    use safezones::geometry::horizontal_distance_to_z_axis;
    let robot = RobotModel::panda();
    let bound = robot.capsule_horizontal_extent_bound();
    let mut rng = Rng(15066);
    let mut largest: f64 = 0.0;
    for _ in 0..20_000 {
        let q = rng.symmetric(&JointVec::repeat(std::f64::consts::PI));
        for (k, s) in capsule_segments(&robot, &forward_kinematics(&robot, &q)).iter().enumerate() {
            let far = s.a.xy().norm().max(s.b.xy().norm()) + robot.capsules[k].radius;
            assert!(far <= bound, "capsule {k} reaches {far} m from the axis at {q:?}, bound {bound}");
            largest = largest.max(far);
            assert!(horizontal_distance_to_z_axis(s) <= far);
        }
    }
    // Not vacuous: the arm stretched out comes within 15 % of it.
    assert!(largest > 0.85 * bound, "largest sampled {largest} m, bound {bound} m");
}
