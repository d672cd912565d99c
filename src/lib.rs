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
pub use math::{JointMat, JointVec, Vec3, MAX_JOINTS};
