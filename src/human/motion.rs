//! Motion of the human's body: a closed path walked with one trapezoidal speed profile per
//! side and a timed turn at each corner, repeated lap after lap; or standing still.

use std::f64::consts::PI;
use std::path::Path;

use crate::error::{Error, Result};

/// Position, heading and their rates of the body frame in the robot base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyState {
    /// Position of the body origin (floor, under the torso axis) \[m\].
    pub x: f64,
    /// \[m\]
    pub y: f64,
    /// Heading: angle of the body's x (forward) axis from the base x axis \[rad\], unwrapped.
    pub heading: f64,
    /// Velocity [m/s].
    pub vx: f64,
    /// [m/s]
    pub vy: f64,
    /// Heading rate [rad/s].
    pub heading_rate: f64,
    /// Distance walked along the path since the lap began \[m\] (0 standing).
    pub walked_m: f64,
    /// Walking speed of the speed profile along the path [m/s] (0 standing).
    pub walk_speed_mps: f64,
}

/// How the body moves.
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// Walks a closed path.
    Path(PathMotion),
    /// Stands still.
    Stationary {
        /// \[m\]
        x: f64,
        /// \[m\]
        y: f64,
        /// \[rad\]
        heading: f64,
    },
}

impl Motion {
    /// Body state at time `t` \[s\].
    pub fn body_at(&self, t: f64) -> BodyState {
        match self {
            Motion::Path(p) => p.body_at(t),
            Motion::Stationary { x, y, heading } => BodyState {
                x: *x,
                y: *y,
                heading: *heading,
                vx: 0.0,
                vy: 0.0,
                heading_rate: 0.0,
                walked_m: 0.0,
                walk_speed_mps: 0.0,
            },
        }
    }
}

/// One straight side of the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Side {
    /// Start corner (x, y) \[m\].
    pub start: [f64; 2],
    /// Unit direction.
    pub dir: [f64; 2],
    /// Length \[m\].
    pub length: f64,
    /// Duration of its trapezoidal profile \[s\].
    pub duration: f64,
    /// Start time within the lap \[s\].
    pub t_start: f64,
    /// Heading while walking it \[rad\], unwrapped within the lap.
    pub heading: f64,
    /// Distance along the path from the lap's start to this side's start \[m\].
    pub s_start: f64,
}

/// A closed path walked at a trapezoidal speed profile per side (rest at every corner),
/// all sides sharing the acceleration that makes the lap last `lap_time`.
#[derive(Debug, Clone, PartialEq)]
pub struct PathMotion {
    /// The sides, in walking order.
    pub sides: Vec<Side>,
    /// Peak speed [m/s].
    pub speed: f64,
    /// Acceleration and deceleration of every ramp [m/s²].
    pub acceleration: f64,
    /// Lap time \[s\].
    pub lap_time: f64,
    /// Turn duration at each corner \[s\].
    pub turn_time: f64,
    /// Heading gained per lap \[rad\] (±2π for a simple loop).
    pub heading_per_lap: f64,
    /// Time offset into the lap at t = 0 \[s\].
    pub start_time: f64,
    /// Angle of the body's facing direction to the left of the direction of travel \[rad\].
    pub heading_offset: f64,
    /// Distance of the torso axis to the walker's left of the path line \[m\].
    pub lateral_offset: f64,
    /// The turn's duration the file gives \[s\] (`turn_time` once lengthened by a
    /// `within-speed` turn).
    pub turn_time_given: f64,
    /// How the heading rate varies over a turn.
    pub turn_shape: TurnShape,
    /// The speed a `within-speed` turn keeps every body point within [m/s].
    pub point_speed_max: f64,
    /// How long the body stands at each corner \[s\] (corner i starts side i), mid-turn, at
    /// the time it reaches it; the lap lasts `lap_time` plus their sum ([`Self::period`]).
    pub dwell: Vec<f64>,
}

/// How the heading rate varies over a turn centred on a corner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TurnShape {
    /// Constant: the heading linear in time (`turn = "fixed"`).
    Linear,
    /// Proportional to 1 − β·v/v_peak, β ∈ [0, 1], with v the walking speed there (`turn =
    /// "within-speed"` chooses β and the duration): with β > 0 the body turns fastest at the
    /// corner, where it stands, and slows its turning as it walks faster, so that walking and
    /// turning share the speed bound (β = 0: a constant rate).
    Headroom(f64),
}

fn wrap_angle(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(2.0 * PI) - PI;
    if w == -PI {
        PI
    } else {
        w
    }
}

impl PathMotion {
    /// Validates a path (messages name `file` and the key under `motion`).
    pub fn new(
        file: &Path,
        corners: &[[f64; 2]],
        speed: f64,
        lap_time: f64,
        turn_time: f64,
        start_time: f64,
    ) -> Result<Self> {
        let bad = |key: &str, msg: String| Error::invalid(file, format!("motion.{key}"), msg);
        if let Some(i) = corners.iter().position(|c| !(c[0].is_finite() && c[1].is_finite())) {
            return Err(bad(&format!("corners_m[{i}]"), "must be finite numbers".into()));
        }
        if corners.len() < 4 {
            return Err(bad(
                "corners_m",
                format!("has {} corners; allowed: a closed polyline of at least 3 sides, the last corner repeating the first", corners.len()),
            ));
        }
        if corners.first() != corners.last() {
            return Err(bad(
                "corners_m",
                format!(
                    "is not closed: the last corner {:?} differs from the first {:?}; allowed: a closed polyline (repeat the first corner at the end)",
                    corners.last().unwrap(),
                    corners[0]
                ),
            ));
        }
        for (key, v) in [("speed_mps", speed), ("lap_time_s", lap_time)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(bad(key, format!("is {v}, allowed: a finite value > 0")));
            }
        }
        if !(turn_time.is_finite() && turn_time >= 0.0) {
            return Err(bad("turn_time_s", format!("is {turn_time}, allowed: a finite value >= 0")));
        }
        if !start_time.is_finite() {
            return Err(bad("start_time_s", "must be a finite number".into()));
        }
        let n = corners.len() - 1;
        let mut lengths = Vec::with_capacity(n);
        for i in 0..n {
            let (a, b) = (corners[i], corners[i + 1]);
            let l = (b[0] - a[0]).hypot(b[1] - a[1]);
            if l < 1e-9 {
                return Err(bad(
                    &format!("corners_m[{}]", i + 1),
                    format!("repeats corner {i}: a side of zero length is degenerate"),
                ));
            }
            lengths.push(l);
        }
        let mut sides = Vec::with_capacity(n);
        let mut heading = 0.0;
        for i in 0..n {
            let (a, b) = (corners[i], corners[i + 1]);
            let dir = [(b[0] - a[0]) / lengths[i], (b[1] - a[1]) / lengths[i]];
            let h = dir[1].atan2(dir[0]);
            heading = if i == 0 {
                h
            } else {
                let turn = wrap_angle(h - heading);
                if turn.abs() > PI - 1e-9 {
                    return Err(bad(
                        &format!("corners_m[{i}]"),
                        format!("the path reverses at corner {i}; a U-turn is degenerate"),
                    ));
                }
                heading + turn
            };
            let s_start = lengths[..i].iter().sum();
            sides.push(Side { start: a, dir, length: lengths[i], duration: 0.0, t_start: 0.0, heading, s_start });
        }
        let heading_per_lap = {
            let closing = wrap_angle(sides[0].heading - heading);
            heading + closing - sides[0].heading
        };
        if heading_per_lap.abs() < 1e-9 {
            return Err(bad(
                "corners_m",
                "encloses no area (the path folds back on itself); allowed: a simple closed loop".into(),
            ));
        }
        let perimeter: f64 = lengths.iter().sum();
        // Each side: T_i = L_i/v + v/a, and Σ T_i = lap time, so a = n v² / (v·T − P).
        if speed * lap_time <= perimeter {
            return Err(bad(
                "lap_time_s",
                format!("is {lap_time} s, but the {perimeter:.3} m perimeter takes at least {:.3} s at {speed} m/s; allowed: > that", perimeter / speed),
            ));
        }
        let acceleration = n as f64 * speed * speed / (speed * lap_time - perimeter);
        let ramp = speed / acceleration;
        for (i, l) in lengths.iter().enumerate() {
            if *l < speed * ramp {
                return Err(bad(
                    &format!("corners_m[{i}]"),
                    format!(
                        "side {i} is {l:.3} m long, too short to reach {speed} m/s and stop again (needs {:.3} m)",
                        speed * ramp
                    ),
                ));
            }
        }
        if turn_time / 2.0 > ramp {
            return Err(bad("turn_time_s", format!("is {turn_time} s; allowed: at most twice the {ramp:.3} s ramp (the turn happens while slowing and starting)")));
        }
        let mut t = 0.0;
        for side in &mut sides {
            side.duration = side.length / speed + ramp;
            side.t_start = t;
            t += side.duration;
        }
        Ok(PathMotion {
            sides,
            speed,
            acceleration,
            lap_time,
            turn_time,
            heading_per_lap,
            start_time,
            heading_offset: 0.0,
            lateral_offset: 0.0,
            turn_time_given: turn_time,
            turn_shape: TurnShape::Linear,
            point_speed_max: speed,
            dwell: vec![0.0; n],
        })
    }

    /// How far a turn has progressed `r` \[s\] from its corner (either side, 0 ≤ r ≤ half the turn):
    /// the share of the turn's angle between the corner and there, and the heading rate there per
    /// radian of the turn [1/s]. A [`TurnShape::Linear`] turn's rate is constant; a
    /// [`TurnShape::Headroom`] turn's is proportional to 1 − v/v_peak, the speed the walk leaves
    /// to the body's turning (v = a·r near the corner).
    fn turn_progress(&self, r: f64) -> (f64, f64) {
        let half = 0.5 * self.turn_time;
        match self.turn_shape {
            // (Evaluated in `body_at` by its own expression, kept as it always was.)
            TurnShape::Linear => (r / self.turn_time, 1.0 / self.turn_time),
            TurnShape::Headroom(beta) => {
                let ramp = self.ramp_time();
                // ∫₀ʳ (1 − β u/ramp) du, over the whole turn twice its value at `half`.
                let area = |x: f64| x - 0.5 * beta * x * x / ramp;
                let total = 2.0 * area(half);
                (area(r) / total, (1.0 - beta * r / ramp) / total)
            }
        }
    }

    /// The time the motion repeats after \[s\]: the walking lap and the dwells at its corners.
    pub fn period(&self) -> f64 {
        self.lap_time + self.dwell.iter().sum::<f64>()
    }

    /// The walking clock at time `t` into the motion (start time included) and whether the body
    /// stands in a dwell then: the clock stops, at the corner's time, while it does.
    fn walk_clock(&self, t: f64) -> (f64, bool) {
        let period = self.period();
        let laps = (t / period).floor();
        let r = t - laps * period;
        let mut shift = 0.0;
        for (side, dwell) in self.sides.iter().zip(&self.dwell) {
            let at = side.t_start + shift;
            if r < at {
                break;
            }
            if r < at + dwell {
                return (laps * self.lap_time + side.t_start, true);
            }
            shift += dwell;
        }
        (laps * self.lap_time + r - shift, false)
    }

    /// Ramp time of every side's speed profile, v/a \[s\]: a turn lasts at most twice this.
    pub fn ramp_time(&self) -> f64 {
        self.speed / self.acceleration
    }

    /// Total path length \[m\].
    pub fn perimeter(&self) -> f64 {
        self.sides.iter().map(|s| s.length).sum()
    }

    /// The body times \[s\] in [−margin, window + margin] at which the body stands at a corner
    /// (the middle of each turn).
    pub fn corner_times(&self, window: f64, margin: f64) -> Vec<f64> {
        let mut times = Vec::new();
        let period = self.period();
        let laps = ((window + margin + self.start_time) / period).ceil() as i64 + 1;
        let first = ((-margin + self.start_time) / period).floor() as i64 - 1;
        for lap in first..=laps {
            let mut shift = 0.0;
            for (side, dwell) in self.sides.iter().zip(&self.dwell) {
                let t = lap as f64 * period + side.t_start + shift - self.start_time;
                shift += dwell;
                if t >= -margin && t <= window + margin {
                    times.push(t);
                }
            }
        }
        times
    }

    /// Arc length and speed along a side at time `tau` into its profile.
    fn profile(&self, side: &Side, tau: f64) -> (f64, f64) {
        let (v, a) = (self.speed, self.acceleration);
        let ramp = v / a;
        if tau < ramp {
            (0.5 * a * tau * tau, a * tau)
        } else if tau <= side.duration - ramp {
            (0.5 * v * ramp + v * (tau - ramp), v)
        } else {
            let r = side.duration - tau;
            (side.length - 0.5 * a * r * r, a * r)
        }
    }

    /// Unwrapped heading of side `k` of lap `lap` \[rad\].
    fn side_heading(&self, lap: f64, k: isize) -> f64 {
        let n = self.sides.len() as isize;
        let laps = lap + k.div_euclid(n) as f64;
        self.sides[k.rem_euclid(n) as usize].heading + laps * self.heading_per_lap
    }

    /// Body state at time `t` \[s\].
    pub fn body_at(&self, t: f64) -> BodyState {
        let t = t + self.start_time;
        // Without dwells the clock is the time itself, to the bit.
        let (t, standing) = if self.dwell.iter().all(|d| *d == 0.0) { (t, false) } else { self.walk_clock(t) };
        let lap = (t / self.lap_time).floor();
        let tl = t - lap * self.lap_time;
        let k = self.sides.partition_point(|s| s.t_start <= tl).saturating_sub(1);
        let side = &self.sides[k];
        let tau = (tl - side.t_start).min(side.duration);
        let (s, v) = self.profile(side, tau);
        let x = side.start[0] + side.dir[0] * s;
        let y = side.start[1] + side.dir[1] * s;
        // The turn at each corner lasts turn_time, centred on the arrival.
        let half = 0.5 * self.turn_time;
        let here = self.side_heading(lap, k as isize);
        let linear = self.turn_shape == TurnShape::Linear;
        let (heading, heading_rate) = if linear && half > 0.0 && tau < half {
            let prev = self.side_heading(lap, k as isize - 1);
            let rate = (here - prev) / self.turn_time;
            (prev + rate * (tau + half), rate)
        } else if linear && half > 0.0 && tau > side.duration - half {
            let next = self.side_heading(lap, k as isize + 1);
            let rate = (next - here) / self.turn_time;
            (here + rate * (tau - (side.duration - half)), rate)
        } else if half > 0.0 && tau < half {
            // Leaving the corner: `tau` after it.
            let prev = self.side_heading(lap, k as isize - 1);
            let (share, rate) = self.turn_progress(tau);
            (prev + (here - prev) * (0.5 + share), (here - prev) * rate)
        } else if half > 0.0 && tau > side.duration - half {
            // Arriving at the corner: `side.duration − tau` before it.
            let next = self.side_heading(lap, k as isize + 1);
            let (share, rate) = self.turn_progress(side.duration - tau);
            (here + (next - here) * (0.5 - share), (next - here) * rate)
        } else {
            (here, 0.0)
        };
        // The torso axis walks `lateral_offset` to the left of the path point (normal to the
        // direction of travel, which turns with the heading at the corners).
        // Standing in a dwell: the heading held mid-turn, nothing moving.
        let heading_rate = if standing { 0.0 } else { heading_rate };
        let (sin, cos) = heading.sin_cos();
        let d = self.lateral_offset;
        BodyState {
            x: x - d * sin,
            y: y + d * cos,
            heading: heading + self.heading_offset,
            vx: side.dir[0] * v - d * cos * heading_rate,
            vy: side.dir[1] * v - d * sin * heading_rate,
            heading_rate,
            walked_m: side.s_start + s,
            walk_speed_mps: v,
        }
    }
}
