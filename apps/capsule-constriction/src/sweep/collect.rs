//! `collect`: every run's `summary.json` under a directory merged into one CSV table
//! (docs/outputs.md, "collect"). One row per run; columns: `dir`, then (for a sweep directory)
//! `index` and `status`, the varied keys, then every scalar leaf of the summaries as a dotted
//! path (`cost.steps`, `area_peak1.x`, `relaxation.x_99_band.0`), sorted; a field a run lacks is
//! empty.
//!
//! The varied keys come from the manifest `sweep.json` when `DIR` has one; otherwise from the
//! runs' resolved `scene.toml`: every scene key whose value is not the same in all runs.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use super::manifest::{MANIFEST_FILE, Manifest};
use super::plan::{Action, action_for};
use crate::error::DriverError;

/// The merged table.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// Column names.
    pub header: Vec<String>,
    /// Rows, one per run, each as long as the header.
    pub rows: Vec<Vec<String>>,
}

/// Text of a JSON scalar for a CSV cell: numbers in their shortest round-trip form, strings as
/// is, `null` empty.
fn cell(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => String::new(),
        serde_json::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

fn toml_cell(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    }
}

/// Every scalar leaf of a JSON value as `(dotted path, value)`; array elements by index.
pub fn json_leaves(
    prefix: &str,
    v: &serde_json::Value,
    out: &mut BTreeMap<String, serde_json::Value>,
) {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                json_leaves(&join(k), x, out);
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                json_leaves(&join(&i.to_string()), x, out);
            }
        }
        // A `null` object (an absent peak) contributes no columns; another run's may.
        serde_json::Value::Null => {}
        other => {
            out.insert(prefix.to_string(), other.clone());
        }
    }
}

fn read_summary(path: &Path) -> Result<BTreeMap<String, serde_json::Value>, DriverError> {
    let text = std::fs::read_to_string(path).map_err(|e| DriverError::io(path, e))?;
    let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| DriverError::Sweep {
        path: path.to_path_buf(),
        reason: format!("not a summary: {e}"),
    })?;
    let mut out = BTreeMap::new();
    json_leaves("", &v, &mut out);
    Ok(out)
}

/// Every directory under `root` (itself included) that holds a `summary.json`, sorted.
fn run_dirs(root: &Path) -> Result<Vec<PathBuf>, DriverError> {
    let mut out = Vec::new();
    let mut stack = vec![root.to_path_buf()];
    while let Some(d) = stack.pop() {
        if d.join("summary.json").is_file() {
            out.push(d.clone());
        }
        let entries = std::fs::read_dir(&d).map_err(|e| DriverError::io(&d, e))?;
        for e in entries.flatten() {
            if e.file_type().map(|t| t.is_dir()).unwrap_or(false) {
                stack.push(e.path());
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Summary columns of the runs: the union of their leaves, sorted; a name that is also a
/// varied key gets the prefix `summary.`.
fn summary_columns(
    summaries: &[Option<BTreeMap<String, serde_json::Value>>],
    varied: &[String],
) -> Vec<(String, String)> {
    let all: BTreeSet<&String> = summaries.iter().flatten().flat_map(|m| m.keys()).collect();
    all.into_iter()
        .map(|k| {
            let col = if varied.contains(k) || ["dir", "index", "status"].contains(&k.as_str()) {
                format!("summary.{k}")
            } else {
                k.clone()
            };
            (col, k.clone())
        })
        .collect()
}

/// Merges the summaries under `dir` (see the module documentation).
pub fn collect(dir: &Path) -> Result<Table, DriverError> {
    let manifest_path = dir.join(MANIFEST_FILE);
    if manifest_path.is_file() {
        let m = Manifest::read(&manifest_path)?;
        let summaries: Vec<_> = m
            .points
            .iter()
            .map(|p| {
                let s = dir.join(&p.dir).join("summary.json");
                if s.is_file() {
                    read_summary(&s).map(Some)
                } else {
                    Ok(None)
                }
            })
            .collect::<Result<_, DriverError>>()?;
        let cols = summary_columns(&summaries, &m.varied);
        let mut header = vec!["dir".to_string(), "index".into(), "status".into()];
        header.extend(m.varied.iter().cloned());
        header.extend(cols.iter().map(|(c, _)| c.clone()));
        let rows = m
            .points
            .iter()
            .zip(&summaries)
            .map(|(p, s)| {
                // A finished summary on disk wins over a stale status (a task killed after
                // it finished, a manifest copied before the end).
                let status = if action_for(&dir.join(&p.dir)) == Action::Skip {
                    "done".to_string()
                } else {
                    serde_json::to_value(p.status)
                        .ok()
                        .and_then(|v| v.as_str().map(String::from))
                        .unwrap_or_default()
                };
                let mut row = vec![p.dir.clone(), p.index.to_string(), status];
                row.extend(
                    m.varied
                        .iter()
                        .map(|k| p.values.get(k).map(cell).unwrap_or_default()),
                );
                row.extend(cols.iter().map(|(_, k)| {
                    s.as_ref()
                        .and_then(|s| s.get(k))
                        .map(cell)
                        .unwrap_or_default()
                }));
                row
            })
            .collect();
        return Ok(Table { header, rows });
    }
    let dirs = run_dirs(dir)?;
    if dirs.is_empty() {
        return Err(DriverError::Sweep {
            path: dir.to_path_buf(),
            reason: "no summary.json under this directory (and no sweep.json)".into(),
        });
    }
    let mut scenes = Vec::new();
    let mut summaries = Vec::new();
    for d in &dirs {
        summaries.push(Some(read_summary(&d.join("summary.json"))?));
        let st = d.join("scene.toml");
        let vals: BTreeMap<String, toml::Value> = match std::fs::read_to_string(&st) {
            Ok(text) => {
                let scene: crate::scene::Scene =
                    toml::from_str(&text).map_err(|e| DriverError::Toml {
                        source_name: st.display().to_string(),
                        message: e.to_string(),
                    })?;
                super::plan::scene_values(&scene)
            }
            Err(_) => BTreeMap::new(),
        };
        scenes.push(vals);
    }
    let keys: BTreeSet<&String> = scenes.iter().flat_map(|s| s.keys()).collect();
    let varied: Vec<String> = keys
        .into_iter()
        .filter(|k| {
            let first = scenes[0].get(*k);
            scenes.iter().any(|s| s.get(*k) != first)
        })
        .cloned()
        .collect();
    let cols = summary_columns(&summaries, &varied);
    let mut header = vec!["dir".to_string()];
    header.extend(varied.iter().cloned());
    header.extend(cols.iter().map(|(c, _)| c.clone()));
    let rows = dirs
        .iter()
        .zip(&scenes)
        .zip(&summaries)
        .map(|((d, sc), s)| {
            let rel = d.strip_prefix(dir).unwrap_or(d);
            let rel = if rel.as_os_str().is_empty() {
                Path::new(".")
            } else {
                rel
            };
            let mut row = vec![rel.display().to_string()];
            row.extend(
                varied
                    .iter()
                    .map(|k| sc.get(k).map(toml_cell).unwrap_or_default()),
            );
            row.extend(cols.iter().map(|(_, k)| {
                s.as_ref()
                    .and_then(|s| s.get(k))
                    .map(cell)
                    .unwrap_or_default()
            }));
            row
        })
        .collect();
    Ok(Table { header, rows })
}

impl Table {
    /// The table as CSV text (RFC 4180 quoting where a cell needs it).
    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        // Writing to memory cannot fail.
        let _ = w.write_record(&self.header);
        for r in &self.rows {
            let _ = w.write_record(r);
        }
        String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
    }

    /// The column index of `name`.
    pub fn column(&self, name: &str) -> Option<usize> {
        self.header.iter().position(|h| h == name)
    }
}
