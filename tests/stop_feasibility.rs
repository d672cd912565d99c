//! Feasibility sampling of stop trajectories: how far torques overshoot between samples, and
//! that the margin covers it.

use safezones::human::HumanModel;
use safezones::robot::{RneaData, RobotModel};
use safezones::safety::stop::{stop_load, stop_trajectory};
use safezones::safety::strategies::optimal::Optimal;
use safezones::safety::strategies::DecisionContext;
use safezones::safety::SupervisorParams;
use safezones::trajectory::{random_task, TaskSpec};

/// Worst dense (2000-sample) torque ratio of the stops `optimal` chooses with `samples`
/// feasibility samples and no margin, over states along random tasks.
fn worst_dense_ratio(samples: usize) -> f64 {
    let robot = RobotModel::panda();
    let human = HumanModel::operator_p95().state_at(0.0);
    let mut rnea = RneaData::default();
    let params = SupervisorParams { feasibility_samples: samples, torque_margin: 0.0, ..Default::default() };
    let mut worst: f64 = 0.0;
    for seed in 0..20u64 {
        let nominal = random_task(&robot, &TaskSpec::default(), seed).unwrap().nominal();
        for k in 0..50 {
            let t = nominal.duration() * k as f64 / 50.0;
            let reaction = [nominal.eval(t), nominal.eval(t + 0.0025), nominal.eval(t + 0.005)];
            let mut ctx = DecisionContext::new(&robot, &params, &reaction, &human, &mut rnea);
            if let Some(t_s) = Optimal::default().minimise(&mut ctx, 0.4) {
                let load = stop_load(&robot, &mut rnea, &stop_trajectory(&reaction[2], t_s), 2000);
                worst = worst.max(load.torque_ratio);
            }
        }
    }
    worst
}

#[test]
fn between_sample_overshoot_shrinks_with_density_and_stays_within_the_margin() {
    let (r10, r20, r40) = (worst_dense_ratio(10), worst_dense_ratio(20), worst_dense_ratio(40));
    println!("worst dense torque ratio: 10 samples {r10:.4}, 20 samples {r20:.4}, 40 samples {r40:.4}");
    // Stops sit at the limit, so the dense maximum is at least the sampled one (1.0).
    assert!(r10 >= 1.0 - 1e-3 && r20 >= 1.0 - 1e-3);
    assert!(r10 > r20 && r20 > r40, "denser sampling misses less");
    // The default (20 samples) overshoots by less than the default 5 % torque margin.
    let margin = SupervisorParams::default().torque_margin;
    assert!(r20 - 1.0 < margin, "overshoot {:.4} exceeds the margin {margin}", r20 - 1.0);
}
