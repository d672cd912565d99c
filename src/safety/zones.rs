//! Safety-zone radii (eq. 1–5, 9) and the intersection test against the human.

use crate::geometry::{closest_points, segment_distance, Segment};
use crate::human::{HumanState, N_HUMAN_CAPSULES};
use crate::math::{JointVec, Vec3};
use crate::robot::{capsule_endpoint_velocities, capsule_segments, forward_kinematics, RobotModel, N_ROBOT_CAPSULES};
use crate::trajectory::{JointState, Quintic};

use super::params::{DeltaMode, SupervisorParams};

/// Per-capsule values, capsules 1..4.
pub type CapsuleValues = [f64; N_ROBOT_CAPSULES];

/// Extreme points of the end caps of each capsule and their velocities (paper Fig. 1):
/// a_e = a − r_v·u, b_e = b + r_v·u with u the unit axis.
#[derive(Debug, Clone, Copy)]
pub struct EndCaps {
    /// The capsule axes.
    pub segments: [Segment; N_ROBOT_CAPSULES],
    /// Velocities of a_e and b_e [m/s].
    pub velocities: [(Vec3, Vec3); N_ROBOT_CAPSULES],
}

/// End-cap extreme points' velocities of the four capsules at (q, dq).
pub fn end_caps(model: &RobotModel, q: &JointVec, dq: &JointVec) -> EndCaps {
    let poses = forward_kinematics(model, q);
    let segments = capsule_segments(model, &poses);
    let ends = capsule_endpoint_velocities(model, &poses, dq);
    let velocities = std::array::from_fn(|k| {
        let (a, b) = (segments[k].a, segments[k].b);
        let (va, vb) = ends[k];
        let axis = b - a;
        let len = axis.norm();
        if len < 1e-12 {
            return (va, vb);
        }
        let u = axis / len;
        let rel = vb - va;
        let du = (rel - u * u.dot(&rel)) / len;
        let r = model.capsules[k].radius;
        (va - du * r, vb + du * r)
    });
    EndCaps { segments, velocities }
}

fn max_speed(v: &(Vec3, Vec3)) -> f64 {
    v.0.norm().max(v.1.norm())
}

/// Trapezoidal integral of per-capsule values sampled every `dt`, accumulated one sample at a
/// time (no buffer): dt·(v_1 + … + v_{n−2} + (v_0 + v_{n−1})/2).
struct Trapezoid {
    first: Option<CapsuleValues>,
    pending: Option<CapsuleValues>,
    inner: CapsuleValues,
}

impl Trapezoid {
    fn new() -> Self {
        Trapezoid { first: None, pending: None, inner: [0.0; N_ROBOT_CAPSULES] }
    }

    fn push(&mut self, v: CapsuleValues) {
        if self.first.is_none() {
            self.first = Some(v);
            return;
        }
        if let Some(p) = self.pending.replace(v) {
            for k in 0..N_ROBOT_CAPSULES {
                self.inner[k] += p[k];
            }
        }
    }

    fn integral(&self, dt: f64) -> CapsuleValues {
        let first = self.first.unwrap_or([0.0; N_ROBOT_CAPSULES]);
        let last = self.pending.unwrap_or(first);
        std::array::from_fn(|k| dt * (self.inner[k] + 0.5 * (first[k] + last[k])))
    }
}

/// S_r,k (eq. 2): distance travelled by each capsule's end caps during the reaction time,
/// the trapezoidal integral of their speed over the states at t0, t0 + t_r/2, t0 + t_r.
pub fn reaction_distances(model: &RobotModel, reaction: &[JointState; 3], t_r: f64) -> CapsuleValues {
    let mut integral = Trapezoid::new();
    for s in reaction {
        integral.push(end_caps(model, &s.q, &s.dq).velocities.map(|v| max_speed(&v)));
    }
    integral.integral(t_r / 2.0)
}

/// Unit vector from the human's closest point to the robot capsule's closest point, over the
/// six human capsules shifted by `shift`; `None` when they touch.
fn direction(robot: &Segment, human: &[Segment; N_HUMAN_CAPSULES], shift: &Vec3) -> Option<Vec3> {
    // Shifting the human by `shift` is shifting the robot segment by −shift.
    let moved = Segment::new(robot.a - shift, robot.b - shift);
    let mut best = (f64::INFINITY, Vec3::zeros());
    for h in human {
        let (cr, ch) = closest_points(&moved, h);
        let d = cr - ch;
        let n2 = d.norm_squared();
        if n2 < best.0 {
            best = (n2, d);
        }
    }
    let n = best.0.sqrt();
    (n > 1e-9).then(|| best.1 / n)
}

/// S_s,k (eq. 3): distance covered by each capsule during the stop, the trapezoidal integral
/// over `samples` points of v_δ,k (eq. 9) when `human` is given, or of the full end-cap speed
/// (undirected) when it is not. Directed: δ is re-evaluated per capsule at every sample while
/// that capsule's copy of the human moves towards it at v_h (from t0, so the reaction time is
/// included), or fixed at the start with [`DeltaMode::Constant`].
pub fn stop_distances(
    model: &RobotModel,
    stop: &Quintic,
    samples: usize,
    directed: Option<(&HumanState, &SupervisorParams)>,
) -> CapsuleValues {
    let dt = stop.duration() / (samples - 1) as f64;
    let mut integral = Trapezoid::new();
    let human_segments = directed.map(|(h, _)| h.segments());
    let mut shift = [Vec3::zeros(); N_ROBOT_CAPSULES];
    let mut fixed: [Option<Vec3>; N_ROBOT_CAPSULES] = [None; N_ROBOT_CAPSULES];
    for j in 0..samples {
        let s = stop.eval(dt * j as f64);
        let caps = end_caps(model, &s.q, &s.dq);
        let mut speed = [0.0; N_ROBOT_CAPSULES];
        for k in 0..N_ROBOT_CAPSULES {
            let v = &caps.velocities[k];
            speed[k] = match (directed, &human_segments) {
                (Some((_, params)), Some(human)) => {
                    let delta = match params.delta {
                        DeltaMode::Constant if j > 0 => fixed[k],
                        _ => {
                            if j == 0 {
                                // The human moves towards the robot during the reaction time too.
                                if let Some(d0) = direction(&caps.segments[k], human, &shift[k]) {
                                    shift[k] += d0 * (params.human_speed_mps * params.reaction_time_s);
                                }
                            }
                            let d = direction(&caps.segments[k], human, &shift[k]);
                            fixed[k] = d;
                            d
                        }
                    };
                    match delta {
                        Some(d) => {
                            if params.delta == DeltaMode::PerCapsule {
                                shift[k] += d * (params.human_speed_mps * dt);
                            }
                            v.0.dot(&d).abs().max(v.1.dot(&d).abs())
                        }
                        // Touching: no direction is defined, so take the full speed.
                        None => max_speed(v),
                    }
                }
                _ => max_speed(v),
            };
        }
        integral.push(speed);
    }
    integral.integral(dt)
}

/// Radii r_SZ,k = r_v,k + S_h + S_r,k + S_s,k + ξ (eq. 1, 4, 5).
pub fn radii(
    model: &RobotModel,
    params: &SupervisorParams,
    t_s: f64,
    s_r: &CapsuleValues,
    s_s: &CapsuleValues,
) -> CapsuleValues {
    let s_h = params.human_speed_mps * (params.reaction_time_s + t_s);
    std::array::from_fn(|k| model.capsules[k].radius + s_h + s_r[k] + s_s[k] + params.xi_m)
}

/// The intersection test: any of the 24 (robot zone, human capsule) pairs closer than
/// r_SZ,k + r_human,j.
pub fn zones_intersect(robot: &[Segment; N_ROBOT_CAPSULES], radii: &CapsuleValues, human: &HumanState) -> bool {
    robot
        .iter()
        .zip(radii)
        .any(|(r, rz)| human.capsules.iter().any(|h| segment_distance(r, &h.segment) < rz + h.radius))
}

/// Smallest actual clearance \[m\] between robot capsules (r_v) and human capsules.
pub fn min_clearance(model: &RobotModel, robot: &[Segment; N_ROBOT_CAPSULES], human: &HumanState) -> f64 {
    let mut min = f64::INFINITY;
    for (k, r) in robot.iter().enumerate() {
        for h in &human.capsules {
            min = min.min(segment_distance(r, &h.segment) - model.capsules[k].radius - h.radius);
        }
    }
    min
}
