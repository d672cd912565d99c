//! `runs.csv`: one row per (simulation, approach), the seed in every row, units in the names.

use std::path::Path;

use crate::error::{Error, Result};
use crate::metrics::RunMetrics;
use crate::sim::{FaultReason, RunStatus};

/// The metric columns after `status`, in order.
pub const METRIC_COLUMNS: [&str; 27] = [
    "t_time_s",
    "r_idle_pct",
    "c_act_ws_pct",
    "r_stops",
    "ts_rms_s",
    "rsz_rms_m_1",
    "rsz_rms_m_2",
    "rsz_rms_m_3",
    "rsz_rms_m_4",
    "tau_stop_max_nm_1",
    "tau_stop_max_nm_2",
    "tau_stop_max_nm_3",
    "tau_stop_max_nm_4",
    "tau_stop_max_nm_5",
    "tau_stop_max_nm_6",
    "tau_stop_max_nm_7",
    "min_sep_moving_m",
    "min_sep_m",
    "contact_at_rest_s",
    "idle_per_stop_s",
    "re_stops",
    "fallback_stops",
    "infeasible_stops",
    "saturated_steps",
    "max_tracking_error_rad",
    "reduced_speed_pct",
    "mean_path_speed",
];

/// The columns between `status` and the metrics: a fault's reflex, joint (1-based) and time,
/// empty unless the status is `fault`.
pub const FAULT_COLUMNS: [&str; 3] = ["fault_reason", "fault_joint", "fault_at_s"];

/// The header of `runs.csv`.
pub fn runs_header() -> String {
    let mut cols = vec!["sim", "approach", "strategy", "seed", "status"];
    cols.extend(FAULT_COLUMNS);
    cols.extend(METRIC_COLUMNS);
    cols.join(",")
}

/// One row of `runs.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRow {
    /// Simulation index.
    pub sim: usize,
    /// Approach name.
    pub approach: String,
    /// Strategy name.
    pub strategy: String,
    /// The run's seed (from the master seed and `sim`).
    pub seed: u64,
    /// How the run ended (`ok`, `timeout`, `diverged` or `fault` on disk).
    pub status: RunStatus,
    /// The robot safety layer's fault (reason, 0-based joint, time \[s\]) of a `fault` run.
    pub fault: Option<(FaultReason, usize, f64)>,
    /// Values of [`METRIC_COLUMNS`]; None is an empty cell.
    pub values: Vec<Option<f64>>,
}

impl RunRow {
    /// A row from a run's metrics.
    pub fn new(sim: usize, approach: &str, strategy: &str, seed: u64, m: &RunMetrics) -> Self {
        let mut values = vec![m.t_time_s, Some(m.r_idle_pct), m.c_act_ws_pct, Some(m.r_stops as f64), m.ts_rms_s];
        values.extend(m.rsz_rms_m);
        values.extend(m.tau_stop_max_nm);
        values.extend([m.min_sep_moving_m, m.min_sep_m, Some(m.contact_at_rest_s), m.idle_per_stop_s]);
        values.push(Some(m.re_stops as f64));
        values.extend([m.fallback_stops as f64, m.infeasible_stops as f64, m.saturated_steps as f64].map(Some));
        values.extend([Some(m.max_tracking_error_rad), Some(m.reduced_speed_pct), m.mean_path_speed]);
        let fault = m.fault.map(|f| (f.reason, f.joint, f.at_s));
        RunRow { sim, approach: approach.into(), strategy: strategy.into(), seed, status: m.status, fault, values }
    }

    /// The CSV line (no newline). Numbers use the shortest text that reads back to the same f64.
    pub fn to_line(&self) -> String {
        let mut cells = vec![
            self.sim.to_string(),
            self.approach.clone(),
            self.strategy.clone(),
            self.seed.to_string(),
            self.status.as_str().to_string(),
        ];
        match self.fault {
            Some((reason, joint, at)) => cells.extend([reason.to_string(), (joint + 1).to_string(), format!("{at}")]),
            None => cells.extend([String::new(), String::new(), String::new()]),
        }
        cells.extend(self.values.iter().map(|v| v.map_or(String::new(), |x| format!("{x}"))));
        cells.join(",")
    }

    /// Value of a metric column by name.
    pub fn value(&self, column: &str) -> Option<f64> {
        METRIC_COLUMNS.iter().position(|c| *c == column).and_then(|i| self.values[i])
    }
}

/// Parses one data line; `None` if it is malformed (e.g. cut short by a kill).
pub fn parse_line(line: &str) -> Option<RunRow> {
    let cells: Vec<&str> = line.split(',').collect();
    if cells.len() != 5 + FAULT_COLUMNS.len() + METRIC_COLUMNS.len() {
        return None;
    }
    let fault = match (cells[5], cells[6], cells[7]) {
        ("", "", "") => None,
        (reason, joint, at) => {
            let joint: usize = joint.parse().ok()?;
            Some((FaultReason::parse(reason)?, joint.checked_sub(1)?, at.parse().ok()?))
        }
    };
    let values = cells[5 + FAULT_COLUMNS.len()..]
        .iter()
        .map(|c| if c.is_empty() { Some(None) } else { c.parse::<f64>().ok().map(Some) })
        .collect::<Option<Vec<_>>>()?;
    let status = RunStatus::parse(cells[4])?;
    if fault.is_some() != (status == RunStatus::Fault) {
        return None;
    }
    Some(RunRow {
        sim: cells[0].parse().ok()?,
        approach: cells[1].into(),
        strategy: cells[2].into(),
        seed: cells[3].parse().ok()?,
        status,
        fault,
        values,
    })
}

/// Approach names in the order of their first appearance (rows are sorted by sim, then approach).
pub fn approach_order(rows: &[RunRow]) -> Vec<String> {
    let mut order: Vec<String> = Vec::new();
    for r in rows {
        if !order.contains(&r.approach) {
            order.push(r.approach.clone());
        }
    }
    order
}

/// Reads a runs file. With `tolerate_torn_tail`, a malformed last line (a write cut short) is
/// dropped; anywhere else a malformed line is an error naming the line.
pub fn read_runs(path: &Path, tolerate_torn_tail: bool) -> Result<Vec<RunRow>> {
    let text = std::fs::read_to_string(path).map_err(Error::io(path, "cannot read"))?;
    let mut lines = text.lines();
    match lines.next() {
        Some(h) if h == runs_header() => {}
        _ => {
            return Err(Error::Parse {
                file: path.into(),
                message: format!("line 1: the header must be exactly `{}`", runs_header()),
            })
        }
    }
    let body: Vec<&str> = lines.collect();
    let mut rows = Vec::with_capacity(body.len());
    for (i, line) in body.iter().enumerate() {
        match parse_line(line) {
            Some(r) => rows.push(r),
            None if tolerate_torn_tail && i + 1 == body.len() => {}
            None => {
                return Err(Error::Parse {
                    file: path.into(),
                    message: format!("line {}: malformed row `{line}`", i + 2),
                })
            }
        }
    }
    Ok(rows)
}

/// The complete `runs.csv` text of `rows`, sorted by (sim, approach order).
pub fn runs_text(rows: &mut [RunRow], approach_order: &[String]) -> String {
    let rank = |a: &str| approach_order.iter().position(|n| n == a).unwrap_or(usize::MAX);
    rows.sort_by(|a, b| (a.sim, rank(&a.approach), &a.approach).cmp(&(b.sim, rank(&b.approach), &b.approach)));
    let mut text = runs_header() + "\n";
    for r in rows.iter() {
        text.push_str(&r.to_line());
        text.push('\n');
    }
    text
}
