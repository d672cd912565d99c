//! Benchmarks of one supervisor decision per strategy and of one full episode (SPEC §11).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use safezones::human::HumanModel;
use safezones::robot::{RneaData, RobotModel};
use safezones::safety::strategies::{DecisionContext, Registry};
use safezones::safety::SupervisorParams;
use safezones::sim::{run_episode, EpisodeSetup};
use safezones::trajectory::{random_task, TaskSpec};

fn bench(c: &mut Criterion) {
    let robot = RobotModel::panda();
    let human_model = HumanModel::operator_p95();
    let params = SupervisorParams::default();
    let task = random_task(&robot, &TaskSpec::default(), 42).unwrap();
    let nominal = task.nominal();
    // 200 consecutive ticks (1 s of the task, t_r apart), the human where he is then; each
    // decision sees the previous one, as in a run.
    let states: Vec<_> = (0..200)
        .map(|k| {
            let t = 3.0 + 0.005 * k as f64;
            ([nominal.eval(t), nominal.eval(t + 0.0025), nominal.eval(t + 0.005)], human_model.state_at(t))
        })
        .collect();
    let mut group = c.benchmark_group("supervisor decision (200 consecutive ticks)");
    for name in ["optimal", "tentative", "iso-static", "ssm-pfl"] {
        let strategy = Registry::builtin().build(name, &toml::Table::new()).unwrap();
        let mut rnea = RneaData::default();
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut previous = None;
                for (reaction, human) in &states {
                    let mut ctx = DecisionContext::new(&robot, &params, reaction, human, &mut rnea)
                        .with_previous(previous.as_ref());
                    previous = Some(black_box(strategy.decide(&mut ctx)));
                }
            })
        });
    }
    group.finish();

    // A supervisor tick as the episode runs it: the human posed at the tick, then approach (1)'s
    // decision; the synthetic default against the recorded people (a clip's pose costs its
    // forward kinematics).
    let mut group = c.benchmark_group("supervisor tick, human posed (200 consecutive ticks, optimal)");
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let people = [
        ("synthetic default", human_model.clone()),
        ("recorded walker", HumanModel::from_file(&root.join("humans/recorded/walker.toml")).unwrap()),
        ("recorded bench worker", HumanModel::from_file(&root.join("humans/recorded/bench-worker.toml")).unwrap()),
    ];
    let strategy = Registry::builtin().build("optimal", &toml::Table::new()).unwrap();
    let reactions: Vec<_> = (0..200)
        .map(|k| {
            let t = 3.0 + 0.005 * k as f64;
            (t, [nominal.eval(t), nominal.eval(t + 0.0025), nominal.eval(t + 0.005)])
        })
        .collect();
    for (label, person) in &people {
        let mut rnea = RneaData::default();
        group.bench_function(*label, |b| {
            b.iter(|| {
                let mut previous = None;
                for (t, reaction) in &reactions {
                    let human = person.state_at(*t);
                    let mut ctx = DecisionContext::new(&robot, &params, reaction, &human, &mut rnea)
                        .with_previous(previous.as_ref());
                    previous = Some(black_box(strategy.decide(&mut ctx)));
                }
            })
        });
        group.bench_function(format!("{label}: pose alone"), |b| {
            b.iter(|| reactions.iter().map(|(t, _)| black_box(person.state_at(*t)).people()).sum::<usize>())
        });
    }
    group.finish();

    let setup = EpisodeSetup::with_defaults(&robot, &human_model, params, 120.0);
    let mut group = c.benchmark_group("episode");
    group.sample_size(10);
    for name in ["optimal", "tentative", "iso-static"] {
        let strategy = Registry::builtin().build(name, &toml::Table::new()).unwrap();
        group.bench_function(name, |b| b.iter(|| run_episode(&setup, &task, strategy.as_ref()).t_time));
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
