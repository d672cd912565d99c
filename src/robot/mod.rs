//! The robot: model from TOML, kinematics and rigid-body dynamics (SPEC §2–3).

#[cfg(target_arch = "x86_64")]
mod avx;
#[cfg(feature = "harness")]
pub mod capsule_fit;
pub mod crba;
pub mod friction;
pub mod kinematics;
pub mod lanes;
pub mod model;
#[cfg(feature = "harness")]
pub mod new;
pub mod reflected;
pub mod rnea;
pub mod urdf;

pub use crba::{crba, CrbaData};
pub use friction::friction_torque;
pub use kinematics::{
    capsule_endpoint_velocities, capsule_endpoint_velocities_at, capsule_points_and_velocities, capsule_segments,
    forward_kinematics, point_velocity, FramePoses,
};
pub use model::{RobotModel, FLANGE, N_ROBOT_CAPSULES};
pub use reflected::{flange_reflected_mass, point_jacobian, reflected_mass};
pub use rnea::{bias_torque, coriolis_vector, gravity_vector, inverse_dynamics, rnea, RneaData, Terms};
