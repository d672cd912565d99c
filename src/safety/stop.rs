//! Stop trajectories (paper Sect. 3) and their feasibility (eq. 7 with eq. 8).
//!
//! A stop starts at t0 + t_r from the predicted state (q_i, dq_i, ddq_i) and is a quintic to rest
//! (dq_f = 0, ddq_f = 0) at a final configuration q_f in t_s ([`StopTrajectory`]). The strategy
//! chooses it; two families are built in ([`StopFamily`]): the paper's, back to q_f = q_i (the
//! arm brakes, overshoots and returns to where the stop began), and `free-final`'s glide, whose
//! q_f lets every joint brake monotonically with the least peak acceleration. A stop is feasible
//! when at every sample the eq. (8) torques (friction included) stay within
//! ±(1 − torque_margin)·tau_max and the positions within the joint limits.
//!
//! Sampling: `samples` points evenly spaced over [0, t_s], both ends included (default 20).
//! Between samples the torque can exceed its sampled maximum: measured on the stops `optimal`
//! chooses over random tasks with a 2000-point check, by up to 4.1 % with 10 samples (the
//! authors' lab code), 1.0 % with 20 and 0.3 % with 40, falling as 1/n² as expected of a smooth
//! curve (`tests/stop_feasibility.rs`). The torque margin (default 5 %) covers that and the
//! tracking controller's feedback during hard stops, so that the simulated stops never
//! saturate (checked on the traces). The test runs a dozen or more times per supervisor
//! tick, which is what bounds the density (SPEC §11).

use crate::math::{JointVec, MAX_JOINTS};
use crate::robot::lanes::{rnea_lanes, LANES};
use crate::robot::{rnea, RneaData, RobotModel, Terms};
use crate::trajectory::{JointState, Quintic};

use super::scaling::PathStop;

/// A stop: from the state at t0 + t_r to rest at its final configuration q_f in t_s, either a
/// quintic in joint space or along the task's path ([`PathStop`]). Zones, feasibility, the
/// supervisor and the traces see only its [`eval`](Self::eval), start, end and duration.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopTrajectory {
    shape: Shape,
    start: JointState,
    final_q: JointVec,
    peak: f64,
}

// The path stop holds two pieces of the path (~0.7 KB); boxing it would cost `Copy`, which
// decisions, pending stops and traces rely on.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
    Quintic(Quintic),
    Path(PathStop),
}

impl StopTrajectory {
    /// The stop from `start` to rest at `final_q` in `t_s` \[s\]. `braking_peak` ∈ [0, 1] is the
    /// share of t_s at which it brakes hardest: the feasibility check looks there first (it
    /// changes how fast an infeasible stop is rejected, never the verdict).
    pub fn to_rest_at(start: &JointState, final_q: JointVec, t_s: f64, braking_peak: f64) -> Self {
        StopTrajectory {
            shape: Shape::Quintic(Quintic::new(start, &JointState::at_rest(final_q), t_s)),
            start: *start,
            final_q,
            peak: braking_peak.clamp(0.0, 1.0),
        }
    }

    /// The stop of `family` from `start` in `t_s` \[s\].
    ///
    /// # Panics
    /// For [`StopFamily::AlongPath`], which needs the path: build it with
    /// [`DecisionContext::stop`](crate::safety::DecisionContext::stop) or [`Self::along_path`].
    pub fn of(family: StopFamily, start: &JointState, t_s: f64) -> Self {
        Self::to_rest_at(start, family.final_configuration(start, t_s), t_s, family.braking_peak())
    }

    /// The stop along the path `path`, which starts at `start` (the plan's state there).
    pub fn along_path(start: &JointState, path: PathStop) -> Self {
        StopTrajectory {
            final_q: path.eval(path.duration()).q,
            shape: Shape::Path(path),
            start: *start,
            peak: StopFamily::AlongPath.braking_peak(),
        }
    }

    /// Stop time t_s \[s\].
    pub fn duration(&self) -> f64 {
        match &self.shape {
            Shape::Quintic(q) => q.duration(),
            Shape::Path(p) => p.duration(),
        }
    }

    /// State `t` \[s\] after the stop was engaged (held at the start before 0, at the end after t_s).
    pub fn eval(&self, t: f64) -> JointState {
        match &self.shape {
            Shape::Quintic(q) => q.eval(t),
            Shape::Path(p) => p.eval(t),
        }
    }

    /// The path stop, if this stop keeps to the path.
    pub fn path(&self) -> Option<&PathStop> {
        match &self.shape {
            Shape::Quintic(_) => None,
            Shape::Path(p) => Some(p),
        }
    }

    /// How fast the task's path advances `t` after the stop was engaged: the path stop's κ, 0
    /// for a quintic stop (it leaves the path; the task's progress waits for the restart).
    pub fn speed(&self, t: f64) -> f64 {
        self.path().map_or(0.0, |p| p.profile(t).1)
    }

    /// The state it starts from (the predicted state at t0 + t_r), exactly as given (a faulty
    /// t_s makes `eval(0.0)` not a number, never this).
    pub fn start(&self) -> JointState {
        self.start
    }

    /// Where it comes to rest, q_f \[rad\] (exactly as chosen, not re-evaluated).
    pub fn final_configuration(&self) -> JointVec {
        self.final_q
    }

    /// Share of t_s at which it brakes hardest (where the feasibility check starts).
    pub fn braking_peak(&self) -> f64 {
        self.peak
    }
}

/// The stop trajectories built in: quintics to rest whose q_f follows from the start state and
/// t_s, and the stop along the task's path.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopFamily {
    /// The paper's: back to q_f = q_i. Its velocity term dq·t_s·(s − 6s³ + 8s⁴ − 3s⁵) brakes
    /// hardest at s = (192 − √10944)/360 ≈ 0.243, peaking near 3.94 |dq|/t_s.
    ReturnToStart,
    /// `free-final`: q_f = q_i + dq·t_s/2 + ddq·t_s²/20, where every joint glides to rest
    /// (derivation at [`StopFamily::final_configuration`]).
    Glide,
    /// A brake along the current velocity: q_f = q_i + dq·t_s/2, on the line of dq (the glide
    /// without carrying the current acceleration forward; for ddq = 0 the two coincide).
    Brake,
    /// `path-stop`: along the task's path, the path speed κ brought to rest in t_s
    /// ([`PathStop`]); q_f is where the path is then. Built from the path
    /// ([`DecisionContext::stop`](crate::safety::DecisionContext::stop)), not from the start
    /// state alone.
    AlongPath,
}

impl StopFamily {
    /// q_f for a stop from `start` in `t_s`.
    ///
    /// The glide's choice: with h = q_f − q the quintic's acceleration at s = t/t_s is
    /// 60 h s(1−s)(1−2s)/t_s² − 12 (dq/t_s) s(1−s)(3−5s) + ddq (1−s)(1−8s+10s²); the h term
    /// vanishes at s = ½, so no q_f brakes below |1.5 dq/t_s + ddq/4| there. With
    /// h = dq t_s/2 + ddq t_s²/20 it becomes −6 s(1−s) dq/t_s + ddq (1−s)²(1−4s): the
    /// velocity dq(1 − 3s² + 2s³) + ddq t_s (s − 3s² + 3s³ − s⁴) falls to zero without
    /// reversing (for ddq = 0), the peak deceleration is that bound (1.5 |dq|/t_s, against ≈ 3.94
    /// for the return), and the path is the |h| it glides, not out and back. It is chosen per
    /// joint in closed form, so the search stays one-dimensional in t_s as the paper's; the
    /// torques (eq. 7), which couple the joints, are left to that search.
    pub fn final_configuration(self, start: &JointState, t_s: f64) -> JointVec {
        match self {
            StopFamily::ReturnToStart => start.q,
            StopFamily::Glide => start.q + start.dq * (0.5 * t_s) + start.ddq * (t_s * t_s / 20.0),
            StopFamily::Brake => start.q + start.dq * (0.5 * t_s),
            StopFamily::AlongPath => panic!("a stop along the path needs the path (DecisionContext::stop builds it)"),
        }
    }

    /// Share of t_s at which the stop brakes hardest (for dq alone).
    pub fn braking_peak(self) -> f64 {
        match self {
            StopFamily::ReturnToStart => 0.243,
            StopFamily::Glide | StopFamily::Brake | StopFamily::AlongPath => 0.5,
        }
    }

    /// The position along the stop at s = t/t_s is q + dq·t_s·p₁(s) + ddq·t_s²·p₂(s): (p₁, p₂)
    /// (None along the path, which is within the joint limits by construction of the task).
    fn position_polynomials(self, s: f64) -> Option<(f64, f64)> {
        Some(match self {
            // Rest at q: p₁ = s − 6s³ + 8s⁴ − 3s⁵, p₂ = s²(1 − s)³/2.
            StopFamily::ReturnToStart => {
                (s * (1.0 + s * s * (-6.0 + s * (8.0 - 3.0 * s))), 0.5 * s * s * (1.0 - s).powi(3))
            }
            // The glide's velocity integrated: p₁ = s − s³ + s⁴/2, p₂ = s²/2 − s³ + 3s⁴/4 − s⁵/5.
            StopFamily::Glide => {
                (s * (1.0 + s * s * (-1.0 + 0.5 * s)), s * s * (0.5 + s * (-1.0 + s * (0.75 - 0.2 * s))))
            }
            // The brake's dq term is the glide's, its ddq term the return's (h has no ddq part):
            // p₁ = s − s³ + s⁴/2, p₂ = s²(1 − s)³/2.
            StopFamily::Brake => (s * (1.0 + s * s * (-1.0 + 0.5 * s)), 0.5 * s * s * (1.0 - s).powi(3)),
            StopFamily::AlongPath => return None,
        })
    }
}

/// The paper's stop from `start` (the state at t0 + t_r) back to rest at `start.q` in `t_s` \[s\].
pub fn stop_trajectory(start: &JointState, t_s: f64) -> StopTrajectory {
    StopTrajectory::of(StopFamily::ReturnToStart, start, t_s)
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
pub fn stop_load(model: &RobotModel, rnea_data: &mut RneaData, stop: &StopTrajectory, samples: usize) -> StopLoad {
    let mut load = StopLoad { torque_ratio: 0.0, position_excess: 0.0 };
    for k in 0..samples {
        let s = stop.eval(stop.duration() * k as f64 / (samples - 1) as f64);
        let tau = rnea(model, rnea_data, &s.q, &s.dq, &s.ddq, Terms::ALL);
        for i in 0..MAX_JOINTS {
            load.torque_ratio = load.torque_ratio.max(tau[i].abs() / model.limits.tau_max[i]);
            let excess = (model.limits.q_min[i] - s.q[i]).max(s.q[i] - model.limits.q_max[i]);
            load.position_excess = load.position_excess.max(excess);
        }
    }
    load
}

/// Whether `stop` meets eq. (7) with the limits reduced to `(1 − torque_margin)·tau_max`, and
/// the joint limits, at every sample. Stops at the first violation; the samples are visited in
/// [`sample_order`] from the stop's braking peak, so that an infeasible stop is usually rejected
/// after one dynamics evaluation.
pub fn stop_is_feasible(
    model: &RobotModel,
    rnea_data: &mut RneaData,
    stop: &StopTrajectory,
    samples: usize,
    torque_margin: f64,
) -> bool {
    check_stop(model, rnea_data, stop, samples, torque_margin, None).is_ok()
}

/// Where a stop first failed its check: a sample that violates eq. (7) or a joint limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Violation {
    /// Index of the sample (0..samples, at t_s·k/(samples − 1)).
    pub sample: usize,
    /// Its load, max_i |tau_i| / ((1 − torque_margin)·tau_max,i) (> 1 for a torque violation;
    /// infinite outside a joint limit).
    pub load: f64,
}

/// [`stop_is_feasible`] with the violation it found. The samples are visited in [`sample_order`]
/// from `first` when given (a sample that violated in a similar stop: the one that binds moves
/// to its neighbours as t_s changes), else from the stop's braking peak. The verdict never
/// depends on the order.
pub fn check_stop(
    model: &RobotModel,
    rnea_data: &mut RneaData,
    stop: &StopTrajectory,
    samples: usize,
    torque_margin: f64,
    first: Option<usize>,
) -> Result<(), Violation> {
    let peak = first.filter(|&k| k < samples).map_or(stop.braking_peak(), |k| k as f64 / (samples - 1) as f64);
    let mut order = sample_order(samples, peak);
    // The first sample alone (where an infeasible stop usually violates), then the others
    // LANES at a time in the same order: the first violation among them is the one a sample by
    // sample loop would find, and their torques are the scalar RNEA's to the bit.
    let Some(k) = order.next() else {
        return Ok(());
    };
    let load = sample_load(model, rnea_data, stop, k, samples, torque_margin);
    if load.violated {
        return Err(Violation { sample: k, load: load.ratio });
    }
    let tau_max = model.limits.tau_max * (1.0 - torque_margin);
    let mut tau = [JointVec::zeros(); LANES];
    let (mut q, mut dq, mut ddq) = ([JointVec::zeros(); LANES], [JointVec::zeros(); LANES], [JointVec::zeros(); LANES]);
    loop {
        let mut ks = [0; LANES];
        let mut n = 0;
        while n < LANES {
            let Some(k) = order.next() else { break };
            ks[n] = k;
            n += 1;
        }
        if n == 0 {
            return Ok(());
        }
        // Lanes beyond the last sample repeat it (evaluated, not read).
        for l in 0..LANES {
            let s = sample_state(stop, ks[l.min(n - 1)], samples);
            (q[l], dq[l], ddq[l]) = (s.q, s.dq, s.ddq);
        }
        rnea_lanes(model, q.each_ref(), dq.each_ref(), ddq.each_ref(), Terms::ALL, &mut tau);
        for l in 0..n {
            let load = if within(&q[l], &model.limits.q_min, &model.limits.q_max) {
                torque_load(&tau[l], &tau_max)
            } else {
                SampleLoad { ratio: f64::INFINITY, violated: true }
            };
            if load.violated {
                return Err(Violation { sample: ks[l], load: load.ratio });
            }
        }
    }
}

/// The load of one sample of a stop ([`sample_load`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampleLoad {
    /// max_i |tau_i| / ((1 − torque_margin)·tau_max,i); infinite outside a joint limit.
    pub ratio: f64,
    /// Whether the sample violates eq. (7) or a joint limit (decided on the torques
    /// themselves, not on the rounded ratio).
    pub violated: bool,
}

/// The load at sample `k` of `samples` of `stop`: one dynamics evaluation.
pub fn sample_load(
    model: &RobotModel,
    rnea_data: &mut RneaData,
    stop: &StopTrajectory,
    k: usize,
    samples: usize,
    torque_margin: f64,
) -> SampleLoad {
    let s = sample_state(stop, k, samples);
    if !within(&s.q, &model.limits.q_min, &model.limits.q_max) {
        return SampleLoad { ratio: f64::INFINITY, violated: true };
    }
    let tau_max = model.limits.tau_max * (1.0 - torque_margin);
    torque_load(rnea(model, rnea_data, &s.q, &s.dq, &s.ddq, Terms::ALL), &tau_max)
}

/// The state at sample `k` of `samples` of `stop`, at t_s·k/(samples − 1).
fn sample_state(stop: &StopTrajectory, k: usize, samples: usize) -> JointState {
    stop.eval(stop.duration() * k as f64 / (samples - 1) as f64)
}

/// The load of the torques `tau` against the reduced limits `tau_max`.
fn torque_load(tau: &JointVec, tau_max: &JointVec) -> SampleLoad {
    let mut load = SampleLoad { ratio: 0.0, violated: false };
    for i in 0..MAX_JOINTS {
        load.ratio = load.ratio.max(tau[i].abs() / tau_max[i]);
        // A torque that is not a number violates.
        load.violated |= tau[i].abs() > tau_max[i] || tau[i].is_nan();
    }
    load
}

/// Sample indices 0..samples ordered by distance from `peak` (a share of t_s), where the stop
/// brakes hardest and short stops first exceed the torque limits ([`StopFamily::braking_peak`]).
pub fn sample_order(samples: usize, peak: f64) -> impl Iterator<Item = usize> {
    let last = (samples - 1) as f64;
    let centre = (peak * last).round() as isize;
    let n = samples as isize;
    (0..2 * n).filter_map(move |j| {
        let offset = if j % 2 == 0 { j / 2 } else { -(j / 2 + 1) };
        let k = centre + offset;
        (0..n).contains(&k).then_some(k as usize)
    })
}

fn within(q: &JointVec, lo: &JointVec, hi: &JointVec) -> bool {
    (0..MAX_JOINTS).all(|i| q[i] >= lo[i] && q[i] <= hi[i])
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

    /// Keeps the stop times T in `window` at which q + a T + b T² (a joint along a stop at
    /// one sample) stays within `limits`. The excursion over the window lies between its values
    /// at the ends and at the vertex: most joints cannot reach a limit at all, and need no set
    /// algebra.
    fn keep_within_limits(&mut self, q: f64, (lo, hi): (f64, f64), a: f64, b: f64, (t_lo, t_hi): (f64, f64)) {
        let e = |t: f64| t * (a + b * t);
        let vertex = if b != 0.0 { (-a / (2.0 * b)).clamp(t_lo, t_hi) } else { t_lo };
        let (e_min, e_max) = [e(t_lo), e(t_hi), e(vertex)]
            .into_iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(m, x), v| (m.min(v), x.max(v)));
        // q + a T + b T² ≤ q_max  and  q + a T + b T² ≥ q_min.
        if q + e_max > hi {
            self.keep_at_most_zero(b, a, q - hi);
        }
        if q + e_min < lo {
            self.keep_at_most_zero(-b, -a, lo - q);
        }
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

/// The stop times in [t_lo, t_hi] whose stop of `family` from `start` keeps every joint within
/// its limits at the `samples` instants the feasibility check uses (s = k/(samples − 1)),
/// computed exactly without dynamics: along the stop joint i is at
/// q_i + dq_i·T·p₁(s) + ddq_i·T²·p₂(s) (for the paper's stop p₁ = s − 6s³ + 8s⁴ − 3s⁵ and
/// p₂ = s²(1 − s)³/2), a quadratic in T at every sample, so each limit admits at most two
/// intervals of T and their intersection is the set. Joint limits bound the feasible stop
/// times from above as well as from below (a long stop swings the arm far), and can leave
/// islands narrower than any search grid; a search inside these intervals misses none.
pub fn joint_limit_intervals(
    model: &RobotModel,
    family: StopFamily,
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
    // Over [t_lo, t_hi] ⊂ [0, t_hi] the excursion T(a + bT) below, as computed, is at most
    // t_hi(|a| + |b| t_hi) in magnitude times a few roundings, which the factor 1 + 1e-9 covers
    // (and |a| ≤ |dq|·max|p₁|, |b| ≤ |ddq|·max|p₂| over the samples, to one rounding);
    // floating-point addition is monotonic, so a joint whose q ± that reach lies within its
    // limits passes both limit tests as computed, and is skipped with the same outcome: at every
    // sample when the bound over all samples clears it, else sample by sample.
    let bounded = (0.0..=t_hi).contains(&t_lo);
    let fraction = |k: usize| k as f64 / (samples - 1) as f64;
    let (mut p1_max, mut p2_max) = (0.0_f64, 0.0_f64);
    for (p1, p2) in (1..samples).map_while(|k| family.position_polynomials(fraction(k))) {
        (p1_max, p2_max) = (p1_max.max(p1.abs()), p2_max.max(p2.abs()));
    }
    let clear = |i: usize, reach: f64| bounded && start.q[i] + reach <= hi[i] && start.q[i] - reach >= lo[i];
    let mut near = [false; MAX_JOINTS];
    for (i, near) in near.iter_mut().enumerate() {
        let reach = t_hi * (start.dq[i].abs() * p1_max + start.ddq[i].abs() * p2_max * t_hi) * (1.0 + 1e-9);
        *near = !clear(i, reach);
    }
    for k in 1..samples {
        let Some((p1, p2)) = family.position_polynomials(fraction(k)) else {
            // Along the path: the task's pieces stay within the limits (the feasibility check
            // tests the positions at its samples all the same).
            break;
        };
        for i in (0..MAX_JOINTS).filter(|&i| near[i]) {
            let (a, b) = (start.dq[i] * p1, start.ddq[i] * p2);
            if clear(i, t_hi * (a.abs() + b.abs() * t_hi) * (1.0 + 1e-9)) {
                continue;
            }
            set.keep_within_limits(start.q[i], (lo[i], hi[i]), a, b, (t_lo, t_hi));
            if set.len == 0 {
                return Vec::new();
            }
        }
    }
    set.as_slice().to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// The joint-limit intervals without the shortcuts, every joint at every sample through the
    /// vertex test: the reference the routine with its shortcuts must reproduce to the bit.
    fn reference_intervals(
        model: &RobotModel,
        family: StopFamily,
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
            let Some((p1, p2)) = family.position_polynomials(k as f64 / (samples - 1) as f64) else {
                break;
            };
            for i in 0..MAX_JOINTS {
                let (a, b) = (start.dq[i] * p1, start.ddq[i] * p2);
                set.keep_within_limits(start.q[i], (lo[i], hi[i]), a, b, (t_lo, t_hi));
                if set.len == 0 {
                    return Vec::new();
                }
            }
        }
        set.as_slice().to_vec()
    }

    /// The intervals equal the reference's to the bit on random start states from deep inside
    /// the joint ranges to a hair from their limits, for the three quintic families and windows
    /// of stop times that do and do not start at 0.
    #[test]
    fn the_joint_limit_intervals_are_the_reference_to_the_bit() {
        let model = RobotModel::panda();
        let (q_min, q_max) = (model.limits.q_min, model.limits.q_max);
        let mut rng = Rng::new(9);
        let (mut cut, mut empty) = (0, 0);
        for case in 0..100_000 {
            let inset = [0.3, 0.05, 1e-3, 1e-9][case % 4];
            let q = JointVec::from_fn(|i, _| {
                let (lo, hi) = (q_min[i] + inset, q_max[i] - inset);
                match rng.next_u64() % 3 {
                    0 => lo,
                    1 => hi,
                    _ => rng.uniform(lo, hi),
                }
            });
            let scale = [0.1, 1.0, 3.0][case % 3];
            let dq = JointVec::from_fn(|_, _| scale * rng.uniform(-2.5, 2.5));
            let ddq = JointVec::from_fn(|_, _| scale * rng.uniform(-20.0, 20.0));
            let start = JointState { q, dq, ddq };
            let family = [StopFamily::ReturnToStart, StopFamily::Glide, StopFamily::Brake][case % 3];
            let (t_lo, t_hi) = [(0.01, 0.4), (0.0, 0.25), (0.05, 0.06), (-0.1, 0.3)][case % 4];
            let samples = [20, 10, 3][case % 3];
            let fast = joint_limit_intervals(&model, family, &start, t_lo, t_hi, samples);
            let slow = reference_intervals(&model, family, &start, t_lo, t_hi, samples);
            let bits = |v: &Intervals| v.iter().map(|(a, b)| (a.to_bits(), b.to_bits())).collect::<Vec<_>>();
            assert_eq!(bits(&fast), bits(&slow), "case {case}: {fast:?} vs {slow:?}");
            cut += (slow.len() == 1 && slow[0] != (t_lo, t_hi) || slow.len() > 1) as usize;
            empty += slow.is_empty() as usize;
        }
        assert!(cut > 5_000 && empty > 1_000, "{cut} cut by a limit, {empty} empty");
    }
}
