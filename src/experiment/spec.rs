//! Serde mirror of an experiment TOML file (strict: unknown keys are rejected).

use serde::{Deserialize, Serialize};

use crate::metrics::MetricsSpec;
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
    /// `[metrics]`
    #[serde(default)]
    pub metrics: MetricsSpec,
    /// `[[approach]]`, compared on the same tasks.
    #[serde(default)]
    pub approach: Vec<ApproachSpec>,
    /// `[sweep]`: a grid of variants of this experiment (see [`super::sweep`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sweep: Option<SweepSpec>,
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

/// `[sweep]`: axes of values, each replacing one key of the experiment, an approach's
/// parameters or the referenced human or robot file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// `[[sweep.axis]]`, in file order.
    #[serde(default)]
    pub axis: Vec<AxisSpec>,
    /// Pair the axes element-wise instead of forming their cartesian product.
    #[serde(default)]
    pub zip: bool,
    /// `[sweep.objective]`: a criterion, fixed before the sweep runs, that picks one point.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub objective: Option<ObjectiveSpec>,
}

/// `[sweep.objective]`: J = Σ ((mean − target) / scale)² over the `[[sweep.objective.mean]]`
/// terms + Σ (share / scale)² over the `[[sweep.objective.share_not]]` terms, all over one
/// approach's runs at a point. A point where any of its runs did not finish (`ok`) has no J.
/// The chosen point has the smallest J; a tie goes to the lowest point index (list each
/// axis's preferred value first).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ObjectiveSpec {
    /// The approach whose runs J is taken over.
    pub approach: String,
    /// The axis drawn along x in `objective.png` (one line per combination of the others).
    pub x: String,
    /// Mean terms.
    #[serde(default)]
    pub mean: Vec<MeanTerm>,
    /// Share terms.
    #[serde(default)]
    pub share_not: Vec<ShareTerm>,
}

/// `((mean of metric − target) / scale)²`.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MeanTerm {
    /// A column of `runs.csv`.
    pub metric: String,
    /// Target mean.
    pub target: f64,
    /// Scale (e.g. the target's standard deviation).
    pub scale: f64,
}

/// `(share of runs whose metric ≠ value / scale)²`.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ShareTerm {
    /// A column of `runs.csv`.
    pub metric: String,
    /// The value every run should have.
    pub value: f64,
    /// Scale of the share (0..1).
    pub scale: f64,
}

/// `[[sweep.axis]]`: one key and its values (`values` or `range`).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AxisSpec {
    /// Dotted key, e.g. `supervisor.reaction_time_s`, `human.motion.speed_mps`,
    /// `approach.1.w1`, `robot.link[2].mass_kg`.
    pub key: String,
    /// The values, in order.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<toml::Value>>,
    /// `[start, stop, step]`: start + i·step up to stop inclusive.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<[f64; 3]>,
}
