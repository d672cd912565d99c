//! # safezones
//!
//! A physics-based benchmark harness for dynamic safety zones in human-robot collaboration,
//! reproducing and extending Scalera, Giusti, Vidoni, Gasparetto (2022), *Enhancing fluency
//! and productivity in human-robot collaboration through online scaling of dynamic safety
//! zones* (Int J Adv Manuf Technol, doi:10.1007/s00170-022-09781-1).
//!
//! ## Module map (layers; each imports only from the ones below it)
//!
//! | module | what it holds |
//! |---|---|
//! | [`cli`] | the `safezones` command line (clap): `run`, `report`, `merge`, `trace`, `validate`, `strategies`, `human`, `dynamics` |
//! | [`experiment`] | experiment TOML (`spec`) → validated [`experiment::Plan`] (or a sweep: a grid of plans) → parallel runner, merge, reports; the library's entry points ([`experiment::Experiment::load_with`], [`experiment::run_experiment`], [`experiment::run_one`]) |
//! | [`check`] | regression check of a results folder against a baseline |
//! | [`report`] | `runs.csv`, `summary.csv`, `table2.md`, box plots, time-series and human plots (plotters, embedded font) |
//! | [`metrics`] | per-run fluency metrics from a trace; pure statistics (summaries, quartiles, bootstrap intervals) |
//! | [`sim`] | plants (rapier multibody, native forward dynamics), computed-torque controller, the episode loop |
//! | [`safety`] | stop trajectories, safety zones (eq. 1–5, 9), stopping strategies, the supervisor |
//! | [`human`] | [`human::HumanModel`] from TOML: capsules, closed-path motion, workspace and speed queries |
//! | [`trajectory`] | quintic polynomials, piecewise trajectories, random and explicit waypoint tasks |
//! | [`robot`] | [`robot::RobotModel`] from TOML; forward kinematics, point velocities, RNEA, CRBA, friction |
//! | [`geometry`] | segments, capsules, segment–segment closest points and distances |
//! | [`folder`] | the layout of a results folder: every file name, point folders, `.previous` |
//! | [`io`], [`rng`], [`math`], [`error`] | atomic file output, per-run random numbers, fixed-size types, typed errors |
//!
//! `cli` needs the default feature `cli`; `experiment`, `check` and `report` the feature
//! `harness` (rayon, csv, plotters, indicatif); everything below builds without either
//! (`cargo build --no-default-features --lib`).
//!
//! Algorithms are free functions over an immutable model and a mutable work buffer
//! (`rnea(&model, &mut data, q, dq, ddq, terms)`), allocation-free, in f64.
#![warn(missing_docs)]

#[cfg(feature = "harness")]
pub mod check;
#[cfg(feature = "cli")]
pub mod cli;
pub mod error;
#[cfg(feature = "harness")]
pub mod experiment;
pub mod folder;
pub mod geometry;
pub mod human;
pub mod io;
pub mod math;
pub mod metrics;
#[cfg(feature = "harness")]
pub mod report;
pub mod rng;
pub mod robot;
pub mod safety;
pub mod sim;
pub mod trajectory;

pub use error::{Error, Result};

/// What a crate that uses the harness needs, in one import: `use safezones::prelude::*;`.
/// Loading and running experiments (with a hold on the batch), the strategy registry, the
/// strategy trait with what it sees and decides, the stop families, the results folder and
/// the paired comparison of runs. `examples/own_strategy.rs` uses nothing else, so CI shows a
/// change that breaks it.
///
/// A strategy is a type with [`StopStrategy::decide`](crate::safety::StopStrategy::decide); registered by name, an experiment file's
/// `[[approach]]` may name it and it runs on exactly the tasks of approaches 1–3:
///
/// ```
/// use safezones::prelude::*;
/// use std::sync::Arc;
///
/// /// The paper's approach (1), decided by the built-in `optimal`, with twice its zones.
/// struct Wider(Box<dyn StopStrategy>);
///
/// impl StopStrategy for Wider {
///     fn decide(&self, ctx: &mut DecisionContext<'_>) -> Decision {
///         let paper = self.0.decide(ctx);
///         let radii = paper.radii_m.map(|r| 2.0 * r);
///         ctx.decision(paper.stop, radii, paper.feasible)
///     }
/// }
///
/// let registry = Registry::builtin().with_builder(
///     "wider",
///     Arc::new(|_params: &toml::Table| {
///         let optimal = Registry::builtin().build("optimal", &toml::Table::new())?;
///         Ok(Box::new(Wider(optimal)) as Box<dyn StopStrategy>)
///     }),
/// );
/// assert!(registry.knows("wider"));
/// // Experiment::load_with("my-experiment.toml".as_ref(), &registry)? then run_experiment.
/// ```
pub mod prelude {
    pub use crate::error::{read_toml, Error, Result};
    #[cfg(feature = "harness")]
    pub use crate::experiment::spec::{ApproachSpec, ExperimentFile};
    #[cfg(feature = "harness")]
    pub use crate::experiment::{run_experiment, run_one, BatchControl, Experiment, Plan, RunOptions};
    pub use crate::folder::ResultsFolder;
    pub use crate::math::JointVec;
    #[cfg(feature = "harness")]
    pub use crate::report::csv::{read_runs, RunRow};
    #[cfg(feature = "harness")]
    pub use crate::report::paired::{pair_rows, paired_markdown};
    pub use crate::safety::stop::{StopFamily, StopTrajectory};
    pub use crate::safety::strategies::{parse_params, StrategyEntry};
    pub use crate::safety::{Decision, DecisionContext, Registry, StopStrategy, SupervisorParams};
}
pub use math::{JointMat, JointVec, Vec3, MAX_JOINTS};
