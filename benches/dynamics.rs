//! Benchmarks of the rigid-body algorithms and the capsule geometry (SPEC §11).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use safezones::geometry::{segment_distance, Segment};
use safezones::robot::lanes::{rnea_lanes, LANES};
use safezones::robot::{
    capsule_segments, crba, forward_kinematics, inverse_dynamics, CrbaData, RneaData, RobotModel, Terms,
};
use safezones::{JointVec, Vec3};

fn state() -> (JointVec, JointVec, JointVec) {
    (
        JointVec::from([0.469, -0.619, -2.637, -2.721, 1.101, 3.440, -2.208]),
        JointVec::from([1.1, -0.7, 0.5, 1.3, -2.0, 0.9, 2.2]),
        JointVec::from([3.0, -4.0, 5.0, -6.0, 7.0, -8.0, 9.0]),
    )
}

fn bench(c: &mut Criterion) {
    let model = RobotModel::panda();
    let (q, dq, ddq) = state();
    let mut data = RneaData::default();
    c.bench_function("rnea (eq. 8, with gravity and friction)", |b| {
        b.iter(|| inverse_dynamics(&model, &mut data, black_box(&q), black_box(&dq), black_box(&ddq)))
    });
    let lanes = |v: &JointVec| -> [JointVec; LANES] { std::array::from_fn(|l| v * (1.0 + 0.01 * l as f64)) };
    let (ql, dql, ddql) = (lanes(&q), lanes(&dq), lanes(&ddq));
    c.bench_function("rnea at 4 states, one by one", |b| {
        b.iter(|| {
            let (q, dq, ddq) = (black_box(&ql), black_box(&dql), black_box(&ddql));
            std::array::from_fn::<_, LANES, _>(|l| inverse_dynamics(&model, &mut data, &q[l], &dq[l], &ddq[l]))
        })
    });
    c.bench_function("rnea at 4 states, in lanes", |b| {
        let mut tau = [JointVec::zeros(); LANES];
        b.iter(|| {
            let (q, dq, ddq) = (black_box(&ql), black_box(&dql), black_box(&ddql));
            rnea_lanes(&model, q.each_ref(), dq.each_ref(), ddq.each_ref(), Terms::ALL, &mut tau);
            tau
        })
    });
    let mut cd = CrbaData::default();
    c.bench_function("crba", |b| b.iter(|| *crba(&model, &mut cd, black_box(&q))));
    c.bench_function("fk + 4 capsules", |b| {
        b.iter(|| {
            let poses = forward_kinematics(&model, black_box(&q));
            capsule_segments(&model, &poses)
        })
    });
    let robot = capsule_segments(&model, &forward_kinematics(&model, &q));
    let human: [Segment; 6] = std::array::from_fn(|j| {
        let x = 0.6 + 0.05 * j as f64;
        Segment::new(Vec3::new(x, -0.2 + 0.08 * j as f64, -0.3), Vec3::new(x + 0.02, 0.1, 0.5))
    });
    c.bench_function("24 segment distances", |b| {
        b.iter(|| {
            let mut min = f64::INFINITY;
            for r in black_box(&robot) {
                for h in black_box(&human) {
                    min = min.min(segment_distance(r, h));
                }
            }
            min
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
