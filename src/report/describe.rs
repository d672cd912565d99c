//! Text descriptions for the terminal: `safezones human`.

use std::path::Path;

use crate::human::{HumanModel, Motion};

/// What `safezones human` prints about the human of `file`: its path (sides, lap, speeds) and
/// its fastest capsule point over one lap.
pub fn human_description(model: &HumanModel, file: &Path) -> String {
    let mut text = format!("{}: {}\n", file.display(), model.name);
    match &model.motion {
        Motion::Path(p) => {
            text.push_str(&format!(
                "path: {} sides, lap {:.3} s, peak speed {} m/s, acceleration {:.4} m/s², turn {:.3} s{}\n",
                p.sides.len(),
                p.lap_time,
                p.speed,
                p.acceleration,
                p.turn_time,
                match p.turn_shape {
                    crate::human::TurnShape::Linear => " (constant rate)".to_string(),
                    crate::human::TurnShape::Headroom(beta) => format!(
                        " (within-speed: from turn_time_s = {} s, rate proportional to 1 - {beta} v/v_peak, every point \
                         within {} m/s)",
                        p.turn_time_given, p.point_speed_max
                    ),
                }
            ));
            for (k, s) in p.sides.iter().enumerate() {
                text.push_str(&format!(
                    "  side {k}: {:.3} m in {:.4} s from t = {:.4} s\n",
                    s.length, s.duration, s.t_start
                ));
            }
            if p.dwell.iter().any(|d| *d > 0.0) {
                text.push_str(&format!(
                    "dwells at corners 0..{}: {:?} s; the motion repeats every {:.3} s (walking times above \
                     exclude them)\n",
                    p.dwell.len() - 1,
                    p.dwell,
                    p.period()
                ));
            }
        }
        Motion::Stationary { .. } => text.push_str("stationary\n"),
    }
    if let Some(g) = &model.swing {
        text.push_str(&format!(
            "gait swing: shoulder flexion amplitude {} rad ({:?} coupling), {:.3} rad per metre walked\n",
            g.amplitude, g.coupling, g.phase_per_m
        ));
    }
    if let Some(reason) = &model.exceeds_v_h {
        text.push_str(&format!("declared faster than v_h: {reason}\n"));
    }
    let (fastest, at) = model.fastest_point_over_lap();
    let body = model.motion.body_at(at);
    text.push_str(&format!(
        "fastest capsule point over one lap (1 ms samples): {fastest:.4} m/s at t = {at:.3} s (body at x = {:.3} m, \
         y = {:.3} m, turning at {:.3} rad/s)\n",
        body.x, body.y, body.heading_rate
    ));
    text
}
