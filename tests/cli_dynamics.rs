//! `safezones dynamics` reproduces the reference cases when run as a binary, and rejects bad CSV.
mod common;
use common::{bin, temp_dir};

fn header() -> String {
    ["q", "dq", "ddq"].iter().flat_map(|p| (1..=7).map(move |j| format!("{p}{j}"))).collect::<Vec<_>>().join(",")
}

#[test]
fn reproduces_reference_torques_and_flange_positions() {
    let cases = common::reference_cases();
    let dir = temp_dir("dyn-ok");
    let mut csv = header() + "\n";
    for c in &cases {
        let row: Vec<String> = c.q.iter().chain(&c.dq).chain(&c.ddq).map(|v| format!("{v:e}")).collect();
        csv += &(row.join(",") + "\n");
    }
    let input = dir.join("states.csv");
    std::fs::write(&input, csv).unwrap();
    let output = dir.join("out.csv");
    let status = bin()
        .args(["dynamics", "--robot", "robots/panda.toml", "--input"])
        .arg(&input)
        .arg("--output")
        .arg(&output)
        .status()
        .unwrap();
    assert!(status.success());
    let text = std::fs::read_to_string(&output).unwrap();
    let mut lines = text.lines();
    let expected_header: Vec<String> = ["tau", "g", "friction"]
        .iter()
        .flat_map(|p| (1..=7).map(move |j| format!("{p}{j}")))
        .chain(["flange_x", "flange_y", "flange_z"].map(String::from))
        .chain((1..=7).flat_map(|i| (1..=7).map(move |j| format!("m{i}_{j}"))))
        .collect();
    assert_eq!(lines.next().unwrap(), expected_header.join(","));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    assert_eq!(rows.len(), cases.len());
    for (row, c) in rows.iter().zip(&cases) {
        for j in 0..7 {
            assert!((row[j] - c.tau[j]).abs() < 1e-9, "case {}: tau{}", c.id, j + 1);
            assert!((row[7 + j] - c.g[j]).abs() < 1e-9, "case {}: g{}", c.id, j + 1);
            assert!((row[14 + j] - c.friction[j]).abs() < 1e-9, "case {}: friction{}", c.id, j + 1);
        }
        for k in 0..3 {
            assert!((row[21 + k] - c.flange_position[k]).abs() < 1e-9, "case {}: flange", c.id);
        }
    }
    // Without --output the same bytes go to stdout.
    let out = bin().args(["dynamics", "--input"]).arg(&input).output().unwrap();
    assert!(out.status.success());
    assert_eq!(String::from_utf8(out.stdout).unwrap(), text);
}

fn run_with(csv: &str, name: &str) -> (i32, String) {
    let dir = temp_dir(name);
    let input = dir.join("states.csv");
    std::fs::write(&input, csv).unwrap();
    let out = bin().args(["dynamics", "--input"]).arg(&input).output().unwrap();
    (out.status.code().unwrap(), String::from_utf8(out.stderr).unwrap())
}

#[test]
fn bad_input_is_a_clear_error_with_the_line() {
    let zeros = vec!["0"; 21].join(",");
    let (code, err) = run_with(&(header().replace("dq4,", "") + "\n" + &zeros[2..] + "\n"), "dyn-missing");
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("states.csv") && err.contains("missing column `dq4`"), "{err}");

    let (code, err) = run_with(&(header() + "\n" + &zeros + "\n" + &zeros[2..] + "\n"), "dyn-count");
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("line 3"), "{err}");

    let bad = zeros.replacen("0", "abc", 1);
    let (code, err) = run_with(&(header() + "\n" + &zeros + "\n" + &zeros + "\n" + &bad + "\n"), "dyn-nan");
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("line 4") && err.contains("`q1`") && err.contains("abc"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}
