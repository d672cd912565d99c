//! `path-stop` (not in the paper): approach (1) with a path-consistent stop. The stop keeps the
//! arm on the task's path: the path speed κ falls from its value at t0 + t_r to 0 in t_s along
//! the nominal path (a cubic κ(τ), [`PathStop`]); t_s is the minimiser of eq. (6) under eq. (7),
//! searched exactly as `optimal` does; directed zones (eq. 9) integrated along that stop. The
//! restart resumes the path from where it stopped (κ rising at the rate limit), so the robot
//! never leaves the path the task was planned and collision-checked along. Falls back to the
//! path stop of t_s,wc when nothing is feasible (or to `[supervisor] fallback`'s stop).
//!
//! [`PathStop`]: crate::safety::scaling::PathStop

use super::optimal::{build_with, PARAMETERS};
use super::StrategyEntry;
use crate::safety::stop::StopFamily;

/// Registry entry.
pub const ENTRY: StrategyEntry = StrategyEntry {
    name: "path-stop",
    description: "approach (1) with the stop along the task's path (path speed to 0 in t_s), smallest feasible t_s; directed zones; restarts resume the path (not in the paper)",
    parameters: PARAMETERS,
    build,
};

fn build(table: &toml::Table) -> Result<Box<dyn super::StopStrategy>, String> {
    build_with(table, StopFamily::AlongPath)
}
