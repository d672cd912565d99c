//! Simulation: plants (rapier and native), the tracking controller, and reference tracking.

pub mod controller;
pub mod native_plant;
pub mod plant;
pub mod rapier_plant;
pub mod tracking;

pub use controller::{ControllerSpec, TrackingController};
pub use plant::{build_plant, Plant, PlantEffects, PlantKind, PlantSpec};
pub use tracking::{track_reference, TrackingTrace};
