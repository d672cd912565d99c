//! Serde mirror of an experiment TOML file (strict: unknown keys are rejected).

use serde::{Deserialize, Serialize};

use crate::safety::SupervisorParams;
use crate::sim::{ControllerSpec, PlantSpec};
use crate::trajectory::TaskSpec;

/// The whole experiment file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentFile {
    /// `[experiment]`
    pub experiment: ExperimentSection,
    /// `[plant]`
    #[serde(default)]
    pub plant: PlantSpec,
    /// `[controller]`
    #[serde(default)]
    pub controller: ControllerSpec,
    /// `[supervisor]`
    #[serde(default)]
    pub supervisor: SupervisorParams,
    /// `[task]`
    #[serde(default)]
    pub task: TaskSpec,
    /// `[[approach]]`, compared on the same tasks.
    #[serde(default)]
    pub approach: Vec<ApproachSpec>,
}

/// `[experiment]`
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentSection {
    /// Name; the default results folder is `results/<name>/`.
    pub name: String,
    /// Number of simulations (random tasks); every approach runs each of them.
    pub simulations: usize,
    /// Master seed; simulation i's task depends on (seed, i) only.
    pub seed: u64,
    /// Robot file, relative to the experiment file.
    pub robot: String,
    /// Human file, relative to the experiment file.
    pub human: String,
    /// Simulated time after which an unfinished run is a timeout \[s\].
    #[serde(default = "default_timeout")]
    pub timeout_s: f64,
}

fn default_timeout() -> f64 {
    120.0
}

/// `[[approach]]`: a named stopping strategy with its parameters.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ApproachSpec {
    /// Name in results (`1`, `2`, `3` for the paper's approaches).
    pub name: String,
    /// Registered strategy (see `safezones strategies`).
    pub strategy: String,
    /// The strategy's parameters.
    #[serde(default)]
    pub params: toml::Table,
}
