//! Slurm scale-out without a cluster: the generated scripts, a missing sbatch, and merge refusing
//! shards of different experiments. (The real-cluster test is tests/slurm/e2e.sh, run by .ci/run.)
mod common;
use common::{bin, temp_dir};

use std::path::Path;

#[test]
fn scripts_hold_the_array_the_shard_arguments_and_the_merge() {
    let out = temp_dir("scripts").join("results");
    let o = bin()
        .args([
            "sbatch",
            "experiments/smoke.toml",
            "--shards",
            "3",
            "--partition",
            "batch",
            "--time",
            "00:30:00",
            "--cpus-per-task",
            "4",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("--dependency=afterok:$a"), "prints how to submit with the dependency: {stdout}");
    let array = std::fs::read_to_string(out.join("slurm/array.sbatch")).unwrap();
    for needle in [
        "#SBATCH --array=1-3",
        "#SBATCH --partition=batch",
        "#SBATCH --time=00:30:00",
        "#SBATCH --cpus-per-task=4",
        "--shard \"$SLURM_ARRAY_TASK_ID/${SLURM_ARRAY_TASK_COUNT:-3}\"",
        "shard-\"$SLURM_ARRAY_TASK_ID\" --resume",
        "experiments/smoke.toml",
    ] {
        assert!(array.contains(needle), "array script lacks {needle:?}:\n{array}");
    }
    let merge = std::fs::read_to_string(out.join("slurm/merge.sbatch")).unwrap();
    assert!(
        merge.contains(" merge ")
            && merge.contains("shard-1")
            && merge.contains("shard-3")
            && merge.contains("afterok"),
        "{merge}"
    );
    let o = bin()
        .args(["sbatch", "experiments/smoke.toml", "--shards", "2", "--time", "1h", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--time"));
}

#[test]
fn submitting_without_sbatch_is_a_clear_error() {
    let out = temp_dir("nosbatch").join("results");
    let o = bin()
        .env("PATH", "/nonexistent")
        .args(["sbatch", "experiments/smoke.toml", "--shards", "2", "--submit", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("sbatch") && err.contains("submit the scripts yourself"), "{err}");
    assert!(out.join("slurm/array.sbatch").exists(), "the scripts are written before submitting");
}

#[test]
fn merge_refuses_shards_of_different_seeds() {
    let dir = temp_dir("seeds");
    let base = common::smoke_text();
    let other = dir.join("other.toml");
    std::fs::write(&other, base.replace("seed = 2022", "seed = 2023")).unwrap();
    let (s1, s2) = (dir.join("s1"), dir.join("s2"));
    for (file, shard, out) in [(Path::new("experiments/smoke.toml"), "1/2", &s1), (other.as_path(), "2/2", &s2)] {
        let o = bin()
            .arg("run")
            .arg(file)
            .args(["--simulations", "1", "--shard", shard, "--out"])
            .arg(out)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let o = bin().arg("merge").arg(&s1).arg(&s2).arg("--out").arg(dir.join("merged")).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("different experiment files, models or seeds"), "{err}");
    assert!(!dir.join("merged").join("runs.csv").exists());
}
