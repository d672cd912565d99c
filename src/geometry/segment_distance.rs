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

/// Closest points (on `a`, on `b`) between two segments, computed here in closed form
/// (Ericson §5.1.9: the unconstrained minimiser of the two lines' distance clamped to the unit
/// square, then each parameter re-projected once): the same pair as [`closest_points`] to
/// rounding where the pair is unique, a pair at the same distance where it is not (parallel
/// segments); about twice as fast as parry's general routine. The supervisor's directed stop
/// distance uses it, where it runs a few hundred times per tick.
#[inline]
pub fn closest_points_direct(a: &Segment, b: &Segment) -> (Vec3, Vec3) {
    closest_points_prepared(&Prepared::of(a), &Prepared::of(b))
}

/// A segment with its direction d = b − a and |d|², the parts of [`closest_points_direct`]
/// that depend on one segment alone, for a segment met many times.
#[derive(Debug, Clone, Copy)]
pub struct Prepared {
    /// The segment.
    pub segment: Segment,
    d: Vec3,
    dd: f64,
}

impl Prepared {
    /// `segment` prepared.
    #[inline]
    pub fn of(segment: &Segment) -> Self {
        let d = segment.b - segment.a;
        Prepared { segment: *segment, d, dd: d.norm_squared() }
    }

    /// |b − a|², as `(b - a).norm_squared()` computes it.
    #[inline]
    pub fn length_squared(&self) -> f64 {
        self.dd
    }
}

/// [`closest_points_direct`] of two prepared segments: the same points to the bit.
#[inline]
pub fn closest_points_prepared(pa: &Prepared, pb: &Prepared) -> (Vec3, Vec3) {
    const EPS: f64 = 1e-18;
    let (a, b) = (&pa.segment, &pb.segment);
    let (d1, d2, r) = (pa.d, pb.d, a.a - b.a);
    let (aa, ee, f) = (pa.dd, pb.dd, d2.dot(&r));
    let (s, t) = if aa <= EPS && ee <= EPS {
        (0.0, 0.0)
    } else if aa <= EPS {
        (0.0, (f / ee).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if ee <= EPS {
            ((-c / aa).clamp(0.0, 1.0), 0.0)
        } else {
            let bb = d1.dot(&d2);
            let denom = aa * ee - bb * bb;
            let s = if denom > EPS * aa * ee { ((bb * f - c * ee) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let t = (bb * s + f) / ee;
            if t < 0.0 {
                ((-c / aa).clamp(0.0, 1.0), 0.0)
            } else if t > 1.0 {
                (((bb - c) / aa).clamp(0.0, 1.0), 1.0)
            } else {
                (s, t)
            }
        }
    };
    (a.at(s), b.at(t))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    fn segment(rng: &mut Rng, scale: f64) -> Segment {
        let p = Vec3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
        let d = Vec3::new(rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0)) * scale;
        Segment::new(p, p + d)
    }

    /// The direct closest points against parry's on random, crossing, parallel, collinear and
    /// degenerate (point) segments: the same distance to 1e-12 m, the same points to 1e-9 m
    /// where the pair is unique (the segments far from parallel).
    #[test]
    fn direct_closest_points_agree_with_parrys() {
        let mut rng = Rng::new(11);
        let mut unique = 0;
        for n in 0..50_000 {
            let a = segment(&mut rng, [1.0, 0.3, 0.0][n % 3]);
            let mut b = segment(&mut rng, [1.0, 0.5, 1e-3, 0.0][n % 4]);
            if n % 7 == 0 {
                // Parallel to `a`, or collinear with it.
                let shift = if n % 14 == 0 { Vec3::zeros() } else { Vec3::new(0.1, -0.2, 0.05) };
                b = Segment::new(a.a + shift + (a.b - a.a) * 0.4, a.a + shift + (a.b - a.a) * rng.uniform(-1.0, 2.0));
            }
            let (p, q) = closest_points(&a, &b);
            let (p2, q2) = closest_points_direct(&a, &b);
            let (d, d2) = ((p - q).norm(), (p2 - q2).norm());
            assert!((d - d2).abs() < 1e-12, "{d} vs {d2} for {a:?} {b:?}");
            let (u, v) = ((a.b - a.a).normalize(), (b.b - b.a).normalize());
            if (a.b - a.a).norm() > 0.1 && (b.b - b.a).norm() > 0.1 && u.cross(&v).norm() > 0.1 {
                assert!((p - p2).norm() < 1e-9 && (q - q2).norm() < 1e-9, "{p:?} {q:?} vs {p2:?} {q2:?}");
                unique += 1;
            }
        }
        assert!(unique > 10_000, "{unique}");
    }
}
