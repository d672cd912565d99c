//! Stop trajectories (paper Sect. 3) and their feasibility (eq. 7 with eq. 8).
//!
//! A stop starts at t0 + t_r from the predicted state (q_i, dq_i, ddq_i) and is the quintic to
//! q_f = q_i, dq_f = 0, ddq_f = 0 in t_s: the arm brakes, overshoots and returns to where the
//! stop began. It is feasible when at every sample the eq. (8) torques (friction included)
//! stay within ±(1 − torque_margin)·tau_max and the positions within the joint limits.
//!
//! Sampling: `samples` points evenly spaced over [0, t_s], both ends included (default 20).
//! Between samples the torque can exceed its sampled maximum: measured on the stops `optimal`
//! chooses over random tasks with a 2000-point check, by up to 4.1 % with 10 samples (the
//! authors' lab code), 1.0 % with 20 and 0.3 % with 40, falling as 1/n² as expected of a smooth
//! curve (`tests/stop_feasibility.rs`). The torque margin (default 5 %) covers that and the
//! tracking controller's feedback during hard stops, so that the simulated stops never
//! saturate (checked on the traces). The test runs a dozen or more times per supervisor
//! tick, which is what bounds the density (SPEC §11).

use crate::math::{JointVec, N_JOINTS};
use crate::robot::{rnea, RneaData, RobotModel, Terms};
use crate::trajectory::{JointState, Quintic};

/// The stop quintic from `start` (the state at t0 + t_r) back to rest at `start.q` in `t_s` \[s\].
pub fn stop_trajectory(start: &JointState, t_s: f64) -> Quintic {
    Quintic::new(start, &JointState::at_rest(start.q), t_s)
}

/// Largest |tau_i| / tau_max,i and the position-limit violation \[rad\] over `samples` samples.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopLoad {
    /// max_i,k |tau_i(t_k)| / tau_max,i.
    pub torque_ratio: f64,
    /// max_i,k of how far q_i(t_k) lies outside [q_min,i, q_max,i] \[rad\] (0 inside).
    pub position_excess: f64,
}

/// Evaluates the stop at every sample (no early exit), for analysis and tests.
pub fn stop_load(model: &RobotModel, rnea_data: &mut RneaData, stop: &Quintic, samples: usize) -> StopLoad {
    let mut load = StopLoad { torque_ratio: 0.0, position_excess: 0.0 };
    for k in 0..samples {
        let s = stop.eval(stop.duration() * k as f64 / (samples - 1) as f64);
        let tau = rnea(model, rnea_data, &s.q, &s.dq, &s.ddq, Terms::ALL);
        for i in 0..N_JOINTS {
            load.torque_ratio = load.torque_ratio.max(tau[i].abs() / model.limits.tau_max[i]);
            let excess = (model.limits.q_min[i] - s.q[i]).max(s.q[i] - model.limits.q_max[i]);
            load.position_excess = load.position_excess.max(excess);
        }
    }
    load
}

/// Whether the stop of duration `t_s` from `start` meets eq. (7) with the limits reduced to
/// `(1 − torque_margin)·tau_max`, and the joint limits, at every sample. Stops at the first
/// violation; the samples are visited in [`sample_order`], hardest braking first, so that an
/// infeasible stop is usually rejected after one dynamics evaluation.
pub fn stop_is_feasible(
    model: &RobotModel,
    rnea_data: &mut RneaData,
    start: &JointState,
    t_s: f64,
    samples: usize,
    torque_margin: f64,
) -> bool {
    let stop = stop_trajectory(start, t_s);
    let tau_max = model.limits.tau_max * (1.0 - torque_margin);
    let (lo, hi) = (&model.limits.q_min, &model.limits.q_max);
    sample_order(samples).all(|k| {
        let s = stop.eval(t_s * k as f64 / (samples - 1) as f64);
        if !within(&s.q, lo, hi) {
            return false;
        }
        let tau = rnea(model, rnea_data, &s.q, &s.dq, &s.ddq, Terms::ALL);
        (0..N_JOINTS).all(|i| tau[i].abs() <= tau_max[i])
    })
}

/// Sample indices 0..samples ordered by distance from the braking peak: the velocity term of
/// the stop quintic, dq_i·T·(s − 6s³ + 8s⁴ − 3s⁵), has its largest deceleration at
/// s = (192 − √10944)/360 ≈ 0.243, where short stops first exceed the torque limits.
pub fn sample_order(samples: usize) -> impl Iterator<Item = usize> {
    const PEAK: f64 = 0.243;
    let last = (samples - 1) as f64;
    let centre = (PEAK * last).round() as isize;
    let n = samples as isize;
    (0..2 * n).filter_map(move |j| {
        let offset = if j % 2 == 0 { j / 2 } else { -(j / 2 + 1) };
        let k = centre + offset;
        (0..n).contains(&k).then_some(k as usize)
    })
}

fn within(q: &JointVec, lo: &JointVec, hi: &JointVec) -> bool {
    (0..N_JOINTS).all(|i| q[i] >= lo[i] && q[i] <= hi[i])
}

/// Closed intervals of stop times, ascending and disjoint.
pub type Intervals = Vec<(f64, f64)>;

/// Most intervals a constraint set keeps (each quadratic limit splits at most one off).
const MAX_PIECES: usize = 16;

/// A small set of disjoint, ascending intervals held on the stack.
#[derive(Clone, Copy)]
struct Pieces {
    items: [(f64, f64); MAX_PIECES],
    len: usize,
}

impl Pieces {
    fn empty() -> Self {
        Pieces { items: [(0.0, 0.0); MAX_PIECES], len: 0 }
    }

    fn one(lo: f64, hi: f64) -> Self {
        let mut p = Pieces::empty();
        p.push(lo, hi);
        p
    }

    fn push(&mut self, lo: f64, hi: f64) {
        if lo <= hi && self.len < MAX_PIECES {
            self.items[self.len] = (lo, hi);
            self.len += 1;
        }
    }

    fn as_slice(&self) -> &[(f64, f64)] {
        &self.items[..self.len]
    }

    /// Keeps the parts where b·T² + a·T + c ≤ 0.
    fn keep_at_most_zero(&mut self, b: f64, a: f64, c: f64) {
        let allowed = quadratic_at_most_zero(b, a, c);
        let old = *self;
        self.len = 0;
        for &(x0, x1) in old.as_slice() {
            for &(y0, y1) in allowed.as_slice() {
                self.push(x0.max(y0), x1.min(y1));
            }
        }
    }
}

/// Where b·T² + a·T + c ≤ 0 over the real line, as at most two intervals (±∞ at open ends).
fn quadratic_at_most_zero(b: f64, a: f64, c: f64) -> Pieces {
    let (inf, mut out) = (f64::INFINITY, Pieces::empty());
    if b == 0.0 {
        match a {
            a if a > 0.0 => out.push(-inf, -c / a),
            a if a < 0.0 => out.push(-c / a, inf),
            _ if c <= 0.0 => out.push(-inf, inf),
            _ => {}
        }
        return out;
    }
    let disc = a * a - 4.0 * b * c;
    if disc < 0.0 {
        // No real root: g has the sign of b everywhere.
        if b < 0.0 {
            out.push(-inf, inf);
        }
        return out;
    }
    // Roots without cancellation (Numerical Recipes §5.6).
    let sign = if a >= 0.0 { 1.0 } else { -1.0 };
    let q = -0.5 * (a + sign * disc.sqrt());
    let (mut r1, mut r2) = (q / b, if q != 0.0 { c / q } else { 0.0 });
    if r1 > r2 {
        std::mem::swap(&mut r1, &mut r2);
    }
    if b > 0.0 {
        out.push(r1, r2);
    } else {
        out.push(-inf, r1);
        out.push(r2, inf);
    }
    out
}

/// The stop times in [t_lo, t_hi] whose stop from `start` keeps every joint within its limits
/// at the `samples` instants the feasibility check uses (s = k/(samples − 1)), computed exactly
/// without dynamics: along the stop to rest at q_i, joint i is at
/// q_i + dq_i·T·p₁(s) + ddq_i·T²·p₂(s) with p₁ = s − 6s³ + 8s⁴ − 3s⁵ and
/// p₂ = s²(1 − s)³/2, a quadratic in T at every sample, so each limit admits at most two
/// intervals of T and their intersection is the set. Joint limits bound the feasible stop
/// times from above as well as from below (a long stop swings the arm far), and can leave
/// islands narrower than any search grid; a search inside these intervals misses none.
pub fn joint_limit_intervals(
    model: &RobotModel,
    start: &JointState,
    t_lo: f64,
    t_hi: f64,
    samples: usize,
) -> Intervals {
    let (lo, hi) = (&model.limits.q_min, &model.limits.q_max);
    if !within(&start.q, lo, hi) {
        return Vec::new();
    }
    let mut set = Pieces::one(t_lo, t_hi);
    for k in 1..samples {
        let s = k as f64 / (samples - 1) as f64;
        let p1 = s * (1.0 + s * s * (-6.0 + s * (8.0 - 3.0 * s)));
        let p2 = 0.5 * s * s * (1.0 - s).powi(3);
        for i in 0..N_JOINTS {
            let (a, b) = (start.dq[i] * p1, start.ddq[i] * p2);
            // The excursion a T + b T² over [t_lo, t_hi] lies between its values at the ends and
            // at the vertex: most joints cannot reach a limit at all, and need no set algebra.
            let e = |t: f64| t * (a + b * t);
            let vertex = if b != 0.0 { (-a / (2.0 * b)).clamp(t_lo, t_hi) } else { t_lo };
            let (e_min, e_max) = [e(t_lo), e(t_hi), e(vertex)]
                .into_iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(m, x), v| (m.min(v), x.max(v)));
            // q_i + a T + b T² ≤ q_max  and  q_i + a T + b T² ≥ q_min.
            if start.q[i] + e_max > hi[i] {
                set.keep_at_most_zero(b, a, start.q[i] - hi[i]);
            }
            if start.q[i] + e_min < lo[i] {
                set.keep_at_most_zero(-b, -a, lo[i] - start.q[i]);
            }
            if set.len == 0 {
                return Vec::new();
            }
        }
    }
    set.as_slice().to_vec()
}
