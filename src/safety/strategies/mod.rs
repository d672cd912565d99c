//! Stopping strategies: how the supervisor sizes the safety zones at each tick.
//!
//! A strategy is one [`StopStrategy`] implementation and one [`StrategyEntry`] that names it
//! and builds it from its `[approach.params]` table. [`Registry::builtin`] holds the built-in
//! ones (the paper's three approaches first); a crate of one's own adds its strategies with
//! [`Registry::with`] and passes the registry to the loaders and the runner
//! (`examples/own_strategy.rs`), without forking this crate.

use serde::de::DeserializeOwned;

use crate::human::HumanState;
use crate::robot::{RneaData, RobotModel};
use crate::trajectory::JointState;

use super::params::{Fallback, SupervisorParams};
use super::scaling::Ahead;
use super::stop::{check_stop, sample_load, stop_is_feasible, SampleLoad, StopFamily, StopTrajectory, Violation};
use super::zones::{radii, reaction_and_stop_distances, CapsuleValues};

pub mod fixed_time;
pub mod free_final;
pub mod iso_dynamic;
pub mod iso_speed_scaling;
pub mod iso_static;
pub mod optimal;
pub mod optimal_scaling;
pub mod path_stop;
pub mod ssm_pfl;
pub mod tentative;

/// What a strategy decides at one supervisor tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Decision {
    /// The stop that would be engaged at t0 + t_r if the zones meet the human: it must start at
    /// [`DecisionContext::stop_start`] (the supervisor checks). Its duration is t_s.
    pub stop: StopTrajectory,
    /// Safety-zone radii r_SZ,k of the four capsules \[m\].
    pub radii_m: CapsuleValues,
    /// Whether the strategy's search found a stop meeting eq. (7) (false: it fell back, see
    /// [`DecisionContext::fallback_stop`]); None for a strategy whose stop time is fixed and searches nothing. The
    /// supervisor checks every stop it engages itself ([`StopEvent::feasible`]).
    ///
    /// [`StopEvent::feasible`]: crate::safety::supervisor::StopEvent::feasible
    pub feasible: Option<bool>,
    /// The path speed κ ∈ [0, 1] commanded from t0 on ([`DecisionContext::speed`]: 1 unless the
    /// decision was made in [`DecisionContext::at_speed`]); the reaction states, and so the
    /// stop's start, are those of this command.
    pub speed: f64,
    /// Per human capsule, the margin \[m\] its own speed bound adds to the zones `radii_m`
    /// hold for it (`human_speed_model = "per-part"`: (v_j − v_h)·(t_r + t_s), see
    /// [`SupervisorParams::part_margins`]); zeros for a uniform human. The zone test keeps
    /// robot capsule k and human capsule j apart by r_SZ,k + r_j + this.
    pub human_margin_m: super::params::HumanValues,
    /// Per human part, whether a contact with it is admitted under power and force limiting
    /// (`ssm-pfl`): every contact that could happen before the robot can stop stays within the
    /// part's body regions' limits, so the zone test leaves the part out. False for every part
    /// under every other strategy (speed and separation monitoring alone).
    pub admitted: [bool; 6],
}

impl Decision {
    /// The margins the zone test grows each human part by: [`Self::human_margin_m`], and for an
    /// [`Self::admitted`] part −∞ (no zone keeps it away).
    pub fn zone_margins(&self) -> super::params::HumanValues {
        std::array::from_fn(|j| if self.admitted[j] { f64::NEG_INFINITY } else { self.human_margin_m[j] })
    }

    /// Stop time t_s of the chosen stop \[s\].
    pub fn stop_time_s(&self) -> f64 {
        self.stop.duration()
    }
}

/// Everything a strategy may look at. New fields can be added without breaking strategies,
/// nor programs that build one ([`DecisionContext::new`] and its `with_` setters: the struct
/// cannot be built by a literal outside this crate).
#[non_exhaustive]
pub struct DecisionContext<'a> {
    /// The robot.
    pub model: &'a RobotModel,
    /// Supervisor parameters (t_r, v_h, t_s,min, t_s,wc, ξ, δ mode, sampling).
    pub params: &'a SupervisorParams,
    /// The tracked reference at t0, t0 + t_r/2 and t0 + t_r; a stop starts from the last.
    pub reaction: &'a [JointState; 3],
    /// The human as perceived at t0 (capsules in the base frame): the last frame received,
    /// `human_age_s` old.
    pub human: &'a HumanState,
    /// How long before t0 the perceived human was captured \[s\] (0 with perfect perception;
    /// `supervisor.xi_m = "from-perception"` covers the motion since).
    pub human_age_s: f64,
    /// The previous tick's decision (None at the first tick).
    pub previous: Option<&'a Decision>,
    /// Work buffer for dynamics.
    pub rnea: &'a mut RneaData,
    /// The motion ahead (the plan and the task's segments), for speed scaling and stops along
    /// the path; None in a context built without a supervisor, where only κ = 1 and the
    /// quintic stops exist.
    pub ahead: Option<Ahead<'a>>,
    /// The path speed commanded under which `reaction` was predicted (1: the task's own).
    pub speed: f64,
}

impl<'a> DecisionContext<'a> {
    /// A context for `model` under `params` at the reaction states `reaction` with the human
    /// perceived as `human`: perfect perception (`human_age_s` 0), no previous decision, no
    /// motion ahead (only κ = 1 and the quintic stops), path speed 1. The `with_` setters add
    /// the rest; fields added later get such defaults, so a program that replays stored states
    /// through a strategy keeps compiling.
    pub fn new(
        model: &'a RobotModel,
        params: &'a SupervisorParams,
        reaction: &'a [JointState; 3],
        human: &'a HumanState,
        rnea: &'a mut RneaData,
    ) -> Self {
        DecisionContext {
            model,
            params,
            reaction,
            human,
            human_age_s: 0.0,
            previous: None,
            rnea,
            ahead: None,
            speed: 1.0,
        }
    }

    /// The perceived human is `age_s` old.
    pub fn with_human_age_s(mut self, age_s: f64) -> Self {
        self.human_age_s = age_s;
        self
    }

    /// The previous tick's decision.
    pub fn with_previous(mut self, previous: Option<&'a Decision>) -> Self {
        self.previous = previous;
        self
    }

    /// The motion ahead, predicted under path speed `speed`.
    pub fn with_ahead(mut self, ahead: Ahead<'a>, speed: f64) -> Self {
        self.ahead = Some(ahead);
        self.speed = speed;
        self
    }
}

impl DecisionContext<'_> {
    /// The predicted state at t0 + t_r, where a stop would start.
    pub fn stop_start(&self) -> &JointState {
        &self.reaction[2]
    }

    /// The stop of `family` of duration `t_s` from [`Self::stop_start`].
    ///
    /// # Panics
    /// For [`StopFamily::AlongPath`] in a context without [`Self::ahead`].
    pub fn stop(&self, family: StopFamily, t_s: f64) -> StopTrajectory {
        match family {
            StopFamily::AlongPath => {
                let ahead = self.ahead.as_ref().expect("a stop along the path needs the motion ahead");
                StopTrajectory::along_path(self.stop_start(), ahead.path_stop(self.params.reaction_time_s, t_s))
            }
            _ => StopTrajectory::of(family, self.stop_start(), t_s),
        }
    }

    /// Runs `decide` in the context of κ commanded towards `speed` at t0 (rate-limited and
    /// checked against the torque limits, [`Ahead::commanded`]): its reaction states, stops and
    /// zones are those of the slowed (or resumed) motion, and the decisions it makes carry the
    /// command. Without [`Self::ahead`] it decides in this context.
    pub fn at_speed<R>(&mut self, speed: f64, decide: impl FnOnce(&mut DecisionContext<'_>) -> R) -> R {
        // The command this context was predicted under (commanding it again gives the same
        // motion to the bit), or no motion ahead to command: decide here.
        let Some(ahead) = self.ahead.filter(|_| speed != self.speed) else {
            return decide(self);
        };
        let ahead = ahead.commanded(self.model, self.rnea, self.params, speed);
        let reaction = ahead.reaction(self.params.reaction_time_s);
        let mut ctx = DecisionContext {
            model: self.model,
            params: self.params,
            reaction: &reaction,
            human: self.human,
            human_age_s: self.human_age_s,
            previous: self.previous,
            rnea: &mut *self.rnea,
            ahead: Some(ahead),
            speed,
        };
        decide(&mut ctx)
    }

    /// The decision to engage `stop` with zones `radii_m` under this context's speed.
    /// Each human capsule's margin is what its own speed bound adds over t_r + t_s to the S_h
    /// of [`Self::zone_radii`] (zero for a uniform human; see [`Decision::human_margin_m`]).
    pub fn decision(&self, stop: StopTrajectory, radii_m: CapsuleValues, feasible: Option<bool>) -> Decision {
        let p = self.params;
        let human_margin_m = p.part_margins(p.human_speed_mps, p.reaction_time_s + stop.duration());
        Decision { stop, radii_m, feasible, speed: self.speed, human_margin_m, admitted: [false; 6] }
    }

    /// Zone radii for `stop`: S_r along the reaction interval, S_s along the stop, directed at
    /// the human (eq. 9) or undirected.
    pub fn zone_radii(&self, stop: &StopTrajectory, directed: bool) -> CapsuleValues {
        let p = self.params;
        let (s_r, s_s) = reaction_and_stop_distances(
            self.model,
            self.reaction,
            p.reaction_time_s,
            stop,
            p.zone_samples,
            directed.then_some((self.human, p)),
        );
        radii(self.model, p, stop.duration(), &s_r, &s_s)
    }

    /// The smallest zones the decision contract allows for a stop of `t_s`: each capsule's own
    /// radius, S_h = v_h (t_r + t_s) and ξ (no reaction or stop distance), r_v,k + S_h + ξ. A
    /// decision's radii below r_v,k + S_h end its run (`supervisor::outside_contract`).
    pub fn least_radii(&self, t_s: f64) -> CapsuleValues {
        let none = [0.0; crate::robot::N_ROBOT_CAPSULES];
        radii(self.model, self.params, t_s, &none, &none)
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
        self.check_in(family, t_s, None).is_ok()
    }

    /// [`Self::feasible_in`] with the violation found ([`check_stop`]), visiting sample `first`
    /// first when given.
    pub fn check_in(&mut self, family: StopFamily, t_s: f64, first: Option<usize>) -> Result<(), Violation> {
        let stop = self.stop(family, t_s);
        let p = self.params;
        check_stop(self.model, self.rnea, &stop, p.feasibility_samples, p.torque_margin, first)
    }

    /// The load at sample `k` of the stop of `family` and duration `t_s` ([`sample_load`]).
    pub fn load_in(&mut self, family: StopFamily, t_s: f64, k: usize) -> SampleLoad {
        let stop = self.stop(family, t_s);
        let p = self.params;
        sample_load(self.model, self.rnea, &stop, k, p.feasibility_samples, p.torque_margin)
    }

    /// The stop a searching strategy of `family` engages when its search found nothing
    /// feasible, per `[supervisor] fallback`: its own stop at t_s,wc, or the shortest feasible
    /// glide or brake within [t_s,min, t_s,wc] (found by `optimal`'s exact search), the worst
    /// case again if there is none.
    pub fn fallback_stop(&mut self, family: StopFamily) -> StopTrajectory {
        let t_wc = self.params.stop_time_worst_case_s;
        let searched = match self.params.fallback {
            Fallback::WorstCase => None,
            Fallback::Glide => Some(StopFamily::Glide),
            Fallback::Brake => Some(StopFamily::Brake),
        };
        let found = searched.and_then(|f| {
            let search = optimal::Optimal { family: f, ..optimal::Optimal::default() };
            search.minimise(self, t_wc).map(|t| self.stop(f, t))
        });
        found.unwrap_or_else(|| self.stop(family, t_wc))
    }

    /// The decision to stop along the paper's stop of `t_s` with zones `radii_m`.
    pub fn paper_decision(&self, t_s: f64, radii_m: CapsuleValues, feasible: Option<bool>) -> Decision {
        self.decision(self.stop(StopFamily::ReturnToStart, t_s), radii_m, feasible)
    }
}

/// A stopping strategy (the paper's approaches 1–3 and any user's own). Its name lives in its
/// [`StrategyEntry`].
pub trait StopStrategy: Send + Sync {
    /// The decision at one tick.
    fn decide(&self, ctx: &mut DecisionContext<'_>) -> Decision;

    /// A fresh instance for one run, for a strategy that keeps state between ticks (a Python
    /// strategy's factory is called per run): the runner decides every tick of that run with
    /// it. `None` (the default): this instance decides every run; it is shared by the worker
    /// threads, so whatever state it keeps is behind `&self`.
    fn for_run(&self) -> Option<Box<dyn StopStrategy>> {
        None
    }
}

/// One registered strategy.
#[derive(Clone, Copy)]
pub struct StrategyEntry {
    /// Name used in experiment files.
    pub name: &'static str,
    /// What it is (and which approach of the paper).
    pub description: &'static str,
    /// Its parameters as documented by `safezones strategies`: (key, meaning and default). The
    /// keys an experiment may set are those `build` accepts (a test keeps the two in step).
    pub parameters: &'static [(&'static str, &'static str)],
    /// Builds it from its `[approach.params]` table (unknown keys rejected).
    pub build: fn(&toml::Table) -> Result<Box<dyn StopStrategy>, String>,
}

/// Builds a strategy from its `[approach.params]` table: a registered closure
/// ([`Registry::with_builder`]), for strategies defined at run time (e.g. in Python).
pub type Builder = std::sync::Arc<dyn Fn(&toml::Table) -> Result<Box<dyn StopStrategy>, String> + Send + Sync>;

/// The strategies an experiment may name: the built-in ones and any added with
/// [`Registry::with`] or [`Registry::with_builder`].
#[derive(Clone)]
pub struct Registry {
    entries: Vec<StrategyEntry>,
    /// Strategies registered at run time: (name, builder).
    builders: Vec<(String, Builder)>,
}

impl Registry {
    /// The built-in strategies, the paper's three approaches first.
    pub fn builtin() -> Self {
        let entries = vec![
            optimal::ENTRY,
            tentative::ENTRY,
            iso_static::ENTRY,
            free_final::ENTRY,
            iso_dynamic::ENTRY,
            fixed_time::ENTRY,
            path_stop::ENTRY,
            iso_speed_scaling::ENTRY,
            optimal_scaling::ENTRY,
            ssm_pfl::ENTRY,
        ];
        Registry { entries, builders: Vec::new() }
    }

    /// This registry with `entry` added after the others.
    ///
    /// # Panics
    /// If a strategy of the same name is registered already (a programming error: two
    /// strategies would answer to one name in experiment files).
    pub fn with(mut self, entry: StrategyEntry) -> Self {
        self.check_name(entry.name);
        self.entries.push(entry);
        self
    }

    /// This registry with a strategy named `name` built by `build` (a closure: a strategy
    /// defined at run time, such as one written in Python).
    ///
    /// # Panics
    /// As [`Self::with`].
    pub fn with_builder(mut self, name: &str, build: Builder) -> Self {
        self.check_name(name);
        self.builders.push((name.to_string(), build));
        self
    }

    fn check_name(&self, name: &str) {
        assert!(!self.knows(name), "a strategy named {name:?} is registered already");
        assert!(!name.is_empty() && !name.contains(char::is_whitespace), "a strategy name is one word");
    }

    /// Whether a strategy named `name` is registered (either way).
    pub fn knows(&self, name: &str) -> bool {
        self.find(name).is_some() || self.builders.iter().any(|(n, _)| n == name)
    }

    /// The entries, in registration order (those added with [`Self::with_builder`] are not
    /// among them).
    pub fn entries(&self) -> &[StrategyEntry] {
        &self.entries
    }

    /// The strategy named `name`.
    pub fn find(&self, name: &str) -> Option<&StrategyEntry> {
        self.entries.iter().find(|e| e.name == name)
    }

    /// Names of all registered strategies, comma-separated (for error messages).
    pub fn names(&self) -> String {
        self.entries
            .iter()
            .map(|e| e.name)
            .chain(self.builders.iter().map(|(n, _)| n.as_str()))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// Builds the strategy `name` from its parameter table; an unknown name or a rejected table
    /// is the error message.
    pub fn build(&self, name: &str, params: &toml::Table) -> Result<Box<dyn StopStrategy>, String> {
        if let Some(entry) = self.find(name) {
            return (entry.build)(params);
        }
        match self.builders.iter().find(|(n, _)| n == name) {
            Some((_, build)) => build(params),
            None => Err(format!("unknown strategy {name:?}; known: {}", self.names())),
        }
    }
}

impl Default for Registry {
    fn default() -> Self {
        Registry::builtin()
    }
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
