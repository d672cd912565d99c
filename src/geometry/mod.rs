//! Geometry of bounding volumes: segments, capsules and their distances.

pub mod capsule;
pub mod segment_distance;

pub use capsule::{capsule_clearance, horizontal_distance_to_z_axis, Capsule, Segment};
pub use segment_distance::{
    closest_parameters, closest_points, closest_points_direct, closest_points_prepared, segment_distance, Prepared,
};
