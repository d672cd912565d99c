//! The staged identification before the v_h contract (`results/identify-staged/`, kept as the
//! record of revision 7a2b11b; README "What was identified, from what") read back: each stage's
//! J is recomputed here from its points' runs and its protocol file, the flagged points are the
//! minima (per value of `per`), and each stage's points are those its `[sweep.from]` keeps of the
//! stage before. Its scenarios move the human faster than v_h, which this version refuses, so it
//! is not re-simulated (stage 4, tests/identify_contract.rs, is); a test says so.
mod common;
use common::ROOT;

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use safezones::experiment::spec::{ObjectiveSpec, SweepSpec};
use safezones::experiment::sweep::Grid;
use safezones::experiment::Experiment;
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

/// The pre-contract protocol cannot run on this version: its stage-1 grid holds humans faster
/// than v_h without a reason in their file, so loading it is refused naming the key (which is why
/// its results are a record, not regenerated).
#[test]
fn the_pre_contract_protocol_is_refused_by_the_v_h_contract() {
    for stage in ["stage1-screen", "stage1", "stage2", "stage3", "predictions", "families"] {
        let file = path(&format!("experiments/identify-staged/{stage}.toml"));
        let err = match Experiment::load(&file) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("{stage}: loads, though its humans are faster than v_h"),
        };
        assert!(err.contains("motion.exceeds_v_h") && err.contains("faster than the v_h the zones assume"), "{stage}: {err}");
    }
}
