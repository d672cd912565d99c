//! Box plots of the paper's Fig. 10 (stop time, zone radii, fluency metrics) and Fig. 11 (max
//! stop torque per joint). Statistics come from [`crate::metrics::stats::box_stats`]; this
//! module only draws.

use crate::metrics::Metric;
use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::csv::RunRow;
use super::plot::{err, write_png, FONT};
use crate::error::Result;
use crate::metrics::stats::box_stats;
use crate::sim::RunStatus;

/// How many colours the palette cycles through.
pub const N_COLOURS: usize = 7;

/// Colours of approaches (or joints) 1, 2, 3, … (cycled).
pub const PALETTE: [RGBColor; N_COLOURS] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

/// Names of the [`PALETTE`] colours, for legends in titles.
pub const COLOUR_NAMES: [&str; N_COLOURS] = ["blue", "orange", "green", "red", "purple", "brown", "pink"];

/// One box: its x slot, the data, the colour.
struct BoxItem {
    x: f64,
    values: Vec<f64>,
    color: RGBColor,
}

/// A panel of boxes: x tick labels at integer slots, optional horizontal reference lines.
fn draw_panel(
    area: &DrawingArea<BitMapBackend<'_>, Shift>,
    title: &str,
    y_label: &str,
    slots: &[String],
    items: &[BoxItem],
    references: &[(f64, f64, f64, String)],
) -> std::result::Result<(), String> {
    let all: Vec<f64> =
        items.iter().flat_map(|b| b.values.iter().copied()).chain(references.iter().map(|r| r.2)).collect();
    let (mut lo, mut hi) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(*v), b.max(*v)));
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    let pad = if hi > lo { 0.08 * (hi - lo) } else { 0.5_f64.max(0.1 * hi.abs()) };
    let (y0, y1) = (lo - pad, hi + pad);
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 19))
        .margin(10)
        .x_label_area_size(35)
        .y_label_area_size(60)
        .build_cartesian_2d(-0.6f64..(slots.len() as f64 - 0.4), y0..y1)
        .map_err(err)?;
    let labels = slots.to_vec();
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(slots.len().max(1) * 2 + 1)
        .x_label_formatter(&move |x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < labels.len() {
                labels[i as usize].clone()
            } else {
                String::new()
            }
        })
        .y_desc(y_label)
        .label_style((FONT, 14))
        .axis_desc_style((FONT, 15))
        .draw()
        .map_err(err)?;
    for (x0, x1, y, label) in references {
        chart
            .draw_series(std::iter::once(PathElement::new(
                vec![(*x0, *y), (*x1, *y)],
                ShapeStyle::from(&BLACK).stroke_width(2),
            )))
            .map_err(err)?;
        let above = (*x0, *y + 0.025 * (y1 - y0));
        chart.draw_series(std::iter::once(Text::new(label.clone(), above, (FONT, 15)))).map_err(err)?;
    }
    let half = 0.09;
    for b in items {
        let Some(s) = box_stats(&b.values) else { continue };
        let c = b.color;
        let (xl, xr) = (b.x - half, b.x + half);
        chart
            .draw_series(std::iter::once(Rectangle::new([(xl, s.q1), (xr, s.q3)], c.mix(0.35).filled())))
            .map_err(err)?;
        chart.draw_series(std::iter::once(Rectangle::new([(xl, s.q1), (xr, s.q3)], c.stroke_width(2)))).map_err(err)?;
        chart
            .draw_series(std::iter::once(PathElement::new(vec![(xl, s.median), (xr, s.median)], BLACK.stroke_width(3))))
            .map_err(err)?;
        for (from, to) in [(s.q1, s.whisker_lo), (s.q3, s.whisker_hi)] {
            chart
                .draw_series(std::iter::once(PathElement::new(vec![(b.x, from), (b.x, to)], c.stroke_width(2))))
                .map_err(err)?;
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(b.x - half / 2.0, to), (b.x + half / 2.0, to)],
                    c.stroke_width(2),
                )))
                .map_err(err)?;
        }
        chart.draw_series(s.outliers.iter().map(|v| Circle::new((b.x, *v), 3, c.stroke_width(1)))).map_err(err)?;
    }
    Ok(())
}

fn column(rows: &[RunRow], approach: &str, metric: Metric) -> Vec<f64> {
    rows.iter().filter(|r| r.approach == approach && r.status == RunStatus::Ok).filter_map(|r| r.get(metric)).collect()
}

/// Fig. 10: (a) RMS stop time, (b) RMS zone radius per capsule, (c) T-TIME, (d) R-IDLE,
/// (e) C-ACT-WS, (f) R-STOPS, one box per approach (approaches whose t_s and radii never vary,
/// like the static one, are left out of a and b as in the paper).
pub fn draw_fig10(rows: &[RunRow], approaches: &[String], path: &Path) -> Result<()> {
    let color = |i: usize| PALETTE[i % PALETTE.len()];
    let varies = |a: &str| {
        let v = column(rows, a, Metric::RszRms(0));
        v.iter().any(|x| (x - v[0]).abs() > 1e-9)
    };
    let dynamic: Vec<(usize, &String)> = approaches.iter().enumerate().filter(|(_, a)| varies(a)).collect();
    write_png(path, (1500, 1000), |root| {
        let panels = root.split_evenly((2, 3));
        let per_approach = |metric: Metric| -> Vec<BoxItem> {
            approaches
                .iter()
                .enumerate()
                .map(|(i, a)| BoxItem { x: i as f64, values: column(rows, a, metric), color: color(i) })
                .collect()
        };
        let names: Vec<String> = approaches.iter().map(|a| format!("({a})")).collect();
        let dyn_names: Vec<String> = dynamic.iter().map(|(_, a)| format!("({a})")).collect();
        let ts: Vec<BoxItem> = dynamic
            .iter()
            .enumerate()
            .map(|(slot, (i, a))| BoxItem { x: slot as f64, values: column(rows, a, Metric::TsRms), color: color(*i) })
            .collect();
        draw_panel(&panels[0], "(a) stop time, RMS per run", "t_s [s]", &dyn_names, &ts, &[])?;
        let mut radii = Vec::new();
        let n = dynamic.len().max(1) as f64;
        for k in 0..4 {
            for (j, (i, a)) in dynamic.iter().enumerate() {
                let x = k as f64 + (j as f64 - (n - 1.0) / 2.0) * 0.25;
                radii.push(BoxItem { x, values: column(rows, a, Metric::RszRms(k)), color: color(*i) });
            }
        }
        let caps: Vec<String> = (1..=4).map(|k| format!("r_SZ,{k}")).collect();
        let legend = dynamic
            .iter()
            .map(|(i, a)| format!("({a}) {}", COLOUR_NAMES[i % COLOUR_NAMES.len()]))
            .collect::<Vec<_>>()
            .join(", ");
        let title = format!("(b) safety-zone radii, RMS per run: {legend}");
        draw_panel(&panels[1], &title, "r_SZ [m]", &caps, &radii, &[])?;
        draw_panel(&panels[2], "(c) T-TIME", "T-TIME [s]", &names, &per_approach(Metric::TTime), &[])?;
        draw_panel(&panels[3], "(d) R-IDLE", "R-IDLE [%]", &names, &per_approach(Metric::RIdle), &[])?;
        draw_panel(&panels[4], "(e) C-ACT-WS", "C-ACT-WS [%]", &names, &per_approach(Metric::CActWs), &[])?;
        draw_panel(&panels[5], "(f) R-STOPS", "R-STOPS [no.]", &names, &per_approach(Metric::RStops), &[])?;
        Ok(())
    })
}

/// Fig. 11: maximum |commanded torque| during stops, per joint and approach, with the limits
/// (one per joint of the robot).
pub fn draw_fig11(rows: &[RunRow], approaches: &[String], tau_max: &[f64], path: &Path) -> Result<()> {
    let color = |i: usize| PALETTE[i % PALETTE.len()];
    write_png(path, (1500, 650), |root| {
        let n = approaches.len().max(1) as f64;
        let mut items = Vec::new();
        for j in 0..tau_max.len() {
            for (i, a) in approaches.iter().enumerate() {
                let x = j as f64 + (i as f64 - (n - 1.0) / 2.0) * 0.25;
                items.push(BoxItem { x, values: column(rows, a, Metric::TauStopMax(j)), color: color(i) });
            }
        }
        let joints: Vec<String> = (1..=tau_max.len()).map(|j| format!("joint {j}")).collect();
        let limits: Vec<(f64, f64, f64, String)> = (0..tau_max.len())
            .map(|j| (j as f64 - 0.45, j as f64 + 0.45, tau_max[j], format!("limit {} N·m", tau_max[j])))
            .collect();
        let legend = approaches
            .iter()
            .enumerate()
            .map(|(i, a)| format!("({a}) {}", COLOUR_NAMES[i % COLOUR_NAMES.len()]))
            .collect::<Vec<_>>()
            .join(", ");
        let title = format!("Maximum |torque| during a stop, per run: {legend}");
        draw_panel(root, &title, "max |tau| while stopping [N·m]", &joints, &items, &limits)
    })
}
