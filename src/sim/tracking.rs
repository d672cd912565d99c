//! Simulating a whole reference trajectory through controller and plant.

use super::controller::TrackingController;
use super::plant::Plant;
use crate::math::JointVec;
use crate::robot::RobotModel;
use crate::trajectory::JointState;

/// Time series of one tracked reference, one sample per control step (plus the final state).
#[derive(Debug, Clone, Default)]
pub struct TrackingTrace {
    /// Time \[s\].
    pub t: Vec<f64>,
    /// Measured joint positions \[rad\].
    pub q: Vec<JointVec>,
    /// Measured joint velocities [rad/s].
    pub dq: Vec<JointVec>,
    /// Commanded torques [N·m] (applied during the following step).
    pub tau_cmd: Vec<JointVec>,
    /// Reference positions \[rad\].
    pub q_d: Vec<JointVec>,
    /// Control steps with at least one saturated joint.
    pub saturated_steps: u64,
}

impl TrackingTrace {
    /// Largest |q − q_d| over all samples and joints \[rad\].
    pub fn max_tracking_error(&self) -> f64 {
        self.q.iter().zip(&self.q_d).map(|(q, qd)| (q - qd).amax()).fold(0.0, f64::max)
    }
}

/// Starts the plant at the reference's initial state and tracks `reference(t)` for
/// `duration` \[s\] (rounded to whole plant steps).
pub fn track_reference(
    model: &RobotModel,
    plant: &mut dyn Plant,
    controller: &mut TrackingController,
    reference: impl Fn(f64) -> JointState,
    duration: f64,
) -> TrackingTrace {
    let dt = plant.dt();
    let steps = (duration / dt).round() as usize;
    let start = reference(0.0);
    plant.reset(&start.q, &start.dq);
    let mut trace = TrackingTrace::default();
    for k in 0..=steps {
        let t = k as f64 * dt;
        let r = reference(t);
        let (q, dq) = plant.state();
        let tau = controller.torque(model, &r, &q, &dq);
        trace.t.push(t);
        trace.q.push(q);
        trace.dq.push(dq);
        trace.tau_cmd.push(tau);
        trace.q_d.push(r.q);
        if k < steps {
            plant.step(&tau);
        }
    }
    trace.saturated_steps = controller.saturated_steps;
    trace
}
