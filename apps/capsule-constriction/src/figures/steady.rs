//! Steady state (end of the hold) against `Ca`, one series per geometry (channel against duct
//! when both are present): time to steady state, `A_0 / (4 pi a^2)`, `V_0`, `tau_iso,0`.

use super::{Group, Sink};
use crate::error::DriverError;
use crate::plot::{Mark, Panel, PanelFigure, Series};

/// `steady_state.png`.
pub fn figures(groups: &[Group], sink: &mut Sink) -> Result<(), DriverError> {
    let quantities: [(&str, &str, &str); 4] = [
        ("t_steady", "time to steady state", "t_ss [a/U]"),
        ("area_ratio_ref", "steady area", "A_0 / (4 pi a^2)"),
        ("v_cap", "steady capsule velocity", "V_0 [U]"),
        (
            "tau_iso",
            "steady largest isotropic tension",
            "tau_iso,0 [Gs]",
        ),
    ];
    let mut panels = Vec::new();
    for (key, title, ylabel) in quantities {
        let mut p = Panel::new(title, "Ca", ylabel);
        for (k, (name, runs)) in groups.iter().enumerate() {
            let pts: Vec<(f64, f64)> = runs
                .iter()
                .filter_map(|r| Some((r.ca, r.summary_f64(&["steady", key])?)))
                .collect();
            if !pts.is_empty() {
                p.series
                    .push(Series::new(name.clone(), pts, Mark::LinePoints, k));
            }
        }
        panels.push(p);
    }
    if !panels.iter().any(Panel::has_data) {
        sink.skip(
            "steady_state",
            "no run has a steady state (summary.json `steady`)",
        );
        return Ok(());
    }
    sink.write(
        "steady_state",
        &PanelFigure {
            title: "steady state against Ca",
            panels: &panels,
            cols: 2,
        },
    )
}
