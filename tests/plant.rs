//! Physics plant tests: rapier vs our forward dynamics, holding still, tracking, energy.
mod common;
use common::TABLE1;

use common::Rng;
use safezones::robot::{coriolis_vector, crba, gravity_vector, CrbaData, RneaData, RobotModel};
use safezones::sim::native_plant::{Integrator, NativePlant};
use safezones::sim::rapier_plant::RapierPlant;
use safezones::sim::{track_reference, ControllerSpec, Plant, PlantEffects, TrackingController};
use safezones::trajectory::PiecewiseQuintic;
use safezones::{JointMat, JointVec};

fn table1() -> PiecewiseQuintic {
    let task = common::table1();
    PiecewiseQuintic::through_waypoints(&task.waypoints, task.segment_s)
}

/// The Panda and the two arms read from URDFs.
fn robots() -> Vec<RobotModel> {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("robots");
    vec![
        RobotModel::panda(),
        RobotModel::from_file(&root.join("ur5.toml")).unwrap(),
        RobotModel::from_file(&root.join("xarm7.toml")).unwrap(),
    ]
}

/// `v` with the model's inert tail zeroed (a state or torque of the robot's own joints).
fn own(model: &RobotModel, v: JointVec) -> JointVec {
    JointVec::from_fn(|i, _| if i < model.dof() { v[i] } else { 0.0 })
}

fn random_state(rng: &mut Rng, model: &RobotModel) -> (JointVec, JointVec, JointVec) {
    let l = &model.limits;
    let q = rng.joint_vec(&l.q_min.map(|x| x.max(-3.2)), &l.q_max.map(|x| x.min(3.2)));
    (own(model, q), own(model, rng.symmetric(&l.dq_max)), own(model, rng.symmetric(&l.tau_max)))
}

/// A 2 s segment of a random task of `model`'s, as the task generator draws it.
fn random_segment(model: &RobotModel) -> PiecewiseQuintic {
    let spec = safezones::trajectory::task::TaskSpec { waypoints: 1, ..Default::default() };
    let task = safezones::trajectory::task::random_task(model, &spec, 7).unwrap();
    PiecewiseQuintic::through_waypoints(&task.waypoints, task.segment_s)
}

/// Acceleration a plant realises in one step: (dq⁺ − dq)/dt.
fn one_step_acceleration(plant: &mut dyn Plant, q: &JointVec, dq: &JointVec, tau: &JointVec) -> JointVec {
    plant.reset(q, dq);
    plant.step(tau);
    (plant.state().1 - dq) / plant.dt()
}

#[test]
fn rapier_is_configured_as_the_model_says() {
    for model in robots() {
        let plant = RapierPlant::new(&model, 1e-3, 1, PlantEffects::ALL);
        assert_eq!(plant.joint_damping().len(), model.dof(), "{}: one rapier joint per joint", model.name);
        assert!(plant.joint_damping().iter().all(|&d| d == 0.0), "joint damping {:?}", plant.joint_damping());
        assert!(!plant.any_body_sleeping());
        for i in 0..model.dof() {
            assert!((plant.link_mass(i) - model.links[i].mass).abs() < 1e-12, "{}: link {i} mass", model.name);
        }
    }
}

/// rapier integrates the multibody semi-implicitly: it solves (M + dt·B) a = f with B the
/// velocity derivative of the Coriolis/centrifugal torques, so its one-step acceleration
/// differs from the exact a = M⁻¹ f by −dt·M⁻¹B·a + O(dt²). The test bounds the difference
/// by that first-order term's size, dt·‖M⁻¹B‖∞·‖a‖∞, computed from our own model (B by
/// central differences of C(q,dq)·dq), and checks that it vanishes linearly with dt.
#[test]
fn one_rapier_step_matches_forward_dynamics() {
    for model in robots() {
        one_rapier_step_matches_forward_dynamics_of(&model);
    }
}

fn one_rapier_step_matches_forward_dynamics_of(model: &RobotModel) {
    let model = model.clone();
    let (mut rd, mut cd) = (RneaData::default(), CrbaData::default());
    let mut mean_err = [0.0; 2];
    for (k, dt) in [1e-3, 1e-4].into_iter().enumerate() {
        let mut rng = Rng(12);
        let mut rapier = RapierPlant::new(&model, dt, 1, PlantEffects::ALL);
        let mut native = NativePlant::new(&model, dt, 1, Integrator::SemiImplicitEuler, PlantEffects::ALL);
        for _ in 0..200 {
            let (q, dq, tau) = random_state(&mut rng, &model);
            let a_exact = native.acceleration(&q, &dq, &tau);
            let a = one_step_acceleration(&mut rapier, &q, &dq, &tau);
            let h = 1e-6;
            let b = JointMat::from_fn(|i, j| {
                let mut e = JointVec::zeros();
                // The inert tail does not move: its column of B is zero.
                e[j] = if j < model.dof() { h } else { 0.0 };
                (coriolis_vector(&model, &mut rd, &q, &(dq + e))[i]
                    - coriolis_vector(&model, &mut rd, &q, &(dq - e))[i])
                    / (2.0 * h)
            });
            let minv_b = crba(&model, &mut cd, &q).cholesky().unwrap().inverse() * b;
            let bound = dt * minv_b.abs().column_sum().amax().max(minv_b.abs().row_sum().amax()) * a_exact.amax();
            let err = (a - a_exact).amax();
            assert!(
                err <= bound,
                "{} dt {dt}: |a_rapier − a| = {err:e} > dt·‖M⁻¹B‖·‖a‖ = {bound:e} at q {q:?}",
                model.name
            );
            mean_err[k] += err / 200.0;
        }
    }
    // O(dt): ten times smaller dt, (at least five times) smaller difference.
    assert!(mean_err[1] < mean_err[0] / 5.0, "{}: errors {mean_err:?} do not shrink with dt", model.name);
}

#[test]
fn gravity_compensation_holds_the_arm_still() {
    for model in robots() {
        let q0 = if model.dof() == 7 && model.spec.urdf.is_none() {
            JointVec::from(TABLE1[0])
        } else {
            random_segment(&model).eval(0.0).q
        };
        gravity_compensation_holds_still(&model, &q0);
    }
}

fn gravity_compensation_holds_still(model: &RobotModel, q0: &JointVec) {
    let (model, q0) = (model.clone(), *q0);
    let mut rd = RneaData::default();
    let mut plants: Vec<Box<dyn Plant>> = vec![
        Box::new(RapierPlant::new(&model, 1e-3, 1, PlantEffects::ALL)),
        Box::new(NativePlant::new(&model, 1e-3, 1, Integrator::Rk4, PlantEffects::ALL)),
    ];
    for plant in &mut plants {
        plant.reset(&q0, &JointVec::zeros());
        for _ in 0..2000 {
            let (q, _) = plant.state();
            plant.step(&gravity_vector(&model, &mut rd, &q));
        }
        let drift = (plant.state().0 - q0).amax();
        assert!(drift < 1e-8, "{} {}: drift {drift:e} rad over 2 s", model.name, plant.name());
    }
}

#[test]
fn table1_trajectory_is_tracked_without_saturation() {
    let model = RobotModel::panda();
    let reference = table1();
    assert!((reference.duration() - 10.0).abs() < 1e-12);
    let mut plant = RapierPlant::new(&model, 1e-3, 1, PlantEffects::ALL);
    let mut controller = TrackingController::new(&ControllerSpec::default());
    let trace = track_reference(&model, &mut plant, &mut controller, |t| reference.eval(t), reference.duration());
    let err = trace.max_tracking_error();
    assert!(err < 1e-3, "max |q − q_d| = {err:e} rad");
    assert_eq!(trace.saturated_steps, 0, "torque saturated in {} steps", trace.saturated_steps);
    let (q_end, dq_end) = plant.state();
    assert!(
        (q_end - JointVec::from(TABLE1[5])).amax() < 1e-3 && dq_end.amax() < 1e-2,
        "ends at rest at the last waypoint"
    );
}

fn kinetic_energy(model: &RobotModel, cd: &mut CrbaData, q: &JointVec, dq: &JointVec) -> f64 {
    0.5 * dq.dot(&(crba(model, cd, q) * dq))
}

/// Symplectic Euler (rapier's scheme) keeps the energy error bounded at O(dt) instead of
/// letting it drift; rapier's semi-implicit Coriolis term adds a small O(dt) dissipation.
/// Free motion for 2 s from |dq| ≤ 1 rad/s must keep the kinetic energy within 1 % (a dt of
/// 1 ms is ~1/300 of the fastest free-motion period here).
#[test]
fn free_motion_conserves_energy_and_friction_dissipates_it() {
    let model = RobotModel::panda();
    let mut cd = CrbaData::default();
    let mut rng = Rng(21);
    let zero = JointVec::zeros();
    for _ in 0..5 {
        let q0 = rng.joint_vec(&model.limits.q_min, &model.limits.q_max);
        let dq0 = rng.symmetric(&JointVec::repeat(1.0));
        let e0 = kinetic_energy(&model, &mut cd, &q0, &dq0);

        let mut free = RapierPlant::new(&model, 1e-3, 1, PlantEffects::NONE);
        free.reset(&q0, &dq0);
        let mut worst: f64 = 0.0;
        for _ in 0..2000 {
            free.step(&zero);
            let (q, dq) = free.state();
            worst = worst.max((kinetic_energy(&model, &mut cd, &q, &dq) - e0).abs() / e0);
        }
        assert!(worst < 0.01, "free motion: relative kinetic-energy error {worst:e}");

        let mut rk4 = NativePlant::new(&model, 1e-3, 1, Integrator::Rk4, PlantEffects::NONE);
        rk4.reset(&q0, &dq0);
        for _ in 0..2000 {
            rk4.step(&zero);
        }
        let (q, dq) = rk4.state();
        let drift = (kinetic_energy(&model, &mut cd, &q, &dq) - e0).abs() / e0;
        assert!(drift < 1e-6, "RK4 free motion: relative kinetic-energy drift {drift:e}");

        let effects = PlantEffects { gravity: false, friction: true };
        let mut damped = RapierPlant::new(&model, 1e-3, 1, effects);
        damped.reset(&q0, &dq0);
        let mut e_prev = e0;
        for step in 0..2000 {
            damped.step(&zero);
            let (q, dq) = damped.state();
            let e = kinetic_energy(&model, &mut cd, &q, &dq);
            assert!(e < e_prev, "step {step}: kinetic energy {e} did not decrease from {e_prev}");
            e_prev = e;
        }
    }
}

/// Both plants track the same 2 s segment of Table 1 with the same controller. They differ
/// only by integration error: rapier's first-order symplectic Euler against RK4 (≈ the exact
/// zero-order-hold response), an O(dt) difference that the feedback keeps below the tracking
/// error. Bound: 5e-4 rad, half the 1e-3 rad tracking bound; and the difference must shrink
/// at least fourfold with 10 substeps (friction re-evaluated at each), which it could not if
/// the models disagreed.
#[test]
fn rapier_and_native_plants_agree_on_a_tracked_trajectory() {
    for model in robots() {
        let reference = if model.spec.urdf.is_none() { table1() } else { random_segment(&model) };
        plants_agree_on(&model, &reference);
    }
}

fn plants_agree_on(model: &RobotModel, reference: &PiecewiseQuintic) {
    let model = model.clone();
    let run = |plant: &mut dyn Plant| {
        let mut controller = TrackingController::new(&ControllerSpec::default());
        track_reference(&model, plant, &mut controller, |t| reference.eval(t), 2.0)
    };
    let native = run(&mut NativePlant::new(&model, 1e-3, 1, Integrator::Rk4, PlantEffects::ALL));
    let max_diff =
        |a: &safezones::sim::TrackingTrace| a.q.iter().zip(&native.q).map(|(x, y)| (x - y).amax()).fold(0.0, f64::max);
    let one = max_diff(&run(&mut RapierPlant::new(&model, 1e-3, 1, PlantEffects::ALL)));
    let ten = max_diff(&run(&mut RapierPlant::new(&model, 1e-3, 10, PlantEffects::ALL)));
    println!("{}: max |q_rapier − q_native|: {one:e} rad (1 substep), {ten:e} rad (10 substeps)", model.name);
    assert!(one < 5e-4, "{}: plants differ by {one:e} rad", model.name);
    assert!(ten < one / 4.0, "{}: 10 substeps: {ten:e} rad, 1 substep: {one:e} rad", model.name);
}
