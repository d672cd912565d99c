//! Waypoint tasks (SPEC §7): the initial configuration q_d,0 and the waypoints, joined by
//! rest-to-rest quintics of equal duration; random or given explicitly.

use serde::{Deserialize, Serialize};

use super::piecewise::PiecewiseQuintic;
use super::quintic::{Quintic, REST_TO_REST_PEAK_VELOCITY};
use crate::geometry::{capsule_clearance, Capsule};
use crate::math::JointVec;
use crate::rng::Rng;
use crate::robot::{capsule_segments, forward_kinematics, inverse_dynamics, RneaData, RobotModel};

/// A task: `waypoints[0]` is q_d,0, each following one is reached `segment_s` after the last.
#[derive(Debug, Clone, PartialEq)]
pub struct Task {
    /// q_d,0 and the waypoints \[rad\].
    pub waypoints: Vec<JointVec>,
    /// Duration of each segment t_wp \[s\].
    pub segment_s: f64,
}

impl Task {
    /// The nominal rest-to-rest segments.
    pub fn segments(&self) -> Vec<Quintic> {
        self.nominal().segments().to_vec()
    }

    /// The nominal trajectory q_d(t).
    pub fn nominal(&self) -> PiecewiseQuintic {
        PiecewiseQuintic::through_waypoints(&self.waypoints, self.segment_s)
    }
}

/// `[task]` of an experiment: random tasks, or one explicit list of waypoints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSpec {
    /// Waypoints after q_d,0 (the paper: 5).
    #[serde(default = "default_waypoints")]
    pub waypoints: usize,
    /// t_wp \[s\] (the paper: 2 s).
    #[serde(default = "default_segment")]
    pub segment_time_s: f64,
    /// Samples per segment for the torque, self-collision and table checks.
    #[serde(default = "default_check_samples")]
    pub check_samples: usize,
    /// Fraction of each joint range kept clear at both ends when sampling configurations.
    #[serde(default = "default_margin")]
    pub limit_margin: f64,
    /// Resampling attempts per waypoint before the task is declared impossible.
    #[serde(default = "default_attempts")]
    pub max_attempts: usize,
    /// Explicit configurations (q_d,0 first), instead of random ones \[rad\].
    #[serde(default)]
    pub explicit_rad: Option<Vec<Vec<f64>>>,
    /// `[[task.pinned]]`: given tasks at given simulation indices, the others unchanged
    /// (e.g. the paper's Table 1 task beside Table 2's random ones).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub pinned: Vec<PinnedTask>,
    /// Whether explicit and pinned tasks are checked as random ones are (torque, velocity,
    /// self-collision and table at `check_samples` instants per segment); false runs them as
    /// given.
    #[serde(default = "default_check_explicit", skip_serializing_if = "is_true")]
    pub check_explicit: bool,
}

/// Most waypoints a task may have.
pub const MAX_WAYPOINTS: usize = 100;

impl crate::error::Validate for TaskSpec {
    fn validate(&self) -> Result<(), crate::error::Problem> {
        use crate::error::{check, Problem};
        let lists = self.explicit_rad.iter().map(|w| ("explicit_rad".to_string(), w));
        let pinned =
            self.pinned.iter().enumerate().map(|(i, p)| (format!("pinned[{i}].explicit_rad"), &p.explicit_rad));
        for (key, w) in lists.chain(pinned) {
            if w.len() < 2 || w.len() > MAX_WAYPOINTS + 1 {
                return Err(Problem::new(
                    key,
                    format!(
                        "has {} configurations, allowed: 2..={} (q_d,0 and up to {MAX_WAYPOINTS} waypoints)",
                        w.len(),
                        MAX_WAYPOINTS + 1
                    ),
                ));
            }
            if let Some((i, q)) = w.iter().enumerate().find(|(_, q)| !q.iter().all(|v| v.is_finite())) {
                return Err(Problem::new(format!("{key}[{i}]"), format!("is {q:?}, allowed: finite angles")));
            }
        }
        if self.explicit_rad.is_none() {
            check::within("waypoints", self.waypoints, 1, MAX_WAYPOINTS)?;
        }
        check::positive_at_most("segment_time_s", self.segment_time_s, 600.0, "s")?;
        check::within("check_samples", self.check_samples, 2, 100_000)?;
        check::fraction_below("limit_margin", self.limit_margin, 0.5)?;
        check::at_least("max_attempts", self.max_attempts, 1)
    }
}

fn default_check_explicit() -> bool {
    true
}

fn is_true(b: &bool) -> bool {
    *b
}

/// `[[task.pinned]]`: simulation `sim` runs the task through `explicit_rad` (q_d,0 first).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PinnedTask {
    /// The simulation index it takes.
    pub sim: usize,
    /// Its configurations, q_d,0 first \[rad\].
    pub explicit_rad: Vec<Vec<f64>>,
}

fn default_waypoints() -> usize {
    5
}
fn default_segment() -> f64 {
    2.0
}
fn default_check_samples() -> usize {
    41
}
fn default_margin() -> f64 {
    0.05
}
fn default_attempts() -> usize {
    100_000
}

impl Default for TaskSpec {
    fn default() -> Self {
        TaskSpec {
            waypoints: default_waypoints(),
            segment_time_s: default_segment(),
            check_samples: default_check_samples(),
            limit_margin: default_margin(),
            max_attempts: default_attempts(),
            explicit_rad: None,
            pinned: Vec::new(),
            check_explicit: true,
        }
    }
}

/// Whether configuration `q` is free of self-collision (the model's non-adjacent capsule
/// pairs do not overlap) and keeps the table capsules above the table plane.
pub fn configuration_is_clear(model: &RobotModel, q: &JointVec) -> bool {
    let segs = capsule_segments(model, &forward_kinematics(model, q));
    let capsule = |k: usize| Capsule::new(segs[k], model.capsules[k].radius);
    let self_clear = model.self_collision_pairs.iter().all(|&(a, b)| capsule_clearance(&capsule(a), &capsule(b)) > 0.0);
    let table_clear =
        model.table_capsules.iter().all(|&k| segs[k].a.z.min(segs[k].b.z) - model.capsules[k].radius > model.table_z);
    self_clear && table_clear
}

/// Whether the rest-to-rest segment `q0 → q1` of `duration` stays within the torque limits
/// (eq. 8 with friction) and clear of self-collision and the table at `samples` instants.
pub fn segment_is_valid(
    model: &RobotModel,
    rnea: &mut RneaData,
    q0: &JointVec,
    q1: &JointVec,
    duration: f64,
    samples: usize,
) -> bool {
    let seg = Quintic::rest_to_rest(q0, q1, duration);
    (0..samples).all(|k| {
        let s = seg.eval(duration * k as f64 / (samples - 1) as f64);
        model.within_torque_limits(&inverse_dynamics(model, rnea, &s.q, &s.dq, &s.ddq))
            && configuration_is_clear(model, &s.q)
    })
}

/// What makes the rest-to-rest segment `q0 → q1` of `duration` invalid at the first of
/// `samples` check instants where something does (the instant's index and a sentence naming
/// the joint, capsule pair or capsule), or None: the checks of [`segment_is_valid`] plus the
/// joint velocity limits, which a random segment meets by construction and a given one may not.
pub fn segment_problem(
    model: &RobotModel,
    rnea: &mut RneaData,
    q0: &JointVec,
    q1: &JointVec,
    duration: f64,
    samples: usize,
) -> Option<(usize, String)> {
    let seg = Quintic::rest_to_rest(q0, q1, duration);
    let l = &model.limits;
    for k in 0..samples {
        let t = duration * k as f64 / (samples - 1) as f64;
        let s = seg.eval(t);
        if let Some(j) = (0..model.dof()).find(|&j| s.dq[j].abs() > l.dq_max[j] * (1.0 + 1e-9)) {
            return Some((
                k,
                format!("joint {} moves at {:.4} rad/s, beyond dq_max = {} rad/s", j + 1, s.dq[j], l.dq_max[j]),
            ));
        }
        let tau = inverse_dynamics(model, rnea, &s.q, &s.dq, &s.ddq);
        if let Some(j) = (0..model.dof()).find(|&j| tau[j].abs() > l.tau_max[j]) {
            return Some((
                k,
                format!("joint {} needs {:.2} N·m, beyond tau_max = {} N·m", j + 1, tau[j], l.tau_max[j]),
            ));
        }
        let segs = capsule_segments(model, &forward_kinematics(model, &s.q));
        let capsule = |c: usize| Capsule::new(segs[c], model.capsules[c].radius);
        if let Some(&(a, b)) =
            model.self_collision_pairs.iter().find(|&&(a, b)| capsule_clearance(&capsule(a), &capsule(b)) <= 0.0)
        {
            return Some((k, format!("capsules {} and {} overlap (self-collision)", a + 1, b + 1)));
        }
        if let Some(&c) = model
            .table_capsules
            .iter()
            .find(|&&c| segs[c].a.z.min(segs[c].b.z) - model.capsules[c].radius <= model.table_z)
        {
            return Some((k, format!("capsule {} reaches the table plane z = {} m", c + 1, model.table_z)));
        }
    }
    None
}

/// Whether the random task rule can make every joint its segments' limiting one: a segment
/// moves its limiting joint j by Δq_j = dq_max_j·T/1.875 (its peak velocity then dq_max_j),
/// which must fit in the joint's range less the limit margins, (q_max − q_min)(1 − 2·margin).
/// A joint that cannot be limiting narrows the rule's directions to the others and makes its
/// random search fail far into a batch (the Unitree Z1's joints 2–5 at T = 2 s); the error
/// names the joint and the longest segment time for which every joint fits.
pub fn check_task_rule(model: &RobotModel, spec: &TaskSpec) -> Result<(), String> {
    let l = &model.limits;
    let t = spec.segment_time_s;
    let usable = |j: usize| (l.q_max[j] - l.q_min[j]) * (1.0 - 2.0 * spec.limit_margin);
    let step = |j: usize| l.dq_max[j] * t / REST_TO_REST_PEAK_VELOCITY;
    let n = model.dof();
    let Some(j) = (0..n)
        .filter(|&j| step(j) > usable(j))
        .max_by(|&a, &b| (step(a) / usable(a)).total_cmp(&(step(b) / usable(b))))
    else {
        return Ok(());
    };
    let longest = (0..n).map(|k| REST_TO_REST_PEAK_VELOCITY * usable(k) / l.dq_max[k]).fold(f64::INFINITY, f64::min);
    let share = usable(j) / step(j);
    Err(format!(
        "is {t} s: a segment whose limiting joint is joint {} would move it {:.3} rad (dq_max {} rad/s x {t} s / 1.875), \
         more than its {:.3} rad range less the task.limit_margin of {}; allowed: segment_time_s <= {:.3} s (every \
         joint fits), or joint {}'s velocity limit at {:.0} % (limits.dq_max_radps with limits.override_source)",
        j + 1,
        step(j),
        l.dq_max[j],
        usable(j),
        spec.limit_margin,
        (longest * 1000.0).floor() / 1000.0,
        j + 1,
        (share * 100.0).floor()
    ))
}

/// A random task, deterministic from `seed`: q_d,0 uniform within the (margin-reduced) joint
/// limits; each next waypoint displaced along a uniformly random direction, scaled so that
/// exactly one joint reaches its velocity limit at the middle of the segment
/// (peak = 1.875·Δq/T); anything violating joint limits, torque limits, self-collision or the
/// table is resampled.
pub fn random_task(model: &RobotModel, spec: &TaskSpec, seed: u64) -> Result<Task, String> {
    let mut rng = Rng::new(seed);
    let l = &model.limits;
    let margin = (l.q_max - l.q_min) * spec.limit_margin;
    let (lo, hi) = (l.q_min + margin, l.q_max - margin);
    let mut rnea = RneaData::default();
    let t = spec.segment_time_s;
    let n = model.dof();
    // One draw per joint, in joint order (the inert tail stays at zero and draws nothing).
    let start = (0..spec.max_attempts)
        .map(|_| JointVec::from_fn(|i, _| if i < n { rng.uniform(lo[i], hi[i]) } else { 0.0 }))
        .find(|q| configuration_is_clear(model, q) && segment_is_valid(model, &mut rnea, q, q, t, 2))
        .ok_or_else(|| format!("no valid initial configuration in {} attempts", spec.max_attempts))?;
    let mut waypoints = vec![start];
    for w in 0..spec.waypoints {
        let q0 = *waypoints.last().expect("starts with q_d,0");
        let next = (0..spec.max_attempts).find_map(|_| {
            let u = JointVec::from_fn(|i, _| if i < n { rng.uniform(-1.0, 1.0) } else { 0.0 });
            let ratio = (0..n).map(|i| REST_TO_REST_PEAK_VELOCITY * u[i].abs() / (t * l.dq_max[i])).fold(0.0, f64::max);
            if ratio < 1e-9 {
                return None;
            }
            let q1 = q0 + u / ratio;
            let inside = (0..n).all(|i| q1[i] >= lo[i] && q1[i] <= hi[i]);
            (inside && segment_is_valid(model, &mut rnea, &q0, &q1, t, spec.check_samples)).then_some(q1)
        });
        waypoints.push(next.ok_or_else(|| format!("no valid waypoint {} in {} attempts", w + 1, spec.max_attempts))?);
    }
    Ok(Task { waypoints, segment_s: t })
}
