//! Recursive Newton–Euler inverse dynamics in the Craig link frames (Craig, ch. 6), and the
//! quantities derived from it: the gravity vector g(q), C(q,dq)·dq, and eq. (8) of the paper.

use super::friction::friction_torque;
use super::model::RobotModel;
use crate::math::{mul_rot_z, JointVec, Mat3, Vec3, MAX_JOINTS};

/// Which terms of `tau = M ddq + C dq + g + tau_f` an RNEA call includes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Terms {
    /// Include g(q).
    pub gravity: bool,
    /// Include tau_f(dq).
    pub friction: bool,
}

impl Terms {
    /// Eq. (8): everything on.
    pub const ALL: Terms = Terms { gravity: true, friction: true };
    /// Rigid body with gravity, no friction.
    pub const RIGID: Terms = Terms { gravity: true, friction: false };
    /// Rigid body without gravity or friction.
    pub const INERTIAL: Terms = Terms { gravity: false, friction: false };
}

/// Per-call work buffers of RNEA (Model vs Data: the model stays immutable).
#[derive(Debug, Clone)]
pub struct RneaData {
    rot: [Mat3; MAX_JOINTS],
    omega: [Vec3; MAX_JOINTS],
    domega: [Vec3; MAX_JOINTS],
    dv: [Vec3; MAX_JOINTS],
    force: [Vec3; MAX_JOINTS],
    moment: [Vec3; MAX_JOINTS],
    /// Result of the last call [N·m].
    pub tau: JointVec,
}

impl Default for RneaData {
    fn default() -> Self {
        let z = [Vec3::zeros(); MAX_JOINTS];
        RneaData {
            rot: [Mat3::identity(); MAX_JOINTS],
            omega: z,
            domega: z,
            dv: z,
            force: z,
            moment: z,
            tau: JointVec::zeros(),
        }
    }
}

/// Recursive Newton–Euler: joint torques [N·m] that produce `ddq` [rad/s²] at (`q`, `dq`),
/// including the terms selected by `terms`. Allocation-free.
pub fn rnea<'a>(
    model: &RobotModel,
    data: &'a mut RneaData,
    q: &JointVec,
    dq: &JointVec,
    ddq: &JointVec,
    terms: Terms,
) -> &'a JointVec {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, the only requirement of the function.
        unsafe { rnea_avx2(model, data, q, dq, ddq, terms) };
        return &data.tau;
    }
    rnea_impl(model, data, q, dq, ddq, terms);
    &data.tau
}

/// [`rnea_impl`] with each 3-vector in one AVX register (x, y, z, 0): every component is the
/// same product or sum of the same operands as in nalgebra's routine, in its grouping
/// (matrix products column by column, `(m₀ v_x + m₁ v_y) + m₂ v_z`; cross products
/// `a_y b_z − a_z b_y`, …), so the torques are the portable routine's to the bit (tested). AVX2
/// has no fused multiply-add, and intrinsics are never contracted.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn rnea_avx2(
    model: &RobotModel,
    data: &mut RneaData,
    q: &JointVec,
    dq: &JointVec,
    ddq: &JointVec,
    terms: Terms,
) {
    use super::avx::*;
    let zero = splat(0.0);
    let z = load(&Vec3::z());
    let mut omega = zero;
    let mut domega = zero;
    let mut dv = if terms.gravity { load(&Vec3::new(0.0, 0.0, model.gravity)) } else { zero };
    // Per joint: the columns of R_{i−1,i} (the backward pass) and the link's force and moment.
    let mut links = [([zero; 3], zero, zero); MAX_JOINTS];
    let angles = joint_sin_cos(model, q);
    for (i, link) in links.iter_mut().enumerate() {
        let j = &model.joints[i];
        let cols = times_rot_z(columns(&j.rot_alpha), angles[i]);
        // Rᵀ v = Σ_j (row j of R) v_j: the rows are the columns of Rᵀ.
        let rows = transpose(&cols);
        let p = load(&j.origin);
        let dv_next = mat_mul(&rows, add(add(cross(domega, p), cross(omega, cross(omega, p))), dv));
        let omega_parent = mat_mul(&rows, omega);
        let z_dq = mul(z, splat(dq[i]));
        let omega_next = add(omega_parent, z_dq);
        let domega_next = add(add(mat_mul(&rows, domega), cross(omega_parent, z_dq)), mul(z, splat(ddq[i])));
        let l = &model.links[i];
        let (w, dw, a) = (omega_next, domega_next, dv_next);
        let h = load(&l.first_moment);
        let inertia = columns(&l.inertia_origin);
        let force = add(add(mul(a, splat(l.mass)), cross(dw, h)), cross(w, cross(w, h)));
        let moment = add(add(mat_mul(&inertia, dw), cross(w, mat_mul(&inertia, w))), cross(h, a));
        omega = omega_next;
        domega = domega_next;
        dv = dv_next;
        *link = (cols, force, moment);
    }
    let mut f = zero;
    let mut n = zero;
    for i in (0..MAX_JOINTS).rev() {
        if i + 1 < MAX_JOINTS {
            let rot_child = &links[i + 1].0;
            let f_child = mat_mul(rot_child, f);
            n = add(mat_mul(rot_child, n), cross(load(&model.joints[i + 1].origin), f_child));
            f = f_child;
        }
        f = add(f, links[i].1);
        n = add(n, links[i].2);
        data.tau[i] = component_z(n);
    }
    if terms.friction {
        data.tau += friction_torque(model, dq);
    }
}

#[inline(always)]
fn rnea_impl(model: &RobotModel, data: &mut RneaData, q: &JointVec, dq: &JointVec, ddq: &JointVec, terms: Terms) {
    let z = Vec3::z();
    // Forward pass: velocities and accelerations of each frame, in that frame. The base's
    // acceleration is +g along z, which adds gravity to every link (fictitious upward accel.).
    let mut omega = Vec3::zeros();
    let mut domega = Vec3::zeros();
    let mut dv = if terms.gravity { Vec3::new(0.0, 0.0, model.gravity) } else { Vec3::zeros() };
    for i in 0..MAX_JOINTS {
        let j = &model.joints[i];
        let rot = mul_rot_z(&j.rot_alpha, q[i] + j.theta_offset); // R_{i-1,i}
        let rt = rot.transpose();
        let p = &j.origin;
        let dv_next = rt * (domega.cross(p) + omega.cross(&omega.cross(p)) + dv);
        let omega_parent = rt * omega;
        let omega_next = omega_parent + z * dq[i];
        let domega_next = rt * domega + omega_parent.cross(&(z * dq[i])) + z * ddq[i];
        data.rot[i] = rot;
        data.omega[i] = omega_next;
        data.domega[i] = domega_next;
        data.dv[i] = dv_next;
        omega = omega_next;
        domega = domega_next;
        dv = dv_next;
    }
    // Link forces and moments about each frame origin, from the inertia about the origin:
    // F = m dv + domega × h + omega × (omega × h),  N = I_o domega + omega × I_o omega + h × dv.
    for i in 0..MAX_JOINTS {
        let l = &model.links[i];
        let (w, dw, a) = (&data.omega[i], &data.domega[i], &data.dv[i]);
        let h = &l.first_moment;
        data.force[i] = a * l.mass + dw.cross(h) + w.cross(&w.cross(h));
        data.moment[i] = l.inertia_origin * dw + w.cross(&(l.inertia_origin * w)) + h.cross(a);
    }
    // Backward pass: accumulate child wrenches into the parent frame.
    let mut f = Vec3::zeros();
    let mut n = Vec3::zeros();
    for i in (0..MAX_JOINTS).rev() {
        if i + 1 < MAX_JOINTS {
            let rot_child = &data.rot[i + 1];
            let f_child = rot_child * f;
            n = rot_child * n + model.joints[i + 1].origin.cross(&f_child);
            f = f_child;
        }
        f += data.force[i];
        n += data.moment[i];
        data.tau[i] = n.z;
    }
    if terms.friction {
        data.tau += friction_torque(model, dq);
    }
}

/// Eq. (8) of the paper: `tau = M(q) ddq + C(q,dq) dq + g(q) + tau_f(dq)` [N·m].
pub fn inverse_dynamics(
    model: &RobotModel,
    data: &mut RneaData,
    q: &JointVec,
    dq: &JointVec,
    ddq: &JointVec,
) -> JointVec {
    *rnea(model, data, q, dq, ddq, Terms::ALL)
}

/// Gravity vector g(q) [N·m].
pub fn gravity_vector(model: &RobotModel, data: &mut RneaData, q: &JointVec) -> JointVec {
    let zero = JointVec::zeros();
    *rnea(model, data, q, &zero, &zero, Terms::RIGID)
}

/// Coriolis and centrifugal torques C(q,dq)·dq [N·m] (unique, unlike the matrix C).
pub fn coriolis_vector(model: &RobotModel, data: &mut RneaData, q: &JointVec, dq: &JointVec) -> JointVec {
    *rnea(model, data, q, dq, &JointVec::zeros(), Terms::INERTIAL)
}

/// Bias torques C(q,dq)·dq + g(q) [N·m] (no friction), one RNEA call.
pub fn bias_torque(model: &RobotModel, data: &mut RneaData, q: &JointVec, dq: &JointVec) -> JointVec {
    *rnea(model, data, q, dq, &JointVec::zeros(), Terms::RIGID)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// The AVX2 build of RNEA (taken where the CPU has it) and the portable one agree to the bit:
    /// the committed results do not depend on the machine's instruction set.
    #[test]
    fn the_avx2_and_the_portable_rnea_agree_to_the_bit() {
        let model = RobotModel::panda();
        let mut rng = Rng::new(3);
        let (mut dispatched, mut portable) = (RneaData::default(), RneaData::default());
        for case in 0..20_000 {
            let mut draw = |s: f64| JointVec::from_fn(|_, _| s * rng.uniform(-1.0, 1.0));
            let (q, dq, ddq) = (draw(4.0), draw([0.0, 3.0][case % 2]), draw(40.0));
            for terms in [Terms::ALL, Terms::RIGID, Terms::INERTIAL] {
                let fast = *rnea(&model, &mut dispatched, &q, &dq, &ddq, terms);
                rnea_impl(&model, &mut portable, &q, &dq, &ddq, terms);
                assert_eq!(fast.map(f64::to_bits), portable.tau.map(f64::to_bits), "case {case}");
            }
        }
    }
}
