//! A sequence of quintic segments played back to back: the nominal waypoint task q_d(t).

use super::quintic::{JointState, Quintic};
use crate::math::JointVec;

/// Quintic segments joined end to end; segment k starts when segment k − 1 ends.
#[derive(Debug, Clone, PartialEq)]
pub struct PiecewiseQuintic {
    segments: Vec<Quintic>,
    /// Start time of each segment \[s\] (the first is 0).
    starts: Vec<f64>,
}

impl PiecewiseQuintic {
    /// Rest-to-rest quintics through `waypoints` (the first is the start), each `segment_s` long.
    pub fn through_waypoints(waypoints: &[JointVec], segment_s: f64) -> Self {
        let segments = waypoints.windows(2).map(|w| Quintic::rest_to_rest(&w[0], &w[1], segment_s)).collect();
        Self::from_segments(segments)
    }

    /// Plays `segments` back to back.
    pub fn from_segments(segments: Vec<Quintic>) -> Self {
        let mut starts = Vec::with_capacity(segments.len());
        let mut t = 0.0;
        for s in &segments {
            starts.push(t);
            t += s.duration();
        }
        PiecewiseQuintic { segments, starts }
    }

    /// The segments.
    pub fn segments(&self) -> &[Quintic] {
        &self.segments
    }

    /// Total duration \[s\].
    pub fn duration(&self) -> f64 {
        self.starts.last().zip(self.segments.last()).map_or(0.0, |(t, s)| t + s.duration())
    }

    /// State at time `t` \[s\] (held at the ends outside [0, duration]).
    pub fn eval(&self, t: f64) -> JointState {
        let k = self.starts.partition_point(|&s| s <= t).saturating_sub(1);
        self.segments[k].eval(t - self.starts[k])
    }
}
