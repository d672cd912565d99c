//! The staged identification before the v_h contract (`experiments/identify-staged/`; its
//! results are in git at revision 7a2b11b, docs/src/identification.md): its scenarios
//! move the human faster than v_h, which this version refuses, so it is neither re-simulated nor
//! kept in the tree (its runs.csv counted contacts in classes this version no longer has; stage 4,
//! tests/identify_contract.rs, is re-simulated).
mod common;
use common::ROOT;

use std::path::{Path, PathBuf};

use safezones::experiment::Experiment;

fn path(rel: &str) -> PathBuf {
    Path::new(ROOT).join(rel)
}

/// The pre-contract protocol cannot run on this version: its first stage's grid holds humans
/// faster than v_h without a reason in their file, so loading it is refused naming the key (which
/// is why its results are a record, not regenerated); every later stage reads the folder of the
/// stage before, which left the tree with them, and is refused naming that key and folder.
#[test]
fn the_pre_contract_protocol_is_refused_by_the_v_h_contract() {
    let load = |stage: &str| match Experiment::load(&path(&format!("experiments/identify-staged/{stage}.toml"))) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("{stage}: loads, though its humans are faster than v_h"),
    };
    let err = load("stage1-screen");
    assert!(
        err.contains("motion.exceeds_v_h") && err.contains("faster than the v_h the zones assume"),
        "stage1-screen: {err}"
    );
    for stage in ["stage1", "stage2", "stage3", "predictions", "families"] {
        let err = load(stage);
        assert!(
            err.contains("sweep.from.folder")
                && err.contains("results/identify-staged/")
                && err.contains("no readable manifest"),
            "{stage}: {err}"
        );
    }
}
