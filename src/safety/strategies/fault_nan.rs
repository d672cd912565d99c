//! A deliberately broken strategy for fault-injection tests: it always reports danger-sized
//! zones and a NaN stop time, so the first stop drives the state non-finite. A run using it
//! must end `diverged` while the rest of the batch finishes.

use super::{parse_params, Decision, DecisionContext, StopStrategy, StrategyEntry};
use crate::robot::N_ROBOT_CAPSULES;

/// Registry entry.
pub const ENTRY: StrategyEntry = StrategyEntry {
    name: "fault-nan",
    description: "fault injection for tests: NaN stop time, the run diverges (never use for results)",
    parameters: &[],
    build,
};

#[derive(Debug, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Params {}

fn build(table: &toml::Table) -> Result<Box<dyn StopStrategy>, String> {
    let _: Params = parse_params(table)?;
    Ok(Box::new(FaultNan))
}

/// See the module documentation.
#[derive(Debug, Clone)]
pub struct FaultNan;

impl StopStrategy for FaultNan {
    fn name(&self) -> &'static str {
        "fault-nan"
    }

    fn decide(&self, _ctx: &mut DecisionContext<'_>) -> Decision {
        Decision { stop_time_s: f64::NAN, radii_m: [1e9; N_ROBOT_CAPSULES], feasible: false }
    }
}
