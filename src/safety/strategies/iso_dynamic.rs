//! `iso-dynamic` (not in the paper): the ISO/TS 15066 speed-and-separation formula with the
//! robot's speed now in place of its worst case, and no dynamics.
//!
//! S_p = v_h (t_r + t_s,wc) + v_r t_r + S_s + ξ with v_r the fastest end-cap extreme of the
//! four capsules at t0 and S_s = v_r t_s,wc / 2 (a constant-deceleration stop from v_r lasting
//! t_s,wc); r_SZ,k = r_v,k + S_p. The stop is t_s,wc. It sits between approaches (2) and (3):
//! what an integrator without the paper's optimiser would deploy. Its S_s assumes the stop
//! brakes along a straight line at constant deceleration, which the engaged quintic stop
//! (back to where it began) does not: the zones are not an upper bound of the stop's sweep.

use super::{no_params, Decision, DecisionContext, StopStrategy, StrategyEntry};
use crate::robot::N_ROBOT_CAPSULES;
use crate::safety::zones::end_caps;

/// Registry entry.
pub const ENTRY: StrategyEntry = StrategyEntry {
    name: "iso-dynamic",
    description: "ISO/TS 15066 with the robot's current speed: r = r_v + v_h (t_r + t_s,wc) + v_r (t_r + t_s,wc/2) + xi (not in the paper)",
    parameters: &[],
    build,
};

fn build(table: &toml::Table) -> Result<Box<dyn StopStrategy>, String> {
    no_params(table)?;
    Ok(Box::new(IsoDynamic))
}

/// The speed-dependent ISO/TS 15066 strategy.
#[derive(Debug, Clone)]
pub struct IsoDynamic;

impl IsoDynamic {
    /// The fastest end-cap extreme of the four capsules at the reaction state t0 [m/s].
    pub fn robot_speed(ctx: &DecisionContext<'_>) -> f64 {
        let now = &ctx.reaction[0];
        let caps = end_caps(ctx.model, &now.q, &now.dq);
        caps.velocities.iter().map(|(a, b)| a.norm().max(b.norm())).fold(0.0, f64::max)
    }
}

impl StopStrategy for IsoDynamic {
    fn decide(&self, ctx: &mut DecisionContext<'_>) -> Decision {
        let p = ctx.params;
        let (t_r, t_wc) = (p.reaction_time_s, p.stop_time_worst_case_s);
        let v_r = Self::robot_speed(ctx);
        let s_p = p.human_speed_mps * (t_r + t_wc) + v_r * t_r + v_r * t_wc / 2.0 + p.xi();
        let radii: [f64; N_ROBOT_CAPSULES] = std::array::from_fn(|k| ctx.model.capsules[k].radius + s_p);
        ctx.paper_decision(t_wc, radii, None)
    }
}
