//! Curves against the centroid position `x_c` through the constriction, one figure per
//! geometry, overlaid by `Ca`:
//!
//! - `area_<g>`: `A/A_0` with the recovery fit `k + a e^{b s} + c e^{d s}`, `s = x - x_start`
//!   (summary `relaxation`), and the second-peak and `x_99` positions against `Ca`;
//! - `deformation_<g>`: Taylor parameter, area and perimeter of the `z = 0` section, and the
//!   positions of their extrema (largest departure from the value at release: the maxima of
//!   `theta` and `P`, the minimum of the area; offsets from the throat centre `x = 0`) against
//!   `Ca`;
//! - `velocity_<g>`: `V_cap/V_0` and `phi_V`, and the largest `V_cap/V_0` against `Ca`;
//! - `tensions_<g>`: `tau_maj`, `tau_iso` divided by their values at release.

use super::{Group, RunData, Sink, ca_color, extremum_position, max_position, slug};
use crate::error::DriverError;
use crate::plot::{Mark, Panel, PanelFigure, Series};

fn curves(
    runs: &[&RunData],
    cas: &[f64],
    title: &str,
    ylabel: &str,
    f: impl Fn(&RunData) -> Vec<(f64, f64)>,
) -> Panel {
    let mut p = Panel::new(title, "x_c [a]", ylabel);
    for r in runs {
        let pts = f(r);
        if !pts.is_empty() {
            p.series.push(Series::new(
                r.ca_label(),
                pts,
                Mark::Line,
                ca_color(cas, r.ca),
            ));
        }
    }
    p
}

/// The fitted relaxation of a run's summary on `[x_start, last release row]`.
pub fn relaxation_curve(r: &RunData) -> Vec<(f64, f64)> {
    let Some(rel) = r.summary.as_ref().and_then(|s| s.get("relaxation")) else {
        return Vec::new();
    };
    let (Some(x_start), Some(k), Some(c)) = (
        rel.get("x_start").and_then(|v| v.as_f64()),
        rel.get("asymptote").and_then(|v| v.as_f64()),
        rel.get("coefficients").and_then(|v| v.as_array()),
    ) else {
        return Vec::new();
    };
    let c: Vec<f64> = c.iter().filter_map(|v| v.as_f64()).collect();
    if c.len() != 4 {
        return Vec::new();
    }
    let x_end = r
        .release_series("x_c")
        .last()
        .map_or(x_start + 10.0, |p| p.0);
    (0..=200)
        .map(|i| {
            let x = x_start + (x_end - x_start) * i as f64 / 200.0;
            let s = x - x_start;
            (x, k + c[0] * (c[1] * s).exp() + c[2] * (c[3] * s).exp())
        })
        .collect()
}

/// The four figures of one geometry.
pub fn figures(g: &Group, cas: &[f64], sink: &mut Sink) -> Result<(), DriverError> {
    let (name, runs) = g;
    let tag = slug(name);
    let with_rows: Vec<&RunData> = runs
        .iter()
        .copied()
        .filter(|r| r.release.iter().any(|x| *x))
        .collect();
    if with_rows.is_empty() {
        for f in ["area", "deformation", "velocity", "tensions"] {
            sink.skip(
                &format!("{f}_{tag}"),
                format!("no run of {name} has release rows (timeseries.csv)"),
            );
        }
        return Ok(());
    }
    let title = |what: &str| format!("{name}: {what}");

    // ---- A(x)/A_0 and the recovery fit
    let mut pa = curves(&with_rows, cas, "surface area", "A / A_0", |r| {
        r.release_series("area_ratio_ss")
    });
    for r in &with_rows {
        let fit = relaxation_curve(r);
        if !fit.is_empty() {
            pa.series
                .push(Series::new("", fit, Mark::Dashed, ca_color(cas, r.ca)));
        }
    }
    let mut pp = Panel::new("second area peak and 99 % recovery", "Ca", "x [a]");
    let peak2: Vec<(f64, f64)> = with_rows
        .iter()
        .filter_map(|r| Some((r.ca, r.summary_f64(&["area_peak2", "x"])?)))
        .collect();
    let x99: Vec<(f64, f64)> = with_rows
        .iter()
        .filter_map(|r| Some((r.ca, r.summary_f64(&["relaxation", "x_99"])?)))
        .collect();
    pp.series
        .push(Series::new("x_peak2", peak2, Mark::LinePoints, 0));
    pp.series
        .push(Series::new("x_99", x99, Mark::LinePoints, 1));
    let mut panels = vec![pa];
    if pp.has_data() {
        panels.push(pp);
    }
    sink.write(
        &format!("area_{tag}"),
        &PanelFigure {
            title: &title("area and recovery"),
            panels: &panels,
            cols: 2,
        },
    )?;

    // ---- Taylor parameter, section area and perimeter in z = 0, with the peak offsets
    let cols = [
        ("taylor_xy", "Taylor parameter (z = 0)", "theta"),
        ("area_xy", "section area (z = 0)", "A_xy [a^2]"),
        ("perimeter_xy", "section perimeter (z = 0)", "P [a]"),
    ];
    let mut panels: Vec<Panel> = cols
        .iter()
        .map(|(c, t, y)| curves(&with_rows, cas, t, y, |r| r.release_series(c)))
        .collect();
    // The section area shrinks in the throat: its extremum is a minimum.
    let mut po = Panel::new("positions of the extrema", "Ca", "x_ext [a]");
    for (k, (c, _, y)) in cols.iter().enumerate() {
        let pts: Vec<(f64, f64)> = with_rows
            .iter()
            .filter_map(|r| Some((r.ca, extremum_position(&r.release_series(c))?.0)))
            .collect();
        po.series.push(Series::new(*y, pts, Mark::LinePoints, k));
    }
    panels.push(po);
    sink.write(
        &format!("deformation_{tag}"),
        &PanelFigure {
            title: &title("deformation in z = 0"),
            panels: &panels,
            cols: 2,
        },
    )?;

    // ---- velocity
    let pv = curves(&with_rows, cas, "capsule velocity", "V_cap / V_0", |r| {
        r.release_series("v_cap_rel")
    });
    let pf = curves(
        &with_rows,
        cas,
        "velocity ratio",
        "phi_V = V_cap / V_f",
        |r| r.release_series("phi_v"),
    );
    let mut pm = Panel::new("largest velocity", "Ca", "max V_cap / V_0");
    let maxv: Vec<(f64, f64)> = with_rows
        .iter()
        .filter_map(|r| Some((r.ca, max_position(&r.release_series("v_cap_rel"))?.1)))
        .collect();
    pm.series.push(Series::new("", maxv, Mark::LinePoints, 0));
    sink.write(
        &format!("velocity_{tag}"),
        &PanelFigure {
            title: &title("velocity"),
            panels: &[pv, pf, pm],
            cols: 3,
        },
    )?;

    // ---- tensions rescaled by their values at release
    let rescaled = |r: &RunData, col: &str, steady_key: &str| -> Vec<(f64, f64)> {
        let s = r.release_series(col);
        let v0 = r
            .summary_f64(&["steady", steady_key])
            .or_else(|| s.first().map(|p| p.1))
            .filter(|v| *v != 0.0);
        match v0 {
            Some(v0) => s.into_iter().map(|(x, y)| (x, y / v0)).collect(),
            None => Vec::new(),
        }
    };
    let pt = curves(
        &with_rows,
        cas,
        "largest principal tension",
        "tau_maj / tau_maj,0",
        |r| rescaled(r, "tau_maj", "tau_maj"),
    );
    let pi = curves(
        &with_rows,
        cas,
        "largest isotropic tension",
        "tau_iso / tau_iso,0",
        |r| rescaled(r, "tau_iso", "tau_iso"),
    );
    sink.write(
        &format!("tensions_{tag}"),
        &PanelFigure {
            title: &title("tensions rescaled by their values at release"),
            panels: &[pt, pi],
            cols: 2,
        },
    )
}
