//! Stage 4 of the identification (`results/identify-contract/`, docs/src/identification.md)
//! read back: each stage's J is recomputed from its points' runs and its protocol file and
//! the flagged points are its minima (per value of `per`); each stage runs the points its
//! `[sweep.from]` keeps; every combination the v_h contract filtered out has a human faster than
//! v_h or a turn that cannot keep within it, and every point kept obeys it; the default human and
//! supervisor (Table 2's) carry the joint variant's choice; sampled runs of every stage reproduce
//! their committed rows.
mod common;
use common::ROOT;

use std::path::{Path, PathBuf};

use common::identification::Protocol;
use safezones::experiment::sweep::Grid;
use safezones::experiment::{Experiment, Plan};

/// The stages in the order they ran, each with the stage its `[sweep.from]` reads.
const STAGES: [(&str, Option<&str>); 5] = [
    ("stage1-screen", None),
    ("stage1", Some("stage1-screen")),
    ("stage2", Some("stage1")),
    ("stage3", Some("stage2")),
    ("joint-receding", Some("stage1")),
];

fn path(rel: &str) -> PathBuf {
    Path::new(ROOT).join(rel)
}

const STAGE4: Protocol = Protocol("identify-contract");

fn grid(stage: &str) -> Grid {
    STAGE4.grid(stage)
}

fn objective_csv(stage: &str) -> Vec<(Option<f64>, bool)> {
    STAGE4.objective_csv(stage)
}

#[test]
fn every_stage_flags_the_minimum_of_its_objective_recomputed_from_its_runs() {
    for (stage, _) in STAGES {
        STAGE4.assert_flags_the_minima(stage);
    }
}

#[test]
fn each_stage_runs_the_points_its_from_keeps_of_the_stage_it_reads() {
    for (stage, before) in STAGES {
        let Some(before) = before else { continue };
        STAGE4.assert_runs_what_its_from_keeps(stage, before);
        assert!(grid(stage).skipped.is_empty(), "{stage}: every point kept from {before} keeps the contract");
    }
}

/// The hard filter: the screen's skipped combinations are exactly those whose human breaks the
/// contract (a turn that cannot keep within v_h), and every point kept obeys it.
#[test]
fn the_contract_filtered_out_exactly_the_humans_that_break_it() {
    let Experiment::Sweep(s) = Experiment::load(&path("experiments/identify-contract/stage1-screen.toml")).unwrap()
    else {
        panic!("the screen is a sweep")
    };
    let g = grid("stage1-screen");
    let values =
        |k: &[safezones::experiment::sweep::SkippedPoint]| k.iter().map(|k| k.values.clone()).collect::<Vec<_>>();
    assert_eq!(values(&s.skipped), values(&g.skipped), "the committed manifest lists what the protocol file skips");
    assert_eq!(s.points.len() + s.skipped.len(), 7 * 3 * 2 * 3 * 7, "the grid's product");
    assert!(!s.skipped.is_empty());
    for k in &s.skipped {
        assert!(k.reason.contains("motion.turn") || k.reason.contains("motion.exceeds_v_h"), "{}", k.reason);
        assert!(k.values[0].to_string().contains("reaching"), "only reaching arms cannot turn within v_h: {k:?}");
    }
    for p in &s.points {
        let r = &p.plan.human_speed;
        assert!(!r.faster_than_v_h && r.fastest_point_mps <= 1.6 * 1.001, "point {}: {r:?}", p.index);
    }
}

/// The chosen point of `stage` (its objective.csv's one flagged row) as its plan.
fn chosen(stage: &str) -> Plan {
    let Experiment::Sweep(sweep) =
        Experiment::load(&path(&format!("experiments/identify-contract/{stage}.toml"))).unwrap()
    else {
        panic!("{stage} is a sweep")
    };
    let rows = objective_csv(stage);
    let chosen: Vec<usize> = rows.iter().enumerate().filter(|(_, r)| r.1).map(|(k, _)| k).collect();
    assert_eq!(chosen.len(), 1, "{stage}: one choice");
    sweep.points.into_iter().nth(chosen[0]).unwrap().plan
}

/// Stage 4's joint variant chose the exposure and the rule that stage 5 started from (kept as
/// humans/operator-p95-stage4.toml); stage 5's choice is the default: Table 2's human moves as its
/// chosen point's does and Table 2's supervisor is that point's (its 0.15 s dwell).
#[test]
fn the_default_human_and_supervisor_carry_the_identifications_choice() {
    let stage4 = chosen("joint-receding");
    let kept = Plan::load(&path("experiments/table2.toml")).unwrap();
    let kept_human = safezones::human::HumanModel::from_file(&path("humans/operator-p95-stage4.toml")).unwrap();
    let stage5 = chosen("stage5");
    let table2 = kept;
    assert_eq!(table2.human_file, path("experiments/../humans/operator-p95.toml"));
    for i in 0..3000 {
        let t = i as f64 * 0.01;
        assert_eq!(kept_human.state_at(t), stage4.human.state_at(t), "t = {t}: stage 4's choice is kept");
        assert_eq!(
            table2.human.state_at(t),
            stage5.human.state_at(t),
            "t = {t}: the default human is stage 5's choice"
        );
    }
    assert_eq!(table2.spec.supervisor, stage5.spec.supervisor, "Table 2's supervisor is the chosen point's");
    assert_eq!(table2.spec.supervisor.restart_dwell_s, 0.15);
    let fastest = table2.human_speed.fastest_point_mps;
    assert!(fastest <= 1.6 * 1.005 && !table2.human_speed.faster_than_v_h, "the default human obeys v_h: {fastest}");
    // Stage 4's predictions ran its chosen rule over the stage-1 set.
    let Experiment::Sweep(pred) = Experiment::load(&path("experiments/identify-contract/predictions.toml")).unwrap()
    else {
        panic!("the predictions are a sweep")
    };
    assert_eq!(pred.base.supervisor, stage4.spec.supervisor);
    assert_eq!(pred.points.len(), objective_csv("stage1").iter().filter(|r| r.0.is_some_and(|j| j <= 2.0)).count());
}

#[test]
fn sampled_runs_of_every_stage_are_reproduced_byte_for_byte_from_the_protocol() {
    let mut checked = 0;
    for stage in STAGES.iter().map(|s| s.0).chain(["predictions"]) {
        let Experiment::Sweep(s) =
            Experiment::load(&path(&format!("experiments/identify-contract/{stage}.toml"))).unwrap()
        else {
            panic!("{stage} is a sweep")
        };
        for k in [0, s.points.len() - 1] {
            let plan = &s.points[k].plan;
            let last = plan.spec.experiment.simulations - 1;
            let pairs: Vec<(usize, usize)> =
                [0, 3, last].iter().flat_map(|&i| (0..plan.approaches.len()).map(move |a| (i, a))).collect();
            let committed = format!("results/identify-contract/{stage}/points/{k}/runs.csv");
            checked += common::assert_reproduces(plan, &committed, &pairs).len();
        }
    }
    assert!(checked >= 40, "{checked} runs checked");
}
