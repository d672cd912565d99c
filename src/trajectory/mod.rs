//! Joint-space trajectories: quintic polynomials and sequences of them.

pub mod piecewise;
pub mod quintic;

pub use piecewise::PiecewiseQuintic;
pub use quintic::{JointState, Quintic};
