//! The paper's comparison on every shipped robot (experiments/robots.toml, a sweep over the
//! robot file): the Panda's point is Table 2, the URDF arms' points run on their own tasks
//! with their own joint counts, gains and limits.
mod common;
use common::{bin, temp_dir};

fn column<'a>(header: &[&str], row: &'a [&'a str], name: &str) -> &'a str {
    row[header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no column {name}"))]
}

#[test]
fn every_robot_runs_the_comparison_and_the_pandas_point_is_table_2() {
    let out = temp_dir("robots");
    let status = bin()
        .args(["run", "experiments/robots.toml", "--simulations", "2", "--force", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    // Point 0, the Panda: approaches (1)-(3) are Table 2's rows to the byte.
    let table2 = std::fs::read_to_string("results/table2/runs.csv").unwrap();
    let panda = std::fs::read_to_string(out.join("points/0/runs.csv")).unwrap();
    assert_eq!(panda.lines().next(), table2.lines().next());
    let of_paper: Vec<&str> =
        panda.lines().skip(1).filter(|l| ["1", "2", "3"].contains(&l.split(',').nth(1).unwrap())).collect();
    assert_eq!(of_paper.len(), 6);
    for line in of_paper {
        assert!(table2.lines().any(|t| t == line), "not a row of results/table2: {line}");
    }
    for (point, joints, file) in [
        (1, 6, "ur5.toml"),
        (2, 7, "xarm7.toml"),
        (3, 6, "ur10.toml"),
        (4, 6, "ur3.toml"),
        (5, 6, "kinova-j2s6s200.toml"),
        (6, 6, "z1.toml"),
    ] {
        let dir = out.join(format!("points/{point}"));
        let text = std::fs::read_to_string(dir.join("runs.csv")).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
        assert_eq!(rows.len(), 10, "{file}");
        for row in &rows {
            let status = column(&header, row, "status");
            assert!(status == "ok" || status == "fault", "{file}: {status}");
            // No torque column for a joint the robot does not have.
            if joints < 7 {
                assert_eq!(column(&header, row, "tau_stop_max_nm_7"), "", "{file}");
            }
        }
        assert!(rows.iter().any(|r| !column(&header, r, "tau_stop_max_nm_1").is_empty()), "{file}: no stop");
        // The manifest records this robot's joint count: its gains and the URDF's limits.
        let manifest: toml::Value =
            toml::from_str(&std::fs::read_to_string(dir.join("manifest.toml")).unwrap()).unwrap();
        let gains = manifest["experiment"]["controller"]["kp_per_s2"].as_array().unwrap();
        assert_eq!(gains.len(), joints, "{file}");
        let tau_max = manifest["robot"]["limits"]["tau_max_nm"].as_array().unwrap();
        assert_eq!(tau_max.len(), joints, "{file}");
        assert!(manifest["experiment"]["experiment"]["robot"].as_str().unwrap().ends_with(file));
    }
}

/// `trace.csv` has one column per joint the robot has (it had seven whatever the robot).
#[test]
fn a_trace_has_the_robots_joint_count() {
    let out = temp_dir("robots-trace");
    let status = bin()
        .args(["trace", "experiments/robots.toml", "--point", "1", "--sim", "0", "--approach", "2", "--out"])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let text = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    for prefix in ["q_rad_", "qd_rad_", "dq_radps_", "tau_nm_"] {
        let joints: Vec<&&str> = header.iter().filter(|h| h.starts_with(prefix)).collect();
        assert_eq!(joints.len(), 6, "the UR5 has six joints: {joints:?}");
    }
    let width = header.len();
    assert!(text.lines().skip(1).all(|l| l.split(',').count() == width));
}

/// A robot whose joints cannot move as far as the task rule asks (one joint to its velocity
/// limit per segment) is refused before the batch, naming `task.segment_time_s`, the joint and
/// a segment time that works; at that time its tasks are found. (The Unitree Z1 aborted after
/// four runs: "no valid waypoint 1 in 100000 attempts".)
#[test]
fn a_task_rule_the_arm_cannot_follow_is_refused_with_a_segment_time_that_works() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = temp_dir("robots-task-rule");
    std::fs::create_dir_all(&dir).unwrap();
    // The UR5 with its elbow (joint 3) limited to ±1 rad: 2 rad less 10 % margins = 1.8 rad,
    // where the rule would move it 3.15 x 2 / 1.875 = 3.36 rad.
    let ur5 = std::fs::read_to_string(root.join("robots/ur5.toml")).unwrap();
    let urdf = root.join("robots/example-robot-data/ur_description/urdf/ur5_robot.urdf");
    let two_pi = 2.0 * std::f64::consts::PI;
    let limited = ur5
        .replace(
            "file = \"example-robot-data/ur_description/urdf/ur5_robot.urdf\"",
            &format!("file = {:?}", urdf.to_str().unwrap()),
        )
        .replace(
            "[limits]                                                             # [C]\n",
            &format!(
                "[limits]\nq_min_rad = [-{two_pi}, -{two_pi}, -1.0, -{two_pi}, -{two_pi}, -{two_pi}]\n\
                 q_max_rad = [{two_pi}, {two_pi}, 1.0, {two_pi}, {two_pi}, {two_pi}]\noverride_source = \"a test\"\n"
            ),
        );
    assert_ne!(limited, ur5);
    std::fs::write(dir.join("elbow.toml"), limited).unwrap();
    let experiment = |segment: f64| {
        // Table 2's set-up as experiments/robots.toml has it, without its sweep over robots.
        let text = std::fs::read_to_string(root.join("experiments/robots.toml")).unwrap();
        let text = text[..text.find("[sweep]").unwrap()]
            .replace(
                "robot = \"../robots/panda.toml\"",
                &format!("robot = {:?}", dir.join("elbow.toml").to_str().unwrap()),
            )
            .replace("human = \"../humans/", &format!("human = \"{}/humans/", root.display()))
            .replace("segment_time_s = 2.0", &format!("segment_time_s = {segment}"));
        let path = dir.join(format!("t{segment}.toml"));
        std::fs::write(&path, text).unwrap();
        path
    };
    let out = bin().arg("validate").arg(experiment(2.0)).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(err.contains("task.segment_time_s") && err.contains("joint 3") && err.contains("elbow.toml"), "{err}");
    // The longest segment time every joint fits: 1.875 x 1.8 / 3.15 = 1.071 s.
    assert!(err.contains("segment_time_s <= 1.071 s"), "{err}");
    let out = bin()
        .args(["run", "--simulations", "2", "--force", "--out"])
        .arg(dir.join("out"))
        .arg(experiment(1.071))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// `experiment.cell_drawn_for_reach_m` scales the human's cell to the robot's reach: corners,
/// offset, lap and start times by reach / drawn-for (the manifest records the path walked); at
/// the Panda's own reach nothing changes, to the bit.
#[test]
fn the_cell_scales_to_the_robots_reach() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let dir = temp_dir("robots-cell");
    std::fs::create_dir_all(&dir).unwrap();
    let base = std::fs::read_to_string(root.join("experiments/robots.toml")).unwrap();
    // Table 2's set-up without the sweep and without the file's own cell scaling.
    let base: String = base[..base.find("[sweep]").unwrap()]
        .lines()
        .filter(|l| !l.starts_with("cell_drawn_for_reach_m"))
        .map(|l| format!("{l}\n"))
        .collect();
    let manifest = |robot: &str, drawn_for: Option<f64>| -> toml::Value {
        let mut text = base
            .replace("robot = \"../robots/panda.toml\"", &format!("robot = \"{}/robots/{robot}\"", root.display()))
            .replace("human = \"../humans/", &format!("human = \"{}/humans/", root.display()));
        if let Some(r) = drawn_for {
            text = text.replace("timeout_s = 120.0", &format!("timeout_s = 120.0\ncell_drawn_for_reach_m = {r}"));
        }
        let path = dir.join("e.toml");
        std::fs::write(&path, text).unwrap();
        toml::from_str(&safezones::experiment::Plan::load(&path).unwrap().manifest()).unwrap()
    };
    let motion = |m: &toml::Value| m["human"]["motion"].clone();
    let corners = |m: &toml::Value| -> Vec<f64> {
        motion(m)["corners_m"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|c| c.as_array().unwrap().clone())
            .map(|x| x.as_float().unwrap())
            .collect()
    };
    let lap = |m: &toml::Value| motion(m)["lap_time_s"].as_float().unwrap();
    // The Panda (reach 0.855 m): the cell as drawn, to the bit.
    let (panda, panda_scaled) = (manifest("panda.toml", None), manifest("panda.toml", Some(0.855)));
    assert_eq!(motion(&panda), motion(&panda_scaled));
    // The UR5 (0.85 m) in a cell drawn for an arm of 0.425 m: twice the size, twice the lap.
    let (ur5, ur5_scaled) = (manifest("ur5.toml", None), manifest("ur5.toml", Some(0.425)));
    let (a, b) = (corners(&ur5), corners(&ur5_scaled));
    assert!(a.iter().zip(&b).all(|(x, y)| *y == 2.0 * x) && !a.is_empty(), "{a:?} {b:?}");
    assert_eq!(lap(&ur5_scaled), 2.0 * lap(&ur5));
    assert_eq!(motion(&ur5_scaled)["speed_mps"], motion(&ur5)["speed_mps"]);
    assert_eq!(ur5_scaled["experiment"]["experiment"]["cell_drawn_for_reach_m"].as_float(), Some(0.425));
    // Drawn for 1.7 m: half the size, the lap as long, the walk at half the speed, its turns
    // still bounded by the drawn speed.
    let small = manifest("ur5.toml", Some(1.7));
    let c = corners(&small);
    assert!(a.iter().zip(&c).all(|(x, y)| *y == 0.5 * x), "{a:?} {c:?}");
    assert_eq!(lap(&small), lap(&ur5));
    let speed = |m: &toml::Value| motion(m)["speed_mps"].as_float().unwrap();
    assert_eq!(speed(&small), 0.5 * speed(&ur5));
    assert_eq!(motion(&small)["point_speed_max_mps"].as_float(), Some(speed(&ur5)));
}
