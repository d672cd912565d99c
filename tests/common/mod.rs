//! Shared helpers of the integration tests: the reference cases and small random generators.
#![allow(dead_code)]

pub mod fault_nan;
pub mod identification;

use safezones::safety::strategies::{Registry, StopStrategy};
use safezones::JointVec;
use serde::Deserialize;

/// The built-in strategy `name` with its default parameters.
pub fn strategy(name: &str) -> Box<dyn StopStrategy> {
    Registry::builtin().build(name, &toml::Table::new()).unwrap()
}

/// The built-in strategies and the tests' fault injection (`fault-nan`).
pub fn registry_with_faults() -> Registry {
    Registry::builtin().with(fault_nan::ENTRY)
}

/// One case of `tests/data/panda_dynamics_cases.json` (a copy of the shared reference).
#[derive(Debug, Deserialize)]
pub struct Case {
    pub id: serde_json::Value,
    pub q: [f64; 7],
    pub dq: [f64; 7],
    pub ddq: [f64; 7],
    pub g: [f64; 7],
    #[serde(rename = "M")]
    pub m: [[f64; 7]; 7],
    #[serde(rename = "Cdq")]
    pub cdq: [f64; 7],
    pub friction: [f64; 7],
    pub tau_rigid: [f64; 7],
    pub tau: [f64; 7],
    pub flange_position: [f64; 3],
    pub flange_rotation: [[f64; 3]; 3],
}

#[derive(Debug, Deserialize)]
struct Cases {
    cases: Vec<Case>,
}

pub fn reference_cases() -> Vec<Case> {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/panda_dynamics_cases.json")).unwrap();
    serde_json::from_str::<Cases>(&text).unwrap().cases
}

/// A small deterministic generator (SplitMix64) so tests need no extra crate.
pub struct Rng(pub u64);

impl Rng {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * ((self.next_u64() >> 11) as f64 / (1u64 << 53) as f64)
    }
    pub fn joint_vec(&mut self, lo: &JointVec, hi: &JointVec) -> JointVec {
        JointVec::from_fn(|i, _| self.uniform(lo[i], hi[i]))
    }
    pub fn symmetric(&mut self, bound: &JointVec) -> JointVec {
        JointVec::from_fn(|i, _| self.uniform(-bound[i], bound[i]))
    }
}

/// The paper's Table 1: initial configuration q_d,0 and five waypoints [rad].
pub const TABLE1: [[f64; 7]; 6] = [
    [0.469, -0.619, -2.637, -2.721, 1.101, 3.440, -2.208],
    [2.788, 1.602, -2.541, -2.080, 0.014, 0.817, 0.103],
    [0.903, -0.713, -2.674, -1.387, 1.050, 3.167, 2.698],
    [-0.945, 1.604, -2.531, -0.573, -0.272, 0.554, 1.219],
    [1.372, 0.532, -1.414, -2.074, 0.161, 1.008, -0.846],
    [-0.496, -1.288, -2.126, -1.390, -2.615, 2.759, -0.022],
];

/// `text` with `from` replaced by `to`; fails the test when `text` does not hold `from` (an
/// edit of a committed file that silently did nothing would test the unedited file).
pub fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "the text to edit holds no {from:?}");
    text.replace(from, to)
}

/// The crate's root folder.
pub const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// The text of `path`; a missing or unreadable file fails the test naming it.
pub fn read(path: &std::path::Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The text of the file at `rel` in the crate root.
pub fn read_rel(rel: &str) -> String {
    read(&std::path::Path::new(ROOT).join(rel))
}

/// Every file under `dir` (recursively) whose name ends in `.ext`, in a stable order.
pub fn files_with_extension(dir: &std::path::Path, ext: &str) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    let mut folders = vec![dir.to_path_buf()];
    while let Some(d) = folders.pop() {
        for e in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let path = e.unwrap().path();
            if path.is_dir() {
                folders.push(path);
            } else if path.extension().is_some_and(|x| x == ext) {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// Table 1's task: its waypoints, 2 s per segment.
pub fn table1() -> safezones::trajectory::Task {
    safezones::trajectory::Task { waypoints: TABLE1.iter().map(|q| JointVec::from(*q)).collect(), segment_s: 2.0 }
}

/// The `safezones` binary, run from the crate root.
pub fn bin() -> std::process::Command {
    let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_safezones"));
    c.current_dir(ROOT);
    c
}

/// A fresh, empty temporary folder named after the test.
pub fn temp_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("safezones-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The smoke experiment with absolute model paths, so that a copy can live anywhere.
pub fn smoke_text() -> String {
    with_absolute_model_paths(&read_rel("experiments/smoke.toml"))
}

/// An experiment file's text with its `../robots/` and `../humans/` paths made absolute.
pub fn with_absolute_model_paths(text: &str) -> String {
    text.replace("\"../robots/", &format!("\"{ROOT}/robots/")).replace("\"../humans/", &format!("\"{ROOT}/humans/"))
}

/// The smallest t_s in [lo, hi] at which `feasible` holds, on a 1 ms grid refined in 0.05 ms
/// steps below its first feasible point (the brute force the stop-time searches are tested
/// against).
pub fn dense_scan_with(mut feasible: impl FnMut(f64) -> bool, lo: f64, hi: f64) -> Option<f64> {
    let steps = ((hi - lo) / 1e-3).round() as usize;
    let first = (0..=steps).map(|i| lo + (hi - lo) * i as f64 / steps as f64).find(|&t| feasible(t))?;
    let fine = (0..=20).map(|i| (first - 1e-3 + 5e-5 * i as f64).max(lo)).find(|&t| feasible(t));
    fine.or(Some(first))
}

/// Runs `f` on a decision context for the Panda at the reaction states `reaction`, with the
/// default human at `t_human`.
pub fn with_ctx<R>(
    reaction: &[safezones::trajectory::JointState; 3],
    t_human: f64,
    params: &safezones::safety::SupervisorParams,
    f: impl FnOnce(&mut safezones::safety::DecisionContext<'_>) -> R,
) -> R {
    let robot = safezones::robot::RobotModel::panda();
    let human = safezones::human::HumanModel::operator_p95().state_at(t_human);
    let mut rnea = safezones::robot::RneaData::default();
    let mut ctx = safezones::safety::DecisionContext::new(&robot, params, reaction, &human, &mut rnea);
    f(&mut ctx)
}

/// Re-simulates the (simulation, approach index) pairs of `plan` on all cores and asserts that
/// each row is, byte for byte, the row of the same simulation and approach in the committed
/// `runs.csv` at `committed` (relative to the crate root): the committed results are what the
/// committed code produces. Returns the re-simulated runs (each with its trace) in `pairs`' order.
pub fn assert_reproduces(
    plan: &safezones::experiment::Plan,
    committed: &str,
    pairs: &[(usize, usize)],
) -> Vec<safezones::experiment::OneRun> {
    use rayon::prelude::*;
    let file = std::path::Path::new(ROOT).join(committed);
    let rows = safezones::report::csv::read_runs(&file, false).unwrap_or_else(|e| panic!("{committed}: {e}"));
    // A file written before a column was added (results/identify-contract/ predates progress_pct)
    // is compared on the columns it has: every later column is appended after them.
    let text = std::fs::read_to_string(&file).unwrap();
    let columns = text.lines().next().unwrap_or("").split(',').count();
    let today = safezones::report::csv::runs_header().split(',').count();
    assert!(columns <= today, "{committed}: {columns} columns, this version writes {today}");
    let cut = |line: String| line.split(',').take(columns).collect::<Vec<_>>().join(",");
    assert!(!pairs.is_empty(), "{committed}: no run to check");
    pairs
        .par_iter()
        .map(|&(sim, a)| {
            let one = safezones::experiment::run_one(plan, sim, a).unwrap();
            let name = &plan.approaches[a].name;
            let old = rows
                .iter()
                .find(|r| r.sim == sim && &r.approach == name)
                .unwrap_or_else(|| panic!("{committed}: no committed row of sim {sim} approach {name}"));
            assert_eq!(cut(one.row.to_line()), cut(old.to_line()), "{committed}: sim {sim} approach {name}");
            one
        })
        .collect()
}

/// The literal human file (arms hanging, the paper's lap).
pub const LITERAL: &str = include_str!("../../humans/operator-p95-literal.toml");

/// The literal human (arms hanging) standing at (x, 0) facing the base.
pub fn standing_at(x: f64) -> safezones::human::HumanModel {
    let start = LITERAL.find("[motion]").unwrap();
    let text = format!(
        "{}[motion]\ntype = \"stationary\"\nposition_m = [{x}, 0.0]\nheading_rad = 3.14159\n",
        &LITERAL[..start]
    );
    safezones::human::HumanModel::from_toml_str(std::path::Path::new("humans/standing.toml"), &text).unwrap()
}
