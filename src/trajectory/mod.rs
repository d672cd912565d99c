//! Joint-space trajectories: quintic polynomials (and, later, random waypoint tasks).

pub mod quintic;

pub use quintic::{JointState, Quintic};
