//! The table itself: one row per grid point `(a/W, Ca)` with the observables (steady, or at the
//! throat: [`super::spec::Measure`]) in units of the duct side `W` and the mean velocity `U`
//! (in the straight part), read from the finished runs of the table's sweep; written as `table.csv` (the rows) and `table.json` (the metadata: geometry, law,
//! `Cb`, fidelity, code version, units, definitions), and read back from a table directory.
//!
//! Scaling from a run (lengths in capsule radii, `W = 1/(a/W)` radii): `area_over_w2 =
//! A (a/W)^2`, `perimeter_over_w = P (a/W)`, `v_cap_over_u = V_cap` (`U = 1`).

use std::path::{Path, PathBuf};

use serde_json::json;

use super::spec::{LutSpec, Measure};
use crate::error::DriverError;
use crate::output::write_atomic;
use crate::summary::Summary;
use crate::sweep::{Plan, ProgramInfo};

/// File of the rows.
pub const TABLE_CSV: &str = "table.csv";
/// File of the metadata.
pub const TABLE_JSON: &str = "table.json";

/// The columns of `table.csv`, in order, with their meaning (also in `table.json`).
pub const COLUMNS: [(&str, &str); 13] = [
    ("a_over_w", "capsule radius a over duct side W (table axis)"),
    ("ca", "capillary number Ca = mu U / Gs (table axis)"),
    (
        "area_over_w2",
        "area of the convex hull of the projected contour (x-y plane), over W^2",
    ),
    (
        "deform",
        "1 - circularity, circularity = 2 sqrt(pi A) / P of that convex hull",
    ),
    (
        "perimeter_over_w",
        "perimeter P of that convex hull, over W",
    ),
    ("circularity", "2 sqrt(pi A) / P"),
    (
        "length_over_w",
        "extent of the projection along the flow (x), over W",
    ),
    (
        "height_over_w",
        "extent of the projection across the flow (y), over W",
    ),
    (
        "v_cap_over_u",
        "capsule velocity (volume centroid) over the mean velocity U of the straight part",
    ),
    ("area_ratio_ref", "membrane surface area over 4 pi a^2"),
    ("t_steady", "end of the hold (units a/U)"),
    (
        "converged",
        "true: the steady criterion was met (false: protocol.hold_max_time ran out)",
    ),
    ("dir", "the run directory, relative to the table's runs/"),
];

/// The scale of the deformation in a table's interpolant ([`Table::deform_scale`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DeformScale {
    /// `deform` itself.
    Linear,
    /// `ln(deform)`.
    Log,
}

impl DeformScale {
    /// A deformation on this scale (`NaN` for `deform <= 0` on the log scale).
    pub fn to_interp(self, deform: f64) -> f64 {
        match self {
            DeformScale::Linear => deform,
            DeformScale::Log if deform > 0.0 => deform.ln(),
            DeformScale::Log => f64::NAN,
        }
    }

    /// Back from this scale to the deformation.
    pub fn from_interp(self, v: f64) -> f64 {
        match self {
            DeformScale::Linear => v,
            DeformScale::Log => v.exp(),
        }
    }

    /// A standard deviation `sd` of the deformation at `deform`, on this scale (first order).
    pub fn sd_to_interp(self, deform: f64, sd: f64) -> f64 {
        match self {
            DeformScale::Linear => sd,
            DeformScale::Log => sd / deform,
        }
    }
}

/// One grid point.
#[derive(Clone, Debug, PartialEq)]
pub struct TableRow {
    /// `a/W`.
    pub a_over_w: f64,
    /// `Ca`.
    pub ca: f64,
    /// `A / W^2`.
    pub area_over_w2: f64,
    /// `1 - 2 sqrt(pi A)/P`.
    pub deform: f64,
    /// `P / W`.
    pub perimeter_over_w: f64,
    /// `2 sqrt(pi A)/P`.
    pub circularity: f64,
    /// Extent along `x` over `W`.
    pub length_over_w: f64,
    /// Extent along `y` over `W`.
    pub height_over_w: f64,
    /// `V_cap / U`.
    pub v_cap_over_u: f64,
    /// Membrane area over `4 pi a^2`.
    pub area_ratio_ref: f64,
    /// End of the hold.
    pub t_steady: f64,
    /// Whether the steady criterion was met.
    pub converged: bool,
    /// Run directory (relative to `runs/`).
    pub dir: String,
}

/// A table: rows in grid order (`a/W` outer, `Ca` inner) and metadata.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    /// The `a/W` axis.
    pub a_over_w: Vec<f64>,
    /// The `Ca` axis.
    pub ca: Vec<f64>,
    /// `a_over_w.len() * ca.len()` rows, `a/W` outer.
    pub rows: Vec<TableRow>,
    /// The metadata (`table.json`).
    pub meta: serde_json::Value,
}

fn bad(path: &Path, reason: impl Into<String>) -> DriverError {
    DriverError::Lut {
        path: path.to_path_buf(),
        reason: reason.into(),
    }
}

/// Shortest round-trip text of a float.
fn f(v: f64) -> String {
    if v.is_finite() {
        format!("{v:?}")
    } else {
        "NaN".into()
    }
}

/// The text of the definitions and units (also in docs/lut.md).
pub fn definitions(measure: Measure) -> serde_json::Value {
    let when = match measure {
        Measure::Steady => {
            "steady: the shape at the end of the hold (the co-moving steady state of the free \
             capsule in the straight duct)"
        }
        Measure::Throat => {
            "throat: the shape and velocity as the capsule's volume centroid crosses the \
             constriction's centre x_c = 0, after a hold to the steady state upstream and the \
             release (docs/model.md, Run protocol); the projected contour, v_cap_over_u and \
             area_ratio_ref are at the crossing; a_over_w, t_steady and converged refer to \
             the hold"
        }
    };
    json!({
        "measure": when,
        "contour": "the outline of the projection of the membrane on the x-y plane (x the flow \
                    direction, y a transverse axis; the camera looks along z), as an RT-DC \
                    camera sees it; area and perimeter are those of its convex hull, as dclab's \
                    area_um and deform",
        "deform": "1 - circularity, circularity = 2 sqrt(pi A) / P (A, P of the convex hull)",
        "ca": "Ca = mu U / Gs, Gs the membrane's surface shear modulus (not Es = 3 Gs)",
        "a_over_w": "radius a of the initial spherical capsule over the duct side W",
    })
}

/// The geometry block of `table.json`: a straight duct's length in radii at the first point,
/// or a constriction's shape in units of the side `W` (the same at every point).
fn geometry_meta(measure: Measure, g: &crate::scene::GeometryConfig) -> serde_json::Value {
    match measure {
        Measure::Steady => json!({
            "kind": "straight square duct, side W = 1/(a/W) capsule radii",
            "length": g.length,
            "spanwise": "walls",
        }),
        Measure::Throat => {
            let w = g.height;
            json!({
                "kind": "square duct of side W with a constriction centred at x = 0; lengths \
                         over W, the same at every point (the geometry scales with W)",
                "shape": g.kind,
                "length_over_w": g.length / w,
                "constriction_length_over_w": g.constriction_length / w,
                "gap_over_w": g.gap / w,
                "yb_over_w": g.yb / w,
                "exponent": g.exponent,
                "corner_radius_over_w": g.corner_radius / w,
                "spanwise": "walls",
            })
        }
    }
}

impl Table {
    /// Reads the finished runs of the table's sweep (`plan`, points in table order).
    ///
    /// # Errors
    /// [`DriverError::Lut`] naming the points that have not finished (or lack the steady
    /// state), with nothing written.
    pub fn from_runs(spec: &LutSpec, plan: &Plan) -> Result<Table, DriverError> {
        let pts = spec.points();
        if pts.len() != plan.points.len() {
            return Err(bad(&plan.dir, "the sweep does not match the table's grid"));
        }
        let mut rows = Vec::with_capacity(pts.len());
        let mut missing = Vec::new();
        for ((s, ca), p) in pts.iter().zip(&plan.points) {
            let file = plan.dir.join(&p.dir).join("summary.json");
            let summary: Option<Summary> = std::fs::read_to_string(&file)
                .ok()
                .and_then(|t| serde_json::from_str(&t).ok());
            let done = summary.as_ref().filter(|s| s.finished);
            let st = done.and_then(|s| s.steady.as_ref());
            // The projected contour and the capsule velocity of what is measured.
            let measured = match spec.measure {
                Measure::Steady => {
                    st.and_then(|st| st.projected.map(|pc| (st, pc, st.v_cap, st.area_ratio_ref)))
                }
                Measure::Throat => st.and_then(|st| {
                    done?
                        .at_sections
                        .iter()
                        .find(|a| a.x == 0.0)
                        .map(|a| (st, a.projected, a.row.v_cap, a.row.area_ratio_ref))
                }),
            };
            let Some((st, pc, v_cap, area_ratio_ref)) = measured else {
                missing.push(p.dir.clone());
                continue;
            };
            rows.push(TableRow {
                a_over_w: *s,
                ca: *ca,
                area_over_w2: pc.area * s * s,
                deform: pc.deform,
                perimeter_over_w: pc.perimeter * s,
                circularity: pc.circularity,
                length_over_w: pc.length_x * s,
                height_over_w: pc.height_y * s,
                v_cap_over_u: v_cap,
                area_ratio_ref,
                t_steady: st.t_steady,
                converged: st.converged,
                dir: p.dir.clone(),
            });
        }
        if !missing.is_empty() {
            return Err(bad(
                &plan.dir,
                format!(
                    "{} of {} points have no finished run with a {} projected contour \
                     (run `capsule-constriction lut` again, or wait for the Slurm tasks): {}",
                    missing.len(),
                    pts.len(),
                    spec.measure.name(),
                    missing.join(", ")
                ),
            ));
        }
        let first = &plan.points[0].resolved;
        let meta = json!({
            "format": "capsule-constriction lookup table",
            "version": 1,
            "name": spec.name,
            "table_file": spec.path.display().to_string(),
            "program": ProgramInfo::this(),
            "created": crate::sweep::utc_iso(std::time::SystemTime::now()),
            "measure": spec.measure.name(),
            "base_scene": spec.scene,
            "geometry": geometry_meta(spec.measure, &first.geometry),
            "membrane": {
                "law": first.membrane.law,
                "skalak_c": first.membrane.skalak_c,
                "cb": first.membrane.cb,
                "bending": first.membrane.bending,
                "reference_radius": first.membrane.reference_radius,
            },
            "fidelity": first.fidelity.name(),
            "scale_grid": spec.scale_grid,
            "first_point_scene": first,
            "axes": { "a_over_w": spec.a_over_w, "ca": spec.ca },
            "units": {
                "lengths": "duct side W (area_over_w2: W^2)",
                "velocities": "mean velocity U",
                "times": "a / U",
                "ca": "mu U / Gs; physical Gs = eta U / Ca [N/m] with U = Q / W^2",
            },
            "definitions": definitions(spec.measure),
            "columns": COLUMNS.iter().map(|(k, v)| json!({"name": k, "meaning": v})).collect::<Vec<_>>(),
            "dclab": spec.dclab.as_ref().map(|d| json!({
                "channel_width_um": d.channel_width_um,
                "flow_rate_uls": d.flow_rate_uls,
                "viscosity_mpas": d.viscosity_mpas,
                "thickness_um": d.thickness_um,
                "identifier": d.identifier,
            })),
        });
        Ok(Table {
            a_over_w: spec.a_over_w.clone(),
            ca: spec.ca.clone(),
            rows,
            meta,
        })
    }

    /// The CSV text of the rows.
    pub fn csv_text(&self) -> String {
        let mut s = COLUMNS.map(|c| c.0).join(",");
        s.push('\n');
        for r in &self.rows {
            let vals = [
                f(r.a_over_w),
                f(r.ca),
                f(r.area_over_w2),
                f(r.deform),
                f(r.perimeter_over_w),
                f(r.circularity),
                f(r.length_over_w),
                f(r.height_over_w),
                f(r.v_cap_over_u),
                f(r.area_ratio_ref),
                f(r.t_steady),
                r.converged.to_string(),
                r.dir.clone(),
            ];
            s += &vals.join(",");
            s.push('\n');
        }
        s
    }

    /// Writes `DIR/table.csv` and `DIR/table.json`; returns their paths.
    pub fn write(&self, dir: &Path) -> Result<[PathBuf; 2], DriverError> {
        std::fs::create_dir_all(dir).map_err(|e| DriverError::io(dir, e))?;
        let (c, j) = (dir.join(TABLE_CSV), dir.join(TABLE_JSON));
        write_atomic(&c, self.csv_text().as_bytes())?;
        let text = serde_json::to_string_pretty(&self.meta).unwrap_or_default();
        write_atomic(&j, text.as_bytes())?;
        Ok([c, j])
    }

    /// Reads a table directory (`table.csv`, `table.json`), checking that the rows form the
    /// grid of the metadata's axes in order.
    pub fn read(dir: &Path) -> Result<Table, DriverError> {
        let (c, j) = (dir.join(TABLE_CSV), dir.join(TABLE_JSON));
        let meta_text = std::fs::read_to_string(&j).map_err(|e| DriverError::io(&j, e))?;
        let meta: serde_json::Value = serde_json::from_str(&meta_text)
            .map_err(|e| bad(&j, format!("not valid JSON: {e}")))?;
        let axis = |k: &str| -> Result<Vec<f64>, DriverError> {
            meta["axes"][k]
                .as_array()
                .and_then(|a| a.iter().map(|v| v.as_f64()).collect::<Option<Vec<_>>>())
                .filter(|a| a.len() >= 2)
                .ok_or_else(|| {
                    bad(
                        &j,
                        format!("`axes.{k}` is not a list of at least 2 numbers"),
                    )
                })
        };
        let (a_over_w, ca) = (axis("a_over_w")?, axis("ca")?);
        let text = std::fs::read_to_string(&c).map_err(|e| DriverError::io(&c, e))?;
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
        let want: Vec<&str> = COLUMNS.iter().map(|c| c.0).collect();
        if header != want {
            return Err(bad(
                &c,
                format!(
                    "header is `{}`, expected `{}`",
                    header.join(","),
                    want.join(",")
                ),
            ));
        }
        let mut rows = Vec::new();
        for (n, line) in lines.enumerate() {
            let v: Vec<&str> = line.split(',').collect();
            if v.len() != want.len() {
                return Err(bad(
                    &c,
                    format!(
                        "line {}: {} fields, expected {}",
                        n + 2,
                        v.len(),
                        want.len()
                    ),
                ));
            }
            let num = |k: usize| -> Result<f64, DriverError> {
                v[k].parse::<f64>().map_err(|_| {
                    bad(
                        &c,
                        format!(
                            "line {}, column `{}`: `{}` is not a number",
                            n + 2,
                            want[k],
                            v[k]
                        ),
                    )
                })
            };
            rows.push(TableRow {
                a_over_w: num(0)?,
                ca: num(1)?,
                area_over_w2: num(2)?,
                deform: num(3)?,
                perimeter_over_w: num(4)?,
                circularity: num(5)?,
                length_over_w: num(6)?,
                height_over_w: num(7)?,
                v_cap_over_u: num(8)?,
                area_ratio_ref: num(9)?,
                t_steady: num(10)?,
                converged: v[11] == "true",
                dir: v[12].to_string(),
            });
        }
        if rows.len() != a_over_w.len() * ca.len() {
            return Err(bad(
                &c,
                format!(
                    "{} rows, expected {} x {} = {}",
                    rows.len(),
                    a_over_w.len(),
                    ca.len(),
                    a_over_w.len() * ca.len()
                ),
            ));
        }
        for (k, r) in rows.iter().enumerate() {
            let (s, cc) = (a_over_w[k / ca.len()], ca[k % ca.len()]);
            // The axes are written with the shortest round-trip text: equality is exact.
            if r.a_over_w != s || r.ca != cc {
                return Err(bad(
                    &c,
                    format!(
                        "line {}: (a_over_w, ca) = ({}, {}), expected ({s}, {cc}) of the grid",
                        k + 2,
                        r.a_over_w,
                        r.ca
                    ),
                ));
            }
        }
        Ok(Table {
            a_over_w,
            ca,
            rows,
            meta,
        })
    }

    /// How the deformation enters the interpolant: `ln(deform)` when every node's deformation
    /// is positive, else `deform` itself. At small `Ca` the deformation grows like a power of
    /// `Ca` (`~ Ca^2`), a straight line in `(ln Ca, ln deform)`, so the logarithm halves the
    /// interpolation error along `Ca` and keeps the interpolant positive where a cubic through
    /// the deformation itself dips below zero (measured: docs/results/lut/README.md).
    pub fn deform_scale(&self) -> DeformScale {
        if self
            .rows
            .iter()
            .all(|r| r.deform > 0.0 && r.deform.is_finite())
        {
            DeformScale::Log
        } else {
            DeformScale::Linear
        }
    }

    /// The interpolant of `(area_over_w2, deform)` over `(a/W, ln Ca)`, the deformation on the
    /// scale of [`Table::deform_scale`].
    pub fn interpolant(&self) -> super::interp::Interpolant {
        self.interpolant_of(Observables::AreaDeform)
    }

    /// The scale of the second observable of `obs` in its interpolant: the deformation's
    /// ([`Table::deform_scale`]), the velocity's linear.
    pub fn second_scale(&self, obs: Observables) -> DeformScale {
        match obs {
            Observables::AreaDeform => self.deform_scale(),
            Observables::PerimeterVelocity => DeformScale::Linear,
        }
    }

    /// The interpolant of the pair `obs` in table units over `(a/W, ln Ca)`, the second
    /// observable on the scale of [`Table::second_scale`].
    pub fn interpolant_of(&self, obs: Observables) -> super::interp::Interpolant {
        let scale = self.second_scale(obs);
        let (f, g): (Vec<f64>, Vec<f64>) = self
            .rows
            .iter()
            .map(|r| {
                let [a, b] = obs.table_values(r);
                (a, scale.to_interp(b))
            })
            .unzip();
        super::interp::Interpolant {
            s: self.a_over_w.clone(),
            l: self.ca.iter().map(|c| c.ln()).collect(),
            f,
            g,
        }
    }
}

/// The pair of observables an inversion reads (`invert --observables`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Observables {
    /// RT-DC's pair: the projected contour's area `area_um` \[um^2\] and `deform`; in table
    /// units `area_over_w2` and `deform`.
    AreaDeform,
    /// The study's throat pair: the projected contour's perimeter `perimeter_um` \[um\] and the
    /// capsule velocity `velocity_m_s` \[m/s\]; in table units `perimeter_over_w` and
    /// `v_cap_over_u`.
    PerimeterVelocity,
}

impl Observables {
    /// Every pair, in the order `invert --observables` lists them.
    pub const ALL: [Observables; 2] = [Observables::AreaDeform, Observables::PerimeterVelocity];

    /// The name of `--observables`.
    pub fn name(self) -> &'static str {
        match self {
            Observables::AreaDeform => "area-deform",
            Observables::PerimeterVelocity => "perimeter-velocity",
        }
    }

    /// The events' column names, in order.
    pub fn columns(self) -> [&'static str; 2] {
        match self {
            Observables::AreaDeform => ["area_um", "deform"],
            Observables::PerimeterVelocity => ["perimeter_um", "velocity_m_s"],
        }
    }

    /// The axis labels of the figure, in order.
    pub fn labels(self) -> [&'static str; 2] {
        match self {
            Observables::AreaDeform => ["area [um^2]", "deformation"],
            Observables::PerimeterVelocity => ["perimeter [um]", "velocity [m/s]"],
        }
    }

    /// The pair at a table row, in table units.
    pub fn table_values(self, r: &TableRow) -> [f64; 2] {
        match self {
            Observables::AreaDeform => [r.area_over_w2, r.deform],
            Observables::PerimeterVelocity => [r.perimeter_over_w, r.v_cap_over_u],
        }
    }

    /// The factors from table units to the events' units at channel width `w` \[um\] and mean
    /// velocity `u` \[m/s\]: `W^2` and 1, or `W` and `U`.
    pub fn to_physical(self, w: f64, u: f64) -> [f64; 2] {
        match self {
            Observables::AreaDeform => [w * w, 1.0],
            Observables::PerimeterVelocity => [w, u],
        }
    }
}
