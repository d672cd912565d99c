//! The reports of a results folder, written from its `runs.csv` alone (so `report` and
//! `merge` regenerate them byte for byte): `summary.csv`, `table2.md`, `fig10.png`,
//! `fig11.png`; and `timing.csv` from a batch's timing.

use crate::metrics::Metric;
use std::path::{Path, PathBuf};

use super::spec::ObjectiveSpec;
use super::sweep::{Grid, GridAxis, GridPoint};
use super::timing::BatchTiming;
use crate::error::{parse_toml, Error, Result};
use crate::folder::ResultsFolder as F;
use crate::io::write_atomic;
use crate::report::boxplot::{draw_fig10, draw_fig11};
use crate::report::cd_plot::{draw_cd_diagram, CdEntry};
use crate::report::csv::{approach_order, read_runs, RunRow};
use crate::report::leaderboard::{leaderboard_markdown, ranking, Scenario};
use crate::report::objective;
use crate::report::paired::{pair_rows, paired_markdown, pairs_csv, PairRow, PAIRED_SUMMARY};
use crate::report::sweep::{bare_text, paired_csv, paired_rows, sweep_cells, sweep_csv, PointRows, SweepCell};
use crate::report::sweep_plot::{
    draw_objective, draw_paired, draw_sweep_heatmaps, draw_sweep_lines, draw_sweep_slices, Heatmap, ObjectiveLine,
    ObjectivePanel, PairedPanel, Slice, XAxis,
};
use crate::report::table::{contacts_markdown, summarize_runs, summary_text, table2_markdown};

/// Torque limits recorded in a folder's manifest, one per joint.
fn manifest_tau_max(dir: &Path) -> Result<Vec<f64>> {
    let path = dir.join(F::MANIFEST);
    let text = std::fs::read_to_string(&path).map_err(Error::io(&path, "cannot read"))?;
    let value: toml::Value =
        toml::from_str(&text).map_err(|e| Error::Parse { file: path.clone(), message: e.to_string() })?;
    let limits =
        value.get("robot").and_then(|r| r.get("limits")).and_then(|l| l.get("tau_max_nm")).and_then(|t| t.as_array());
    let parsed: Option<Vec<f64>> = limits.map(|a| a.iter().filter_map(|v| v.as_float()).collect());
    match parsed {
        Some(v) if (1..=crate::math::MAX_JOINTS).contains(&v.len()) => Ok(v),
        _ => Err(Error::invalid(path, "robot.limits.tau_max_nm", "missing; allowed: the manifest `run` writes")),
    }
}

/// Writes `summary.csv` and `table2.md` of the folder `dir` from its `runs.csv`.
pub fn write_summary(dir: &Path, title: &str) -> Result<Vec<RunRow>> {
    Ok(write_summary_and_pairs(dir, title)?.0)
}

/// [`write_summary`], also returning the approaches' paired comparison it summarised.
fn write_summary_and_pairs(dir: &Path, title: &str) -> Result<(Vec<RunRow>, Vec<PairRow>)> {
    let rows = read_runs(&dir.join(F::RUNS), false)?;
    let order = approach_order(&rows);
    let summary = summarize_runs(&rows, &order);
    write_atomic(&dir.join(F::SUMMARY), summary_text(&summary).as_bytes())?;
    let pairs = pair_rows(&rows, &order);
    let gate = crate::report::manifest_gate(dir)?;
    let table =
        table2_markdown(&summary, &order, title) + &contacts_markdown(&rows, &order, gate) + &paired_markdown(&pairs);
    write_atomic(&dir.join(F::TABLE2), table.as_bytes())?;
    Ok((rows, pairs))
}

/// Writes summary, table and plots of the folder `dir` from its `runs.csv`, and with two or
/// more approaches their paired comparison (`paired.csv`, `paired.png`).
pub fn write_reports(dir: &Path, title: &str) -> Result<Vec<RunRow>> {
    let (rows, pairs) = write_summary_and_pairs(dir, title)?;
    let order = approach_order(&rows);
    draw_fig10(&rows, &order, &dir.join(F::FIG10))?;
    draw_fig11(&rows, &order, &manifest_tau_max(dir)?, &dir.join(F::FIG11))?;
    if order.len() > 1 {
        write_atomic(&dir.join(F::PAIRED_CSV), pairs_csv(&pairs).as_bytes())?;
        let panels: Vec<PairedPanel> = PAIRED_SUMMARY
            .iter()
            .map(|(metric, label, _)| PairedPanel {
                title: label.to_string(),
                pairs: pairs
                    .iter()
                    .filter(|p| p.metric == *metric)
                    .map(|p| (format!("({}) − ({})", p.first, p.second), p.stats.mean_diff, p.stats.ci))
                    .collect(),
            })
            .collect();
        let caption = format!("Paired differences over the same tasks, mean and 95 % bootstrap interval ({title})");
        draw_paired(&dir.join(F::PAIRED_PNG), &caption, &panels)?;
    }
    write_folder_readme(dir)?;
    Ok(rows)
}

/// Writes `README.md`: what each file present in the results folder `dir` holds.
pub fn write_folder_readme(dir: &Path) -> Result<()> {
    let objective = if dir.join(F::OBJECTIVE_CSV).exists() { read_objective(dir)? } else { None };
    let entries: Vec<(&str, String)> = vec![
        (F::MANIFEST, "what was run: provenance, the experiment as resolved (paths, every default), and for a sweep its grid".into()),
        (F::RUNS, "one row per (simulation, approach): its seed, status (ok, timeout, diverged, fault), a fault's reflex, joint and time, and metrics (the book, docs/src/metrics.md); empty cells where a value does not exist".into()),
        (F::SUMMARY, "per approach and metric: the approach's runs and how many timed out, diverged or faulted, then n, mean, sample std, min and max over the ok runs".into()),
        (F::TABLE2, "the summary in the paper's Table 2 format, its rows beside the paper's, and the paired comparison".into()),
        (F::FIG10, "box plots of stop time, zone radii and fluency metrics (the paper's Fig. 10)".into()),
        (F::FIG11, "maximum commanded torque during stops per joint, limits drawn (Fig. 11)".into()),
        (F::PAIRED_CSV, crate::report::paired::pairs_csv_note()),
        (F::PAIRED_PNG, "the paired differences of paired.csv, mean and 95 % interval".into()),
        (F::POINTS, "one folder per sweep point (its runs.csv, summary.csv, table2.md and manifest)".into()),
        (F::SWEEP_CSV, crate::report::sweep::sweep_csv_note()),
        (F::SWEEP_PAIRED_CSV, crate::report::sweep::paired_csv_note()),
        (F::SWEEP_SLICES, "T-TIME, R-STOPS and the least clearance while moving against the axis `[sweep] lines_over` names, one row per combination of the other axes; mean per point with its 95 % bootstrap band".into()),
        (F::OBJECTIVE_CSV, objective.as_ref().map_or(String::new(), crate::report::objective::objective_note)),
        (F::LEADERBOARD, "a sweep over the human file: its approaches ranked over the scenarios (mean rank over the (scenario, task) blocks: finished runs by T-TIME, then unfinished ones by progress_pct; Friedman test, Nemenyi critical difference, a safety gate) and each scenario's figures".into()),
        (F::LEADERBOARD_PNG, "the leaderboard's critical-difference diagram: mean ranks, the Nemenyi CD, a bar under each group not told apart, unsafe approaches in red".into()),
        (F::OBJECTIVE_PNG, "each term of the objective and J against its x axis".into()),
        (F::TIMING_CSV, "machine-dependent timing of the batch: per approach the runs' simulated and wall seconds, decision-time percentiles [µs] and the shares of the runs' wall time per stage [%]; the row `all` is the whole batch, its run_wall_s the batch's wall time on `threads` threads".into()),
    ];
    let mut text = String::from("# Files of this results folder\n\nWritten by safezones; every CSV has one header line and no comment lines.\n\n");
    for (name, what) in entries {
        // timing.csv is listed whether or not this batch wrote one (a merge writes none), so the
        // folder's other files are the same bytes however it was produced.
        if name == F::TIMING_CSV {
            text.push_str(&format!("- `{name}` (written by `run`, not by `merge`): {what}\n"));
        } else if dir.join(name).exists() {
            text.push_str(&format!("- `{name}`: {what}\n"));
        }
    }
    write_atomic(&dir.join(F::README), text.as_bytes())
}

fn read_manifest(dir: &Path) -> Result<(PathBuf, toml::Table)> {
    let path = dir.join(F::MANIFEST);
    let text = std::fs::read_to_string(&path).map_err(Error::io(&path, "cannot read"))?;
    let table = parse_toml(&path, &text)?;
    Ok((path, table))
}

/// The grid of a sweep's results folder, or None for the folder of one experiment.
pub fn read_grid(dir: &Path) -> Result<Option<Grid>> {
    let (path, mut manifest) = read_manifest(dir)?;
    match manifest.remove("grid") {
        None => Ok(None),
        Some(g) => g.try_into().map(Some).map_err(|e: toml::de::Error| {
            Error::invalid(
                path,
                "grid",
                format!("{}; allowed: the grid `run` writes for a sweep", e.to_string().trim_end()),
            )
        }),
    }
}

/// Experiment name and approach names (in file order) recorded in a folder's manifest.
pub fn manifest_names(dir: &Path) -> Result<(String, Vec<String>)> {
    let (path, manifest) = read_manifest(dir)?;
    let exp = manifest.get("experiment");
    let name = exp.and_then(|e| e.get("experiment")).and_then(|e| e.get("name")).and_then(|n| n.as_str());
    let approaches: Option<Vec<String>> = exp
        .and_then(|e| e.get("approach"))
        .and_then(|a| a.as_array())
        .map(|a| a.iter().filter_map(|x| x.get("name").and_then(|n| n.as_str()).map(String::from)).collect());
    match (name, approaches) {
        (Some(n), Some(a)) if !a.is_empty() => Ok((n.to_string(), a)),
        _ => Err(Error::invalid(path, "experiment", "has no name or approaches; allowed: the manifest `run` writes")),
    }
}

/// The `[sweep.objective]` recorded in a sweep's manifest, if any.
fn read_objective(dir: &Path) -> Result<Option<ObjectiveSpec>> {
    let (path, manifest) = read_manifest(dir)?;
    let spec = manifest.get("experiment").and_then(|e| e.get("sweep")).and_then(|s| s.get("objective"));
    match spec {
        None => Ok(None),
        Some(o) => o.clone().try_into().map(Some).map_err(|e: toml::de::Error| {
            Error::invalid(path, "experiment.sweep.objective", e.to_string().trim_end().to_string())
        }),
    }
}

/// `safezones rescore`: the `[sweep.objective]` of `sweep` evaluated over the committed runs of
/// the sweep results folder `runs_dir`, without simulating: `objective.csv`, `objective.png` and a
/// `README.md` naming both into `out`. The folder's grid must be the sweep's own (its axes, and
/// every point's index and values, in order), so that J is the sweep's over runs of its points.
pub fn rescore(runs_dir: &Path, sweep: &super::sweep::Sweep, out: &Path) -> Result<Vec<PathBuf>> {
    let file = &sweep.file;
    let Some(spec) = sweep.base.sweep.as_ref().and_then(|s| s.objective.clone()) else {
        return Err(Error::invalid(
            file,
            "sweep.objective",
            "is missing; allowed: a sweep with an objective to evaluate",
        ));
    };
    let grid = read_grid(runs_dir)?.ok_or_else(|| {
        Error::invalid(runs_dir.join(F::MANIFEST), "grid", "is missing: the folder holds one experiment, not a sweep")
    })?;
    let own = sweep.grid();
    let axes = |g: &Grid| g.axis.iter().map(|a| (a.key.clone(), a.values.clone())).collect::<Vec<_>>();
    if axes(&grid) != axes(&own) || grid.point != own.point {
        return Err(Error::invalid(
            file,
            "sweep",
            format!(
                "expands to {} points on {:?}, and {} holds {} points on {:?} (or other values); allowed: the sweep \
                 whose runs the folder holds, with another objective",
                own.point.len(),
                own.axis.iter().map(|a| &a.key).collect::<Vec<_>>(),
                runs_dir.display(),
                grid.point.len(),
                grid.axis.iter().map(|a| &a.key).collect::<Vec<_>>()
            ),
        ));
    }
    let mut rows = Vec::with_capacity(grid.point.len());
    for p in &grid.point {
        rows.push(read_runs(&F::new(runs_dir).point(p.index).runs(), false)?);
    }
    let points: Vec<PointRows> =
        grid.point.iter().zip(&rows).map(|(p, r)| PointRows { index: p.index, values: &p.values, rows: r }).collect();
    let keys: Vec<String> = grid.axis.iter().map(|a| a.key.clone()).collect();
    std::fs::create_dir_all(out).map_err(Error::io(out, "cannot create folder"))?;
    let mut written = write_objective(out, &sweep.base.experiment.name, &spec, &grid, &keys, &points)?;
    let readme = format!(
        "# Files of this folder\n\nWritten by `safezones rescore {} --objective {} --out {}`: the objective of the \
         sweep file evaluated over the committed runs of the results folder, which were not simulated again; \
         every CSV has one header line and no comment lines.\n\n- `{}`: {}\n- `{}`: each term of the objective \
         and J against its x axis\n",
        runs_dir.display(),
        file.display(),
        out.display(),
        F::OBJECTIVE_CSV,
        crate::report::objective::objective_note(&spec),
        F::OBJECTIVE_PNG,
    );
    let path = out.join(F::README);
    write_atomic(&path, readme.as_bytes())?;
    written.push(path);
    Ok(written)
}

/// `objective.csv` and `objective.png` of a sweep with an objective.
fn write_objective(
    dir: &Path,
    name: &str,
    spec: &ObjectiveSpec,
    grid: &Grid,
    keys: &[String],
    points: &[PointRows],
) -> Result<Vec<PathBuf>> {
    let rows = objective::evaluate(spec, points);
    let csv = dir.join(F::OBJECTIVE_CSV);
    write_atomic(&csv, objective::objective_csv(keys, spec, &rows).as_bytes())?;
    let xi = keys.iter().position(|k| *k == spec.x).expect("checked when loaded");
    // Each axis's distinct values in order of appearance (a zipped or listed axis repeats them).
    let distinct: Vec<Vec<&toml::Value>> = (0..keys.len())
        .map(|i| {
            let mut d: Vec<&toml::Value> = Vec::new();
            for p in &grid.point {
                if !d.contains(&&p.values[i]) {
                    d.push(&p.values[i]);
                }
            }
            d
        })
        .collect();
    // The other axes that vary: the one with the fewest values (the last of a tie) spreads over
    // columns when there are two or more; the rest colour lines.
    let others: Vec<usize> = (0..keys.len()).filter(|&i| i != xi && distinct[i].len() > 1).collect();
    let column_axis = (others.len() > 1).then(|| *others.iter().rev().min_by_key(|&&i| distinct[i].len()).unwrap());
    let colour_axes: Vec<usize> = others.iter().copied().filter(|&i| Some(i) != column_axis).collect();
    let columns: Vec<String> = match column_axis {
        Some(c) => distinct[c].iter().map(|v| format!("{} = {}", keys[c], bare_text(v))).collect(),
        None => vec![String::new()],
    };
    let mut lines: Vec<ObjectiveLine> = Vec::new();
    for r in &rows {
        let label = colour_axes.iter().map(|&i| bare_text(&r.values[i])).collect::<Vec<_>>().join(", ");
        let column = column_axis.map_or(0, |c| distinct[c].iter().position(|v| **v == r.values[c]).unwrap_or(0));
        let x = r.values[xi].as_float().or_else(|| r.values[xi].as_integer().map(|i| i as f64));
        let x = x.unwrap_or_else(|| distinct[xi].iter().position(|v| **v == r.values[xi]).unwrap_or(0) as f64);
        let mut values: Vec<Option<f64>> = r.means.clone();
        values.extend(r.shares.iter().chain(&r.shares_eq).map(|s| Some(*s)));
        values.push(r.j);
        match lines.iter_mut().find(|l| l.label == label && l.column == column) {
            Some(l) => l.points.push((x, values)),
            None => lines.push(ObjectiveLine { label, column, points: vec![(x, values)] }),
        }
    }
    for l in &mut lines {
        l.points.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    // "(approach)" or "(approach, sims a-b)": the runs a term is taken over.
    let over = |r: crate::experiment::spec::TermRuns| match r.sims {
        None => format!("({})", r.approach(spec)),
        Some([a, b]) if a == b => format!("({}, sim {a})", r.approach(spec)),
        Some([a, b]) => format!("({}, sims {a}-{b})", r.approach(spec)),
    };
    let mut panels: Vec<ObjectivePanel> = spec
        .mean
        .iter()
        .map(|t| ObjectivePanel {
            title: format!("{} mean {}", over(t.runs()), t.metric),
            y_label: t.metric.to_string(),
            band: Some((t.target - t.scale, t.target + t.scale)),
            log: false,
        })
        .collect();
    panels.extend(spec.share_not.iter().map(|t| ObjectivePanel {
        title: format!("{} share {} ≠ {}", over(t.runs()), t.metric, t.value),
        y_label: "share".into(),
        band: Some((0.0, t.scale)),
        log: false,
    }));
    panels.extend(spec.share.iter().map(|t| ObjectivePanel {
        title: format!("{} share {} = {}", over(t.runs()), t.metric, t.value),
        y_label: "share".into(),
        band: Some((t.target - t.scale, t.target + t.scale)),
        log: false,
    }));
    let best = objective::chosen(&rows);
    panels.push(ObjectivePanel {
        title: match best {
            Some(b) => format!("J; minimum {:.3} at point {}", b.j.unwrap_or(f64::NAN), b.point),
            None => "J (no point has every run finished)".into(),
        },
        y_label: "J".into(),
        band: None,
        log: true,
    });
    let png = dir.join(F::OBJECTIVE_PNG);
    let colours = colour_axes.iter().map(|&i| keys[i].as_str()).collect::<Vec<_>>().join(", ");
    let title = format!("{name}: objective against {}, bands: target ± scale (lines: {colours})", spec.x);
    draw_objective(&png, &title, &spec.x, &columns, &panels, &lines)?;
    Ok(vec![csv, png])
}

/// Swept values on an x axis: at their value when all are numbers, else by label.
fn x_axis(values: &[&toml::Value]) -> XAxis {
    let numbers: Option<Vec<f64>> =
        values.iter().map(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64))).collect();
    match numbers {
        Some(n) => XAxis::Numbers(n),
        None => XAxis::Labels(values.iter().map(|v| axis_label(v)).collect()),
    }
}

/// `sweep-slices.png`: the axis `x_key` on the x axis, one row per combination of the other
/// axes' values (in grid order); a combination left out of the grid is a gap.
fn draw_slices(path: &Path, name: &str, x_key: &str, grid: &Grid, order: &[String], cells: &[SweepCell]) -> Result<()> {
    let xi = grid.axis.iter().position(|a| a.key == x_key).ok_or_else(|| {
        Error::invalid(
            path.with_file_name(F::MANIFEST),
            "grid.lines_over",
            format!("`{x_key}` is not an axis of the grid"),
        )
    })?;
    let others = |p: &GridPoint| -> Vec<toml::Value> {
        p.values.iter().enumerate().filter(|(i, _)| *i != xi).map(|(_, v)| v.clone()).collect()
    };
    let mut combos: Vec<Vec<toml::Value>> = Vec::new();
    for p in &grid.point {
        let c = others(p);
        if !combos.contains(&c) {
            combos.push(c);
        }
    }
    let xs = &grid.axis[xi].values;
    let other_keys: Vec<&str> =
        grid.axis.iter().enumerate().filter(|(i, _)| *i != xi).map(|(_, a)| a.key.as_str()).collect();
    let slices: Vec<Slice> = combos
        .iter()
        .map(|c| {
            let label =
                other_keys.iter().zip(c).map(|(k, v)| format!("{k} = {}", bare_text(v))).collect::<Vec<_>>().join(", ");
            let cells = xs
                .iter()
                .flat_map(|xv| {
                    let at = grid.point.iter().position(|p| &p.values[xi] == xv && &others(p) == c);
                    (0..order.len()).map(move |a| at.map(|k| &cells[k * order.len() + a]))
                })
                .collect();
            Slice { label, cells }
        })
        .collect();
    let x = x_axis(&xs.iter().collect::<Vec<_>>());
    draw_sweep_slices(path, &format!("{name}: against {x_key}"), x_key, &x, order, &slices)
}

/// A value as an x-axis label: its bare text, a file path by its file name without `.toml`
/// (a sweep over the human file reads `crossing`, not `../humans/suite/crossing.toml`).
fn axis_label(v: &toml::Value) -> String {
    match v.as_str() {
        Some(p) if p.contains('/') => {
            let name = p.rsplit('/').next().unwrap_or(p);
            name.strip_suffix(".toml").unwrap_or(name).to_string()
        }
        _ => bare_text(v),
    }
}

/// Writes the reports of a sweep's results folder from its points' `runs.csv`: each point's
/// `summary.csv` and `table2.md`, `sweep.csv`, `sweep-paired.csv` (every point against point 0,
/// run by run), and the figures (for one axis, or zipped axes,
/// `sweep-<key>.png`; for two crossed axes, `sweep-heatmap-<approach>.png`; with `[sweep]
/// lines_over`, `sweep-slices.png`; none for more).
/// Returns the files written at the top.
pub fn write_sweep_reports(dir: &Path) -> Result<Vec<PathBuf>> {
    let grid = read_grid(dir)?.ok_or_else(|| {
        Error::invalid(dir.join(F::MANIFEST), "grid", "is missing: the folder holds one experiment, not a sweep")
    })?;
    let (name, order) = manifest_names(dir)?;
    let mut rows = Vec::with_capacity(grid.point.len());
    for p in &grid.point {
        rows.push(write_summary(F::new(dir).point(p.index).dir(), &format!("{name}, point {}: Table 2", p.index))?);
    }
    let points: Vec<PointRows> =
        grid.point.iter().zip(&rows).map(|(p, r)| PointRows { index: p.index, values: &p.values, rows: r }).collect();
    let cells = sweep_cells(&points, &order);
    let keys: Vec<String> = grid.axis.iter().map(|a| a.key.clone()).collect();
    let csv = dir.join(F::SWEEP_CSV);
    write_atomic(&csv, sweep_csv(&keys, &cells).as_bytes())?;
    let mut written = vec![csv];
    if points.len() > 1 {
        let paired = dir.join(F::SWEEP_PAIRED_CSV);
        write_atomic(&paired, paired_csv(&keys, &paired_rows(&points, &order)).as_bytes())?;
        written.push(paired);
    }
    if let Some(spec) = read_objective(dir)? {
        written.extend(write_objective(dir, &name, &spec, &grid, &keys, &points)?);
    }
    // A sweep over the human file alone is a leaderboard: its approaches ranked over the
    // scenarios.
    if keys == ["experiment.human"] {
        let scenarios: Vec<Scenario> =
            grid.point.iter().zip(&rows).map(|(p, r)| Scenario { label: bare_text(&p.values[0]), rows: r }).collect();
        let gate = crate::report::manifest_gate(dir)?;
        let r = ranking(&scenarios, &order, gate);
        let path = dir.join(F::LEADERBOARD);
        let md = leaderboard_markdown(&format!("{name}: leaderboard"), &r, &scenarios, &order, gate);
        write_atomic(&path, md.as_bytes())?;
        written.push(path);
        if let (Some(cd), Some(f)) = (r.critical_difference, &r.friedman) {
            let entries: Vec<CdEntry> = r
                .standings
                .iter()
                .map(|s| CdEntry { label: s.approach.clone(), mean_rank: s.mean_rank, safe: s.safe })
                .collect();
            let title = format!(
                "{name}: mean rank over {} (scenario, task) blocks (finished by T-TIME, then unfinished by progress); Nemenyi CD at α = 0.05 (Friedman χ² = {:.1})",
                f.n, f.chi2
            );
            let png = dir.join(F::LEADERBOARD_PNG);
            draw_cd_diagram(&png, &title, &entries, cd)?;
            written.push(png);
        }
    }
    if grid.listed {
        // Points listed from an earlier sweep form no product to draw: sweep.csv (and the
        // objective's figure) hold them.
    } else if let Some(x_key) = &grid.lines_over {
        let path = dir.join(F::SWEEP_SLICES);
        draw_slices(&path, &name, x_key, &grid, &order, &cells)?;
        written.push(path);
    } else if grid.zip || grid.axis.len() == 1 {
        let first: Vec<&toml::Value> = grid.point.iter().map(|p| &p.values[0]).collect();
        let x = x_axis(&first);
        let path = F::new(dir).sweep_lines(&keys);
        draw_sweep_lines(&path, &keys.join(" / "), &x, &order, &cells)?;
        written.push(path);
    } else if grid.axis.len() == 2 {
        let labels = |a: &GridAxis| a.values.iter().map(bare_text).collect::<Vec<_>>();
        let (rows_l, cols_l) = (labels(&grid.axis[0]), labels(&grid.axis[1]));
        for (ai, approach) in order.iter().enumerate() {
            let map = |metric: Metric| -> Vec<Vec<Option<f64>>> {
                (0..rows_l.len())
                    .map(|i| {
                        (0..cols_l.len())
                            .map(|j| {
                                let cell = &cells[(i * cols_l.len() + j) * order.len() + ai];
                                cell.metric(metric).map(|s| s.summary.mean)
                            })
                            .collect()
                    })
                    .collect()
            };
            let maps = [
                Heatmap { title: "mean T-TIME [s]", values: map(Metric::TTime), decimals: 2 },
                Heatmap { title: "mean R-STOPS [no.]", values: map(Metric::RStops), decimals: 1 },
            ];
            let path = F::new(dir).sweep_heatmap(approach);
            let strategy = cells.get(ai).map_or("", |c| c.strategy.as_str());
            draw_sweep_heatmaps(
                &path,
                &format!("{name}: approach ({approach}) {strategy}, mean over each point's ok runs"),
                (&keys[0], &rows_l),
                (&keys[1], &cols_l),
                &maps,
            )?;
            written.push(path);
        }
    }
    write_folder_readme(dir)?;
    Ok(written)
}

/// `timing.csv`: per approach and in total, simulated seconds per wall second, the wall time
/// of one supervisor decision (p50, p99, max) \[µs\], and the shares of the runs' wall time
/// spent in the plant, the supervisor (decisions and zone tests), the controller and the
/// metrics \[%\]. Machine-dependent, so never in `runs.csv`.
/// Rows follow `order` (the experiment's approaches); approaches without runs in this batch
/// (all resumed, or another shard's) are left out.
pub fn write_timing(dir: &Path, timing: &BatchTiming, order: &[String], wall_s: f64, threads: usize) -> Result<String> {
    let mut text = String::from(
        "approach,strategy,runs,simulated_s,run_wall_s,sim_s_per_wall_s,tick_p50_us,tick_p99_us,tick_max_us,\
         plant_pct,supervisor_pct,controller_pct,metrics_pct,threads\n",
    );
    // Shares of the runs' wall time: the loop's stages and the metrics (the rest: bookkeeping).
    let shares = |runs: &[&crate::experiment::timing::ApproachTiming]| {
        let wall: f64 = runs.iter().map(|t| t.wall_s).sum::<f64>() * 1e9;
        let pct = |f: &dyn Fn(&crate::experiment::timing::ApproachTiming) -> u64| {
            100.0 * runs.iter().map(|t| f(t) as f64).sum::<f64>() / wall.max(1.0)
        };
        format!(
            "{:.1},{:.1},{:.1},{:.1}",
            pct(&|t| t.stages.plant),
            pct(&|t| t.stages.supervisor),
            pct(&|t| t.stages.controller),
            pct(&|t| t.metrics_ns)
        )
    };
    for a in order {
        let Some(t) = timing.approaches.iter().find(|t| &t.approach == a) else { continue };
        text.push_str(&format!(
            "{a},{},{},{:.3},{:.3},{:.2},{:.1},{:.1},{:.1},{},{threads}\n",
            t.strategy,
            t.runs,
            t.simulated_s,
            t.wall_s,
            t.simulated_s / t.wall_s,
            t.decision_us(0.5),
            t.decision_us(0.99),
            t.decision_us(1.0),
            shares(&[t])
        ));
    }
    let sim = timing.simulated_s();
    let all: Vec<&crate::experiment::timing::ApproachTiming> = timing.approaches.iter().collect();
    text.push_str(&format!(
        "all,,{},{sim:.3},{wall_s:.3},{:.2},,,,{},{threads}\n",
        timing.runs(),
        sim / wall_s,
        shares(&all)
    ));
    write_atomic(&dir.join(F::TIMING_CSV), text.as_bytes())?;
    write_folder_readme(dir)?;
    Ok(text)
}
