//! Composite rigid-body algorithm: the joint-space mass matrix M(q).

use super::model::RobotModel;
use crate::math::{rot_z, JointMat, JointVec, Mat3, Vec3, MAX_JOINTS};

/// Work buffers of CRBA.
#[derive(Debug, Clone)]
pub struct CrbaData {
    rot: [Mat3; MAX_JOINTS],
    /// Result of the last call [kg·m²].
    pub mass_matrix: JointMat,
}

impl Default for CrbaData {
    fn default() -> Self {
        CrbaData { rot: [Mat3::identity(); MAX_JOINTS], mass_matrix: JointMat::zeros() }
    }
}

/// Mass matrix M(q) [kg·m²], symmetric. Composite inertias (mass, first moment h, inertia
/// about the frame origin) are accumulated from the tip; column i is the wrench the composite
/// of links i..n needs for a unit acceleration of joint i, carried back to each joint j ≤ i.
pub fn crba<'a>(model: &RobotModel, data: &'a mut CrbaData, q: &JointVec) -> &'a JointMat {
    for i in 0..MAX_JOINTS {
        let j = &model.joints[i];
        data.rot[i] = j.rot_alpha * rot_z(q[i] + j.theta_offset);
    }
    let z = Vec3::z();
    let m = &mut data.mass_matrix;
    let mut mass = 0.0;
    let mut h = Vec3::zeros();
    let mut inertia = Mat3::zeros();
    for i in (0..MAX_JOINTS).rev() {
        if i + 1 < MAX_JOINTS {
            // Express the composite of links i+1.. (to the end of the chain) in frame i.
            let r = &data.rot[i + 1];
            let p = &model.joints[i + 1].origin;
            let hr = r * h;
            inertia = r * inertia * r.transpose() + Mat3::identity() * (2.0 * hr.dot(p) + mass * p.norm_squared())
                - hr * p.transpose()
                - p * hr.transpose()
                - p * p.transpose() * mass;
            h = hr + p * mass;
        }
        let l = &model.links[i];
        mass += l.mass;
        h += l.first_moment;
        inertia += l.inertia_origin;

        // Wrench (force f, moment n about the origin) for omega_dot = z, v_dot = 0.
        let mut f = z.cross(&h);
        let mut n = inertia * z;
        m[(i, i)] = n.z;
        for k in (0..i).rev() {
            let r = &data.rot[k + 1];
            let fr = r * f;
            n = r * n + model.joints[k + 1].origin.cross(&fr);
            f = fr;
            m[(k, i)] = n.z;
            m[(i, k)] = n.z;
        }
    }
    // The inert tail (no mass): a unit diagonal, so that M stays invertible and a solve gives
    // the tail's zero torque a zero acceleration.
    for i in model.dof..MAX_JOINTS {
        m[(i, i)] = 1.0;
    }
    &data.mass_matrix
}
