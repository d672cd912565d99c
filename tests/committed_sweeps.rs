//! The committed `results/recorded/` (docs/src/humans.md), `results/pfl/` (docs/src/pfl.md)
//! and `results/robots/` (docs/src/robots.md): sampled runs of every point re-simulated from their experiment
//! files byte for byte, so the folders are what the committed code produces.
mod common;

use safezones::experiment::Experiment;

fn sweep(rel: &str) -> safezones::experiment::sweep::Sweep {
    match Experiment::load(&std::path::Path::new(common::ROOT).join(rel)).unwrap() {
        Experiment::Sweep(s) => s,
        Experiment::Single(_) => panic!("{rel} is a sweep"),
    }
}

/// Two runs of every point: the first task under approach 2k and the last under approach 2k + 1
/// (mod the approaches' count), so that every approach of the file is sampled at some point.
fn assert_points_reproduce(experiment: &str, folder: &str) {
    let s = sweep(experiment);
    assert!(!s.points.is_empty(), "{experiment}: no point");
    let n = s.points[0].plan.approaches.len();
    assert!(2 * s.points.len() >= n, "{experiment}: {n} approaches, too many to sample each at two runs a point");
    for (k, point) in s.points.iter().enumerate() {
        let committed = format!("{folder}/points/{k}/runs.csv");
        common::assert_reproduces(&point.plan, &committed, &[(0, (2 * k) % n), (99, (2 * k + 1) % n)]);
    }
}

#[test]
fn sampled_runs_of_every_recorded_scenario_reproduce_their_committed_rows() {
    assert_points_reproduce("experiments/recorded.toml", "results/recorded");
}

#[test]
fn sampled_runs_of_every_pfl_scenario_reproduce_their_committed_rows() {
    assert_points_reproduce("experiments/pfl.toml", "results/pfl");
}

/// results/robots (docs/src/robots.md): two runs of every arm, each in its cell.
#[test]
fn sampled_runs_of_every_robot_reproduce_their_committed_rows() {
    assert_points_reproduce("experiments/robots.toml", "results/robots");
}
