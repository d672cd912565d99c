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
    for (point, joints, file) in [(1, 6, "ur5.toml"), (2, 7, "xarm7.toml")] {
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
