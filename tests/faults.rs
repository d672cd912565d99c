//! Faults: a diverging run is recorded while the batch finishes (exit 2), an unusable output
//! folder is a clear error, and readers never see a half-written output file.
mod common;
use common::{bin, temp_dir};

use std::process::Command;

use safezones::experiment::{run_experiment, Experiment, RunOptions};

fn smoke_with(extra: &str) -> String {
    common::smoke_text() + extra
}

/// Through the library (the test-only `fault-nan` is registered here, not in the binary): the
/// batch finishes, every output is written, and the divergence is reported as an error naming
/// each run.
#[test]
fn a_diverging_run_is_recorded_and_the_others_finish() {
    let dir = temp_dir("diverge");
    let file = dir.join("broken.toml");
    std::fs::write(&file, smoke_with("\n[[approach]]\nname = \"broken\"\nstrategy = \"fault-nan\"\n")).unwrap();
    let out = dir.join("out");
    let mut experiment = Experiment::load_with(&file, &common::registry_with_faults()).unwrap();
    experiment.set_simulations(2).unwrap();
    let finished = run_experiment(&experiment, &RunOptions::new(&out)).unwrap();
    let err = finished.divergence().expect("the broken approach diverges").to_string();
    assert!(
        err.contains("2 run(s) diverged")
            && err.contains("sim 0 approach broken at t = ")
            && err.contains("sim 1 approach broken")
            && err.contains("every output was written"),
        "{err}"
    );
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    let rows: Vec<Vec<&str>> = runs.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2 * 4, "every run has its row");
    for r in &rows {
        let expected = if r[1] == "broken" { "diverged" } else { "ok" };
        assert_eq!(r[4], expected, "{r:?}");
    }
    for f in ["summary.csv", "table2.md", "fig10.png", "fig11.png", "timing.csv", "manifest.toml"] {
        assert!(out.join(f).exists(), "{f} written despite the divergence");
    }
    assert!(!out.join("runs.partial.csv").exists());
}

/// The binary knows no test-only strategy: `strategies` does not list `fault-nan`, and an
/// experiment naming it is refused with the known names.
#[test]
fn the_binary_registers_no_test_only_strategy() {
    let o = bin().arg("strategies").output().unwrap();
    let listed = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && listed.contains("optimal:") && listed.contains("fixed-time:"), "{listed}");
    assert!(!listed.contains("fault-nan") && !listed.contains("fault injection"), "{listed}");
    let dir = temp_dir("no-fault-nan");
    let file = dir.join("broken.toml");
    std::fs::write(&file, smoke_with("\n[[approach]]\nname = \"broken\"\nstrategy = \"fault-nan\"\n")).unwrap();
    let o = bin().arg("validate").arg(&file).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("approach[3].strategy") && err.contains("unknown strategy \"fault-nan\"; known: optimal"),
        "{err}"
    );
}

#[test]
fn an_unusable_output_folder_is_a_clear_error() {
    let dir = temp_dir("unwritable");
    let blocker = dir.join("a-file");
    std::fs::write(&blocker, "not a folder").unwrap();
    let out = blocker.join("results");
    let o = bin().args(["run", "experiments/smoke.toml", "--simulations", "1", "--out"]).arg(&out).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains(&out.display().to_string()) && err.contains("cannot create folder"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn readers_never_see_a_half_written_report() {
    let dir = temp_dir("atomic");
    let out = dir.join("out");
    let o = bin().args(["run", "experiments/smoke.toml", "--simulations", "1", "--out"]).arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let expected = std::fs::read(out.join("summary.csv")).unwrap();
    let png = std::fs::read(out.join("fig10.png")).unwrap();
    let stop = std::sync::atomic::AtomicBool::new(false);
    std::thread::scope(|s| {
        let reader = s.spawn(|| {
            let mut reads = 0;
            while !stop.load(std::sync::atomic::Ordering::SeqCst) {
                assert_eq!(std::fs::read(out.join("summary.csv")).unwrap(), expected, "summary.csv read half-written");
                assert_eq!(std::fs::read(out.join("fig10.png")).unwrap(), png, "fig10.png read half-written");
                reads += 1;
            }
            reads
        });
        for _ in 0..15 {
            safezones::experiment::outputs::write_reports(&out, "smoke: Table 2").unwrap();
        }
        stop.store(true, std::sync::atomic::Ordering::SeqCst);
        assert!(reader.join().unwrap() > 10);
    });
    let leftovers: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

/// A full disk: the batch fails with a clear error naming the file, no panic. As root (CI) on a
/// 12 KB tmpfs, which fills up; otherwise under a 16 KB file-size limit (the shell ignores the
/// limit's signal, so a write past it fails with "File too large"): either way the outputs
/// cannot be written, and the test always runs.
#[test]
fn a_full_disk_is_a_clear_error() {
    let dir = temp_dir("fulldisk");
    let mnt = dir.join("tiny");
    std::fs::create_dir_all(&mnt).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=12k", "tmpfs"])
        .arg(&mnt)
        .stderr(std::process::Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    let out = mnt.join("out");
    let o = if mounted {
        bin().args(["run", "experiments/smoke.toml", "--simulations", "1", "--out"]).arg(&out).output().unwrap()
    } else {
        let script = format!(
            "trap '' XFSZ; ulimit -f 32; exec {:?} run experiments/smoke.toml --simulations 1 --out {:?}",
            env!("CARGO_BIN_EXE_safezones"),
            out
        );
        Command::new("bash").args(["-c", &script]).current_dir(common::ROOT).output().unwrap()
    };
    if mounted {
        let _ = Command::new("umount").arg(&mnt).status();
    }
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    let full = if mounted { "No space left on device" } else { "File too large" };
    assert!(err.contains(full) && err.contains(&out.display().to_string()), "{err}");
    assert!(!err.contains("panicked"), "{err}");
}

/// A strategy that breaks the supervisor's contract (its stop starts at t0, not at t0 + t_r) ends
/// its run `diverged`, the supervisor's message as the cause, at the tick it broke it.
#[test]
fn a_strategy_breaking_the_contract_ends_its_run_diverged_with_the_cause() {
    use safezones::safety::stop::{StopFamily, StopTrajectory};
    use safezones::safety::strategies::{no_params, Decision, DecisionContext, StopStrategy, StrategyEntry};
    struct Elsewhere;
    impl StopStrategy for Elsewhere {
        fn decide(&self, ctx: &mut DecisionContext<'_>) -> Decision {
            let stop = StopTrajectory::of(StopFamily::ReturnToStart, &ctx.reaction[0], 0.2);
            ctx.decision(stop, ctx.zone_radii(&stop, true), None)
        }
    }
    const ELSEWHERE: StrategyEntry = StrategyEntry {
        name: "elsewhere",
        description: "test: a stop from the wrong state",
        parameters: &[],
        build: |t| no_params(t).map(|_| Box::new(Elsewhere) as Box<dyn StopStrategy>),
    };
    let dir = temp_dir("contract");
    let file = dir.join("contract.toml");
    std::fs::write(&file, smoke_with("\n[[approach]]\nname = \"wrong\"\nstrategy = \"elsewhere\"\n")).unwrap();
    let registry = safezones::safety::Registry::builtin().with(ELSEWHERE);
    let Experiment::Single(plan) = Experiment::load_with(&file, &registry).unwrap() else { panic!("one experiment") };
    let one = safezones::experiment::run_one(&plan, 1, 3).unwrap();
    assert_eq!(one.row.status, safezones::sim::RunStatus::Diverged);
    let cause = one.row.diverged_cause.unwrap();
    assert!(cause.contains("the supervisor tick panicked") && cause.contains("does not start"), "{cause}");
    assert!(cause.ends_with("(t = 0 s)"), "at the first tick: {cause}");
}
