//! `free-final` (the paper's future work, not in the paper): approach (1) with the final
//! configuration of the stop left free. The stop is the glide ([`StopFamily::Glide`]): the
//! quintic to rest at q_f = q_i + dq·t_s/2 + ddq·t_s²/20, where every joint brakes without
//! reversing and with the least peak acceleration any q_f allows; t_s is then the minimiser of
//! eq. (6) under eq. (7) and the joint limits, searched exactly as `optimal` does (the joint
//! limits, which the glide can now run into, computed exactly first). Directed zones (eq. 9).
//! Falls back to the glide of t_s,wc when nothing is feasible. The restart after the stop goes,
//! as after any stop, from where the robot came to rest to the waypoint it was heading to.

use super::optimal::{build_with, PARAMETERS};
use super::StrategyEntry;
use crate::safety::stop::StopFamily;

/// Registry entry.
pub const ENTRY: StrategyEntry = StrategyEntry {
    name: "free-final",
    description: "approach (1) with a free final configuration: the glide to rest at q + dq t_s/2 + ddq t_s^2/20, smallest feasible t_s; directed zones (not in the paper)",
    parameters: PARAMETERS,
    build,
};

fn build(table: &toml::Table) -> Result<Box<dyn super::StopStrategy>, String> {
    build_with(table, StopFamily::Glide)
}
