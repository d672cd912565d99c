//! `sweep.csv`: one row per (sweep point, approach) with the swept values and, for every metric
//! of `runs.csv`, n, mean, std, median, min, max and a bootstrap 95 % interval of the mean over
//! the point's `ok` runs.

use super::csv::RunRow;
use crate::metrics::stats::{sample_stats, Bootstrap, SampleStats};
use crate::metrics::Metric;
use crate::sim::RunStatus;

/// Resamples of the bootstrap interval.
pub const BOOTSTRAP_RESAMPLES: usize = 10_000;
/// Confidence level of the interval.
pub const CONFIDENCE: f64 = 0.95;
/// Seed of the bootstrap's resample indices.
pub const BOOTSTRAP_SEED: u64 = 2022;

/// The rows of one point of a sweep.
#[derive(Debug, Clone, Copy)]
pub struct PointRows<'a> {
    /// Index of the point.
    pub index: usize,
    /// Its value on each axis.
    pub values: &'a [toml::Value],
    /// Its runs.
    pub rows: &'a [RunRow],
}

/// Statistics of one (point, approach).
#[derive(Debug, Clone, PartialEq)]
pub struct SweepCell {
    /// Index of the point.
    pub point: usize,
    /// Its value on each axis.
    pub values: Vec<toml::Value>,
    /// Approach name.
    pub approach: String,
    /// Strategy name.
    pub strategy: String,
    /// Runs of the approach at this point, any status.
    pub runs: usize,
    /// Runs with status `ok` (the sample every metric is taken over).
    pub ok: usize,
    /// Per [`Metric`], in [`Metric::ALL`]'s order: the sample size and statistics (None: no value).
    pub metrics: Vec<(usize, Option<SampleStats>)>,
}

impl SweepCell {
    /// Statistics of `metric`.
    pub fn metric(&self, metric: Metric) -> Option<&SampleStats> {
        self.metrics[metric.index()].1.as_ref()
    }
}

/// The cells of every point × approach (approaches in `order`).
pub fn sweep_cells(points: &[PointRows], order: &[String]) -> Vec<SweepCell> {
    let mut bootstrap = Bootstrap::new(BOOTSTRAP_RESAMPLES, CONFIDENCE, BOOTSTRAP_SEED);
    let mut cells = Vec::new();
    for p in points {
        for approach in order {
            let all: Vec<&RunRow> = p.rows.iter().filter(|r| &r.approach == approach).collect();
            let ok: Vec<&RunRow> = all.iter().copied().filter(|r| r.status == RunStatus::Ok).collect();
            let metrics = Metric::ALL
                .iter()
                .map(|&m| {
                    let values: Vec<f64> = ok.iter().filter_map(|r| r.get(m)).collect();
                    (values.len(), sample_stats(&values, &mut bootstrap))
                })
                .collect();
            cells.push(SweepCell {
                point: p.index,
                values: p.values.to_vec(),
                approach: approach.clone(),
                strategy: all.first().map_or(String::new(), |r| r.strategy.clone()),
                runs: all.len(),
                ok: ok.len(),
                metrics,
            });
        }
    }
    cells
}

/// A value as text for a table or a plot label: numbers as their shortest exact text, strings
/// bare, arrays and tables as TOML.
pub fn bare_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => format!("{f}"),
        other => other.to_string(),
    }
}

/// A CSV cell: [`bare_text`], quoted when it holds a comma, a quote or a line break.
pub fn csv_cell(v: &toml::Value) -> String {
    let text = bare_text(v);
    if text.contains([',', '"', '\n']) {
        format!("\"{}\"", text.replace('"', "\"\""))
    } else {
        text
    }
}

/// What `sweep.csv` holds (for the folder's README.md; the CSV itself is plain).
pub fn sweep_csv_note() -> String {
    format!(
        "one row per sweep point and approach; statistics over the point's ok runs; ci_lo/ci_hi: {:.0} % \
         percentile-bootstrap interval of the mean, {BOOTSTRAP_RESAMPLES} resamples, SplitMix64 seed \
         {BOOTSTRAP_SEED}",
        CONFIDENCE * 100.0
    )
}

/// `sweep.csv` text: the header, one row per cell (what the columns mean: [`sweep_csv_note`]).
pub fn sweep_csv(keys: &[String], cells: &[SweepCell]) -> String {
    let mut text = String::new();
    let mut header: Vec<String> = vec!["point".into()];
    header.extend(keys.iter().map(|k| csv_cell(&toml::Value::String(k.clone()))));
    header.extend(["approach", "strategy", "runs", "ok"].map(String::from));
    for m in Metric::ALL.map(Metric::name) {
        header.extend(["n", "mean", "std", "median", "min", "max", "ci_lo", "ci_hi"].map(|s| format!("{m}_{s}")));
    }
    text.push_str(&header.join(","));
    text.push('\n');
    for c in cells {
        let mut row: Vec<String> = vec![c.point.to_string()];
        row.extend(c.values.iter().map(csv_cell));
        row.extend([c.approach.clone(), c.strategy.clone(), c.runs.to_string(), c.ok.to_string()]);
        for (n, stats) in &c.metrics {
            row.push(n.to_string());
            match stats {
                Some(s) => row.extend(
                    [s.summary.mean, s.summary.std, s.median, s.summary.min, s.summary.max, s.mean_ci.0, s.mean_ci.1]
                        .map(|x| format!("{x}")),
                ),
                None => row.extend(std::iter::repeat_n(String::new(), 7)),
            }
        }
        text.push_str(&row.join(","));
        text.push('\n');
    }
    text
}

/// One row of `sweep-paired.csv`: a metric of one approach at one point, paired run by run
/// (same simulation, both `ok`, both with a value) with the same approach at point 0.
#[derive(Debug, Clone, PartialEq)]
pub struct PairedRow {
    /// Index of the point.
    pub point: usize,
    /// Its value on each axis.
    pub values: Vec<toml::Value>,
    /// Approach name.
    pub approach: String,
    /// Metric column.
    pub metric: Metric,
    /// Pairs.
    pub n: usize,
    /// Mean of (this point − point 0) and its bootstrap interval.
    pub mean_diff: Option<SampleStats>,
    /// Share of pairs with exactly equal values.
    pub equal_share: f64,
    /// Median, 90th percentile and maximum of |this point − point 0|.
    pub abs_diff: Option<(f64, f64, f64)>,
}

/// Paired differences of every point after the first against point 0, per approach (in
/// `order`) and metric.
pub fn paired_rows<'a>(points: &[PointRows<'a>], order: &[String]) -> Vec<PairedRow> {
    let Some((reference, rest)) = points.split_first() else { return Vec::new() };
    let mut bootstrap = Bootstrap::new(BOOTSTRAP_RESAMPLES, CONFIDENCE, BOOTSTRAP_SEED);
    let mut out = Vec::new();
    let ok = |rows: &'a [RunRow]| -> std::collections::HashMap<(usize, String), &'a RunRow> {
        rows.iter().filter(|r| r.status == RunStatus::Ok).map(|r| ((r.sim, r.approach.clone()), r)).collect()
    };
    let base = ok(reference.rows);
    for p in rest {
        let here = ok(p.rows);
        for approach in order {
            for metric in Metric::ALL {
                let mut diffs: Vec<(usize, f64)> = here
                    .iter()
                    .filter(|((_, a), _)| a == approach)
                    .filter_map(|(key, r)| Some((key.0, r.get(metric)? - base.get(key)?.get(metric)?)))
                    .collect();
                diffs.sort_by_key(|d| d.0);
                let diffs: Vec<f64> = diffs.into_iter().map(|d| d.1).collect();
                let mut abs: Vec<f64> = diffs.iter().map(|d| d.abs()).collect();
                abs.sort_by(f64::total_cmp);
                let n = diffs.len();
                out.push(PairedRow {
                    point: p.index,
                    values: p.values.to_vec(),
                    approach: approach.clone(),
                    metric,
                    n,
                    mean_diff: sample_stats(&diffs, &mut bootstrap),
                    equal_share: if n > 0 { abs.iter().filter(|d| **d == 0.0).count() as f64 / n as f64 } else { 0.0 },
                    abs_diff: (n > 0).then(|| {
                        use crate::metrics::stats::quantile_sorted;
                        (quantile_sorted(&abs, 0.5), quantile_sorted(&abs, 0.9), abs[n - 1])
                    }),
                });
            }
        }
    }
    out
}

/// What `sweep-paired.csv` holds (for the folder's README.md).
pub fn paired_csv_note() -> String {
    format!(
        "paired differences (point − point 0) per approach and metric over the simulations both ran ok; \
         ci_lo/ci_hi: {:.0} % percentile-bootstrap interval of the mean difference, {BOOTSTRAP_RESAMPLES} \
         resamples, SplitMix64 seed {BOOTSTRAP_SEED}",
        CONFIDENCE * 100.0
    )
}

/// `sweep-paired.csv` text: the header, one row per point × approach × metric
/// ([`paired_csv_note`]).
pub fn paired_csv(keys: &[String], rows: &[PairedRow]) -> String {
    let mut text = String::new();
    let mut header: Vec<String> = vec!["point".into()];
    header.extend(keys.iter().map(|k| csv_cell(&toml::Value::String(k.clone()))));
    header.extend(
        [
            "approach",
            "metric",
            "n",
            "mean_diff",
            "ci_lo",
            "ci_hi",
            "equal_share",
            "abs_diff_median",
            "abs_diff_p90",
            "abs_diff_max",
        ]
        .map(String::from),
    );
    text.push_str(&header.join(","));
    text.push('\n');
    for r in rows {
        let mut row: Vec<String> = vec![r.point.to_string()];
        row.extend(r.values.iter().map(csv_cell));
        row.extend([r.approach.clone(), r.metric.to_string(), r.n.to_string()]);
        match &r.mean_diff {
            Some(s) => row.extend([s.summary.mean, s.mean_ci.0, s.mean_ci.1].map(|x| format!("{x}"))),
            None => row.extend(std::iter::repeat_n(String::new(), 3)),
        }
        row.push(format!("{}", r.equal_share));
        match r.abs_diff {
            Some((a, b, c)) => row.extend([a, b, c].map(|x| format!("{x}"))),
            None => row.extend(std::iter::repeat_n(String::new(), 3)),
        }
        text.push_str(&row.join(","));
        text.push('\n');
    }
    text
}
