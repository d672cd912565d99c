//! Scale-out on Slurm: a job array of `run --shard K/N` tasks, each into its own shard folder,
//! and a merge job that depends on the whole array (`afterok`) and writes the final results.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::error::{Error, Result};
use crate::io::write_atomic;

/// Choices of `safezones sbatch`.
#[derive(Debug, Clone)]
pub struct SbatchOptions {
    /// Experiment file.
    pub experiment: PathBuf,
    /// Experiment name (for job names).
    pub name: String,
    /// Number of shards (array tasks).
    pub shards: usize,
    /// Final results folder.
    pub out: PathBuf,
    /// Slurm partition (default partition when None).
    pub partition: Option<String>,
    /// Time limit per task, HH:MM:SS.
    pub time: String,
    /// CPUs per array task (the shard's rayon threads).
    pub cpus_per_task: usize,
}

fn absolute(p: &Path) -> Result<PathBuf> {
    std::path::absolute(p).map_err(Error::io(&p, "cannot resolve path"))
}

fn quote(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', "'\\''"))
}

/// Writes `array.sbatch` and `merge.sbatch` into `<out>/slurm/`; returns their paths.
pub fn write_scripts(o: &SbatchOptions) -> Result<(PathBuf, PathBuf)> {
    if o.shards == 0 {
        return Err(Error::invalid(&o.experiment, "--shards", "is 0, allowed: >= 1".to_string()));
    }
    let valid_time = o.time.split(':').count() == 3
        && o.time.split(':').all(|p| !p.is_empty() && p.chars().all(|c| c.is_ascii_digit()));
    if !valid_time {
        return Err(Error::invalid(&o.experiment, "--time", format!("is {:?}, allowed: HH:MM:SS", o.time)));
    }
    let out = absolute(&o.out)?;
    let dir = out.join("slurm");
    std::fs::create_dir_all(&dir).map_err(Error::io(&dir, "cannot create folder"))?;
    let exe = std::env::current_exe().map_err(Error::io(Path::new("safezones"), "cannot locate the binary"))?;
    let experiment = absolute(&o.experiment)?;
    let cwd = std::env::current_dir().map_err(Error::io(Path::new("."), "cannot read the working folder"))?;
    let partition = o.partition.as_ref().map_or(String::new(), |p| format!("#SBATCH --partition={p}\n"));
    let shard_dir = |k: &str| out.join("shards").join(format!("shard-{k}"));
    let array = format!(
        "#!/bin/bash\n\
         # Written by `safezones sbatch`: shard K of {n} of {exp}.\n\
         #SBATCH --job-name=safezones-{name}\n\
         #SBATCH --array=1-{n}\n\
         #SBATCH --cpus-per-task={cpus}\n\
         #SBATCH --time={time}\n\
         {partition}\
         #SBATCH --output={log}\n\
         set -euo pipefail\n\
         cd {cwd}\n\
         # --resume: a first run starts afresh, a rerun of a failed shard completes it.\n\
         exec {exe} run {exp_q} --shard \"$SLURM_ARRAY_TASK_ID/${{SLURM_ARRAY_TASK_COUNT:-{n}}}\" \
         --threads \"${{SLURM_CPUS_PER_TASK:-{cpus}}}\" --out {shards}/shard-\"$SLURM_ARRAY_TASK_ID\" --resume\n",
        n = o.shards,
        exp = experiment.display(),
        name = o.name,
        cpus = o.cpus_per_task,
        time = o.time,
        log = dir.join("shard-%a.log").display(),
        cwd = quote(&cwd),
        exe = quote(&exe),
        exp_q = quote(&experiment),
        shards = quote(&out.join("shards")),
    );
    let shard_list: Vec<String> = (1..=o.shards).map(|k| quote(&shard_dir(&k.to_string()))).collect();
    let merge = format!(
        "#!/bin/bash\n\
         # Written by `safezones sbatch`: merges the {n} shards of {exp} (submit with --dependency=afterok:<array job id>).\n\
         #SBATCH --job-name=safezones-{name}-merge\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --time={time}\n\
         {partition}\
         #SBATCH --output={log}\n\
         set -euo pipefail\n\
         cd {cwd}\n\
         exec {exe} merge {shards} --out {out} --force\n",
        n = o.shards,
        exp = experiment.display(),
        name = o.name,
        time = o.time,
        log = dir.join("merge.log").display(),
        cwd = quote(&cwd),
        exe = quote(&exe),
        shards = shard_list.join(" "),
        out = quote(&out),
    );
    let (a, m) = (dir.join("array.sbatch"), dir.join("merge.sbatch"));
    write_atomic(&a, array.as_bytes())?;
    write_atomic(&m, merge.as_bytes())?;
    Ok((a, m))
}

fn sbatch(args: &[&str], script: &Path) -> Result<String> {
    let output = Command::new("sbatch").args(args).arg(script).output().map_err(|e| {
        Error::invalid(
            script,
            "sbatch",
            format!("cannot start `sbatch` ({e}); install Slurm's client tools or submit the scripts yourself"),
        )
    })?;
    if !output.status.success() {
        return Err(Error::invalid(
            script,
            "sbatch",
            format!("submission failed ({}): {}", output.status, String::from_utf8_lossy(&output.stderr).trim()),
        ));
    }
    let text = String::from_utf8_lossy(&output.stdout);
    let id = text.trim().split(';').next().unwrap_or("").to_string();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(Error::invalid(
            script,
            "sbatch",
            format!("unexpected answer {:?}; expected a job id", text.trim()),
        ));
    }
    Ok(id)
}

/// Submits the array, then the merge job depending on it; returns both job ids.
pub fn submit(array: &Path, merge: &Path) -> Result<(String, String)> {
    let array_id = sbatch(&["--parsable"], array)?;
    let merge_id = sbatch(&["--parsable", &format!("--dependency=afterok:{array_id}")], merge)?;
    Ok((array_id, merge_id))
}
