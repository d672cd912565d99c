//! The reports of a results folder, written from its `runs.csv` alone (so `report` and
//! `merge` regenerate them byte for byte): `summary.csv`, `table2.md`, `fig10.png`,
//! `fig11.png`; and `timing.csv` from a batch's timing.

use std::path::Path;

use super::runner::{RunTiming, MANIFEST, RUNS};
use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::report::boxplot::{draw_fig10, draw_fig11};
use crate::report::csv::{read_runs, RunRow};
use crate::report::table::{summarize_runs, summary_text, table2_markdown};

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

/// Torque limits recorded in a folder's manifest.
fn manifest_tau_max(dir: &Path) -> Result<[f64; 7]> {
    let path = dir.join(MANIFEST);
    let text = std::fs::read_to_string(&path).map_err(Error::io(&path, "cannot read"))?;
    let value: toml::Value =
        toml::from_str(&text).map_err(|e| Error::Parse { file: path.clone(), message: e.to_string() })?;
    let limits =
        value.get("robot").and_then(|r| r.get("limits")).and_then(|l| l.get("tau_max_nm")).and_then(|t| t.as_array());
    let parsed: Option<Vec<f64>> = limits.map(|a| a.iter().filter_map(|v| v.as_float()).collect());
    match parsed {
        Some(v) if v.len() == 7 => Ok(std::array::from_fn(|i| v[i])),
        _ => Err(Error::invalid(path, "robot.limits.tau_max_nm", "missing; allowed: the manifest `run` writes")),
    }
}

/// Writes summary, table and plots of the folder `dir` from its `runs.csv`.
pub fn write_reports(dir: &Path, title: &str) -> Result<Vec<RunRow>> {
    let rows = read_runs(&dir.join(RUNS), false)?;
    let order = approach_order(&rows);
    let summary = summarize_runs(&rows, &order);
    write_atomic(&dir.join("summary.csv"), summary_text(&summary).as_bytes())?;
    write_atomic(&dir.join("table2.md"), table2_markdown(&summary, &order, title).as_bytes())?;
    draw_fig10(&rows, &order, &dir.join("fig10.png"))?;
    draw_fig11(&rows, &order, &manifest_tau_max(dir)?, &dir.join("fig11.png"))?;
    Ok(rows)
}

fn percentile(sorted: &[u32], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((sorted.len() - 1) as f64 * p).round() as usize;
    sorted[i] as f64 / 1000.0
}

/// `timing.csv`: per approach and in total, simulated seconds per wall second and the wall time
/// of one supervisor decision (p50, p99, max) \[µs\]. Machine-dependent, so never in `runs.csv`.
/// Rows follow `order` (the experiment's approaches); approaches without runs in this batch
/// (all resumed, or another shard's) are left out.
pub fn write_timing(dir: &Path, timing: &[RunTiming], order: &[String], wall_s: f64, threads: usize) -> Result<String> {
    let mut text = String::from(
        "approach,strategy,runs,simulated_s,run_wall_s,sim_s_per_wall_s,tick_p50_us,tick_p99_us,tick_max_us\n",
    );
    for a in order {
        let runs: Vec<&RunTiming> = timing.iter().filter(|t| &t.approach == a).collect();
        if runs.is_empty() {
            continue;
        }
        let sim: f64 = runs.iter().map(|t| t.simulated_s).sum();
        let wall: f64 = runs.iter().map(|t| t.wall_s).sum();
        let mut ns: Vec<u32> = runs.iter().flat_map(|t| t.decisions_ns.iter().copied()).collect();
        ns.sort_unstable();
        text.push_str(&format!(
            "{a},{},{},{sim:.3},{wall:.3},{:.2},{:.1},{:.1},{:.1}\n",
            runs[0].strategy,
            runs.len(),
            sim / wall,
            percentile(&ns, 0.5),
            percentile(&ns, 0.99),
            percentile(&ns, 1.0)
        ));
    }
    let sim: f64 = timing.iter().map(|t| t.simulated_s).sum();
    text.push_str(&format!("all,,{},{sim:.3},{wall_s:.3},{:.2},,,\n", timing.len(), sim / wall_s));
    text.push_str(&format!("# wall_s of the whole batch on {threads} threads: {wall_s:.3}\n"));
    write_atomic(&dir.join("timing.csv"), text.as_bytes())?;
    Ok(text)
}
