//! `summary.json`: the summaries of docs/model.md (Diagnostics) of a run plus its cost.

use serde::{Deserialize, Serialize};

use crate::output::{Phase, Row};

/// A maximum of a curve and where it is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Peak {
    /// Centroid position `x_c` of the maximum.
    #[serde(with = "crate::output::flt")]
    pub x: f64,
    /// Time of the maximum.
    #[serde(with = "crate::output::flt")]
    pub t: f64,
    /// Value.
    #[serde(with = "crate::output::flt")]
    pub value: f64,
}

/// Steady state reached at the end of the hold phase.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Steady {
    /// Time the criterion was met.
    #[serde(with = "crate::output::flt")]
    pub t_steady: f64,
    /// Steady area `A_0`.
    #[serde(with = "crate::output::flt")]
    pub area: f64,
    /// `A_0 / (4 pi a^2)`.
    #[serde(with = "crate::output::flt")]
    pub area_ratio_ref: f64,
    /// Capsule velocity: streamwise velocity of the volume centroid of the free (unheld)
    /// capsule.
    #[serde(with = "crate::output::flt")]
    pub v_cap: f64,
    /// `v_cap / V_f`.
    #[serde(with = "crate::output::flt")]
    pub phi_v: f64,
    /// Largest isotropic tension.
    #[serde(with = "crate::output::flt")]
    pub tau_iso: f64,
    /// Largest principal tension.
    #[serde(with = "crate::output::flt")]
    pub tau_maj: f64,
    /// Bounding-box Taylor parameter of the `z = 0` section.
    #[serde(with = "crate::output::flt")]
    pub taylor_xy: f64,
    /// Perimeter of the `z = 0` section.
    #[serde(with = "crate::output::flt")]
    pub perimeter_xy: f64,
    /// Whether the criterion was met (false: `hold_max_time` ran out).
    pub converged: bool,
    /// The RT-DC view of the steady shape: the convex hull of its projection on the `x-y`
    /// plane, area, perimeter and `deform = 1 - 2 sqrt(pi A)/P` (`crate::projection`;
    /// absent in summaries written before it existed).
    #[serde(default)]
    pub projected: Option<crate::projection::ProjectedContour>,
}

/// Shear-flow summaries.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ShearSummary {
    /// Inertia-ellipsoid Taylor deformation, mean over the last 10% of the run.
    pub taylor_d: f64,
    /// Inclination (degrees), mean over the last 10% of the run.
    pub incl_deg: f64,
    /// Max/min-radius variant of `D`, mean over the last 10% of the run.
    pub taylor_d_radius: f64,
    /// Change of `D` over the last 10% of the run (steadiness).
    pub taylor_d_drift: f64,
    /// `dD/dt` at `t = 0` from the first output rows (theory: `gdot/2`).
    pub initial_slope: f64,
    /// Small-deformation theory `(25/12) Ca`.
    pub taylor_d_theory: f64,
}

/// Relaxation after the second area peak: `A/A_0 ~ k + a e^{b s} + c e^{d s}`,
/// `s = x - x_start`, `0 > b >= d` (capsule-diagnostics `fit_relaxation`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Relaxation {
    /// Fit start `x_start = x_peak2 + 0.7`.
    pub x_start: f64,
    /// Release rows fitted (`x_c >= x_start`).
    pub samples: usize,
    /// `[a, b, c, d]` with the amplitudes referred to `x_start` (`None`: no fit).
    pub coefficients: Option<[f64; 4]>,
    /// Fitted asymptote `k`, within `1 +- ASYMPTOTE_BOUND` (1 when the capsule returns exactly
    /// to `A_0`).
    pub asymptote: Option<f64>,
    /// `k` sits on a bound: the rows end before the relaxation settles, so `k` (and `x_99`) are
    /// set by the bound rather than by the data.
    pub asymptote_at_bound: bool,
    /// RMS residual of the fit.
    pub rms: Option<f64>,
    /// Position after which the fit stays within 1 % of its departure from `k` at `x_start`:
    /// `max {x >= x_start : |f(x) - k| >= 0.01 |f(x_start) - k|}` (`None`: see `reason`).
    pub x_99: Option<f64>,
    /// `x_99` lies beyond the last fitted row (it rests on the fitted tail).
    pub x_99_extrapolated: bool,
    /// When the asymptote sits on a bound: `[min, max]` of `x_99` over fits with the asymptote
    /// fixed at `1 - ASYMPTOTE_BOUND`, bounded, and fixed at `1 + ASYMPTOTE_BOUND`, i.e. how far
    /// the uncertainty of `A_0` moves `x_99`; `None` when the rows determine the asymptote.
    pub x_99_band: Option<[f64; 2]>,
    /// Why there is no fit or no `x_99`.
    pub reason: Option<String>,
}

/// Cost of the run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
pub struct Cost {
    /// Wall-clock seconds (summed over resumes).
    pub wall_seconds: f64,
    /// Accepted time steps.
    pub steps: u64,
    /// Rejected time steps.
    pub rejected_steps: u64,
    /// Velocity evaluations (each one a full single-layer solve).
    pub solver_calls: u64,
    /// Long-range (global) solves.
    pub global_solves: u64,
    /// Smallest accepted step.
    pub dt_min_used: f64,
    /// Largest accepted step.
    pub dt_max_used: f64,
}

/// The capsule as it crosses one of the `output.sections` positions (release phase): the
/// output row at that centroid position (velocity, sections, tensions, wall distance) and the
/// RT-DC view of the shape there, the convex hull of its projection on the `x-y` plane. The
/// throat lookup tables (docs/lut.md) read the record at `x_c = 0`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AtSection {
    /// The section's position `x_c` (as given in `output.sections`).
    #[serde(with = "crate::output::flt")]
    pub x: f64,
    /// The diagnostics at the crossing.
    pub row: Row,
    /// The projected contour at the crossing.
    pub projected: crate::projection::ProjectedContour,
}

/// Contents of `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Scene name.
    pub scene: String,
    /// Fidelity preset.
    pub fidelity: String,
    /// What the velocity model computes (log lines).
    pub model: Vec<String>,
    /// Whether the run reached its end condition.
    pub finished: bool,
    /// Why it stopped.
    pub stop_reason: String,
    /// Final time.
    pub t_final: f64,
    /// Final centroid `x`.
    pub x_final: f64,
    /// Largest `|V/V(0) - 1|` over the run.
    pub volume_drift_max: f64,
    /// End of the hold phase.
    pub steady: Option<Steady>,
    /// First maximum of `A/A_0` after release.
    pub area_peak1: Option<Peak>,
    /// Second maximum of `A/A_0` after release.
    pub area_peak2: Option<Peak>,
    /// First maximum of the perimeter after release.
    pub perimeter_peak1: Option<Peak>,
    /// Second maximum of the perimeter after release.
    pub perimeter_peak2: Option<Peak>,
    /// Time from `x_c = x0` to `x_c = -x0`.
    pub retention_time: Option<f64>,
    /// Relaxation fit after the second area peak.
    pub relaxation: Option<Relaxation>,
    /// Shear-flow summaries.
    pub shear: Option<ShearSummary>,
    /// The capsule at each cross-section position it crossed, in the order crossed (absent
    /// in summaries written before it existed).
    #[serde(default)]
    pub at_sections: Vec<AtSection>,
    /// Cost.
    pub cost: Cost,
}

/// Maxima of `f` against `x_c` over the release rows, by increasing `x_c`, with prominence at
/// least `prominence` (capsule-diagnostics `find_peaks`): position and value from the parabola
/// through the three rows around the largest sample; `t` interpolated linearly in `x_c` between
/// those rows. The release rows are `output.dx` = 0.05 apart in `x_c` (before they were
/// `output.dt` = 0.2 apart in time, 0.5 a in the S4 gap, where the sampled maximum alone was
/// off by up to ~0.4 % in `A/A_0`). The parabola still helps at 0.05: on the peaks of the
/// stored S4 draft runs at `Ca = 0.05, 0.3, 0.6` (a cubic spline through their rows as the
/// curve, sampled at 0.05 with five offsets) the largest sample is up to 0.025 a off in
/// position and 6e-5 in `A/A_0` (1e-3 in `P`), the parabola's vertex 1.4e-4 to 5e-3 a and
/// 2e-7 to 2e-5 (4e-4 in `P`, the flat second perimeter peak at `Ca = 0.05`).
pub fn peaks(rows: &[Row], f: impl Fn(&Row) -> f64, prominence: f64) -> Vec<Peak> {
    let r: Vec<&Row> = rows.iter().filter(|r| r.phase == Phase::Release).collect();
    if r.len() < 3 {
        return Vec::new();
    }
    let x: Vec<f64> = r.iter().map(|row| row.x_c).collect();
    let v: Vec<f64> = r.iter().map(|row| f(row)).collect();
    let opts = capsule_diagnostics::PeakOptions {
        min_prominence: prominence,
        fit_half_width: 0.0,
    };
    let Ok(found) = capsule_diagnostics::find_peaks(&x, &v, &opts) else {
        return Vec::new();
    };
    found
        .into_iter()
        .map(|pk| {
            let i = pk.index;
            let j = if pk.x >= x[i] {
                (i + 1).min(x.len() - 1)
            } else {
                i.saturating_sub(1)
            };
            let t = if j == i || x[j] == x[i] {
                r[i].t
            } else {
                r[i].t + (r[j].t - r[i].t) * (pk.x - x[i]) / (x[j] - x[i])
            };
            Peak {
                x: pk.x,
                t,
                value: pk.value,
            }
        })
        .collect()
}

/// Retention time (docs/model.md, Diagnostics): time for the released capsule to go from `x_from` to `x_to`
/// (`x_from < x_to`), from the release rows only. The hold keeps the volume centroid at `x0`
/// only up to the time step's error (before it held the volume centroid, an S4 draft capsule
/// was released at `x_c = -7.984` for `x0 = -8`), so the capsule may be released already past
/// `x_from`; the start is then extrapolated back from the release row at the release velocity,
/// which is exact for the uniform motion of the steady state the hold ends in.
pub fn retention_time(rows: &[Row], x_from: f64, x_to: f64) -> Option<f64> {
    let rel: Vec<&Row> = rows.iter().filter(|r| r.phase == Phase::Release).collect();
    let first = rel.first()?;
    let t: Vec<f64> = rel.iter().map(|r| r.t).collect();
    let x: Vec<f64> = rel.iter().map(|r| r.x_c).collect();
    let end = capsule_diagnostics::crossing_time(&t, &x, x_to).ok()??;
    let start = if first.x_c <= x_from {
        capsule_diagnostics::crossing_time(&t, &x, x_from).ok()??
    } else if first.v_cap > 0.0 {
        first.t - (first.x_c - x_from) / first.v_cap
    } else {
        return None;
    };
    Some(end - start)
}

/// How far the relaxation's asymptote may sit from `A/A_0 = 1`: the steady area `A_0` is known
/// to about 1e-3 (a run conserves volume to ~1e-3, and the hold stops at `|dA| < 1e-3`), twice
/// that. A free asymptote is not determined when the rows end before the relaxation settles
/// (S4 at `Ca >= 0.3`: a free fit put `k` at 0.93-0.98 and `x_99` at 50-110 a, set by the
/// slowest rate allowed; docs/validation.md).
pub const ASYMPTOTE_BOUND: f64 = 2e-3;

/// Fit of `A/A_0` after the second peak (from `x_peak2 + 0.7`, docs/model.md, Diagnostics) by
/// `k + a e^{b s} + c e^{d s}`, `|k - 1| <= ASYMPTOTE_BOUND` (capsule-diagnostics
/// `fit_relaxation_bounded`) and its 99 % recovery
/// position; `None` only without a second peak, every other failure is a `reason`.
pub fn relaxation(rows: &[Row], peak2: Option<&Peak>) -> Option<Relaxation> {
    let p2 = peak2?;
    let x_start = p2.x + 0.7;
    let (x, y): (Vec<f64>, Vec<f64>) = rows
        .iter()
        .filter(|r| r.phase == Phase::Release && r.x_c >= x_start)
        .map(|r| (r.x_c, r.area_ratio_ss))
        .unzip();
    let mut out = Relaxation {
        x_start,
        samples: x.len(),
        coefficients: None,
        asymptote: None,
        rms: None,
        x_99: None,
        x_99_extrapolated: false,
        x_99_band: None,
        asymptote_at_bound: false,
        reason: None,
    };
    // The centroid can stall or step back by round-off at the end of a run: fit the strictly
    // increasing prefix in x_c.
    let n_inc = if x.is_empty() {
        0
    } else {
        1 + x.windows(2).take_while(|w| w[1] > w[0]).count()
    };
    let (x, y) = (&x[..n_inc], &y[..n_inc]);
    match capsule_diagnostics::fit_relaxation_bounded(
        x,
        y,
        1.0 - ASYMPTOTE_BOUND,
        1.0 + ASYMPTOTE_BOUND,
    ) {
        Err(e) => out.reason = Some(format!("no fit: {e}")),
        Ok(fit) => {
            // Amplitudes referred from the first row to x_start.
            let shift = x_start - fit.x_first;
            out.coefficients = Some([
                fit.a * (fit.b * shift).exp(),
                fit.b,
                fit.c * (fit.d * shift).exp(),
                fit.d,
            ]);
            out.asymptote = Some(fit.k);
            out.asymptote_at_bound = fit.asymptote_at_bound;
            out.rms = Some(fit.rms);
            match fit.recovery_from(x_start, 0.99) {
                Ok(r) => {
                    out.x_99 = Some(r.x);
                    out.x_99_extrapolated = r.extrapolated;
                    let mut band = [r.x, r.x];
                    // Only an unresolved asymptote has a band: fixing k far from the one the
                    // rows determine would misfit them.
                    let ks = if fit.asymptote_at_bound {
                        vec![1.0 - ASYMPTOTE_BOUND, 1.0 + ASYMPTOTE_BOUND]
                    } else {
                        Vec::new()
                    };
                    for k in ks {
                        if let Ok(rk) = capsule_diagnostics::fit_relaxation_bounded(x, y, k, k)
                            .and_then(|f| f.recovery_from(x_start, 0.99))
                        {
                            band = [band[0].min(rk.x), band[1].max(rk.x)];
                        }
                    }
                    out.x_99_band = fit.asymptote_at_bound.then_some(band);
                }
                Err(e) => out.reason = Some(e.to_string()),
            }
        }
    }
    Some(out)
}

/// Mean of `f` over the last `frac` of the rows, and its change across that window.
pub fn tail_mean(rows: &[Row], frac: f64, f: impl Fn(&Row) -> f64) -> (f64, f64) {
    let n = rows.len();
    let k = ((n as f64 * frac).ceil() as usize).clamp(1, n.max(1));
    let tail = &rows[n - k..];
    let mean = tail.iter().map(&f).sum::<f64>() / k as f64;
    let drift = f(&tail[k - 1]) - f(&tail[0]);
    (mean, drift)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(t: f64, phase: Phase, x_c: f64, v_cap: f64) -> Row {
        Row {
            t,
            phase,
            x_c,
            y_c: 0.0,
            z_c: 0.0,
            v_cap,
            v_cap_rel: 1.0,
            phi_v: 1.0,
            area: 0.0,
            area_ratio_ref: 1.0,
            area_ratio_ss: 1.0,
            volume: 0.0,
            taylor_xy: 0.0,
            perimeter_xy: 0.0,
            area_xy: 0.0,
            eps_wall: 1.0,
            tau_maj: 0.0,
            tau_iso: 0.0,
            energy_shear: 0.0,
            energy_bending: 0.0,
            taylor_d: 0.0,
            incl_deg: 0.0,
            taylor_d_radius: 0.0,
            steps: 0,
            dt: 0.0,
        }
    }

    /// Uniform motion at `v` from `x_rel` (released at `t = 5`), sampled every 0.25.
    fn uniform(x_rel: f64, v: f64) -> Vec<Row> {
        let mut rows = vec![
            row(0.0, Phase::Hold, x_rel, v),
            row(5.0, Phase::Hold, x_rel, v),
        ];
        rows.extend((0..100).map(|i| {
            let t = 5.0 + 0.25 * i as f64;
            row(t, Phase::Release, x_rel + v * (t - 5.0), v)
        }));
        rows
    }

    #[test]
    fn peaks_are_located_between_rows() {
        // A/A_0 = 1 + 0.2 exp(-(x - 0.1)^2) sampled every 0.5 from x = -8 (uniform motion):
        // the maximum 1.2 at x = 0.1 lies between rows. Reference: the vertex of the parabola
        // through the rows x = -0.5, 0, 0.5 in closed form (x_v = h (y0 - y2) / (2 (y0 - 2 y1
        // + y2)), y_v = y1 - b^2/(4a)), evaluated in Python: 0.08974831711829198,
        // 1.199396286234271 (1e-12: round-off of the 3x3 least-squares solve); it is within
        // 0.011 in x and 6e-4 in value of the true maximum.
        let mut rows = uniform(-8.0, 1.0);
        for r in rows.iter_mut() {
            r.area_ratio_ss = 1.0 + 0.2 * (-(r.x_c - 0.1).powi(2)).exp();
        }
        let rows: Vec<Row> = rows.into_iter().step_by(2).collect();
        let pk = peaks(&rows, |r| r.area_ratio_ss, 1e-3);
        assert_eq!(pk.len(), 1);
        assert!((pk[0].x - 0.08974831711829198).abs() < 1e-12, "{:?}", pk[0]);
        assert!(
            (pk[0].value - 1.199396286234271).abs() < 1e-12,
            "{:?}",
            pk[0]
        );
        // Uniform motion: t = 5 + (x + 8).
        assert!(
            (pk[0].t - (5.0 + pk[0].x + 8.0)).abs() < 1e-12,
            "{:?}",
            pk[0]
        );
    }

    #[test]
    fn relaxation_recovers_x99_towards_an_offset_asymptote() {
        // A/A_0 = 1.001 + 0.04 e^{-0.8 (x - 2.7)} after a second peak at x = 2 (fit from 2.7):
        // x_99 = 2.7 + ln(100)/0.8 exactly, inside the rows; the asymptote 1.001 (a drifted
        // A_0) would put a recovery towards 1 below 1 % of 0.04 out of reach. Noiseless data:
        // the capsule-diagnostics fit is ~1e-5 accurate in x_99, 1e-4 with slack.
        let mut rows = uniform(-8.0, 1.0);
        for r in rows.iter_mut() {
            r.area_ratio_ss = 1.001 + 0.04 * (-0.8 * (r.x_c - 2.7)).exp();
        }
        let p2 = Peak {
            x: 2.0,
            t: 15.0,
            value: 1.1,
        };
        let rel = relaxation(&rows, Some(&p2)).unwrap();
        let want = 2.7 + 100f64.ln() / 0.8;
        let x99 = rel.x_99.unwrap();
        assert!((x99 - want).abs() < 1e-4, "{rel:?}");
        assert!(!rel.x_99_extrapolated && rel.reason.is_none());
        assert!((rel.asymptote.unwrap() - 1.001).abs() < 1e-8, "{rel:?}");
        // Without a second peak: none; with too few rows: a reason, no NaN.
        assert_eq!(relaxation(&rows, None), None);
        let short: Vec<Row> = rows.iter().filter(|r| r.x_c < 3.2).cloned().collect();
        let rel = relaxation(&short, Some(&p2)).unwrap();
        assert!(rel.x_99.is_none() && rel.reason.is_some(), "{rel:?}");
    }

    #[test]
    fn retention_time_of_uniform_motion() {
        // Linear data: interpolation and extrapolation are exact, retention = 16 / v.
        let v = 1.37;
        for x_rel in [-8.3, -8.0, -7.984] {
            let r = retention_time(&uniform(x_rel, v), -8.0, 8.0).unwrap();
            assert!((r - 16.0 / v).abs() < 1e-12, "{x_rel}: {r}");
        }
        // Never reaching the end: none.
        assert_eq!(retention_time(&uniform(-8.0, 0.1), -8.0, 8.0), None);
    }
}
