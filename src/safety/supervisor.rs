//! The supervisory controller's state machine (paper Fig. 2 and 5; SPEC §8):
//! stopped at the start (released, like any restart, only once a tick finds the motion safe) →
//! tracking → stopping (the certified stop engaged) → stopped (the resting robot's restart
//! re-tested every tick under the [`RestartRule`]) → restarting (a rest-to-rest quintic to the
//! next waypoint, or after a stop along the path the path itself resumed) → tracking the
//! remaining segments. A stop may interrupt a restart. While tracking or restarting a decision
//! may command the path speed κ (`src/safety/scaling.rs`).

use serde::Serialize;

use crate::human::HumanState;
use crate::math::JointVec;
use crate::robot::{capsule_segments, forward_kinematics, RneaData, RobotModel};
use crate::trajectory::quintic::{acceleration_limited_duration, velocity_limited_duration};
use crate::trajectory::{JointState, Quintic};

use super::params::{RestartRule, StopEngagement, SupervisorParams};
use super::scaling::{Ahead, Clock, PathPlan, Timing};
use super::stop::{stop_is_feasible, StopTrajectory};
use super::strategies::{Decision, DecisionContext, StopStrategy};
use super::zones::{zones_intersect, zones_intersect_with_margin};

/// What the supervisor is doing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// Following the nominal task.
    Tracking,
    /// Following a stop trajectory to rest.
    Stopping,
    /// At rest, waiting for the zones to clear.
    Stopped,
    /// Following a restart trajectory to the next waypoint (after a stop along the path: the
    /// path, resumed from where it stopped).
    Restarting,
    /// The last waypoint has been reached.
    Done,
    /// The robot's safety layer faulted the run and brakes the arm (the supervisor is out of
    /// the loop; the episode records this mode, the supervisor never enters it).
    Braking,
}

impl Mode {
    /// Lower-case name (as in CSV files).
    pub fn as_str(&self) -> &'static str {
        match self {
            Mode::Tracking => "tracking",
            Mode::Stopping => "stopping",
            Mode::Stopped => "stopped",
            Mode::Restarting => "restarting",
            Mode::Done => "done",
            Mode::Braking => "braking",
        }
    }

    /// Every mode, in the order of [`Self::as_str`]'s arms.
    pub const ALL: [Mode; 6] =
        [Mode::Tracking, Mode::Stopping, Mode::Stopped, Mode::Restarting, Mode::Done, Mode::Braking];

    /// The mode named `text` (as in CSV files).
    pub fn parse(text: &str) -> Option<Mode> {
        Mode::ALL.into_iter().find(|m| m.as_str() == text)
    }
}

/// One supervisor tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickRecord {
    /// Tick time t0 \[s\].
    pub t: f64,
    /// Mode when the tick ran.
    pub mode: Mode,
    /// The strategy's decision (None while stopping or done: nothing to decide).
    pub decision: Option<Decision>,
    /// Whether the zones intersected the human (a stop was engaged or the robot stays stopped).
    pub danger: bool,
    /// Wall time of the strategy's decision \[ns\] (0 without a decision); for timing reports
    /// only, never for results.
    pub decision_ns: u32,
}

/// A motion being followed (see [`PathPlan`]).
type Plan = PathPlan;

/// A stop decided at a tick and engaged at `engage_at` = t0 + t_r.
#[derive(Debug, Clone, Copy)]
struct PendingStop {
    engage_at: f64,
    stop: StopTrajectory,
    resume_target: usize,
    /// The decision's search found no feasible stop (the stop is the fallback).
    fallback: bool,
}

/// An engaged stop, for metrics and plots.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StopEvent {
    /// Time the stop trajectory was engaged (t0 + t_r) \[s\].
    pub engaged_s: f64,
    /// Its stop time t_s \[s\].
    pub stop_time_s: f64,
    /// Where the stop comes to rest, q_f \[rad\] (q_i for the paper's stop).
    pub final_q: [f64; crate::math::N_JOINTS],
    /// Time the robot was released for a restart \[s\] (None if never).
    pub restarted_s: Option<f64>,
    /// Engaged within t_r + t_s,wc of the robot's last release from rest (the start or a
    /// restart): the release ran into the human again.
    pub re_stop: bool,
    /// Whether the engaged stop meets eq. (7) and the joint limits at the supervisor's
    /// feasibility samples (false: a worst-case fallback that the torque limits cannot track).
    pub feasible: bool,
    /// Whether the strategy's search found no feasible stop, so that this is the fallback of
    /// `[supervisor] fallback` ([`Decision::feasible`] is `Some(false)`).
    pub fallback: bool,
}

/// The supervisor of one run.
pub struct Supervisor {
    waypoints: Vec<JointVec>,
    segments: Vec<Quintic>,
    params: SupervisorParams,
    mode: Mode,
    plan: Plan,
    pending: Option<PendingStop>,
    engaged: Option<PendingStop>,
    /// The stop certified safe by the last tick that found no danger; it starts at that
    /// tick + t_r, i.e. at the next tick.
    backup: Option<PendingStop>,
    rest_q: JointVec,
    previous: Option<Decision>,
    finish_time: Option<f64>,
    rnea: RneaData,
    /// Stops engaged so far.
    pub stops: Vec<StopEvent>,
    /// Times \[s\] at which waypoints 1, 2, … were reached.
    pub arrivals: Vec<f64>,
    /// Time \[s\] the robot was last released from rest (the start, then each restart).
    released_at: Option<f64>,
    /// Since when \[s\] every tick has found the motion clear (`hold`); −∞ before any danger.
    clear_since: Option<f64>,
    /// How fast the task's path advanced at the last reference (κ).
    speed: f64,
}

impl Supervisor {
    /// A supervisor for the task through `waypoints` (the first is the start) with nominal
    /// `segments` (segment k ends at waypoint k + 1). The robot starts at rest: the first tick
    /// that finds the nominal motion safe (under the restart rule) starts it.
    pub fn new(waypoints: Vec<JointVec>, segments: Vec<Quintic>, params: SupervisorParams) -> Self {
        assert!(waypoints.len() == segments.len() + 1 && !segments.is_empty(), "a task has at least one segment");
        let plan = Plan::nominal(segments[0], 0.0, 1);
        Supervisor {
            rest_q: waypoints[0],
            waypoints,
            segments,
            params,
            mode: Mode::Stopped,
            plan,
            pending: None,
            engaged: None,
            backup: None,
            previous: None,
            finish_time: None,
            rnea: RneaData::default(),
            stops: Vec::new(),
            arrivals: Vec::new(),
            released_at: None,
            clear_since: Some(f64::NEG_INFINITY),
            speed: 0.0,
        }
    }

    /// Current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Time the last waypoint was reached (T-TIME) \[s\], once done.
    pub fn finish_time(&self) -> Option<f64> {
        self.finish_time
    }

    /// How fast the task's path advanced at the last [`Self::reference`]: the path speed κ while
    /// tracking or restarting (1 unless a strategy scales it) and along a path stop, 0 during a
    /// quintic stop (it leaves the path) and at rest.
    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// The motion ahead when following `plan` from `t`.
    fn ahead(&self, plan: &Plan, t: f64) -> Ahead<'_> {
        Ahead { plan: *plan, segments: &self.segments, t0: t }
    }

    /// Advances the state machine to time `t` and returns the reference the controller tracks.
    pub fn reference(&mut self, t: f64) -> JointState {
        let (state, speed) = self.advance(t);
        self.speed = speed;
        state
    }

    /// [`Self::reference`] with the path speed.
    fn advance(&mut self, t: f64) -> (JointState, f64) {
        loop {
            match self.mode {
                Mode::Tracking | Mode::Restarting => {
                    if let Some(p) = self.pending.filter(|p| t >= p.engage_at) {
                        self.pending = None;
                        self.engaged = Some(p);
                        self.rest_q = p.stop.final_configuration();
                        self.mode = Mode::Stopping;
                        continue;
                    }
                    // As for a stop below: a path speed that is not a number (a faulty
                    // strategy) keeps the piece, whose reference is then not a number either.
                    let end = self.plan.end_time();
                    if t < end || end.is_nan() {
                        return (self.plan.state(t), self.plan.speed(t));
                    }
                    self.arrivals.push(end);
                    if self.plan.target == self.segments.len() {
                        self.finish_time = Some(end);
                        self.pending = None;
                        self.rest_q = self.waypoints[self.plan.target];
                        self.mode = Mode::Done;
                        continue;
                    }
                    self.plan = self.plan.next(self.segments[self.plan.target]);
                    self.mode = Mode::Tracking;
                }
                Mode::Stopping => {
                    let p = self.engaged.expect("an engaged stop while stopping");
                    // Written so that a stop time that is not a number (a faulty strategy) keeps
                    // the stop engaged: its reference is not a number either, and the episode
                    // records the run as diverged.
                    let end = p.engage_at + p.stop.duration();
                    if t < end || end.is_nan() {
                        return (p.stop.eval(t - p.engage_at), p.stop.speed(t - p.engage_at));
                    }
                    self.mode = Mode::Stopped;
                }
                Mode::Stopped | Mode::Done | Mode::Braking => return (JointState::at_rest(self.rest_q), 0.0),
            }
        }
    }

    /// One supervisor tick at `t0` with the measured joint positions `q` and the human now.
    pub fn tick(
        &mut self,
        model: &RobotModel,
        strategy: &dyn StopStrategy,
        t0: f64,
        q: &JointVec,
        human: &HumanState,
    ) -> TickRecord {
        let mode = self.mode;
        let tr = self.params.reaction_time_s;
        // The motion the robot would follow if it is not stopped: the current plan, or, when at
        // rest, the restart it would begin now.
        let restart = (mode == Mode::Stopped).then(|| self.restart_plan(model, t0));
        let plan = match mode {
            Mode::Tracking | Mode::Restarting if self.pending.is_none() => self.plan,
            Mode::Stopped => restart.expect("built when stopped"),
            _ => return TickRecord { t: t0, mode, decision: None, danger: false, decision_ns: 0 },
        };
        let clock = std::time::Instant::now();
        let (decision, plan) = self.decide_along(model, strategy, &plan, t0, human);
        let decision_ns = clock.elapsed().as_nanos().min(u32::MAX as u128) as u32;
        let restart = restart.map(|_| plan);
        if matches!(mode, Mode::Tracking | Mode::Restarting) {
            self.plan = plan;
        }
        self.previous = Some(decision);
        let robot = capsule_segments(model, &forward_kinematics(model, q));
        let mut danger = zones_intersect(&robot, &decision.radii_m, human);
        if let (Some(p), false, RestartRule::Lookahead) = (&restart, danger, self.params.restart) {
            danger = !self.restart_stays_clear(model, strategy, p, t0, human);
        }
        let engage_at = t0 + tr;
        let planned = PendingStop {
            engage_at,
            stop: decision.stop,
            resume_target: self.ahead(&plan, t0).state(engage_at).1,
            fallback: decision.feasible == Some(false),
        };
        if danger {
            self.clear_since = None;
            if mode != Mode::Stopped {
                let backup = self.backup.filter(|b| {
                    self.params.engagement == StopEngagement::CertifiedBackup && (b.engage_at - t0).abs() < 1e-9
                });
                let stop = backup.unwrap_or(planned);
                self.pending = Some(stop);
                let window = tr + self.params.stop_time_worst_case_s;
                let p = &self.params;
                let feasible =
                    stop_is_feasible(model, &mut self.rnea, &stop.stop, p.feasibility_samples, p.torque_margin);
                self.stops.push(StopEvent {
                    engaged_s: stop.engage_at,
                    stop_time_s: stop.stop.duration(),
                    final_q: stop.stop.final_configuration().into(),
                    restarted_s: None,
                    re_stop: self.released_at.is_some_and(|r| stop.engage_at - r <= window + 1e-9),
                    feasible,
                    fallback: stop.fallback,
                });
            }
            self.backup = None;
        } else {
            let clear_since = *self.clear_since.get_or_insert(t0);
            if let Some(p) = restart.filter(|_| self.may_release(t0, clear_since)) {
                self.start_restart(p, t0);
            }
            self.backup = Some(planned);
        }
        TickRecord { t: t0, mode, decision: Some(decision), danger, decision_ns }
    }

    /// The motion from rest at `t0`: before any stop, the nominal task from its start; after
    /// one, a rest-to-rest quintic to the waypoint the stopped motion was heading to, as long
    /// as the larger of the velocity- and acceleration-limited durations (at least
    /// `restart_min_s`).
    fn restart_plan(&self, model: &RobotModel, t0: f64) -> Plan {
        let Some(engaged) = self.engaged else {
            return Plan::nominal(self.segments[0], t0, 1);
        };
        if let Some(path) = engaged.stop.path() {
            // Resume the path where the stop left it, κ rising from 0 as commanded.
            let (k, active, sigma) = path.end();
            let timing = Timing { at: t0, sigma, kappa: 0.0, rate: 0.0, ramp_s: 0.0, reached: 0.0 };
            return Plan { active, clock: Clock::Scaled(timing), target: engaged.resume_target + k };
        }
        let target = engaged.resume_target;
        let goal = self.waypoints[target];
        let span = goal - self.rest_q;
        let duration = velocity_limited_duration(&span, &model.limits.dq_max)
            .max(acceleration_limited_duration(&span, &model.limits.ddq_max))
            .max(self.params.restart_min_s);
        Plan::nominal(Quintic::rest_to_rest(&self.rest_q, &goal, duration), t0, target)
    }

    /// The strategy's decision for the robot following `plan` from `t` (κ commanded to 1: the
    /// task's own speed, or its resumption): the reaction states at t, t + t_r/2 and t + t_r,
    /// against the human as given; returns it with the plan under the path speed it commands.
    ///
    /// # Panics
    /// If the decision's stop does not start at the state predicted at t + t_r under that
    /// command (a strategy contract violation).
    fn decide_along(
        &mut self,
        model: &RobotModel,
        strategy: &dyn StopStrategy,
        plan: &Plan,
        t: f64,
        human: &HumanState,
    ) -> (Decision, Plan) {
        let tr = self.params.reaction_time_s;
        let ahead =
            Ahead { plan: *plan, segments: &self.segments, t0: t }.commanded(model, &mut self.rnea, &self.params, 1.0);
        let reaction = ahead.reaction(tr);
        let mut ctx = DecisionContext {
            model,
            params: &self.params,
            reaction: &reaction,
            human,
            previous: self.previous.as_ref(),
            rnea: &mut self.rnea,
            ahead: Some(ahead),
            speed: 1.0,
        };
        let decision = strategy.decide(&mut ctx);
        let (plan, start) = if decision.speed == 1.0 {
            (ahead.plan, reaction[2])
        } else {
            let commanded = ahead.commanded(model, &mut self.rnea, &self.params, decision.speed);
            (commanded.plan, commanded.state(t + tr).0)
        };
        assert!(
            starts_at(&decision.stop.start(), &start),
            "the strategy chose a stop that does not start at the predicted state at t0 + t_r \
             (build it with DecisionContext::stop or from DecisionContext::stop_start)"
        );
        (decision, plan)
    }

    /// `lookahead`: whether the strategy's zones around the robot, at `restart_samples`
    /// instants τ over `restart_horizon_s` of the motion `plan` begun at `t0`, stay clear of the
    /// human as he is now inflated by v_h·τ (wherever he walks meanwhile). The decisions made
    /// here only test; they are not the tick's decision.
    fn restart_stays_clear(
        &mut self,
        model: &RobotModel,
        strategy: &dyn StopStrategy,
        plan: &Plan,
        t0: f64,
        human: &HumanState,
    ) -> bool {
        let p = self.params;
        let n = p.restart_samples;
        (1..n).all(|i| {
            let tau = p.restart_horizon_s * i as f64 / (n - 1) as f64;
            let (decision, _) = self.decide_along(model, strategy, plan, t0 + tau, human);
            let now = self.ahead(plan, t0 + tau).state(t0 + tau).0;
            let robot = capsule_segments(model, &forward_kinematics(model, &now.q));
            !zones_intersect_with_margin(&robot, &decision.radii_m, human, p.human_speed_mps * tau)
        })
    }

    /// Whether a robot at rest whose motion is clear at `t0` (and has been since `clear_since`)
    /// may be released: it has rested `restart_dwell_s` since its stop ended, and under `hold`
    /// the motion has been clear for `restart_hold_s`.
    fn may_release(&self, t0: f64, clear_since: f64) -> bool {
        let p = &self.params;
        let rested_since = self.engaged.map_or(f64::NEG_INFINITY, |e| e.engage_at + e.stop.duration());
        let held = p.restart != RestartRule::Hold || t0 - clear_since >= p.restart_hold_s - 1e-9;
        held && t0 - rested_since >= p.restart_dwell_s - 1e-9
    }

    fn start_restart(&mut self, plan: Plan, t0: f64) {
        self.plan = plan;
        self.released_at = Some(t0);
        match self.stops.last_mut() {
            Some(last) => {
                last.restarted_s = Some(t0);
                self.mode = Mode::Restarting;
            }
            // The start: the nominal task itself.
            None => self.mode = Mode::Tracking,
        }
    }
}

/// Whether a stop starting at `a` starts at the predicted state `b`: equal to the last bit, or
/// both not a number (a faulty strategy's stop, which the episode reports as diverged).
fn starts_at(a: &JointState, b: &JointState) -> bool {
    let same = |x: f64, y: f64| x == y || (x.is_nan() && y.is_nan());
    (0..crate::math::N_JOINTS).all(|i| same(a.q[i], b.q[i]) && same(a.dq[i], b.dq[i]) && same(a.ddq[i], b.ddq[i]))
}
