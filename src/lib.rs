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
//! | [`cli`] | the `safezones` command line (clap): `dynamics`, … |
//! | [`report`] | plots (plotters, embedded font) |
//! | [`safety`] | stop trajectories, safety zones (eq. 1–5, 9), stopping strategies, the supervisor |
//! | [`human`] | [`human::HumanModel`] from TOML: capsules, closed-path motion, workspace and speed queries |
//! | [`sim`] | plants (rapier multibody, native forward dynamics), computed-torque controller, reference tracking |
//! | [`trajectory`] | quintic polynomials with general boundary conditions |
//! | [`robot`] | [`robot::RobotModel`] from TOML; forward kinematics, point velocities, RNEA, CRBA, friction |
//! | [`io`] | atomic file output |
//! | [`geometry`] | segments, capsules, segment–segment closest points and distances |
//! | [`rng`] | deterministic per-run random numbers |
//! | [`math`], [`error`] | fixed-size types (`JointVec`, …) and typed errors |
//!
//! Algorithms are free functions over an immutable model and a mutable work buffer
//! (`rnea(&model, &mut data, q, dq, ddq, terms)`), allocation-free, in f64.
#![warn(missing_docs)]

pub mod cli;
pub mod error;
pub mod experiment;
pub mod geometry;
pub mod human;
pub mod io;
pub mod math;
pub mod metrics;
pub mod report;
pub mod rng;
pub mod robot;
pub mod safety;
pub mod sim;
pub mod trajectory;

pub use error::{Error, Result};
pub use math::{JointMat, JointVec, Vec3, N_JOINTS};
