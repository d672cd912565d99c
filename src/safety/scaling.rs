//! Time scaling along the nominal path and the path-consistent stop (issue 24).
//!
//! The reference follows its path q(σ) — the piece being followed, then the task's remaining
//! segments — at a path speed κ = dσ/dt ∈ [0, 1]. At κ ≡ 1 the path time is the task's time,
//! σ = t − start, evaluated exactly as the unscaled supervisor always did (so that results are
//! unchanged to the last bit, [`Clock::Nominal`]). Once a decision commands another κ, the
//! clock is [`Clock::Scaled`]: over the next supervisor period κ moves towards the commanded
//! value at a constant, bounded rate |κ̇| and is then held, and the reference is
//!
//!   q = q(σ),  dq = q'(σ) κ,  ddq = q''(σ) κ² + q'(σ) κ̇,
//!
//! so that the arm stays on its path whatever κ does. A [`PathStop`] brings κ to 0 within t_s
//! along the same path (a cubic κ(τ) from the current κ and κ̇ to κ = κ̇ = 0, which ends at rest
//! with zero acceleration), and a restart from it resumes the path with κ rising again.

use crate::math::MAX_JOINTS;
use crate::robot::{rnea, RneaData, RobotModel, Terms};
use crate::trajectory::{JointState, Quintic};

use super::params::SupervisorParams;

/// The state of `piece` at path time `sigma` traversed at path speed `kappa` changing at
/// `kappa_rate`: (q(σ), q'(σ) κ, q''(σ) κ² + q'(σ) κ̇).
pub fn scaled_state(piece: &Quintic, sigma: f64, kappa: f64, kappa_rate: f64) -> JointState {
    let s = piece.eval(sigma);
    JointState { q: s.q, dq: s.dq * kappa, ddq: s.ddq * (kappa * kappa) + s.dq * kappa_rate }
}

/// How the path time σ of the piece being followed advances with time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Clock {
    /// κ ≡ 1: σ = t − `start`.
    Nominal {
        /// When the piece began \[s\].
        start: f64,
    },
    /// κ commanded.
    Scaled(Timing),
}

/// A commanded path speed: from (`sigma`, `kappa`) at `at`, κ changes at the constant `rate`
/// κ̇ for `ramp_s` (one supervisor period: a command lasts until the next tick, so the
/// reference's acceleration changes only at ticks, which fall on plant steps) and is then held.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Timing {
    /// When the command was given \[s\].
    pub at: f64,
    /// Path time within the piece then \[s\].
    pub sigma: f64,
    /// κ then.
    pub kappa: f64,
    /// κ̇ during the ramp \[1/s\].
    pub rate: f64,
    /// How long the ramp lasts \[s\].
    pub ramp_s: f64,
    /// κ held after the ramp: `kappa + rate·ramp_s`, exactly the commanded value when the ramp
    /// reaches it (so that a path resumed to full speed is at κ = 1, not a rounding below).
    pub reached: f64,
}

impl Timing {
    /// (σ, κ, κ̇) at `t` (held at the command's values before it).
    pub fn at_time(&self, t: f64) -> (f64, f64, f64) {
        let tau = (t - self.at).max(0.0);
        let (ramp, a) = (self.ramp_s, self.rate);
        if tau < ramp {
            (self.sigma + tau * (self.kappa + 0.5 * a * tau), self.kappa + a * tau, a)
        } else {
            let sigma_ramp = self.sigma + ramp * (self.kappa + 0.5 * a * ramp);
            (sigma_ramp + self.reached * (tau - ramp), self.reached, 0.0)
        }
    }

    /// The first time at which σ reaches `length` (None if it never does: κ held at 0 short
    /// of it).
    pub fn reaches(&self, length: f64) -> Option<f64> {
        let left = length - self.sigma;
        if left <= 0.0 {
            return Some(self.at);
        }
        let (ramp, a) = (self.ramp_s, self.rate);
        // During the ramp: σ + κ τ + a τ²/2 = length, the root written without cancellation.
        let disc = self.kappa * self.kappa + 2.0 * a * left;
        if disc >= 0.0 {
            let root = self.kappa + disc.sqrt();
            if root > 0.0 {
                let tau = 2.0 * left / root;
                if tau <= ramp {
                    return Some(self.at + tau);
                }
            }
        }
        if self.reached <= 0.0 {
            return None;
        }
        let sigma_ramp = self.sigma + ramp * (self.kappa + 0.5 * a * ramp);
        Some(self.at + ramp + (length - sigma_ramp).max(0.0) / self.reached)
    }
}

/// A motion being followed: `active`, timed by `clock`, ends at waypoint `target`; the
/// task's segments from `target` on follow it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathPlan {
    /// The piece being followed (a nominal segment or a restart quintic).
    pub active: Quintic,
    /// How its path time advances.
    pub clock: Clock,
    /// The waypoint it ends at.
    pub target: usize,
}

impl PathPlan {
    /// The plan following `active` from `start` at κ ≡ 1.
    pub fn nominal(active: Quintic, start: f64, target: usize) -> Self {
        PathPlan { active, clock: Clock::Nominal { start }, target }
    }

    /// When the active piece ends \[s\] (∞ if κ is held at 0 short of its end).
    pub fn end_time(&self) -> f64 {
        match self.clock {
            Clock::Nominal { start } => start + self.active.duration(),
            Clock::Scaled(timing) => timing.reaches(self.active.duration()).unwrap_or(f64::INFINITY),
        }
    }

    /// (σ, κ, κ̇) at `t`.
    pub fn timing_at(&self, t: f64) -> (f64, f64, f64) {
        match self.clock {
            Clock::Nominal { start } => (t - start, 1.0, 0.0),
            Clock::Scaled(timing) => timing.at_time(t),
        }
    }

    /// The reference at `t` on the active piece.
    pub fn state(&self, t: f64) -> JointState {
        match self.clock {
            Clock::Nominal { start } => self.active.eval(t - start),
            Clock::Scaled(timing) => {
                let (sigma, kappa, rate) = timing.at_time(t);
                scaled_state(&self.active, sigma, kappa, rate)
            }
        }
    }

    /// Path speed κ at `t`.
    pub fn speed(&self, t: f64) -> f64 {
        self.timing_at(t).1
    }

    /// The plan continuing on `segment` (to waypoint `target + 1`) where the active piece ends.
    pub fn next(&self, segment: Quintic) -> Self {
        let clock = match self.clock {
            Clock::Nominal { start } => Clock::Nominal { start: start + self.active.duration() },
            Clock::Scaled(timing) => Clock::Scaled(Timing { sigma: timing.sigma - self.active.duration(), ..timing }),
        };
        PathPlan { active: segment, clock, target: self.target + 1 }
    }

    /// This plan moved on to the piece followed at `t` (ends of pieces are inclusive: at
    /// exactly the end of a piece it is still that piece).
    pub fn at(&self, segments: &[Quintic], t: f64) -> Self {
        let mut p = *self;
        while t > p.end_time() && p.target < segments.len() {
            p = p.next(segments[p.target]);
        }
        p
    }

    /// The plan with κ commanded at `t0` towards `target`, reached at `t0 + ramp_s` if
    /// |κ̇| ≤ `rate_max` allows it (else moved at that rate), then held. Itself when nothing
    /// changes: κ ≡ 1 kept on the nominal clock.
    pub fn commanded(&self, t0: f64, target: f64, rate_max: f64, ramp_s: f64) -> Self {
        if target == 1.0 && matches!(self.clock, Clock::Nominal { .. }) {
            return *self;
        }
        let (sigma, kappa, _) = self.timing_at(t0);
        // A κ that is not a number (a faulty strategy) makes the reference not a number, which
        // the episode reports as diverged, rather than a motion (min/max would drop the NaN).
        let rate = if target.is_nan() { f64::NAN } else { ((target - kappa) / ramp_s).min(rate_max).max(-rate_max) };
        let reached = if (target - kappa).abs() <= rate_max * ramp_s { target } else { kappa + rate * ramp_s };
        PathPlan { clock: Clock::Scaled(Timing { at: t0, sigma, kappa, rate, ramp_s, reached }), ..*self }
    }
}

/// A stop along the path: from the plan's state at its start, κ falls to 0 in `duration`
/// along the piece followed then and, if it gets there, the next one (held at that piece's
/// end beyond it: the task's segments end at rest at their waypoints).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathStop {
    pieces: [Quintic; 2],
    two: bool,
    sigma0: f64,
    kappa0: f64,
    rate0: f64,
    duration: f64,
}

impl PathStop {
    /// The stop of `duration` \[s\] beginning at `t` on `plan` (already moved on to the piece
    /// followed at `t`, see [`PathPlan::at`]); `next` is the segment after its active piece.
    ///
    /// κ starts from its value then with its rate of change κ̇₀ limited to
    /// [−3κ₀/t_s, 0]: a path speeding up would overshoot its speed (κ above κ₀, the path's
    /// own velocity limits exceeded) and one slowing faster than κ₀(1 − u)³ would reverse
    /// before it rests; within those bounds κ falls monotonically to 0 (a convex combination
    /// of the two extreme cubics). Where κ̇₀ is limited the reference's acceleration jumps at
    /// the start of the stop by q'(σ)·(κ̇₀ − limited); the feasibility check sees the stop as it
    /// is.
    pub fn new(plan: &PathPlan, next: Option<Quintic>, t: f64, duration: f64) -> Self {
        let (sigma0, kappa0, rate) = plan.timing_at(t);
        PathStop {
            pieces: [plan.active, next.unwrap_or(plan.active)],
            two: next.is_some(),
            sigma0,
            kappa0,
            rate0: rate.min(0.0).max(-3.0 * kappa0 / duration),
            duration,
        }
    }

    /// Stop time t_s \[s\].
    pub fn duration(&self) -> f64 {
        self.duration
    }

    /// (σ, κ, κ̇) `tau` after the stop began: κ(u) = κ₀(2u³ − 3u² + 1) + t_s κ̇₀(u³ − 2u² + u)
    /// with u = τ/t_s, the cubic from (κ₀, κ̇₀) to (0, 0); σ its integral.
    pub fn profile(&self, tau: f64) -> (f64, f64, f64) {
        let t = self.duration;
        let u = (tau / t).clamp(0.0, 1.0);
        let (k0, r) = (self.kappa0, t * self.rate0);
        let (u2, u3) = (u * u, u * u * u);
        let kappa = k0 * (2.0 * u3 - 3.0 * u2 + 1.0) + r * (u3 - 2.0 * u2 + u);
        let rate = (k0 * (6.0 * u2 - 6.0 * u) + r * (3.0 * u2 - 4.0 * u + 1.0)) / t;
        let u4 = u2 * u2;
        let sigma = self.sigma0 + t * (k0 * (0.5 * u4 - u3 + u) + r * (0.25 * u4 - 2.0 * u3 / 3.0 + 0.5 * u2));
        (sigma, kappa, rate)
    }

    /// The piece holding path time `sigma` (of the first piece) and the path time within it.
    fn locate(&self, sigma: f64) -> (usize, f64) {
        let first = self.pieces[0].duration();
        if self.two && sigma > first {
            (1, sigma - first)
        } else {
            (0, sigma)
        }
    }

    /// State `tau` after the stop began.
    pub fn eval(&self, tau: f64) -> JointState {
        let (sigma, kappa, rate) = self.profile(tau);
        let (k, sigma) = self.locate(sigma);
        scaled_state(&self.pieces[k], sigma, kappa, rate)
    }

    /// Where it comes to rest: the piece (0: the one followed at the start, 1: the next), the
    /// piece itself and the path time within it.
    pub fn end(&self) -> (usize, Quintic, f64) {
        let (sigma, _, _) = self.profile(self.duration);
        let (k, sigma) = self.locate(sigma);
        (k, self.pieces[k], sigma.min(self.pieces[k].duration()))
    }
}

/// The motion ahead of the robot at a supervisor tick: the plan it follows (or would follow
/// from rest) and the task's segments after it.
#[derive(Debug, Clone, Copy)]
pub struct Ahead<'a> {
    /// The plan at the tick.
    pub plan: PathPlan,
    /// The task's nominal segments (segment k ends at waypoint k + 1).
    pub segments: &'a [Quintic],
    /// The tick's time t0 \[s\].
    pub t0: f64,
}

impl Ahead<'_> {
    /// The reference at `t` ≥ t0 and the waypoint it is heading to.
    pub fn state(&self, t: f64) -> (JointState, usize) {
        let p = self.plan.at(self.segments, t);
        (p.state(t), p.target)
    }

    /// At `t`: the path's position q(σ), its tangent q'(σ) (the velocity at κ = 1) and κ.
    pub fn tangent(&self, t: f64) -> (JointState, f64) {
        let p = self.plan.at(self.segments, t);
        let (sigma, kappa, _) = p.timing_at(t);
        (p.active.eval(sigma), kappa)
    }

    /// The reaction states at t0, t0 + t_r/2 and t0 + t_r.
    pub fn reaction(&self, t_r: f64) -> [JointState; 3] {
        [0.0, 0.5 * t_r, t_r].map(|dt| self.state(self.t0 + dt).0)
    }

    /// The path stop of `t_s` beginning at t0 + `t_r`.
    pub fn path_stop(&self, t_r: f64, t_s: f64) -> PathStop {
        let t = self.t0 + t_r;
        let p = self.plan.at(self.segments, t);
        PathStop::new(&p, self.segments.get(p.target).copied(), t, t_s)
    }

    /// This motion with κ commanded towards `target` at t0: the fastest rate up to
    /// `rate_max` (halved up to eight times) whose reference over the reaction interval
    /// (t0, t0 + t_r/2, t0 + t_r) keeps the eq. (8) torques within (1 − `torque_margin`)·tau_max;
    /// κ held where it is if none does. Itself when nothing changes (κ ≡ 1 on the nominal clock).
    pub fn commanded(
        &self,
        model: &RobotModel,
        rnea_data: &mut RneaData,
        params: &SupervisorParams,
        target: f64,
    ) -> Self {
        let plan = &self.plan;
        if target == 1.0 && matches!(plan.clock, Clock::Nominal { .. }) {
            return *self;
        }
        let target = target.clamp(0.0, 1.0);
        let tau_max = model.limits.tau_max * (1.0 - params.torque_margin);
        let t_r = params.reaction_time_s;
        let mut rate = params.speed_rate_max_per_s;
        for _ in 0..=8 {
            let ahead = Ahead { plan: plan.commanded(self.t0, target, rate, t_r), ..*self };
            let within = ahead.reaction(params.reaction_time_s).iter().all(|s| {
                let tau = rnea(model, rnea_data, &s.q, &s.dq, &s.ddq, Terms::ALL);
                (0..MAX_JOINTS).all(|i| tau[i].abs() <= tau_max[i])
            });
            if within {
                return ahead;
            }
            rate *= 0.5;
        }
        Ahead { plan: plan.commanded(self.t0, target, 0.0, t_r), ..*self }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::JointVec;

    fn piece() -> Quintic {
        Quintic::rest_to_rest(&JointVec::zeros(), &JointVec::repeat(1.0), 2.0)
    }

    #[test]
    fn a_path_stop_falls_monotonically_to_rest_and_its_path_time_is_the_integral_of_kappa() {
        // From κ₀ = 0.8 with κ̇₀ from speeding up (limited to 0) to braking beyond −3κ₀/t_s.
        for rate in [4.0, 0.0, -2.0, -6.0, -30.0] {
            let timing = Timing { at: 0.0, sigma: 0.5, kappa: 0.8, rate, ramp_s: 1.0, reached: 0.8 + rate };
            let plan = PathPlan { active: piece(), clock: Clock::Scaled(timing), target: 1 };
            let stop = PathStop::new(&plan, None, 0.0, 0.4);
            let (mut last, mut integral, n) = (f64::INFINITY, 0.0, 4000);
            for k in 0..=n {
                let (_, kappa, _) = stop.profile(0.4 * k as f64 / n as f64);
                assert!(kappa <= last + 1e-15 && kappa >= -1e-15 && kappa <= 0.8 + 1e-15, "rate {rate}: κ = {kappa}");
                if k > 0 {
                    integral += 0.5 * (last + kappa) * 0.4 / n as f64;
                }
                last = kappa;
            }
            let (sigma, kappa, kappa_rate) = stop.profile(0.4);
            assert_eq!((kappa, kappa_rate), (0.0, 0.0), "rest, with no acceleration left");
            assert!((sigma - 0.5 - integral).abs() < 1e-7, "rate {rate}: σ {sigma} against ∫κ {integral}");
            assert_eq!(stop.eval(0.4).dq, JointVec::zeros());
        }
    }

    #[test]
    fn a_timing_reaches_a_path_time_where_its_integral_does() {
        let timing = Timing { at: 1.0, sigma: 0.2, kappa: 0.3, rate: 2.0, ramp_s: 0.1, reached: 0.5 };
        for length in [0.2, 0.21, 0.24, 0.5, 1.7] {
            let t = timing.reaches(length).unwrap();
            assert!((timing.at_time(t).0 - length).abs() < 1e-12, "{length}");
        }
        let held = Timing { at: 0.0, sigma: 0.2, kappa: 0.1, rate: -1.0, ramp_s: 0.1, reached: 0.0 };
        assert_eq!(held.reaches(1.0), None, "κ held at 0 short of it");
        assert_eq!(held.at_time(5.0), (0.2 + 0.1 * 0.1 - 0.5 * 0.01, 0.0, 0.0));
    }

    #[test]
    fn a_command_that_reaches_its_target_holds_it_exactly() {
        let plan = PathPlan::nominal(piece(), 0.0, 1);
        let slow = plan.commanded(0.3, 0.61, 10.0, 0.005);
        let back = slow.commanded(0.305, 1.0, 10.0, 0.005);
        assert_eq!(slow.speed(0.31), 0.95, "clipped by the rate: 1 − 10 · 0.005");
        let again = slow.commanded(0.31, 0.97, 10.0, 0.005);
        assert_eq!(again.speed(0.4), 0.97);
        assert_eq!(back.speed(0.4), 1.0);
        assert_eq!(plan.commanded(0.3, 1.0, 10.0, 0.005), plan, "κ ≡ 1 keeps the nominal clock");
    }
}
