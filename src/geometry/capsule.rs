//! Segments and capsules (sphere-swept lines, SSLs): the bounding volumes of robot and human.

use super::segment_distance::segment_distance;
use crate::math::Vec3;

/// A line segment from `a` to `b` \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// First end point.
    pub a: Vec3,
    /// Second end point.
    pub b: Vec3,
}

impl Segment {
    /// A segment from `a` to `b`.
    pub fn new(a: Vec3, b: Vec3) -> Self {
        Segment { a, b }
    }

    /// The point at parameter `s` ∈ [0, 1].
    #[inline]
    pub fn at(&self, s: f64) -> Vec3 {
        self.a + (self.b - self.a) * s
    }

    /// Length \[m\].
    pub fn length(&self) -> f64 {
        (self.b - self.a).norm()
    }

    /// Distance from `p` to the nearest point of the segment \[m\].
    pub fn distance_to_point(&self, p: &Vec3) -> f64 {
        let d = self.b - self.a;
        let l2 = d.norm_squared();
        let s = if l2 > 0.0 { ((p - self.a).dot(&d) / l2).clamp(0.0, 1.0) } else { 0.0 };
        (p - self.at(s)).norm()
    }
}

/// A capsule: the Minkowski sum of a segment and a ball of `radius` \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    /// The axis segment.
    pub segment: Segment,
    /// Radius \[m\].
    pub radius: f64,
}

impl Capsule {
    /// A capsule around `segment` with `radius`.
    pub fn new(segment: Segment, radius: f64) -> Self {
        Capsule { segment, radius }
    }
}

/// Clearance between two capsules \[m\]: segment distance minus both radii (negative when they
/// overlap).
#[inline]
pub fn capsule_clearance(a: &Capsule, b: &Capsule) -> f64 {
    segment_distance(&a.segment, &b.segment) - a.radius - b.radius
}

/// Horizontal (xy) distance from the z axis to the closest point of `segment` \[m\].
pub fn horizontal_distance_to_z_axis(segment: &Segment) -> f64 {
    let (a, b) = (segment.a.xy(), segment.b.xy());
    let d = b - a;
    let len2 = d.norm_squared();
    let s = if len2 > 0.0 { (-a.dot(&d) / len2).clamp(0.0, 1.0) } else { 0.0 };
    (a + d * s).norm()
}
