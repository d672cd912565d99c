//! Forward kinematics of every Craig frame and the flange, capsule end points, and linear
//! velocities of points attached to links (analytic, from joint velocities).

use super::model::{Attachment, RobotModel, FLANGE, N_ROBOT_CAPSULES};
use crate::geometry::Segment;
use crate::math::{mul_rot_z, JointVec, Mat3, Vec3, N_JOINTS};

/// Poses of frames 0..7 and the flange (index [`FLANGE`]) in the base frame.
#[derive(Debug, Clone, Copy)]
pub struct FramePoses {
    /// Rotation of frame k in the base frame.
    pub rot: [Mat3; N_JOINTS + 2],
    /// Origin of frame k in the base frame \[m\].
    pub pos: [Vec3; N_JOINTS + 2],
}

impl Default for FramePoses {
    fn default() -> Self {
        FramePoses { rot: [Mat3::identity(); N_JOINTS + 2], pos: [Vec3::zeros(); N_JOINTS + 2] }
    }
}

impl FramePoses {
    /// Position in the base frame of a point attached to a frame \[m\].
    pub fn point(&self, at: &Attachment) -> Vec3 {
        self.pos[at.frame] + self.rot[at.frame] * at.offset
    }

    /// Flange position in the base frame \[m\].
    pub fn flange_position(&self) -> Vec3 {
        self.pos[FLANGE]
    }
}

/// Forward kinematics: poses of all frames and the flange at `q`.
pub fn forward_kinematics(model: &RobotModel, q: &JointVec) -> FramePoses {
    let mut poses = FramePoses::default();
    for i in 0..N_JOINTS {
        let j = &model.joints[i];
        let parent_rot = poses.rot[i];
        poses.pos[i + 1] = poses.pos[i] + parent_rot * j.origin;
        poses.rot[i + 1] = mul_rot_z(&(parent_rot * j.rot_alpha), q[i] + j.theta_offset);
    }
    poses.pos[FLANGE] = poses.pos[N_JOINTS] + poses.rot[N_JOINTS] * model.flange_origin;
    poses.rot[FLANGE] = poses.rot[N_JOINTS] * model.flange_rot;
    poses
}

/// Linear velocity [m/s], in the base frame, of the point `p` (base-frame position) rigidly
/// attached to `frame`: the sum over the joints j that move that frame of dq_j z_j × (p − o_j).
pub fn point_velocity(poses: &FramePoses, frame: usize, p: &Vec3, dq: &JointVec) -> Vec3 {
    let moving = frame.min(N_JOINTS);
    let mut v = Vec3::zeros();
    for j in 0..moving {
        let z = poses.rot[j + 1].column(2).into_owned();
        v += z.cross(&(p - poses.pos[j + 1])) * dq[j];
    }
    v
}

/// Segments (end points a, b) of the four robot capsules in the base frame.
pub fn capsule_segments(model: &RobotModel, poses: &FramePoses) -> [Segment; N_ROBOT_CAPSULES] {
    std::array::from_fn(|k| {
        let c = &model.capsules[k];
        Segment::new(poses.point(&c.a), poses.point(&c.b))
    })
}

/// Velocities [m/s] of the four capsules' end points (a, b) in the base frame: those of
/// [`point_velocity`], from each frame's ω_f = Σ_j dq_j z_j and c_f = Σ_j dq_j z_j × o_j over the
/// joints that move it, a point p attached to it moving at ω_f × p − c_f (one cross product per
/// point instead of one per joint; equal to rounding).
pub fn capsule_endpoint_velocities(
    model: &RobotModel,
    poses: &FramePoses,
    dq: &JointVec,
) -> [(Vec3, Vec3); N_ROBOT_CAPSULES] {
    capsule_endpoint_velocities_at(model, poses, &capsule_segments(model, poses), dq)
}

/// [`capsule_endpoint_velocities`] given the capsules' segments at `poses` (their end points,
/// as [`capsule_segments`] computes them, are not computed again).
pub fn capsule_endpoint_velocities_at(
    model: &RobotModel,
    poses: &FramePoses,
    segments: &[Segment; N_ROBOT_CAPSULES],
    dq: &JointVec,
) -> [(Vec3, Vec3); N_ROBOT_CAPSULES] {
    let mut omega = [Vec3::zeros(); N_JOINTS + 1];
    let mut moment = [Vec3::zeros(); N_JOINTS + 1];
    for j in 0..N_JOINTS {
        let w = poses.rot[j + 1].column(2) * dq[j];
        omega[j + 1] = omega[j] + w;
        moment[j + 1] = moment[j] + w.cross(&poses.pos[j + 1]);
    }
    let velocity = |at: &Attachment, p: &Vec3| {
        let f = at.frame.min(N_JOINTS);
        omega[f].cross(p) - moment[f]
    };
    std::array::from_fn(|k| {
        let c = &model.capsules[k];
        (velocity(&c.a, &segments[k].a), velocity(&c.b, &segments[k].b))
    })
}
