//! A worked example of a user strategy (docs/src/strategy-rust.md): dynamic zones around a
//! stop of one fixed duration, directed or not. A baseline between approaches (2) and (3).

use serde::Deserialize;

use super::{parse_params, Decision, DecisionContext, StopStrategy, StrategyEntry};

/// Registry entry.
pub const ENTRY: StrategyEntry = StrategyEntry {
    name: "fixed-time",
    description: "example: dynamic zones for a stop of fixed duration (not in the paper)",
    parameters: &[
        ("stop_time_s", "the stop time t_s in seconds (default: t_s,wc)"),
        ("directed", "project the stop distance on the direction to the human, eq. (9) (default false)"),
    ],
    build,
};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    stop_time_s: Option<f64>,
    #[serde(default)]
    directed: bool,
}

fn build(table: &toml::Table) -> Result<Box<dyn StopStrategy>, String> {
    let p: Params = parse_params(table)?;
    if let Some(t) = p.stop_time_s {
        if !(t.is_finite() && t > 0.0) {
            return Err(format!("key `stop_time_s`: is {t}, allowed: a finite time > 0"));
        }
    }
    Ok(Box::new(FixedTime { stop_time_s: p.stop_time_s, directed: p.directed }))
}

/// Zones for a stop of fixed duration.
#[derive(Debug, Clone)]
pub struct FixedTime {
    /// t_s \[s\]; None: t_s,wc.
    pub stop_time_s: Option<f64>,
    /// Directed stop distance (eq. 9).
    pub directed: bool,
}

impl StopStrategy for FixedTime {
    fn decide(&self, ctx: &mut DecisionContext<'_>) -> Decision {
        let t_s = self.stop_time_s.unwrap_or(ctx.params.stop_time_worst_case_s);
        // The paper's stop (back to q_i) of t_s. Nothing searched: `feasible` is None (a
        // search reports Some(found), using ctx.feasible(t_s), eq. (7) at the sampled
        // instants); the supervisor checks every stop it engages itself.
        ctx.paper_decision(t_s, ctx.dynamic_radii(t_s, self.directed), None)
    }
}
