//! `invert`: per measured event `(area_um, deform)` (or the throat pair `(perimeter_um,
//! velocity_m_s)`, [`Observables`]) the capsule radius `a` \[um\] and the surface shear modulus
//! `Gs` \[N/m\], with an uncertainty, from a table at the measurement's channel width, flow rate
//! and viscosity (docs/lut.md, Inversion).
//!
//! The event's observables in table units, `(area_um / W^2, ln deform)` (or `(perimeter_um / W,
//! velocity / U)`), are inverted on the
//! bicubic interpolant of the table over `(a/W, ln Ca)` ([`super::interp`]; `deform` itself
//! instead of its logarithm on a table with a deformation `<= 0`,
//! [`Table::deform_scale`]); then
//! `a = (a/W) W` and `Gs = eta U / Ca`, `U = Q / W^2` ([`super::units`]). Uncertainty, relative
//! in `Gs` (equal to the absolute uncertainty of `ln Ca`, since `Gs` is proportional to `1/Ca`):
//!
//! - interpolation: the larger of `|ln Ca_cubic - ln Ca_linear|`, the difference of the
//!   inversions on the bicubic and the bilinear interpolants at the event, and the cell's
//!   discrepancy ([`Interpolant::cell_discrepancy`], the largest `|F_cubic - F_linear|` over the
//!   cell's centre and edge midpoints) carried to `(a/W, ln Ca)` through `|J^-1|`. Both
//!   estimate the bilinear error, so they bound the bicubic error of a resolved table from
//!   above; the pointwise difference alone can be small by accident (the bilinear error
//!   changes sign inside a cell), the cell's cannot;
//! - noise: the standard deviations `sigma_A` \[um^2\] and `sigma_D` given by the user,
//!   propagated through the inverse of the interpolant's Jacobian at the solution,
//!   `sigma_l^2 = (J^-1_{l,A} sigma_A / W^2)^2 + (J^-1_{l,D} sigma_D / D)^2` (independent
//!   errors; `sigma_D` without the `1/D` on the linear scale);
//! - total: the root sum of squares of the two.
//!
//! The radius gets the same two parts in `a/W`, times `W`. An event whose solution lies
//! outside the table's rectangle (or that has no preimage near it) is flagged
//! (`in_table = false`) and gets no values: nothing is extrapolated.

use std::path::{Path, PathBuf};

use super::interp::{Interpolant, Inversion, Order};
pub use super::table::Observables;
use super::table::Table;
use super::units::{Physical, young_modulus_kpa};
use crate::error::DriverError;
use crate::plot::{Mark, Panel, PanelFigure, Series, render};

/// One measured event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Event {
    /// The two observables in the units of the pair's columns ([`Observables::columns`]):
    /// area of the convex contour \[um^2\] and deformation `1 - circularity`, or perimeter of
    /// the convex contour \[um\] and velocity \[m/s\].
    pub values: [f64; 2],
}

impl Event {
    /// An event of RT-DC's pair: area \[um^2\] and deformation.
    pub fn area_deform(area_um: f64, deform: f64) -> Event {
        Event {
            values: [area_um, deform],
        }
    }
}

/// Options of the inversion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InvertOptions {
    /// Channel, flow and medium.
    pub physical: Physical,
    /// The pair of observables of the events.
    pub observables: Observables,
    /// Standard deviations of the two measured observables, in their columns' units (0: none).
    pub noise: [f64; 2],
    /// Shell thickness \[um\] for the column `emodulus_kpa = 3 Gs / t`, if given.
    pub thickness_um: Option<f64>,
}

/// Why an event has no values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flag {
    /// Inside the table.
    Inside,
    /// The preimage lies outside the table's `(a/W, Ca)` rectangle.
    Outside,
    /// No preimage near the table.
    NoPreimage,
}

/// The result of one event.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventResult {
    /// The event.
    pub event: Event,
    /// Where it fell.
    pub flag: Flag,
    /// `a/W` (NaN unless inside).
    pub a_over_w: f64,
    /// `Ca` (NaN unless inside).
    pub ca: f64,
    /// Radius \[um\].
    pub a_um: f64,
    /// `Gs` \[N/m\].
    pub gs_n_m: f64,
    /// Relative interpolation uncertainty of `Gs` (NaN: not estimated).
    pub gs_rel_interp: f64,
    /// Relative noise uncertainty of `Gs`.
    pub gs_rel_noise: f64,
    /// Root sum of squares of the two (NaN parts count as 0).
    pub gs_rel_total: f64,
    /// Uncertainty of the radius \[um\] (both parts).
    pub a_uncertainty_um: f64,
    /// `3 Gs / t` \[kPa\], when a thickness is given.
    pub emodulus_kpa: f64,
    /// How many of the table nodes the interpolation used at the solution did not reach the
    /// steady criterion (`converged = false`): their values are the shape at the hold's time
    /// limit, so the event's values are less certain than stated (a note in the output).
    pub unconverged_nodes: usize,
}

fn events_err(
    path: &Path,
    line: Option<usize>,
    column: Option<&str>,
    reason: impl Into<String>,
) -> DriverError {
    DriverError::Events {
        path: path.to_path_buf(),
        line,
        column: column.map(String::from),
        reason: reason.into(),
    }
}

/// Reads the events of a CSV file with a header naming the two columns of `obs` (`area_um`
/// and `deform`, or `perimeter_um` and `velocity_m_s`; other columns are ignored).
///
/// # Errors
/// [`DriverError::Events`] naming the missing column, or the line and column of a value that
/// is not a finite non-negative number (area, perimeter, velocity: positive).
pub fn read_events(path: &Path, obs: Observables) -> Result<Vec<Event>, DriverError> {
    let text = std::fs::read_to_string(path).map_err(|e| DriverError::io(path, e))?;
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let header = rdr
        .headers()
        .map_err(|e| events_err(path, Some(1), None, format!("unreadable header: {e}")))?
        .clone();
    let col = |name: &str| -> Result<usize, DriverError> {
        header.iter().position(|h| h == name).ok_or_else(|| {
            events_err(
                path,
                None,
                Some(name),
                format!(
                    "missing column (the header has: {})",
                    header.iter().collect::<Vec<_>>().join(", ")
                ),
            )
        })
    };
    let names = obs.columns();
    let (ia, id) = (col(names[0])?, col(names[1])?);
    // The deformation may be 0 (a sphere); a length or a velocity may not.
    let positive = [true, obs != Observables::AreaDeform];
    let mut out = Vec::new();
    for rec in rdr.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map(|p| p.line() as usize);
            events_err(path, line, None, e.to_string())
        })?;
        let line = rec.position().map(|p| p.line() as usize);
        let get = |i: usize, name: &str, positive: bool| -> Result<f64, DriverError> {
            let s = rec.get(i).unwrap_or("");
            let v: f64 = s.parse().map_err(|_| {
                events_err(path, line, Some(name), format!("`{s}` is not a number"))
            })?;
            let ok = v.is_finite() && if positive { v > 0.0 } else { v >= 0.0 };
            if !ok {
                let allowed = if positive {
                    "a finite number > 0"
                } else {
                    "a finite number >= 0"
                };
                return Err(events_err(
                    path,
                    line,
                    Some(name),
                    format!("{v} (allowed: {allowed})"),
                ));
            }
            Ok(v)
        };
        out.push(Event {
            values: [
                get(ia, names[0], positive[0])?,
                get(id, names[1], positive[1])?,
            ],
        });
    }
    if out.is_empty() {
        return Err(events_err(path, None, None, "no events"));
    }
    Ok(out)
}

/// Inverts every event on `table` (module doc).
pub fn invert_events(table: &Table, events: &[Event], opts: &InvertOptions) -> Vec<EventResult> {
    let obs = opts.observables;
    let interp: Interpolant = table.interpolant_of(obs);
    let scale = table.second_scale(obs);
    let w = opts.physical.width_um;
    let k = obs.to_physical(w, opts.physical.mean_velocity_m_s());
    events
        .iter()
        .map(|ev| {
            let second = ev.values[1] / k[1];
            let target = [ev.values[0] / k[0], scale.to_interp(second)];
            let mut r = EventResult {
                event: *ev,
                flag: Flag::Inside,
                a_over_w: f64::NAN,
                ca: f64::NAN,
                a_um: f64::NAN,
                gs_n_m: f64::NAN,
                gs_rel_interp: f64::NAN,
                gs_rel_noise: f64::NAN,
                gs_rel_total: f64::NAN,
                a_uncertainty_um: f64::NAN,
                emodulus_kpa: f64::NAN,
                unconverged_nodes: 0,
            };
            if !target[1].is_finite() {
                // A deformation <= 0 has no preimage on a table of positive deformations.
                r.flag = Flag::NoPreimage;
                return r;
            }
            let (s, l, j) = match interp.invert(target, Order::Cubic) {
                Inversion::Inside { s, l, jacobian } => (s, l, jacobian),
                Inversion::Outside { .. } => {
                    r.flag = Flag::Outside;
                    return r;
                }
                Inversion::NoSolution => {
                    r.flag = Flag::NoPreimage;
                    return r;
                }
            };
            let (ds_i, dl_i) = match interp.invert(target, Order::Linear) {
                Inversion::Inside { s: s1, l: l1, .. } => ((s - s1).abs(), (l - l1).abs()),
                _ => (f64::NAN, f64::NAN),
            };
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            // J^-1 = [[j11, -j01], [-j10, j00]] / det; rows: (s, l), columns: (A/W^2, D).
            let inv = [
                [j[1][1] / det, -j[0][1] / det],
                [-j[1][0] / det, j[0][0] / det],
            ];
            let (sa, sd) = (
                opts.noise[0] / k[0],
                scale.sd_to_interp(second, opts.noise[1] / k[1]),
            );
            let ds_n = (inv[0][0] * sa).hypot(inv[0][1] * sd);
            let dl_n = (inv[1][0] * sa).hypot(inv[1][1] * sd);
            let z = |v: f64| if v.is_finite() { v } else { 0.0 };
            let (si, lj) = interp.stencil_nodes(s, l, Order::Cubic);
            let n_ca = table.ca.len();
            r.unconverged_nodes = si
                .flat_map(|i| lj.clone().map(move |j| i * n_ca + j))
                .filter(|&k| !table.rows[k].converged)
                .count();
            let ca = l.exp();
            let gs = opts.physical.shear_modulus_n_m(ca);
            r.a_over_w = s;
            r.ca = ca;
            r.a_um = s * w;
            r.gs_n_m = gs;
            // The cell's discrepancy, carried to (s, l) through the inverse Jacobian (the
            // absolute values of each term: no cancellation credited).
            let cd = interp.cell_discrepancy(s, l);
            let ds_c = inv[0][0].abs() * cd[0] + inv[0][1].abs() * cd[1];
            let dl_c = inv[1][0].abs() * cd[0] + inv[1][1].abs() * cd[1];
            let (ds_i, dl_i) = (ds_i.max(ds_c), dl_i.max(dl_c));
            r.gs_rel_interp = dl_i;
            r.gs_rel_noise = dl_n;
            r.gs_rel_total = z(dl_i).hypot(dl_n);
            r.a_uncertainty_um = w * z(ds_i).hypot(ds_n);
            if let Some(t) = opts.thickness_um {
                r.emodulus_kpa = young_modulus_kpa(gs, t);
            }
            r
        })
        .collect()
}

/// Column names of the output CSV (the second and third: the pair's, [`Observables::columns`];
/// here RT-DC's).
pub const RESULT_COLUMNS: [&str; 15] = [
    "event",
    "area_um",
    "deform",
    "in_table",
    "flag",
    "a_um",
    "a_over_w",
    "ca",
    "gs_n_m",
    "gs_rel_uncertainty",
    "gs_rel_interpolation",
    "gs_rel_noise",
    "a_uncertainty_um",
    "emodulus_kpa",
    "note",
];

/// The output CSV (one row per event, in input order; empty cells where a value is not
/// defined), the events' columns named as those of `obs`.
pub fn results_csv(results: &[EventResult], obs: Observables) -> String {
    let f = |v: f64| {
        if v.is_finite() {
            format!("{v:?}")
        } else {
            String::new()
        }
    };
    let mut cols = RESULT_COLUMNS;
    cols[1..3].copy_from_slice(&obs.columns());
    let mut s = cols.join(",");
    s.push('\n');
    for (i, r) in results.iter().enumerate() {
        let (flag, note) = match r.flag {
            Flag::Inside if r.unconverged_nodes > 0 => (
                "inside",
                format!(
                    "{} of the table nodes used did not reach the steady state (converged = \
                     false in table.csv): less certain than stated",
                    r.unconverged_nodes
                ),
            ),
            Flag::Inside => ("inside", String::new()),
            Flag::Outside => (
                "outside",
                "outside the table's (a/W, Ca) range: not extrapolated".into(),
            ),
            Flag::NoPreimage => (
                "outside",
                "no (a/W, Ca) near the table gives these observables".into(),
            ),
        };
        let vals = [
            (i + 1).to_string(),
            f(r.event.values[0]),
            f(r.event.values[1]),
            (r.flag == Flag::Inside).to_string(),
            flag.to_string(),
            f(r.a_um),
            f(r.a_over_w),
            f(r.ca),
            f(r.gs_n_m),
            f(r.gs_rel_total),
            f(r.gs_rel_interp),
            f(r.gs_rel_noise),
            f(r.a_uncertainty_um),
            f(r.emodulus_kpa),
            note.to_string(),
        ];
        s += &vals.join(",");
        s.push('\n');
    }
    s
}

/// The isoelastic lines of the table at the measurement's channel (deformation against area,
/// or velocity against perimeter, at constant `Gs`, i.e. constant `Ca`: one line per table
/// `Ca`, the bicubic interpolant along `a/W`) with the events on top (inside: black points;
/// outside: orange). Writes `STEM.png` (and `STEM.svg`).
pub fn isoelastics_figure(
    table: &Table,
    physical: &Physical,
    obs: Observables,
    results: &[EventResult],
    stem: &Path,
    svg: bool,
) -> Result<Vec<PathBuf>, DriverError> {
    let interp = table.interpolant_of(obs);
    let scale = table.second_scale(obs);
    let w = physical.width_um;
    let unit = obs.to_physical(w, physical.mean_velocity_m_s());
    let [xlabel, ylabel] = obs.labels();
    let mut panel = Panel::new(
        format!(
            "W = {} um, Q = {} uL/s, eta = {} mPa s",
            w, physical.flow_rate_uls, physical.viscosity_mpas
        ),
        xlabel,
        ylabel,
    );
    let (s0, s1) = (interp.s[0], *interp.s.last().unwrap_or(&interp.s[0]));
    for (k, &ca) in table.ca.iter().enumerate() {
        let l = ca.ln();
        let pts: Vec<(f64, f64)> = (0..=60)
            .map(|i| {
                let s = s0 + (s1 - s0) * i as f64 / 60.0;
                let e = interp.evaluate(s, l, Order::Cubic);
                (
                    e.value[0] * unit[0],
                    scale.from_interp(e.value[1]) * unit[1],
                )
            })
            .collect();
        let gs = physical.shear_modulus_n_m(ca);
        panel.series.push(Series::new(
            format!("Gs = {gs:.3e} N/m"),
            pts,
            Mark::Line,
            k % 7,
        ));
    }
    let pick = |inside: bool| -> Vec<(f64, f64)> {
        results
            .iter()
            .filter(|r| (r.flag == Flag::Inside) == inside)
            .map(|r| (r.event.values[0], r.event.values[1]))
            .collect()
    };
    panel
        .series
        .push(Series::new("events", pick(true), Mark::Points, 7));
    let outside = pick(false);
    if !outside.is_empty() {
        panel.series.push(Series::new(
            "events outside the table",
            outside,
            Mark::Points,
            1,
        ));
    }
    let panels = [panel];
    let fig = PanelFigure {
        title: "isoelastic lines and events",
        panels: &panels,
        cols: 1,
    };
    render(stem, &fig, svg)
}
