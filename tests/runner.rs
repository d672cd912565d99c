//! The runner end to end through the binary: determinism across threads, shards and resumption,
//! refusing to overwrite, the runs.csv header, and a user strategy run beside approaches 1–3.
mod common;
use common::{bin, temp_dir};

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn run(args: &[&str], out: &Path) -> std::process::Output {
    let o = bin().arg("run").args(args).arg("--out").arg(out).output().unwrap();
    assert!(o.status.success(), "run {args:?} failed: {}", String::from_utf8_lossy(&o.stderr));
    o
}

use common::read;

const SMOKE: &str = "experiments/smoke.toml";

#[test]
fn runs_csv_is_identical_for_any_thread_count_and_for_merged_shards() {
    let dir = temp_dir("determinism");
    let (one, two) = (dir.join("t1"), dir.join("t2"));
    run(&[SMOKE, "--simulations", "2", "--threads", "1"], &one);
    run(&[SMOKE, "--simulations", "2", "--threads", "2"], &two);
    let reference = read(&one.join("runs.csv"));
    assert_eq!(reference, read(&two.join("runs.csv")));
    assert_eq!(read(&one.join("summary.csv")), read(&two.join("summary.csv")));
    assert_eq!(read(&one.join("table2.md")), read(&two.join("table2.md")));
    assert_eq!(std::fs::read(one.join("fig10.png")).unwrap(), std::fs::read(two.join("fig10.png")).unwrap());

    let expected_header = "sim,approach,strategy,seed,status,fault_reason,fault_joint,fault_at_s,diverged_cause,t_time_s,r_idle_pct,\
c_act_ws_pct,r_stops,ts_rms_s,rsz_rms_m_1,rsz_rms_m_2,rsz_rms_m_3,rsz_rms_m_4,tau_stop_max_nm_1,tau_stop_max_nm_2,\
tau_stop_max_nm_3,tau_stop_max_nm_4,tau_stop_max_nm_5,tau_stop_max_nm_6,tau_stop_max_nm_7,min_sep_moving_m,min_sep_m,\
contact_within_vh_m,contact_within_vh_s,contact_beyond_vh_m,contact_beyond_vh_s,contact_sensing_m,contact_sensing_s,\
contact_standing_m,contact_standing_s,contact_speed_mps,human_fastest_mps,human_speed_ratio,pfl_ratio_max,pfl_over_limit,\
idle_per_stop_s,re_stops,fallback_stops,infeasible_stops,saturated_steps,max_tracking_error_rad,\
reduced_speed_pct,mean_path_speed,progress_pct";
    assert_eq!(reference.lines().next().unwrap(), expected_header);
    assert_eq!(reference.lines().count(), 1 + 2 * 3);

    let (s1, s2, merged) = (dir.join("s1"), dir.join("s2"), dir.join("merged"));
    run(&[SMOKE, "--simulations", "2", "--shard", "1/2"], &s1);
    run(&[SMOKE, "--simulations", "2", "--shard", "2/2"], &s2);
    assert!(read(&s1.join("runs.csv")).lines().count() < 1 + 6, "a shard holds part of the runs");
    let o = bin().arg("merge").arg(&s1).arg(&s2).arg("--out").arg(&merged).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(read(&merged.join("runs.csv")), reference);
    assert_eq!(read(&merged.join("summary.csv")), read(&one.join("summary.csv")));

    // `report` regenerates the same bytes from runs.csv.
    std::fs::remove_file(one.join("summary.csv")).unwrap();
    assert!(bin().arg("report").arg(&one).output().unwrap().status.success());
    assert_eq!(read(&one.join("summary.csv")), read(&two.join("summary.csv")));

    // A merge with a shard missing names what is missing.
    let o = bin().arg("merge").arg(&s1).arg("--out").arg(dir.join("incomplete")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("missing") && err.contains("sim"), "{err}");
}

/// Starts a batch into `out`, waits until at least two rows are appended and returns it still
/// running. On a loaded machine this thread can be scheduled so late that the batch has finished
/// by then; that attempt proves nothing, so the folder is cleared and the batch started again
/// (three attempts, then the test fails).
fn start_and_wait_for_rows(out: &Path) -> std::process::Child {
    for _ in 0..3 {
        let _ = std::fs::remove_dir_all(out);
        let mut child = bin()
            .args(["run", SMOKE, "--simulations", "3", "--threads", "1", "--out"])
            .arg(out)
            .stderr(Stdio::null())
            .stdout(Stdio::null())
            .spawn()
            .unwrap();
        let partial = out.join("runs.partial.csv");
        let start = Instant::now();
        loop {
            let rows = std::fs::read_to_string(&partial).map(|t| t.lines().count().saturating_sub(1)).unwrap_or(0);
            if rows >= 2 {
                break;
            }
            assert!(start.elapsed() < Duration::from_secs(120), "no rows appeared");
            std::thread::sleep(Duration::from_millis(20));
        }
        if child.try_wait().unwrap().is_none() {
            return child;
        }
    }
    panic!("the batch finished before it could be interrupted, three times");
}

/// Whether this process ignores SIGINT (and so will the batch it starts): a shell without job
/// control starts background commands so, and then Ctrl-C cannot stop anything.
fn sigint_ignored() -> bool {
    let status = std::fs::read_to_string("/proc/self/status").unwrap_or_default();
    let mask = status.lines().find_map(|l| l.strip_prefix("SigIgn:")).map(str::trim);
    mask.and_then(|m| u64::from_str_radix(m, 16).ok()).is_some_and(|m| m & (1 << (2 - 1)) != 0)
}

#[test]
fn an_interrupted_batch_resumes_to_the_same_bytes() {
    assert!(
        !sigint_ignored(),
        "the tests were started with SIGINT ignored (a background job of a shell without job control): \
         run them in the foreground, or with `set -m`"
    );
    let dir = temp_dir("sigint");
    let (whole, interrupted) = (dir.join("whole"), dir.join("interrupted"));
    run(&[SMOKE, "--simulations", "3", "--threads", "1"], &whole);
    let mut child = start_and_wait_for_rows(&interrupted);
    let status = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    assert!(!child.wait().unwrap().success(), "Ctrl-C stops the batch");
    assert!(interrupted.join("runs.partial.csv").exists() && !interrupted.join("runs.csv").exists());
    run(&[SMOKE, "--simulations", "3", "--resume"], &interrupted);
    assert_eq!(read(&interrupted.join("runs.csv")), read(&whole.join("runs.csv")));
}

#[test]
fn a_killed_batch_resumes_to_the_same_bytes() {
    let dir = temp_dir("resume");
    let (whole, killed) = (dir.join("whole"), dir.join("killed"));
    run(&[SMOKE, "--simulations", "3", "--threads", "1"], &whole);
    let mut child = start_and_wait_for_rows(&killed);
    let partial = killed.join("runs.partial.csv");
    child.kill().unwrap(); // SIGKILL: no chance to clean up
    child.wait().unwrap();
    assert!(!killed.join("runs.csv").exists(), "killed before the end");
    let kept = read(&partial).lines().count() - 1;
    assert!(kept >= 2 && kept < 9, "{kept} finished rows kept");
    // Without --resume or --force the folder is not touched.
    let o = bin().args(["run", SMOKE, "--simulations", "3", "--out"]).arg(&killed).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("--force") && err.contains("--resume"), "{err}");
    assert_eq!(read(&partial).lines().count() - 1, kept, "the refused run lost nothing");
    run(&[SMOKE, "--simulations", "3", "--threads", "2", "--resume"], &killed);
    assert_eq!(read(&killed.join("runs.csv")), read(&whole.join("runs.csv")));
    assert!(!partial.exists());
    // --force starts over.
    run(&[SMOKE, "--simulations", "1", "--force"], &killed);
    assert_eq!(read(&killed.join("runs.csv")).lines().count(), 1 + 3);
}

#[test]
fn a_user_strategy_runs_beside_the_papers_approaches_on_the_same_tasks() {
    let dir = temp_dir("custom");
    let base = read(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/experiments/smoke.toml")));
    let text = base.replace("../robots/", &format!("{}/robots/", env!("CARGO_MANIFEST_DIR"))).replace(
        "../humans/",
        &format!("{}/humans/", env!("CARGO_MANIFEST_DIR")),
    ) + "\n[[approach]]\nname = \"fixed\"\nstrategy = \"fixed-time\"\n[approach.params]\nstop_time_s = 0.2\ndirected = true\n";
    let file = dir.join("custom.toml");
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    run(&[file.to_str().unwrap(), "--simulations", "1"], &out);
    let runs = read(&out.join("runs.csv"));
    let rows: Vec<Vec<&str>> = runs.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4);
    assert_eq!(rows[3][1], "fixed");
    assert_eq!(rows[3][2], "fixed-time");
    assert!(rows.iter().all(|r| r[3] == rows[0][3]), "every approach ran the same task (seed)");
    assert!(read(&out.join("table2.md")).contains("fixed (fixed-time"));
    let list = bin().arg("strategies").output().unwrap();
    assert!(String::from_utf8_lossy(&list.stdout).contains("fixed-time"));

    // The library's path: the same approach added to the plan in code, through a registry
    // value, writes the same runs.csv and the same plan into its manifest as the CLI did.
    use safezones::experiment::spec::ApproachSpec;
    use safezones::experiment::{run_experiment, Experiment, RunOptions};
    let registry = safezones::safety::Registry::builtin();
    let smoke = dir.join("smoke.toml");
    std::fs::write(
        &smoke,
        &base
            .replace("../robots/", &format!("{}/robots/", env!("CARGO_MANIFEST_DIR")))
            .replace("../humans/", &format!("{}/humans/", env!("CARGO_MANIFEST_DIR"))),
    )
    .unwrap();
    let mut experiment = Experiment::load_with(&smoke, &registry).unwrap();
    let Experiment::Single(plan) = &mut experiment else { panic!("smoke is one experiment") };
    let params: toml::Table = toml::from_str("stop_time_s = 0.2\ndirected = true").unwrap();
    let fixed = ApproachSpec::new("fixed", "fixed-time", params);
    let twice = ApproachSpec::new("fixed", fixed.strategy.clone(), fixed.params.clone());
    plan.add_approach(fixed, &registry).unwrap();
    let err = plan.add_approach(twice, &registry).unwrap_err().to_string();
    assert!(err.contains("approach[4].name") && err.contains("used twice"), "{err}");
    experiment.set_simulations(1).unwrap();
    let lib_out = dir.join("lib-out");
    let finished = run_experiment(&experiment, &RunOptions::new(&lib_out)).unwrap();
    assert!(finished.divergence().is_none() && finished.timing.runs() == 4);
    assert_eq!(read(&lib_out.join("runs.csv")), runs, "the library's runs.csv is the CLI's");
    let body = |p: &Path| {
        let mut m: toml::Table = toml::from_str(&read(p)).unwrap();
        m.remove("provenance");
        m
    };
    assert_eq!(body(&lib_out.join("manifest.toml")), body(&out.join("manifest.toml")), "and so is the plan");
}

#[test]
fn trace_writes_a_consistent_time_series_and_plots() {
    let out = temp_dir("trace").join("t");
    let o = bin().args(["trace", SMOKE, "--sim", "0", "--approach", "1", "--out"]).arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = read(&out.join("trace.csv"));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header[0], "t_s");
    assert!(header.contains(&"rsz_m_4") && header.contains(&"mode") && header.contains(&"human_heading_rad"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert!(rows.len() > 9000, "one row per 1 ms step of a ≥ 10 s run");
    assert!(rows.iter().all(|r| r.len() == header.len()), "every row has every column");
    let t: Vec<f64> = rows.iter().map(|r| r[0].parse().unwrap()).collect();
    assert!(t.windows(2).all(|w| (w[1] - w[0] - 0.001).abs() < 1e-9), "uniform 1 ms steps");
    for f in ["fig7.png", "fig8.png", "frames.png"] {
        assert!(std::fs::metadata(out.join(f)).unwrap().len() > 10_000, "{f}");
    }
    let o = bin().args(["trace", SMOKE, "--sim", "0", "--approach", "7"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("known: 1, 2, 3"));
}

#[test]
fn the_main_command_works_twice_and_says_whether_it_reproduced_the_committed_results() {
    // A folder laid out like a clone: an experiment file and its committed results/NAME/.
    let dir = temp_dir("front-door");
    std::fs::create_dir_all(dir.join("experiments")).unwrap();
    let text = common::smoke_text().replace("simulations = 4", "simulations = 1");
    std::fs::write(dir.join("experiments/smoke.toml"), &text).unwrap();
    let run_here = |args: &[&str]| {
        let o = bin().current_dir(&dir).arg("run").arg("experiments/smoke.toml").args(args).output().unwrap();
        assert!(o.status.success(), "run {args:?}: {}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stderr).into_owned()
    };
    let first = run_here(&[]);
    assert!(first.contains("results in runs/smoke"), "{first}");
    assert!(first.contains("no committed results to compare with"), "{first}");
    // Commit results as a project would (regenerated in place with --out results/NAME --force).
    let committed = run_here(&["--out", "results/smoke"]);
    assert!(committed.contains("results/smoke regenerated in place"), "{committed}");
    let second = run_here(&[]);
    assert!(second.contains("reproduced results/smoke: runs.csv byte for byte"), "{second}");
    assert!(second.contains("the earlier run's outputs in runs/smoke were moved to runs/smoke.previous"), "{second}");
    assert_eq!(read(&dir.join("runs/smoke.previous/runs.csv")), read(&dir.join("runs/smoke/runs.csv")));
    // A third run replaces the older .previous; a changed committed file is reported.
    let mut changed = read(&dir.join("results/smoke/runs.csv"));
    changed.push_str("\n");
    std::fs::write(dir.join("results/smoke/runs.csv"), changed).unwrap();
    let third = run_here(&[]);
    assert!(third.contains("differs from results/smoke: runs.csv not byte-identical"), "{third}");
    assert!(!dir.join("runs/smoke.previous/runs.partial.csv").exists());
}

/// The committed Table 2 is the reference of approaches 1–3: its first three simulations, rerun
/// from the experiment file, give its rows byte for byte (so a change to the strategies'
/// interface, the supervisor or the plant that moves any result fails here, not in review).
#[test]
fn the_first_simulations_of_the_committed_table2_are_reproduced_byte_for_byte() {
    let dir = temp_dir("table2-head");
    run(&["experiments/table2.toml", "--simulations", "3"], &dir);
    let fresh = read(&dir.join("runs.csv"));
    let committed = read(Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/results/table2/runs.csv")));
    let head: Vec<&str> = committed.lines().take(1 + 3 * 3).collect();
    assert_eq!(fresh.lines().collect::<Vec<_>>(), head);
}
