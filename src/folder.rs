//! The layout of a results folder: every file name `run`, `report`, `merge`, `check` and
//! `trace` read or write, in one place.
//!
//! ```text
//! NAME/                     one experiment            NAME/                  a sweep
//!   manifest.toml             what was run              manifest.toml          the grid too
//!   runs.csv                  one row per run           points/K/              one folder per point
//!   runs.partial.csv          while a batch runs        sweep.csv, sweep-paired.csv, objective.csv
//!   summary.csv, table2.md    the statistics            sweep-*.png, objective.png
//!   paired.csv, paired.png    approaches paired         timing.csv, README.md
//!   fig10.png, fig11.png      the paper's figures
//!   timing.csv, README.md     batch timing, the files
//!   .safezones.lock           held while a process writes
//! NAME.previous/            the earlier run, moved aside by `run` without --out
//! ```

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};
use crate::io::FolderLock;

/// A results folder (of one experiment, of a sweep, or of one sweep point).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ResultsFolder {
    dir: PathBuf,
}

impl ResultsFolder {
    /// One row per (simulation, approach).
    pub const RUNS: &'static str = "runs.csv";
    /// Rows appended while a batch runs (removed when it finishes).
    pub const PARTIAL: &'static str = "runs.partial.csv";
    /// The resolved plan (and a sweep's grid).
    pub const MANIFEST: &'static str = "manifest.toml";
    /// Per approach and metric statistics.
    pub const SUMMARY: &'static str = "summary.csv";
    /// The summary as the paper's Table 2, with the paired comparison.
    pub const TABLE2: &'static str = "table2.md";
    /// Box plots (the paper's Fig. 10).
    pub const FIG10: &'static str = "fig10.png";
    /// Stop torques (the paper's Fig. 11).
    pub const FIG11: &'static str = "fig11.png";
    /// The approaches' paired comparison (folders with two or more approaches).
    pub const PAIRED_CSV: &'static str = "paired.csv";
    /// Its figure.
    pub const PAIRED_PNG: &'static str = "paired.png";
    /// Folder of the sweep points.
    pub const POINTS: &'static str = "points";
    /// The per-point statistics of a sweep.
    pub const SWEEP_CSV: &'static str = "sweep.csv";
    /// Every point's paired differences against point 0.
    pub const SWEEP_PAIRED_CSV: &'static str = "sweep-paired.csv";
    /// A product of several axes against one of them (`[sweep] lines_over`).
    pub const SWEEP_SLICES: &'static str = "sweep-slices.png";
    /// A sweep's objective at every point.
    pub const OBJECTIVE_CSV: &'static str = "objective.csv";
    /// The objective's landscape.
    pub const OBJECTIVE_PNG: &'static str = "objective.png";
    /// A sweep over the human file ranked as a leaderboard.
    pub const LEADERBOARD: &'static str = "leaderboard.md";
    /// Its critical-difference diagram.
    pub const LEADERBOARD_PNG: &'static str = "leaderboard.png";
    /// Timing of the batch that wrote the folder.
    pub const TIMING_CSV: &'static str = "timing.csv";
    /// What the folder's files hold.
    pub const README: &'static str = "README.md";
    /// The lock file held while a process writes the folder ([`FolderLock`]).
    pub const LOCK: &'static str = crate::io::LOCK;
    /// Suffix of the sibling an earlier run is moved to.
    pub const PREVIOUS_SUFFIX: &'static str = ".previous";

    /// The results folder at `dir` (nothing is created).
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        ResultsFolder { dir: dir.into() }
    }

    /// Its path.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The path of the file `name` in it (one of the constants above, or a figure's name).
    pub fn file(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// `runs.csv`.
    pub fn runs(&self) -> PathBuf {
        self.file(Self::RUNS)
    }

    /// `runs.partial.csv`.
    pub fn partial(&self) -> PathBuf {
        self.file(Self::PARTIAL)
    }

    /// `manifest.toml`.
    pub fn manifest(&self) -> PathBuf {
        self.file(Self::MANIFEST)
    }

    /// `table2.md`.
    pub fn table2(&self) -> PathBuf {
        self.file(Self::TABLE2)
    }

    /// `points/`.
    pub fn points(&self) -> PathBuf {
        self.file(Self::POINTS)
    }

    /// The folder of sweep point `k`: `points/K/`.
    pub fn point(&self, k: usize) -> ResultsFolder {
        ResultsFolder::new(self.points().join(k.to_string()))
    }

    /// `runs.csv` of sweep point `k`, relative to the sweep's folder.
    pub fn point_runs_relative(k: usize) -> PathBuf {
        Path::new(Self::POINTS).join(k.to_string()).join(Self::RUNS)
    }

    /// A sweep's line figure over the (zipped) axes `keys`: `sweep-<key>+<key>.png`.
    pub fn sweep_lines(&self, keys: &[String]) -> PathBuf {
        self.file(&format!("sweep-{}.png", keys.iter().map(|k| file_key(k)).collect::<Vec<_>>().join("+")))
    }

    /// A sweep's heat maps of one approach over two crossed axes: `sweep-heatmap-<approach>.png`.
    pub fn sweep_heatmap(&self, approach: &str) -> PathBuf {
        self.file(&format!("sweep-heatmap-{}.png", file_key(approach)))
    }

    /// Whether it holds the outputs of a run (finished or not), of one experiment or a sweep.
    pub fn holds_results(&self) -> bool {
        [Self::RUNS, Self::PARTIAL, Self::MANIFEST, Self::POINTS].iter().any(|f| self.file(f).exists())
    }

    /// Takes the folder's lock (created if missing) for as long as the guard lives.
    pub fn lock(&self) -> Result<FolderLock> {
        FolderLock::acquire(&self.dir)
    }

    /// The sibling an earlier run is moved to: `NAME.previous`.
    pub fn previous(&self) -> PathBuf {
        let mut name = self.dir.file_name().map(|n| n.to_os_string()).unwrap_or_default();
        name.push(Self::PREVIOUS_SUFFIX);
        self.dir.with_file_name(name)
    }

    /// Moves the outputs of an earlier run to [`Self::previous`] (replacing an older one), under
    /// the folder's lock, so that a new run loses nothing; returns where they went, or None if
    /// the folder held no results.
    pub fn move_aside(&self) -> Result<Option<PathBuf>> {
        if !self.holds_results() {
            return Ok(None);
        }
        let previous = self.previous();
        // Not while another run writes it: its lock is taken for the move.
        let lock = self.lock()?;
        if previous.exists() {
            std::fs::remove_dir_all(&previous).map_err(Error::io(&previous, "cannot remove"))?;
        }
        std::fs::rename(&self.dir, &previous).map_err(Error::io(&self.dir, "cannot move the earlier run's outputs"))?;
        drop(lock);
        let _ = std::fs::remove_file(previous.join(Self::LOCK));
        Ok(Some(previous))
    }
}

/// A key or name as a file-name part: characters other than ASCII letters, digits and `._-`
/// become `_`.
fn file_key(key: &str) -> String {
    key.chars().map(|c| if c.is_ascii_alphanumeric() || "._-".contains(c) { c } else { '_' }).collect()
}

impl AsRef<Path> for ResultsFolder {
    fn as_ref(&self) -> &Path {
        &self.dir
    }
}

#[cfg(test)]
mod tests {
    use super::ResultsFolder;
    use std::path::Path;

    #[test]
    fn the_layout_is_named_in_one_place() {
        let f = ResultsFolder::new("runs/table2");
        assert_eq!(f.runs(), Path::new("runs/table2/runs.csv"));
        assert_eq!(f.point(3).manifest(), Path::new("runs/table2/points/3/manifest.toml"));
        assert_eq!(f.previous(), Path::new("runs/table2.previous"));
        assert_eq!(ResultsFolder::point_runs_relative(2), Path::new("points/2/runs.csv"));
        let keys = ["supervisor.restart".to_string(), "human.pose.left".to_string()];
        assert_eq!(f.sweep_lines(&keys), Path::new("runs/table2/sweep-supervisor.restart+human.pose.left.png"));
        assert_eq!(f.sweep_heatmap("free final"), Path::new("runs/table2/sweep-heatmap-free_final.png"));
    }
}
