//! Reference test: RNEA, CRBA, g, C·dq, friction and FK against independent Pinocchio values.
mod common;

use safezones::math::jv;
use safezones::robot::{
    coriolis_vector, crba, forward_kinematics, friction_torque, gravity_vector, inverse_dynamics, rnea, CrbaData,
    RneaData, RobotModel, Terms, FLANGE,
};

const TOL_DYN: f64 = 1e-9;
const TOL_FK: f64 = 1e-12;

fn assert_close(what: &str, id: &serde_json::Value, ours: &[f64], theirs: &[f64], tol: f64) {
    assert_eq!(ours.len(), theirs.len());
    for (k, (a, b)) in ours.iter().zip(theirs).enumerate() {
        assert!(
            (a - b).abs() <= tol,
            "case {id}: {what}[{k}] = {a:e}, reference {b:e}, |diff| = {:e} > {tol:e}",
            (a - b).abs()
        );
    }
}

#[test]
fn every_reference_case_matches() {
    let model = RobotModel::panda();
    let mut data = RneaData::default();
    let mut crba_data = CrbaData::default();
    let cases = common::reference_cases();
    assert_eq!(cases.len(), 10, "the reference file holds 10 cases");
    for c in &cases {
        let (q, dq, ddq) = (jv(c.q), jv(c.dq), jv(c.ddq));
        assert_close("tau", &c.id, inverse_dynamics(&model, &mut data, &q, &dq, &ddq).as_slice(), &c.tau, TOL_DYN);
        assert_close(
            "tau_rigid",
            &c.id,
            rnea(&model, &mut data, &q, &dq, &ddq, Terms::RIGID).as_slice(),
            &c.tau_rigid,
            TOL_DYN,
        );
        assert_close("g", &c.id, gravity_vector(&model, &mut data, &q).as_slice(), &c.g, TOL_DYN);
        assert_close("Cdq", &c.id, coriolis_vector(&model, &mut data, &q, &dq).as_slice(), &c.cdq, TOL_DYN);
        assert_close("friction", &c.id, friction_torque(&model, &dq).as_slice(), &c.friction, TOL_DYN);
        let m = crba(&model, &mut crba_data, &q);
        for i in 0..7 {
            let row: Vec<f64> = (0..7).map(|j| m[(i, j)]).collect();
            assert_close(&format!("M[{i}]"), &c.id, &row, &c.m[i], TOL_DYN);
        }
        let poses = forward_kinematics(&model, &q);
        assert_close("flange_position", &c.id, poses.pos[FLANGE].as_slice(), &c.flange_position, TOL_FK);
        for i in 0..3 {
            let row: Vec<f64> = (0..3).map(|j| poses.rot[FLANGE][(i, j)]).collect();
            assert_close(&format!("flange_rotation[{i}]"), &c.id, &row, &c.flange_rotation[i], TOL_FK);
        }
    }
}

#[test]
fn flange_at_zero_configuration() {
    let model = RobotModel::panda();
    let p = forward_kinematics(&model, &safezones::JointVec::zeros()).pos[FLANGE];
    assert!((p - safezones::Vec3::new(0.088, 0.0, 0.926)).norm() < 1e-12, "flange at q = 0 is {p:?}");
}
