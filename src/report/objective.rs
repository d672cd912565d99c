//! A sweep's objective (`[sweep.objective]`): J of every point from its runs, the chosen point,
//! and `objective.csv`.

use super::csv::RunRow;
use super::objective_spec::{ObjectiveSpec, TermRuns};
use super::sweep::{csv_cell, PointRows};
use crate::metrics::stats::summarize;
use crate::sim::RunStatus;

/// The objective at one point.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectiveRow {
    /// Index of the point.
    pub point: usize,
    /// Its value on each axis.
    pub values: Vec<toml::Value>,
    /// Runs at this point that some term is taken over.
    pub runs: usize,
    /// Of them, finished (`ok`).
    pub ok: usize,
    /// Of them, faulted by the robot's safety layer: left out of every term, as out of the
    /// means of `summary.csv` (the scenario is not what failed, the robot is).
    pub faults: usize,
    /// Per mean term: the mean over its ok runs that have the metric (None: no such run).
    pub means: Vec<Option<f64>>,
    /// Per `share_not` term: the share of its runs (faults left out) whose metric is not the
    /// value.
    pub shares: Vec<f64>,
    /// Per `share` term: the share of its runs (faults left out) that finished with the metric
    /// at the value.
    pub shares_eq: Vec<f64>,
    /// J; None if a run of a term timed out or diverged, or a term has no run or no mean.
    pub j: Option<f64>,
}

/// J at every point, in point order.
pub fn evaluate(spec: &ObjectiveSpec, points: &[PointRows]) -> Vec<ObjectiveRow> {
    let mut all: Vec<TermRuns> = spec.mean.iter().map(|t| t.runs()).collect();
    all.extend(spec.share_not.iter().map(|t| t.runs()));
    all.extend(spec.share.iter().map(|t| t.runs()));
    points
        .iter()
        .map(|p| {
            let counted = |r: &&RunRow| r.status != RunStatus::Fault;
            let of = |t: TermRuns| -> Vec<&RunRow> {
                p.rows.iter().filter(|r| t.takes(spec, &r.approach, r.sim)).filter(counted).collect()
            };
            let union: Vec<&RunRow> =
                p.rows.iter().filter(|r| all.iter().any(|t| t.takes(spec, &r.approach, r.sim))).collect();
            let ok = union.iter().filter(|r| r.status == RunStatus::Ok).count();
            let faults = union.iter().filter(|r| r.status == RunStatus::Fault).count();
            let means: Vec<Option<f64>> = spec
                .mean
                .iter()
                .map(|t| {
                    let v: Vec<f64> = of(t.runs())
                        .iter()
                        .filter(|r| r.status == RunStatus::Ok)
                        .filter_map(|r| r.get(t.metric))
                        .collect();
                    summarize(&v).map(|s| s.mean)
                })
                .collect();
            let share = |runs: Vec<&RunRow>, hit: &dyn Fn(&RunRow) -> bool, empty: f64| {
                if runs.is_empty() {
                    empty
                } else {
                    runs.iter().filter(|r| hit(r)).count() as f64 / runs.len() as f64
                }
            };
            let shares: Vec<f64> = spec
                .share_not
                .iter()
                .map(|t| share(of(t.runs()), &|r| r.status != RunStatus::Ok || r.get(t.metric) != Some(t.value), 1.0))
                .collect();
            let shares_eq: Vec<f64> = spec
                .share
                .iter()
                .map(|t| share(of(t.runs()), &|r| r.status == RunStatus::Ok && r.get(t.metric) == Some(t.value), 0.0))
                .collect();
            let complete = !union.is_empty()
                && ok + faults == union.len()
                && all.iter().all(|t| !of(*t).is_empty())
                && means.iter().all(Option::is_some);
            let j = complete.then(|| {
                let m: f64 =
                    spec.mean.iter().zip(&means).map(|(t, m)| ((m.unwrap() - t.target) / t.scale).powi(2)).sum();
                let s: f64 = spec.share_not.iter().zip(&shares).map(|(t, s)| (s / t.scale).powi(2)).sum();
                let e: f64 = spec.share.iter().zip(&shares_eq).map(|(t, s)| ((s - t.target) / t.scale).powi(2)).sum();
                m + s + e
            });
            ObjectiveRow {
                point: p.index,
                values: p.values.to_vec(),
                runs: union.len(),
                ok,
                faults,
                means,
                shares,
                shares_eq,
                j,
            }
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

/// The chosen points: [`chosen`] among all rows, or with `per` (the index of an axis) among
/// the rows of each of its values, in the order the values first appear.
pub fn chosen_points(rows: &[ObjectiveRow], per: Option<usize>) -> Vec<usize> {
    let Some(k) = per else {
        return chosen(rows).map(|r| r.point).into_iter().collect();
    };
    let mut groups: Vec<(&toml::Value, Vec<ObjectiveRow>)> = Vec::new();
    for r in rows {
        match groups.iter_mut().find(|(v, _)| **v == r.values[k]) {
            Some((_, g)) => g.push(r.clone()),
            None => groups.push((&r.values[k], vec![r.clone()])),
        }
    }
    groups.iter().filter_map(|(_, g)| chosen(g).map(|r| r.point)).collect()
}

/// The column name of each term, in the order means, share_not, share.
pub fn term_columns(spec: &ObjectiveSpec) -> Vec<String> {
    let mut c: Vec<String> = spec.mean.iter().map(|t| format!("{}_mean{}", t.metric, t.runs().suffix())).collect();
    c.extend(spec.share_not.iter().map(|t| format!("{}_share_not_{}{}", t.metric, t.value, t.runs().suffix())));
    c.extend(spec.share.iter().map(|t| format!("{}_share_{}{}", t.metric, t.value, t.runs().suffix())));
    c
}

/// What `objective.csv` holds: the objective stated with its terms' columns (for the folder's
/// README.md).
pub fn objective_note(spec: &ObjectiveSpec) -> String {
    let columns = term_columns(spec);
    let (nm, nn) = (spec.mean.len(), spec.share_not.len());
    let mut terms: Vec<String> =
        spec.mean.iter().zip(&columns).map(|(t, c)| format!("(({c} - {}) / {})^2", t.target, t.scale)).collect();
    terms.extend(spec.share_not.iter().zip(&columns[nm..]).map(|(t, c)| format!("({c} / {})^2", t.scale)));
    terms.extend(
        spec.share.iter().zip(&columns[nm + nn..]).map(|(t, c)| format!("(({c} - {}) / {})^2", t.target, t.scale)),
    );
    let choice = match &spec.per {
        Some(p) => format!("chosen: smallest J per value of {p}, ties to the lowest point"),
        None => "chosen: smallest J, ties to the lowest point".into(),
    };
    format!(
        "approach {}: J = {}; faulted runs left out of every term; no J where a run timed out or diverged; {choice}",
        spec.approach,
        terms.join(" + ")
    )
}

/// `objective.csv`: one row per point with the axis values, the terms, J and whether it is a
/// chosen point ([`objective_note`] states the objective).
pub fn objective_csv(keys: &[String], spec: &ObjectiveSpec, rows: &[ObjectiveRow]) -> String {
    let per = spec.per.as_ref().and_then(|p| keys.iter().position(|k| k == p));
    let picks = chosen_points(rows, per);
    let columns = term_columns(spec);
    let mut out = String::new();
    let mut header = vec!["point".to_string()];
    header.extend(keys.iter().cloned());
    header.extend(["runs".into(), "ok".into(), "fault".into()]);
    header.extend(columns);
    header.extend(["j".into(), "chosen".into()]);
    out.push_str(&header.join(","));
    out.push('\n');
    let num = |v: Option<f64>| v.map_or(String::new(), |v| v.to_string());
    for r in rows {
        let mut cells = vec![r.point.to_string()];
        cells.extend(r.values.iter().map(csv_cell));
        cells.extend([r.runs.to_string(), r.ok.to_string(), r.faults.to_string()]);
        cells.extend(r.means.iter().map(|m| num(*m)));
        cells.extend(r.shares.iter().chain(&r.shares_eq).map(|s| s.to_string()));
        cells.extend([num(r.j), picks.contains(&r.point).to_string()]);
        out.push_str(&cells.join(","));
        out.push('\n');
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::objective_spec::{MeanTerm, ShareEqTerm, ShareTerm};

    fn spec() -> ObjectiveSpec {
        ObjectiveSpec {
            approach: "3".into(),
            x: "k".into(),
            mean: vec![MeanTerm {
                metric: crate::metrics::Metric::TTime,
                target: 29.0,
                scale: 0.5,
                approach: None,
                sims: None,
            }],
            share_not: vec![ShareTerm {
                metric: crate::metrics::Metric::RStops,
                value: 3.0,
                scale: 0.05,
                approach: None,
                sims: None,
            }],
            share: vec![],
            per: None,
        }
    }

    fn row(approach: &str, status: &str, t_time: Option<f64>, stops: f64) -> RunRow {
        let mut row = RunRow {
            sim: 0,
            approach: approach.into(),
            strategy: "s".into(),
            seed: 0,
            status: crate::sim::RunStatus::parse(status).unwrap(),
            fault: (status == "fault").then_some((crate::sim::FaultReason::JointVelocity, 0, 1.0)),
            diverged_cause: (status == "diverged").then(|| "test".to_string()),
            values: vec![None; crate::metrics::N_METRICS],
        };
        row.set(crate::metrics::Metric::TTime, t_time);
        row.set(crate::metrics::Metric::RStops, Some(stops));
        row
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

    /// A run the robot's safety layer faulted is left out of every term (the means and the
    /// shares alike) and the point keeps its J; a timeout voids it.
    #[test]
    fn a_fault_is_left_out_of_the_terms_and_a_timeout_voids_j() {
        let v = [toml::Value::Float(0.0)];
        let mut rows =
            vec![row("3", "ok", Some(28.0), 3.0), row("3", "ok", Some(29.0), 2.0), row("3", "fault", None, 1.0)];
        let r = &evaluate(&spec(), &[PointRows { index: 0, values: &v, rows: &rows }])[0];
        assert_eq!((r.runs, r.ok, r.faults), (3, 2, 1));
        assert_eq!((r.means.clone(), r.shares.clone()), (vec![Some(28.5)], vec![0.5]), "the fault counts nowhere");
        assert!((r.j.unwrap() - 101.0).abs() < 1e-9, "{:?}", r.j);
        rows[2] = row("3", "timeout", None, 1.0);
        let r = &evaluate(&spec(), &[PointRows { index: 0, values: &v, rows: &rows }])[0];
        assert_eq!((r.ok, r.faults, r.j), (2, 0, None));
        assert!(objective_note(&spec()).contains("faulted runs left out of every term; no J where a run timed out"));
    }

    #[test]
    fn terms_take_their_own_approach_and_simulations_and_share_terms_count_equal_values() {
        let mut o = spec();
        o.mean = vec![MeanTerm {
            metric: crate::metrics::Metric::TTime,
            target: 12.0,
            scale: 1.0,
            approach: Some("1".into()),
            sims: Some([2, 2]),
        }];
        o.share_not = vec![];
        o.share = vec![ShareEqTerm {
            metric: crate::metrics::Metric::RStops,
            value: 0.0,
            target: 0.25,
            scale: 0.5,
            approach: None,
            sims: Some([0, 1]),
        }];
        let mut rows = vec![
            row("3", "ok", Some(30.0), 0.0),
            row("3", "ok", Some(31.0), 2.0),
            row("3", "ok", Some(99.0), 0.0), // sim 2: outside the share's simulations
            row("1", "ok", Some(10.0), 5.0), // sim 0: outside the mean's
            row("1", "ok", Some(14.0), 5.0), // sim 2: the mean's only run
        ];
        for (r, sim) in rows.iter_mut().zip([0, 1, 2, 0, 2]) {
            r.sim = sim;
        }
        let v = [toml::Value::Float(0.0)];
        let r = &evaluate(&o, &[PointRows { index: 0, values: &v, rows: &rows }])[0];
        assert_eq!(r.means, vec![Some(14.0)]);
        assert_eq!(r.shares_eq, vec![0.5]);
        assert_eq!((r.runs, r.ok), (3, 3), "the runs some term is taken over");
        // ((14 − 12) / 1)² + ((0.5 − 0.25) / 0.5)² = 4 + 0.25.
        assert!((r.j.unwrap() - 4.25).abs() < 1e-12, "{:?}", r.j);
        assert_eq!(term_columns(&o), ["t_time_s_mean_approach1_sims2-2", "r_stops_share_0_sims0-1"]);
        // A term whose runs are missing leaves the point without J.
        let r = &evaluate(&o, &[PointRows { index: 0, values: &v, rows: &rows[..3] }])[0];
        assert_eq!(r.j, None);
    }

    #[test]
    fn per_chooses_the_smallest_j_within_each_value_of_its_key() {
        let j = |point: usize, rule: &str, j: f64| ObjectiveRow {
            point,
            values: vec![toml::Value::String(rule.into()), toml::Value::Float(point as f64)],
            runs: 1,
            ok: 1,
            faults: 0,
            means: vec![],
            shares: vec![],
            shares_eq: vec![],
            j: Some(j),
        };
        let rows = [j(0, "a", 3.0), j(1, "a", 1.0), j(2, "b", 2.0), j(3, "b", 2.0), j(4, "a", 1.0)];
        assert_eq!(chosen_points(&rows, Some(0)), vec![1, 2], "per value, ties to the lowest point");
        assert_eq!(chosen_points(&rows, None), vec![1]);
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
        assert!(!csv.lines().any(|l| l.starts_with('#')), "plain CSV");
        let flags: Vec<&str> = csv.lines().skip(1).map(|l| l.rsplit(',').next().unwrap()).collect();
        assert_eq!(flags, ["false", "true", "false"]);
    }
}
