//! A sweep's objective (`[sweep.objective]`): J of every point from its runs, the chosen point,
//! and `objective.csv`.

use super::csv::{RunRow, METRIC_COLUMNS};
use super::sweep::{csv_cell, PointRows};
use crate::experiment::spec::ObjectiveSpec;
use crate::metrics::stats::summarize;

/// The objective at one point.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectiveRow {
    /// Index of the point.
    pub point: usize,
    /// Its value on each axis.
    pub values: Vec<toml::Value>,
    /// Runs of the objective's approach at this point.
    pub runs: usize,
    /// Of them, finished (`ok`).
    pub ok: usize,
    /// Per mean term: the mean over the ok runs that have the metric (None: no such run).
    pub means: Vec<Option<f64>>,
    /// Per share term: the share of the runs (any status) whose metric is not the value.
    pub shares: Vec<f64>,
    /// J; None unless every run finished and every mean exists.
    pub j: Option<f64>,
}

/// J at every point, in point order.
pub fn evaluate(spec: &ObjectiveSpec, points: &[PointRows]) -> Vec<ObjectiveRow> {
    let column = |metric: &str| METRIC_COLUMNS.iter().position(|c| *c == metric).expect("checked when loaded");
    points
        .iter()
        .map(|p| {
            let runs: Vec<&RunRow> = p.rows.iter().filter(|r| r.approach == spec.approach).collect();
            let ok: Vec<&RunRow> = runs.iter().copied().filter(|r| r.status == "ok").collect();
            let means: Vec<Option<f64>> = spec
                .mean
                .iter()
                .map(|t| {
                    let v: Vec<f64> = ok.iter().filter_map(|r| r.values[column(&t.metric)]).collect();
                    summarize(&v).map(|s| s.mean)
                })
                .collect();
            let shares: Vec<f64> = spec
                .share_not
                .iter()
                .map(|t| {
                    let c = column(&t.metric);
                    let off = runs.iter().filter(|r| r.status != "ok" || r.values[c] != Some(t.value)).count();
                    if runs.is_empty() {
                        1.0
                    } else {
                        off as f64 / runs.len() as f64
                    }
                })
                .collect();
            let complete = !runs.is_empty() && ok.len() == runs.len() && means.iter().all(Option::is_some);
            let j = complete.then(|| {
                let m: f64 =
                    spec.mean.iter().zip(&means).map(|(t, m)| ((m.unwrap() - t.target) / t.scale).powi(2)).sum();
                let s: f64 = spec.share_not.iter().zip(&shares).map(|(t, s)| (s / t.scale).powi(2)).sum();
                m + s
            });
            ObjectiveRow { point: p.index, values: p.values.to_vec(), runs: runs.len(), ok: ok.len(), means, shares, j }
        })
        .collect()
}

/// The chosen row: the smallest J, a tie going to the lowest point index; None if no point
/// has a J.
pub fn chosen(rows: &[ObjectiveRow]) -> Option<&ObjectiveRow> {
    rows.iter().filter(|r| r.j.is_some()).fold(None, |best: Option<&ObjectiveRow>, r| match best {
        Some(b) if b.j.unwrap() <= r.j.unwrap() => Some(b),
        _ => Some(r),
    })
}

/// `objective.csv`: one row per point with the axis values, the terms, J and whether it is the
/// chosen point; a comment line states the objective.
pub fn objective_csv(keys: &[String], spec: &ObjectiveSpec, rows: &[ObjectiveRow]) -> String {
    let pick = chosen(rows).map(|r| r.point);
    let mut terms: Vec<String> =
        spec.mean.iter().map(|t| format!("(({}_mean - {}) / {})^2", t.metric, t.target, t.scale)).collect();
    terms.extend(spec.share_not.iter().map(|t| format!("({}_share_not_{} / {})^2", t.metric, t.value, t.scale)));
    let mut out = format!(
        "# approach {}: J = {}; no J where a run did not finish; chosen: smallest J, ties to the lowest point\n",
        spec.approach,
        terms.join(" + ")
    );
    let mut header = vec!["point".to_string()];
    header.extend(keys.iter().cloned());
    header.extend(["runs".into(), "ok".into()]);
    header.extend(spec.mean.iter().map(|t| format!("{}_mean", t.metric)));
    header.extend(spec.share_not.iter().map(|t| format!("{}_share_not_{}", t.metric, t.value)));
    header.extend(["j".into(), "chosen".into()]);
    out.push_str(&header.join(","));
    out.push('\n');
    let num = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
    for r in rows {
        let mut cells = vec![r.point.to_string()];
        cells.extend(r.values.iter().map(csv_cell));
        cells.extend([r.runs.to_string(), r.ok.to_string()]);
        cells.extend(r.means.iter().map(|m| num(*m)));
        cells.extend(r.shares.iter().map(|s| s.to_string()));
        cells.extend([num(r.j), (pick == Some(r.point)).to_string()]);
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::spec::{MeanTerm, ShareTerm};

    fn spec() -> ObjectiveSpec {
        ObjectiveSpec {
            approach: "3".into(),
            x: "k".into(),
            mean: vec![MeanTerm { metric: "t_time_s".into(), target: 29.0, scale: 0.5 }],
            share_not: vec![ShareTerm { metric: "r_stops".into(), value: 3.0, scale: 0.05 }],
        }
    }

    fn row(approach: &str, status: &str, t_time: Option<f64>, stops: f64) -> RunRow {
        let mut values = vec![None; METRIC_COLUMNS.len()];
        let at = |c: &str| METRIC_COLUMNS.iter().position(|m| *m == c).unwrap();
        values[at("t_time_s")] = t_time;
        values[at("r_stops")] = Some(stops);
        RunRow { sim: 0, approach: approach.into(), strategy: "s".into(), seed: 0, status: status.into(), values }
    }

    #[test]
    fn j_is_the_sum_of_the_squared_scaled_terms_over_the_objectives_approach() {
        let rows = [
            row("3", "ok", Some(28.0), 3.0),
            row("3", "ok", Some(29.0), 2.0),
            // Another approach's runs do not count.
            row("1", "ok", Some(10.0), 0.0),
        ];
        let v = [toml::Value::Float(0.0)];
        let r = evaluate(&spec(), &[PointRows { index: 0, values: &v, rows: &rows }]);
        assert_eq!((r[0].runs, r[0].ok), (2, 2));
        assert_eq!(r[0].means, vec![Some(28.5)]);
        assert_eq!(r[0].shares, vec![0.5]);
        // ((28.5 − 29) / 0.5)² + (0.5 / 0.05)² = 1 + 100.
        assert!((r[0].j.unwrap() - 101.0).abs() < 1e-9, "{:?}", r[0].j);
    }

    #[test]
    fn a_run_that_did_not_finish_leaves_its_point_without_j_and_counts_in_the_share() {
        let rows = [row("3", "ok", Some(29.0), 3.0), row("3", "timeout", None, 3.0)];
        let v = [toml::Value::Float(0.0)];
        let r = evaluate(&spec(), &[PointRows { index: 0, values: &v, rows: &rows }]);
        assert_eq!(r[0].j, None);
        assert_eq!(r[0].shares, vec![0.5]);
        assert!(chosen(&r).is_none());
    }

    #[test]
    fn the_smallest_j_is_chosen_and_a_tie_goes_to_the_lowest_point() {
        let good = [row("3", "ok", Some(29.0), 3.0)];
        let worse = [row("3", "ok", Some(30.0), 3.0)];
        let v = [toml::Value::Float(0.0)];
        let points = [
            PointRows { index: 0, values: &v, rows: &worse },
            PointRows { index: 1, values: &v, rows: &good },
            PointRows { index: 2, values: &v, rows: &good },
        ];
        let r = evaluate(&spec(), &points);
        assert_eq!(chosen(&r).map(|c| c.point), Some(1));
        let csv = objective_csv(&["k".into()], &spec(), &r);
        let flags: Vec<&str> = csv.lines().skip(2).map(|l| l.rsplit(',').next().unwrap()).collect();
        assert_eq!(flags, ["false", "true", "false"]);
    }
}
