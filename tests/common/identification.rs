//! A staged identification read back from its committed files, written out here independently
//! of the library's objective: its protocol files, each stage's grid and objective.csv, J
//! recomputed from a point's runs, the flagged minima and the points a `[sweep.from]` keeps.
use std::collections::HashMap;
use std::path::{Path, PathBuf};

use safezones::experiment::spec::{ObjectiveSpec, SweepSpec};
use safezones::experiment::sweep::Grid;
use safezones::report::csv::{read_runs, RunRow};
use safezones::sim::RunStatus;

use super::ROOT;

/// One protocol: its files under `experiments/NAME/`, its results under `results/NAME/`.
pub struct Protocol(pub &'static str);

impl Protocol {
    fn path(&self, rel: &str) -> PathBuf {
        Path::new(ROOT).join(rel)
    }

    /// The `[sweep]` table of `experiments/NAME/STAGE.toml`.
    pub fn spec(&self, stage: &str) -> SweepSpec {
        let text = super::read(&self.path(&format!("experiments/{}/{stage}.toml", self.0)));
        let file: toml::Table = text.parse().unwrap();
        file["sweep"].clone().try_into().unwrap()
    }

    /// The `[grid]` of the stage's committed manifest.
    pub fn grid(&self, stage: &str) -> Grid {
        let text = super::read(&self.path(&format!("results/{}/{stage}/manifest.toml", self.0)));
        let mut manifest: toml::Table = text.parse().unwrap();
        manifest.remove("grid").expect("a sweep's manifest").try_into().unwrap()
    }

    /// objective.csv as (J, chosen) per point, read with a CSV reader (values may be quoted tables).
    pub fn objective_csv(&self, stage: &str) -> Vec<(Option<f64>, bool)> {
        let mut r = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .from_path(self.path(&format!("results/{}/{stage}/objective.csv", self.0)))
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

    /// The committed runs of one point.
    pub fn runs(&self, stage: &str, point: usize) -> Vec<RunRow> {
        read_runs(&self.path(&format!("results/{}/{stage}/points/{point}/runs.csv", self.0)), false).unwrap()
    }

    /// Every point's J recomputed from its runs equals objective.csv's, and objective.csv flags
    /// the minima (one per value of `per`, else one; ties to the lowest point).
    pub fn assert_flags_the_minima(&self, stage: &str) {
        let o = self.spec(stage).objective.expect("every stage has an objective");
        let g = self.grid(stage);
        let rows = self.objective_csv(stage);
        assert_eq!(rows.len(), g.point.len(), "{stage}: one row per point");
        let keys: Vec<&str> = g.axis.iter().map(|a| a.key.as_str()).collect();
        let per = o.per.as_deref().map(|p| keys.iter().position(|k| *k == p).unwrap());
        let mut best: HashMap<String, (f64, usize)> = HashMap::new();
        for (p, (j_file, _)) in g.point.iter().zip(&rows) {
            let j = j_of(&o, &self.runs(stage, p.index));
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

    /// `stage` reads `before` (its `[sweep.from]` folder) and runs exactly the points that keeps,
    /// slowest, crossed with its own axes.
    pub fn assert_runs_what_its_from_keeps(&self, stage: &str, before: &str) {
        let from = self.spec(stage).from.expect("a later stage starts from an earlier one");
        assert_eq!(from.folder, format!("../../results/{}/{before}", self.0));
        let (g0, rows) = (self.grid(before), self.objective_csv(before));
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
        let g = self.grid(stage);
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

/// J of one point recomputed from its runs: None where a run a term is taken over timed out or
/// diverged; a faulted run counts in no term.
pub fn j_of(o: &ObjectiveSpec, runs: &[RunRow]) -> Option<f64> {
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
