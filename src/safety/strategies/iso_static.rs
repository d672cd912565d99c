//! Approach (3): ISO/TS 15066 speed and separation monitoring with constant worst-case terms,
//! i.e. static safety zones.
//!
//! r = max_k r_v,k + (v_h,ISO + v_r,max)(t_r + t_s,wc) + ξ, from eq. (1) with every term at its
//! worst case: S_h = v_h,ISO (t_r + t_s,wc) with v_h,ISO = 2.0 m/s, the approach speed ISO 13855
//! (to which ISO/TS 15066 refers) prescribes near the hazard; S_r + S_s = v_r,max (t_r + t_s,wc)
//! with v_r,max = 1.7 m/s, the Panda's maximum Cartesian translational speed, kept through the
//! whole stop. With t_r = 5 ms, t_s,wc = 0.4 s, r_v = 0.085 m and ξ = 0 this is 1.5835 m, the
//! 1.583 m of the paper's Table 2.

use serde::Deserialize;

use super::{parse_params, Decision, DecisionContext, StopStrategy, StrategyEntry};
use crate::robot::{RobotModel, N_ROBOT_CAPSULES};
use crate::safety::params::SupervisorParams;

/// Registry entry.
pub const ENTRY: StrategyEntry = StrategyEntry {
    name: "iso-static",
    description: "approach (3): ISO/TS 15066 with constant worst-case terms; static zones, t_s = t_s,wc",
    parameters: &[
        ("human_speed_mps", "worst-case human approach speed (default 2.0, ISO 13855)"),
        ("robot_speed_mps", "worst-case robot speed (default 1.7, Panda max Cartesian speed)"),
    ],
    build,
};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    #[serde(default = "default_human")]
    human_speed_mps: f64,
    #[serde(default = "default_robot")]
    robot_speed_mps: f64,
}

fn default_human() -> f64 {
    2.0
}
fn default_robot() -> f64 {
    1.7
}

fn build(table: &toml::Table) -> Result<Box<dyn StopStrategy>, String> {
    let p: Params = parse_params(table)?;
    // A zero speed would collapse the static radius towards the capsule: ISO/TS 15066's terms
    // need a moving human and a moving robot.
    for (key, v) in [("human_speed_mps", p.human_speed_mps), ("robot_speed_mps", p.robot_speed_mps)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("key `{key}`: is {v}, allowed: a finite speed > 0 m/s"));
        }
    }
    Ok(Box::new(IsoStatic { human_speed_mps: p.human_speed_mps, robot_speed_mps: p.robot_speed_mps }))
}

/// The static ISO/TS 15066 strategy.
#[derive(Debug, Clone)]
pub struct IsoStatic {
    /// Worst-case human speed [m/s].
    pub human_speed_mps: f64,
    /// Worst-case robot speed [m/s].
    pub robot_speed_mps: f64,
}

impl IsoStatic {
    /// The static radius \[m\] for `model` and `params`.
    pub fn radius(&self, model: &RobotModel, params: &SupervisorParams) -> f64 {
        let r_v = model.capsules.iter().map(|c| c.radius).fold(0.0, f64::max);
        let horizon = params.reaction_time_s + params.stop_time_worst_case_s;
        r_v + (self.human_speed_mps + self.robot_speed_mps) * horizon + params.xi()
    }
}

impl StopStrategy for IsoStatic {
    fn decide(&self, ctx: &mut DecisionContext<'_>) -> Decision {
        let r = self.radius(ctx.model, ctx.params);
        // Nothing is searched: the stop is always t_s,wc (whether an engaged one meets the torque
        // limits is checked by the supervisor, StopEvent::feasible).
        let p = ctx.params;
        let mut d = ctx.paper_decision(p.stop_time_worst_case_s, [r; N_ROBOT_CAPSULES], None);
        // Its own speed bound sizes the radius; a part the supervisor bounds faster gets the
        // difference, one bounded slower keeps it.
        let horizon = p.reaction_time_s + p.stop_time_worst_case_s;
        d.human_margin_m = p.part_margins(self.human_speed_mps, horizon).map(|m| m.max(0.0));
        d
    }
}
