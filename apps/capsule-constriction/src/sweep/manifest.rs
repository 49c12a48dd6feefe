//! The sweep manifest `sweep.json` (docs/sweeps.md): the points, their overrides and run
//! directories, and the status of each. Written atomically (temporary file, then rename);
//! every update after the first write holds an exclusive lock on `sweep.lock`, so the local
//! pool and concurrent Slurm array tasks never lose each other's updates.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

use super::plan::{Action, Plan, varied_value};
use crate::error::DriverError;
use crate::output::write_atomic;

/// Version tag of the manifest format.
pub const MANIFEST_VERSION: u32 = 1;

/// File name of the manifest in a sweep directory.
pub const MANIFEST_FILE: &str = "sweep.json";

/// Status of one point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Status {
    /// Not started (or interrupted before a status was recorded).
    Pending,
    /// A child process is working on it.
    Running,
    /// Its run directory holds a finished `summary.json`.
    Done,
    /// The child exited with an error (exit code and last log line recorded).
    Failed,
}

/// The program that wrote the manifest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProgramInfo {
    /// Package name.
    pub name: String,
    /// Package version (`CARGO_PKG_VERSION`).
    pub version: String,
}

impl ProgramInfo {
    /// This build.
    pub fn this() -> Self {
        ProgramInfo {
            name: env!("CARGO_PKG_NAME").into(),
            version: env!("CARGO_PKG_VERSION").into(),
        }
    }
}

/// One point of the manifest.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PointRecord {
    /// Index (the Slurm array index).
    pub index: usize,
    /// Run directory, relative to the sweep directory.
    pub dir: String,
    /// Base scene argument of `run` (preset name or absolute path).
    pub scene: String,
    /// `--set` overrides, in order.
    pub overrides: Vec<String>,
    /// The value of every varied key in the resolved scene (`scene`: its label).
    pub values: serde_json::Map<String, serde_json::Value>,
    /// Current status.
    pub status: Status,
    /// What the last attempt did (`run`, `resume`; `skip` when it found the run finished).
    pub action: Option<Action>,
    /// Exit code of the last child (a signal `s` is recorded as `128 + s`).
    pub exit_code: Option<i32>,
    /// Last line of the failed child's output (its error message).
    pub last_line: Option<String>,
    /// Start of the last attempt (UTC, ISO 8601).
    pub started: Option<String>,
    /// End of the last attempt (UTC, ISO 8601).
    pub ended: Option<String>,
    /// Wall seconds of the last attempt.
    pub wall_seconds: Option<f64>,
    /// Attempts so far (run or resume).
    pub attempts: u32,
}

/// The manifest of a sweep directory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Format version.
    pub version: u32,
    /// Program that wrote it.
    pub program: ProgramInfo,
    /// The sweep file.
    pub sweep_file: String,
    /// Sweep name.
    pub name: String,
    /// Fidelity preset passed to every run, if any.
    pub fidelity: Option<String>,
    /// The varied keys, in column order.
    pub varied: Vec<String>,
    /// When the manifest was first written (UTC, ISO 8601).
    pub created: String,
    /// The points.
    pub points: Vec<PointRecord>,
}

/// `YYYY-MM-DDTHH:MM:SSZ` of a time (UTC), from the civil calendar of the days since
/// 1970-01-01 (the proleptic Gregorian calendar in 400-year eras of 146097 days).
pub fn utc_iso(t: std::time::SystemTime) -> String {
    let secs = t
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (days, sod) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    // Shift to eras starting on 0000-03-01 so the leap day is the last day of a year.
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        sod / 3600,
        (sod / 60) % 60,
        sod % 60
    )
}

/// Now, as [`utc_iso`].
pub fn now_iso() -> String {
    utc_iso(std::time::SystemTime::now())
}

impl Manifest {
    /// The manifest of a plan, each point's status from its run directory.
    pub fn from_plan(plan: &Plan) -> Manifest {
        let actions = plan.actions();
        let points = plan
            .points
            .iter()
            .zip(actions)
            .map(|(p, a)| PointRecord {
                index: p.index,
                dir: p.dir.clone(),
                scene: p.scene.clone(),
                overrides: p.overrides.clone(),
                values: plan
                    .varied
                    .iter()
                    .filter_map(|k| {
                        varied_value(p, k)
                            .map(|v| (k.clone(), serde_json::to_value(v).unwrap_or_default()))
                    })
                    .collect(),
                status: if a == Action::Skip {
                    Status::Done
                } else {
                    Status::Pending
                },
                action: None,
                exit_code: None,
                last_line: None,
                started: None,
                ended: None,
                wall_seconds: None,
                attempts: 0,
            })
            .collect();
        Manifest {
            version: MANIFEST_VERSION,
            program: ProgramInfo::this(),
            sweep_file: plan.spec.path.display().to_string(),
            name: plan.spec.name.clone(),
            fidelity: plan.spec.fidelity.clone(),
            varied: plan.varied.clone(),
            created: now_iso(),
            points,
        }
    }

    /// Carries the history (attempts, last failure, times) of an earlier manifest of the same
    /// sweep directory over to the points with the same run directory.
    pub fn carry_over(&mut self, old: &Manifest) {
        self.created = old.created.clone();
        for p in &mut self.points {
            if let Some(o) = old.points.iter().find(|o| o.dir == p.dir) {
                p.attempts = o.attempts;
                p.action = o.action;
                p.started = o.started.clone();
                p.ended = o.ended.clone();
                p.wall_seconds = o.wall_seconds;
                if p.status != Status::Done && o.status == Status::Failed {
                    p.status = Status::Failed;
                    p.exit_code = o.exit_code;
                    p.last_line = o.last_line.clone();
                }
            }
        }
    }

    /// Reads a manifest file.
    pub fn read(path: &Path) -> Result<Manifest, DriverError> {
        let text = std::fs::read_to_string(path).map_err(|e| DriverError::io(path, e))?;
        let m: Manifest = serde_json::from_str(&text).map_err(|e| DriverError::Sweep {
            path: path.to_path_buf(),
            reason: format!("not a sweep manifest: {e}"),
        })?;
        if m.version != MANIFEST_VERSION {
            return Err(DriverError::Sweep {
                path: path.to_path_buf(),
                reason: format!(
                    "manifest format version {} (this build reads {MANIFEST_VERSION})",
                    m.version
                ),
            });
        }
        Ok(m)
    }

    /// Writes the manifest atomically to `path`.
    pub fn write(&self, path: &Path) -> Result<(), DriverError> {
        let text = serde_json::to_string_pretty(self).map_err(|e| DriverError::Sweep {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        write_atomic(path, text.as_bytes())
    }
}

/// Holds the exclusive lock of a sweep directory's manifest while it lives.
pub struct ManifestLock {
    _file: std::fs::File,
}

impl ManifestLock {
    /// Waits for the exclusive lock on `DIR/sweep.lock` (created if missing).
    pub fn acquire(sweep_dir: &Path) -> Result<ManifestLock, DriverError> {
        let path = sweep_dir.join("sweep.lock");
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&path)
            .map_err(|e| DriverError::io(&path, e))?;
        file.lock().map_err(|e| DriverError::io(&path, e))?;
        Ok(ManifestLock { _file: file })
    }
}

/// Applies `f` to point `index` of the manifest at `path`, under the lock: read, change,
/// write atomically.
pub fn update_point(
    path: &Path,
    index: usize,
    f: impl FnOnce(&mut PointRecord),
) -> Result<(), DriverError> {
    let dir: PathBuf = path.parent().unwrap_or(Path::new(".")).to_path_buf();
    let _lock = ManifestLock::acquire(&dir)?;
    let mut m = Manifest::read(path)?;
    let Some(p) = m.points.get_mut(index) else {
        return Err(DriverError::Sweep {
            path: path.to_path_buf(),
            reason: format!("no point {index} (the sweep has {})", m.points.len()),
        });
    };
    f(p);
    m.write(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_iso_matches_known_dates() {
        let at = |s: u64| utc_iso(std::time::UNIX_EPOCH + std::time::Duration::from_secs(s));
        assert_eq!(at(0), "1970-01-01T00:00:00Z");
        // 951782400 = 2000-02-29 00:00:00 UTC (a leap day of a century leap year).
        assert_eq!(at(951_782_400), "2000-02-29T00:00:00Z");
        // 1798761600 = 2027-01-01 00:00:00 UTC; one second earlier is the last of 2026.
        assert_eq!(at(1_798_761_599), "2026-12-31T23:59:59Z");
    }
}
