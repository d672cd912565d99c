//! A batch watched and stopped from another thread ([`BatchControl`]), and a strategy that
//! gives a fresh instance per run ([`StopStrategy::for_run`]).
mod common;
use common::{read, temp_dir};

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use safezones::experiment::{run_experiment, BatchControl, Experiment, RunOptions};
use safezones::safety::{Decision, DecisionContext, Registry, StopStrategy};

const SMOKE: &str = "experiments/smoke.toml";

/// Cancelled after two runs: the batch ends `Interrupted` with the finished rows in
/// runs.partial.csv and no runs.csv; resumed, it writes the uninterrupted batch's bytes.
#[test]
fn a_cancelled_batch_keeps_its_finished_rows_and_resumes_to_the_same_bytes() {
    let dir = temp_dir("batch-control");
    let mut experiment = Experiment::load(SMOKE.as_ref()).unwrap();
    experiment.set_simulations(4).unwrap();
    let whole = dir.join("whole");
    run_experiment(&experiment, &RunOptions::new(&whole).threads(Some(1))).unwrap();

    let out = dir.join("cut");
    let control = Arc::new(BatchControl::new());
    let watcher = {
        let control = control.clone();
        std::thread::spawn(move || {
            while control.progress().0 < 2 {
                std::thread::sleep(std::time::Duration::from_millis(5));
            }
            control.cancel();
        })
    };
    let opts = RunOptions::new(&out).threads(Some(1)).control(control.clone());
    let err = run_experiment(&experiment, &opts).err().expect("a cancelled batch is an error");
    watcher.join().unwrap();
    let safezones::Error::Interrupted { finished, .. } = err else { panic!("not Interrupted: {err}") };
    let total = 4 * 3;
    assert!((2..total).contains(&finished), "{finished} runs finished");
    assert_eq!(control.progress(), (finished, total));
    assert_eq!(read(&out.join("runs.partial.csv")).lines().count(), 1 + finished);
    assert!(!out.join("runs.csv").exists() && !out.join("summary.csv").exists());

    run_experiment(&experiment, &RunOptions::new(&out).resume(true)).unwrap();
    assert_eq!(read(&out.join("runs.csv")), read(&whole.join("runs.csv")));
}

/// A strategy counting the instances it makes and the runs each decides.
struct Fresh {
    made: Arc<AtomicUsize>,
    ticks: AtomicUsize,
    is_template: bool,
}

impl StopStrategy for Fresh {
    fn decide(&self, ctx: &mut DecisionContext<'_>) -> Decision {
        assert!(!self.is_template, "the template decided a run");
        self.ticks.fetch_add(1, Ordering::SeqCst);
        common::strategy("optimal").decide(ctx)
    }

    fn for_run(&self) -> Option<Box<dyn StopStrategy>> {
        self.made.fetch_add(1, Ordering::SeqCst);
        Some(Box::new(Fresh { made: self.made.clone(), ticks: AtomicUsize::new(0), is_template: false }))
    }
}

#[test]
fn a_strategy_with_for_run_decides_each_run_with_a_fresh_instance() {
    let made = Arc::new(AtomicUsize::new(0));
    let counter = made.clone();
    let registry = Registry::builtin().with_builder(
        "fresh",
        Arc::new(move |_: &toml::Table| {
            Ok(Box::new(Fresh { made: counter.clone(), ticks: AtomicUsize::new(0), is_template: true })
                as Box<dyn StopStrategy>)
        }),
    );
    let text = common::smoke_text() + "\n[[approach]]\nname = \"f\"\nstrategy = \"fresh\"\n";
    let dir = temp_dir("for-run");
    let file = dir.join("smoke-fresh.toml");
    std::fs::write(&file, text).unwrap();
    let mut experiment = Experiment::load_with(&file, &registry).unwrap();
    experiment.set_simulations(3).unwrap();
    run_experiment(&experiment, &RunOptions::new(dir.join("out"))).unwrap();
    assert_eq!(made.load(Ordering::SeqCst), 3, "one instance per run of the approach");
    let runs = read(&dir.join("out/runs.csv"));
    let rows: Vec<&str> = runs.lines().filter(|l| l.split(',').nth(1) == Some("f")).collect();
    assert_eq!(rows.len(), 3);
    assert!(rows.iter().all(|r| r.split(',').nth(4) == Some("ok")), "{rows:?}");
}
