//! The human's capsules at time t: the body frame placed by its motion, the arms posed by
//! their joint angles (shoulder flexion, abduction, rotation; elbow flexion).

use super::model::{AngleFn, ArmFns, ArmPoints, HumanModel, N_HUMAN_CAPSULES};
use super::motion::{BodyState, Motion, TurnShape};
use crate::geometry::{Capsule, Segment};
use crate::math::{rot_x, rot_z, Mat3, Vec3};

fn rot_y(angle: f64) -> Mat3 {
    let (s, c) = angle.sin_cos();
    Mat3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c)
}

/// The human at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HumanState {
    /// Body position, heading and rates.
    pub body: BodyState,
    /// The six capsules in the robot base frame.
    pub capsules: [Capsule; N_HUMAN_CAPSULES],
}

impl HumanState {
    /// Smallest horizontal distance of any capsule surface from the base z axis \[m\]
    /// (negative where a capsule reaches across it).
    pub fn horizontal_distance_to_z_axis(&self) -> f64 {
        self.capsules
            .iter()
            .map(|c| crate::geometry::horizontal_distance_to_z_axis(&c.segment) - c.radius)
            .fold(f64::INFINITY, f64::min)
    }

    /// The six capsule axes.
    pub fn segments(&self) -> [Segment; N_HUMAN_CAPSULES] {
        self.capsules.map(|c| c.segment)
    }
}

/// The β of the `within-speed` turns tried: heading rate ∝ 1 − β·v/v_peak.
const TURN_SHAPES: [f64; 5] = [0.0, 0.25, 0.5, 0.75, 1.0];

/// Relative excess over the walking speed that a `within-speed` turn allows: the finite
/// differences resolve ~1e-6, and a point walked at exactly the speed must count as within.
const TURN_SPEED_TOLERANCE: f64 = 1e-6;

/// The time step of the central differences that give the human's point velocities \[s\].
const MOTION_STEP_S: f64 = 1e-6;

/// How capsule `k` moves between the poses `before` and `after` (2·[`MOTION_STEP_S`] apart):
/// the velocities of its segment's end points [m/s] and an angular speed bound [rad/s] (the
/// turning of its axis, or the body's yaw rate, whichever is larger).
fn capsule_motion(before: &HumanState, after: &HumanState, k: usize) -> (Vec3, Vec3, f64) {
    let h2 = 2.0 * MOTION_STEP_S;
    let (s0, s1) = (before.capsules[k].segment, after.capsules[k].segment);
    let va = (s1.a - s0.a) / h2;
    let vb = (s1.b - s0.b) / h2;
    let (d0, d1) = (s0.b - s0.a, s1.b - s1.a);
    let yaw = before.body.heading_rate.abs().max(after.body.heading_rate.abs());
    // Angular speed: body yaw rate for vertical segments; from the axis's turning otherwise.
    let omega = if d0.norm() > 1e-9 { ((d1.normalize() - d0.normalize()).norm() / h2).max(yaw) } else { yaw };
    (va, vb, omega)
}

/// Elbow and hand end points of one arm in the body frame; `side` is +1 left, −1 right.
fn arm_points(model: &HumanModel, arm: &ArmFns, side: f64, t: f64, swing: f64) -> ArmPoints {
    let shoulder = Vec3::new(0.0, side * model.shoulder.0, model.shoulder.1);
    let [flexion, abduction, rotation, elbow] = arm.map(|f| f.at(t));
    // The gait swing: the left arm forward while the right swings back.
    let flexion = flexion + side * swing;
    // The arm hangs along −z; flexion swings it forward (+x), abduction outward (±y).
    let upper = rot_y(-flexion) * rot_x(side * abduction) * rot_z(side * rotation);
    let down = Vec3::new(0.0, 0.0, -1.0);
    let elbow_point = shoulder + upper * down * model.upper_arm.0;
    let hand = elbow_point + upper * rot_y(-elbow) * down * model.forearm_hand.0;
    (shoulder, elbow_point, hand)
}

/// +1 for the left arm (index 0), −1 for the right.
fn side_sign(arm: usize) -> f64 {
    if arm == 0 {
        1.0
    } else {
        -1.0
    }
}

impl HumanModel {
    /// The points of arm `arm` (0 left, 1 right) if its four angles are constant: the same
    /// arithmetic as at any t, done once.
    pub(super) fn constant_arm_points(&self, arm: usize) -> Option<ArmPoints> {
        let fns = &self.arms[arm];
        let constant = self.swing.is_none() && fns.iter().all(|f| matches!(f, AngleFn::Constant(_)));
        constant.then(|| arm_points(self, fns, side_sign(arm), 0.0, 0.0))
    }

    /// The human at time `t` \[s\].
    pub fn state_at(&self, t: f64) -> HumanState {
        let body = self.motion.body_at(t);
        let r = rot_z(body.heading);
        let origin = Vec3::new(body.x, body.y, self.floor_z);
        let place = |p: Vec3| origin + r * p;
        let vertical = |c: (f64, f64, f64)| {
            Capsule::new(Segment::new(place(Vec3::new(0.0, 0.0, c.0)), place(Vec3::new(0.0, 0.0, c.1))), c.2)
        };
        let swing = self.swing.map_or(0.0, |g| g.angle(body.walked_m, body.walk_speed_mps));
        let pose = |arm: usize| {
            self.fixed_arms[arm].unwrap_or_else(|| arm_points(self, &self.arms[arm], side_sign(arm), t, swing))
        };
        let ((ls, le, lh), (rs, re, rh)) = (pose(0), pose(1));
        let (ru, rf) = (self.upper_arm.1, self.forearm_hand.1);
        HumanState {
            body,
            capsules: [
                vertical(self.torso),
                vertical(self.head),
                Capsule::new(Segment::new(place(ls), place(le)), ru),
                Capsule::new(Segment::new(place(rs), place(re)), ru),
                Capsule::new(Segment::new(place(le), place(lh)), rf),
                Capsule::new(Segment::new(place(re), place(rh)), rf),
            ],
        }
    }

    /// The human just before and just after `t` (central differences, h = 1e-6 s).
    fn around(&self, t: f64) -> (HumanState, HumanState) {
        (self.state_at(t - MOTION_STEP_S), self.state_at(t + MOTION_STEP_S))
    }

    /// Largest speed of any point of any capsule (surfaces included) at time `t` [m/s].
    ///
    /// Velocities of the segment end points come from central differences of the pose
    /// (h = 1e-6 s); a surface point at distance ≤ r from an end point moves at most
    /// |ω|·r faster, with |ω| the segment's angular speed, and a segment's fastest point is
    /// an end point (speed is convex along it).
    pub fn max_point_speed(&self, t: f64) -> f64 {
        let (before, after) = self.around(t);
        (0..N_HUMAN_CAPSULES)
            .map(|k| {
                let (va, vb, omega) = capsule_motion(&before, &after, k);
                va.norm().max(vb.norm()) + omega * before.capsules[k].radius
            })
            .fold(0.0, f64::max)
    }

    /// Over the lap ([`Self::fastest_point_over_lap`]'s 1 ms grid), the capsule whose fastest
    /// point comes closest to (or goes furthest beyond) its own speed bound `bounds[k]`:
    /// (its speed [m/s], when \[s\], the capsule).
    pub fn fastest_against_bounds(&self, bounds: &[f64; N_HUMAN_CAPSULES]) -> (f64, f64, usize) {
        let mut worst = (f64::NEG_INFINITY, 0.0, 0.0, 0);
        for i in 0..=(self.speed_window() * 1000.0) as usize {
            let t = i as f64 * 1e-3;
            let (before, after) = self.around(t);
            for k in 0..N_HUMAN_CAPSULES {
                let (va, vb, omega) = capsule_motion(&before, &after, k);
                let v = va.norm().max(vb.norm()) + omega * before.capsules[k].radius;
                if v / bounds[k] > worst.0 {
                    worst = (v / bounds[k], v, t, k);
                }
            }
        }
        (worst.1, worst.2, worst.3)
    }

    /// The capsule whose points move fastest at `t` (the first of equals).
    pub fn fastest_capsule_at(&self, t: f64) -> usize {
        let (before, after) = self.around(t);
        let speed = |k: usize| {
            let (va, vb, omega) = capsule_motion(&before, &after, k);
            va.norm().max(vb.norm()) + omega * before.capsules[k].radius
        };
        (0..N_HUMAN_CAPSULES).fold(0, |best, k| if speed(k) > speed(best) { k } else { best })
    }

    /// Speed bound [m/s] of the surface point of capsule `k` over its axis point at parameter
    /// `s` ∈ [0, 1] (from the segment's first end point) at time `t`: the axis point's speed
    /// (a material point of the segment moves at the interpolated end-point velocity) plus
    /// |ω|·r, the bound [`Self::max_point_speed`] takes for every point.
    pub fn surface_point_speed(&self, t: f64, k: usize, s: f64) -> f64 {
        let (before, after) = self.around(t);
        let (va, vb, omega) = capsule_motion(&before, &after, k);
        (va + (vb - va) * s).norm() + omega * before.capsules[k].radius
    }

    /// The period over which the human's motion repeats \[s\]: one lap of a path (1 s for a
    /// stationary human).
    pub fn lap_time(&self) -> f64 {
        match &self.motion {
            crate::human::Motion::Path(p) => p.period(),
            crate::human::Motion::Stationary { .. } => 1.0,
        }
    }

    /// The window [`Self::fastest_point_over_lap`] samples \[s\]: one lap, and at least twice
    /// the longest arm period (a stationary human's motion is his arms'), at most 120 s.
    pub fn speed_window(&self) -> f64 {
        let longest_arm = self
            .arms
            .iter()
            .flatten()
            .filter_map(|f| match f {
                super::model::AngleFn::Sine { omega, .. } if *omega > 0.0 => Some(std::f64::consts::TAU / omega),
                _ => None,
            })
            .fold(0.0, f64::max);
        self.lap_time().max(2.0 * longest_arm).min(120.0)
    }

    /// The fastest capsule point over one lap ([`Self::speed_window`]), sampled every
    /// millisecond: (speed \[m/s\], t \[s\]).
    pub fn fastest_point_over_lap(&self) -> (f64, f64) {
        (0..=(self.speed_window() * 1000.0) as usize)
            .map(|i| (self.max_point_speed(i as f64 * 1e-3), i as f64 * 1e-3))
            .fold((0.0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
    }

    /// The fastest capsule point over the turns of [`Self::speed_window`] (sampled on the same
    /// 1 ms grid as [`Self::fastest_point_over_lap`], within half `turn_time` of each corner
    /// time) [m/s]: what a turn's duration changes.
    fn fastest_in_turns(&self, path: &crate::human::PathMotion) -> f64 {
        let half = 0.5 * path.turn_time;
        let window = self.speed_window();
        let last = (window * 1000.0) as i64;
        let mut fastest: f64 = 0.0;
        for corner in path.corner_times(window, half) {
            let from = (((corner - half) * 1000.0).floor() as i64).max(0);
            let to = (((corner + half) * 1000.0).ceil() as i64).min(last);
            for i in from..=to {
                fastest = fastest.max(self.max_point_speed(i as f64 * 1e-3));
            }
        }
        fastest
    }

    /// For a `within-speed` turn: the shortest turn, at least as long as the file gives and to
    /// the whole millisecond, whose heading rate ∝ 1 − β·v/v_peak for one of β = 0, ¼, ½, ¾, 1
    /// ([`TurnShape::Headroom`]) keeps every capsule point within `point_speed_max_mps` (the
    /// walking speed by default) in the turns (ties to the smaller β); the message says why none fits within
    /// twice the ramp time (the slowing and starting phases the lap time leaves).
    pub(super) fn fit_turn(&mut self) -> Result<(), String> {
        let Motion::Path(path) = &self.motion else { return Ok(()) };
        let (bound, given, longest) = (path.point_speed_max, path.turn_time, 2.0 * path.ramp_time());
        // Whether the turn of `shape` lasting `turn` keeps within the bound, and its fastest point.
        let within = |model: &mut HumanModel, shape: TurnShape, turn: f64| {
            if let Motion::Path(p) = &mut model.motion {
                (p.turn_time, p.turn_shape) = (turn, shape);
            }
            let fastest = match &model.motion {
                Motion::Path(p) => model.fastest_in_turns(p),
                Motion::Stationary { .. } => 0.0,
            };
            (fastest <= bound * (1.0 + TURN_SPEED_TOLERANCE), fastest)
        };
        let ms = |t: f64| (t * 1000.0).round() as i64;
        let mut found: Option<(i64, TurnShape)> = None;
        let mut best = (f64::INFINITY, given, 0.0);
        for beta in TURN_SHAPES {
            let shape = TurnShape::Headroom(beta);
            // Coarse steps of 50 ms up to the longest turn the ramps allow (or the shortest found
            // so far), then the whole millisecond between the last step too fast and the first within.
            let cap = found.map_or(longest, |(m, _)| m as f64 * 1e-3);
            let (mut lo, mut hi, mut turn) = (None, None, given);
            loop {
                let (ok, fastest) = within(self, shape, turn);
                if fastest < best.0 {
                    best = (fastest, turn, beta);
                }
                if ok {
                    hi = Some(turn);
                    break;
                }
                lo = Some(turn);
                if turn >= cap {
                    break;
                }
                turn = (turn + 0.05).min(cap);
            }
            let Some(hi) = hi else { continue };
            let mut hi_ms = ms(hi);
            if let Some(lo) = lo {
                let mut lo_ms = ms(lo);
                while hi_ms - lo_ms > 1 {
                    let mid = (lo_ms + hi_ms) / 2;
                    if within(self, shape, mid as f64 * 1e-3).0 {
                        hi_ms = mid;
                    } else {
                        lo_ms = mid;
                    }
                }
            }
            if found.is_none_or(|(m, _)| hi_ms < m) {
                found = Some((hi_ms, shape));
            }
        }
        let Some((turn_ms, shape)) = found else {
            within(self, TurnShape::Linear, given);
            return Err(format!(
                "is \"within-speed\", but no turn from turn_time_s = {given} s up to the {longest:.3} s the speed \
                 profile's ramps leave (twice speed_mps / acceleration, set by lap_time_s) keeps every point of the \
                 body within point_speed_max_mps = {bound} m/s: the fastest point moves at {:.3} m/s at best (a {:.3} s \
                 turn, rate proportional to 1 - {} v/v_peak); allowed: a posture whose far points turn slower, a \
                 longer lap_time_s, or turn = \"fixed\" with motion.exceeds_v_h saying why",
                best.0, best.1, best.2
            ));
        };
        // The file's own duration when it fits (to the bit), else the whole millisecond found.
        let turn = if turn_ms == ms(given) && within(self, shape, given).0 { given } else { turn_ms as f64 * 1e-3 };
        within(self, shape, turn);
        Ok(())
    }

    /// Whether any capsule reaches into the vertical cylinder of `radius` \[m\] around the
    /// base z axis (the human is at least partially in the robot workspace).
    pub fn in_workspace(state: &HumanState, radius: f64) -> bool {
        state.horizontal_distance_to_z_axis() < radius
    }
}
