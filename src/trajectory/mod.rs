//! Joint-space trajectories: quintic polynomials, sequences of them, and waypoint tasks.

pub mod piecewise;
pub mod quintic;
pub mod task;

pub use piecewise::PiecewiseQuintic;
pub use quintic::{JointState, Quintic};
pub use task::{random_task, Task, TaskSpec};
