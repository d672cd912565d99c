//! The robot model: read from a TOML file with strict parsing, validated, then immutable.
//!
//! Two levels (ripgrep's low/high args): [`spec`] mirrors the file exactly (unknown keys are
//! rejected), [`RobotModel`] is the checked, precomputed model every algorithm reads.

use std::path::Path;

use crate::error::{read_toml, Error, Result};
use crate::math::{parallel_axis, rot_x, JointVec, Mat3, Vec3, MAX_JOINTS};

/// Number of robot safety capsules (paper Sect. 4.3: four bounding volumes).
pub const N_ROBOT_CAPSULES: usize = 4;

/// Index of the flange in [`crate::robot::kinematics::FramePoses`]: after the frames 0..=n of
/// an n-joint robot and those of its inert tail (see [`RobotModel::dof`]), at every joint count.
pub const FLANGE: usize = MAX_JOINTS + 1;

/// Serde mirror of a robot TOML file.
pub mod spec {
    use serde::{Deserialize, Serialize};

    /// The whole file. The joint chain comes from `[kinematics]` and `[[link]]` (modified DH,
    /// as `robots/panda.toml`) or from `[urdf]` (a URDF's serial chain), never from both.
    #[derive(Debug, Clone, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct RobotFile {
        /// `[robot]`
        pub robot: RobotSection,
        /// `[kinematics]`: a modified-DH chain.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub kinematics: Option<Kinematics>,
        /// `[urdf]`: the chain of a URDF file.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub urdf: Option<Urdf>,
        /// `[limits]`
        pub limits: Limits,
        /// `[[link]]`, one per joint, in order (DH chains only; a URDF carries its inertials).
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        pub link: Vec<Link>,
        /// `[friction]`
        pub friction: Friction,
        /// `[[capsule]]`, exactly four.
        pub capsule: Vec<Capsule>,
        /// `[collision]`
        pub collision: Collision,
    }

    /// `[urdf]`: the serial chain from `base_link` to `flange_link` of a URDF file; fixed joints
    /// are folded into their parents, every other joint must be revolute or continuous.
    #[derive(Debug, Clone, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct Urdf {
        /// The URDF file, relative to this robot file's folder.
        pub file: String,
        /// The link the chain starts from (fixed to the world).
        pub base_link: String,
        /// The link whose frame is the flange.
        pub flange_link: String,
        /// Joints held fixed at a value [rad, or m for a prismatic joint], each folded with
        /// its sub-tree into its parent link, masses kept (a gripper, a finger): `{ joint =
        /// value }`.
        #[serde(default, skip_serializing_if = "std::collections::BTreeMap::is_empty")]
        pub lock: std::collections::BTreeMap<String, f64>,
    }

    /// `[robot]`
    #[derive(Debug, Clone, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct RobotSection {
        /// Human-readable name.
        pub name: String,
        /// Gravity magnitude along −z0 [m/s²].
        pub gravity_mps2: f64,
        /// Maximum horizontal reach from the base z axis \[m\] (the paper's r_ws).
        pub reach_m: f64,
    }

    /// `[kinematics]`: modified DH (Craig).
    #[derive(Debug, Clone, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct Kinematics {
        /// a_{i-1} \[m\]
        pub a_m: Vec<f64>,
        /// d_i \[m\]
        pub d_m: Vec<f64>,
        /// alpha_{i-1} \[rad\]
        pub alpha_rad: Vec<f64>,
        /// theta_i = q_i + theta_offset_i \[rad\]
        pub theta_offset_rad: Vec<f64>,
        /// Fixed transform frame n → flange.
        pub flange: Flange,
    }

    /// `[kinematics.flange]`
    #[derive(Debug, Clone, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct Flange {
        /// \[m\]
        pub a_m: f64,
        /// \[m\]
        pub d_m: f64,
        /// \[rad\]
        pub alpha_rad: f64,
        /// \[rad\]
        pub theta_rad: f64,
    }

    /// `[limits]`, one value per joint. A URDF chain takes q, dq and tau from its joints'
    /// `<limit>` unless given here, and then `override_source` must say where the values are
    /// from; the manifest records the values used.
    #[derive(Debug, Clone, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct Limits {
        /// \[rad\]
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub q_min_rad: Option<Vec<f64>>,
        /// \[rad\]
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub q_max_rad: Option<Vec<f64>>,
        /// [rad/s]
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub dq_max_radps: Option<Vec<f64>>,
        /// [rad/s²]
        pub ddq_max_radps2: Vec<f64>,
        /// [rad/s³]
        pub dddq_max_radps3: Vec<f64>,
        /// [N·m]
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub tau_max_nm: Option<Vec<f64>>,
        /// [N·m/s]
        pub dtau_max_nmps: Vec<f64>,
        /// Where the values that replace a URDF's limits come from (URDF chains only).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub override_source: Option<String>,
    }

    /// `[[link]]`
    #[derive(Debug, Clone, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct Link {
        /// \[kg\]
        pub mass_kg: f64,
        /// Centre of mass in Craig frame i \[m\].
        pub com_m: [f64; 3],
        /// Inertia about the COM, axes of frame i: [Ixx, Ixy, Ixz, Iyy, Iyz, Izz] [kg·m²].
        pub inertia_com_kgm2: [f64; 6],
    }

    /// `[friction]`
    #[derive(Debug, Clone, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct Friction {
        /// [N·m]
        pub phi1_nm: Vec<f64>,
        /// [s/rad]
        pub phi2_sprad: Vec<f64>,
        /// [rad/s]
        pub phi3_radps: Vec<f64>,
    }

    /// `[[capsule]]`
    #[derive(Debug, Clone, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct Capsule {
        /// Name used in plots and logs.
        pub name: String,
        /// r_v \[m\]
        pub radius_m: f64,
        /// First end point.
        pub a: Attachment,
        /// Second end point.
        pub b: Attachment,
        /// The URDF links whose collision meshes the capsule encloses (`safezones robot
        /// fit-capsules` fits its end offsets and radius to them).
        #[serde(default, skip_serializing_if = "Vec::is_empty")]
        pub encloses: Vec<String>,
    }

    /// A point attached to a frame.
    #[derive(Debug, Clone, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct Attachment {
        /// `"frame0"` … `"frame7"` or `"flange"`.
        pub frame: String,
        /// Offset in that frame \[m\].
        pub offset_m: [f64; 3],
    }

    /// `[collision]`
    #[derive(Debug, Clone, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct Collision {
        /// Capsule pairs (1-based) that must not overlap.
        pub self_collision_pairs: Vec<[usize; 2]>,
        /// Height of the table top in the base frame \[m\].
        pub table_z_m: f64,
        /// Capsules (1-based) that must stay above the table.
        pub table_capsules: Vec<usize>,
    }
}

/// Fixed part of one joint's transform, frame i−1 → frame i = `[rot_alpha, origin] · RotZ(q_i +
/// theta_offset)`: for a DH chain Craig's `RotX(alpha) TransX(a) RotZ(theta) TransZ(d)`, for a
/// URDF chain the joint's origin turned so that z is its axis ([`super::urdf`]).
#[derive(Debug, Clone, Copy)]
pub struct DhJoint {
    /// RotX(alpha_{i-1}) for a DH chain; the fixed rotation frame i−1 → frame i at q_i = 0 in general.
    pub rot_alpha: Mat3,
    /// Origin of frame i in frame i−1 \[m\] (independent of q_i).
    pub origin: Vec3,
    /// Offset added to q_i \[rad\].
    pub theta_offset: f64,
}

impl DhJoint {
    fn new(a: f64, d: f64, alpha: f64, theta_offset: f64) -> Self {
        let rot_alpha = rot_x(alpha);
        // RotZ leaves TransZ(d) unchanged, so the origin is RotX(alpha)·(a, 0, d).
        DhJoint { rot_alpha, origin: rot_alpha * Vec3::new(a, 0.0, d), theta_offset }
    }
}

/// Inertial parameters of one link, in its Craig frame.
#[derive(Debug, Clone, Copy)]
pub struct LinkInertia {
    /// Mass \[kg\].
    pub mass: f64,
    /// Centre of mass \[m\].
    pub com: Vec3,
    /// First moment m·c [kg·m].
    pub first_moment: Vec3,
    /// Inertia about the COM [kg·m²].
    pub inertia_com: Mat3,
    /// Inertia about the frame origin [kg·m²] (parallel-axis theorem).
    pub inertia_origin: Mat3,
}

/// Joint-space limits, joints 1..n (then the inert tail).
#[derive(Debug, Clone, Copy)]
pub struct Limits {
    /// Lower position limit \[rad\].
    pub q_min: JointVec,
    /// Upper position limit \[rad\].
    pub q_max: JointVec,
    /// Velocity limit [rad/s].
    pub dq_max: JointVec,
    /// Acceleration limit [rad/s²].
    pub ddq_max: JointVec,
    /// Jerk limit [rad/s³].
    pub dddq_max: JointVec,
    /// Torque limit [N·m].
    pub tau_max: JointVec,
    /// Torque-rate limit [N·m/s].
    pub dtau_max: JointVec,
}

/// Sigmoid friction parameters of Gaz et al. (2019), joints 1..n (zero in the tail).
#[derive(Debug, Clone, Copy)]
pub struct FrictionParams {
    /// phi1 [N·m]
    pub phi1: JointVec,
    /// phi2 [s/rad]
    pub phi2: JointVec,
    /// phi3 [rad/s]
    pub phi3: JointVec,
    /// Constant term phi1/(1+exp(−phi2·phi3)) [N·m], so that tau_f(0) = 0.
    pub offset: JointVec,
}

/// A point rigidly attached to a frame: `frame` is 0..=n (the joint frames) or [`FLANGE`].
#[derive(Debug, Clone, Copy)]
pub struct Attachment {
    /// Frame index (0 = base, 1..=n = links, [`FLANGE`] = flange).
    pub frame: usize,
    /// Offset in that frame \[m\].
    pub offset: Vec3,
}

/// One robot safety capsule (an SSL, paper Fig. 1).
#[derive(Debug, Clone)]
pub struct RobotCapsule {
    /// Name used in plots and logs.
    pub name: String,
    /// Radius r_v that encloses the link geometry \[m\].
    pub radius: f64,
    /// End point a.
    pub a: Attachment,
    /// End point b.
    pub b: Attachment,
}

/// The validated, immutable robot model.
///
/// An n-joint robot fills the first n entries of every joint-space array and vector; the
/// entries n..[`MAX_JOINTS`] are an inert tail: joints with the identity transform, links of
/// no mass, zero state and zero torque, so kinematics and dynamics over all `MAX_JOINTS`
/// entries are the n-joint robot's to the bit (a product with the identity or a sum with an
/// exact zero changes no bit), and the flange hangs from frame n as from frame `MAX_JOINTS`.
#[derive(Debug, Clone)]
pub struct RobotModel {
    /// Human-readable name.
    pub name: String,
    /// Number of joints n (1..=[`MAX_JOINTS`]).
    pub dof: usize,
    /// Gravity magnitude along −z0 [m/s²].
    pub gravity: f64,
    /// Workspace radius r_ws \[m\]: maximum horizontal reach from the base z axis.
    pub reach: f64,
    /// Fixed part of each joint's transform, joints 1..n, then the inert tail.
    pub joints: [DhJoint; MAX_JOINTS],
    /// Fixed transform frame n → flange: rotation.
    pub flange_rot: Mat3,
    /// Fixed transform frame n → flange: origin of the flange in frame n \[m\].
    pub flange_origin: Vec3,
    /// Link inertial parameters, links 1..n, then the inert tail (no mass).
    pub links: [LinkInertia; MAX_JOINTS],
    /// Joint limits (the tail's: q pinned at 0, every rate limit 1).
    pub limits: Limits,
    /// Friction parameters (none in the tail).
    pub friction: FrictionParams,
    /// The four safety capsules.
    pub capsules: [RobotCapsule; N_ROBOT_CAPSULES],
    /// Capsule index pairs (0-based) that must not overlap.
    pub self_collision_pairs: Vec<(usize, usize)>,
    /// Table top height in the base frame \[m\].
    pub table_z: f64,
    /// Capsules (0-based) that must stay above the table.
    pub table_capsules: Vec<usize>,
    /// The file spec the model was built from, as written ([`Self::manifest_spec`] fills in a
    /// URDF chain's limits as used).
    pub spec: spec::RobotFile,
}

/// The joint chain, whichever section it came from: per joint the fixed transform and the
/// link, the flange, and the limits the chain's file gives (a URDF's; none for DH).
pub(crate) struct Chain {
    pub joints: Vec<DhJoint>,
    pub links: Vec<LinkInertia>,
    pub flange_rot: Mat3,
    pub flange_origin: Vec3,
    /// (q_min, q_max, dq_max, tau_max) per joint, from a URDF's `<limit>` elements.
    pub limits: Option<[Vec<f64>; 4]>,
    /// The URDF names of the moving joints, in order (none for DH): where a limit the URDF
    /// supplied comes from.
    pub joint_names: Vec<String>,
    /// The URDF's link names (none for DH): what a capsule may enclose.
    pub link_names: Vec<String>,
}

impl LinkInertia {
    /// A link from its mass, centre of mass and inertia about the COM (frame of the link).
    pub(crate) fn new(mass: f64, com: Vec3, inertia_com: Mat3) -> Self {
        LinkInertia {
            mass,
            com,
            first_moment: com * mass,
            inertia_com,
            inertia_origin: inertia_com + parallel_axis(&com) * mass,
        }
    }

    /// The inert tail's link.
    fn none() -> Self {
        LinkInertia::new(0.0, Vec3::zeros(), Mat3::zeros())
    }
}

impl DhJoint {
    /// The inert tail's joint: the identity transform.
    fn identity() -> Self {
        DhJoint { rot_alpha: Mat3::identity(), origin: Vec3::zeros(), theta_offset: 0.0 }
    }
}

impl RobotModel {
    /// Loads and validates a robot file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let file: spec::RobotFile = read_toml(path)?;
        Self::from_spec(path, file)
    }

    /// Parses and validates robot TOML text; `path` is used in messages only, and to find a
    /// URDF the file names.
    pub fn from_toml_str(path: &Path, text: &str) -> Result<Self> {
        let file: spec::RobotFile = crate::error::parse_toml(path, text)?;
        Self::from_spec(path, file)
    }

    /// Loads the Panda model shipped with the crate (`robots/panda.toml`).
    pub fn panda() -> Self {
        let path = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/panda.toml"));
        Self::from_toml_str(path, include_str!("../../robots/panda.toml"))
            .expect("the shipped robots/panda.toml is valid")
    }

    /// The spec as a result manifest records it: as written, with the position, velocity and
    /// torque limits a URDF chain supplied filled in (a DH file gives them all already).
    pub fn manifest_spec(&self) -> spec::RobotFile {
        let mut s = self.spec.clone();
        let (n, l) = (self.dof, &self.limits);
        let used = |v: &JointVec| Some(v.as_slice()[..n].to_vec());
        let sl = &mut s.limits;
        sl.q_min_rad = sl.q_min_rad.take().or_else(|| used(&l.q_min));
        sl.q_max_rad = sl.q_max_rad.take().or_else(|| used(&l.q_max));
        sl.dq_max_radps = sl.dq_max_radps.take().or_else(|| used(&l.dq_max));
        sl.tau_max_nm = sl.tau_max_nm.take().or_else(|| used(&l.tau_max));
        s
    }

    /// Number of joints n.
    pub fn dof(&self) -> usize {
        self.dof
    }

    /// A joint-space vector from one value per joint (the inert tail zero). Panics when
    /// `values` is longer than [`MAX_JOINTS`].
    pub fn joint_vec(values: &[f64]) -> JointVec {
        assert!(values.len() <= MAX_JOINTS, "{} values, at most {MAX_JOINTS} joints", values.len());
        JointVec::from_fn(|i, _| values.get(i).copied().unwrap_or(0.0))
    }

    /// Validates a parsed file and precomputes the model.
    pub fn from_spec(path: &Path, written: spec::RobotFile) -> Result<Self> {
        let mut s = written.clone();
        let bad = |key: String, msg: String| Error::invalid(path, key, msg);
        let finite = |key: &str, v: &[f64]| -> Result<()> {
            match v.iter().position(|x| !x.is_finite()) {
                Some(i) => Err(Error::invalid(path, format!("{key}[{i}]"), "must be a finite number")),
                None => Ok(()),
            }
        };

        if !(s.robot.gravity_mps2.is_finite() && s.robot.gravity_mps2 >= 0.0) {
            return Err(bad(
                "robot.gravity_mps2".into(),
                format!("is {}, allowed: a finite value >= 0", s.robot.gravity_mps2),
            ));
        }
        if !(s.robot.reach_m.is_finite() && s.robot.reach_m > 0.0) {
            return Err(bad("robot.reach_m".into(), format!("is {}, allowed: a finite reach > 0 m", s.robot.reach_m)));
        }
        let chain = match (&s.kinematics, &s.urdf) {
            (Some(k), None) => dh_chain(path, k, &s.link)?,
            (None, Some(u)) => {
                if !s.link.is_empty() {
                    return Err(bad(
                        "link".into(),
                        "is given with [urdf]; allowed: [[link]] with [kinematics] only (a URDF carries its \
                         inertials)"
                            .into(),
                    ));
                }
                super::urdf::chain(path, u)?
            }
            _ => {
                return Err(bad(
                    "kinematics".into(),
                    "and [urdf] are both given or both missing; allowed: exactly one of them".into(),
                ))
            }
        };
        let n = chain.joints.len();
        let per_joint = |key: &str, v: &[f64]| -> Result<()> {
            if v.len() != n {
                return Err(Error::invalid(
                    path,
                    key,
                    format!("has {} entries, allowed: one per joint ({n})", v.len()),
                ));
            }
            finite(key, v)
        };

        // The position, velocity and torque limits: the file's, else the URDF's (recorded in
        // the spec as used).
        let l = &mut s.limits;
        let given = [&l.q_min_rad, &l.q_max_rad, &l.dq_max_radps, &l.tau_max_nm].map(|v| v.is_some());
        match &chain.limits {
            None if l.override_source.is_some() => {
                return Err(bad(
                    "limits.override_source".into(),
                    "is given for a [kinematics] chain; allowed: with [urdf] only".into(),
                ))
            }
            Some(_) if given.iter().any(|g| *g) && l.override_source.as_deref().is_none_or(str::is_empty) => {
                return Err(bad(
                    "limits.override_source".into(),
                    "is missing; allowed: a non-empty source for the limits that replace the URDF's".into(),
                ))
            }
            _ => {}
        }
        let keys = ["limits.q_min_rad", "limits.q_max_rad", "limits.dq_max_radps", "limits.tau_max_nm"];
        let slots = [&mut l.q_min_rad, &mut l.q_max_rad, &mut l.dq_max_radps, &mut l.tau_max_nm];
        for (k, slot) in slots.into_iter().enumerate() {
            if slot.is_none() {
                match &chain.limits {
                    Some(urdf) => *slot = Some(urdf[k].clone()),
                    None => return Err(bad(keys[k].into(), "is missing; allowed: one value per joint".into())),
                }
            }
        }
        let l = &s.limits;
        let (q_min, q_max, dq_max, tau_max) = (
            l.q_min_rad.as_deref().expect("filled"),
            l.q_max_rad.as_deref().expect("filled"),
            l.dq_max_radps.as_deref().expect("filled"),
            l.tau_max_nm.as_deref().expect("filled"),
        );
        // Where a bad limit value is: the robot file's key, or the URDF joint's <limit> it was
        // taken from (a key the user never wrote names nothing).
        let where_ = |key: &str, i: usize| -> String {
            let from_urdf = match key {
                "limits.q_min_rad" => !given[0],
                "limits.q_max_rad" => !given[1],
                "limits.dq_max_radps" => !given[2],
                "limits.tau_max_nm" => !given[3],
                _ => false,
            };
            match chain.joint_names.get(i) {
                Some(name) if from_urdf => {
                    let attribute = match key {
                        "limits.q_min_rad" => "lower",
                        "limits.q_max_rad" => "upper",
                        "limits.dq_max_radps" => "velocity",
                        _ => "effort",
                    };
                    format!(
                        "{} <limit {attribute}> (joint {i}; replace it with {key} and limits.override_source)",
                        super::urdf::joint_key(name)
                    )
                }
                _ => format!("{key}[{i}]"),
            }
        };
        for (key, v) in [("limits.q_min_rad", q_min), ("limits.q_max_rad", q_max)] {
            if v.len() != n {
                return Err(bad(key.into(), format!("has {} entries, allowed: one per joint ({n})", v.len())));
            }
            if let Some(i) = v.iter().position(|x| !x.is_finite()) {
                return Err(bad(where_(key, i), format!("is {}; allowed: a finite number", v[i])));
            }
        }
        for i in 0..n {
            if q_min[i] >= q_max[i] {
                return Err(bad(
                    where_("limits.q_min_rad", i),
                    format!(
                        "is {} but the upper limit is {}; allowed: lower < upper (q_min_rad < q_max_rad)",
                        q_min[i], q_max[i]
                    ),
                ));
            }
        }
        for (key, v) in [
            ("limits.dq_max_radps", dq_max),
            ("limits.ddq_max_radps2", &l.ddq_max_radps2),
            ("limits.dddq_max_radps3", &l.dddq_max_radps3),
            ("limits.tau_max_nm", tau_max),
            ("limits.dtau_max_nmps", &l.dtau_max_nmps),
        ] {
            if v.len() != n {
                return Err(bad(key.into(), format!("has {} entries, allowed: one per joint ({n})", v.len())));
            }
            if let Some(i) = v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(bad(where_(key, i), format!("is {}, allowed: a finite value > 0", v[i])));
            }
        }
        // The inert tail: q pinned at 0 (its only value), every rate limit 1 (never reached).
        let rate = |v: &[f64]| JointVec::from_fn(|i, _| v.get(i).copied().unwrap_or(1.0));

        let f = &s.friction;
        per_joint("friction.phi1_nm", &f.phi1_nm)?;
        per_joint("friction.phi2_sprad", &f.phi2_sprad)?;
        per_joint("friction.phi3_radps", &f.phi3_radps)?;
        for (key, v) in [("friction.phi1_nm", &f.phi1_nm), ("friction.phi2_sprad", &f.phi2_sprad)] {
            if let Some(i) = v.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(bad(
                    format!("{key}[{i}]"),
                    format!("is {}, allowed: a finite value >= 0 (friction must dissipate)", v[i]),
                ));
            }
        }
        let phi1 = Self::joint_vec(&f.phi1_nm);
        let phi2 = Self::joint_vec(&f.phi2_sprad);
        let phi3 = Self::joint_vec(&f.phi3_radps);
        let offset = JointVec::from_fn(|i, _| phi1[i] / (1.0 + (-phi2[i] * phi3[i]).exp()));

        if s.capsule.len() != N_ROBOT_CAPSULES {
            return Err(bad(
                "capsule".into(),
                format!("has {} entries, allowed: exactly {N_ROBOT_CAPSULES}", s.capsule.len()),
            ));
        }
        let mut capsules = Vec::with_capacity(N_ROBOT_CAPSULES);
        for (i, c) in s.capsule.iter().enumerate() {
            let key = format!("capsule[{i}]");
            if !(c.radius_m.is_finite() && c.radius_m > 0.0) {
                return Err(bad(
                    format!("{key}.radius_m"),
                    format!("is {}, allowed: a finite radius > 0 m", c.radius_m),
                ));
            }
            let attach = |which: &str, a: &spec::Attachment| -> Result<Attachment> {
                finite(&format!("{key}.{which}.offset_m"), &a.offset_m)?;
                Ok(Attachment {
                    frame: parse_frame(&a.frame, n).ok_or_else(|| {
                        bad(
                            format!("{key}.{which}.frame"),
                            format!("is \"{}\", allowed: \"frame0\" … \"frame{n}\" or \"flange\"", a.frame),
                        )
                    })?,
                    offset: Vec3::from(a.offset_m),
                })
            };
            if let Some(name) = c.encloses.iter().find(|l| !chain.link_names.contains(l)) {
                return Err(bad(
                    format!("{key}.encloses"),
                    if chain.link_names.is_empty() {
                        "is given for a [kinematics] chain; allowed: with [urdf] only (URDF link names)".into()
                    } else {
                        format!("names {name:?}, not a link of the URDF; allowed: {}", chain.link_names.join(", "))
                    },
                ));
            }
            capsules.push(RobotCapsule {
                name: c.name.clone(),
                radius: c.radius_m,
                a: attach("a", &c.a)?,
                b: attach("b", &c.b)?,
            });
        }
        let capsules: [RobotCapsule; N_ROBOT_CAPSULES] = capsules.try_into().expect("length checked");

        let c = &s.collision;
        let check_index = |key: String, k: usize| -> Result<usize> {
            if (1..=N_ROBOT_CAPSULES).contains(&k) {
                Ok(k - 1)
            } else {
                Err(bad(key, format!("is {k}, allowed: a capsule number 1..={N_ROBOT_CAPSULES}")))
            }
        };
        let mut pairs = Vec::new();
        for (i, [p, q]) in c.self_collision_pairs.iter().enumerate() {
            let key = format!("collision.self_collision_pairs[{i}]");
            let (p, q) = (check_index(key.clone(), *p)?, check_index(key.clone(), *q)?);
            if p == q {
                return Err(bad(key, "pairs two equal capsules; allowed: two different capsules".into()));
            }
            pairs.push((p, q));
        }
        if !c.table_z_m.is_finite() {
            return Err(bad("collision.table_z_m".into(), "must be a finite number".into()));
        }
        let table_capsules = c
            .table_capsules
            .iter()
            .enumerate()
            .map(|(i, k)| check_index(format!("collision.table_capsules[{i}]"), *k))
            .collect::<Result<Vec<_>>>()?;

        let joints = std::array::from_fn(|i| chain.joints.get(i).copied().unwrap_or_else(DhJoint::identity));
        let links = std::array::from_fn(|i| chain.links.get(i).copied().unwrap_or_else(LinkInertia::none));
        let model = RobotModel {
            name: s.robot.name.clone(),
            dof: n,
            gravity: s.robot.gravity_mps2,
            reach: s.robot.reach_m,
            joints,
            flange_rot: chain.flange_rot,
            flange_origin: chain.flange_origin,
            links,
            limits: Limits {
                q_min: Self::joint_vec(q_min),
                q_max: Self::joint_vec(q_max),
                dq_max: rate(dq_max),
                ddq_max: rate(&l.ddq_max_radps2),
                dddq_max: rate(&l.dddq_max_radps3),
                tau_max: rate(tau_max),
                dtau_max: rate(&l.dtau_max_nmps),
            },
            friction: FrictionParams { phi1, phi2, phi3, offset },
            capsules,
            self_collision_pairs: pairs,
            table_z: c.table_z_m,
            table_capsules,
            spec: written,
        };
        // The workspace radius against the capsules: a cylinder inside the base capsule holds
        // nothing of the human the arm could meet (C-ACT-WS then reads 0), one beyond the
        // farthest point any capsule can reach holds everything (~100 %).
        let (inner, outer) = (model.capsules[0].radius, model.capsule_horizontal_extent_bound());
        if !(model.reach > inner && model.reach <= outer) {
            return Err(bad(
                "robot.reach_m".into(),
                format!(
                    "is {} m; allowed: beyond the base capsule's radius {inner} m and at most {outer:.3} m, the \
                     farthest the capsules can reach from the base axis",
                    model.reach
                ),
            ));
        }
        Ok(model)
    }

    /// An upper bound \[m\], for every configuration, on the horizontal distance from the base z
    /// axis of any point of any capsule (surfaces included): frame 1's origin is fixed, and
    /// every later origin, the flange and an attachment lie at most their translation's length
    /// further (triangle inequality); a segment's farthest point is an end point.
    pub fn capsule_horizontal_extent_bound(&self) -> f64 {
        let frame_bound = |frame: usize| -> f64 {
            if frame == 0 {
                return 0.0;
            }
            let chain: f64 = self.joints[1..frame.min(MAX_JOINTS)].iter().map(|j| j.origin.norm()).sum();
            let flange = if frame == FLANGE { self.flange_origin.norm() } else { 0.0 };
            self.joints[0].origin.xy().norm() + chain + flange
        };
        let point = |a: &Attachment| {
            if a.frame == 0 {
                a.offset.xy().norm()
            } else {
                frame_bound(a.frame) + a.offset.norm()
            }
        };
        self.capsules.iter().map(|c| point(&c.a).max(point(&c.b)) + c.radius).fold(0.0, f64::max)
    }

    /// Whether `q` lies within the joint position limits (inclusive).
    pub fn within_position_limits(&self, q: &JointVec) -> bool {
        (0..self.dof).all(|i| q[i] >= self.limits.q_min[i] && q[i] <= self.limits.q_max[i])
    }

    /// Whether every |tau_i| ≤ tau_max,i (eq. 7).
    pub fn within_torque_limits(&self, tau: &JointVec) -> bool {
        (0..self.dof).all(|i| tau[i].abs() <= self.limits.tau_max[i])
    }
}

fn parse_frame(name: &str, dof: usize) -> Option<usize> {
    if name == "flange" {
        return Some(FLANGE);
    }
    let k: usize = name.strip_prefix("frame")?.parse().ok()?;
    (k <= dof).then_some(k)
}

/// A modified-DH chain: `[kinematics]` and one `[[link]]` per joint.
fn dh_chain(path: &Path, k: &spec::Kinematics, link: &[spec::Link]) -> Result<Chain> {
    let bad = |key: String, msg: String| Error::invalid(path, key, msg);
    let n = k.a_m.len();
    if !(1..=MAX_JOINTS).contains(&n) {
        return Err(bad("kinematics.a_m".into(), format!("has {n} entries, allowed: 1..={MAX_JOINTS} joints")));
    }
    for (key, v) in [
        ("kinematics.a_m", &k.a_m),
        ("kinematics.d_m", &k.d_m),
        ("kinematics.alpha_rad", &k.alpha_rad),
        ("kinematics.theta_offset_rad", &k.theta_offset_rad),
    ] {
        if v.len() != n {
            return Err(bad(key.into(), format!("has {} entries, allowed: one per joint ({n}, as a_m)", v.len())));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(bad(format!("{key}[{i}]"), "must be a finite number".into()));
        }
    }
    let fl = &k.flange;
    if [fl.a_m, fl.d_m, fl.alpha_rad, fl.theta_rad].iter().any(|x| !x.is_finite()) {
        return Err(bad("kinematics.flange".into(), "must hold finite numbers".into()));
    }
    if link.len() != n {
        return Err(bad("link".into(), format!("has {} entries, allowed: exactly {n} (one per joint)", link.len())));
    }
    let mut links = Vec::with_capacity(n);
    for (i, link) in link.iter().enumerate() {
        let key = format!("link[{i}]");
        if !(link.mass_kg.is_finite() && link.mass_kg > 0.0) {
            return Err(bad(format!("{key}.mass_kg"), format!("is {}, allowed: a finite mass > 0 kg", link.mass_kg)));
        }
        for (what, v) in [("com_m", &link.com_m[..]), ("inertia_com_kgm2", &link.inertia_com_kgm2[..])] {
            if let Some(j) = v.iter().position(|x| !x.is_finite()) {
                return Err(bad(format!("{key}.{what}[{j}]"), "must be a finite number".into()));
            }
        }
        let [ixx, ixy, ixz, iyy, iyz, izz] = link.inertia_com_kgm2;
        let inertia = Mat3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
        check_inertia(&inertia).map_err(|m| bad(format!("{key}.inertia_com_kgm2"), m))?;
        links.push(LinkInertia::new(link.mass_kg, Vec3::from(link.com_m), inertia));
    }
    let joints = (0..n).map(|i| DhJoint::new(k.a_m[i], k.d_m[i], k.alpha_rad[i], k.theta_offset_rad[i])).collect();
    let flange = DhJoint::new(fl.a_m, fl.d_m, fl.alpha_rad, 0.0);
    Ok(Chain {
        joints,
        links,
        flange_rot: flange.rot_alpha * crate::math::rot_z(fl.theta_rad),
        flange_origin: flange.origin,
        limits: None,
        joint_names: Vec::new(),
        link_names: Vec::new(),
    })
}

/// A physically valid inertia tensor about the COM is symmetric positive definite and its
/// principal moments satisfy the triangle inequalities.
pub(crate) fn check_inertia(i: &Mat3) -> std::result::Result<(), String> {
    let eig = i.symmetric_eigen().eigenvalues;
    let (a, b, c) = (eig[0], eig[1], eig[2]);
    if eig.iter().any(|&e| e <= 0.0) {
        return Err(format!("principal moments {a:.6e}, {b:.6e}, {c:.6e}; allowed: all > 0 (positive definite)"));
    }
    let tol = 1e-12 * (a + b + c);
    if a + b < c - tol || b + c < a - tol || a + c < b - tol {
        return Err(format!(
            "principal moments {a:.6e}, {b:.6e}, {c:.6e} violate the triangle inequality; allowed: each moment <= the sum of the other two"
        ));
    }
    Ok(())
}
