//! `--emit slurm`: a job-array script `sweep.sbatch` beside the manifest. Array task `i` runs
//! `capsule-constriction sweep-task DIR/sweep.json i`, which runs, resumes or skips point `i`
//! exactly as the local pool does; submit the whole sweep with `sbatch DIR/sweep.sbatch`.

use std::path::{Path, PathBuf};

use super::exec::write_manifest;
use super::plan::Plan;
use crate::error::DriverError;
use crate::output::write_atomic;

/// File name of the job-array script in a sweep directory.
pub const SBATCH_FILE: &str = "sweep.sbatch";

/// Resources of each array task.
#[derive(Clone, Debug, PartialEq)]
pub struct SlurmOptions {
    /// `--cpus-per-task` (also each task's `RAYON_NUM_THREADS` unless set).
    pub cpus_per_task: usize,
    /// `--time` of each task (Slurm's formats: `MM`, `HH:MM:SS`, `D-HH:MM`, ...).
    pub time: String,
    /// `--partition`, if any.
    pub partition: Option<String>,
    /// At most this many tasks at once (`--array=0-N%K`), if any.
    pub max_running: Option<usize>,
}

impl Default for SlurmOptions {
    fn default() -> Self {
        SlurmOptions {
            cpus_per_task: 2,
            time: "24:00:00".into(),
            partition: None,
            max_running: None,
        }
    }
}

fn shell_quote(s: &str) -> String {
    if s.chars()
        .all(|c| c.is_ascii_alphanumeric() || "/._-=+:,".contains(c))
    {
        s.to_string()
    } else {
        format!("'{}'", s.replace('\'', r"'\''"))
    }
}

/// The job-array script for a sweep of `n` points in `sweep_dir`, running `program`.
pub fn sbatch_text(
    name: &str,
    n: usize,
    sweep_dir: &Path,
    program: &Path,
    opts: &SlurmOptions,
) -> String {
    let dir = sweep_dir.display().to_string();
    let mut s = String::new();
    s.push_str("#!/bin/bash\n");
    s.push_str(&format!(
        "# Sweep `{name}`: {n} points, one array task each (docs/sweeps.md).\n\
         # Submit with: sbatch {}\n",
        shell_quote(&format!("{dir}/{SBATCH_FILE}"))
    ));
    let job: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-".contains(c) {
                c
            } else {
                '-'
            }
        })
        .collect();
    s.push_str(&format!("#SBATCH --job-name={job}\n"));
    let limit = opts
        .max_running
        .map(|k| format!("%{k}"))
        .unwrap_or_default();
    s.push_str(&format!(
        "#SBATCH --array=0-{}{limit}\n",
        n.saturating_sub(1)
    ));
    s.push_str("#SBATCH --ntasks=1\n");
    s.push_str(&format!(
        "#SBATCH --cpus-per-task={}\n",
        opts.cpus_per_task.max(1)
    ));
    s.push_str(&format!("#SBATCH --time={}\n", opts.time));
    if let Some(p) = &opts.partition {
        s.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    // Slurm opens these before the script runs: the directory exists (emit creates it).
    s.push_str(&format!("#SBATCH --output={dir}/logs/task-%A_%a.out\n"));
    s.push_str(&format!("#SBATCH --error={dir}/logs/task-%A_%a.out\n"));
    s.push_str("set -euo pipefail\n");
    s.push_str("export RAYON_NUM_THREADS=\"${RAYON_NUM_THREADS:-${SLURM_CPUS_PER_TASK:-1}}\"\n");
    s.push_str(&format!(
        "exec {} sweep-task {} \"$SLURM_ARRAY_TASK_ID\"\n",
        shell_quote(&program.display().to_string()),
        shell_quote(&format!("{dir}/sweep.json"))
    ));
    s
}

/// Writes the manifest and `sweep.sbatch` (and the `logs/` directory) of `plan`; returns the
/// script's path.
pub fn emit_slurm(
    plan: &Plan,
    program: &Path,
    opts: &SlurmOptions,
) -> Result<PathBuf, DriverError> {
    if opts.time.is_empty() || opts.time.contains(char::is_whitespace) {
        return Err(DriverError::invalid(
            "--time",
            &opts.time,
            "a Slurm time limit such as 30, 04:00:00 or 1-00:00:00",
        ));
    }
    write_manifest(plan)?;
    let logs = plan.dir.join("logs");
    std::fs::create_dir_all(&logs).map_err(|e| DriverError::io(&logs, e))?;
    let path = plan.dir.join(SBATCH_FILE);
    let text = sbatch_text(&plan.spec.name, plan.points.len(), &plan.dir, program, opts);
    write_atomic(&path, text.as_bytes())?;
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        let _ = std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755));
    }
    Ok(path)
}
