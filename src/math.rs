//! Shared fixed-size types. Sizes live in the types so that the 1 kHz loop never allocates.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

/// The most joints a robot may have. Joint-space vectors have this size at every joint count:
/// an n-joint robot uses the first n entries and leaves the rest an inert tail (zero state,
/// zero torque; see the robot model's `RobotModel`), so the 1 kHz loop never allocates and the
/// Panda (n = 7) runs the same fixed-size code as before robots of other sizes existed.
pub const MAX_JOINTS: usize = 7;

/// A joint-space vector (positions \[rad\], velocities [rad/s], torques [N·m], …): joints 1..n,
/// then zeros up to [`MAX_JOINTS`].
pub type JointVec = SVector<f64, MAX_JOINTS>;

/// A joint-space matrix, e.g. the mass matrix M(q) [kg·m²] (the inert tail's diagonal 1).
pub type JointMat = SMatrix<f64, MAX_JOINTS, MAX_JOINTS>;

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

/// `m · rot_z(angle)` without the products with the rotation's zeros: column by column as the
/// full product computes them (`m.c0 c + m.c1 s`, `−m.c0 s + m.c1 c`, `m.c2`), so the entries
/// are those of `m * rot_z(angle)` to the bit, up to the sign of an entry that is zero.
pub fn mul_rot_z(m: &Mat3, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    let (c0, c1) = (m.column(0), m.column(1));
    Mat3::from_columns(&[c0 * c + c1 * s, c0 * -s + c1 * c, m.column(2).into_owned()])
}

/// `|x|² E − x xᵀ`: the inertia-like term of a point mass at `x` (per unit mass).
pub fn parallel_axis(x: &Vec3) -> Mat3 {
    Mat3::identity() * x.norm_squared() - x * x.transpose()
}

/// Builds a [`JointVec`] from a fixed array.
pub fn jv(values: [f64; MAX_JOINTS]) -> JointVec {
    JointVec::from(values)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// `mul_rot_z` is the full product to the bit (zeros aside, whose sign may differ), on random
    /// matrices, the robot's own rot_alpha (exact zeros and ±1) and angles of every quadrant.
    #[test]
    fn mul_rot_z_is_the_full_product_to_the_bit() {
        let mut rng = Rng::new(7);
        let mut checked = 0;
        for n in 0..20_000 {
            let m = if n % 2 == 0 {
                Mat3::from_fn(|_, _| rng.uniform(-2.0, 2.0))
            } else {
                rot_x([0.0, std::f64::consts::FRAC_PI_2, -std::f64::consts::FRAC_PI_2][n % 3]) * rng.uniform(0.5, 1.5)
            };
            let angle = rng.uniform(-7.0, 7.0);
            let (full, fast) = (m * rot_z(angle), mul_rot_z(&m, angle));
            for (a, b) in full.iter().zip(fast.iter()) {
                assert!(a == b, "{a} vs {b} at {m} angle {angle}");
                if *a != 0.0 {
                    assert_eq!(a.to_bits(), b.to_bits(), "{a:e} vs {b:e}");
                    checked += 1;
                }
            }
        }
        assert!(checked > 100_000);
    }
}
