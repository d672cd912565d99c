//! Approach (2), after the paper's ref. \[22\]: the first feasible of n linearly spaced
//! candidate stop times t_s,wc·j/n, j = 1..n; undirected zones.

use serde::Deserialize;

use super::{parse_params, Decision, DecisionContext, StopStrategy, StrategyEntry};
use crate::safety::stop::StopFamily;

/// Registry entry.
pub const ENTRY: StrategyEntry = StrategyEntry {
    name: "tentative",
    description: "approach (2): first feasible of n linearly spaced tentative stop times; undirected zones",
    parameters: &[("candidates", "number n of tentative stop times t_s,wc·j/n, j = 1..n (default 10)")],
    build,
};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {
    #[serde(default = "default_candidates")]
    candidates: usize,
}

fn default_candidates() -> usize {
    10
}

fn build(table: &toml::Table) -> Result<Box<dyn StopStrategy>, String> {
    let p: Params = parse_params(table)?;
    if !(1..=1000).contains(&p.candidates) {
        return Err(format!("key `candidates`: is {}, allowed: 1..=1000", p.candidates));
    }
    Ok(Box::new(Tentative { candidates: p.candidates }))
}

/// The tentative-stop-times strategy.
#[derive(Debug, Clone)]
pub struct Tentative {
    /// Number of candidates n.
    pub candidates: usize,
}

impl Tentative {
    /// The first feasible candidate, if any.
    pub fn first_feasible(&self, ctx: &mut DecisionContext<'_>) -> Option<f64> {
        let t_wc = ctx.params.stop_time_worst_case_s;
        (1..=self.candidates).map(|j| t_wc * j as f64 / self.candidates as f64).find(|&t| ctx.feasible(t))
    }
}

impl StopStrategy for Tentative {
    fn decide(&self, ctx: &mut DecisionContext<'_>) -> Decision {
        match self.first_feasible(ctx) {
            Some(t_s) => ctx.paper_decision(t_s, ctx.dynamic_radii(t_s, false), Some(true)),
            None => {
                let stop = ctx.fallback_stop(StopFamily::ReturnToStart);
                ctx.decision(stop, ctx.zone_radii(&stop, false), Some(false))
            }
        }
    }
}
