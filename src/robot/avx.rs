//! 3-vectors in AVX registers, (x, y, z, 0), for the single-state routines compiled for AVX2
//! ([`rnea`](super::rnea), [`capsule_points_and_velocities`](super::kinematics::capsule_points_and_velocities)).
//! Every operation is the one nalgebra performs on the same operands, in its grouping, so the
//! results are the portable routines' to the bit: matrix products column by column,
//! `(c₀ v_x + c₁ v_y) + c₂ v_z`; cross products `a_y b_z − a_z b_y`, …. AVX2 has no fused
//! multiply-add, and intrinsics are never contracted.

use std::arch::x86_64::*;

use super::model::RobotModel;
use crate::math::{JointVec, Mat3, Vec3, MAX_JOINTS};

pub(crate) type P = __m256d;

#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn splat(x: f64) -> P {
    _mm256_set1_pd(x)
}

#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn load(v: &Vec3) -> P {
    _mm256_setr_pd(v.x, v.y, v.z, 0.0)
}

#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn columns(m: &Mat3) -> [P; 3] {
    // No closure here or below takes or returns a register: it would be compiled without AVX2
    // and not inlined.
    let c = |j: usize| [m[(0, j)], m[(1, j)], m[(2, j)]];
    let ([a0, a1, a2], [b0, b1, b2], [c0, c1, c2]) = (c(0), c(1), c(2));
    [_mm256_setr_pd(a0, a1, a2, 0.0), _mm256_setr_pd(b0, b1, b2, 0.0), _mm256_setr_pd(c0, c1, c2, 0.0)]
}

#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn add(a: P, b: P) -> P {
    _mm256_add_pd(a, b)
}

#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn sub(a: P, b: P) -> P {
    _mm256_sub_pd(a, b)
}

#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn mul(a: P, b: P) -> P {
    _mm256_mul_pd(a, b)
}

/// The z component.
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn component_z(v: P) -> f64 {
    _mm_cvtsd_f64(_mm256_extractf128_pd::<1>(v))
}

/// nalgebra's `a.cross(b)`: (a_y b_z − a_z b_y, a_z b_x − a_x b_z, a_x b_y − a_y b_x), i.e.
/// a_yzx b_zxy − a_zxy b_yzx.
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn cross(a: P, b: P) -> P {
    // Lanes (1, 2, 0, 3) and (2, 0, 1, 3).
    const YZX: i32 = 0b11_00_10_01;
    const ZXY: i32 = 0b11_01_00_10;
    let (a_yzx, a_zxy) = (_mm256_permute4x64_pd::<YZX>(a), _mm256_permute4x64_pd::<ZXY>(a));
    let (b_yzx, b_zxy) = (_mm256_permute4x64_pd::<YZX>(b), _mm256_permute4x64_pd::<ZXY>(b));
    sub(mul(a_yzx, b_zxy), mul(a_zxy, b_yzx))
}

/// The matrix with columns `c` times `v`, as nalgebra forms it: (c₀ v_x + c₁ v_y) + c₂ v_z.
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn mat_mul(c: &[P; 3], v: P) -> P {
    let x = _mm256_permute4x64_pd::<0b00_00_00_00>(v);
    let y = _mm256_permute4x64_pd::<0b01_01_01_01>(v);
    let z = _mm256_permute4x64_pd::<0b10_10_10_10>(v);
    add(add(mul(c[0], x), mul(c[1], y)), mul(c[2], z))
}

/// The product of the matrices with columns `a` and `m`'s, as nalgebra forms it: column by
/// column, `a` times each column of `m`.
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn mat_mat(a: &[P; 3], m: &Mat3) -> [P; 3] {
    let [m0, m1, m2] = columns(m);
    [mat_mul(a, m0), mat_mul(a, m1), mat_mul(a, m2)]
}

/// [`mul_rot_z`](crate::math::mul_rot_z) for the matrix with columns `m`, given the angle's
/// (sin, cos): (m₀ c + m₁ s, m₀ (−s) + m₁ c, m₂).
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn times_rot_z(m: [P; 3], (sin, cos): (f64, f64)) -> [P; 3] {
    let [m0, m1, m2] = m;
    [add(mul(m0, splat(cos)), mul(m1, splat(sin))), add(mul(m0, splat(-sin)), mul(m1, splat(cos))), m2]
}

/// The sines and cosines of q_i + θ_i, joint by joint.
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn joint_sin_cos(model: &RobotModel, q: &JointVec) -> [(f64, f64); MAX_JOINTS] {
    let mut angles = [(0.0, 0.0); MAX_JOINTS];
    for i in 0..MAX_JOINTS {
        angles[i] = (q[i] + model.joints[i].theta_offset).sin_cos();
    }
    angles
}

/// The columns of the transpose of the matrix with columns `c` (its rows).
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn transpose(c: &[P; 3]) -> [P; 3] {
    let zero = _mm256_setzero_pd();
    let (lo01, hi01) = (_mm256_unpacklo_pd(c[0], c[1]), _mm256_unpackhi_pd(c[0], c[1]));
    let (lo2, hi2) = (_mm256_unpacklo_pd(c[2], zero), _mm256_unpackhi_pd(c[2], zero));
    [
        _mm256_permute2f128_pd::<0x20>(lo01, lo2),
        _mm256_permute2f128_pd::<0x20>(hi01, hi2),
        _mm256_permute2f128_pd::<0x31>(lo01, lo2),
    ]
}

/// The vector's (x, y, z).
#[inline]
#[target_feature(enable = "avx2")]
pub(crate) fn vec3(v: P) -> Vec3 {
    let mut a = [0.0; 4];
    // SAFETY: `a` holds four f64; the store has no alignment requirement.
    unsafe { _mm256_storeu_pd(a.as_mut_ptr(), v) };
    Vec3::new(a[0], a[1], a[2])
}
