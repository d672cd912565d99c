//! The serial chain of a URDF file as the model's joint chain.
//!
//! Every algorithm of the crate rotates joint i about the z axis of its frame i after a fixed
//! transform from frame i−1 ([`DhJoint`]). A URDF joint rotates about any axis `a` of its joint
//! frame, so each moving link's frame here is the URDF link frame turned by a constant `R_a`
//! with `R_a ẑ = a`: the joint's fixed part becomes `T_origin · R_a`, the link's inertial and
//! everything attached after it are expressed through `R_aᵀ`. The joint angle is the URDF's
//! (same axis, same sign), so states, torques and the mass matrix are the URDF's.
//!
//! Fixed joints are folded: on the chain into the next joint's (or the flange's) transform,
//! and off the chain (a fixed sub-tree of a link) into the link's inertial. A joint the robot
//! file locks (`[urdf] lock`) is folded the same way, at its locked value. A moving joint off
//! the chain, a prismatic, planar or floating joint on it, or a mimic joint anywhere, is
//! refused unless locked, naming the URDF joint. A continuous joint gets one turn, ±π.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};

use super::model::{check_inertia, spec, Chain, DhJoint, LinkInertia};
use crate::error::{Error, Result};
use crate::math::{parallel_axis, rot_x, rot_z, Mat3, Vec3, MAX_JOINTS};

/// A rigid transform: rotation and translation (x ↦ R x + p).
#[derive(Debug, Clone, Copy)]
struct Transform {
    rot: Mat3,
    pos: Vec3,
}

impl Transform {
    const IDENTITY: Transform =
        Transform { rot: Mat3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0), pos: Vec3::new(0.0, 0.0, 0.0) };

    fn of(pose: &urdf_rs::Pose) -> Self {
        Transform { rot: rpy(pose.rpy.0), pos: Vec3::from(pose.xyz.0) }
    }

    fn then(&self, next: &Transform) -> Transform {
        Transform { rot: self.rot * next.rot, pos: self.pos + self.rot * next.pos }
    }
}

/// The rotation by `angle` about the unit axis `a` (Rodrigues).
fn rot_about(a: &Vec3, angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    let k = Mat3::new(0.0, -a.z, a.y, a.z, 0.0, -a.x, -a.y, a.x, 0.0);
    Mat3::identity() + k * s + k * k * (1.0 - c)
}

/// The key naming one URDF joint in messages.
pub(crate) fn joint_key(name: &str) -> String {
    format!("urdf: joint {name:?}")
}

/// The fixed transform of a joint that does not move: a fixed joint's origin, or a locked
/// joint's origin and its motion at the locked value; `None` for a moving joint.
fn rigid_transform(j: &urdf_rs::Joint, lock: &BTreeMap<String, f64>) -> Option<Transform> {
    let origin = Transform::of(&j.origin);
    if j.joint_type == urdf_rs::JointType::Fixed {
        return Some(origin);
    }
    let value = *lock.get(&j.name)?;
    let axis = Vec3::from(j.axis.xyz.0).normalize();
    let motion = match j.joint_type {
        urdf_rs::JointType::Prismatic => Transform { rot: Mat3::identity(), pos: axis * value },
        _ => Transform { rot: rot_about(&axis, value), pos: Vec3::zeros() },
    };
    Some(origin.then(&motion))
}

/// Checks the robot file's `[urdf] lock` against the URDF: every locked joint exists, can be
/// locked (revolute, continuous or prismatic) and is locked within its limits.
fn check_locks(robot_file: &Path, urdf: &urdf_rs::Robot, u: &spec::Urdf) -> Result<()> {
    use urdf_rs::JointType as T;
    for (name, &value) in &u.lock {
        let key = format!("urdf.lock.{name}");
        let Some(j) = urdf.joints.iter().find(|j| &j.name == name) else {
            let movable: Vec<&str> =
                urdf.joints.iter().filter(|j| j.joint_type != T::Fixed).map(|j| j.name.as_str()).collect();
            return Err(Error::invalid(
                robot_file,
                key,
                format!("names no joint of the URDF; allowed: one of {}", movable.join(", ")),
            ));
        };
        if !value.is_finite() {
            return Err(Error::invalid(robot_file, key, format!("is {value}; allowed: a finite value")));
        }
        let axis = Vec3::from(j.axis.xyz.0);
        if !(axis.iter().all(|x| x.is_finite()) && axis.norm() > 1e-9) {
            return Err(Error::invalid(
                robot_file,
                joint_key(name),
                format!("has axis {axis:?}; allowed: a non-zero finite axis"),
            ));
        }
        match &j.joint_type {
            T::Revolute | T::Prismatic => {
                let (lo, hi) = (j.limit.lower, j.limit.upper);
                if !(lo..=hi).contains(&value) {
                    return Err(Error::invalid(
                        robot_file,
                        key,
                        format!("is {value}; allowed: within joint {name:?}'s <limit> [{lo}, {hi}]"),
                    ));
                }
            }
            T::Continuous => {}
            other => {
                return Err(Error::invalid(
                    robot_file,
                    key,
                    format!(
                        "locks joint {name:?}, which is {other:?}; allowed: a revolute, continuous or prismatic joint"
                    ),
                ))
            }
        }
    }
    Ok(())
}

/// URDF's roll-pitch-yaw: `Rz(yaw) Ry(pitch) Rx(roll)`.
pub(crate) fn rpy([roll, pitch, yaw]: [f64; 3]) -> Mat3 {
    let (s, c) = pitch.sin_cos();
    let rot_y = Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c);
    rot_z(yaw) * rot_y * rot_x(roll)
}

/// A rotation whose third column is the unit axis `a`: exact (entries 0 and ±1) for the
/// coordinate axes, which is what URDFs mostly use.
fn z_onto(a: &Vec3) -> Mat3 {
    let least = (0..3).min_by(|&i, &j| a[i].abs().total_cmp(&a[j].abs())).expect("three components");
    let e = Vec3::from_fn(|i, _| if i == least { 1.0 } else { 0.0 });
    let x = (e - a * e.dot(a)).normalize();
    let y = a.cross(&x);
    Mat3::from_columns(&[x, y, *a])
}

/// The inertial of one URDF link in a frame `to_link` maps into: (mass, com, inertia about the
/// com with that frame's axes).
fn inertial_in(link: &urdf_rs::Link, to_link: &Transform) -> (f64, Vec3, Mat3) {
    let i = &link.inertial;
    let at = to_link.then(&Transform::of(&i.origin));
    let n = &i.inertia;
    let tensor = Mat3::new(n.ixx, n.ixy, n.ixz, n.ixy, n.iyy, n.iyz, n.ixz, n.iyz, n.izz);
    (i.mass.value, at.pos, at.rot * tensor * at.rot.transpose())
}

/// Sum of rigidly joined bodies (mass, com, inertia about the com, common axes).
fn combine(parts: &[(f64, Vec3, Mat3)]) -> (f64, Vec3, Mat3) {
    let mass: f64 = parts.iter().map(|p| p.0).sum();
    if mass <= 0.0 {
        return (0.0, Vec3::zeros(), Mat3::zeros());
    }
    if let [one] = parts {
        return *one;
    }
    let com = parts.iter().map(|p| p.1 * p.0).sum::<Vec3>() / mass;
    let inertia = parts.iter().map(|(m, c, i)| i + parallel_axis(&(c - com)) * *m).sum::<Mat3>();
    (mass, com, inertia)
}

/// The URDF file a `[urdf]` section names, resolved against the robot file's folder.
pub fn urdf_path(robot_file: &Path, u: &spec::Urdf) -> PathBuf {
    robot_file.parent().unwrap_or(Path::new(".")).join(&u.file)
}

/// Reads the URDF a robot file names.
pub fn read(robot_file: &Path, u: &spec::Urdf) -> Result<urdf_rs::Robot> {
    let file = urdf_path(robot_file, u);
    urdf_rs::read_file(&file).map_err(|e| {
        Error::invalid(robot_file, "urdf.file", format!("{}: cannot be read as a URDF: {e}", file.display()))
    })
}

/// The joints from `base` to `flange`, base first.
pub fn chain_joints<'a>(
    robot_file: &Path,
    urdf: &'a urdf_rs::Robot,
    u: &spec::Urdf,
) -> Result<Vec<&'a urdf_rs::Joint>> {
    let bad = |key: &str, msg: String| Error::invalid(robot_file, key, msg);
    let by_child: HashMap<&str, &urdf_rs::Joint> = urdf.joints.iter().map(|j| (j.child.link.as_str(), j)).collect();
    for (key, name) in [("urdf.base_link", &u.base_link), ("urdf.flange_link", &u.flange_link)] {
        if !urdf.links.iter().any(|l| &l.name == name) {
            let names: Vec<&str> = urdf.links.iter().map(|l| l.name.as_str()).collect();
            return Err(bad(key, format!("is {name:?}, not a link of the URDF; allowed: one of {}", names.join(", "))));
        }
    }
    let mut path = Vec::new();
    let mut link = u.flange_link.as_str();
    while link != u.base_link {
        match by_child.get(link) {
            Some(j) => {
                path.push(*j);
                link = &j.parent.link;
            }
            None => {
                return Err(bad(
                    "urdf.flange_link",
                    format!(
                        "{:?} does not hang from base_link {:?}; allowed: a link below it",
                        u.flange_link, u.base_link
                    ),
                ))
            }
        }
    }
    path.reverse();
    Ok(path)
}

/// The model's joint chain from a URDF.
pub(crate) fn chain(robot_file: &Path, u: &spec::Urdf) -> Result<Chain> {
    let bad = |key: &str, msg: String| Error::invalid(robot_file, key, msg);
    let urdf = read(robot_file, u)?;
    check_locks(robot_file, &urdf, u)?;
    if let Some(j) = urdf
        .joints
        .iter()
        .find(|j| j.mimic.is_some() && j.joint_type != urdf_rs::JointType::Fixed && !u.lock.contains_key(&j.name))
    {
        let leader = &j.mimic.as_ref().expect("found with a mimic").joint;
        return Err(bad(
            &joint_key(&j.name),
            format!(
                "mimics joint {leader:?}; allowed: an independent joint (the harness has no coupled joints): lock \
                 it (`[urdf] lock = {{ {} = value }}`, `--lock {}=VALUE` for `robot new`)",
                j.name, j.name
            ),
        ));
    }
    let path = chain_joints(robot_file, &urdf, u)?;
    let links: HashMap<&str, &urdf_rs::Link> = urdf.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let on_chain: Vec<&str> = path.iter().map(|j| j.name.as_str()).collect();

    // The fixed sub-tree hanging from `link` off the chain, each link with its transform from
    // `link`'s frame; a moving joint there is refused.
    let fixed_subtree = |link: &str| -> Result<Vec<(&urdf_rs::Link, Transform)>> {
        let mut found = Vec::new();
        let mut stack = vec![(link.to_string(), Transform::IDENTITY)];
        while let Some((parent, at)) = stack.pop() {
            for j in urdf.joints.iter().filter(|j| j.parent.link == parent && !on_chain.contains(&j.name.as_str())) {
                let Some(rigid) = rigid_transform(j, &u.lock) else {
                    return Err(bad(
                        &joint_key(&j.name),
                        format!(
                            "is {:?} and off the chain {} → {}; allowed: a fixed joint, or lock it (`[urdf] lock = {{ \
                             {} = value }}` in the robot file, `--lock {}=VALUE` for `robot new`), or choose a flange \
                             below it",
                            j.joint_type, u.base_link, u.flange_link, j.name, j.name
                        ),
                    ));
                };
                let child_at = at.then(&rigid);
                found.push((links[j.child.link.as_str()], child_at));
                stack.push((j.child.link.clone(), child_at));
            }
        }
        Ok(found)
    };

    let mut joints: Vec<DhJoint> = Vec::new();
    let mut inertials: Vec<Vec<(f64, Vec3, Mat3)>> = Vec::new();
    let [mut q_min, mut q_max, mut dq_max, mut tau_max] = [(); 4].map(|_| Vec::new());
    // From the current moving frame (the base before the first joint) to the URDF link the
    // walk has reached.
    let mut to_link = Transform::IDENTITY;
    // The links rigidly attached to the current moving frame: the chain's and their fixed
    // sub-trees (the base's are not part of the dynamics).
    let attach = |inertials: &mut Vec<Vec<(f64, Vec3, Mat3)>>, link: &str, to_link: &Transform| -> Result<()> {
        if let Some(parts) = inertials.last_mut() {
            parts.push(inertial_in(links[link], to_link));
            for (l, at) in fixed_subtree(link)? {
                parts.push(inertial_in(l, &to_link.then(&at)));
            }
        }
        Ok(())
    };
    let mut joint_names = Vec::new();
    for j in &path {
        let key = joint_key(&j.name);
        let to_joint = to_link.then(&Transform::of(&j.origin));
        if let Some(rigid) = rigid_transform(j, &u.lock) {
            to_link = to_link.then(&rigid);
            attach(&mut inertials, &j.child.link, &to_link)?;
            continue;
        }
        match &j.joint_type {
            urdf_rs::JointType::Fixed => unreachable!("a fixed joint is rigid"),
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                if joints.len() == MAX_JOINTS {
                    return Err(bad(
                        "urdf.flange_link",
                        format!("the chain has more than {MAX_JOINTS} moving joints; allowed: at most {MAX_JOINTS}"),
                    ));
                }
                let axis = Vec3::from(j.axis.xyz.0);
                if !(axis.iter().all(|x| x.is_finite()) && axis.norm() > 1e-9) {
                    return Err(bad(&key, format!("has axis {axis:?}; allowed: a non-zero finite axis")));
                }
                let r_a = z_onto(&axis.normalize());
                joints.push(DhJoint { rot_alpha: to_joint.rot * r_a, origin: to_joint.pos, theta_offset: 0.0 });
                to_link = Transform { rot: r_a.transpose(), pos: Vec3::zeros() };
                inertials.push(Vec::new());
                let l = &j.limit;
                if j.joint_type == urdf_rs::JointType::Revolute {
                    q_min.push(l.lower);
                    q_max.push(l.upper);
                } else {
                    // A continuous joint's <limit> has no range: one turn (the robot file's
                    // [limits] may give another, with its source).
                    q_min.push(-std::f64::consts::PI);
                    q_max.push(std::f64::consts::PI);
                }
                dq_max.push(l.velocity);
                tau_max.push(l.effort);
                joint_names.push(j.name.clone());
            }
            other => {
                return Err(bad(
                    &key,
                    format!(
                        "is {other:?} on the chain {} → {}; allowed: revolute, continuous or fixed, or lock it \
                         (`[urdf] lock = {{ {} = value }}`)",
                        u.base_link, u.flange_link, j.name
                    ),
                ))
            }
        }
        attach(&mut inertials, &j.child.link, &to_link)?;
    }
    if joints.is_empty() {
        return Err(bad(
            "urdf.flange_link",
            format!("no moving joint between {} and {}; allowed: 1..={MAX_JOINTS}", u.base_link, u.flange_link),
        ));
    }
    let mut links_out = Vec::with_capacity(joints.len());
    for (i, parts) in inertials.iter().enumerate() {
        let (mass, com, inertia) = combine(parts);
        let key = format!(
            "urdf: link after joint {:?}",
            path.iter().filter(|j| j.joint_type != urdf_rs::JointType::Fixed).nth(i).map_or("?", |j| j.name.as_str())
        );
        if !(mass.is_finite() && mass > 0.0) {
            return Err(bad(&key, format!("has mass {mass}; allowed: a moving link of mass > 0 kg")));
        }
        check_inertia(&inertia).map_err(|m| bad(&key, m))?;
        links_out.push(LinkInertia::new(mass, com, inertia));
    }
    Ok(Chain {
        joints,
        links: links_out,
        flange_rot: to_link.rot,
        flange_origin: to_link.pos,
        limits: Some([q_min, q_max, dq_max, tau_max]),
        joint_names,
        link_names: urdf.links.iter().map(|l| l.name.clone()).collect(),
    })
}

/// Per moving frame 0..=n (frame 0 the base), the URDF links rigidly attached to it, each with
/// the rotation and origin of its frame in that frame.
pub type FrameLinks = Vec<Vec<(String, Mat3, Vec3)>>;

/// The URDF link names rigidly attached to each moving frame 0..=n (frame 0 the base): the
/// chain's links and their fixed sub-trees, each with its transform from that frame.
pub fn links_by_frame(robot_file: &Path, u: &spec::Urdf) -> Result<(urdf_rs::Robot, FrameLinks)> {
    let urdf = read(robot_file, u)?;
    let path: Vec<urdf_rs::Joint> = chain_joints(robot_file, &urdf, u)?.into_iter().cloned().collect();
    let on_chain: Vec<&str> = path.iter().map(|j| j.name.as_str()).collect();
    let mut frames: FrameLinks = vec![Vec::new()];
    let mut to_link = Transform::IDENTITY;
    let add = |frames: &mut FrameLinks, link: &str, at: Transform| {
        let mut stack = vec![(link.to_string(), at)];
        while let Some((name, at)) = stack.pop() {
            frames.last_mut().expect("frame 0 exists").push((name.clone(), at.rot, at.pos));
            for j in urdf.joints.iter().filter(|j| j.parent.link == name && !on_chain.contains(&j.name.as_str())) {
                // Moving joints off the chain are refused by `chain`, which every model ran.
                let rigid = rigid_transform(j, &u.lock).unwrap_or_else(|| Transform::of(&j.origin));
                stack.push((j.child.link.clone(), at.then(&rigid)));
            }
        }
    };
    add(&mut frames, &u.base_link, to_link);
    for j in &path {
        if let Some(rigid) = rigid_transform(j, &u.lock) {
            to_link = to_link.then(&rigid);
        } else {
            let r_a = z_onto(&Vec3::from(j.axis.xyz.0).normalize());
            to_link = Transform { rot: r_a.transpose(), pos: Vec3::zeros() };
            frames.push(Vec::new());
        }
        add(&mut frames, &j.child.link, to_link);
    }
    Ok((urdf, frames))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn z_onto_is_a_rotation_taking_z_to_the_axis_and_exact_on_coordinate_axes() {
        for a in
            [Vec3::x(), Vec3::y(), Vec3::z(), -Vec3::x(), -Vec3::y(), -Vec3::z(), Vec3::new(0.3, -0.5, 0.8).normalize()]
        {
            let r = z_onto(&a);
            assert!((r * Vec3::z() - a).norm() < 1e-15, "{a}");
            assert!((r.transpose() * r - Mat3::identity()).norm() < 1e-15);
            assert!((r.determinant() - 1.0).abs() < 1e-15);
        }
        assert_eq!(z_onto(&Vec3::z()), Mat3::identity());
        assert!(z_onto(&Vec3::y()).iter().all(|x| [0.0, 1.0, -1.0].contains(x)));
    }

    #[test]
    fn combined_bodies_keep_mass_com_and_inertia() {
        // Two point-like masses of 1 kg at ±1 m on x: com 0, inertia 2 about y and z.
        let tiny = Mat3::identity() * 1e-6;
        let (m, c, i) = combine(&[(1.0, Vec3::x(), tiny), (1.0, -Vec3::x(), tiny)]);
        assert_eq!(m, 2.0);
        assert!(c.norm() < 1e-15);
        assert!((i[(1, 1)] - 2.0 - 2e-6).abs() < 1e-12 && (i[(0, 0)] - 2e-6).abs() < 1e-12);
    }
}
