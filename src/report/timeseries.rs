//! One run's time series: `trace.csv` and plots in the style of the paper's Fig. 7 (joint
//! positions, velocities, torques, zone radii, stop time; stops shaded, waypoints marked),
//! Fig. 8 (human position and heading) and Fig. 6/9 (frames of robot, zones and human).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::boxplot::PALETTE;
use super::plot::{err, stadium, write_png, FONT};
use crate::error::Result;
use crate::human::HumanModel;
use crate::io::write_atomic;
use crate::robot::{capsule_segments, forward_kinematics, RobotModel};
use crate::sim::Trace;

/// Zone radii and stop time of the latest decision at every step (held between ticks).
pub(crate) fn held_decisions(trace: &Trace) -> Vec<Option<([f64; 4], f64)>> {
    let mut out = Vec::with_capacity(trace.t.len());
    let mut k = 0;
    let mut current = None;
    for &t in &trace.t {
        while k < trace.ticks.len() && trace.ticks[k].t <= t + 1e-12 {
            current = trace.ticks[k].decision.map(|d| (d.radii_m, d.stop_time_s())).or(current);
            k += 1;
        }
        out.push(current);
    }
    out
}

/// A column of one run's time series: numbers (None where a value does not exist, an empty
/// cell in `trace.csv`) or text.
#[derive(Debug, Clone, PartialEq)]
pub enum TraceColumn {
    /// One number per plant step.
    Numbers(Vec<Option<f64>>),
    /// One text per plant step.
    Text(Vec<&'static str>),
}

/// The columns of `trace.csv`, in order, one value per plant step: t, the measured and
/// reference joint positions, velocities and commanded torques of each of the robot's `dof`
/// joints, the latest
/// decision's four zone radii and t_s (held between ticks; none before the first), the
/// supervisor's mode, the human's position and heading, and the path speed κ.
pub fn trace_columns(trace: &Trace, human: &HumanModel, dof: usize) -> Vec<(String, TraceColumn)> {
    let n = trace.t.len();
    let numbers = |f: &dyn Fn(usize) -> Option<f64>| TraceColumn::Numbers((0..n).map(f).collect());
    let mut cols = vec![("t_s".to_string(), numbers(&|i| Some(trace.t[i])))];
    let joints: [(&str, &Vec<crate::JointVec>); 4] =
        [("q_rad_", &trace.q), ("qd_rad_", &trace.q_d), ("dq_radps_", &trace.dq), ("tau_nm_", &trace.tau_cmd)];
    for (prefix, series) in joints {
        cols.extend((0..dof).map(|j| (format!("{prefix}{}", j + 1), numbers(&|i| Some(series[i][j])))));
    }
    let held = held_decisions(trace);
    for k in 0..4 {
        cols.push((format!("rsz_m_{}", k + 1), numbers(&|i| held[i].map(|(r, _)| r[k]))));
    }
    cols.push(("ts_s".into(), numbers(&|i| held[i].map(|(_, ts)| ts))));
    cols.push(("mode".into(), TraceColumn::Text(trace.mode.iter().map(|m| m.as_str()).collect())));
    let bodies: Vec<_> = trace.t.iter().map(|&t| *human.state_at(t).body()).collect();
    cols.push(("human_x_m".into(), numbers(&|i| Some(bodies[i].x))));
    cols.push(("human_y_m".into(), numbers(&|i| Some(bodies[i].y))));
    cols.push(("human_z_m".into(), numbers(&|_| Some(human.floor_z))));
    cols.push(("human_heading_rad".into(), numbers(&|i| Some(bodies[i].heading))));
    cols.push(("path_speed".into(), numbers(&|i| Some(trace.speed[i]))));
    cols
}

/// `trace.csv`: one row per plant step, the columns of [`trace_columns`].
pub fn trace_csv(trace: &Trace, human: &HumanModel, dof: usize) -> String {
    let cols = trace_columns(trace, human, dof);
    let mut text = cols.iter().map(|(name, _)| name.as_str()).collect::<Vec<_>>().join(",");
    text.push('\n');
    for i in 0..trace.t.len() {
        for (k, (_, col)) in cols.iter().enumerate() {
            if k > 0 {
                text.push(',');
            }
            match col {
                TraceColumn::Numbers(v) => {
                    if let Some(x) = v[i] {
                        text.push_str(&format!("{x}"));
                    }
                }
                TraceColumn::Text(v) => text.push_str(v[i]),
            }
        }
        text.push('\n');
    }
    text
}

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// A panel of time series with stops shaded and waypoint arrivals marked.
fn series_panel(
    area: &Area<'_>,
    trace: &Trace,
    y_label: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> std::result::Result<(), String> {
    let t_end = trace.t.last().copied().unwrap_or(1.0);
    let (mut lo, mut hi) = series
        .iter()
        .flat_map(|s| s.1.iter().map(|p| p.1))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() || hi <= lo {
        (lo, hi) = (lo.min(0.0) - 1.0, hi.max(0.0) + 1.0);
    }
    let pad = 0.05 * (hi - lo);
    let mut chart = ChartBuilder::on(area)
        .margin(6)
        .x_label_area_size(28)
        .y_label_area_size(65)
        .build_cartesian_2d(0.0..t_end, (lo - pad)..(hi + pad))
        .map_err(err)?;
    chart
        .configure_mesh()
        .y_desc(y_label)
        .x_desc("t [s]")
        .label_style((FONT, 13))
        .axis_desc_style((FONT, 14))
        .draw()
        .map_err(err)?;
    for s in &trace.stops {
        let end = s.restarted_s.unwrap_or(t_end);
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(s.engaged_s, lo - pad), (end, hi + pad)],
                RGBColor(200, 200, 200).mix(0.5).filled(),
            )))
            .map_err(err)?;
    }
    for &w in &trace.waypoint_times {
        chart
            .draw_series(std::iter::once(PathElement::new(vec![(w, lo - pad), (w, hi + pad)], BLACK.stroke_width(2))))
            .map_err(err)?;
    }
    for (i, (name, pts)) in series.iter().enumerate() {
        let c = PALETTE[i % PALETTE.len()];
        chart
            .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
            .map_err(err)?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, 12))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;
    Ok(())
}

fn every<T: Copy>(trace: &Trace, f: impl Fn(usize) -> Option<T>) -> Vec<(f64, T)> {
    (0..trace.t.len()).step_by(5).filter_map(|i| f(i).map(|v| (trace.t[i], v))).collect()
}

/// Fig. 7-style plot of an `n`-joint robot's run: (a) q, (b) dq, (c) tau of the first
/// ⌈n/2⌉ joints (the Panda's 1–4), (d) the others' (5–7), (e) r_SZ, (f) t_s.
pub fn draw_fig7(trace: &Trace, n: usize, path: &Path) -> Result<()> {
    let split = n.div_ceil(2);
    let held = held_decisions(trace);
    write_png(path, (1400, 1500), |root| {
        let panels = root.split_evenly((6, 1));
        let joints =
            |f: &dyn Fn(usize, usize) -> f64, range: std::ops::Range<usize>| -> Vec<(String, Vec<(f64, f64)>)> {
                range.map(|j| (format!("joint {}", j + 1), every(trace, |i| Some(f(i, j))))).collect()
            };
        series_panel(&panels[0], trace, "q [rad]", &joints(&|i, j| trace.q[i][j], 0..n))?;
        series_panel(&panels[1], trace, "dq [rad/s]", &joints(&|i, j| trace.dq[i][j], 0..n))?;
        let (first, rest) = (format!("tau 1-{split} [N·m]"), format!("tau {}-{n} [N·m]", split + 1));
        series_panel(&panels[2], trace, &first, &joints(&|i, j| trace.tau_cmd[i][j], 0..split))?;
        series_panel(&panels[3], trace, &rest, &joints(&|i, j| trace.tau_cmd[i][j], split..n))?;
        let radii: Vec<(String, Vec<(f64, f64)>)> =
            (0..4).map(|k| (format!("r_SZ,{}", k + 1), every(trace, |i| held[i].map(|d| d.0[k])))).collect();
        series_panel(&panels[4], trace, "r_SZ [m]", &radii)?;
        series_panel(&panels[5], trace, "t_s [s]", &[("t_s".to_string(), every(trace, |i| held[i].map(|d| d.1)))])?;
        Ok(())
    })
}

/// Fig. 8-style plot: the human's position and heading in the robot base frame.
pub fn draw_fig8(trace: &Trace, human: &HumanModel, path: &Path) -> Result<()> {
    write_png(path, (1400, 800), |root| {
        let panels = root.split_evenly((4, 1));
        let body = |i: usize| *human.state_at(trace.t[i]).body();
        series_panel(&panels[0], trace, "x_h [m]", &[("x_h".into(), every(trace, |i| Some(body(i).x)))])?;
        series_panel(&panels[1], trace, "y_h [m]", &[("y_h".into(), every(trace, |i| Some(body(i).y)))])?;
        series_panel(&panels[2], trace, "z_h [m]", &[("z_h (floor)".into(), every(trace, |_| Some(human.floor_z)))])?;
        let wrap = |a: f64| (a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI) - std::f64::consts::PI;
        series_panel(&panels[3], trace, "θ_h [rad]", &[("θ_h".into(), every(trace, |i| Some(wrap(body(i).heading))))])?;
        Ok(())
    })
}

/// Frames (Fig. 6/9 style): top (x-y) and side (x-z) views of the robot capsules, their safety
/// zones (light) and the human capsules at the given instants.
pub fn draw_frames(trace: &Trace, robot: &RobotModel, human: &HumanModel, times: &[f64], path: &Path) -> Result<()> {
    let held = held_decisions(trace);
    let n = times.len().max(1);
    write_png(path, (330 * n as u32, 680), |root| {
        let columns = root.split_evenly((2, n));
        for (c, &t) in times.iter().enumerate() {
            let i = ((t / trace.dt).round() as usize).min(trace.t.len().saturating_sub(1));
            let segs = capsule_segments(robot, &forward_kinematics(robot, &trace.q[i]));
            let h = human.state_at(trace.t[i]);
            let radii = held[i].map(|d| d.0);
            for (view, area) in [(0usize, &columns[c]), (1, &columns[n + c])] {
                let (label, ry) = if view == 0 { ("y [m]", (-1.6, 1.6)) } else { ("z [m]", (-0.9, 1.6)) };
                let caption = format!("t = {:.2} s{}", trace.t[i], if view == 0 { " (top)" } else { " (side)" });
                let mut chart = ChartBuilder::on(area)
                    .caption(caption, (FONT, 15))
                    .margin(5)
                    .x_label_area_size(25)
                    .y_label_area_size(40)
                    .build_cartesian_2d(-1.6f64..1.6, ry.0..ry.1)
                    .map_err(err)?;
                chart.configure_mesh().x_desc("x [m]").y_desc(label).label_style((FONT, 11)).draw().map_err(err)?;
                let project = |p: &crate::Vec3| if view == 0 { (p.x, p.y) } else { (p.x, p.z) };
                let shaded =
                    trace.mode[i] == crate::safety::Mode::Stopping || trace.mode[i] == crate::safety::Mode::Stopped;
                for (k, s) in segs.iter().enumerate() {
                    let (a, b) = (project(&s.a), project(&s.b));
                    if let Some(r) = radii {
                        let zone = if shaded { RED } else { BLUE };
                        chart
                            .draw_series(std::iter::once(Polygon::new(stadium(a, b, r[k]), zone.mix(0.12))))
                            .map_err(err)?;
                    }
                    chart
                        .draw_series(std::iter::once(Polygon::new(
                            stadium(a, b, robot.capsules[k].radius),
                            BLUE.mix(0.6),
                        )))
                        .map_err(err)?;
                }
                for hc in h.capsules() {
                    let (a, b) = (project(&hc.segment.a), project(&hc.segment.b));
                    chart
                        .draw_series(std::iter::once(Polygon::new(
                            stadium(a, b, hc.radius),
                            RGBColor(0, 130, 0).mix(0.5),
                        )))
                        .map_err(err)?;
                }
            }
        }
        Ok(())
    })
}

/// Writes `trace.csv`, `fig7.png`, `fig8.png` and `frames.png` of one run into `dir`.
pub fn write_trace(dir: &Path, trace: &Trace, robot: &RobotModel, human: &HumanModel) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(crate::Error::io(dir, "cannot create folder"))?;
    write_atomic(&dir.join("trace.csv"), trace_csv(trace, human, robot.dof()).as_bytes())?;
    draw_fig7(trace, robot.dof(), &dir.join("fig7.png"))?;
    draw_fig8(trace, human, &dir.join("fig8.png"))?;
    // Five frames: the start, around the first stop, and the end (or evenly spaced without stops).
    let t_end = trace.t.last().copied().unwrap_or(0.0);
    let times: Vec<f64> = match trace.stops.first() {
        Some(s) => vec![0.0, (s.engaged_s - 0.5).max(0.0), s.engaged_s, s.engaged_s + s.stop_time_s, t_end],
        None => (0..5).map(|k| t_end * k as f64 / 4.0).collect(),
    };
    draw_frames(trace, robot, human, &times, &dir.join("frames.png"))
}
