//! The robot's own safety layer (`[robot_safety]`), below the supervisor: the reflexes a
//! Panda's controller runs every millisecond. A joint beyond its position or velocity limit, or
//! an arm farther from its reference than the tracking bound, faults the run; the arm is then
//! braked to rest and the run ends with status `fault`.

use serde::{Deserialize, Serialize};

use crate::math::JointVec;
use crate::robot::RobotModel;

/// `[robot_safety]` of an experiment. The limits are the robot file's (`[limits]` q_min, q_max,
/// dq_max: the Panda's datasheet values); the margins widen them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSafetySpec {
    /// Whether the reflexes run (false: a run can only end ok, timeout or diverged).
    pub enabled: bool,
    /// A joint faults beyond [q_min − margin, q_max + margin] \[rad\].
    pub position_margin_rad: f64,
    /// A joint faults when |dq_i| > dq_max,i + margin [rad/s].
    pub velocity_margin_radps: f64,
    /// The arm faults when max_i |q_i − q_d,i| exceeds this \[rad\].
    pub tracking_error_rad: f64,
}

impl Default for RobotSafetySpec {
    /// Enabled; the datasheet limits widened by 0.01 rad and 0.01 rad/s; a tracking bound of
    /// 0.1 rad. The tasks are drawn so that one joint reaches dq_max exactly at the middle of
    /// each segment (a restart reaches it too), and a stop may end exactly at a joint limit: a
    /// plant tracking such a plan exceeds the velocity limit by up to 6.5e-4 rad/s (native-rk4;
    /// rapier and native-euler lag and stay below) and follows it within 1.3 mrad. The margins,
    /// 15 and 8 times that, let a tracked feasible plan through; a runaway crosses them within
    /// a step or two. 0.1 rad of tracking error moves the flange of the outstretched arm by up
    /// to 8.5 cm, a third of a zone radius: the zones the supervisor certified are no longer
    /// the arm's.
    fn default() -> Self {
        RobotSafetySpec {
            enabled: true,
            position_margin_rad: 0.01,
            velocity_margin_radps: 0.01,
            tracking_error_rad: 0.1,
        }
    }
}

/// Which reflex fired.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum FaultReason {
    /// A joint left its position range.
    JointPosition,
    /// A joint exceeded its velocity limit.
    JointVelocity,
    /// The arm left its reference by more than the tracking bound.
    TrackingError,
}

impl FaultReason {
    /// Every reason, in the order of [`Self::as_str`]'s arms.
    pub const ALL: [FaultReason; 3] =
        [FaultReason::JointPosition, FaultReason::JointVelocity, FaultReason::TrackingError];

    /// Name as in `runs.csv`.
    pub fn as_str(&self) -> &'static str {
        match self {
            FaultReason::JointPosition => "joint-position",
            FaultReason::JointVelocity => "joint-velocity",
            FaultReason::TrackingError => "tracking-error",
        }
    }

    /// The reason named `text` (as in `runs.csv`).
    pub fn parse(text: &str) -> Option<FaultReason> {
        FaultReason::ALL.into_iter().find(|r| r.as_str() == text)
    }
}

impl std::fmt::Display for FaultReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// A fault: the reflex, the joint (0-based; 1-based on disk) and when.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// Which reflex fired.
    pub reason: FaultReason,
    /// The joint that violated it (the worst one for the tracking bound), 0-based.
    pub joint: usize,
    /// Time of the sample that violated it \[s\].
    pub at_s: f64,
    /// The violating value: q \[rad\], dq [rad/s] or |q − q_d| \[rad\].
    pub value: f64,
}

impl RobotSafetySpec {
    /// The first violation at this sample (position, then velocity, then tracking; the lowest
    /// joint first), if any.
    pub fn check(&self, model: &RobotModel, t: f64, q: &JointVec, dq: &JointVec, q_d: &JointVec) -> Option<Fault> {
        if !self.enabled {
            return None;
        }
        let l = &model.limits;
        let fault = |reason, joint, value| Some(Fault { reason, joint, at_s: t, value });
        let m = self.position_margin_rad;
        if let Some(i) = (0..model.dof()).find(|&i| !(q[i] >= l.q_min[i] - m && q[i] <= l.q_max[i] + m)) {
            return fault(FaultReason::JointPosition, i, q[i]);
        }
        if let Some(i) = (0..model.dof()).find(|&i| !(dq[i].abs() <= l.dq_max[i] + self.velocity_margin_radps)) {
            return fault(FaultReason::JointVelocity, i, dq[i]);
        }
        // A reference that is not a number is a broken strategy, not the arm straying: the
        // episode reports it as diverged once the state follows.
        let worst = (0..model.dof())
            .map(|i| (i, (q[i] - q_d[i]).abs()))
            .filter(|(_, e)| e.is_finite())
            .fold(None, |best: Option<(usize, f64)>, x| if best.is_none_or(|b| x.1 > b.1) { Some(x) } else { best });
        match worst {
            Some((i, e)) if e > self.tracking_error_rad => fault(FaultReason::TrackingError, i, e),
            _ => None,
        }
    }
}

impl crate::error::Validate for RobotSafetySpec {
    fn validate(&self) -> Result<(), crate::error::Problem> {
        use crate::error::check;
        check::nonnegative("position_margin_rad", self.position_margin_rad)?;
        check::nonnegative("velocity_margin_radps", self.velocity_margin_radps)?;
        check::positive("tracking_error_rad", self.tracking_error_rad)
    }
}

/// Longest the brakes are given to bring the arm to rest after a fault \[s\]; the trace ends at
/// rest or then.
pub const BRAKE_MAX_S: f64 = 2.0;
