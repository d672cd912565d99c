//! Computed-torque tracking controller (SPEC §5), running at the plant rate:
//! `tau = RNEA(q, dq, ddq_d + Kp (q_d − q) + Kd (dq_d − dq)) + tau_f(dq)`, saturated at ±tau_max.

use serde::{Deserialize, Serialize};

use crate::math::{JointVec, N_JOINTS};
use crate::robot::{rnea, RneaData, RobotModel, Terms};
use crate::trajectory::JointState;

/// `[controller]` of an experiment: PD gains of the computed-torque outer loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// Proportional gain per joint [1/s²] (acceleration per rad of error).
    #[serde(default = "default_kp")]
    pub kp_per_s2: [f64; N_JOINTS],
    /// Derivative gain per joint [1/s] (acceleration per rad/s of error).
    #[serde(default = "default_kd")]
    pub kd_per_s: [f64; N_JOINTS],
}

impl crate::error::Validate for ControllerSpec {
    fn validate(&self) -> Result<(), crate::error::Problem> {
        for (key, gains) in [("kp_per_s2", &self.kp_per_s2), ("kd_per_s", &self.kd_per_s)] {
            for (i, &g) in gains.iter().enumerate() {
                crate::error::check::nonnegative(&format!("{key}[{i}]"), g)?;
            }
        }
        Ok(())
    }
}

/// Default: every joint's error dynamics critically damped at ω = 50 rad/s (8 Hz), well
/// below the 1 kHz loop (ω·dt = 0.05).
fn default_kp() -> [f64; N_JOINTS] {
    [2500.0; N_JOINTS]
}
fn default_kd() -> [f64; N_JOINTS] {
    [100.0; N_JOINTS]
}

impl Default for ControllerSpec {
    fn default() -> Self {
        ControllerSpec { kp_per_s2: default_kp(), kd_per_s: default_kd() }
    }
}

/// The controller's gains and its per-run state (work buffer and saturation counter).
#[derive(Debug, Clone)]
pub struct TrackingController {
    kp: JointVec,
    kd: JointVec,
    rnea: RneaData,
    /// Number of control steps in which at least one joint torque was clipped at ±tau_max.
    pub saturated_steps: u64,
    /// Largest max_i |tau_i| / tau_max,i demanded before clipping.
    pub peak_demand_ratio: f64,
}

impl TrackingController {
    /// A controller with the gains of `spec`.
    pub fn new(spec: &ControllerSpec) -> Self {
        TrackingController {
            kp: JointVec::from(spec.kp_per_s2),
            kd: JointVec::from(spec.kd_per_s),
            rnea: RneaData::default(),
            saturated_steps: 0,
            peak_demand_ratio: 0.0,
        }
    }

    /// Commanded torques [N·m] to track `reference` from the measured (`q`, `dq`).
    pub fn torque(&mut self, model: &RobotModel, reference: &JointState, q: &JointVec, dq: &JointVec) -> JointVec {
        let ddq =
            reference.ddq + self.kp.component_mul(&(reference.q - q)) + self.kd.component_mul(&(reference.dq - dq));
        let mut tau = *rnea(model, &mut self.rnea, q, dq, &ddq, Terms::ALL);
        let mut clipped = false;
        for i in 0..N_JOINTS {
            let limit = model.limits.tau_max[i];
            self.peak_demand_ratio = self.peak_demand_ratio.max(tau[i].abs() / limit);
            if tau[i].abs() > limit {
                tau[i] = tau[i].clamp(-limit, limit);
                clipped = true;
            }
        }
        self.saturated_steps += clipped as u64;
        tau
    }
}
