//! Sweep figures: for one axis, the fluency metrics and t_s against the swept value, one line
//! per approach with its confidence band; for two axes, heatmaps of T-TIME and R-STOPS per
//! approach. Statistics come from [`super::sweep`]; this module only draws.

use crate::metrics::Metric;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::boxplot::{COLOUR_NAMES, PALETTE};
use super::plot::{err, write_png, FONT};
use super::sweep::SweepCell;
use crate::error::Result;

/// Panels of the one-axis figure: (metric column, title, y label).
pub const LINE_PANELS: [(Metric, &str, &str); 6] = [
    (Metric::TsRms, "(a) stop time, RMS per run", "t_s [s]"),
    (Metric::TTime, "(b) T-TIME", "T-TIME [s]"),
    (Metric::RIdle, "(c) R-IDLE", "R-IDLE [%]"),
    (Metric::CActWs, "(d) C-ACT-WS", "C-ACT-WS [%]"),
    (Metric::RStops, "(e) R-STOPS", "R-STOPS [no.]"),
    (Metric::MinSepMoving, "(f) minimum clearance while moving", "clearance [m]"),
];

/// One approach's line: per x value, (x, mean, band low, band high), None where it has none.
type Line = Vec<Option<(f64, f64, f64, f64)>>;

/// Where the swept values go on the x axis: numbers at their value, anything else at its slot.
#[derive(Debug, Clone)]
pub enum XAxis {
    /// Numeric values, one per point.
    Numbers(Vec<f64>),
    /// Labels, one per point, at x = 0, 1, 2, …
    Labels(Vec<String>),
}

impl XAxis {
    fn x(&self, i: usize) -> f64 {
        match self {
            XAxis::Numbers(v) => v[i],
            XAxis::Labels(_) => i as f64,
        }
    }

    fn range(&self) -> (f64, f64) {
        match self {
            XAxis::Numbers(v) => {
                let (lo, hi) = v.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(*x), b.max(*x)));
                let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 };
                (lo - pad, hi + pad)
            }
            // Half a slot either side, so that the outer labels are not clipped.
            XAxis::Labels(l) => (-0.5, l.len().saturating_sub(1) as f64 + 0.5),
        }
    }
}

/// A tick value without float noise: six decimals at most, trailing zeros dropped.
fn tick_text(v: f64) -> String {
    let t = format!("{v:.6}");
    let t = t.trim_end_matches('0').trim_end_matches('.');
    if t == "-0" {
        "0".into()
    } else {
        t.into()
    }
}

fn legend(approaches: &[String]) -> String {
    approaches
        .iter()
        .enumerate()
        .map(|(i, a)| format!("({a}) {}", COLOUR_NAMES[i % COLOUR_NAMES.len()]))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The one-axis figure. `cells` holds every (point, approach), point by point in x order and
/// approaches in the order of `approaches` within a point (as [`super::sweep::sweep_cells`]
/// makes them); `x` has one entry per point.
pub fn draw_sweep_lines(
    path: &Path,
    x_label: &str,
    x: &XAxis,
    approaches: &[String],
    cells: &[SweepCell],
) -> Result<()> {
    let n_points = cells.len() / approaches.len().max(1);
    write_png(path, (1500, 1000), |root| {
        let (top, body) = root.split_vertically(36);
        let title =
            format!("Sweep over {x_label}: mean per point with its 95 % bootstrap band; {}", legend(approaches));
        let size = super::cd_plot::fitted_size(&title, 1500 - 24, 19);
        top.draw(&Text::new(title, (12, 8), (FONT, size))).map_err(err)?;
        for (area, (metric, title, y_label)) in body.split_evenly((2, 3)).iter().zip(LINE_PANELS) {
            let series = lines(approaches.len(), n_points, x, metric, |p, i| {
                let cell = &cells[p * approaches.len() + i];
                debug_assert_eq!(cell.approach, approaches[i]);
                Some(cell)
            });
            draw_line_panel(area, title, y_label, x_label, x, &series)?;
        }
        Ok(())
    })
}

/// One [`Line`] of `metric` per approach over `n_x` x values: `cell(j, a)` is approach `a`'s
/// cell at x value `j` (None: a gap).
fn lines<'a>(
    approaches: usize,
    n_x: usize,
    x: &XAxis,
    metric: Metric,
    cell: impl Fn(usize, usize) -> Option<&'a SweepCell>,
) -> Vec<Line> {
    (0..approaches)
        .map(|a| {
            (0..n_x)
                .map(|j| {
                    let s = cell(j, a)?.metric(metric)?;
                    Some((x.x(j), s.summary.mean, s.mean_ci.0, s.mean_ci.1))
                })
                .collect()
        })
        .collect()
}

fn draw_line_panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    title: &str,
    y_label: &str,
    x_label: &str,
    x: &XAxis,
    series: &[Line],
) -> std::result::Result<(), String> {
    let ys = series.iter().flatten().flatten().flat_map(|(_, m, lo, hi)| [*m, *lo, *hi]);
    let (mut lo, mut hi) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    let pad = if hi > lo { 0.08 * (hi - lo) } else { 0.5_f64.max(0.1 * hi.abs()) };
    let (x0, x1) = x.range();
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 19))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(x0..x1, (lo - pad)..(hi + pad))
        .map_err(err)?;
    let mut mesh = chart.configure_mesh();
    // Each point's label within its share of the plot's width (the area less the y labels and
    // margins), a few pixels apart.
    // When a share holds too little of a label to tell the points apart, the points are
    // numbered as in sweep.csv's `point` column instead, and the axis says so.
    let plot_width = area.dim_in_pixel().0.saturating_sub(80);
    let mut x_desc = x_label.to_string();
    let labels = match x {
        XAxis::Labels(l) => {
            let share = (plot_width / l.len().max(1) as u32).saturating_sub(6);
            let cut: Vec<String> = l.iter().map(|t| super::cd_plot::fitted_label(t, share, 14)).collect();
            if cut.iter().any(|c| c.ends_with('…') && c.chars().count() < 5) {
                x_desc = format!("point of sweep.csv ({x_label})");
                Some((0..l.len()).map(|i| i.to_string()).collect::<Vec<_>>())
            } else {
                Some(cut)
            }
        }
        XAxis::Numbers(_) => None,
    };
    let x_desc = super::cd_plot::fitted_label(&x_desc, plot_width, 15);
    let formatter = move |v: &f64| match &labels {
        Some(l) => {
            let i = v.round();
            if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < l.len() {
                l[i as usize].clone()
            } else {
                String::new()
            }
        }
        None => tick_text(*v),
    };
    if let XAxis::Labels(l) = x {
        mesh.x_labels(l.len().max(1) * 2 + 1);
    }
    mesh.x_label_formatter(&formatter)
        .x_desc(x_desc)
        .y_desc(y_label)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 15))
        .draw()
        .map_err(err)?;
    for (i, s) in series.iter().enumerate() {
        let c = PALETTE[i % PALETTE.len()];
        // Runs of consecutive points with a value: a gap where a point has none.
        for run in s.split(|p| p.is_none()).filter(|r| !r.is_empty()) {
            let pts: Vec<(f64, f64, f64, f64)> = run.iter().flatten().copied().collect();
            let band: Vec<(f64, f64)> =
                pts.iter().map(|p| (p.0, p.3)).chain(pts.iter().rev().map(|p| (p.0, p.2))).collect();
            chart.draw_series(std::iter::once(Polygon::new(band, c.mix(0.2).filled()))).map_err(err)?;
            chart.draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), c.stroke_width(2))).map_err(err)?;
            chart.draw_series(pts.iter().map(|p| Circle::new((p.0, p.1), 4, c.filled()))).map_err(err)?;
        }
    }
    Ok(())
}

/// A heatmap's grid: `values[i][j]` at row label `rows[i]` (first axis) and column `cols[j]`.
pub struct Heatmap<'a> {
    /// Panel title.
    pub title: &'a str,
    /// Values, rows × columns (None: no value).
    pub values: Vec<Vec<Option<f64>>>,
    /// Decimals of the printed values.
    pub decimals: usize,
}

/// The two-axis figure of one approach: one heatmap panel per entry of `maps`.
pub fn draw_sweep_heatmaps(
    path: &Path,
    title: &str,
    (row_key, rows): (&str, &[String]),
    (col_key, cols): (&str, &[String]),
    maps: &[Heatmap],
) -> Result<()> {
    write_png(path, (750 * maps.len().max(1) as u32, 700), |root| {
        let (top, body) = root.split_vertically(36);
        top.draw(&Text::new(title.to_string(), (12, 8), (FONT, 19))).map_err(err)?;
        for (area, map) in body.split_evenly((1, maps.len().max(1))).iter().zip(maps) {
            draw_heatmap(area, map, (row_key, rows), (col_key, cols))?;
        }
        Ok(())
    })
}

fn draw_heatmap(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    map: &Heatmap,
    (row_key, rows): (&str, &[String]),
    (col_key, cols): (&str, &[String]),
) -> std::result::Result<(), String> {
    let all: Vec<f64> = map.values.iter().flatten().flatten().copied().collect();
    let (lo, hi) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
    let mut chart = ChartBuilder::on(area)
        .caption(map.title, (FONT, 19))
        .margin(10)
        .x_label_area_size(45)
        .y_label_area_size(90)
        .build_cartesian_2d(-0.5f64..(cols.len() as f64 - 0.5), -0.5f64..(rows.len() as f64 - 0.5))
        .map_err(err)?;
    let (cl, rl) = (cols.to_vec(), rows.to_vec());
    let label = |names: Vec<String>| {
        move |v: &f64| {
            let i = v.round();
            if (v - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() {
                names[i as usize].clone()
            } else {
                String::new()
            }
        }
    };
    let (fx, fy) = (label(cl), label(rl));
    chart
        .configure_mesh()
        .disable_mesh()
        .x_labels(cols.len() * 2 + 1)
        .y_labels(rows.len() * 2 + 1)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .x_desc(col_key)
        .y_desc(row_key)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 15))
        .draw()
        .map_err(err)?;
    // Viridis-like ramp from dark blue (low) to yellow (high).
    let ramp = |t: f64| {
        let stops =
            [(68.0, 1.0, 84.0), (59.0, 82.0, 139.0), (33.0, 145.0, 140.0), (94.0, 201.0, 98.0), (253.0, 231.0, 37.0)];
        let s = t.clamp(0.0, 1.0) * (stops.len() - 1) as f64;
        let (i, f) = ((s.floor() as usize).min(stops.len() - 2), s - s.floor().min((stops.len() - 2) as f64));
        let mix = |a: f64, b: f64| (a + f * (b - a)).round() as u8;
        RGBColor(mix(stops[i].0, stops[i + 1].0), mix(stops[i].1, stops[i + 1].1), mix(stops[i].2, stops[i + 1].2))
    };
    for (i, row) in map.values.iter().enumerate() {
        for (j, v) in row.iter().enumerate() {
            let (x, y) = (j as f64, i as f64);
            let (fill, text) = match v {
                Some(v) => {
                    let t = if hi > lo { (v - lo) / (hi - lo) } else { 0.5 };
                    (ramp(t), format!("{v:.*}", map.decimals))
                }
                None => (RGBColor(220, 220, 220), "-".to_string()),
            };
            chart
                .draw_series(std::iter::once(Rectangle::new([(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)], fill.filled())))
                .map_err(err)?;
            let luminance = 0.299 * fill.0 as f64 + 0.587 * fill.1 as f64 + 0.114 * fill.2 as f64;
            let ink = if luminance > 140.0 { BLACK } else { WHITE };
            let style =
                TextStyle::from((FONT, 16).into_font()).color(&ink).pos(plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Center,
                    plotters::style::text_anchor::VPos::Center,
                ));
            chart.draw_series(std::iter::once(Text::new(text, (x, y), style))).map_err(err)?;
        }
    }
    Ok(())
}

/// One panel row of the objective figure: a title, a y label, a band to draw (target ± scale,
/// or [0, scale] for a share) and whether y is drawn on a log10 scale.
pub struct ObjectivePanel {
    /// Title.
    pub title: String,
    /// Y label.
    pub y_label: String,
    /// Horizontal band (lo, hi), e.g. the paper's mean ± its standard deviation.
    pub band: Option<(f64, f64)>,
    /// log10 of the value is drawn (values ≤ 0 are left out).
    pub log: bool,
}

/// One line of the objective figure: its label, the column it is drawn in, and per point
/// along x one value per panel (None: no value).
pub struct ObjectiveLine {
    /// Legend text.
    pub label: String,
    /// Column (e.g. a placement).
    pub column: usize,
    /// (x, one value per panel).
    pub points: Vec<(f64, Vec<Option<f64>>)>,
}

/// The objective's landscape: rows = panels, columns = `columns` titles, lines coloured in
/// order of first appearance of their label.
pub fn draw_objective(
    path: &Path,
    title: &str,
    x_label: &str,
    columns: &[String],
    panels: &[ObjectivePanel],
    lines: &[ObjectiveLine],
) -> Result<()> {
    let mut labels: Vec<&str> = Vec::new();
    for l in lines {
        if !labels.contains(&l.label.as_str()) {
            labels.push(&l.label);
        }
    }
    let colour = |label: &str| PALETTE[labels.iter().position(|l| *l == label).unwrap_or(0) % PALETTE.len()];
    let legend: Vec<String> =
        labels.iter().enumerate().map(|(i, l)| format!("{l} {}", COLOUR_NAMES[i % COLOUR_NAMES.len()])).collect();
    let n_cols = columns.len().max(1);
    write_png(path, (620 * n_cols as u32, 40 + 330 * panels.len().max(1) as u32), |root| {
        let (top, body) = root.split_vertically(40);
        top.draw(&Text::new(format!("{title}; {}", legend.join(", ")), (12, 10), (FONT, 18))).map_err(err)?;
        let areas = body.split_evenly((panels.len().max(1), n_cols));
        for (r, panel) in panels.iter().enumerate() {
            let y = |v: f64| if panel.log { (v > 0.0).then(|| v.log10()) } else { Some(v) };
            for (c, column) in columns.iter().enumerate() {
                let series: Vec<(&str, Vec<(f64, f64)>)> = lines
                    .iter()
                    .filter(|l| l.column == c)
                    .map(|l| (l.label.as_str(), l.points.iter().filter_map(|(x, v)| Some((*x, y(v[r]?)?))).collect()))
                    .collect();
                let xs = lines.iter().flat_map(|l| l.points.iter().map(|p| p.0));
                let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| (a.min(x), b.max(x)));
                let ys = series.iter().flat_map(|s| s.1.iter().map(|p| p.1));
                let band = panel.band.and_then(|(lo, hi)| Some((y(lo).unwrap_or(f64::NAN), y(hi)?)));
                let extra = band.iter().flat_map(|b| [b.0, b.1]).filter(|v| v.is_finite());
                let (lo, hi) =
                    ys.chain(extra).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
                let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
                let pad = if hi > lo { 0.06 * (hi - lo) } else { 0.5 };
                let (x0, x1) = if x0.is_finite() { (x0, x1.max(x0 + 1e-9)) } else { (0.0, 1.0) };
                let xpad = 0.03 * (x1 - x0);
                let caption =
                    if columns.len() > 1 { format!("{}, {column}", panel.title) } else { panel.title.clone() };
                let mut chart = ChartBuilder::on(&areas[r * n_cols + c])
                    .caption(caption, (FONT, 17))
                    .margin(8)
                    .x_label_area_size(36)
                    .y_label_area_size(56)
                    .build_cartesian_2d((x0 - xpad)..(x1 + xpad), (lo - pad)..(hi + pad))
                    .map_err(err)?;
                let y_desc = if panel.log { format!("log10 {}", panel.y_label) } else { panel.y_label.clone() };
                // No minor grid: a figure of many panels stays small (and legible).
                chart
                    .configure_mesh()
                    .light_line_style(WHITE)
                    .x_desc(x_label)
                    .y_desc(y_desc)
                    .x_label_formatter(&|v| tick_text(*v))
                    .label_style((FONT, 13))
                    .axis_desc_style((FONT, 14))
                    .draw()
                    .map_err(err)?;
                if let Some((b0, b1)) = band {
                    let b0 = if b0.is_finite() { b0 } else { lo - pad };
                    chart
                        .draw_series(std::iter::once(Rectangle::new(
                            [(x0 - xpad, b0), (x1 + xpad, b1)],
                            RGBColor(120, 120, 120).mix(0.18).filled(),
                        )))
                        .map_err(err)?;
                }
                for (label, pts) in &series {
                    let col = colour(label);
                    chart.draw_series(LineSeries::new(pts.iter().copied(), col.stroke_width(2))).map_err(err)?;
                    chart.draw_series(pts.iter().map(|p| Circle::new(*p, 3, col.filled()))).map_err(err)?;
                }
            }
        }
        Ok(())
    })
}

/// One panel of the paired figure: a title and, per pair (its label), the mean difference
/// and its interval (None: no value).
pub struct PairedPanel {
    /// Title (the metric and its unit).
    pub title: String,
    /// One entry per pair.
    pub pairs: Vec<PairedPoint>,
}

/// A pair's label, its mean difference and the interval (None: no value).
pub type PairedPoint = (String, Option<f64>, Option<(f64, f64)>);

/// The paired figure: one panel per metric side by side, one row per pair (named at the left
/// of the first panel, the first pair on top), each a point at its mean difference with its
/// interval as an error bar, and the zero line.
pub fn draw_paired(path: &Path, title: &str, panels: &[PairedPanel]) -> Result<()> {
    const PANEL_W: u32 = 360;
    let n = panels.first().map_or(0, |p| p.pairs.len());
    let longest = panels.first().map_or(0, |p| p.pairs.iter().map(|q| q.0.chars().count()).max().unwrap_or(0));
    let label_w = 24 + 8 * longest as u32;
    let width = label_w + PANEL_W * panels.len().max(1) as u32;
    let height = 36 + 90 + 34 * n.max(1) as u32;
    write_png(path, (width, height), |root| {
        let (top, body) = root.split_vertically(36);
        top.draw(&Text::new(title.to_string(), (12, 8), (FONT, 18))).map_err(err)?;
        let mut rest = body;
        for (j, panel) in panels.iter().enumerate() {
            let w = if j == 0 { label_w + PANEL_W } else { PANEL_W };
            let (area, right) = rest.split_horizontally(w);
            rest = right;
            let xs =
                panel.pairs.iter().flat_map(|(_, m, ci)| m.iter().copied().chain(ci.iter().flat_map(|c| [c.0, c.1])));
            let (lo, hi) = xs.chain([0.0]).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
            let pad = if hi > lo { 0.08 * (hi - lo) } else { 0.5 };
            let labels: Vec<String> = panel.pairs.iter().map(|p| p.0.clone()).collect();
            let m = labels.len();
            // Row i (from the top) sits at y = m − 1 − i.
            let row_y = |i: usize| (m - 1 - i) as f64;
            let mut chart = ChartBuilder::on(&area)
                .caption(&panel.title, (FONT, 17))
                .margin(10)
                .x_label_area_size(44)
                .y_label_area_size(if j == 0 { label_w } else { 8 })
                .build_cartesian_2d((lo - pad)..(hi + pad), -0.5..(m as f64 - 0.5))
                .map_err(err)?;
            let formatter = |v: &f64| {
                let y = v.round();
                let first = j == 0 && (v - y).abs() < 1e-6 && y >= 0.0 && (y as usize) < m;
                if first {
                    labels[m - 1 - y as usize].clone()
                } else {
                    String::new()
                }
            };
            chart
                .configure_mesh()
                .light_line_style(WHITE)
                .y_labels(2 * m + 1)
                .y_label_formatter(&formatter)
                .x_labels(6)
                .x_desc("first − second")
                .label_style((FONT, 14))
                .axis_desc_style((FONT, 15))
                .draw()
                .map_err(err)?;
            chart
                .draw_series(LineSeries::new([(0.0, -0.5), (0.0, m as f64 - 0.5)], BLACK.stroke_width(1)))
                .map_err(err)?;
            for (i, (_, mean, ci)) in panel.pairs.iter().enumerate() {
                let c = PALETTE[i % PALETTE.len()];
                let y = row_y(i);
                if let Some((a, b)) = ci {
                    chart
                        .draw_series(std::iter::once(PathElement::new(vec![(*a, y), (*b, y)], c.stroke_width(3))))
                        .map_err(err)?;
                    for x in [a, b] {
                        chart
                            .draw_series(std::iter::once(PathElement::new(
                                vec![(*x, y - 0.18), (*x, y + 0.18)],
                                c.stroke_width(2),
                            )))
                            .map_err(err)?;
                    }
                }
                if let Some(mean) = mean {
                    chart.draw_series(std::iter::once(Circle::new((*mean, y), 6, c.filled()))).map_err(err)?;
                }
            }
        }
        Ok(())
    })
}

/// Panels of each row of the slices figure: (metric column, title, y label).
pub const SLICE_PANELS: [(Metric, &str, &str); 3] = [
    (Metric::TTime, "T-TIME", "T-TIME [s]"),
    (Metric::RStops, "R-STOPS", "R-STOPS [no.]"),
    (Metric::MinSepMoving, "minimum clearance while moving", "clearance [m]"),
];

/// One row of the slices figure: the other axes' values, and its cells, x value by x value
/// and approaches in order within one (None: no such point, e.g. skipped).
pub struct Slice<'a> {
    /// The other axes' values, as `key = value, …`.
    pub label: String,
    /// `cells[j * approaches + a]`: x value `j`, approach `a`.
    pub cells: Vec<Option<&'a SweepCell>>,
}

/// A product of several axes against one of them (`[sweep] lines_over`): one row of
/// [`SLICE_PANELS`] per combination of the other axes, one line per approach with its band.
pub fn draw_sweep_slices(
    path: &Path,
    title: &str,
    x_label: &str,
    x: &XAxis,
    approaches: &[String],
    slices: &[Slice],
) -> Result<()> {
    const ROW: u32 = 300;
    let height = 40 + ROW * slices.len().max(1) as u32;
    write_png(path, (1500, height), |root| {
        let (top, body) = root.split_vertically(40);
        let title = format!("{title}: mean per point with its 95 % bootstrap band; {}", legend(approaches));
        let size = super::cd_plot::fitted_size(&title, 1500 - 24, 19);
        top.draw(&Text::new(title, (12, 10), (FONT, size))).map_err(err)?;
        for (row, slice) in body.split_evenly((slices.len().max(1), 1)).iter().zip(slices) {
            let (label, panels) = row.split_vertically(26);
            label.draw(&Text::new(slice.label.clone(), (12, 4), (FONT, 17))).map_err(err)?;
            for (area, (metric, panel_title, y_label)) in panels.split_evenly((1, 3)).iter().zip(SLICE_PANELS) {
                let n_x = slice.cells.len() / approaches.len().max(1);
                let series = lines(approaches.len(), n_x, x, metric, |j, a| slice.cells[j * approaches.len() + a]);
                draw_line_panel(area, panel_title, y_label, x_label, x, &series)?;
            }
        }
        Ok(())
    })
}
