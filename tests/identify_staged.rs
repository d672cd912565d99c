//! The staged identification before the v_h contract (`results/identify-staged/`, kept as the
//! record of revision 7a2b11b; README "What was identified, from what") read back: each stage's
//! J is recomputed here from its points' runs and its protocol file, the flagged points are the
//! minima (per value of `per`), and each stage's points are those its `[sweep.from]` keeps of the
//! stage before. Its scenarios move the human faster than v_h, which this version refuses, so it
//! is not re-simulated (stage 4, tests/identify_contract.rs, is); a test says so.
mod common;
use common::ROOT;

use std::path::{Path, PathBuf};

use common::identification::Protocol;
use safezones::experiment::Experiment;

const STAGES: [&str; 4] = ["stage1-screen", "stage1", "stage2", "stage3"];

fn path(rel: &str) -> PathBuf {
    Path::new(ROOT).join(rel)
}

const STAGED: Protocol = Protocol("identify-staged");

#[test]
fn every_stage_flags_the_minimum_of_its_objective_recomputed_from_its_runs() {
    for stage in STAGES {
        STAGED.assert_flags_the_minima(stage);
    }
}

#[test]
fn each_stage_runs_the_points_its_from_keeps_of_the_stage_before() {
    for pair in STAGES.windows(2) {
        STAGED.assert_runs_what_its_from_keeps(pair[1], pair[0]);
    }
}

/// The pre-contract protocol cannot run on this version: its stage-1 grid holds humans faster
/// than v_h without a reason in their file, so loading it is refused naming the key (which is why
/// its results are a record, not regenerated).
#[test]
fn the_pre_contract_protocol_is_refused_by_the_v_h_contract() {
    for stage in ["stage1-screen", "stage1", "stage2", "stage3", "predictions", "families"] {
        let file = path(&format!("experiments/identify-staged/{stage}.toml"));
        let err = match Experiment::load(&file) {
            Err(e) => e.to_string(),
            Ok(_) => panic!("{stage}: loads, though its humans are faster than v_h"),
        };
        assert!(
            err.contains("motion.exceeds_v_h") && err.contains("faster than the v_h the zones assume"),
            "{stage}: {err}"
        );
    }
}
