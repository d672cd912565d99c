//! The robot model: read from a TOML file with strict parsing, validated, then immutable.
//!
//! Two levels (ripgrep's low/high args): [`spec`] mirrors the file exactly (unknown keys are
//! rejected), [`RobotModel`] is the checked, precomputed model every algorithm reads.

use std::path::Path;

use crate::error::{read_toml, Error, Result};
use crate::math::{parallel_axis, rot_x, JointVec, Mat3, Vec3, N_JOINTS};

/// Number of robot safety capsules (paper Sect. 4.3: four bounding volumes).
pub const N_ROBOT_CAPSULES: usize = 4;

/// Index of the flange in [`crate::robot::kinematics::FramePoses`] (frames 0..7 come first).
pub const FLANGE: usize = N_JOINTS + 1;

/// Serde mirror of a robot TOML file.
pub mod spec {
    use serde::{Deserialize, Serialize};

    /// The whole file.
    #[derive(Debug, Clone, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct RobotFile {
        /// `[robot]`
        pub robot: RobotSection,
        /// `[kinematics]`
        pub kinematics: Kinematics,
        /// `[limits]`
        pub limits: Limits,
        /// `[[link]]`, one per joint, in order.
        pub link: Vec<Link>,
        /// `[friction]`
        pub friction: Friction,
        /// `[[capsule]]`, exactly four.
        pub capsule: Vec<Capsule>,
        /// `[collision]`
        pub collision: Collision,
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
        pub a_m: [f64; 7],
        /// d_i \[m\]
        pub d_m: [f64; 7],
        /// alpha_{i-1} \[rad\]
        pub alpha_rad: [f64; 7],
        /// theta_i = q_i + theta_offset_i \[rad\]
        pub theta_offset_rad: [f64; 7],
        /// Fixed transform frame 7 → flange.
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

    /// `[limits]`
    #[derive(Debug, Clone, Deserialize, Serialize)]
    #[serde(deny_unknown_fields)]
    pub struct Limits {
        /// \[rad\]
        pub q_min_rad: [f64; 7],
        /// \[rad\]
        pub q_max_rad: [f64; 7],
        /// [rad/s]
        pub dq_max_radps: [f64; 7],
        /// [rad/s²]
        pub ddq_max_radps2: [f64; 7],
        /// [rad/s³]
        pub dddq_max_radps3: [f64; 7],
        /// [N·m]
        pub tau_max_nm: [f64; 7],
        /// [N·m/s]
        pub dtau_max_nmps: [f64; 7],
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
        pub phi1_nm: [f64; 7],
        /// [s/rad]
        pub phi2_sprad: [f64; 7],
        /// [rad/s]
        pub phi3_radps: [f64; 7],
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

/// Fixed part of one Craig transform: `RotX(alpha) TransX(a) RotZ(theta) TransZ(d)`.
#[derive(Debug, Clone, Copy)]
pub struct DhJoint {
    /// RotX(alpha_{i-1}).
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

/// Joint-space limits, joints 1..7.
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

/// Sigmoid friction parameters of Gaz et al. (2019), joints 1..7.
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

/// A point rigidly attached to a frame: `frame` is 0..7 (Craig frames) or [`FLANGE`].
#[derive(Debug, Clone, Copy)]
pub struct Attachment {
    /// Frame index (0 = base, 1..7 = links, 8 = flange).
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
#[derive(Debug, Clone)]
pub struct RobotModel {
    /// Human-readable name.
    pub name: String,
    /// Gravity magnitude along −z0 [m/s²].
    pub gravity: f64,
    /// Workspace radius r_ws \[m\]: maximum horizontal reach from the base z axis.
    pub reach: f64,
    /// Craig transforms of joints 1..7.
    pub joints: [DhJoint; N_JOINTS],
    /// Fixed transform frame 7 → flange: rotation.
    pub flange_rot: Mat3,
    /// Fixed transform frame 7 → flange: origin of the flange in frame 7 \[m\].
    pub flange_origin: Vec3,
    /// Link inertial parameters, links 1..7.
    pub links: [LinkInertia; N_JOINTS],
    /// Joint limits.
    pub limits: Limits,
    /// Friction parameters.
    pub friction: FrictionParams,
    /// The four safety capsules.
    pub capsules: [RobotCapsule; N_ROBOT_CAPSULES],
    /// Capsule index pairs (0-based) that must not overlap.
    pub self_collision_pairs: Vec<(usize, usize)>,
    /// Table top height in the base frame \[m\].
    pub table_z: f64,
    /// Capsules (0-based) that must stay above the table.
    pub table_capsules: Vec<usize>,
    /// The file spec the model was built from (written into result manifests).
    pub spec: spec::RobotFile,
}

impl RobotModel {
    /// Loads and validates a robot file.
    pub fn from_file(path: &Path) -> Result<Self> {
        let file: spec::RobotFile = read_toml(path)?;
        Self::from_spec(path, file)
    }

    /// Parses and validates robot TOML text; `path` is used in messages only.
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

    /// Validates a parsed file and precomputes the model.
    pub fn from_spec(path: &Path, s: spec::RobotFile) -> Result<Self> {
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
        let k = &s.kinematics;
        finite("kinematics.a_m", &k.a_m)?;
        finite("kinematics.d_m", &k.d_m)?;
        finite("kinematics.alpha_rad", &k.alpha_rad)?;
        finite("kinematics.theta_offset_rad", &k.theta_offset_rad)?;
        finite("kinematics.flange", &[k.flange.a_m, k.flange.d_m, k.flange.alpha_rad, k.flange.theta_rad])?;

        let l = &s.limits;
        for (key, v) in [("limits.q_min_rad", &l.q_min_rad), ("limits.q_max_rad", &l.q_max_rad)] {
            finite(key, v)?;
        }
        for i in 0..N_JOINTS {
            if l.q_min_rad[i] >= l.q_max_rad[i] {
                return Err(bad(
                    format!("limits.q_min_rad[{i}]"),
                    format!(
                        "is {} but q_max_rad[{i}] is {}; allowed: q_min_rad < q_max_rad",
                        l.q_min_rad[i], l.q_max_rad[i]
                    ),
                ));
            }
        }
        for (key, v) in [
            ("limits.dq_max_radps", &l.dq_max_radps),
            ("limits.ddq_max_radps2", &l.ddq_max_radps2),
            ("limits.dddq_max_radps3", &l.dddq_max_radps3),
            ("limits.tau_max_nm", &l.tau_max_nm),
            ("limits.dtau_max_nmps", &l.dtau_max_nmps),
        ] {
            if let Some(i) = v.iter().position(|x| !(x.is_finite() && *x > 0.0)) {
                return Err(bad(format!("{key}[{i}]"), format!("is {}, allowed: a finite value > 0", v[i])));
            }
        }

        if s.link.len() != N_JOINTS {
            return Err(bad(
                "link".into(),
                format!("has {} entries, allowed: exactly {N_JOINTS} (one per joint)", s.link.len()),
            ));
        }
        let mut links = [LinkInertia {
            mass: 0.0,
            com: Vec3::zeros(),
            first_moment: Vec3::zeros(),
            inertia_com: Mat3::zeros(),
            inertia_origin: Mat3::zeros(),
        }; N_JOINTS];
        for (i, link) in s.link.iter().enumerate() {
            let key = format!("link[{i}]");
            if !(link.mass_kg.is_finite() && link.mass_kg > 0.0) {
                return Err(bad(
                    format!("{key}.mass_kg"),
                    format!("is {}, allowed: a finite mass > 0 kg", link.mass_kg),
                ));
            }
            finite(&format!("{key}.com_m"), &link.com_m)?;
            finite(&format!("{key}.inertia_com_kgm2"), &link.inertia_com_kgm2)?;
            let [ixx, ixy, ixz, iyy, iyz, izz] = link.inertia_com_kgm2;
            let inertia = Mat3::new(ixx, ixy, ixz, ixy, iyy, iyz, ixz, iyz, izz);
            check_inertia(&inertia).map_err(|m| bad(format!("{key}.inertia_com_kgm2"), m))?;
            let com = Vec3::from(link.com_m);
            links[i] = LinkInertia {
                mass: link.mass_kg,
                com,
                first_moment: com * link.mass_kg,
                inertia_com: inertia,
                inertia_origin: inertia + parallel_axis(&com) * link.mass_kg,
            };
        }

        let f = &s.friction;
        finite("friction.phi1_nm", &f.phi1_nm)?;
        finite("friction.phi3_radps", &f.phi3_radps)?;
        for (key, v) in [("friction.phi1_nm", &f.phi1_nm), ("friction.phi2_sprad", &f.phi2_sprad)] {
            if let Some(i) = v.iter().position(|x| !(x.is_finite() && *x >= 0.0)) {
                return Err(bad(
                    format!("{key}[{i}]"),
                    format!("is {}, allowed: a finite value >= 0 (friction must dissipate)", v[i]),
                ));
            }
        }
        let phi1 = JointVec::from(f.phi1_nm);
        let phi2 = JointVec::from(f.phi2_sprad);
        let phi3 = JointVec::from(f.phi3_radps);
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
                    frame: parse_frame(&a.frame).ok_or_else(|| {
                        bad(
                            format!("{key}.{which}.frame"),
                            format!("is \"{}\", allowed: \"frame0\" … \"frame7\" or \"flange\"", a.frame),
                        )
                    })?,
                    offset: Vec3::from(a.offset_m),
                })
            };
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

        let joints = std::array::from_fn(|i| DhJoint::new(k.a_m[i], k.d_m[i], k.alpha_rad[i], k.theta_offset_rad[i]));
        let fl = &k.flange;
        let flange = DhJoint::new(fl.a_m, fl.d_m, fl.alpha_rad, 0.0);
        let model = RobotModel {
            name: s.robot.name.clone(),
            gravity: s.robot.gravity_mps2,
            reach: s.robot.reach_m,
            joints,
            flange_rot: flange.rot_alpha * crate::math::rot_z(fl.theta_rad),
            flange_origin: flange.origin,
            links,
            limits: Limits {
                q_min: JointVec::from(l.q_min_rad),
                q_max: JointVec::from(l.q_max_rad),
                dq_max: JointVec::from(l.dq_max_radps),
                ddq_max: JointVec::from(l.ddq_max_radps2),
                dddq_max: JointVec::from(l.dddq_max_radps3),
                tau_max: JointVec::from(l.tau_max_nm),
                dtau_max: JointVec::from(l.dtau_max_nmps),
            },
            friction: FrictionParams { phi1, phi2, phi3, offset },
            capsules,
            self_collision_pairs: pairs,
            table_z: c.table_z_m,
            table_capsules,
            spec: s,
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
            let chain: f64 = self.joints[1..frame.min(N_JOINTS)].iter().map(|j| j.origin.norm()).sum();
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
        (0..N_JOINTS).all(|i| q[i] >= self.limits.q_min[i] && q[i] <= self.limits.q_max[i])
    }

    /// Whether every |tau_i| ≤ tau_max,i (eq. 7).
    pub fn within_torque_limits(&self, tau: &JointVec) -> bool {
        (0..N_JOINTS).all(|i| tau[i].abs() <= self.limits.tau_max[i])
    }
}

fn parse_frame(name: &str) -> Option<usize> {
    if name == "flange" {
        return Some(FLANGE);
    }
    let k: usize = name.strip_prefix("frame")?.parse().ok()?;
    (k <= N_JOINTS).then_some(k)
}

/// A physically valid inertia tensor about the COM is symmetric positive definite and its
/// principal moments satisfy the triangle inequalities.
fn check_inertia(i: &Mat3) -> std::result::Result<(), String> {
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
