//! Experiments: the TOML mirror (`spec`), the validated plan (`plan`), the parallel runner
//! (`runner`) and the reports written from `runs.csv` (`outputs`).

pub mod batch;
pub mod load;
pub mod merge;
pub mod outputs;
pub mod plan;
pub mod runner;
pub mod slurm;
pub mod spec;
pub mod sweep;
pub mod timing;
pub mod toml_path;
pub mod trace;

pub use batch::{run_experiment, Finished};
pub use load::Experiment;
pub use plan::Plan;
pub use runner::{run_one, run_plan, BatchControl, OneRun, RunOptions};
