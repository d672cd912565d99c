//! Closest points and distance between two line segments (Ericson, *Real-Time Collision
//! Detection*, §5.1.9), delegated to parry3d-f64's specialised segment–segment routine.

use parry3d_f64::math::Vector as PVec;
use parry3d_f64::query::closest_points::closest_points_segment_segment_with_locations_nD;
use parry3d_f64::shape::SegmentPointLocation;

use super::Segment;
use crate::math::Vec3;

fn to_parry(v: &Vec3) -> PVec {
    PVec::new(v.x, v.y, v.z)
}

fn parameter(loc: SegmentPointLocation) -> f64 {
    match loc {
        SegmentPointLocation::OnVertex(0) => 0.0,
        SegmentPointLocation::OnVertex(_) => 1.0,
        SegmentPointLocation::OnEdge([_, s]) => s,
    }
}

/// Parameters (s, t) ∈ \[0,1\]² of the closest points `a.at(s)`, `b.at(t)`.
#[inline]
pub fn closest_parameters(a: &Segment, b: &Segment) -> (f64, f64) {
    let (la, lb) = closest_points_segment_segment_with_locations_nD(
        (&to_parry(&a.a), &to_parry(&a.b)),
        (&to_parry(&b.a), &to_parry(&b.b)),
    );
    (parameter(la), parameter(lb))
}

/// Closest points (on `a`, on `b`) between two segments \[m\].
#[inline]
pub fn closest_points(a: &Segment, b: &Segment) -> (Vec3, Vec3) {
    let (s, t) = closest_parameters(a, b);
    (a.at(s), b.at(t))
}

/// Minimum distance between two segments \[m\].
#[inline]
pub fn segment_distance(a: &Segment, b: &Segment) -> f64 {
    let (p, q) = closest_points(a, b);
    (p - q).norm()
}
