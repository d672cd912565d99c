//! The staged identification (`results/identify-staged/`, README "What was identified, from
//! what") read back: each stage's J is recomputed here from its points' runs and its protocol
//! file, the flagged points are the minima (per value of `per`), each stage's points are those
//! its `[sweep.from]` keeps of the stage before, and the default human and supervisor (Table 2's)
//! carry the chosen exposure and release rule.
mod common;
use common::ROOT;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use safezones::experiment::spec::{ObjectiveSpec, SweepSpec};
use safezones::experiment::sweep::Grid;
use safezones::experiment::Experiment;
use safezones::experiment::Plan;
use safezones::report::csv::{read_runs, RunRow};
use safezones::sim::RunStatus;

const STAGES: [&str; 4] = ["stage1-screen", "stage1", "stage2", "stage3"];

fn path(rel: &str) -> PathBuf {
    Path::new(ROOT).join(rel)
}

fn protocol(stage: &str) -> SweepSpec {
    let text = std::fs::read_to_string(path(&format!("experiments/identify-staged/{stage}.toml"))).unwrap();
    let file: toml::Table = text.parse().unwrap();
    file["sweep"].clone().try_into().unwrap()
}

fn grid(stage: &str) -> Grid {
    let text = std::fs::read_to_string(path(&format!("results/identify-staged/{stage}/manifest.toml"))).unwrap();
    let mut manifest: toml::Table = text.parse().unwrap();
    manifest.remove("grid").expect("a sweep's manifest").try_into().unwrap()
}

/// objective.csv as (J, chosen) per point, read with a CSV reader (values may be quoted tables).
fn objective_csv(stage: &str) -> Vec<(Option<f64>, bool)> {
    let mut r = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .from_path(path(&format!("results/identify-staged/{stage}/objective.csv")))
        .unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let at = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (point, j, chosen) = (at("point"), at("j"), at("chosen"));
    r.records()
        .enumerate()
        .map(|(k, rec)| {
            let rec = rec.unwrap();
            assert_eq!(rec[point].parse::<usize>().unwrap(), k, "{stage}: rows in point order");
            (rec[j].parse().ok(), &rec[chosen] == "true")
        })
        .collect()
}

/// J of one point recomputed from its runs: None where a run a term is taken over timed out or
/// diverged; a faulted run counts in no term.
fn j_of(o: &ObjectiveSpec, runs: &[RunRow]) -> Option<f64> {
    let of = |approach: &Option<String>, sims: &Option<[usize; 2]>| -> Vec<&RunRow> {
        let a = approach.as_deref().unwrap_or(&o.approach);
        runs.iter()
            .filter(|r| r.approach == a && sims.is_none_or(|[lo, hi]| (lo..=hi).contains(&r.sim)))
            .filter(|r| r.status != RunStatus::Fault)
            .collect()
    };
    let mut j = 0.0;
    let mut finished = true;
    for t in &o.mean {
        let rs = of(&t.approach, &t.sims);
        finished &= !rs.is_empty() && rs.iter().all(|r| r.status == RunStatus::Ok);
        let mean = rs.iter().map(|r| r.get(t.metric).unwrap_or(f64::NAN)).sum::<f64>() / rs.len() as f64;
        j += ((mean - t.target) / t.scale).powi(2);
    }
    for t in &o.share_not {
        let rs = of(&t.approach, &t.sims);
        finished &= !rs.is_empty() && rs.iter().all(|r| r.status == RunStatus::Ok);
        let off = rs.iter().filter(|r| r.get(t.metric) != Some(t.value)).count() as f64 / rs.len() as f64;
        j += (off / t.scale).powi(2);
    }
    for t in &o.share {
        let rs = of(&t.approach, &t.sims);
        finished &= !rs.is_empty() && rs.iter().all(|r| r.status == RunStatus::Ok);
        let on = rs.iter().filter(|r| r.get(t.metric) == Some(t.value)).count() as f64 / rs.len() as f64;
        j += ((on - t.target) / t.scale).powi(2);
    }
    finished.then_some(j)
}

#[test]
fn every_stage_flags_the_minimum_of_its_objective_recomputed_from_its_runs() {
    for stage in STAGES {
        let spec = protocol(stage);
        let o = spec.objective.expect("every stage has an objective");
        let g = grid(stage);
        let rows = objective_csv(stage);
        assert_eq!(rows.len(), g.point.len(), "{stage}: one row per point");
        let keys: Vec<&str> = g.axis.iter().map(|a| a.key.as_str()).collect();
        let per = o.per.as_deref().map(|p| keys.iter().position(|k| *k == p).unwrap());
        // Minimum J per group (the whole grid without `per`), ties to the lowest point.
        let mut best: HashMap<String, (f64, usize)> = HashMap::new();
        for (p, (j_file, _)) in g.point.iter().zip(&rows) {
            let runs = read_runs(&path(&format!("results/identify-staged/{stage}/points/{}/runs.csv", p.index)), false)
                .unwrap();
            let j = j_of(&o, &runs);
            match (j, j_file) {
                (Some(j), Some(f)) => {
                    assert!((j - f).abs() <= 1e-9 * j.max(1.0), "{stage} point {}: {j} vs {f}", p.index)
                }
                (None, None) => {}
                _ => panic!("{stage} point {}: J {j:?} recomputed, {j_file:?} in objective.csv", p.index),
            }
            let group = per.map_or(String::new(), |k| p.values[k].to_string());
            if let Some(j) = j {
                let e = best.entry(group).or_insert((j, p.index));
                if j < e.0 {
                    *e = (j, p.index);
                }
            }
        }
        let mut expected: Vec<usize> = best.values().map(|b| b.1).collect();
        expected.sort();
        let flagged: Vec<usize> = rows.iter().enumerate().filter(|(_, r)| r.1).map(|(k, _)| k).collect();
        assert_eq!(flagged, expected, "{stage}: objective.csv flags the minima");
    }
}

#[test]
fn each_stage_runs_the_points_its_from_keeps_of_the_stage_before() {
    for pair in STAGES.windows(2) {
        let (before, stage) = (pair[0], pair[1]);
        let from = protocol(stage).from.expect("every later stage starts from the one before");
        assert_eq!(from.folder, format!("../../results/identify-staged/{before}"));
        let (g0, rows) = (grid(before), objective_csv(before));
        let kept: Vec<&Vec<toml::Value>> = g0
            .point
            .iter()
            .zip(&rows)
            .filter(|(_, (j, chosen))| match from.max_j {
                Some(m) => j.is_some_and(|j| j <= m),
                None => *chosen,
            })
            .map(|(p, _)| &p.values)
            .collect();
        let g = grid(stage);
        let n0 = g0.axis.len();
        assert_eq!(
            g.axis[..n0].iter().map(|a| &a.key).collect::<Vec<_>>(),
            g0.axis.iter().map(|a| &a.key).collect::<Vec<_>>()
        );
        let own = g.point.len() / kept.len();
        assert_eq!(g.point.len(), kept.len() * own, "{stage}");
        for (i, p) in g.point.iter().enumerate() {
            assert_eq!(&p.values[..n0], &kept[i / own][..], "{stage} point {i}: the kept points, slowest");
        }
    }
}

#[test]
fn the_default_human_and_supervisor_carry_the_chosen_exposure_and_release_rule() {
    // Stage 3's points carry stage 2's chosen exposure (its [sweep.from]); the chosen release rule
    // is stage 3's flagged point of the default family, named in the protocol.
    let Experiment::Sweep(s3) = Experiment::load(&path("experiments/identify-staged/stage3.toml")).unwrap() else {
        panic!("stage 3 is a sweep")
    };
    let table2 = Plan::load(&path("experiments/table2.toml")).unwrap();
    assert_eq!(table2.human_file, path("experiments/../humans/operator-p95.toml"));
    let chosen = &s3.points[0].plan.human;
    for i in 0..3000 {
        let t = i as f64 * 0.01;
        assert_eq!(table2.human.state_at(t), chosen.state_at(t), "t = {t}: the default human is stage 2's choice");
    }
    let rows = objective_csv("stage3");
    // The default family, as the criterion written in stage3.toml picked it, is the rule of the
    // predictions (experiments/identify-staged/predictions.toml).
    let Experiment::Sweep(pred) = Experiment::load(&path("experiments/identify-staged/predictions.toml")).unwrap()
    else {
        panic!("the predictions are a sweep over the stage-1 set")
    };
    let family = pred.base.supervisor.restart;
    assert_eq!(pred.base.supervisor, table2.spec.supervisor, "the predictions run Table 2's supervisor");
    let point = s3
        .points
        .iter()
        .zip(&rows)
        .find(|(p, (_, chosen))| *chosen && p.plan.spec.supervisor.restart == family)
        .map(|(p, _)| p)
        .expect("the default family has a chosen point");
    let (a, b) = (&table2.spec.supervisor, &point.plan.spec.supervisor);
    assert_eq!(
        (a.restart, a.restart_hold_s, a.restart_dwell_s, a.restart_horizon_s),
        (b.restart, b.restart_hold_s, b.restart_dwell_s, b.restart_horizon_s),
        "Table 2's release rule is stage 3's choice"
    );
    assert_eq!(a, b, "and the rest of its supervisor is the protocol's");
}

#[test]
fn sampled_runs_of_every_stage_are_reproduced_byte_for_byte_from_the_protocol() {
    // The committed stages must stay what the committed code produces: for each stage (and the
    // predictions), the first and the last point, a few simulations of each approach (the
    // pinned Table 1 task where the stage has one) re-simulated from the protocol file.
    use rayon::prelude::*;
    let stages = STAGES.iter().copied().chain(["predictions", "families"]);
    let mut checked = 0;
    for stage in stages {
        let Experiment::Sweep(s) =
            Experiment::load(&path(&format!("experiments/identify-staged/{stage}.toml"))).unwrap()
        else {
            panic!("{stage} is a sweep")
        };
        let last = s.points.len() - 1;
        for k in [0, last] {
            let plan = &s.points[k].plan;
            let committed =
                read_runs(&path(&format!("results/identify-staged/{stage}/points/{k}/runs.csv")), false).unwrap();
            let sims: Vec<usize> = [0, 3, plan.spec.experiment.simulations - 1].into_iter().collect();
            let pairs: Vec<(usize, usize)> =
                sims.iter().flat_map(|&i| (0..plan.approaches.len()).map(move |a| (i, a))).collect();
            let rows: Vec<(String, String)> = pairs
                .par_iter()
                .map(|&(sim, a)| {
                    let fresh = safezones::experiment::run_one(plan, sim, a).unwrap().row;
                    let old =
                        committed.iter().find(|r| r.sim == sim && r.approach == fresh.approach).unwrap().to_line();
                    let fresh = fresh.to_line();
                    (fresh, old)
                })
                .collect();
            for (fresh, old) in rows {
                assert_eq!(fresh, old, "{stage} point {k}");
                checked += 1;
            }
        }
    }
    assert!(checked >= 40, "{checked} runs checked");
}
