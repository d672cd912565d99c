//! `safezones robot new`: the robot files it writes are complete (they load and validate), the
//! shipped arms it wrote are what it writes now, and on the two arms made by hand it agrees with
//! the hand-made files where the rules coincide (what differs is named and explained).
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use safezones::robot::new::{new_robot, NewRobot};
use safezones::robot::{forward_kinematics, RobotModel};

const ROOT: &str = env!("CARGO_MANIFEST_DIR");
const ERD: &str = "robots/example-robot-data";

/// `robot new` on `urdf` as if writing `robots/<out>`: the text, and the model it loads as.
fn new(urdf: &str, out: &str, flange: Option<&str>, lock: &[(&str, f64)], name: Option<&str>) -> (String, RobotModel) {
    let out = Path::new(ROOT).join("robots").join(out);
    let opts = NewRobot {
        urdf: Path::new(ROOT).join(ERD).join(urdf),
        out: out.clone(),
        flange: flange.map(String::from),
        lock: lock.iter().map(|(j, v)| (j.to_string(), *v)).collect::<BTreeMap<_, _>>(),
        name: name.map(String::from),
        ..NewRobot::default()
    };
    let (text, _) = new_robot(&opts).unwrap();
    let model = RobotModel::from_toml_str(&out, &text).unwrap();
    (text, model)
}

fn committed(file: &str) -> (PathBuf, String, RobotModel) {
    let path = Path::new(ROOT).join("robots").join(file);
    let text = std::fs::read_to_string(&path).unwrap();
    let model = RobotModel::from_file(&path).unwrap();
    (path, text, model)
}

/// The four arms shipped from `robot new` (docs/src/robots.md) are what it writes, byte for
/// byte (docs/src/robots.md gives the commands): a rule change shows here.
#[test]
fn the_shipped_robot_new_arms_are_what_it_writes() {
    let cases: [(&str, &str, &[(&str, f64)], &str); 4] = [
        ("ur_description/urdf/ur10_robot.urdf", "ur10.toml", &[], "Universal Robots UR10"),
        ("ur_description/urdf/ur3_robot.urdf", "ur3.toml", &[], "Universal Robots UR3 (its URDF's limits)"),
        ("kinova_description/robots/kinova.urdf", "kinova-j2s6s200.toml", &[], "Kinova JACO2 j2s6s200"),
        ("z1_description/urdf/z1.urdf", "z1.toml", &[("jointGripper", 0.0)], "Unitree Z1 (gripper locked)"),
    ];
    std::thread::scope(|s| {
        for (urdf, out, lock, name) in cases {
            s.spawn(move || {
                let (text, model) = new(urdf, out, None, lock, Some(name));
                let (_, want, _) = committed(out);
                assert_eq!(text, want, "robots/{out} is not what `robot new` writes");
                assert_eq!(model.dof(), 6, "{out}");
            });
        }
    });
}

/// A continuous joint has one turn (the Kinova's joints 1, 4 and 6).
#[test]
fn the_kinovas_continuous_joints_have_one_turn() {
    let (_, _, m) = committed("kinova-j2s6s200.toml");
    let pi = std::f64::consts::PI;
    for j in [0, 3, 5] {
        assert_eq!((m.limits.q_min[j], m.limits.q_max[j]), (-pi, pi), "joint {}", j + 1);
    }
    assert!(m.limits.q_min[1] > 0.8, "joint 2 keeps its URDF range");
}

/// On the UR5 (flange tool0, as robots/ur5.toml) `robot new` gives the hand-made file's chain,
/// limits, capsules (frames, radii, offsets), pairs and table. What differs: the base is the
/// URDF's root `world` (its fixed joint to base_link is the identity, so the frames are the
/// same), the wrist capsule also lists ee_link (a 1 cm box inside it, the radius unchanged),
/// ddq_max is derived where the hand-made file has a choice, and the reach is the flange's
/// farthest (0.95 m) where the hand-made file has the maker's 850 mm.
#[test]
fn on_the_ur5_it_agrees_with_the_hand_made_file() {
    let (_, generated) = new("ur_description/urdf/ur5_robot.urdf", "ur5.toml", Some("tool0"), &[], None);
    let (_, _, hand) = committed("ur5.toml");
    same_chain_and_limits(&generated, &hand);
    for (g, h) in generated.capsules.iter().zip(&hand.capsules) {
        assert_eq!(
            (g.a.frame, g.b.frame, g.radius, g.a.offset, g.b.offset),
            (h.a.frame, h.b.frame, h.radius, h.a.offset, h.b.offset)
        );
    }
    let encloses = |m: &RobotModel| m.spec.capsule.iter().map(|c| c.encloses.clone()).collect::<Vec<_>>();
    let (mut g, h) = (encloses(&generated), encloses(&hand));
    assert_eq!(g[3].pop().as_deref(), Some("ee_link"));
    assert_eq!(g, h);
    assert_eq!(generated.self_collision_pairs, hand.self_collision_pairs);
    assert_eq!((generated.table_z, &generated.table_capsules), (hand.table_z, &hand.table_capsules));
    assert_eq!((generated.reach, hand.reach), (0.95, 0.85));
}

/// On the xArm7 (flange link7): the same chain, limits and capsule frames; the base capsule
/// holds link_base and link1 where the hand-made one also holds link2 (the shoulder housing the
/// rule gives to the upper arm, whose capsule starts at frame 2), so those two radii differ.
#[test]
fn on_the_xarm7_it_agrees_with_the_hand_made_file_but_for_link2() {
    let (_, generated) = new("xarm_description/urdf/xarm7.urdf", "xarm7.toml", Some("link7"), &[], None);
    let (_, _, hand) = committed("xarm7.toml");
    same_chain_and_limits(&generated, &hand);
    for (g, h) in generated.capsules.iter().zip(&hand.capsules) {
        assert_eq!((g.a.frame, g.b.frame), (h.a.frame, h.b.frame), "{}", h.name);
    }
    let encloses = |m: &RobotModel| m.spec.capsule.iter().map(|c| c.encloses.clone()).collect::<Vec<_>>();
    let (g, h) = (encloses(&generated), encloses(&hand));
    assert_eq!(g[0], ["link_base", "link1"]);
    assert_eq!(h[0], ["link_base", "link1", "link2"]);
    assert_eq!(g[1], ["link2", "link3"]);
    assert_eq!((&g[2..], &h[1]), (&h[2..], &vec!["link3".to_string()]));
    for k in [2, 3] {
        assert_eq!(generated.capsules[k].radius, hand.capsules[k].radius, "{}", hand.capsules[k].name);
    }
    assert_eq!(generated.self_collision_pairs, hand.self_collision_pairs);
}

fn same_chain_and_limits(g: &RobotModel, h: &RobotModel) {
    assert_eq!(g.dof(), h.dof());
    let n = g.dof();
    let l = |m: &RobotModel| [m.limits.q_min, m.limits.q_max, m.limits.dq_max, m.limits.tau_max];
    assert_eq!(l(g), l(h));
    for q in safezones::robot::capsule_fit::configurations(h, 20, 7) {
        let (a, b) = (forward_kinematics(g, &q), forward_kinematics(h, &q));
        for k in (0..=n).chain([safezones::robot::FLANGE]) {
            assert!((a.pos[k] - b.pos[k]).norm() < 1e-12 && (a.rot[k] - b.rot[k]).norm() < 1e-12, "frame {k}");
        }
    }
    for j in 0..n {
        assert!((g.links[j].mass - h.links[j].mass).abs() < 1e-12, "link {j}");
    }
}

/// The command writes a file `validate` accepts, refuses to overwrite one, and names the URDF's
/// own element when a joint must be locked (the Z1's gripper, without --lock).
#[test]
fn the_command_writes_a_valid_file_and_refuses_what_it_cannot() {
    let dir = std::env::temp_dir().join(format!("safezones-robot-new-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("ur10.toml");
    let bin = || std::process::Command::new(env!("CARGO_BIN_EXE_safezones"));
    let urdf = Path::new(ROOT).join(ERD).join("ur_description/urdf/ur10_robot.urdf");
    let run = |extra: &[&str]| {
        bin().args(["robot", "new", "--urdf"]).arg(&urdf).arg("--out").arg(&out).args(extra).output().unwrap()
    };
    let first = run(&[]);
    assert!(first.status.success(), "{}", String::from_utf8_lossy(&first.stderr));
    RobotModel::from_file(&out).unwrap();
    let again = run(&[]);
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(!again.status.success() && err.contains("--out") && err.contains("--force"), "{err}");
    let z1 = Path::new(ROOT).join(ERD).join("z1_description/urdf/z1.urdf");
    let o = bin()
        .args(["robot", "new", "--force", "--urdf"])
        .arg(&z1)
        .arg("--out")
        .arg(dir.join("z1.toml"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    // Without the lock the longest chain runs through the gripper: seven joints, the flange
    // the gripper's moving jaw; with --flange link06 the gripper is refused naming its joint.
    assert!(o.status.success(), "{err}");
    assert!(RobotModel::from_file(&dir.join("z1.toml")).unwrap().dof() == 7);
    let o = bin()
        .args(["robot", "new", "--force", "--flange", "link06", "--urdf"])
        .arg(&z1)
        .arg("--out")
        .arg(dir.join("z1.toml"))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success() && err.contains("joint \"jointGripper\"") && err.contains("--lock jointGripper=VALUE"),
        "{err}"
    );
}
