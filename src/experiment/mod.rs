//! Experiments: the TOML mirror (`spec`), the validated plan (`plan`), the parallel runner
//! (`runner`) and the reports written from `runs.csv` (`outputs`).

pub mod merge;
pub mod outputs;
pub mod plan;
pub mod runner;
pub mod slurm;
pub mod spec;
pub mod sweep;

pub use plan::Plan;
pub use runner::{run_plan, RunOptions};
