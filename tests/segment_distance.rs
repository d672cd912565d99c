//! Property tests of segment–segment distance and capsule clearance.

use proptest::prelude::*;
use safezones::geometry::{capsule_clearance, closest_points, segment_distance, Capsule, Segment};
use safezones::Vec3;

fn point() -> impl Strategy<Value = Vec3> {
    (-2.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64).prop_map(|(x, y, z)| Vec3::new(x, y, z))
}

fn segment() -> impl Strategy<Value = Segment> {
    prop_oneof![
        4 => (point(), point()).prop_map(|(a, b)| Segment::new(a, b)),
        // Degenerate (a point) and parallel cases are where closest-point code breaks.
        1 => point().prop_map(|a| Segment::new(a, a)),
    ]
}

fn brute_force(a: &Segment, b: &Segment, n: usize) -> f64 {
    let mut best = f64::INFINITY;
    for i in 0..=n {
        let p = a.at(i as f64 / n as f64);
        for j in 0..=n {
            best = best.min((p - b.at(j as f64 / n as f64)).norm());
        }
    }
    best
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn distance_is_symmetric_non_negative_and_minimal(a in segment(), b in segment()) {
        let d = segment_distance(&a, &b);
        // Never beyond the nearest pair of end points, which are points of the segments.
        let ends = [(a.a, b.a), (a.a, b.b), (a.b, b.a), (a.b, b.b)].map(|(p, q)| (p - q).norm());
        prop_assert!(d <= ends.iter().copied().fold(f64::INFINITY, f64::min) + 1e-12);
        prop_assert!((d - segment_distance(&b, &a)).abs() < 1e-12);
        // The closest points lie on the segments and realise the distance.
        let (p, q) = closest_points(&a, &b);
        prop_assert!(((p - q).norm() - d).abs() < 1e-12);
        // Sampling both segments on an n-grid overestimates by at most half a grid step each.
        let n = 200;
        let sampled = brute_force(&a, &b, n);
        let step = ((a.b - a.a).norm() + (b.b - b.a).norm()) / n as f64;
        prop_assert!(sampled >= d - 1e-9, "sampled {} below exact {}", sampled, d);
        prop_assert!(sampled - d <= step, "sampled {} vs exact {} (grid step {})", sampled, d, step);
    }

    #[test]
    fn parallel_segments(a in point(), dir in point(), offset in point(), s in 0.1..2.0f64) {
        prop_assume!(dir.norm() > 1e-3);
        let seg1 = Segment::new(a, a + dir);
        let seg2 = Segment::new(a + offset, a + offset + dir * s);
        let d = segment_distance(&seg1, &seg2);
        let sampled = brute_force(&seg1, &seg2, 400);
        let step = (dir.norm() * (1.0 + s)) / 400.0;
        prop_assert!(sampled >= d - 1e-9 && sampled - d <= step);
    }

    #[test]
    fn clearance_subtracts_both_radii(a in segment(), b in segment(), ra in 0.0..0.5f64, rb in 0.0..0.5f64) {
        let c = capsule_clearance(&Capsule::new(a, ra), &Capsule::new(b, rb));
        prop_assert!((c - (segment_distance(&a, &b) - ra - rb)).abs() < 1e-12);
    }
}
