//! Sigmoid joint friction of Gaz et al. (2019), on the actuation side (it opposes motion).

use super::model::RobotModel;
use crate::math::JointVec;

/// Friction torque [N·m] at joint velocities `dq` [rad/s]:
/// `tau_f,j = phi1/(1+exp(−phi2 (dq_j+phi3))) − phi1/(1+exp(−phi2 phi3))`, zero at rest.
pub fn friction_torque(model: &RobotModel, dq: &JointVec) -> JointVec {
    let f = &model.friction;
    JointVec::from_fn(|i, _| f.phi1[i] / (1.0 + (-f.phi2[i] * (dq[i] + f.phi3[i])).exp()) - f.offset[i])
}
