//! Quintic (five-degree) polynomials in joint space with general boundary conditions.

use crate::math::{JointVec, MAX_JOINTS};

/// Peak velocity of a rest-to-rest quintic over displacement Δq in time T is
/// `REST_TO_REST_PEAK_VELOCITY · Δq / T` (reached at T/2): 15/8.
pub const REST_TO_REST_PEAK_VELOCITY: f64 = 1.875;

/// Peak |acceleration| of a rest-to-rest quintic is `REST_TO_REST_PEAK_ACCELERATION · Δq / T²`
/// (reached at T/2 ∓ T/(2√3)): 10/√3.
pub const REST_TO_REST_PEAK_ACCELERATION: f64 = 5.773_502_691_896_258;

/// Position, velocity and acceleration of a joint-space trajectory at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointState {
    /// \[rad\]
    pub q: JointVec,
    /// [rad/s]
    pub dq: JointVec,
    /// [rad/s²]
    pub ddq: JointVec,
}

impl JointState {
    /// A state at rest at `q`.
    pub fn at_rest(q: JointVec) -> Self {
        JointState { q, dq: JointVec::zeros(), ddq: JointVec::zeros() }
    }
}

/// `q(t) = Σ c_k t^k`, k = 0..5, for t ∈ [0, T]; held at the end state for t > T and at the
/// start state for t < 0.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Quintic {
    coeffs: [JointVec; 6],
    duration: f64,
}

impl Quintic {
    /// The unique quintic meeting position, velocity and acceleration at both ends in time
    /// `duration` \[s\] (> 0).
    pub fn new(start: &JointState, end: &JointState, duration: f64) -> Self {
        debug_assert!(duration > 0.0, "quintic duration must be positive");
        let t = duration;
        let (t2, t3) = (t * t, t * t * t);
        let (t4, t5) = (t3 * t, t3 * t2);
        let (q0, v0, a0) = (&start.q, &start.dq, &start.ddq);
        let (q1, v1, a1) = (&end.q, &end.dq, &end.ddq);
        let h = q1 - q0;
        let c3 = (h * 20.0 - (v1 * 8.0 + v0 * 12.0) * t - (a0 * 3.0 - a1) * t2) / (2.0 * t3);
        let c4 = (h * -30.0 + (v1 * 14.0 + v0 * 16.0) * t + (a0 * 3.0 - a1 * 2.0) * t2) / (2.0 * t4);
        let c5 = (h * 12.0 - (v1 + v0) * (6.0 * t) + (a1 - a0) * t2) / (2.0 * t5);
        Quintic { coeffs: [*q0, *v0, a0 * 0.5, c3, c4, c5], duration }
    }

    /// Rest-to-rest quintic from `q0` to `q1` in `duration` \[s\].
    pub fn rest_to_rest(q0: &JointVec, q1: &JointVec, duration: f64) -> Self {
        Self::new(&JointState::at_rest(*q0), &JointState::at_rest(*q1), duration)
    }

    /// Duration T \[s\].
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// State at time `t` \[s\] from the start (clamped to [0, T]). A non-finite duration (a
    /// faulty strategy's stop time) or a time that is not a number (a faulty path speed) yields
    /// a non-finite state, which the episode records as a divergence, rather than a panic or the
    /// start state (`max` alone would drop the NaN).
    pub fn eval(&self, t: f64) -> JointState {
        let t = if t.is_nan() { t } else { t.max(0.0).min(self.duration) };
        let c = &self.coeffs;
        let q = c[0] + (c[1] + (c[2] + (c[3] + (c[4] + c[5] * t) * t) * t) * t) * t;
        let dq = c[1] + (c[2] * 2.0 + (c[3] * 3.0 + (c[4] * 4.0 + c[5] * (5.0 * t)) * t) * t) * t;
        let ddq = c[2] * 2.0 + (c[3] * 6.0 + (c[4] * 12.0 + c[5] * (20.0 * t)) * t) * t;
        JointState { q, dq, ddq }
    }

    /// State at the start.
    pub fn start(&self) -> JointState {
        self.eval(0.0)
    }

    /// State at the end.
    pub fn end(&self) -> JointState {
        self.eval(self.duration)
    }
}

/// Shortest duration \[s\] of a rest-to-rest quintic over `dq_span` = q1 − q0 whose peak
/// velocity stays within `dq_max` (one joint reaches it exactly).
pub fn velocity_limited_duration(dq_span: &JointVec, dq_max: &JointVec) -> f64 {
    (0..MAX_JOINTS).map(|i| REST_TO_REST_PEAK_VELOCITY * dq_span[i].abs() / dq_max[i]).fold(0.0, f64::max)
}

/// Shortest duration \[s\] of a rest-to-rest quintic over `dq_span` whose peak acceleration
/// stays within `ddq_max` (one joint reaches it exactly).
pub fn acceleration_limited_duration(dq_span: &JointVec, ddq_max: &JointVec) -> f64 {
    (0..MAX_JOINTS).map(|i| (REST_TO_REST_PEAK_ACCELERATION * dq_span[i].abs() / ddq_max[i]).sqrt()).fold(0.0, f64::max)
}
