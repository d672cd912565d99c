//! Sweeps end to end through the binary: each point equals the experiment written out by hand,
//! outputs are byte-identical across threads, shards and a kill + resume, bad sweeps are
//! refused with one message, and a results folder is locked while a run writes it.
mod common;
use common::{bin, smoke_text, temp_dir, ROOT};

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use common::read;

fn run_ok(args: &[&str], out: &Path) -> std::process::Output {
    let o = bin().arg("run").args(args).arg("--out").arg(out).output().unwrap();
    assert!(o.status.success(), "run {args:?} failed: {}", String::from_utf8_lossy(&o.stderr));
    o
}

/// The smoke experiment cut to two short tasks (two waypoints each), so a sweep runs in seconds.
fn short_base() -> String {
    let text = smoke_text().replace("simulations = 4", "simulations = 2").replace("waypoints = 5 ", "waypoints = 2 ");
    assert!(text.contains("simulations = 2") && text.contains("waypoints = 2 "), "smoke.toml changed shape");
    text
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

const AXES_2X2: &str = r#"
[[sweep.axis]]
key = "supervisor.reaction_time_s"
values = [0.005, 0.01]
[[sweep.axis]]
key = "human.motion.start_time_s"
values = [2.0, 2.5]
"#;

#[test]
fn every_point_of_a_2x2_sweep_equals_its_experiment_written_by_hand() {
    let dir = temp_dir("sweep-by-hand");
    let sweep = write(&dir, "sweep.toml", &(short_base() + AXES_2X2));
    let out = dir.join("sweep-out");
    run_ok(&[sweep.to_str().unwrap()], &out);
    let human = read(&Path::new(ROOT).join("humans/operator-p95.toml"));
    // A human-file key: every value keeps the human within v_h (a faster walk would be refused).
    let points = [(0.005, "2.0"), (0.005, "2.5"), (0.01, "2.0"), (0.01, "2.5")];
    for (k, (t_r, start)) in points.iter().enumerate() {
        let human_k = human.replace("\nstart_time_s = 2.0", &format!("\nstart_time_s = {start}"));
        assert_ne!(human_k.contains("\nstart_time_s = 2.0"), *start != "2.0", "the human file changed shape");
        let human_file = write(&dir, &format!("human-{k}.toml"), &human_k);
        let by_hand = short_base()
            .replace("reaction_time_s = 0.005", &format!("reaction_time_s = {t_r}"))
            .replace(&format!("\"{ROOT}/humans/operator-p95.toml\""), &format!("{:?}", human_file.to_str().unwrap()));
        assert!(by_hand.contains(&format!("human-{k}.toml")));
        let file = write(&dir, &format!("point-{k}.toml"), &by_hand);
        let single = dir.join(format!("single-{k}"));
        run_ok(&[file.to_str().unwrap()], &single);
        let point = out.join("points").join(k.to_string());
        assert_eq!(read(&point.join("runs.csv")), read(&single.join("runs.csv")), "point {k}");
        assert_eq!(read(&point.join("summary.csv")), read(&single.join("summary.csv")), "point {k}");
        let manifest = read(&point.join("manifest.toml"));
        assert!(manifest.contains(&format!("\"supervisor.reaction_time_s\" = {t_r}")), "{manifest}");
    }
    // The points differ (the sweep does change something) and sweep.csv has a row per point × approach.
    assert_ne!(read(&out.join("points/0/runs.csv")), read(&out.join("points/3/runs.csv")));
    let csv = read(&out.join("sweep.csv"));
    assert!(read(&out.join("README.md")).contains("sweep.csv`: one row per sweep point") && csv.starts_with("point,"));
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    assert_eq!(&header[..4], &["point", "supervisor.reaction_time_s", "human.motion.start_time_s", "approach"]);
    assert!(header.contains(&"t_time_s_ci_lo") && header.contains(&"r_stops_median"));
    assert_eq!(csv.lines().count(), 1 + 4 * 3);
    for a in ["1", "2", "3"] {
        assert!(std::fs::metadata(out.join(format!("sweep-heatmap-{a}.png"))).unwrap().len() > 10_000);
    }
}

#[test]
fn lines_over_draws_one_row_per_slice_instead_of_heatmaps() {
    let dir = temp_dir("sweep-slices");
    let sweep = write(
        &dir,
        "sweep.toml",
        &(short_base() + "\n[sweep]\nlines_over = \"human.motion.start_time_s\"\n" + AXES_2X2),
    );
    let out = dir.join("out");
    run_ok(&[sweep.to_str().unwrap()], &out);
    let png = std::fs::metadata(out.join("sweep-slices.png")).unwrap().len();
    assert!(png > 10_000, "sweep-slices.png: {png} bytes");
    assert!(!out.join("sweep-heatmap-1.png").exists(), "the slices replace the heat maps");
    assert!(read(&out.join("manifest.toml")).contains("lines_over = \"human.motion.start_time_s\""));
    assert!(read(&out.join("README.md")).contains("`sweep-slices.png`: T-TIME, R-STOPS"));
    // `report` draws it again from the manifest alone.
    std::fs::remove_file(out.join("sweep-slices.png")).unwrap();
    let o = bin().arg("report").arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::metadata(out.join("sweep-slices.png")).unwrap().len(), png);
}

/// Starts `run ARGS --out OUT` in the background and returns it once `ready` holds (within 2 min).
fn spawn_run_until(args: &[&str], out: &Path, what: &str, ready: impl Fn() -> bool) -> std::process::Child {
    let child =
        bin().arg("run").args(args).arg("--out").arg(out).stdout(Stdio::null()).stderr(Stdio::null()).spawn().unwrap();
    let start = Instant::now();
    while !ready() {
        assert!(start.elapsed() < Duration::from_secs(120), "{what} did not appear");
        std::thread::sleep(Duration::from_millis(5));
    }
    child
}

/// Every file below `dir` (relative path → bytes), timing.csv (wall clock) left out.
fn tree(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    fn walk(base: &Path, dir: &Path, files: &mut BTreeMap<String, Vec<u8>>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                walk(base, &path, files);
            } else if path.file_name().unwrap() != "timing.csv" {
                let rel = path.strip_prefix(base).unwrap().display().to_string();
                files.insert(rel, std::fs::read(&path).unwrap());
            }
        }
    }
    let mut files = BTreeMap::new();
    walk(dir, dir, &mut files);
    files
}

fn assert_same_tree(a: &Path, b: &Path) {
    let (ta, tb) = (tree(a), tree(b));
    assert_eq!(ta.keys().collect::<Vec<_>>(), tb.keys().collect::<Vec<_>>(), "{} vs {}", a.display(), b.display());
    for (name, bytes) in &ta {
        assert!(bytes == &tb[name], "{name} differs between {} and {}", a.display(), b.display());
    }
}

const AXIS_CANDIDATES: &str = r#"
[[sweep.axis]]
key = "approach.2.candidates"
values = [4, 10, 20]
"#;

#[test]
fn sweep_outputs_are_identical_across_threads_shards_and_a_kill_with_resume() {
    let dir = temp_dir("sweep-determinism");
    let sweep = write(&dir, "sweep.toml", &(short_base() + AXIS_CANDIDATES));
    let file = sweep.to_str().unwrap();
    let (one, two) = (dir.join("t1"), dir.join("t2"));
    run_ok(&[file, "--threads", "1"], &one);
    run_ok(&[file, "--threads", "2"], &two);
    assert_same_tree(&one, &two);
    let figure = one.join("sweep-approach.2.candidates.png");
    assert!(std::fs::metadata(&figure).unwrap().len() > 20_000, "the one-axis figure");
    assert_eq!(read(&one.join("sweep.csv")).lines().count(), 1 + 3 * 3);

    // Two shards, merged, equal one batch; shards split the (point, sim, approach) triples.
    let (s1, s2, merged) = (dir.join("s1"), dir.join("s2"), dir.join("merged"));
    run_ok(&[file, "--shard", "1/2"], &s1);
    run_ok(&[file, "--shard", "2/2"], &s2);
    let rows =
        |d: &Path| (0..3).map(|k| read(&d.join(format!("points/{k}/runs.csv"))).lines().count() - 1).sum::<usize>();
    assert_eq!((rows(&s1), rows(&s2)), (9, 9), "18 triples split evenly");
    let o = bin().arg("merge").arg(&s1).arg(&s2).arg("--out").arg(&merged).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_same_tree(&one, &merged);

    // `report` regenerates sweep.csv and the figure from the points' runs.csv.
    std::fs::remove_file(one.join("sweep.csv")).unwrap();
    std::fs::remove_file(&figure).unwrap();
    std::fs::remove_file(one.join("points/1/summary.csv")).unwrap();
    let o = bin().arg("report").arg(&one).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_same_tree(&one, &two);

    // SIGKILL part-way, then --resume: the same bytes.
    let killed = dir.join("killed");
    let rows_of_point_1 = killed.join("points/1/runs.partial.csv");
    let mut child = spawn_run_until(&[file, "--threads", "1"], &killed, "a row of point 1", || {
        std::fs::read_to_string(&rows_of_point_1).is_ok_and(|t| t.lines().count() > 1)
    });
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!killed.join("sweep.csv").exists() && !killed.join("points/2/runs.csv").exists(), "killed part-way");
    run_ok(&[file, "--resume"], &killed);
    assert_same_tree(&one, &killed);
    // A finished sweep folder is refused without --force or --resume, and loses nothing.
    let o = bin().args(["run", file, "--out"]).arg(&killed).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert_same_tree(&one, &killed);
}

/// `validate` on a sweep file made from the short base plus `tail`: (exit code, stderr).
fn validate(dir: &Path, name: &str, tail: &str) -> (Option<i32>, String) {
    let file = write(dir, name, &(short_base() + tail));
    let o = bin().arg("validate").arg(&file).output().unwrap();
    (o.status.code(), String::from_utf8_lossy(&o.stderr).into_owned())
}

#[test]
fn bad_sweeps_exit_2_with_one_message_naming_file_and_key() {
    // One axis (supervisor.xi_m) and an objective with one mean term.
    let objective = |approach: &str, x: &str, metric: &str, scale: &str| {
        format!(
            "\n[[sweep.axis]]\nkey = \"supervisor.xi_m\"\nvalues = [0.0]\n\n[sweep.objective]\napproach = \"{approach}\"\n\
             x = \"{x}\"\n[[sweep.objective.mean]]\nmetric = \"{metric}\"\ntarget = 1.0\nscale = {scale}\n"
        )
    };
    let dir = temp_dir("sweep-bad");
    let axis = |key: &str, values: &str| format!("\n[[sweep.axis]]\nkey = \"{key}\"\nvalues = {values}\n");
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "unknown-key",
            axis("supervisor.reaction_time", "[0.005]"),
            vec!["key `sweep.axis[0].key`", "has no key `reaction_time`", "reaction_time_s", "approach.<name>.<param>"],
        ),
        ("unknown-section", axis("experiment.seed", "[1]"), vec!["sweep.axis[0].key", "cannot vary", "human.…"]),
        ("unknown-approach", axis("approach.9.w1", "[1.0]"), vec!["sweep.axis[0].key", "approaches: 1, 2, 3"]),
        // Checked by the strategy's own parameter type (serde), at the first value it refuses.
        (
            "unknown-param",
            axis("approach.1.w9", "[1.0]"),
            vec!["sweep.axis[0].values[0]", "strategy optimal of approach 1", "unknown field `w9`", "`w0`, `w1`"],
        ),
        (
            "param-out-of-range",
            axis("approach.1.tolerance_s", "[1e-4, -1.0]"),
            vec!["sweep.axis[0].values[1]", "strategy optimal of approach 1", "tolerance_s"],
        ),
        ("unknown-human-key", axis("human.motion.sped_mps", "[1.6]"), vec!["sweep.axis[0].key", "sped_mps"]),
        (
            "wrong-type",
            axis("supervisor.reaction_time_s", "[0.005, \"fast\"]"),
            vec!["key `sweep.axis[0].values[1]`", "supervisor.reaction_time_s", "\"fast\""],
        ),
        ("wrong-variant", axis("plant.kind", "[\"bullet\"]"), vec!["sweep.axis[0].values[0]", "bullet", "rapier"]),
        ("empty-axis", axis("supervisor.reaction_time_s", "[]"), vec!["sweep.axis[0].values", "is empty"]),
        ("no-axis", "\n[sweep]\nzip = true\n".into(), vec!["key `sweep.axis`", "is empty"]),
        (
            "zip-unequal",
            format!(
                "\n[sweep]\nzip = true\n{}{}",
                axis("supervisor.reaction_time_s", "[0.005, 0.01]"),
                axis("supervisor.xi_m", "[0.0, 0.01, 0.02]")
            ),
            vec!["sweep.axis[1]", "3 values", "equal length"],
        ),
        (
            "too-many-points",
            format!(
                "\n[[sweep.axis]]\nkey = \"supervisor.xi_m\"\nrange = [0.0, 0.2, 0.001]\n\
                 [[sweep.axis]]\nkey = \"supervisor.human_speed_mps\"\nrange = [1.0, 2.0, 0.01]\n"
            ),
            vec!["key `sweep`", "201 × 101", "at most 10000"],
        ),
        (
            "invalid-human",
            axis("human.body.torso.radius_m", "[0.1425, -0.1]"),
            vec!["point 1 (human.body.torso.radius_m = -0.1)", "operator-p95.toml", "body.torso.radius_m", "> 0"],
        ),
        (
            "invalid-experiment",
            axis("supervisor.reaction_time_s", "[0.0055]"),
            vec!["point 0 (supervisor.reaction_time_s = 0.0055)", "not a whole multiple"],
        ),
        (
            "bad-range",
            "\n[[sweep.axis]]\nkey = \"supervisor.xi_m\"\nrange = [0.0, 1.0, -0.1]\n".into(),
            vec!["sweep.axis[0].range", "towards stop"],
        ),
        (
            "lines-over-not-an-axis",
            format!(
                "\n[sweep]\nlines_over = \"supervisor.xi_m\"\n{}{}",
                axis("supervisor.reaction_time_s", "[0.005, 0.01]"),
                axis("human.motion.start_time_s", "[2.0, 2.5]")
            ),
            vec!["key `sweep.lines_over`", "supervisor.xi_m", "supervisor.reaction_time_s, human.motion.start_time_s"],
        ),
        (
            "lines-over-one-axis",
            format!("\n[sweep]\nlines_over = \"supervisor.xi_m\"\n{}", axis("supervisor.xi_m", "[0.0, 0.1]")),
            vec!["key `sweep.lines_over`", "two or more crossed axes"],
        ),
        (
            "duplicate-axis",
            axis("supervisor.xi_m", "[0.0]") + &axis("supervisor.xi_m", "[0.1]"),
            vec!["sweep.axis[1].key", "two axes"],
        ),
        (
            "objective-unknown-approach",
            objective("9", "supervisor.xi_m", "t_time_s", "1.0"),
            vec!["key `sweep.objective.approach`", "`9`", "1, 2, 3"],
        ),
        (
            "objective-x-not-an-axis",
            objective("3", "supervisor.reaction_time_s", "t_time_s", "1.0"),
            vec!["key `sweep.objective.x`", "supervisor.xi_m"],
        ),
        (
            "objective-unknown-metric",
            objective("3", "supervisor.xi_m", "t_tme_s", "1.0"),
            // A metric is parsed as the file is read: the parser names the line and shows the key.
            vec!["TOML parse error at line", "metric = \"t_tme_s\"", "is not a runs.csv column", "r_idle_pct"],
        ),
        (
            "objective-zero-scale",
            objective("3", "supervisor.xi_m", "t_time_s", "0.0"),
            vec!["key `sweep.objective.mean[0].scale`", "> 0"],
        ),
        (
            "objective-bad-share-scale",
            axis("supervisor.xi_m", "[0.0]")
                + "\n[sweep.objective]\napproach = \"3\"\nx = \"supervisor.xi_m\"\n\
                   [[sweep.objective.share_not]]\nmetric = \"r_stops\"\nvalue = 3\nscale = -1\n",
            vec!["key `sweep.objective.share_not[0].scale`", "is -1"],
        ),
        (
            "objective-no-terms",
            axis("supervisor.xi_m", "[0.0]") + "\n[sweep.objective]\napproach = \"3\"\nx = \"supervisor.xi_m\"\n",
            vec!["key `sweep.objective.mean`", "at least one term"],
        ),
    ];
    for (name, tail, needles) in cases {
        let (code, err) = validate(&dir, &format!("{name}.toml"), &tail);
        assert_eq!(code, Some(2), "{name}: {err}");
        // One message: one line, or the TOML parser's with its source excerpt under its first line.
        assert_eq!(err.lines().filter(|l| l.starts_with("error:")).count(), 1, "{name}: one message: {err}");
        if !err.contains("TOML parse error") {
            assert_eq!(err.lines().count(), 1, "{name}: one message: {err}");
        }
        assert!(err.contains(&format!("{name}.toml")), "{name} names the file: {err}");
        for n in needles {
            assert!(err.contains(n), "{name}: `{n}` missing from: {err}");
        }
        assert!(!err.contains("panicked"), "{name}: {err}");
    }
    // Good ones: a range, an integer for a float key, a robot key with an index, zipped axes.
    let good = "\n[sweep]\nzip = true\n[[sweep.axis]]\nkey = \"supervisor.xi_m\"\nrange = [0, 0.02, 0.01]\n\
                [[sweep.axis]]\nkey = \"robot.link[2].mass_kg\"\nvalues = [3, 3.5, 4]\n";
    let file = write(&dir, "good.toml", &(short_base() + good));
    let o = bin().arg("validate").arg(&file).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("3 points") && text.contains("18 runs"), "{text}");
    assert!(text.contains("\n2,0.02,4\n"), "{text}");
}

#[test]
fn a_second_run_into_a_locked_folder_exits_2_at_once_and_the_first_finishes_intact() {
    let dir = temp_dir("sweep-lock");
    let smoke = "experiments/smoke.toml";
    let (reference, out) = (dir.join("reference"), dir.join("out"));
    run_ok(&[smoke, "--simulations", "2", "--threads", "1"], &reference);
    let partial = out.join("runs.partial.csv");
    let mut first =
        spawn_run_until(&[smoke, "--simulations", "2", "--threads", "1"], &out, "the first run", || partial.exists());
    for extra in [&[][..], &["--resume"][..], &["--force"][..]] {
        let clock = Instant::now();
        let o = bin().args(["run", smoke, "--simulations", "2", "--out"]).arg(&out).args(extra).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{extra:?}: {err}");
        assert!(err.contains(".safezones.lock") && err.contains("pid"), "{extra:?}: {err}");
        assert!(clock.elapsed() < Duration::from_secs(5), "refused at once");
    }
    assert!(first.wait().unwrap().success(), "the first run finishes");
    assert_eq!(read(&out.join("runs.csv")), read(&reference.join("runs.csv")));
    assert!(!out.join(".safezones.lock").exists(), "the lock file goes with its holder");
    // Free again: a --force run now takes the folder.
    run_ok(&[smoke, "--simulations", "1", "--force"], &out);
}

/// The values column of `objective.csv` (J, empty where none) and the chosen flags, per point.
fn objective_rows(dir: &Path) -> Vec<(Option<f64>, bool)> {
    let text = read(&dir.join("objective.csv"));
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let (j, c) = (header.len() - 2, header.len() - 1);
    assert_eq!((header[j], header[c]), ("j", "chosen"));
    lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            (cells[j].parse().ok(), cells[c] == "true")
        })
        .collect()
}

/// The point rows `validate` prints for a sweep: one value list per point.
fn validated_points(file: &Path) -> Vec<String> {
    let o = bin().arg("validate").arg(file).output().unwrap();
    assert!(o.status.success(), "validate: {}", String::from_utf8_lossy(&o.stderr));
    let text = String::from_utf8(o.stdout).unwrap();
    text.lines()
        .skip_while(|l| !l.starts_with("point,"))
        .skip(1)
        .take_while(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| l.split_once(',').unwrap().1.to_string())
        .collect()
}

#[test]
fn a_staged_sweep_takes_the_points_an_earlier_objective_kept_and_crosses_them_with_its_axes() {
    let dir = temp_dir("sweep-staged");
    // Stage A: four start phases, an objective over approach 3's T-TIME.
    let objective = "\n[sweep.objective]\napproach = \"3\"\nx = \"human.motion.start_time_s\"\n\
        [[sweep.objective.mean]]\nmetric = \"t_time_s\"\ntarget = 4.5\nscale = 0.5\n";
    let axis = "\n[[sweep.axis]]\nkey = \"human.motion.start_time_s\"\nvalues = [0.0, 2.0, 4.0, 6.0]\n";
    let a = write(&dir, "a.toml", &(short_base() + axis + objective));
    let a_out = dir.join("a-out");
    run_ok(&[a.to_str().unwrap()], &a_out);
    let rows = objective_rows(&a_out);
    let js: Vec<f64> = rows.iter().map(|r| r.0.expect("every run finishes")).collect();
    let mut sorted = js.clone();
    sorted.sort_by(f64::total_cmp);
    assert!(sorted[0] < sorted[3], "the start phase changes J: {js:?}");
    // Stage B: the points with J at most the second smallest, crossed with two reaction times.
    let max_j = sorted[1];
    let from = format!("\n[sweep.from]\nfolder = \"a-out\"\nmax_j = {max_j:?}\n");
    let own = "\n[[sweep.axis]]\nkey = \"supervisor.reaction_time_s\"\nvalues = [0.005, 0.01]\n";
    let b = write(&dir, "b.toml", &(short_base() + &from + own));
    let starts = ["0", "2", "4", "6"];
    let kept: Vec<&str> = starts.iter().zip(&js).filter(|(_, j)| **j <= max_j).map(|(s, _)| *s).collect();
    assert!(!kept.is_empty() && kept.len() < 4, "{js:?}");
    let expected: Vec<String> = kept.iter().flat_map(|s| ["0.005", "0.01"].map(|t| format!("{s},{t}"))).collect();
    assert_eq!(validated_points(&b), expected, "kept points slowest, own axis crossed");
    // Stage C: the chosen point alone (the smallest J, ties to the lowest index).
    let c = write(&dir, "c.toml", &(short_base() + "\n[sweep.from]\nfolder = \"a-out\"\nchosen = true\n"));
    let best = rows.iter().position(|r| r.1).unwrap();
    assert_eq!(js.iter().position(|j| *j == sorted[0]), Some(best));
    assert_eq!(validated_points(&c), vec![starts[best].to_string()]);
    // A folder without results, and neither or both of max_j and chosen, are refused.
    for (name, from, says) in [
        ("d.toml", "folder = \"nowhere\"\nchosen = true", "run first"),
        ("e.toml", "folder = \"a-out\"", "exactly one"),
        ("f.toml", "folder = \"a-out\"\nchosen = true\nmax_j = 1.0", "exactly one"),
        ("g.toml", "folder = \"a-out\"\nmax_j = -1.0", "no point is kept"),
    ] {
        let f = write(&dir, name, &(short_base() + "\n[sweep.from]\n" + from + "\n"));
        let o = bin().arg("validate").arg(&f).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{name}");
        assert!(err.contains("sweep.from") && err.contains(says), "{name}: {err}");
    }
}

#[test]
fn a_pinned_task_takes_its_simulation_and_leaves_the_others_as_they_were() {
    use safezones::experiment::runner::task_for;
    use safezones::experiment::Experiment;
    let dir = temp_dir("pinned");
    let plain = write(&dir, "plain.toml", &smoke_text());
    // The paper's Table 1 task, whose first 0.55 s put the hand capsule on the table plane: it
    // runs unchecked, as in experiments/table1.toml (the checks are bad_input's).
    let pin = "\ncheck_explicit = false\n[[task.pinned]]\nsim = 2\nexplicit_rad = [[0.469, -0.619, -2.637, -2.721, 1.101, 3.440, -2.208], \
               [2.788, 1.602, -2.541, -2.080, 0.014, 0.817, 0.103]]\n";
    let pinned =
        write(&dir, "pinned.toml", &(smoke_text().replacen("\n[[approach]]", &format!("{pin}\n[[approach]]"), 1)));
    let load = |f: &Path| match Experiment::load(f).unwrap() {
        Experiment::Single(p) => p,
        Experiment::Sweep(_) => panic!("not a sweep"),
    };
    let (a, b) = (load(&plain), load(&pinned));
    assert!(!b.spec.task.pinned.is_empty(), "the pin was read");
    for sim in [0, 1, 3] {
        assert_eq!(task_for(&a, sim).unwrap().waypoints, task_for(&b, sim).unwrap().waypoints, "sim {sim}");
    }
    let t = task_for(&b, 2).unwrap();
    assert_eq!(t.waypoints.len(), 2);
    assert_eq!(t.waypoints[1][0], 2.788);
    let bad = write(
        &dir,
        "bad.toml",
        &(smoke_text().replacen("\n[[approach]]", &format!("{}\n[[approach]]", pin.replace("sim = 2", "sim = 4")), 1)),
    );
    let err = Experiment::load(&bad).err().expect("sim 4 of 4 simulations is refused").to_string();
    assert!(err.contains("task.pinned[0].sim") && err.contains("below experiment.simulations"), "{err}");
}

/// Width and height of a PNG file [px].
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    (u32::from_be_bytes(b[16..20].try_into().unwrap()), u32::from_be_bytes(b[20..24].try_into().unwrap()))
}

#[test]
fn the_objective_figure_of_listed_points_has_one_column_per_distinct_value() {
    // Stage A crosses start phase and reaction time; stage B lists every point of A (a list:
    // each key's values repeat) crossed with two walking speeds, its objective drawn against
    // the speed. The reaction time spreads over columns: two, not one per listed point.
    let dir = temp_dir("sweep-listed-figure");
    let objective = |x: &str| {
        format!(
            "\n[sweep.objective]\napproach = \"3\"\nx = \"{x}\"\n[[sweep.objective.mean]]\nmetric = \"t_time_s\"\n\
             target = 4.5\nscale = 0.5\n"
        )
    };
    let axes = "\n[[sweep.axis]]\nkey = \"human.motion.start_time_s\"\nvalues = [0.0, 4.0]\n\
                [[sweep.axis]]\nkey = \"supervisor.reaction_time_s\"\nvalues = [0.005, 0.01]\n";
    let a = write(&dir, "a.toml", &(short_base() + axes + &objective("human.motion.start_time_s")));
    run_ok(&[a.to_str().unwrap()], &dir.join("a-out"));
    let b_text = short_base()
        + "\n[sweep.from]\nfolder = \"a-out\"\nmax_j = 1e9\n"
        + "\n[[sweep.axis]]\nkey = \"supervisor.xi_m\"\nvalues = [0.0, 0.01]\n"
        + &objective("supervisor.xi_m");
    let b = write(&dir, "b.toml", &b_text);
    let b_out = dir.join("b-out");
    run_ok(&[b.to_str().unwrap()], &b_out);
    assert_eq!(validated_points(&b).len(), 8, "4 listed points × 2 values of ξ");
    let (width, _) = png_size(&b_out.join("objective.png"));
    assert_eq!(width, 2 * 620, "two columns, one per reaction time");
}

/// A sweep over the human file itself (`experiment.human`): each point runs exactly the
/// experiment that names that file, its manifest records it, and the folder gets a leaderboard
/// ranking the approaches over the scenarios. A file that cannot be used is refused at its value.
#[test]
fn a_sweep_over_the_human_file_runs_each_file_and_writes_a_leaderboard() {
    let dir = temp_dir("sweep-human-file");
    let humans = [format!("{ROOT}/humans/operator-p95-literal.toml"), format!("{ROOT}/humans/suite/crossing.toml")];
    let axis = format!(
        "\n[sweep]\n[[sweep.axis]]\nkey = \"experiment.human\"\nvalues = [\"{}\", \"{}\"]\n",
        humans[0], humans[1]
    );
    let sweep = write(&dir, "humans.toml", &(short_base() + &axis));
    let out = dir.join("out");
    run_ok(&[sweep.to_str().unwrap()], &out);
    for (k, h) in humans.iter().enumerate() {
        let by_hand = write(
            &dir,
            &format!("by-hand-{k}.toml"),
            &short_base().replace(&format!("{ROOT}/humans/operator-p95.toml"), h),
        );
        assert_ne!(read(&by_hand), short_base(), "the base names the default human");
        let hand_out = dir.join(format!("hand-{k}"));
        run_ok(&[by_hand.to_str().unwrap()], &hand_out);
        let point = out.join(format!("points/{k}"));
        assert_eq!(
            read(&point.join("runs.csv")),
            read(&hand_out.join("runs.csv")),
            "point {k} is its file's experiment"
        );
        assert!(
            read(&point.join("manifest.toml")).contains(&format!("human = \"{h}\"")),
            "point {k}'s manifest names {h}"
        );
    }
    assert_ne!(read(&out.join("points/0/runs.csv")), read(&out.join("points/1/runs.csv")), "the humans differ");
    let board = read(&out.join("leaderboard.md"));
    for part in ["| place | approach | mean rank |", "Friedman test over N = ", "### ", "crossing.toml"] {
        assert!(board.contains(part), "{part} missing from leaderboard.md:\n{board}");
    }
    assert!(read(&out.join("README.md")).contains("`leaderboard.md`"));
    assert!(out.join("leaderboard.png").exists(), "and its critical-difference diagram");
    let (code, err) = validate(&dir, "bad-human.toml", &axis.replace("crossing.toml", "no-such-human.toml"));
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("sweep.axis[0].values[1]") && err.contains("no-such-human.toml"), "{err}");
}

/// A killed run leaves its temporary files (`.NAME.tmpPID`) behind; the next run into the folder
/// removes them, at the top of a sweep and in its points, and keeps every other file.
#[test]
fn the_next_run_removes_what_a_killed_one_was_writing() {
    let dir = temp_dir("stale-temporaries");
    let sweep =
        write(&dir, "sweep.toml", &(short_base() + "\n[[sweep.axis]]\nkey = \"supervisor.xi_m\"\nvalues = [0.0]\n"));
    let out = dir.join("out");
    std::fs::create_dir_all(out.join("points/0")).unwrap();
    let stale = [out.join(".sweep.csv.tmp4242"), out.join("points/0/.runs.csv.tmp4242")];
    let kept = out.join("notes.txt");
    for f in stale.iter().chain([&kept]) {
        std::fs::write(f, "left by a killed run").unwrap();
    }
    run_ok(&[sweep.to_str().unwrap(), "--force"], &out);
    for f in &stale {
        assert!(!f.exists(), "{} is still there", f.display());
    }
    assert!(kept.exists(), "a file of the user's is kept");
}
