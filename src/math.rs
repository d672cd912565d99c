//! Shared fixed-size types. Sizes live in the types so that the 1 kHz loop never allocates.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// Number of robot joints (the Panda has 7).
pub const N_JOINTS: usize = 7;

/// A joint-space vector (positions \[rad\], velocities [rad/s], torques [N·m], …), joints 1..7.
pub type JointVec = SVector<f64, N_JOINTS>;

/// A joint-space matrix, e.g. the mass matrix M(q) [kg·m²].
pub type JointMat = SMatrix<f64, N_JOINTS, N_JOINTS>;

/// A 3-vector [m, m/s, rad/s, …] in the frame stated where it is used.
pub type Vec3 = Vector3<f64>;

/// A 3×3 matrix (rotations, inertia tensors).
pub type Mat3 = Matrix3<f64>;

/// Rotation about x by `angle` \[rad\].
pub fn rot_x(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    Mat3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c)
}

/// Rotation about z by `angle` \[rad\].
pub fn rot_z(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    Mat3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// `|x|² E − x xᵀ`: the inertia-like term of a point mass at `x` (per unit mass).
pub fn parallel_axis(x: &Vec3) -> Mat3 {
    Mat3::identity() * x.norm_squared() - x * x.transpose()
}

/// Builds a [`JointVec`] from a fixed array.
pub fn jv(values: [f64; N_JOINTS]) -> JointVec {
    JointVec::from(values)
}
