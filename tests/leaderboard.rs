//! The committed `results/leaderboard/` (docs/src/leaderboard.md): sampled runs of its scenarios
//! re-simulated from experiments/leaderboard.toml byte for byte, and leaderboard.md what its
//! points' runs.csv give.
mod common;

use safezones::experiment::Experiment;
use safezones::report::csv::read_runs;
use safezones::report::leaderboard::{leaderboard_markdown, ranking, Scenario};

fn path(rel: &str) -> std::path::PathBuf {
    std::path::Path::new(common::ROOT).join(rel)
}

#[test]
fn sampled_runs_of_every_scenario_reproduce_their_committed_rows() {
    let Experiment::Sweep(s) = Experiment::load(&path("experiments/leaderboard.toml")).unwrap() else {
        panic!("the leaderboard is a sweep")
    };
    for k in 0..s.points.len() {
        let committed = format!("results/leaderboard/points/{k}/runs.csv");
        common::assert_reproduces(&s.points[k].plan, &committed, &[(0, 0), (99, 3 + k % 3)]);
    }
}

#[test]
fn the_committed_leaderboard_is_what_its_runs_give() {
    let grid: toml::Table = toml::from_str(&common::read_rel("results/leaderboard/manifest.toml")).unwrap();
    let points = grid["grid"]["point"].as_array().unwrap();
    let rows: Vec<_> = (0..points.len())
        .map(|k| read_runs(&path(&format!("results/leaderboard/points/{k}/runs.csv")), false).unwrap())
        .collect();
    let scenarios: Vec<Scenario> = points
        .iter()
        .zip(&rows)
        .map(|(p, r)| Scenario { label: p["values"][0].as_str().unwrap().to_string(), rows: r })
        .collect();
    // The experiment's approaches in its order (every built-in strategy: the test fails if one
    // is missing from the committed runs).
    let order = safezones::report::csv::approach_order(&rows[0]);
    let registry = safezones::safety::Registry::builtin();
    let strategies: Vec<&str> = rows[0].iter().map(|r| r.strategy.as_str()).collect();
    for entry in registry.entries() {
        assert!(strategies.contains(&entry.name), "{} is not on the committed leaderboard", entry.name);
    }
    let gate = safezones::report::manifest_gate(&path("results/leaderboard")).unwrap();
    let md =
        leaderboard_markdown("leaderboard: leaderboard", &ranking(&scenarios, &order, gate), &scenarios, &order, gate);
    assert_eq!(md, common::read_rel("results/leaderboard/leaderboard.md"));
}

/// A strategy of one's own joins a sweep through the library: Experiment::add_approach puts it
/// into every point and into the sweep's manifest, so the reports (sweep.csv, leaderboard.md)
/// rank it with the others.
#[test]
fn an_approach_added_in_code_joins_every_point_and_the_leaderboard() {
    use safezones::experiment::spec::ApproachSpec;
    use safezones::experiment::{run_experiment, RunOptions};
    let registry = safezones::safety::Registry::builtin();
    let dir = common::temp_dir("leaderboard-add");
    let text = common::edit(&common::edit(&common::smoke_text(), "simulations = 4", "simulations = 2"), "waypoints = 5 ", "waypoints = 2 ")
        + &format!(
            "\n[sweep]\n[[sweep.axis]]\nkey = \"experiment.human\"\nvalues = [\"{r}/humans/operator-p95-literal.toml\", \"{r}/humans/suite/crossing.toml\"]\n",
            r = common::ROOT
        );
    let file = dir.join("board.toml");
    std::fs::write(&file, text).unwrap();
    let mut experiment = Experiment::load_with(&file, &registry).unwrap();
    let params: toml::Table = toml::from_str("stop_time_s = 0.3").unwrap();
    experiment.add_approach(ApproachSpec::new("mine", "fixed-time", params), &registry).unwrap();
    let out = dir.join("out");
    let finished = run_experiment(&experiment, &RunOptions::new(&out)).unwrap();
    assert_eq!(finished.timing.runs(), 2 * 2 * 4, "two points, two tasks, four approaches");
    for k in 0..2 {
        assert!(common::read(&out.join(format!("points/{k}/runs.csv"))).contains(",mine,fixed-time,"));
    }
    assert!(common::read(&out.join("leaderboard.md")).contains("| mine (fixed-time) |"));
    assert!(common::read(&out.join("sweep.csv")).contains(",mine,fixed-time,"));
}
