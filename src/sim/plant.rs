//! The plant: what turns commanded joint torques into motion. It knows nothing of humans,
//! supervisors or metrics.

use serde::{Deserialize, Serialize};

use super::native_plant::{Integrator, NativePlant};
use super::rapier_plant::RapierPlant;
use crate::math::JointVec;
use crate::robot::RobotModel;

/// A simulated robot driven by joint torques at a fixed step.
///
/// The plant receives the commanded torques `tau_cmd` and applies `tau_cmd − tau_f(dq)` to
/// the rigid-body model (friction acts on the actuation side, opposing motion).
pub trait Plant: Send {
    /// Name used in manifests and logs.
    fn name(&self) -> &'static str;
    /// Step length dt \[s\].
    fn dt(&self) -> f64;
    /// Puts the robot at joint positions `q` \[rad\] and velocities `dq` [rad/s].
    fn reset(&mut self, q: &JointVec, dq: &JointVec);
    /// Advances one step of dt with `tau_cmd` [N·m] held constant (zero-order hold).
    fn step(&mut self, tau_cmd: &JointVec);
    /// Joint positions \[rad\] and velocities [rad/s] now.
    fn state(&self) -> (JointVec, JointVec);
}

/// Which physical effects a plant simulates (all on in every experiment; tests switch them).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PlantEffects {
    /// Gravity along −z0.
    pub gravity: bool,
    /// Joint friction tau_f(dq).
    pub friction: bool,
}

impl PlantEffects {
    /// Gravity and friction on.
    pub const ALL: PlantEffects = PlantEffects { gravity: true, friction: true };
    /// Neither gravity nor friction.
    pub const NONE: PlantEffects = PlantEffects { gravity: false, friction: false };
}

/// The plant implementations, chosen by name in the experiment TOML.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PlantKind {
    /// rapier3d-f64 reduced-coordinate multibody (the default).
    Rapier,
    /// Our own forward dynamics M⁻¹(tau − C dq − g − tau_f), semi-implicit Euler.
    NativeEuler,
    /// Our own forward dynamics, classical fourth-order Runge–Kutta.
    NativeRk4,
}

/// `[plant]` of an experiment: which plant, its step and its substeps.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlantSpec {
    /// Plant implementation.
    #[serde(default = "default_kind")]
    pub kind: PlantKind,
    /// Step of plant and controller \[s\] (the paper: 1 ms).
    #[serde(default = "default_dt")]
    pub dt_s: f64,
    /// Integration substeps per step (rapier: solver substeps; native: integrator steps).
    #[serde(default = "default_substeps")]
    pub substeps: u32,
}

impl crate::error::Validate for PlantSpec {
    fn validate(&self) -> Result<(), crate::error::Problem> {
        use crate::error::check;
        check::positive_at_most("dt_s", self.dt_s, 0.01, "s")?;
        check::within("substeps", self.substeps as usize, 1, 100)
    }
}

fn default_kind() -> PlantKind {
    PlantKind::Rapier
}
fn default_dt() -> f64 {
    0.001
}
fn default_substeps() -> u32 {
    1
}

impl Default for PlantSpec {
    fn default() -> Self {
        PlantSpec { kind: default_kind(), dt_s: default_dt(), substeps: default_substeps() }
    }
}

/// Builds the plant a spec names.
pub fn build_plant(spec: &PlantSpec, model: &RobotModel, effects: PlantEffects) -> Box<dyn Plant> {
    match spec.kind {
        PlantKind::Rapier => Box::new(RapierPlant::new(model, spec.dt_s, spec.substeps, effects)),
        PlantKind::NativeEuler => {
            Box::new(NativePlant::new(model, spec.dt_s, spec.substeps, Integrator::SemiImplicitEuler, effects))
        }
        PlantKind::NativeRk4 => Box::new(NativePlant::new(model, spec.dt_s, spec.substeps, Integrator::Rk4, effects)),
    }
}
