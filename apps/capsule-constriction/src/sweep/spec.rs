//! The sweep file (docs/sweeps.md): a base scene, a fidelity, fixed overrides, the axes to vary
//! and an optional explicit list of runs; and its expansion into points (the Cartesian product
//! of the axes, then the explicit runs).

use std::path::{Path, PathBuf};

use crate::error::DriverError;
use crate::scene::SceneFile;

/// Spacing of a range axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Spacing {
    /// `v_i = from + (to - from) i / (steps - 1)`.
    Linear,
    /// `v_i = from (to / from)^(i / (steps - 1))` (`from`, `to` of one sign, non-zero).
    Log,
}

/// One varied scene key and its values, in order.
#[derive(Clone, Debug, PartialEq)]
pub struct Axis {
    /// Dotted scene key (`flow.ca`).
    pub key: String,
    /// Its values (TOML scalars).
    pub values: Vec<toml::Value>,
}

/// A parsed sweep file.
#[derive(Clone, Debug, PartialEq)]
pub struct SweepSpec {
    /// Name of the sweep (the `name` key, else the file stem): the default output directory.
    pub name: String,
    /// The sweep file (for messages and the manifest).
    pub path: PathBuf,
    /// Base scenes: preset names, or scene files as absolute paths (written relative to the
    /// sweep file). More than one makes the scene an axis (the outermost).
    pub scenes: Vec<String>,
    /// Fidelity preset for every point (`--fidelity` of `run`), if given.
    pub fidelity: Option<String>,
    /// Overrides applied to every point, before the point's own (`key=value`).
    pub set: Vec<String>,
    /// The axes of the grid, outermost first (sorted by key; the scene axis, if any, is not
    /// among them).
    pub axes: Vec<Axis>,
    /// Explicit runs after the grid (`[[runs]]`).
    pub runs: Vec<ExplicitRun>,
}

/// One explicit run of `[[runs]]`.
#[derive(Clone, Debug, PartialEq)]
pub struct ExplicitRun {
    /// Its base scene (`scene = ..` in the entry); `None`: the first base scene.
    pub scene: Option<String>,
    /// Its `(key, value)` pairs.
    pub set: Vec<(String, toml::Value)>,
}

/// One point before it is resolved: which scene, which overrides.
#[derive(Clone, Debug, PartialEq)]
pub struct RawPoint {
    /// Base scene (preset name or absolute path).
    pub scene: String,
    /// The point's own varied `(key, value)` pairs, in axis order.
    pub varied: Vec<(String, toml::Value)>,
}

fn bad(path: &Path, reason: impl Into<String>) -> DriverError {
    DriverError::Sweep {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// Flattens a table of dotted keys (`flow.ca = ..` or `"flow.ca" = ..`) into `(key, leaf)`;
/// a table with a `from` key is a leaf (a range).
fn flatten_leaves(prefix: &str, t: &toml::Table, out: &mut Vec<(String, toml::Value)>) {
    for (k, v) in t {
        let key = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        match v {
            toml::Value::Table(sub) if !sub.contains_key("from") => flatten_leaves(&key, sub, out),
            other => out.push((key, other.clone())),
        }
    }
}

fn is_scalar(v: &toml::Value) -> bool {
    !matches!(v, toml::Value::Array(_) | toml::Value::Table(_))
}

fn as_f64(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// The values of a range `{ from, to, steps, spacing }`. Integer `from` and `to` with linear
/// spacing whose steps land on integers give integers (for integer keys such as
/// `resolution.sh_degree`); everything else gives floats. The end points are exact.
pub fn range_values(
    from: f64,
    to: f64,
    steps: usize,
    spacing: Spacing,
) -> Result<Vec<f64>, String> {
    if steps == 0 {
        return Err("steps must be >= 1".into());
    }
    if !(from.is_finite() && to.is_finite()) {
        return Err("from and to must be finite".into());
    }
    if steps == 1 {
        return Ok(vec![from]);
    }
    if spacing == Spacing::Log && from * to <= 0.0 {
        return Err(format!(
            "log spacing needs from and to non-zero and of one sign (got {from}, {to})"
        ));
    }
    let m = (steps - 1) as f64;
    Ok((0..steps)
        .map(|i| {
            if i == 0 {
                return from;
            }
            if i == steps - 1 {
                return to;
            }
            let s = i as f64 / m;
            match spacing {
                Spacing::Linear => from + (to - from) * s,
                Spacing::Log => {
                    from.signum() * (from.abs().ln() * (1.0 - s) + to.abs().ln() * s).exp()
                }
            }
        })
        .collect())
}

/// The parts `(from, to, steps, spacing)` of a range table `{ from, to, steps, spacing }` named
/// `what` (`vary.flow.ca`, `axes.ca`); the error is the reason, naming `what`.
pub(crate) fn range_parts(
    t: &toml::Table,
    what: &str,
) -> Result<(f64, f64, usize, Spacing), String> {
    if let Some(k) = t
        .keys()
        .find(|k| !["from", "to", "steps", "spacing"].contains(&k.as_str()))
    {
        return Err(format!(
            "{what}: unknown range key `{k}` (a range is {{ from, to, steps, spacing = \"linear\" \
             | \"log\" }})"
        ));
    }
    let num = |name: &str| {
        t.get(name)
            .and_then(as_f64)
            .ok_or_else(|| format!("{what}: range needs a number `{name}`"))
    };
    let steps = match t.get("steps") {
        Some(toml::Value::Integer(n)) if *n >= 1 => *n as usize,
        _ => return Err(format!("{what}: range needs an integer `steps` >= 1")),
    };
    let spacing = match t.get("spacing") {
        None => Spacing::Linear,
        Some(toml::Value::String(s)) if s == "linear" => Spacing::Linear,
        Some(toml::Value::String(s)) if s == "log" => Spacing::Log,
        Some(other) => {
            return Err(format!(
                "{what}: spacing {other} (allowed: \"linear\", \"log\")"
            ));
        }
    };
    Ok((num("from")?, num("to")?, steps, spacing))
}

fn axis_values(path: &Path, key: &str, v: &toml::Value) -> Result<Vec<toml::Value>, DriverError> {
    match v {
        toml::Value::Array(list) => {
            if list.is_empty() {
                return Err(bad(path, format!("vary.{key}: the list is empty")));
            }
            if let Some(x) = list.iter().find(|x| !is_scalar(x)) {
                return Err(bad(
                    path,
                    format!("vary.{key}: {x} is not a single value (number, string or boolean)"),
                ));
            }
            Ok(list.clone())
        }
        toml::Value::Table(t) => {
            let (from, to, steps, spacing) =
                range_parts(t, &format!("vary.{key}")).map_err(|e| bad(path, e))?;
            let vals = range_values(from, to, steps, spacing)
                .map_err(|e| bad(path, format!("vary.{key}: {e}")))?;
            let (from_v, to_v) = (&t["from"], &t["to"]);
            let ints = matches!(
                (from_v, to_v, spacing),
                (
                    toml::Value::Integer(_),
                    toml::Value::Integer(_),
                    Spacing::Linear
                )
            ) && vals.iter().all(|x| x.fract() == 0.0);
            Ok(vals
                .into_iter()
                .map(|x| {
                    if ints {
                        toml::Value::Integer(x as i64)
                    } else {
                        toml::Value::Float(x)
                    }
                })
                .collect())
        }
        other => Err(bad(
            path,
            format!("vary.{key}: {other} is neither a list nor a range {{ from, to, steps }}"),
        )),
    }
}

/// A scene argument of the sweep file: a preset name as is, else a path relative to the sweep
/// file's directory, made absolute.
fn scene_arg(path: &Path, s: &str) -> String {
    if SceneFile::preset(s).is_some() {
        return s.to_string();
    }
    let p = Path::new(s);
    let full = if p.is_absolute() {
        p.to_path_buf()
    } else {
        path.parent().unwrap_or(Path::new(".")).join(p)
    };
    std::path::absolute(&full)
        .unwrap_or(full)
        .display()
        .to_string()
}

impl SweepSpec {
    /// Reads and parses a sweep file.
    pub fn read(path: &Path) -> Result<SweepSpec, DriverError> {
        let text = std::fs::read_to_string(path).map_err(|e| DriverError::io(path, e))?;
        Self::parse(path, &text)
    }

    /// Parses sweep-file text; `path` names it and anchors relative scene paths.
    pub fn parse(path: &Path, text: &str) -> Result<SweepSpec, DriverError> {
        let t: toml::Table = toml::from_str(text).map_err(|e| DriverError::Toml {
            source_name: path.display().to_string(),
            message: e.to_string(),
        })?;
        const KNOWN: [&str; 7] = ["name", "scene", "scenes", "fidelity", "set", "vary", "runs"];
        for k in t.keys() {
            if !KNOWN.contains(&k.as_str()) {
                return Err(bad(
                    path,
                    format!("unknown key `{k}` (known: {})", KNOWN.join(", ")),
                ));
            }
        }
        let string = |k: &str| -> Result<Option<String>, DriverError> {
            match t.get(k) {
                None => Ok(None),
                Some(toml::Value::String(s)) => Ok(Some(s.clone())),
                Some(other) => Err(bad(path, format!("`{k}` must be a string, got {other}"))),
            }
        };
        let name = string("name")?.unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "sweep".into())
        });
        let mut scenes: Vec<String> = match (string("scene")?, t.get("scenes")) {
            (Some(_), Some(_)) => {
                return Err(bad(path, "give either `scene` or `scenes`, not both"));
            }
            (Some(s), None) => vec![s],
            (None, Some(toml::Value::Array(list))) if !list.is_empty() => list
                .iter()
                .map(|v| match v {
                    toml::Value::String(s) => Ok(s.clone()),
                    other => Err(bad(path, format!("`scenes`: {other} is not a string"))),
                })
                .collect::<Result<_, _>>()?,
            (None, Some(_)) => {
                return Err(bad(
                    path,
                    "`scenes` must be a non-empty list of scene presets or files",
                ));
            }
            (None, None) => vec!["S4".into()],
        };
        for s in &mut scenes {
            *s = scene_arg(path, s);
        }
        let fidelity = string("fidelity")?;
        let table = |k: &str| -> Result<toml::Table, DriverError> {
            match t.get(k) {
                None => Ok(toml::Table::new()),
                Some(toml::Value::Table(x)) => Ok(x.clone()),
                Some(other) => Err(bad(path, format!("`{k}` must be a table, got {other}"))),
            }
        };
        let mut set_leaves = Vec::new();
        flatten_leaves("", &table("set")?, &mut set_leaves);
        let mut set = Vec::new();
        for (k, v) in set_leaves {
            // A fixed override may be a list of numbers (`output.sections`); an axis may not.
            let numbers = matches!(&v, toml::Value::Array(l)
                if l.iter().all(|x| matches!(x, toml::Value::Float(_) | toml::Value::Integer(_))));
            if !(is_scalar(&v) || numbers) {
                return Err(bad(
                    path,
                    format!("set.{k}: {v} is not a single value or a list of numbers"),
                ));
            }
            set.push(format!("{k}={v}"));
        }
        let mut vary = Vec::new();
        flatten_leaves("", &table("vary")?, &mut vary);
        let axes = vary
            .iter()
            .map(|(k, v)| {
                Ok(Axis {
                    key: k.clone(),
                    values: axis_values(path, k, v)?,
                })
            })
            .collect::<Result<Vec<_>, DriverError>>()?;
        let mut runs = Vec::new();
        match t.get("runs") {
            None => {}
            Some(toml::Value::Array(list)) => {
                for (i, r) in list.iter().enumerate() {
                    let toml::Value::Table(rt) = r else {
                        return Err(bad(path, format!("runs[{i}] is not a table")));
                    };
                    let mut rt = rt.clone();
                    let scene = match rt.remove("scene") {
                        None => None,
                        Some(toml::Value::String(s)) => Some(scene_arg(path, &s)),
                        Some(other) => {
                            return Err(bad(
                                path,
                                format!("runs[{i}].scene: {other} is not a string"),
                            ));
                        }
                    };
                    let mut leaves = Vec::new();
                    flatten_leaves("", &rt, &mut leaves);
                    if let Some((k, v)) = leaves.iter().find(|(_, v)| !is_scalar(v)) {
                        return Err(bad(
                            path,
                            format!("runs[{i}].{k}: {v} is not a single value"),
                        ));
                    }
                    runs.push(ExplicitRun { scene, set: leaves });
                }
            }
            Some(_) => return Err(bad(path, "`runs` must be an array of tables ([[runs]])")),
        }
        Ok(SweepSpec {
            name,
            path: std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf()),
            scenes,
            fidelity,
            set,
            axes,
            runs,
        })
    }

    /// Whether the scene is an axis (more than one base scene).
    pub fn scene_axis(&self) -> bool {
        self.scenes.len() > 1
    }

    /// The varied keys in column order: `scene` (when it is an axis or an explicit run names
    /// one), the axes, then keys that only explicit runs set.
    pub fn varied_keys(&self) -> Vec<String> {
        let mut keys = Vec::new();
        if self.scene_axis() || self.runs.iter().any(|r| r.scene.is_some()) {
            keys.push("scene".to_string());
        }
        for a in &self.axes {
            keys.push(a.key.clone());
        }
        for r in &self.runs {
            for (k, _) in &r.set {
                if !keys.contains(k) {
                    keys.push(k.clone());
                }
            }
        }
        keys
    }

    /// Every point: the Cartesian product scenes x axis 1 x axis 2 x ... (the last axis varies
    /// fastest), then the explicit runs in file order. Without axes the grid is one point per
    /// scene, unless explicit runs are given (then the grid is empty).
    pub fn points(&self) -> Vec<RawPoint> {
        let mut out = Vec::new();
        if !self.axes.is_empty() || self.runs.is_empty() {
            let total: usize = self.axes.iter().map(|a| a.values.len()).product();
            for scene in &self.scenes {
                for n in 0..total {
                    // Mixed-radix digits of n, the last axis the fastest.
                    let mut rest = n;
                    let mut varied =
                        vec![(String::new(), toml::Value::Boolean(false)); self.axes.len()];
                    for (k, a) in self.axes.iter().enumerate().rev() {
                        let i = rest % a.values.len();
                        rest /= a.values.len();
                        varied[k] = (a.key.clone(), a.values[i].clone());
                    }
                    out.push(RawPoint {
                        scene: scene.clone(),
                        varied,
                    });
                }
            }
        }
        for r in &self.runs {
            out.push(RawPoint {
                scene: r.scene.clone().unwrap_or_else(|| self.scenes[0].clone()),
                varied: r.set.clone(),
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn odometer_covers_the_product_in_order() {
        let spec = SweepSpec::parse(
            Path::new("t.toml"),
            "scenes = [\"S4\", \"S6\"]\n[vary]\nflow.ca = [1, 2, 3]\nmembrane.cb = [0.0, 0.5]\n",
        )
        .unwrap();
        let pts = spec.points();
        assert_eq!(pts.len(), 2 * 3 * 2);
        // Sorted keys: flow.ca outer, membrane.cb inner.
        assert_eq!(pts[1].varied[1].1, toml::Value::Float(0.5));
        assert_eq!(pts[2].varied[0].1, toml::Value::Integer(2));
        assert_eq!(pts[6].scene, "S6");
    }

    #[test]
    fn a_fixed_override_may_be_a_list_of_numbers_an_axis_value_may_not() {
        let ok = "[set]\n\"output.sections\" = [0.0, 1.5]\n[vary]\nflow.ca = [0.1, 0.2]\n";
        let spec = SweepSpec::parse(Path::new("t.toml"), ok).unwrap();
        assert_eq!(spec.set, ["output.sections=[0.0, 1.5]"]);
        for (text, want) in [
            (
                "[set]\n\"output.sections\" = [\"a\"]\n",
                "set.output.sections",
            ),
            (
                "[vary]\n\"output.sections\" = [[0.0], [1.0]]\n",
                "vary.output.sections",
            ),
        ] {
            let e = SweepSpec::parse(Path::new("t.toml"), text)
                .unwrap_err()
                .to_string();
            assert!(e.contains(want), "`{want}` not in {e}");
        }
    }
}
