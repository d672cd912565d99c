//! A robot read from a URDF has Pinocchio's dynamics: `safezones dynamics --robot <file>` on the
//! UR5 and the xArm7 gives the torques, gravity torques, mass matrix and flange position that
//! Pinocchio computes on the same URDF (tests/reference/pinocchio-*.json, written by
//! tools/pinocchio-reference.py), to 1e-9 of each quantity's largest entry at that state.
mod common;
use common::{bin, temp_dir};

use serde_json::Value;

fn numbers(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(numbers).collect(),
        Value::Number(x) => vec![x.as_f64().unwrap()],
        other => panic!("not a number: {other}"),
    }
}

fn agrees_with_pinocchio(robot: &str, reference: &str, joints: usize) {
    let text = std::fs::read_to_string(reference).unwrap();
    let record: Value = serde_json::from_str(&text).unwrap();
    let states = record["states"].as_array().unwrap();
    assert!(states.len() >= 40, "{reference}: {} states", states.len());
    assert_eq!(record["joints"].as_array().unwrap().len(), joints);
    let header: Vec<String> =
        ["q", "dq", "ddq"].iter().flat_map(|p| (1..=joints).map(move |j| format!("{p}{j}"))).collect();
    let mut csv = header.join(",") + "\n";
    for s in states {
        let row: Vec<String> =
            ["q", "dq", "ddq"].iter().flat_map(|k| numbers(&s[k])).map(|v| format!("{v:e}")).collect();
        csv += &(row.join(",") + "\n");
    }
    // One folder per robot: the tests run in parallel, and five arms have six joints.
    let stem = std::path::Path::new(robot).file_stem().unwrap().to_string_lossy().to_string();
    let dir = temp_dir(&format!("pin-{stem}"));
    let input = dir.join("states.csv");
    std::fs::write(&input, csv).unwrap();
    let out = bin().args(["dynamics", "--robot", robot, "--input"]).arg(&input).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    let names: Vec<&str> = lines.next().unwrap().split(',').collect();
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), states.len());
    let column =
        |row: &[f64], name: &str| row[names.iter().position(|n| *n == name).unwrap_or_else(|| panic!("{name}"))];
    let mut worst = 0.0_f64;
    for (k, (s, row)) in states.iter().zip(&rows).enumerate() {
        let ours = |prefix: &str| -> Vec<f64> { (1..=joints).map(|j| column(row, &format!("{prefix}{j}"))).collect() };
        let mass: Vec<f64> = (1..=joints)
            .flat_map(|i| (1..=joints).map(move |j| (i, j)))
            .map(|(i, j)| column(row, &format!("m{i}_{j}")))
            .collect();
        let flange = ["flange_x", "flange_y", "flange_z"].map(|n| column(row, n)).to_vec();
        for (what, mine, theirs) in [
            ("tau", ours("tau"), numbers(&s["tau"])),
            ("g", ours("g"), numbers(&s["g"])),
            ("mass matrix", mass, numbers(&s["mass_matrix"])),
            ("flange", flange, numbers(&s["flange"])),
        ] {
            assert_eq!(mine.len(), theirs.len(), "{what}");
            let scale = theirs.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
            if scale == 0.0 {
                assert!(mine.iter().all(|v| *v == 0.0), "state {k}: {what} {mine:?}");
                continue;
            }
            for (j, (a, b)) in mine.iter().zip(&theirs).enumerate() {
                let error = (a - b).abs() / scale;
                worst = worst.max(error);
                assert!(error <= 1e-9, "{robot} state {k}: {what}[{j}] = {a:e}, Pinocchio {b:e}");
            }
        }
    }
    // The agreement is that of two double-precision computations, far inside the bound.
    assert!(worst < 1e-12, "{robot}: worst relative difference {worst:e}");
}

#[test]
fn the_ur5_has_pinocchios_dynamics() {
    agrees_with_pinocchio("robots/ur5.toml", "tests/reference/pinocchio-ur5.json", 6);
}

#[test]
fn the_xarm7_has_pinocchios_dynamics() {
    agrees_with_pinocchio("robots/xarm7.toml", "tests/reference/pinocchio-xarm7.json", 7);
}

/// The four arms `safezones robot new` wrote (issue 48), each against Pinocchio on its own URDF:
/// the Kinova's continuous joints (Pinocchio's cos/sin pairs, given here as angles), the Z1 with
/// its gripper joint locked at 0 (Pinocchio's reduced model).
#[test]
fn the_ur10_has_pinocchios_dynamics() {
    agrees_with_pinocchio("robots/ur10.toml", "tests/reference/pinocchio-ur10.json", 6);
}

#[test]
fn the_ur3_has_pinocchios_dynamics() {
    agrees_with_pinocchio("robots/ur3.toml", "tests/reference/pinocchio-ur3.json", 6);
}

#[test]
fn the_kinova_j2s6s200_has_pinocchios_dynamics() {
    agrees_with_pinocchio("robots/kinova-j2s6s200.toml", "tests/reference/pinocchio-kinova-j2s6s200.json", 6);
}

#[test]
fn the_z1_with_its_gripper_locked_has_pinocchios_dynamics() {
    agrees_with_pinocchio("robots/z1.toml", "tests/reference/pinocchio-z1.json", 6);
}
