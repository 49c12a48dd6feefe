//! The table file `LUT.toml` (docs/lut.md): a base scene (default the straight square `duct`),
//! what is measured (`measure`), the two axes `a_over_w` and `ca`, fixed scene overrides, and
//! the optional parameters of the dclab export; and its translation into a sweep (one explicit
//! run per grid point).
//!
//! In the runs the capsule radius is 1, so a point `(a/W, Ca)` is the base scene with the duct
//! side `W = 1 / (a/W)` and `flow.ca = Ca`; the mean velocity stays `U = 1`.
//!
//! - `measure = "steady"` (a straight square duct): `geometry.height = geometry.depth = W`;
//!   the steady shape at the end of the hold.
//! - `measure = "throat"` (a square duct with a constriction, `spanwise = "walls"`): the whole
//!   geometry is the base scene's scaled by `s = W / H_0` (`H_0` the base side): channel
//!   length, side, constriction length, gap, offset `yb`, corner radius, the capsule's start
//!   `capsule.x` and the end `protocol.x_end = l s / 4` (a quarter of the constriction past the
//!   throat: the table needs nothing after it); `output.sections = [0]` (a fixed override),
//!   and the capsule as it crosses `x_c = 0` is measured (`summary.json`'s `at_sections`).
//!
//! With `scale_grid = true` (default) the grid counts grow with `W` beyond the base scene's
//! side (across the section, `resolution.global_ny`, `global_nz`; for `throat` also
//! `global_nx` along the scaled length), so the mesh spacing relative to the capsule (and to the
//! smoothing width `1/alpha`) stays that of the base scene.

use std::path::{Path, PathBuf};

use crate::error::DriverError;
use crate::scene::flatten;
use crate::scene::{SceneFile, SceneSource, load_scene};
use crate::sweep::{SweepSpec, range_parts, range_values};

/// What the table records of each run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Measure {
    /// The end of the hold: the steady shape in the straight duct.
    Steady,
    /// The passage: the capsule as its centroid crosses the constriction's centre `x_c = 0`.
    Throat,
}

impl Measure {
    /// The name in the table file and `table.json`.
    pub fn name(self) -> &'static str {
        match self {
            Measure::Steady => "steady",
            Measure::Throat => "throat",
        }
    }
}

/// The geometry keys a `throat` table scales (with `geometry.height`, `geometry.depth`).
const THROAT_SCALED: [&str; 5] = [
    "geometry.length",
    "geometry.constriction_length",
    "geometry.gap",
    "geometry.yb",
    "geometry.corner_radius",
];

/// Physical parameters of the dclab export (`[dclab]`).
#[derive(Clone, Debug, PartialEq)]
pub struct DclabExport {
    /// Channel width `W` \[um\].
    pub channel_width_um: f64,
    /// Flow rate `Q` \[uL/s\].
    pub flow_rate_uls: f64,
    /// Viscosity `eta` of the medium \[mPa s\].
    pub viscosity_mpas: f64,
    /// Shell thickness `t` \[um\] of the conversion `E = 3 Gs / t`.
    pub thickness_um: f64,
    /// The LUT's identifier (`register_lut` uses it as the key).
    pub identifier: String,
}

/// A parsed, checked table file.
#[derive(Clone, Debug, PartialEq)]
pub struct LutSpec {
    /// Name (the `name` key, else the file stem): the default output directory `luts/<name>`.
    pub name: String,
    /// The table file (absolute).
    pub path: PathBuf,
    /// Base scene: a preset name, or a scene file as an absolute path.
    pub scene: String,
    /// Fidelity of every run, if given.
    pub fidelity: Option<String>,
    /// Fixed overrides of every run (`key=value`).
    pub set: Vec<String>,
    /// Capsule radius over duct side, increasing.
    pub a_over_w: Vec<f64>,
    /// Capillary numbers, increasing.
    pub ca: Vec<f64>,
    /// Whether the section's grid counts grow with `W`.
    pub scale_grid: bool,
    /// What is measured.
    pub measure: Measure,
    /// The dclab export, if asked for.
    pub dclab: Option<DclabExport>,
}

fn bad(path: &Path, reason: impl Into<String>) -> DriverError {
    DriverError::Lut {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

fn num(v: &toml::Value) -> Option<f64> {
    match v {
        toml::Value::Float(f) => Some(*f),
        toml::Value::Integer(i) => Some(*i as f64),
        _ => None,
    }
}

/// An axis: a list of numbers or a range `{ from, to, steps, spacing }` (as in a sweep file).
fn axis(path: &Path, key: &str, v: &toml::Value) -> Result<Vec<f64>, DriverError> {
    let vals = match v {
        toml::Value::Array(list) => list
            .iter()
            .map(|x| num(x).ok_or_else(|| bad(path, format!("axes.{key}: {x} is not a number"))))
            .collect::<Result<Vec<_>, _>>()?,
        toml::Value::Table(t) => {
            let (from, to, steps, spacing) =
                range_parts(t, &format!("axes.{key}")).map_err(|e| bad(path, e))?;
            range_values(from, to, steps, spacing)
                .map_err(|e| bad(path, format!("axes.{key}: {e}")))?
        }
        other => {
            return Err(bad(
                path,
                format!("axes.{key}: {other} is neither a list nor a range {{ from, to, steps }}"),
            ));
        }
    };
    if vals.len() < 2 {
        return Err(bad(
            path,
            format!("axes.{key}: at least 2 values are needed to interpolate"),
        ));
    }
    if vals
        .windows(2)
        .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
    {
        return Err(bad(
            path,
            format!("axes.{key}: the values must be strictly increasing (got {vals:?})"),
        ));
    }
    Ok(vals)
}

fn check_keys(
    path: &Path,
    table: &str,
    t: &toml::Table,
    known: &[&str],
) -> Result<(), DriverError> {
    for k in t.keys() {
        if !known.contains(&k.as_str()) {
            let name = if table.is_empty() {
                k.clone()
            } else {
                format!("{table}.{k}")
            };
            return Err(bad(
                path,
                format!("unknown key `{name}` (known: {})", known.join(", ")),
            ));
        }
    }
    Ok(())
}

/// Odd integer `>= x` (Chebyshev counts of the presets are odd).
fn odd_ceil(x: f64) -> u32 {
    let n = x.ceil() as u32;
    if n.is_multiple_of(2) { n + 1 } else { n }
}

impl LutSpec {
    /// Reads and checks a table file.
    pub fn read(path: &Path) -> Result<LutSpec, DriverError> {
        let text = std::fs::read_to_string(path).map_err(|e| DriverError::io(path, e))?;
        Self::parse(path, &text)
    }

    /// Parses table-file text; `path` names it and anchors a relative scene path.
    pub fn parse(path: &Path, text: &str) -> Result<LutSpec, DriverError> {
        let t: toml::Table = toml::from_str(text).map_err(|e| DriverError::Toml {
            source_name: path.display().to_string(),
            message: e.to_string(),
        })?;
        check_keys(
            path,
            "",
            &t,
            &[
                "name",
                "scene",
                "fidelity",
                "measure",
                "scale_grid",
                "axes",
                "set",
                "dclab",
            ],
        )?;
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
                .unwrap_or_else(|| "lut".into())
        });
        let scene = match string("scene")? {
            None => "duct".to_string(),
            Some(s) if SceneFile::preset(&s).is_some() => s,
            Some(s) => {
                let p = Path::new(&s);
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
        };
        let fidelity = string("fidelity")?;
        let measure = match string("measure")?.as_deref() {
            None | Some("steady") => Measure::Steady,
            Some("throat") => Measure::Throat,
            Some(other) => {
                return Err(bad(
                    path,
                    format!(
                        "measure = \"{other}\": allowed are \"steady\" (the end of the hold in \
                         a straight duct) and \"throat\" (the crossing of x_c = 0 in a duct \
                         with a constriction)"
                    ),
                ));
            }
        };
        let scale_grid = match t.get("scale_grid") {
            None => true,
            Some(toml::Value::Boolean(b)) => *b,
            Some(other) => {
                return Err(bad(
                    path,
                    format!("`scale_grid` must be true or false, got {other}"),
                ));
            }
        };
        let table = |k: &str| -> Result<toml::Table, DriverError> {
            match t.get(k) {
                None => Ok(toml::Table::new()),
                Some(toml::Value::Table(x)) => Ok(x.clone()),
                Some(other) => Err(bad(path, format!("`{k}` must be a table, got {other}"))),
            }
        };
        let axes = table("axes")?;
        check_keys(path, "axes", &axes, &["a_over_w", "ca"])?;
        let a_over_w = axis(
            path,
            "a_over_w",
            axes.get("a_over_w").ok_or_else(|| {
                bad(
                    path,
                    "missing `axes.a_over_w` (the capsule radius over the duct side)",
                )
            })?,
        )?;
        if let Some(v) = a_over_w.iter().find(|v| !(**v > 0.0 && **v < 0.5)) {
            return Err(bad(
                path,
                format!(
                    "axes.a_over_w: {v} is out of range (allowed: 0 < a/W < 0.5, the capsule must fit in the duct)"
                ),
            ));
        }
        let ca = axis(
            path,
            "ca",
            axes.get("ca")
                .ok_or_else(|| bad(path, "missing `axes.ca` (the capillary numbers)"))?,
        )?;
        if let Some(v) = ca.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
            return Err(bad(
                path,
                format!("axes.ca: {v} is out of range (allowed: Ca > 0)"),
            ));
        }
        let mut leaves = std::collections::BTreeMap::new();
        flatten("", &table("set")?, &mut leaves);
        let mut set = Vec::new();
        for (k, v) in leaves {
            if matches!(k.as_str(), "flow.ca" | "geometry.height" | "geometry.depth") {
                return Err(bad(
                    path,
                    format!("set.{k}: this key is set by the table's axes (a_over_w, ca)"),
                ));
            }
            let throat_key = THROAT_SCALED.contains(&k.as_str())
                || matches!(
                    k.as_str(),
                    "capsule.x" | "protocol.x_end" | "output.sections" | "resolution.global_nx"
                );
            if measure == Measure::Throat && throat_key {
                return Err(bad(
                    path,
                    format!(
                        "set.{k}: a throat table scales this key with the duct side W (set it \
                         in the base scene instead)"
                    ),
                ));
            }
            set.push(format!("{k}={v}"));
        }
        if measure == Measure::Throat {
            // The measured crossing (a list: a fixed override of every run, not a sweep axis).
            set.push("output.sections=[0.0]".into());
        }
        let dclab = match t.get("dclab") {
            None => None,
            Some(toml::Value::Table(d)) => {
                let keys = [
                    "channel_width_um",
                    "flow_rate_uls",
                    "viscosity_mpas",
                    "thickness_um",
                    "identifier",
                ];
                check_keys(path, "dclab", d, &keys)?;
                let pos = |k: &str| -> Result<f64, DriverError> {
                    let v = d
                        .get(k)
                        .ok_or_else(|| bad(path, format!("missing `dclab.{k}`")))?;
                    match num(v) {
                        Some(x) if x.is_finite() && x > 0.0 => Ok(x),
                        _ => Err(bad(
                            path,
                            format!(
                                "dclab.{k}: {v} is out of range (allowed: a finite number > 0)"
                            ),
                        )),
                    }
                };
                let identifier = match d.get("identifier") {
                    None => format!("shell-{name}"),
                    Some(toml::Value::String(s)) if !s.is_empty() => s.clone(),
                    Some(other) => {
                        return Err(bad(
                            path,
                            format!("dclab.identifier: {other} is not a non-empty string"),
                        ));
                    }
                };
                Some(DclabExport {
                    channel_width_um: pos("channel_width_um")?,
                    flow_rate_uls: pos("flow_rate_uls")?,
                    viscosity_mpas: pos("viscosity_mpas")?,
                    thickness_um: pos("thickness_um")?,
                    identifier,
                })
            }
            Some(other) => return Err(bad(path, format!("`dclab` must be a table, got {other}"))),
        };
        let spec = LutSpec {
            name,
            path: std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf()),
            scene,
            fidelity,
            set,
            a_over_w,
            ca,
            scale_grid,
            measure,
            dclab,
        };
        // The base scene must resolve with the fixed overrides and be a straight duct (steady)
        // or a duct with an analytic constriction (throat).
        let base = spec.base_scene()?;
        let g = &base.geometry;
        match measure {
            Measure::Steady if !(g.straight() && g.side_walls()) => {
                return Err(bad(
                    path,
                    format!(
                        "scene `{}` is not a straight square duct (geometry.kind = \"duct\"): \
                         a steady table needs one (a constriction: measure = \"throat\")",
                        spec.scene
                    ),
                ));
            }
            Measure::Throat
                if g.straight()
                    || !g.side_walls()
                    || g.kind == crate::scene::GeometryKind::Tabulated
                    || g.height != g.depth =>
            {
                return Err(bad(
                    path,
                    format!(
                        "scene `{}` is not a square duct with an analytic constriction \
                         (geometry.kind = \"constriction\" or \"step\", spanwise = \"walls\", \
                         depth = height): a throat table needs one, since the flow rate of the \
                         units is Q = U W^2",
                        spec.scene
                    ),
                ));
            }
            _ => {}
        }
        if measure == Measure::Throat && spec.dclab.is_some() {
            return Err(bad(
                path,
                "[dclab]: the dclab export is of steady tables only (dclab reads its tables as \
                 the shape in the straight measurement channel; a throat table's pair is \
                 inverted by `capsule-constriction invert --observables perimeter-velocity`)",
            ));
        }
        Ok(spec)
    }

    /// The base scene with the fixed overrides, resolved.
    pub fn base_scene(&self) -> Result<crate::scene::Scene, DriverError> {
        let source = SceneSource::from_arg(&self.scene)?;
        load_scene(&source, self.fidelity.as_deref(), &self.set)
    }

    /// Grid points `(a/W, Ca)` in table order: `a/W` outer, `Ca` inner (fastest).
    pub fn points(&self) -> Vec<(f64, f64)> {
        self.a_over_w
            .iter()
            .flat_map(|&s| self.ca.iter().map(move |&c| (s, c)))
            .collect()
    }

    /// The scene overrides of the point `(a/W, Ca)` (after the fixed ones): the duct side, the
    /// capillary number, for `throat` the rest of the scaled geometry and protocol, and, with
    /// `scale_grid`, the grid counts (module doc).
    pub fn point_overrides(
        &self,
        base: &crate::scene::Scene,
        a_over_w: f64,
        ca: f64,
    ) -> Vec<(String, toml::Value)> {
        let w = 1.0 / a_over_w;
        let mut out = vec![
            ("flow.ca".to_string(), toml::Value::Float(ca)),
            ("geometry.depth".to_string(), toml::Value::Float(w)),
            ("geometry.height".to_string(), toml::Value::Float(w)),
        ];
        let w0 = base.geometry.height;
        let s = w / w0;
        if self.measure == Measure::Throat {
            let g = &base.geometry;
            let scaled = [
                g.length,
                g.constriction_length,
                g.gap,
                g.yb,
                g.corner_radius,
            ];
            for (k, v) in THROAT_SCALED.iter().zip(scaled) {
                out.push((k.to_string(), toml::Value::Float(v * s)));
            }
            let f = |k: &str, v: f64| (k.to_string(), toml::Value::Float(v));
            out.push(f("capsule.x", base.capsule.x * s));
            out.push(f("protocol.x_end", 0.25 * g.constriction_length * s));
            if self.scale_grid && s > 1.0 {
                // Even: the Fourier count of a real transform.
                let nx = 2 * (0.5 * base.resolution.global_nx as f64 * s).ceil() as i64;
                out.push(("resolution.global_nx".into(), toml::Value::Integer(nx)));
            }
        }
        if self.scale_grid && w > w0 {
            let r = &base.resolution;
            let ny = odd_ceil(r.global_ny as f64 * w / w0).max(r.global_ny);
            let nz = odd_ceil(r.global_nz as f64 * w / w0).max(r.global_nz);
            out.push((
                "resolution.global_ny".into(),
                toml::Value::Integer(ny as i64),
            ));
            out.push((
                "resolution.global_nz".into(),
                toml::Value::Integer(nz as i64),
            ));
        }
        out
    }

    /// The sweep file of the table: the base scene, fidelity, `[set]`, and one `[[runs]]`
    /// entry per grid point in table order.
    pub fn sweep_text(&self) -> Result<String, DriverError> {
        let base = self.base_scene()?;
        let q = |s: &str| toml::Value::String(s.to_string()).to_string();
        let mut s = format!(
            "# Generated by `capsule-constriction lut` from {} (docs/lut.md).\nname = {}\nscene = {}\n",
            self.path.display(),
            q(&self.name),
            q(&self.scene)
        );
        if let Some(f) = &self.fidelity {
            s += &format!("fidelity = {}\n", q(f));
        }
        if !self.set.is_empty() {
            s += "\n[set]\n";
            for kv in &self.set {
                let (k, v) = kv.split_once('=').unwrap_or((kv, ""));
                s += &format!("{} = {v}\n", q(k));
            }
        }
        for (a, c) in self.points() {
            s += "\n[[runs]]\n";
            for (k, v) in self.point_overrides(&base, a, c) {
                s += &format!("{} = {v}\n", q(&k));
            }
        }
        Ok(s)
    }

    /// The sweep of the table, as the sweep machinery reads it from `sweep_file` (the text of
    /// [`LutSpec::sweep_text`], which the caller writes there).
    pub fn sweep_spec(&self, sweep_file: &Path) -> Result<SweepSpec, DriverError> {
        SweepSpec::parse(sweep_file, &self.sweep_text()?)
    }
}
