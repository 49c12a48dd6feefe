//! A sweep's plan: every point resolved through the scene machinery before anything runs, its
//! run directory name, and what a (re)run does with it (skip, resume, run).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use super::spec::SweepSpec;
use crate::error::DriverError;
use crate::scene::{Scene, SceneFile, SceneSource, load_scene};

/// One resolved point of a sweep.
#[derive(Clone, Debug)]
pub struct Point {
    /// Index in the sweep (the Slurm array index).
    pub index: usize,
    /// Base scene argument of `run` (preset name or absolute path).
    pub scene: String,
    /// `--set` overrides, `key=value`: the sweep's fixed ones, then the point's own.
    pub overrides: Vec<String>,
    /// The point's own `(key, value)` pairs.
    pub varied: Vec<(String, toml::Value)>,
    /// Run directory name inside the sweep directory (`0003-flow.ca=0.1`).
    pub dir: String,
    /// The resolved scene.
    pub resolved: Scene,
}

/// What a run of the sweep does with a point, from what its run directory holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Action {
    /// `summary.json` of a finished run exists: nothing to do.
    Skip,
    /// A checkpoint but no finished summary: `capsule-constriction resume DIR`.
    Resume,
    /// Nothing usable: `capsule-constriction run SCENE --set ... --out DIR`.
    Run,
}

/// The plan of a sweep: the spec, its points, the sweep directory.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The parsed sweep file.
    pub spec: SweepSpec,
    /// Sweep directory (absolute).
    pub dir: PathBuf,
    /// The varied keys, in column order.
    pub varied: Vec<String>,
    /// The points, in index order.
    pub points: Vec<Point>,
}

/// A short, path-safe form of a value for a directory name: numbers with at most 6
/// significant digits (exponent form below 1e-4 and from 1e6 in magnitude), strings with every character outside `[A-Za-z0-9._-]` replaced by `-`.
pub fn short_value(v: &toml::Value) -> String {
    let raw = match v {
        toml::Value::Float(f) => {
            let r: f64 = format!("{f:.5e}").parse().unwrap_or(*f);
            if r != 0.0 && !(1e-4..1e6).contains(&r.abs()) {
                format!("{r:e}")
            } else {
                format!("{r}")
            }
        }
        toml::Value::String(s) => s.clone(),
        other => other.to_string(),
    };
    raw.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._-".contains(c) {
                c
            } else {
                '-'
            }
        })
        .collect()
}

/// A scene's short name for a directory: the preset name, or the file stem.
pub fn scene_label(scene: &str) -> String {
    if SceneFile::preset(scene).is_some() {
        return scene.to_string();
    }
    let stem = Path::new(scene)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| scene.to_string());
    short_value(&toml::Value::String(stem))
}

/// The run directory name of a point: zero-padded index, then the scene (when it varies) and
/// each `key=value`, joined by `_`.
pub fn dir_name(
    index: usize,
    width: usize,
    scene: Option<&str>,
    varied: &[(String, toml::Value)],
) -> String {
    let mut parts = vec![format!("{index:0width$}")];
    if let Some(s) = scene {
        parts.push(scene_label(s));
    }
    for (k, v) in varied {
        parts.push(format!("{k}={}", short_value(v)));
    }
    let name = parts.join("_");
    // The index first, then a '-' (so `ls` sorts the points in order and the name reads as in
    // docs/sweeps.md: `0003-flow.ca=0.1`).
    let name = name.replacen('_', "-", 1);
    if name.len() <= MAX_DIR_NAME {
        return name;
    }
    // Too long for a file name (255 bytes on common file systems; a throat table varies 13
    // keys): the beginning, then a hash of the whole name, which keeps names distinct.
    let mut cut = MAX_DIR_NAME - 17;
    while !name.is_char_boundary(cut) {
        cut -= 1;
    }
    format!("{}~{:016x}", &name[..cut], fnv1a(name.as_bytes()))
}

/// Longest run directory name [`dir_name`] writes out in full.
pub const MAX_DIR_NAME: usize = 240;

/// The 64-bit FNV-1a hash (stable across platforms and releases, unlike `std`'s hasher).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Every key of a resolved scene with its value (flattened dotted keys).
pub fn scene_values(scene: &Scene) -> BTreeMap<String, toml::Value> {
    let table = toml::Table::try_from(scene).expect("a scene serializes");
    let mut out = BTreeMap::new();
    fn walk(prefix: &str, t: &toml::Table, out: &mut BTreeMap<String, toml::Value>) {
        for (k, v) in t {
            let key = if prefix.is_empty() {
                k.clone()
            } else {
                format!("{prefix}.{k}")
            };
            match v {
                toml::Value::Table(sub) => walk(&key, sub, out),
                other => {
                    out.insert(key, other.clone());
                }
            }
        }
    }
    walk("", &table, &mut out);
    out
}

/// The value of a varied key in a resolved point: the scene's value, or the base scene's
/// label for the `scene` column.
pub fn varied_value(point: &Point, key: &str) -> Option<toml::Value> {
    if key == "scene" {
        return Some(toml::Value::String(scene_label(&point.scene)));
    }
    scene_values(&point.resolved).remove(key)
}

/// What the run directory `dir` holds: a finished `summary.json` (skip), a checkpoint (resume)
/// or neither (run).
pub fn action_for(dir: &Path) -> Action {
    let finished = std::fs::read_to_string(dir.join("summary.json"))
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v.get("finished").and_then(|f| f.as_bool()))
        .unwrap_or(false);
    if finished {
        Action::Skip
    } else if dir.join("checkpoint.json").is_file() {
        Action::Resume
    } else {
        Action::Run
    }
}

/// The first key where two resolved scenes differ, with both values.
fn first_difference(a: &Scene, b: &Scene) -> Option<(String, String, String)> {
    let (va, vb) = (scene_values(a), scene_values(b));
    for (k, x) in &va {
        match vb.get(k) {
            Some(y) if y == x => {}
            Some(y) => return Some((k.clone(), x.to_string(), y.to_string())),
            None => return Some((k.clone(), x.to_string(), "(absent)".into())),
        }
    }
    None
}

impl Plan {
    /// Resolves every point of `spec` (nothing is written). A point whose scene does not
    /// resolve fails the whole plan with the scene machinery's error for that point; so does
    /// an existing run directory that holds a different scene than its point.
    pub fn new(spec: SweepSpec, dir: &Path) -> Result<Plan, DriverError> {
        let dir = std::path::absolute(dir).map_err(|e| DriverError::io(dir, e))?;
        let raw = spec.points();
        let width = raw.len().saturating_sub(1).to_string().len().max(4);
        let scene_in_name = spec.varied_keys().first().map(String::as_str) == Some("scene");
        let mut points = Vec::with_capacity(raw.len());
        let mut seen: BTreeMap<String, usize> = BTreeMap::new();
        for (index, rp) in raw.into_iter().enumerate() {
            let name = dir_name(
                index,
                width,
                scene_in_name.then_some(rp.scene.as_str()),
                &rp.varied,
            );
            let label = name.split_once('-').map(|x| x.1).unwrap_or("").to_string();
            if let Some(j) = seen.insert(label.clone(), index) {
                return Err(DriverError::Sweep {
                    path: spec.path.clone(),
                    reason: format!(
                        "points {j} and {index} have the same values (`{label}`): \
                         every point must differ"
                    ),
                });
            }
            let mut overrides = spec.set.clone();
            overrides.extend(rp.varied.iter().map(|(k, v)| format!("{k}={v}")));
            let wrap = |e: DriverError| DriverError::SweepPoint {
                index,
                label: name.clone(),
                error: Box::new(e),
            };
            let source = SceneSource::from_arg(&rp.scene).map_err(wrap)?;
            let resolved =
                load_scene(&source, spec.fidelity.as_deref(), &overrides).map_err(wrap)?;
            let existing = dir.join(&name).join("scene.toml");
            if let Ok(text) = std::fs::read_to_string(&existing) {
                let old: Scene = toml::from_str(&text).map_err(|e| DriverError::Toml {
                    source_name: existing.display().to_string(),
                    message: e.to_string(),
                })?;
                if let Some((k, new_v, old_v)) = first_difference(&resolved, &old) {
                    return Err(DriverError::Sweep {
                        path: existing,
                        reason: format!(
                            "this run directory holds a different scene than sweep point {index} \
                             (`{k}` = {old_v} there, {new_v} in the sweep): choose another \
                             --out or remove the directory"
                        ),
                    });
                }
            }
            points.push(Point {
                index,
                scene: rp.scene,
                overrides,
                varied: rp.varied,
                dir: name,
                resolved,
            });
        }
        Ok(Plan {
            varied: spec.varied_keys(),
            spec,
            dir,
            points,
        })
    }

    /// The action for each point, from the run directories as they are now.
    pub fn actions(&self) -> Vec<Action> {
        self.points
            .iter()
            .map(|p| action_for(&self.dir.join(&p.dir)))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directory_names_are_short_and_path_safe() {
        assert_eq!(short_value(&toml::Value::Float(0.1)), "0.1");
        assert_eq!(short_value(&toml::Value::Float(1.0 / 3.0)), "0.333333");
        assert_eq!(short_value(&toml::Value::Float(1e-14)), "1e-14");
        assert_eq!(short_value(&toml::Value::Float(-2.5e7)), "-2.5e7");
        assert_eq!(short_value(&toml::Value::Integer(8)), "8");
        assert_eq!(short_value(&toml::Value::String("a b/c".into())), "a-b-c");
        assert_eq!(scene_label("/x/y/my scene.toml"), "my-scene");
        let v = [("flow.ca".to_string(), toml::Value::Float(0.1))];
        assert_eq!(dir_name(3, 4, None, &v), "0003-flow.ca=0.1");
        assert_eq!(dir_name(12, 4, Some("S6"), &v), "0012-S6_flow.ca=0.1");
        assert_eq!(dir_name(0, 4, None, &[]), "0000");
        // Thirteen long keys (a throat table's point): cut to MAX_DIR_NAME with a hash of the
        // whole name, so that names differing only after the cut stay distinct.
        let long = |last: f64| -> Vec<(String, toml::Value)> {
            (0..13)
                .map(|i| {
                    let v = if i == 12 { last } else { 1.0 / 3.0 };
                    (
                        format!("geometry.constriction_length_{i}"),
                        toml::Value::Float(v),
                    )
                })
                .collect()
        };
        let (a, b) = (
            dir_name(1, 4, None, &long(0.5)),
            dir_name(1, 4, None, &long(0.6)),
        );
        assert!(
            a.len() == MAX_DIR_NAME && b.len() == MAX_DIR_NAME,
            "{}",
            a.len()
        );
        assert!(a.starts_with("0001-geometry.constriction_length_0=0.333333_"));
        assert_ne!(a, b);
        assert_eq!(a[..MAX_DIR_NAME - 17], b[..MAX_DIR_NAME - 17]);
        // The hash is FNV-1a (stable): its published value for "a".
        assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    }
}
