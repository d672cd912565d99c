//! Bad robot files fail with a message naming the file, the key and what is allowed.

use std::path::Path;

use safezones::robot::RobotModel;
use safezones::Vec3;

const PANDA: &str = include_str!("../robots/panda.toml");

fn load(text: &str) -> Result<RobotModel, String> {
    RobotModel::from_toml_str(Path::new("robots/broken.toml"), text).map_err(|e| e.to_string())
}

#[test]
fn shipped_panda_loads() {
    let m = RobotModel::from_file(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/robots/panda.toml"))).unwrap();
    assert_eq!(m.capsules.len(), 4);
    assert_eq!(m.links[0].mass, 4.970684);
}

#[test]
fn unknown_key_is_rejected() {
    let text = PANDA.replace("gravity_mps2 = 9.80665", "gravity_mps2 = 9.80665\ngravity_direction = 1");
    let err = load(&text).unwrap_err();
    assert!(err.contains("robots/broken.toml"), "{err}");
    assert!(err.contains("gravity_direction"), "{err}");
    assert!(err.contains("unknown field"), "{err}");
    assert!(err.contains("line"), "names the line: {err}");
}

#[test]
fn negative_mass_is_rejected() {
    let text = PANDA.replacen("mass_kg = 0.646926", "mass_kg = -0.646926", 1);
    let err = load(&text).unwrap_err();
    assert!(err.contains("robots/broken.toml"), "{err}");
    assert!(err.contains("link[1].mass_kg"), "{err}");
    assert!(err.contains("> 0"), "says what is allowed: {err}");
}

#[test]
fn inverted_position_limits_are_rejected() {
    let text = PANDA.replace("q_min_rad        = [-2.8973, -1.7628", "q_min_rad        = [-2.8973, 1.7628");
    let err = load(&text).unwrap_err();
    assert!(err.contains("robots/broken.toml"), "{err}");
    assert!(err.contains("limits.q_min_rad[1]"), "{err}");
    assert!(err.contains("q_min_rad < q_max_rad"), "{err}");
}

#[test]
fn non_physical_inertia_is_rejected() {
    // Izz far above Ixx + Iyy violates the triangle inequality.
    let text = PANDA.replace(
        "[0.001964, 0.000109, -0.001158, 0.004354, 0.000341, 0.005433]",
        "[0.001964, 0.000109, -0.001158, 0.004354, 0.000341, 0.05433]",
    );
    let err = load(&text).unwrap_err();
    assert!(err.contains("link[5].inertia_com_kgm2") && err.contains("triangle"), "{err}");
    let text = PANDA.replace("[0.012516, -0.000428", "[-0.012516, -0.000428");
    let err = load(&text).unwrap_err();
    assert!(err.contains("link[6].inertia_com_kgm2") && err.contains("positive definite"), "{err}");
}

#[test]
fn wrong_array_length_and_bad_frame_are_rejected() {
    let err = load(
        &PANDA.replace("tau_max_nm       = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]", "tau_max_nm = [87.0, 12.0]"),
    )
    .unwrap_err();
    assert!(err.contains("limits.tau_max_nm") && err.contains("2 entries, allowed: one per joint (7)"), "{err}");
    let err = load(&PANDA.replacen("frame = \"frame4\"", "frame = \"frame9\"", 1)).unwrap_err();
    assert!(err.contains("capsule[1].b.frame") && err.contains("flange"), "{err}");
    let err = load(&PANDA.replace("radius_m = 0.060", "radius_m = -0.06")).unwrap_err();
    assert!(err.contains("capsule[2].radius_m"), "{err}");
}

/// Joint counts: a DH chain of 1..=7 joints loads, with every per-joint list as long as a_m;
/// none or more than seven joints are refused naming the key.
#[test]
fn dh_chains_of_one_to_seven_joints_and_no_others() {
    let err = load(&PANDA.replace(
        "a_m              = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088]",
        "a_m = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0]",
    ))
    .unwrap_err();
    assert!(err.contains("kinematics.d_m") && err.contains("one per joint (6, as a_m)"), "{err}");
    let err = load(&PANDA.replace(
        "a_m              = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088]",
        "a_m = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088, 0.0]",
    ))
    .unwrap_err();
    assert!(err.contains("kinematics.a_m") && err.contains("allowed: 1..=7"), "{err}");
}

const TWO_JOINTS: &str = r#"<?xml version="1.0"?>
<robot name="two">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0 0 0.1"/><mass value="2"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.01"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.1 0 0"/><mass value="1"/>
    <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" velocity="2" effort="40"/></joint>
  <joint name="j2" type="JOINT2"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.2" rpy="1.5707963267948966 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1.5" velocity="3" effort="20"/></joint>
  <joint name="tipj" type="fixed"><parent link="l2"/><child link="tip"/><origin xyz="0.3 0 0"/></joint>
</robot>
"#;

const TWO_JOINTS_TOML: &str = r#"
[robot]
name = "two"
gravity_mps2 = 9.81
reach_m = 0.5

[urdf]
file = "two.urdf"
base_link = "base"
flange_link = "tip"

[limits]
ddq_max_radps2 = [10.0, 10.0]
dddq_max_radps3 = [1000.0, 1000.0]
dtau_max_nmps = [1000.0, 1000.0]

[friction]
phi1_nm = [0.0, 0.0]
phi2_sprad = [0.0, 0.0]
phi3_radps = [0.0, 0.0]

[[capsule]]
name = "a"
radius_m = 0.05
a = { frame = "frame0", offset_m = [0.0, 0.0, 0.0] }
b = { frame = "frame1", offset_m = [0.0, 0.0, 0.0] }
[[capsule]]
name = "b"
radius_m = 0.05
a = { frame = "frame1", offset_m = [0.0, 0.0, 0.0] }
b = { frame = "frame2", offset_m = [0.0, 0.0, 0.0] }
[[capsule]]
name = "c"
radius_m = 0.05
a = { frame = "frame2", offset_m = [0.0, 0.0, 0.0] }
b = { frame = "flange", offset_m = [0.0, 0.0, 0.0] }
encloses = ["l2"]
[[capsule]]
name = "d"
radius_m = 0.04
a = { frame = "flange", offset_m = [0.0, 0.0, 0.0] }
b = { frame = "flange", offset_m = [0.0, 0.0, 0.05] }

[collision]
self_collision_pairs = [[1, 3]]
table_z_m = 0.0
table_capsules = [3]
"#;

/// A URDF robot in a folder of its own: `urdf` with joint 2 of type `joint2`, and the TOML.
fn urdf_robot(name: &str, joint2: &str, toml: &str) -> Result<RobotModel, String> {
    let dir = std::env::temp_dir().join(format!("safezones-urdf-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("two.urdf"), TWO_JOINTS.replace("JOINT2", joint2)).unwrap();
    std::fs::write(dir.join("two.toml"), toml).unwrap();
    RobotModel::from_file(&dir.join("two.toml")).map_err(|e| e.to_string())
}

/// A URDF chain: the joint count, the URDF's limits as used (recorded in the spec), fixed joints
/// folded into the flange, and an axis other than z turned onto the frame's z.
#[test]
fn a_urdf_chain_loads_with_its_limits_and_folded_fixed_joints() {
    let m = urdf_robot("ok", "revolute", TWO_JOINTS_TOML).unwrap();
    assert_eq!(m.dof(), 2);
    assert_eq!(&m.limits.tau_max.as_slice()[..2], &[40.0, 20.0]);
    assert_eq!(&m.limits.q_min.as_slice()[..2], &[-2.0, -1.0]);
    assert_eq!(m.spec.limits.dq_max_radps, None, "the spec as written");
    assert_eq!(m.manifest_spec().limits.dq_max_radps, Some(vec![2.0, 3.0]));
    // The inert tail: no mass, pinned at zero.
    assert!(m.links[2..].iter().all(|l| l.mass == 0.0));
    assert_eq!(m.limits.q_max[6], 0.0);
    // At q = 0 the tip is 0.3 m along l2's x from joint 2 at z = 0.5.
    let p = safezones::robot::forward_kinematics(&m, &safezones::JointVec::zeros()).flange_position();
    assert!((p - safezones::Vec3::new(0.3, 0.0, 0.5)).norm() < 1e-15, "{p}");
    // Joint 2 turns about y of its joint frame, which the rpy (x by 90°) turns onto the base's z:
    // frame 2's z is that axis.
    let poses = safezones::robot::forward_kinematics(&m, &safezones::JointVec::zeros());
    let axis = poses.rot[2].column(2).into_owned();
    assert!((axis - safezones::Vec3::new(0.0, 0.0, 1.0)).norm() < 1e-15, "{axis}");
}

#[test]
fn bad_urdf_chains_are_refused_naming_the_key() {
    let err = urdf_robot("prismatic", "prismatic", TWO_JOINTS_TOML).unwrap_err();
    assert!(
        err.contains("two.toml") && err.contains("joint \"j2\"") && err.contains("revolute, continuous or fixed"),
        "{err}"
    );
    let err =
        urdf_robot("flange", "revolute", &TWO_JOINTS_TOML.replace("flange_link = \"tip\"", "flange_link = \"hand\""))
            .unwrap_err();
    assert!(err.contains("urdf.flange_link") && err.contains("not a link of the URDF"), "{err}");
    let err = urdf_robot("missing", "revolute", &TWO_JOINTS_TOML.replace("two.urdf", "none.urdf")).unwrap_err();
    assert!(err.contains("urdf.file") && err.contains("none.urdf"), "{err}");
    let err = urdf_robot(
        "override",
        "revolute",
        &TWO_JOINTS_TOML.replace("[limits]\n", "[limits]\ntau_max_nm = [30.0, 10.0]\n"),
    )
    .unwrap_err();
    assert!(err.contains("limits.override_source") && err.contains("missing"), "{err}");
    let m = urdf_robot(
        "override-ok",
        "revolute",
        &TWO_JOINTS_TOML
            .replace("[limits]\n", "[limits]\ntau_max_nm = [30.0, 10.0]\noverride_source = \"a datasheet\"\n"),
    )
    .unwrap();
    assert_eq!(&m.limits.tau_max.as_slice()[..2], &[30.0, 10.0]);
    let err =
        urdf_robot("encloses", "revolute", &TWO_JOINTS_TOML.replace("encloses = [\"l2\"]", "encloses = [\"l9\"]"))
            .unwrap_err();
    assert!(err.contains("capsule[2].encloses") && err.contains("\"l9\""), "{err}");
    let err = urdf_robot("frame", "revolute", &TWO_JOINTS_TOML.replace("frame = \"frame2\"", "frame = \"frame3\""))
        .unwrap_err();
    assert!(err.contains("frame3") && err.contains("\"frame2\" or \"flange\""), "{err}");
}

/// The shipped URDF arms load with their joint counts and the URDFs' torque and speed limits.
#[test]
fn the_shipped_urdf_arms_load() {
    let root = env!("CARGO_MANIFEST_DIR");
    let ur5 = RobotModel::from_file(&Path::new(root).join("robots/ur5.toml")).unwrap();
    assert_eq!(ur5.dof(), 6);
    assert_eq!(&ur5.limits.tau_max.as_slice()[..6], &[150.0, 150.0, 150.0, 28.0, 28.0, 28.0]);
    assert_eq!(&ur5.limits.dq_max.as_slice()[..6], &[3.15, 3.15, 3.15, 3.2, 3.2, 3.2]);
    let xarm = RobotModel::from_file(&Path::new(root).join("robots/xarm7.toml")).unwrap();
    assert_eq!(xarm.dof(), 7);
    assert_eq!(xarm.limits.tau_max.as_slice(), &[50.0, 50.0, 30.0, 30.0, 30.0, 20.0, 20.0]);
}

/// A URDF robot from any URDF text and robot-file text, in a folder of its own.
fn urdf_text_robot(name: &str, urdf: &str, toml: &str) -> Result<RobotModel, String> {
    let dir = std::env::temp_dir().join(format!("safezones-urdf-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("two.urdf"), urdf).unwrap();
    std::fs::write(dir.join("two.toml"), toml).unwrap();
    RobotModel::from_file(&dir.join("two.toml")).map_err(|e| e.to_string())
}

/// The two-joint URDF with a finger on l2: a revolute joint `jf` off the chain carrying 0.5 kg
/// 0.1 m along its x; `extra` is put inside the finger joint (a `<mimic>`, say).
fn with_finger(extra: &str) -> String {
    TWO_JOINTS.replace("JOINT2", "revolute").replace(
        "</robot>",
        &format!(
            r#"  <link name="finger"><inertial><origin xyz="0.1 0 0"/><mass value="0.5"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial></link>
  <joint name="jf" type="revolute"><parent link="l2"/><child link="finger"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="1" effort="2"/>{extra}</joint>
</robot>"#
        ),
    )
}

/// A continuous joint has one turn (±π), not ±∞ refused under a key nobody wrote (the Kinova
/// j2s6s200's joints 1, 4 and 6 were refused so).
#[test]
fn a_continuous_joint_gets_one_turn() {
    let m = urdf_robot("continuous", "continuous", TWO_JOINTS_TOML).unwrap();
    let pi = std::f64::consts::PI;
    assert_eq!((m.limits.q_min[1], m.limits.q_max[1]), (-pi, pi));
    assert_eq!(m.manifest_spec().limits.q_max_rad, Some(vec![2.0, pi]));
}

/// A bad value the URDF supplied is reported at the URDF joint's <limit>, not at a robot-file
/// key the user never wrote; one the robot file gives is reported at its key.
#[test]
fn a_bad_urdf_limit_names_the_urdf_joint() {
    let urdf =
        TWO_JOINTS.replace("JOINT2", "revolute").replace("velocity=\"3\" effort=\"20\"", "velocity=\"3\" effort=\"0\"");
    let err = urdf_text_robot("effort", &urdf, TWO_JOINTS_TOML).unwrap_err();
    assert!(err.contains("joint \"j2\"") && err.contains("<limit effort>") && err.contains("> 0"), "{err}");
    assert!(!err.contains("limits.tau_max_nm["), "{err}");
    let urdf =
        TWO_JOINTS.replace("JOINT2", "revolute").replace("lower=\"-1\" upper=\"1.5\"", "lower=\"1.5\" upper=\"-1\"");
    let err = urdf_text_robot("lower", &urdf, TWO_JOINTS_TOML).unwrap_err();
    assert!(err.contains("joint \"j2\"") && err.contains("<limit lower>"), "{err}");
    let toml = TWO_JOINTS_TOML
        .replace("[limits]\n", "[limits]\ntau_max_nm = [30.0, -1.0]\noverride_source = \"a datasheet\"\n");
    let err = urdf_robot("effort-file", "revolute", &toml).unwrap_err();
    assert!(err.contains("limits.tau_max_nm[1]") && !err.contains("<limit"), "{err}");
}

/// A moving joint off the chain (the Unitree Z1's jointGripper) is refused naming it and how
/// to lock it; locked, it is folded into its parent link at its value, its mass kept.
#[test]
fn a_joint_off_the_chain_is_locked_with_its_mass() {
    let urdf = with_finger("");
    let err = urdf_text_robot("finger", &urdf, TWO_JOINTS_TOML).unwrap_err();
    assert!(err.contains("joint \"jf\"") && err.contains("lock = { jf = value }"), "{err}");
    let locked = |name: &str, value: f64| {
        let toml = TWO_JOINTS_TOML
            .replace("flange_link = \"tip\"", &format!("flange_link = \"tip\"\nlock = {{ jf = {value} }}"));
        urdf_text_robot(name, &urdf, &toml).unwrap()
    };
    let (at0, at1) = (locked("finger-0", 0.0), locked("finger-1", 1.0));
    let plain = urdf_robot("plain", "revolute", TWO_JOINTS_TOML).unwrap();
    assert_eq!(at0.dof(), 2);
    assert!((at0.links[1].mass - 1.5).abs() < 1e-15, "{}", at0.links[1].mass);
    // Link 2's first moment gains the finger's: 0.5 kg at 0.3 m along l2's x plus 0.1 m along
    // the finger's x, turned by the locked value about its z (compared by norm, which the
    // frame's axes do not change).
    let m_c = |m: &RobotModel| m.links[1].first_moment;
    let f0 = m_c(&at0) - m_c(&plain);
    let f1 = m_c(&at1) - m_c(&plain);
    assert!((f0.norm() - 0.5 * 0.4).abs() < 1e-12, "{f0}");
    let expected = 0.5 * (Vec3::new(0.3, 0.0, 0.0) + 0.1 * Vec3::new(1f64.cos(), 1f64.sin(), 0.0)).norm();
    assert!((f1.norm() - expected).abs() < 1e-12, "{f1} vs {expected}");
    // Out of range, or no such joint: refused at the lock key.
    let toml = TWO_JOINTS_TOML.replace("flange_link = \"tip\"", "flange_link = \"tip\"\nlock = { jf = 2.0 }");
    let err = urdf_text_robot("finger-range", &urdf, &toml).unwrap_err();
    assert!(err.contains("urdf.lock.jf") && err.contains("[-1, 1]"), "{err}");
    let toml = TWO_JOINTS_TOML.replace("flange_link = \"tip\"", "flange_link = \"tip\"\nlock = { jx = 0.0 }");
    let err = urdf_text_robot("finger-none", &urdf, &toml).unwrap_err();
    assert!(err.contains("urdf.lock.jx") && err.contains("jf"), "{err}");
}

/// A joint on the chain can be locked too: the chain loses it, the flange moves with its value.
#[test]
fn a_joint_on_the_chain_is_locked_at_its_value() {
    let toml = TWO_JOINTS_TOML.replace("flange_link = \"tip\"", "flange_link = \"tip\"\nlock = { j2 = 0.5 }");
    // One joint left: the per-joint arrays shrink.
    let toml = toml
        .replace("[10.0, 10.0]", "[10.0]")
        .replace("[1000.0, 1000.0]", "[1000.0]")
        .replace("[0.0, 0.0]\n", "[0.0]\n")
        .replace("frame = \"frame2\"", "frame = \"frame1\"")
        .replace("[0.0, 0.0]\nphi2", "[0.0]\nphi2")
        .replace("reach_m = 0.5", "reach_m = 0.3");
    let m = urdf_robot("lock-chain", "revolute", &toml).unwrap();
    assert_eq!(m.dof(), 1);
    assert!((m.links[0].mass - 3.0).abs() < 1e-15);
    // The tip, 0.3 m along l2's x, turned by 0.5 rad about joint 2's axis (y of its joint
    // frame, which the rpy turns onto the base's z).
    let p = safezones::robot::forward_kinematics(&m, &safezones::JointVec::zeros()).flange_position();
    let expected = safezones::Vec3::new(0.3 * 0.5f64.cos(), 0.3 * 0.5f64.sin(), 0.5);
    assert!((p - expected).norm() < 1e-15, "{p} vs {expected}");
}

/// A mimic joint is refused naming it unless locked (it loaded as an independent joint).
#[test]
fn a_mimic_joint_is_refused_unless_locked() {
    let urdf = with_finger(r#"<mimic joint="j2" multiplier="1"/>"#);
    let err = urdf_text_robot("mimic", &urdf, TWO_JOINTS_TOML).unwrap_err();
    assert!(err.contains("joint \"jf\"") && err.contains("mimics joint \"j2\"") && err.contains("lock"), "{err}");
    let toml = TWO_JOINTS_TOML.replace("flange_link = \"tip\"", "flange_link = \"tip\"\nlock = { jf = 0.0 }");
    assert_eq!(urdf_text_robot("mimic-locked", &urdf, &toml).unwrap().dof(), 2);
}
