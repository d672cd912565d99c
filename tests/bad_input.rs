//! Every class of bad input exits with code 2 and one clear message naming the file, the key and
//! what is allowed — never a panic; a property test feeds arbitrary and mutated files to the
//! loaders.
mod common;
use common::temp_dir;

use std::path::Path;
use std::process::Command;

use proptest::prelude::*;
use safezones::experiment::Plan;
use safezones::human::HumanModel;
use safezones::robot::RobotModel;

fn smoke() -> String {
    common::smoke_text()
}

/// Runs `safezones validate` on `text`; returns the exit code and stderr.
fn validate(name: &str, text: &str) -> (i32, String) {
    let dir = temp_dir(name);
    let file = dir.join(format!("{name}.toml"));
    std::fs::write(&file, text).unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_safezones")).arg("validate").arg(&file).output().unwrap();
    (o.status.code().unwrap(), String::from_utf8_lossy(&o.stderr).into_owned())
}

fn assert_clear(name: &str, text: &str, needles: &[&str]) {
    let (code, err) = validate(name, text);
    assert_eq!(code, 2, "{name}: exit code; stderr: {err}");
    assert!(err.contains(&format!("{name}.toml")), "{name}: names the file: {err}");
    for n in needles {
        assert!(err.contains(n), "{name}: expected {n:?} in: {err}");
    }
    assert!(!err.contains("panicked") && !err.contains("backtrace"), "{name}: {err}");
    assert_eq!(err.lines().filter(|l| l.starts_with("error")).count(), 1, "{name}: one message: {err}");
}

/// The path speed's rate limit and the speed-scaling strategies' parameters are checked like
/// every other key.
#[test]
fn speed_scaling_keys_are_checked() {
    let with = |line: &str| smoke().replace("human_speed_mps = 1.6", &format!("human_speed_mps = 1.6\n{line}"));
    assert_clear(
        "speed-rate",
        &with("speed_rate_max_per_s = 0.0"),
        &["speed_rate_max_per_s", "is 0", "0 < speed_rate_max_per_s"],
    );
    let approach = |params: &str, strategy: &str| {
        smoke() + &format!("\n[[approach]]\nname = \"s\"\nstrategy = \"{strategy}\"\n[approach.params]\n{params}\n")
    };
    assert_clear(
        "iso-deceleration",
        &approach("deceleration_mps2 = -1.0", "iso-speed-scaling"),
        &["deceleration_mps2", "is -1", "> 0"],
    );
    assert_clear(
        "opt-floor",
        &approach("speed_floor = 1.0", "optimal-scaling"),
        &["speed_floor", "0 <= speed_floor < 1"],
    );
    assert_clear("opt-key", &approach("floor = 0.5", "optimal-scaling"), &["floor", "speed_floor"]);
}

#[test]
fn the_valid_file_validates() {
    let (code, err) = validate("valid", &smoke());
    assert_eq!(code, 0, "{err}");
}

/// `[supervisor] fallback`: the three variants validate and the manifest records the one
/// chosen (the default too); anything else is refused with the allowed values.
#[test]
fn the_fallback_is_one_of_three() {
    let with =
        |v: &str| smoke().replace("human_speed_mps = 1.6", &format!("human_speed_mps = 1.6\nfallback = \"{v}\""));
    for v in ["worst-case", "glide", "brake"] {
        let dir = temp_dir(&format!("fallback-{v}"));
        let file = dir.join("f.toml");
        std::fs::write(&file, with(v)).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_safezones")).arg("validate").arg(&file).output().unwrap();
        let manifest = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{v}: {}", String::from_utf8_lossy(&o.stderr));
        assert!(manifest.contains(&format!("fallback = \"{v}\"")), "{v}: {manifest}");
    }
    assert_clear("fallback", &with("coast"), &["fallback", "unknown variant `coast`", "worst-case", "glide", "brake"]);
    // A sweep may vary it.
    let sweep =
        smoke() + "\n[sweep]\n[[sweep.axis]]\nkey = \"supervisor.fallback\"\nvalues = [\"worst-case\", \"glide\"]\n";
    let (code, err) = validate("fallback-sweep", &sweep);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn syntax_error() {
    assert_clear("syntax", &smoke().replace("[plant]", "[plant"), &["line", "TOML parse error"]);
}

#[test]
fn unknown_key() {
    assert_clear(
        "unknown",
        &smoke().replace("substeps = 1", "substeps = 1\nsubstep = 2"),
        &["unknown field `substep`", "line"],
    );
}

#[test]
fn wrong_type() {
    assert_clear(
        "wrongtype",
        &smoke().replace("simulations = 4", "simulations = \"four\""),
        &["simulations", "invalid type"],
    );
}

#[test]
fn missing_files() {
    let dir = temp_dir("missing");
    let o = Command::new(env!("CARGO_BIN_EXE_safezones")).arg("validate").arg(dir.join("nope.toml")).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("nope.toml") && err.contains("cannot read"), "{err}");
    assert_clear(
        "missingrobot",
        &smoke().replace("robots/panda.toml", "robots/nope.toml"),
        &["experiment.robot", "nope.toml", "cannot read"],
    );
    assert!(!err.contains("(os error 2): No such file"), "said once: {err}");
}

#[test]
fn value_out_of_range() {
    assert_clear(
        "range",
        &smoke().replace("simulations = 4", "simulations = 0"),
        &["experiment.simulations", "allowed"],
    );
    assert_clear(
        "range2",
        &smoke().replace("human_speed_mps = 1.6", "human_speed_mps = -1.6"),
        &["supervisor.human_speed_mps", "0 < human_speed_mps <= 100 m/s"],
    );
    assert_clear(
        "range-bounded",
        &common::edit(&smoke(), "reaction_time_s = 0.005", "reaction_time_s = 1e300"),
        &["supervisor.reaction_time_s", "0 < reaction_time_s <= 1 s"],
    );
    assert_clear("range3", &smoke().replace("w1 = 0.5", "w1 = -0.5"), &["approach[0].params", "w1", ">= 0"]);
}

/// `[robot_safety]` and the arrival tolerance of T-TIME: out-of-range values name the key and
/// what is allowed; an unknown key in the table is refused.
#[test]
fn robot_safety_and_arrival_tolerance_out_of_range() {
    let with = |extra: &str| smoke() + extra;
    assert_clear(
        "safety1",
        &with("\n[robot_safety]\ntracking_error_rad = 0.0\n"),
        &["robot_safety.tracking_error_rad", "is 0", "> 0"],
    );
    assert_clear(
        "safety2",
        &with("\n[robot_safety]\nvelocity_margin_radps = -0.1\n"),
        &["robot_safety.velocity_margin_radps", ">= 0"],
    );
    assert_clear("safety3", &with("\n[robot_safety]\ntorque_limit = true\n"), &["torque_limit", "tracking_error_rad"]);
    let text = smoke().replace("[metrics]", "[metrics]\narrival_tolerance_rad = -1e-3");
    assert!(text.contains("arrival_tolerance_rad"), "experiments/smoke.toml has a [metrics] table");
    assert_clear("arrival", &text, &["metrics.arrival_tolerance_rad", "> 0"]);
}

#[test]
fn reaction_time_not_a_multiple_of_the_step() {
    assert_clear(
        "tr",
        &smoke().replace("reaction_time_s = 0.005", "reaction_time_s = 0.0055"),
        &["supervisor.reaction_time_s", "multiple", "dt_s"],
    );
}

#[test]
fn unknown_strategy_lists_the_known_ones() {
    assert_clear(
        "strategy",
        &smoke().replace("strategy = \"tentative\"", "strategy = \"tentatve\""),
        &["approach[1].strategy", "\"tentatve\"", "optimal, tentative, iso-static"],
    );
    assert_clear(
        "param",
        &smoke().replace("candidates = 10", "candidate = 10"),
        &["approach[1].params", "unknown field `candidate`"],
    );
}

#[test]
fn empty_approach_list() {
    let text = smoke();
    let cut = text.find("[[approach]]").unwrap();
    assert_clear("noapproach", &text[..cut], &["approach", "at least one", "optimal"]);
}

#[test]
fn too_many_waypoints() {
    assert_clear("waypoints", &smoke().replace("waypoints = 5", "waypoints = 1000"), &["task.waypoints", "1..=100"]);
}

#[test]
fn duplicate_approach_names() {
    assert_clear("dup", &smoke().replace("name = \"2\"", "name = \"1\""), &["approach[1].name", "twice"]);
}

fn mutate(text: &str, edits: &[(usize, u8, u8)]) -> String {
    let mut bytes = text.as_bytes().to_vec();
    for &(pos, op, byte) in edits {
        if bytes.is_empty() {
            break;
        }
        let i = pos % bytes.len();
        match op % 3 {
            0 => bytes[i] = byte,
            1 => {
                bytes.remove(i);
            }
            _ => bytes.insert(i, byte),
        }
    }
    String::from_utf8_lossy(&bytes).into_owned()
}

fn edits() -> impl Strategy<Value = Vec<(usize, u8, u8)>> {
    prop::collection::vec(
        (any::<usize>(), any::<u8>(), prop::sample::select(b"0123456789.-=[]\"e,\n nai".to_vec())),
        1..6,
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

    #[test]
    fn loaders_never_panic_on_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..400)) {
        let text = String::from_utf8_lossy(&bytes);
        let _ = RobotModel::from_toml_str(Path::new("fuzz.toml"), &text);
        let _ = HumanModel::from_toml_str(Path::new("fuzz.toml"), &text);
        let _ = toml::from_str::<safezones::check::Baseline>(&text);
    }

    #[test]
    fn loaders_never_panic_on_mutated_valid_files(e in edits()) {
        let robot = mutate(include_str!("../robots/panda.toml"), &e);
        let _ = RobotModel::from_toml_str(Path::new("fuzz.toml"), &robot);
        let human = mutate(include_str!("../humans/operator-p95.toml"), &e);
        let _ = HumanModel::from_toml_str(Path::new("fuzz.toml"), &human);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    #[test]
    fn experiment_loader_never_panics_on_mutated_files(e in edits()) {
        let dir = std::env::temp_dir().join(format!("safezones-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("fuzz.toml");
        std::fs::write(&file, mutate(&smoke(), &e)).unwrap();
        let _ = Plan::load(&file);
    }
}

/// The validation holes issue 34 found, each refused naming the file, the key and what is
/// allowed (each passed before): two feasibility samples, iso-static's zero speeds, a given task
/// through the table, a reach outside the capsules, a baseline ordering of fewer than two names
/// or of an unknown metric, and zero simulations through the library.
#[test]
fn the_validation_holes_are_closed() {
    let smoke = smoke();
    assert_clear(
        "two-samples",
        &common::edit(&smoke, "feasibility_samples = 20", "feasibility_samples = 2"),
        &["supervisor.feasibility_samples", "is 2", "3..=10000"],
    );
    let iso = common::edit(&smoke, "human_speed_mps = 2.0 ", "human_speed_mps = 0.0 ");
    assert_clear("iso-zero", &iso, &["approach[2].params", "human_speed_mps", "is 0", "> 0 m/s"]);
    let iso = common::edit(&smoke, "robot_speed_mps = 1.7 ", "robot_speed_mps = 0.0 ");
    assert_clear("iso-zero-robot", &iso, &["approach[2].params", "robot_speed_mps", "is 0", "> 0 m/s"]);
    // A given task whose start puts the hand capsule below the table plane.
    let table = common::edit(
        &smoke,
        "max_attempts = 100000",
        "max_attempts = 100000\nexplicit_rad = [[0.0, 1.7, 0.0, -0.4, 0.0, 2.0, 0.0], [0.1, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0]]",
    );
    assert_clear(
        "through-table",
        &table,
        &["task.explicit_rad", "segment 0", "check sample 0 of 41", "table plane", "check_explicit = false"],
    );
    let (code, err) = validate(
        "through-table-opted-out",
        &table.replace("max_attempts = 100000", "max_attempts = 100000\ncheck_explicit = false"),
    );
    assert_eq!(code, 0, "an explicit opt-out runs it unchecked: {err}");
    // The robot's reach against its capsules.
    let dir = temp_dir("reach");
    let robot = common::read_rel("robots/panda.toml");
    for (name, reach, needle) in
        [("tiny", "0.01", "beyond the base capsule's radius 0.085 m"), ("huge", "100.0", "at most 1.")]
    {
        let edited = common::edit(&robot, "reach_m = 0.855", &format!("reach_m = {reach}"));
        let file = dir.join(format!("{name}.toml"));
        std::fs::write(&file, edited).unwrap();
        let err = RobotModel::from_file(&file).unwrap_err().to_string();
        assert!(
            err.contains("robot.reach_m") && err.contains(needle) && err.contains(&format!("{name}.toml")),
            "{err}"
        );
    }
    // A baseline ordering of one name, of none, or of a metric runs.csv does not have.
    for (name, ordering, needle) in [
        ("one", "metric = \"t_time_s\"\norder = [\"1\"]", "names 1 approach(es)"),
        ("none", "metric = \"t_time_s\"\norder = []", "names 0 approach(es)"),
        (
            "metric",
            "metric = \"t_time\"\norder = [\"1\", \"2\"]",
            "\"t_time\" is not a runs.csv column; allowed: t_time_s, ",
        ),
    ] {
        let file = dir.join(format!("baseline-{name}.toml"));
        std::fs::write(&file, format!("[[ordering]]\n{ordering}\n")).unwrap();
        let err = safezones::check::read_baseline(&file).unwrap_err().to_string();
        // A metric is parsed as the file is read: the parser names the line instead of the key.
        let at = if name == "metric" { "line 2" } else { "ordering[0]" };
        assert!(
            err.contains(at) && err.contains(needle) && err.contains(&format!("baseline-{name}.toml")),
            "{name}: {err}"
        );
    }
    // Zero simulations, set through the library.
    let file = dir.join("smoke.toml");
    std::fs::write(&file, &smoke).unwrap();
    let mut e = safezones::experiment::Experiment::load(&file).unwrap();
    let err = e.set_simulations(0).unwrap_err().to_string();
    assert!(err.contains("--simulations") && err.contains("is 0") && err.contains("1..=1000000"), "{err}");
}
