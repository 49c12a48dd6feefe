//! Values at the throat against `Ca` and comparisons between geometries:
//!
//! - `rescaled_<g>`: the values at `x_c = 0` (linear interpolation between the rows around it)
//!   divided by their value at `Ca = 0.6`, and the retention time likewise;
//! - `vcap_vs_eps`: `V_cap(0)` against `eps(0)`, one series per geometry;
//! - `length_comparison` (S4, S6, S8) and `shape_comparison` (S6, A6, R6, D6): the curves at
//!   `Ca = 0.3` overlaid by geometry, and their maxima against `Ca`.

use super::{Group, RunData, Sink, max_position, slug, value_at_x};
use crate::error::DriverError;
use crate::plot::{Mark, Panel, PanelFigure, Series};

/// The reference `Ca` of the rescaled figure.
pub const CA_REF: f64 = 0.6;

/// The comparison `Ca` of the geometry comparisons.
pub const CA_COMPARE: f64 = 0.3;

/// Quantities at the throat: `(column, symbol)`.
pub const THROAT: [(&str, &str); 6] = [
    ("area_ratio_ss", "A/A_0"),
    ("perimeter_xy", "P"),
    ("taylor_xy", "theta"),
    ("v_cap", "V_cap"),
    ("eps_wall", "eps"),
    ("tau_iso", "tau_iso"),
];

/// A named curve `(label, [(x, y)])`.
pub type Named = (String, Vec<(f64, f64)>);

/// `Ca` equal to `ca` up to the round-off of a decimal in a scene file.
fn same_ca(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * b.abs().max(1.0)
}

/// The value of `col` at `x_c = 0` over the release rows.
pub fn at_throat(r: &RunData, col: &str) -> Option<f64> {
    value_at_x(&r.release_series(col), 0.0).filter(|v| v.is_finite())
}

/// Each throat quantity (and `retention_time`) of the runs divided by its value in the run at
/// `Ca = ca_ref`: `(symbol, [(Ca, ratio)])`; `None` without a run at `ca_ref`.
pub fn rescaled(runs: &[&RunData], ca_ref: f64) -> Option<Vec<Named>> {
    let reference = runs.iter().find(|r| same_ca(r.ca, ca_ref))?;
    let mut out = Vec::new();
    for (col, sym) in THROAT {
        let Some(v_ref) = at_throat(reference, col).filter(|v| *v != 0.0) else {
            continue;
        };
        let pts: Vec<(f64, f64)> = runs
            .iter()
            .filter_map(|r| Some((r.ca, at_throat(r, col)? / v_ref)))
            .collect();
        out.push((format!("{sym}(0)"), pts));
    }
    if let Some(t_ref) = reference
        .summary_f64(&["retention_time"])
        .filter(|v| *v != 0.0)
    {
        let pts: Vec<(f64, f64)> = runs
            .iter()
            .filter_map(|r| Some((r.ca, r.summary_f64(&["retention_time"])? / t_ref)))
            .collect();
        out.push(("retention time".into(), pts));
    }
    Some(out)
}

/// `rescaled_<g>.png`.
pub fn rescaled_figure(g: &Group, _cas: &[f64], sink: &mut Sink) -> Result<(), DriverError> {
    let (name, runs) = g;
    let file = format!("rescaled_{}", slug(name));
    let Some(series) = rescaled(runs, CA_REF) else {
        sink.skip(&file, format!("no run of {name} at Ca = {CA_REF}"));
        return Ok(());
    };
    let mut p = Panel::new(
        format!("values at x_c = 0 and retention time over their value at Ca = {CA_REF}"),
        "Ca",
        format!("q / q(Ca = {CA_REF})"),
    );
    for (k, (label, pts)) in series.into_iter().enumerate() {
        p.series.push(Series::new(label, pts, Mark::LinePoints, k));
    }
    if !p.has_data() {
        sink.skip(&file, format!("no run of {name} passes x_c = 0"));
        return Ok(());
    }
    sink.write(
        &file,
        &PanelFigure {
            title: &format!("{name}: rescaled throat values"),
            panels: &[p],
            cols: 1,
        },
    )
}

/// `vcap_vs_eps.png`.
pub fn vcap_eps_figure(groups: &[Group], sink: &mut Sink) -> Result<(), DriverError> {
    let mut p = Panel::new(
        "capsule velocity and wall distance at the throat",
        "eps(0) [a]",
        "V_cap(0) [U]",
    );
    for (k, (name, runs)) in groups.iter().enumerate() {
        let pts: Vec<(f64, f64)> = runs
            .iter()
            .filter_map(|r| Some((at_throat(r, "eps_wall")?, at_throat(r, "v_cap")?)))
            .collect();
        if !pts.is_empty() {
            p.series
                .push(Series::new(name.clone(), pts, Mark::LinePoints, k));
        }
    }
    if !p.has_data() {
        sink.skip("vcap_vs_eps", "no run passes x_c = 0 with a wall distance");
        return Ok(());
    }
    sink.write(
        "vcap_vs_eps",
        &PanelFigure {
            title: "V_cap(0) against eps(0)",
            panels: &[p],
            cols: 1,
        },
    )
}

/// Geometry comparison at `Ca = 0.3` with the maxima against `Ca`.
pub fn comparison_figure(
    groups: &[Group],
    file: &str,
    what: &str,
    names: &[&str],
    sink: &mut Sink,
) -> Result<(), DriverError> {
    let present: Vec<(usize, &Group)> = names
        .iter()
        .enumerate()
        .filter_map(|(k, n)| {
            groups
                .iter()
                .find(|g| g.1.first().is_some_and(|r| r.name == *n))
                .map(|g| (k, g))
        })
        .collect();
    let at_compare: Vec<(usize, &str, &RunData)> = present
        .iter()
        .filter_map(|(k, g)| {
            g.1.iter()
                .find(|r| same_ca(r.ca, CA_COMPARE) && r.release.iter().any(|x| *x))
                .map(|r| (*k, g.0.as_str(), *r))
        })
        .collect();
    if at_compare.len() < 2 {
        sink.skip(
            file,
            format!(
                "needs release rows at Ca = {CA_COMPARE} for two of {}; found {}",
                names.join(", "),
                if at_compare.is_empty() {
                    "none".to_string()
                } else {
                    at_compare
                        .iter()
                        .map(|c| c.1)
                        .collect::<Vec<_>>()
                        .join(", ")
                }
            ),
        );
        return Ok(());
    }
    let quantities = [
        ("area_ratio_ss", "surface area", "A / A_0"),
        ("perimeter_xy", "section perimeter (z = 0)", "P [a]"),
        ("v_cap_rel", "capsule velocity", "V_cap / V_0"),
    ];
    let mut panels = Vec::new();
    for (col, title, ylabel) in quantities {
        let mut p = Panel::new(format!("{title}, Ca = {CA_COMPARE}"), "x_c [a]", ylabel);
        for (k, name, r) in &at_compare {
            p.series.push(Series::new(
                name.to_string(),
                r.release_series(col),
                Mark::Line,
                *k,
            ));
        }
        panels.push(p);
    }
    for (col, _, ylabel) in quantities.iter().take(2) {
        let mut p = Panel::new(
            format!("maximum of {ylabel}"),
            "Ca",
            format!("max {ylabel}"),
        );
        for (k, g) in &present {
            let pts: Vec<(f64, f64)> =
                g.1.iter()
                    .filter_map(|r| Some((r.ca, max_position(&r.release_series(col))?.1)))
                    .collect();
            p.series
                .push(Series::new(g.0.clone(), pts, Mark::LinePoints, *k));
        }
        panels.push(p);
    }
    sink.write(
        file,
        &PanelFigure {
            title: &format!("{what}: {}", names.join(", ")),
            panels: &panels,
            cols: 3,
        },
    )
}
