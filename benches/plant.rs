//! Benchmarks of one 1 ms plant step (rapier and native, per substep setting) and of one
//! control step (controller + plant).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use safezones::robot::RobotModel;
use safezones::sim::native_plant::{Integrator, NativePlant};
use safezones::sim::rapier_plant::RapierPlant;
use safezones::sim::{ControllerSpec, Plant, PlantEffects, TrackingController};
use safezones::trajectory::JointState;
use safezones::JointVec;

fn bench(c: &mut Criterion) {
    let model = RobotModel::panda();
    let q = JointVec::from([0.469, -0.619, -2.637, -2.721, 1.101, 3.440, -2.208]);
    // At rest under gravity compensation the arm holds still (tests/plant.rs), so every
    // iteration steps the same state without a reset inside the timed loop.
    let dq = JointVec::zeros();
    let mut rd = safezones::robot::RneaData::default();
    let tau = safezones::robot::gravity_vector(&model, &mut rd, &q);
    let mut group = c.benchmark_group("plant step (1 ms)");
    for substeps in [1u32, 2, 4] {
        let mut plants: Vec<Box<dyn Plant>> = vec![
            Box::new(RapierPlant::new(&model, 1e-3, substeps, PlantEffects::ALL)),
            Box::new(NativePlant::new(&model, 1e-3, substeps, Integrator::SemiImplicitEuler, PlantEffects::ALL)),
            Box::new(NativePlant::new(&model, 1e-3, substeps, Integrator::Rk4, PlantEffects::ALL)),
        ];
        for plant in &mut plants {
            plant.reset(&q, &dq);
            group.bench_function(format!("{} x{substeps}", plant.name()), |b| b.iter(|| plant.step(black_box(&tau))));
        }
    }
    group.finish();
    let mut plant = RapierPlant::new(&model, 1e-3, 1, PlantEffects::ALL);
    let mut controller = TrackingController::new(&ControllerSpec::default());
    let reference = JointState { q, dq, ddq: JointVec::zeros() };
    plant.reset(&q, &dq);
    c.bench_function("control step (controller + rapier step)", |b| {
        b.iter(|| {
            let (qm, dqm) = plant.state();
            let tau = controller.torque(&model, &reference, &qm, &dqm);
            plant.step(&tau);
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
