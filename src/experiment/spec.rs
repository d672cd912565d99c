//! Serde mirror of an experiment TOML file (strict: unknown keys are rejected).

use serde::{Deserialize, Serialize};

use crate::metrics::MetricsSpec;
pub use crate::report::objective_spec::{MeanTerm, ObjectiveSpec, ShareEqTerm, ShareTerm, TermRuns};
use crate::safety::SupervisorParams;
use crate::sim::{ControllerSpec, PlantSpec, RobotSafetySpec};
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
    /// `[robot_safety]`: the robot's own reflexes (joint limits, tracking bound).
    #[serde(default)]
    pub robot_safety: RobotSafetySpec,
    /// `[perception]`: how the supervisor sees the human (absent: exactly, at every tick).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub perception: Option<crate::sim::PerceptionSpec>,
    /// `[pfl]`: the body regions contacts are judged by and the safety gate's rule (absent: the
    /// shipped regions, the SSM gate).
    #[serde(default, skip_serializing_if = "is_default_pfl")]
    pub pfl: crate::safety::pfl::PflSpec,
    /// `[[approach]]`, compared on the same tasks.
    #[serde(default)]
    pub approach: Vec<ApproachSpec>,
    /// `[sweep]`: a grid of variants of this experiment (see [`super::sweep`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sweep: Option<SweepSpec>,
}

fn is_default_pfl(p: &crate::safety::pfl::PflSpec) -> bool {
    *p == crate::safety::pfl::PflSpec::default()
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
    /// The robot reach the human's cell is drawn for \[m\] (0.855, the Panda's r_ws, for the
    /// shipped humans): the path's corners and offset are scaled by the robot's `reach_m` over
    /// it, so the paper's scenario means the same on a small and a large arm; a larger cell's
    /// lap lasts longer (the walk keeps its peak speed), a smaller one's walk slows
    /// (docs/src/robots.md). Absent: the cell as drawn.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cell_drawn_for_reach_m: Option<f64>,
}

fn default_timeout() -> f64 {
    120.0
}

impl crate::error::Validate for ExperimentSection {
    fn validate(&self) -> Result<(), crate::error::Problem> {
        use super::plan::{MAX_SIMULATIONS, MAX_TIMEOUT_S};
        use crate::error::{check, Problem};
        if self.name.is_empty() || !self.name.chars().all(|c| c.is_ascii_alphanumeric() || "-_.".contains(c)) {
            return Err(Problem::new("name", format!("is {:?}, allowed: letters, digits, '-', '_', '.'", self.name)));
        }
        check::within("simulations", self.simulations, 1, MAX_SIMULATIONS)?;
        if let Some(r) = self.cell_drawn_for_reach_m {
            check::positive_at_most("cell_drawn_for_reach_m", r, 10.0, "m")?;
        }
        check::positive_at_most("timeout_s", self.timeout_s, MAX_TIMEOUT_S, "s")
    }
}

/// `[[approach]]`: a named stopping strategy with its parameters ([`ApproachSpec::new`] outside
/// this crate: the struct is `#[non_exhaustive]`).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
#[non_exhaustive]
pub struct ApproachSpec {
    /// Name in results (`1`, `2`, `3` for the paper's approaches).
    pub name: String,
    /// Registered strategy (see `safezones strategies`).
    pub strategy: String,
    /// The strategy's parameters.
    #[serde(default)]
    pub params: toml::Table,
}

impl ApproachSpec {
    /// The approach `name` running `strategy` with `params` (its `[approach.params]`).
    pub fn new(name: impl Into<String>, strategy: impl Into<String>, params: toml::Table) -> Self {
        ApproachSpec { name: name.into(), strategy: strategy.into(), params }
    }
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
    /// `[sweep.from]`: points taken from an earlier sweep's objective (a staged protocol),
    /// crossed with this file's own axes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from: Option<FromSpec>,
    /// What a point whose human breaks the v_h contract is (faster than the supervisor's v_h
    /// without saying why, or a `within-speed` turn that cannot keep within it).
    #[serde(default, skip_serializing_if = "HumanContract::is_refuse")]
    pub faster_than_v_h: HumanContract,
    /// For a product of several axes: the key drawn on the x axis of `sweep-slices.png`, one
    /// row of panels per combination of the other axes' values.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lines_over: Option<String>,
}

/// `[sweep] faster_than_v_h`: what a sweep does with a point whose human breaks the v_h contract.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum HumanContract {
    /// The sweep is refused, as the point written out alone would be.
    #[default]
    Refuse,
    /// The point is left out of the grid (a hard filter: the manifest lists it, with why).
    Skip,
}

impl HumanContract {
    fn is_refuse(&self) -> bool {
        *self == HumanContract::Refuse
    }
}

/// `[sweep.from]`: the points of an earlier sweep with an objective, selected by their J; each
/// brings the values of every axis of that sweep (a list of points, not a product).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FromSpec {
    /// The earlier sweep's results folder (with `manifest.toml` and `objective.csv`), relative
    /// to this file.
    pub folder: String,
    /// Keep the points whose J is at most this.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_j: Option<f64>,
    /// Keep the points its objective chose (one, or one per value of its `per` key).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub chosen: bool,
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
