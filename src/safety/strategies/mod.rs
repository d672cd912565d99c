//! Stopping strategies: how the supervisor sizes the safety zones at each tick.
//!
//! A strategy is one [`StopStrategy`] implementation in its own file plus one line in
//! [`REGISTRY`]. The paper's three approaches are the first three entries.

use serde::de::DeserializeOwned;

use crate::human::HumanState;
use crate::robot::{RneaData, RobotModel};
use crate::trajectory::JointState;

use super::params::SupervisorParams;
use super::stop::{stop_is_feasible, StopFamily, StopTrajectory};
use super::zones::{radii, reaction_distances, stop_distances, CapsuleValues};

pub mod fault_nan;
pub mod fixed_time;
pub mod free_final;
pub mod iso_dynamic;
pub mod iso_static;
pub mod optimal;
pub mod tentative;

/// What a strategy decides at one supervisor tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// The stop that would be engaged at t0 + t_r if the zones meet the human: it must start at
    /// [`DecisionContext::stop_start`] (the supervisor checks). Its duration is t_s.
    pub stop: StopTrajectory,
    /// Safety-zone radii r_SZ,k of the four capsules \[m\].
    pub radii_m: CapsuleValues,
    /// Whether the strategy's search found a stop meeting eq. (7) (false: it fell back to the
    /// worst case); None for a strategy whose stop time is fixed and searches nothing. The
    /// supervisor checks every stop it engages itself ([`StopEvent::feasible`]).
    ///
    /// [`StopEvent::feasible`]: crate::safety::supervisor::StopEvent::feasible
    pub feasible: Option<bool>,
}

impl Decision {
    /// Stop time t_s of the chosen stop \[s\].
    pub fn stop_time_s(&self) -> f64 {
        self.stop.duration()
    }
}

/// Everything a strategy may look at. New fields can be added without breaking strategies.
pub struct DecisionContext<'a> {
    /// The robot.
    pub model: &'a RobotModel,
    /// Supervisor parameters (t_r, v_h, t_s,min, t_s,wc, ξ, δ mode, sampling).
    pub params: &'a SupervisorParams,
    /// The tracked reference at t0, t0 + t_r/2 and t0 + t_r; a stop starts from the last.
    pub reaction: &'a [JointState; 3],
    /// The human at t0 (capsules in the base frame).
    pub human: &'a HumanState,
    /// The previous tick's decision (None at the first tick).
    pub previous: Option<&'a Decision>,
    /// Work buffer for dynamics.
    pub rnea: &'a mut RneaData,
}

impl DecisionContext<'_> {
    /// The predicted state at t0 + t_r, where a stop would start.
    pub fn stop_start(&self) -> &JointState {
        &self.reaction[2]
    }

    /// The stop of `family` of duration `t_s` from [`Self::stop_start`].
    pub fn stop(&self, family: StopFamily, t_s: f64) -> StopTrajectory {
        StopTrajectory::of(family, self.stop_start(), t_s)
    }

    /// Zone radii for `stop`: S_r along the reaction interval, S_s along the stop, directed at
    /// the human (eq. 9) or undirected.
    pub fn zone_radii(&self, stop: &StopTrajectory, directed: bool) -> CapsuleValues {
        let p = self.params;
        let s_r = reaction_distances(self.model, self.reaction, p.reaction_time_s);
        let s_s = stop_distances(self.model, stop, p.zone_samples, directed.then_some((self.human, p)));
        radii(self.model, p, stop.duration(), &s_r, &s_s)
    }

    /// Zone radii for the paper's stop of `t_s` (back to where it starts).
    pub fn dynamic_radii(&self, t_s: f64, directed: bool) -> CapsuleValues {
        self.zone_radii(&self.stop(StopFamily::ReturnToStart, t_s), directed)
    }

    /// Whether `stop` is feasible (eq. 7 and joint limits at the sampled instants).
    pub fn stop_feasible(&mut self, stop: &StopTrajectory) -> bool {
        let p = self.params;
        stop_is_feasible(self.model, self.rnea, stop, p.feasibility_samples, p.torque_margin)
    }

    /// Whether the paper's stop of `t_s` is feasible.
    pub fn feasible(&mut self, t_s: f64) -> bool {
        self.feasible_in(StopFamily::ReturnToStart, t_s)
    }

    /// Whether the stop of `family` and duration `t_s` is feasible.
    pub fn feasible_in(&mut self, family: StopFamily, t_s: f64) -> bool {
        let stop = self.stop(family, t_s);
        self.stop_feasible(&stop)
    }

    /// The decision to stop along the paper's stop of `t_s` with zones `radii_m`.
    pub fn paper_decision(&self, t_s: f64, radii_m: CapsuleValues, feasible: Option<bool>) -> Decision {
        Decision { stop: self.stop(StopFamily::ReturnToStart, t_s), radii_m, feasible }
    }
}

/// A stopping strategy (the paper's approaches 1–3 and any user's own).
pub trait StopStrategy: Send + Sync {
    /// Registry name.
    fn name(&self) -> &'static str;
    /// The decision at one tick.
    fn decide(&self, ctx: &mut DecisionContext<'_>) -> Decision;
}

/// One registered strategy.
pub struct StrategyEntry {
    /// Name used in experiment files.
    pub name: &'static str,
    /// What it is (and which approach of the paper).
    pub description: &'static str,
    /// Its parameters: (key, meaning and default).
    pub parameters: &'static [(&'static str, &'static str)],
    /// Builds it from its `[approach.params]` table (unknown keys rejected).
    pub build: fn(&toml::Table) -> Result<Box<dyn StopStrategy>, String>,
}

/// All built-in strategies. Add yours here.
pub const REGISTRY: &[StrategyEntry] = &[
    optimal::ENTRY,
    tentative::ENTRY,
    iso_static::ENTRY,
    free_final::ENTRY,
    iso_dynamic::ENTRY,
    fixed_time::ENTRY,
    fault_nan::ENTRY,
];

/// Looks up a strategy by name.
pub fn find_strategy(name: &str) -> Option<&'static StrategyEntry> {
    REGISTRY.iter().find(|e| e.name == name)
}

/// Names of all registered strategies, comma-separated (for error messages).
pub fn strategy_names() -> String {
    REGISTRY.iter().map(|e| e.name).collect::<Vec<_>>().join(", ")
}

/// For a strategy without parameters: rejects every key of its table.
pub fn no_params(table: &toml::Table) -> Result<(), String> {
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Nothing {}
    parse_params::<Nothing>(table).map(|_| ())
}

/// Parses a strategy's parameter table into its serde struct (strict: unknown keys rejected).
pub fn parse_params<T: DeserializeOwned>(table: &toml::Table) -> Result<T, String> {
    T::deserialize(toml::Value::Table(table.clone())).map_err(|e| e.to_string().trim_end().to_string())
}
