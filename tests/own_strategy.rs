//! The committed `results/own-strategy/` (docs/src/strategy-rust.md): written by
//! `examples/own_strategy.rs`, whose strategy lives outside the crate. Approaches 1–3 ran
//! exactly Table 2's tasks (their rows are results/table2's), and the example's strategy
//! reproduces its committed rows through the library.
mod common;

#[path = "../examples/own_strategy.rs"]
#[allow(dead_code)]
mod own_strategy;

use safezones::experiment::spec::ApproachSpec;
use safezones::experiment::Experiment;
use safezones::safety::Registry;

#[test]
fn approaches_1_to_3_ran_table_2s_tasks() {
    let own = common::read_rel("results/own-strategy/runs.csv");
    let without: String = own.lines().filter(|l| !l.contains(",speed,speed-time,")).map(|l| format!("{l}\n")).collect();
    assert_eq!(without, common::read_rel("results/table2/runs.csv"));
    assert_eq!(own.lines().filter(|l| l.contains(",speed,speed-time,")).count(), 100);
}

#[test]
fn the_examples_strategy_reproduces_its_committed_rows() {
    let registry = Registry::builtin().with(own_strategy::SPEED_TIME);
    let file = std::path::Path::new(common::ROOT).join("experiments/table2.toml");
    let Experiment::Single(mut plan) = Experiment::load_with(&file, &registry).unwrap() else {
        panic!("one experiment")
    };
    let mine = ApproachSpec::new("speed", "speed-time", toml::Table::new());
    plan.add_approach(mine, &registry).unwrap();
    common::assert_reproduces(&plan, "results/own-strategy/runs.csv", &[(0, 3), (57, 3), (99, 3)]);
}
