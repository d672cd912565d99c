//! Forward kinematics of every Craig frame and the flange, capsule end points, and linear
//! velocities of points attached to links (analytic, from joint velocities).

use super::model::{Attachment, RobotModel, FLANGE, N_ROBOT_CAPSULES};
use crate::geometry::Segment;
use crate::math::{mul_rot_z, JointVec, Mat3, Vec3, MAX_JOINTS};

/// Poses of the frames 0..=MAX_JOINTS (an n-joint robot's 0..=n, then its inert tail's, at frame
/// n's pose) and the flange (index [`FLANGE`]) in the base frame.
#[derive(Debug, Clone, Copy)]
pub struct FramePoses {
    /// Rotation of frame k in the base frame.
    pub rot: [Mat3; MAX_JOINTS + 2],
    /// Origin of frame k in the base frame \[m\].
    pub pos: [Vec3; MAX_JOINTS + 2],
}

impl Default for FramePoses {
    fn default() -> Self {
        FramePoses { rot: [Mat3::identity(); MAX_JOINTS + 2], pos: [Vec3::zeros(); MAX_JOINTS + 2] }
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
    for i in 0..MAX_JOINTS {
        let j = &model.joints[i];
        let parent_rot = poses.rot[i];
        poses.pos[i + 1] = poses.pos[i] + parent_rot * j.origin;
        poses.rot[i + 1] = mul_rot_z(&(parent_rot * j.rot_alpha), q[i] + j.theta_offset);
    }
    poses.pos[FLANGE] = poses.pos[MAX_JOINTS] + poses.rot[MAX_JOINTS] * model.flange_origin;
    poses.rot[FLANGE] = poses.rot[MAX_JOINTS] * model.flange_rot;
    poses
}

/// Linear velocity [m/s], in the base frame, of the point `p` (base-frame position) rigidly
/// attached to `frame`: the sum over the joints j that move that frame of dq_j z_j × (p − o_j).
pub fn point_velocity(poses: &FramePoses, frame: usize, p: &Vec3, dq: &JointVec) -> Vec3 {
    let moving = frame.min(MAX_JOINTS);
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
    let mut omega = [Vec3::zeros(); MAX_JOINTS + 1];
    let mut moment = [Vec3::zeros(); MAX_JOINTS + 1];
    for j in 0..MAX_JOINTS {
        let w = poses.rot[j + 1].column(2) * dq[j];
        omega[j + 1] = omega[j] + w;
        moment[j + 1] = moment[j] + w.cross(&poses.pos[j + 1]);
    }
    let velocity = |at: &Attachment, p: &Vec3| {
        let f = at.frame.min(MAX_JOINTS);
        omega[f].cross(p) - moment[f]
    };
    std::array::from_fn(|k| {
        let c = &model.capsules[k];
        (velocity(&c.a, &segments[k].a), velocity(&c.b, &segments[k].b))
    })
}

/// The four capsules' segments ([`capsule_segments`]) and their end points' velocities
/// ([`capsule_endpoint_velocities_at`]) at (`q`, `dq`) from the poses at `q`
/// ([`forward_kinematics`]): those routines' values to the bit, in one pass, compiled for AVX2
/// where the CPU has it (the zones compute them at every sample of a stop).
pub fn capsule_points_and_velocities(
    model: &RobotModel,
    q: &JointVec,
    dq: &JointVec,
) -> ([Segment; N_ROBOT_CAPSULES], [(Vec3, Vec3); N_ROBOT_CAPSULES]) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, the only requirement of the function.
        return unsafe { capsule_points_and_velocities_avx2(model, q, dq) };
    }
    capsule_points_and_velocities_portable(model, q, dq)
}

fn capsule_points_and_velocities_portable(
    model: &RobotModel,
    q: &JointVec,
    dq: &JointVec,
) -> ([Segment; N_ROBOT_CAPSULES], [(Vec3, Vec3); N_ROBOT_CAPSULES]) {
    let poses = forward_kinematics(model, q);
    let segments = capsule_segments(model, &poses);
    (segments, capsule_endpoint_velocities_at(model, &poses, &segments, dq))
}

/// [`capsule_points_and_velocities_portable`] with each 3-vector in one AVX register (see
/// `robot::avx`), every joint's sine and cosine first.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn capsule_points_and_velocities_avx2(
    model: &RobotModel,
    q: &JointVec,
    dq: &JointVec,
) -> ([Segment; N_ROBOT_CAPSULES], [(Vec3, Vec3); N_ROBOT_CAPSULES]) {
    use super::avx::*;
    let zero = splat(0.0);
    let angles = joint_sin_cos(model, q);
    // forward_kinematics: rotations as columns.
    let mut rot = [[zero; 3]; MAX_JOINTS + 2];
    let mut pos = [zero; MAX_JOINTS + 2];
    rot[0] = columns(&Mat3::identity());
    for i in 0..MAX_JOINTS {
        let j = &model.joints[i];
        pos[i + 1] = add(pos[i], mat_mul(&rot[i], load(&j.origin)));
        rot[i + 1] = times_rot_z(mat_mat(&rot[i], &j.rot_alpha), angles[i]);
    }
    pos[FLANGE] = add(pos[MAX_JOINTS], mat_mul(&rot[MAX_JOINTS], load(&model.flange_origin)));
    rot[FLANGE] = mat_mat(&rot[MAX_JOINTS], &model.flange_rot);
    // capsule_endpoint_velocities_at: ω_f and c_f per frame.
    let mut omega = [zero; MAX_JOINTS + 1];
    let mut moment = [zero; MAX_JOINTS + 1];
    for j in 0..MAX_JOINTS {
        let w = mul(rot[j + 1][2], splat(dq[j]));
        omega[j + 1] = add(omega[j], w);
        moment[j + 1] = add(moment[j], cross(w, pos[j + 1]));
    }
    let mut segments = [Segment::new(Vec3::zeros(), Vec3::zeros()); N_ROBOT_CAPSULES];
    let mut velocities = [(Vec3::zeros(), Vec3::zeros()); N_ROBOT_CAPSULES];
    for (k, c) in model.capsules.iter().enumerate() {
        // FramePoses::point, and the point's velocity ω_f × p − c_f.
        let mut ends = [(zero, zero); 2];
        for (end, at) in ends.iter_mut().zip([&c.a, &c.b]) {
            let p = add(pos[at.frame], mat_mul(&rot[at.frame], load(&at.offset)));
            let f = at.frame.min(MAX_JOINTS);
            *end = (p, sub(cross(omega[f], p), moment[f]));
        }
        let [(a, va), (b, vb)] = ends;
        segments[k] = Segment::new(vec3(a), vec3(b));
        velocities[k] = (vec3(va), vec3(vb));
    }
    (segments, velocities)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// The one-pass capsule points and velocities (AVX2 where the CPU has it) are forward
    /// kinematics, capsule_segments and capsule_endpoint_velocities_at to the bit: the Panda's
    /// capsules, and capsules on random frames with random offsets (the Panda's lie on axes).
    #[test]
    fn the_capsule_points_and_velocities_are_the_portable_routines_to_the_bit() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("robots");
        capsule_points_are_portable_on(RobotModel::panda());
        // A 6-joint robot read from a URDF: its inert tail and its turned frames.
        capsule_points_are_portable_on(RobotModel::from_file(&root.join("ur5.toml")).unwrap());
    }

    fn capsule_points_are_portable_on(mut model: RobotModel) {
        let n = model.dof();
        let mut rng = Rng::new(21);
        let bits = |v: &Vec3| v.map(f64::to_bits);
        for case in 0..20_000 {
            if case >= 1_000 {
                for c in &mut model.capsules {
                    for at in [&mut c.a, &mut c.b] {
                        let frame = (rng.next_u64() % (n as u64 + 2)) as usize;
                        at.frame = if frame > n { FLANGE } else { frame };
                        at.offset = Vec3::from_fn(|_, _| rng.uniform(-0.2, 0.2));
                    }
                }
            }
            let mut draw = |s: f64| JointVec::from_fn(|i, _| if i < n { s * rng.uniform(-1.0, 1.0) } else { 0.0 });
            let (q, dq) = (draw(4.0), draw([0.0, 0.1, 3.0][case % 3]));
            let (segments, velocities) = capsule_points_and_velocities(&model, &q, &dq);
            let (s, v) = capsule_points_and_velocities_portable(&model, &q, &dq);
            for k in 0..N_ROBOT_CAPSULES {
                assert_eq!((bits(&segments[k].a), bits(&segments[k].b)), (bits(&s[k].a), bits(&s[k].b)), "case {case}");
                assert_eq!(
                    (bits(&velocities[k].0), bits(&velocities[k].1)),
                    (bits(&v[k].0), bits(&v[k].1)),
                    "case {case}"
                );
            }
        }
    }
}
