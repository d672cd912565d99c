//! Computed-torque tracking controller (SPEC §5), running at the plant rate:
//! `tau = RNEA(q, dq, ddq_d + Kp (q_d − q) + Kd (dq_d − dq)) + tau_f(dq)`, saturated at ±tau_max.

use serde::{Deserialize, Serialize};

use crate::math::JointVec;
use crate::robot::{rnea, RneaData, RobotModel, Terms};
use crate::trajectory::JointState;

/// `[controller]` of an experiment: PD gains of the computed-torque outer loop, one per joint
/// of the robot; absent, every joint's default (the plan fills it in, so the manifest records
/// the gains used).
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// Proportional gain per joint [1/s²] (acceleration per rad of error).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kp_per_s2: Option<Vec<f64>>,
    /// Derivative gain per joint [1/s] (acceleration per rad/s of error).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kd_per_s: Option<Vec<f64>>,
}

impl crate::error::Validate for ControllerSpec {
    fn validate(&self) -> Result<(), crate::error::Problem> {
        for (key, gains) in [("kp_per_s2", &self.kp_per_s2), ("kd_per_s", &self.kd_per_s)] {
            for (i, &g) in gains.iter().flatten().enumerate() {
                crate::error::check::nonnegative(&format!("{key}[{i}]"), g)?;
            }
        }
        Ok(())
    }
}

/// Default: every joint's error dynamics critically damped at ω = 50 rad/s (8 Hz), well
/// below the 1 kHz loop (ω·dt = 0.05).
pub const DEFAULT_KP_PER_S2: f64 = 2500.0;
/// See [`DEFAULT_KP_PER_S2`].
pub const DEFAULT_KD_PER_S: f64 = 100.0;

impl ControllerSpec {
    /// The gains for an `n`-joint robot: the given ones (which must number `n`: the key and
    /// what is allowed otherwise) or the defaults.
    pub fn resolved(&self, n: usize) -> Result<ControllerSpec, crate::error::Problem> {
        let one = |key: &str, given: &Option<Vec<f64>>, default: f64| match given {
            None => Ok(vec![default; n]),
            Some(g) if g.len() == n => Ok(g.clone()),
            Some(g) => Err(crate::error::Problem::new(
                key,
                format!("has {} gains; allowed: one per joint of the robot ({n})", g.len()),
            )),
        };
        Ok(ControllerSpec {
            kp_per_s2: Some(one("kp_per_s2", &self.kp_per_s2, DEFAULT_KP_PER_S2)?),
            kd_per_s: Some(one("kd_per_s", &self.kd_per_s, DEFAULT_KD_PER_S)?),
        })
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
    /// A controller with the gains of `spec` (the defaults where it has none).
    pub fn new(spec: &ControllerSpec) -> Self {
        let gains = |g: &Option<Vec<f64>>, default: f64| match g {
            Some(g) => RobotModel::joint_vec(g),
            None => JointVec::repeat(default),
        };
        TrackingController {
            kp: gains(&spec.kp_per_s2, DEFAULT_KP_PER_S2),
            kd: gains(&spec.kd_per_s, DEFAULT_KD_PER_S),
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
        for i in 0..model.dof() {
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
