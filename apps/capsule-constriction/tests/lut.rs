//! Lookup tables and their inversion (`capsule_constriction::lut`, docs/lut.md): interpolation
//! and inversion on synthetic tables whose observables are closed-form functions of
//! `(a/W, Ca)`, out-of-table flagging, bad input, the dclab export read back by an independent
//! reader, the table file's validation, and (ignored) a tiny real table through `run`.

use capsule_constriction::DriverError;
use capsule_constriction::lut::build;
use capsule_constriction::lut::dclab::export_text;
use capsule_constriction::lut::interp::{Inversion, Order};
use capsule_constriction::lut::invert::{
    Event, Flag, InvertOptions, Observables, invert_events, read_events, results_csv,
};
use capsule_constriction::lut::spec::{DclabExport, LutSpec};
use capsule_constriction::lut::table::{DeformScale, Table, TableRow};
use capsule_constriction::lut::units::Physical;
use std::path::{Path, PathBuf};

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cc-lut-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Deterministic uniform numbers in [0, 1) (a 64-bit LCG; the test needs no rand crate).
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A synthetic table: observables `obs(s, Ca)` on the grid `s` x `ca`.
fn synthetic(s: &[f64], ca: &[f64], obs: impl Fn(f64, f64) -> (f64, f64)) -> Table {
    let mut rows = Vec::new();
    for &a in s {
        for &c in ca {
            let (f, g) = obs(a, c);
            rows.push(TableRow {
                a_over_w: a,
                ca: c,
                area_over_w2: f,
                deform: g,
                perimeter_over_w: 0.0,
                circularity: 1.0 - g,
                length_over_w: 0.0,
                height_over_w: 0.0,
                v_cap_over_u: 1.0,
                area_ratio_ref: 1.0,
                t_steady: 0.0,
                converged: true,
                dir: format!("s{a}-ca{c}"),
            });
        }
    }
    let meta = serde_json::json!({
        "axes": { "a_over_w": s, "ca": ca },
        "program": { "name": "capsule-constriction", "version": "test" },
        "membrane": { "law": "neo-hookean", "cb": 0.01 },
        "fidelity": "draft",
        "created": "2026-12-17T00:00:00Z",
    });
    Table {
        a_over_w: s.to_vec(),
        ca: ca.to_vec(),
        rows,
        meta,
    }
}

/// Polynomial of degree <= 3 in `s` and in `l = ln Ca` (so the bicubic interpolant is exact):
/// `A/W^2 = pi s^2 (1.2 + 0.05 l)`, `D = 0.05 s (1 + 2 s) (l + 4)`.
fn poly(s: f64, ca: f64) -> (f64, f64) {
    // The inversion interpolates `ln(deform)` (positive tables): cubic in that.
    let l = ca.ln();
    (
        std::f64::consts::PI * s * s * (1.2 + 0.05 * l),
        0.05 * (s * (1.0 + 2.0 * s) * (l + 4.0)).exp(),
    )
}

/// Smooth, not polynomial: `A/W^2 = pi s^2 (1 + 0.3 sqrt(Ca))`, `D = 0.4 s^1.5 tanh(3 Ca)`.
fn smooth(s: f64, ca: f64) -> (f64, f64) {
    (
        std::f64::consts::PI * s * s * (1.0 + 0.3 * ca.sqrt()),
        0.4 * s.powf(1.5) * (3.0 * ca).tanh(),
    )
}

fn log_axis(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| (a.ln() + (b.ln() - a.ln()) * i as f64 / (n - 1) as f64).exp())
        .collect()
}

fn lin_axis(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
        .collect()
}

/// The test's channel: 20 um, 0.04 uL/s, 15 mPa s.
fn phys() -> Physical {
    Physical::new(20.0, 0.04, 15.0).unwrap()
}

/// `Gs` in SI from the test's channel, written out independently: U = Q / W^2.
fn gs_si(ca: f64) -> f64 {
    let (w, q, eta) = (20e-6, 0.04e-9, 15e-3);
    eta * (q / (w * w)) / ca
}

#[test]
fn bicubic_inversion_is_exact_on_a_cubic_table() {
    let s = lin_axis(0.1, 0.4, 5);
    let ca = log_axis(0.05, 0.5, 6);
    let t = synthetic(&s, &ca, poly);
    let opts = InvertOptions {
        physical: phys(),
        observables: Observables::AreaDeform,
        noise: [0.0, 0.0],
        thickness_um: None,
    };
    let mut rng = Lcg(7);
    let w = 20.0;
    let mut any_linear_error = 0.0f64;
    for _ in 0..20 {
        let (s0, c0) = (
            0.1 + 0.3 * rng.next(),
            (0.05f64.ln() + 10f64.ln() * rng.next()).exp(),
        );
        let (f, g) = poly(s0, c0);
        let r = invert_events(&t, &[Event::area_deform(f * w * w, g)], &opts)[0];
        assert_eq!(r.flag, Flag::Inside);
        // Exact interpolant: only Newton's stopping residual 1e-13 (scaled) and round-off,
        // amplified by the Jacobian's condition (~1e2): 1e-9.
        assert!((r.ca / c0 - 1.0).abs() < 1e-9, "Ca {} vs {c0}", r.ca);
        assert!(
            (r.a_um / (s0 * w) - 1.0).abs() < 1e-9,
            "a {} vs {}",
            r.a_um,
            s0 * w
        );
        // Gs against the SI formula: round-off only.
        assert!((r.gs_n_m / gs_si(c0) - 1.0).abs() < 1e-9);
        any_linear_error = any_linear_error.max(r.gs_rel_interp);
    }
    // The bilinear inversion is not exact on this table (the estimate is not vacuous).
    assert!(any_linear_error > 1e-4, "{any_linear_error}");
}

#[test]
fn round_trip_error_converges_at_fourth_order_and_stays_below_the_estimate() {
    // Off-grid points of the smooth closed form, inverted on tables of 5 x 5 and 9 x 9 nodes
    // (spacing halved): the bicubic error must fall by about 2^4 = 16 (asserted > 8), and each
    // error must stay below the event's own interpolation estimate.
    let mut errs = Vec::new();
    for n in [5, 9] {
        let s = lin_axis(0.15, 0.4, n);
        let ca = log_axis(0.05, 0.6, n);
        let t = synthetic(&s, &ca, smooth);
        let opts = InvertOptions {
            physical: phys(),
            observables: Observables::AreaDeform,
            noise: [0.0, 0.0],
            thickness_um: None,
        };
        let mut rng = Lcg(11);
        let mut worst = 0.0f64;
        for _ in 0..30 {
            // Interior points (away from the edges by a tenth of the range).
            let s0 = 0.15 + 0.25 * (0.1 + 0.8 * rng.next());
            let c0 = (0.05f64.ln() + 12f64.ln() * (0.1 + 0.8 * rng.next())).exp();
            let (f, g) = smooth(s0, c0);
            let r = invert_events(&t, &[Event::area_deform(f * 400.0, g)], &opts)[0];
            assert_eq!(r.flag, Flag::Inside);
            let e = (r.ca / c0).ln().abs();
            assert!(
                e <= r.gs_rel_interp,
                "n = {n}: error {e:.3e} above the estimate {:.3e}",
                r.gs_rel_interp
            );
            worst = worst.max(e);
        }
        errs.push(worst);
    }
    assert!(errs[0] / errs[1] > 8.0, "errors {errs:?}");
}

/// The event of the capsule `(s0, c0)` on the `poly` table in the test's 20 um channel.
fn poly_event(s0: f64, c0: f64) -> Event {
    let (f, g) = poly(s0, c0);
    Event::area_deform(f * 20.0 * 20.0, g)
}

#[test]
fn events_outside_the_table_are_flagged_not_extrapolated() {
    let s = lin_axis(0.1, 0.4, 4);
    let ca = log_axis(0.05, 0.5, 4);
    let t = synthetic(&s, &ca, poly);
    let ev = poly_event;
    let events = [
        ev(0.25, 0.2),                 // inside
        ev(0.25, 0.8),                 // Ca above the table
        ev(0.05, 0.2),                 // smaller than the table's capsules
        Event::area_deform(30.0, 5.0), // no preimage anywhere near
    ];
    let opts = InvertOptions {
        physical: phys(),
        observables: Observables::AreaDeform,
        noise: [1.0, 1e-3],
        thickness_um: Some(0.5),
    };
    let res = invert_events(&t, &events, &opts);
    assert_eq!(res[0].flag, Flag::Inside);
    for r in &res[1..] {
        assert_ne!(r.flag, Flag::Inside, "{r:?}");
        assert!(r.gs_n_m.is_nan() && r.a_um.is_nan());
    }
    // The CSV marks them and leaves their values empty.
    let csv = results_csv(&res, Observables::AreaDeform);
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[1].contains(",true,inside,"));
    for l in &lines[2..] {
        assert!(l.contains(",false,outside,,,,,"), "{l}");
    }
    // Inside: the noise propagated through the Jacobian is positive, the total is the root
    // sum of squares, and E = 3 Gs / t.
    let r = res[0];
    assert!(r.gs_rel_noise > 0.0);
    let rss = r.gs_rel_interp.hypot(r.gs_rel_noise);
    // Same arithmetic, different order: round-off of a few eps.
    assert!((r.gs_rel_total - rss).abs() <= 1e-15 * rss.max(1.0));
    assert!((r.emodulus_kpa - 3.0 * r.gs_n_m / 0.5e-6 / 1e3).abs() < 1e-12 * r.emodulus_kpa);
}

#[test]
fn events_interpolated_from_unconverged_nodes_get_a_note() {
    // A table node whose hold ran out of time (`converged = false`) is the shape at the time
    // limit, not a steady one: an event whose bicubic stencil (4 x 4 nodes) includes it keeps
    // its values and gets a note; one whose stencil does not, none.
    let s = lin_axis(0.1, 0.4, 8);
    let ca = log_axis(0.05, 0.5, 8);
    let mut t = synthetic(&s, &ca, poly);
    // The node (s[6], ca[6]), near the table's top corner.
    t.rows[6 * ca.len() + 6].converged = false;
    let ev = poly_event;
    // Inside the cell [s5, s6] x [ca5, ca6] (its stencil spans nodes 4..8), and in the cell
    // [s1, s2] x [ca1, ca2] (stencil 0..4).
    let near = ev(0.5 * (s[5] + s[6]), (ca[5] * ca[6]).sqrt());
    let far = ev(0.5 * (s[1] + s[2]), (ca[1] * ca[2]).sqrt());
    let opts = InvertOptions {
        physical: phys(),
        observables: Observables::AreaDeform,
        noise: [0.0, 0.0],
        thickness_um: None,
    };
    let res = invert_events(&t, &[near, far], &opts);
    assert_eq!(res[0].flag, Flag::Inside);
    assert_eq!(res[0].unconverged_nodes, 1, "{:?}", res[0]);
    assert!(res[0].gs_n_m.is_finite());
    assert_eq!(res[1].unconverged_nodes, 0, "{:?}", res[1]);
    let csv = results_csv(&res, Observables::AreaDeform);
    let lines: Vec<&str> = csv.lines().collect();
    assert!(lines[1].contains("did not reach the steady state"), "{csv}");
    assert!(!lines[2].contains("steady state"), "{csv}");
}

/// The linearized noise of `ln Ca` for a noise in one observable (`sigma_a` on the area in
/// um^2, or `sigma_d` on the deformation) against the change of the inverted `ln Ca` when that
/// observable moves by its sigma (first order: the second-order term is ~ sigma^2).
fn check_noise_against_finite_difference(sigma_a: f64, sigma_d: f64) {
    let s = lin_axis(0.1, 0.4, 5);
    let ca = log_axis(0.05, 0.5, 6);
    let t = synthetic(&s, &ca, poly);
    let (f, g) = poly(0.27, 0.15);
    let opts = InvertOptions {
        physical: phys(),
        observables: Observables::AreaDeform,
        noise: [sigma_a, sigma_d],
        thickness_um: None,
    };
    let inv = |area_um: f64, deform: f64| {
        invert_events(&t, &[Event::area_deform(area_um, deform)], &opts)[0]
    };
    let r0 = inv(f * 400.0, g);
    let r1 = inv(f * 400.0 + sigma_a, g + sigma_d);
    let d = (r1.ca / r0.ca).ln().abs();
    assert!(d > 0.0);
    // Relative agreement to O(sigma / value) ~ 1e-5, slack 100.
    assert!(
        (d / r0.gs_rel_noise - 1.0).abs() < 1e-3,
        "{d} vs {}",
        r0.gs_rel_noise
    );
}

#[test]
fn noise_propagation_matches_finite_differences_of_the_inverse() {
    // A noise in the area only: 1e-3 um^2 on an area of ~ 110 um^2.
    check_noise_against_finite_difference(1e-3, 0.0);
}

#[test]
fn deformation_noise_propagation_matches_finite_differences_of_the_inverse() {
    // A noise in the deformation only, relative 1e-6: the inversion works on ln(deform) (every
    // node positive), so the noise enters as sigma_D / D; the finite difference moves D itself.
    let (_, g) = poly(0.27, 0.15);
    check_noise_against_finite_difference(0.0, 1e-6 * g);
}

#[test]
fn direct_interpolant_reproduces_the_nodes_and_the_inverse_lands_on_them() {
    let s = lin_axis(0.1, 0.4, 4);
    let ca = log_axis(0.05, 0.5, 5);
    let t = synthetic(&s, &ca, smooth);
    let it = t.interpolant();
    for (k, row) in t.rows.iter().enumerate() {
        for order in [Order::Linear, Order::Cubic] {
            let e = it.evaluate(row.a_over_w, row.ca.ln(), order);
            // Lagrange weights at a node are 1 and 0 up to round-off; the deformation is on
            // the log scale (every node positive).
            assert_eq!(t.deform_scale(), DeformScale::Log);
            assert!((e.value[0] - row.area_over_w2).abs() < 1e-15, "{k}");
            assert!((e.value[1] - row.deform.ln()).abs() < 1e-14, "{k}");
            match it.invert([row.area_over_w2, row.deform.ln()], order) {
                Inversion::Inside { s, l, .. } => {
                    assert!((s - row.a_over_w).abs() < 1e-12 && (l - row.ca.ln()).abs() < 1e-10);
                }
                other => panic!("node {k}: {other:?}"),
            }
        }
    }
}

#[test]
fn table_files_round_trip_exactly() {
    let dir = tmpdir("rt");
    let t = synthetic(&lin_axis(0.1, 0.4, 3), &log_axis(0.05, 0.5, 4), smooth);
    t.write(&dir).unwrap();
    let back = Table::read(&dir).unwrap();
    assert_eq!(back.rows, t.rows);
    assert_eq!(back.a_over_w, t.a_over_w);
    // A row out of grid order is refused, naming the line.
    let csv = std::fs::read_to_string(dir.join("table.csv")).unwrap();
    let mut lines: Vec<&str> = csv.lines().collect();
    lines.swap(1, 2);
    std::fs::write(dir.join("table.csv"), lines.join("\n") + "\n").unwrap();
    let e = Table::read(&dir).unwrap_err().to_string();
    assert!(e.contains("line 2"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A small independent reader of dclab's LUT text format (the rules of its `load_mtext`):
/// the JSON between `# BEGIN METADATA` and `# END METADATA` (each line without its leading
/// `#`), the last comment line before the data as the tab-separated header, then the rows.
fn read_dclab(text: &str) -> (serde_json::Value, Vec<String>, Vec<Vec<f64>>) {
    let mut json = String::new();
    let (mut in_json, mut header, mut rows) = (false, String::new(), Vec::new());
    for line in text.lines() {
        if line.trim().is_empty() {
            continue;
        }
        if line.starts_with('#') {
            if line.starts_with("# BEGIN METADATA") {
                in_json = true;
                continue;
            }
            if line.starts_with("# END METADATA") {
                in_json = false;
            } else if in_json {
                json.push_str(line.trim_start_matches('#').trim());
                json.push('\n');
                continue;
            }
            header = line.trim_start_matches(['#', ' ']).to_string();
            continue;
        }
        rows.push(
            line.split_whitespace()
                .map(|v| v.parse().unwrap())
                .collect(),
        );
    }
    let cols = header.trim().split('\t').map(String::from).collect();
    (serde_json::from_str(&json).unwrap(), cols, rows)
}

#[test]
fn dclab_export_reads_back_with_its_metadata_and_columns() {
    let s = lin_axis(0.15, 0.35, 3);
    let ca = log_axis(0.05, 0.5, 4);
    let t = synthetic(&s, &ca, smooth);
    let d = DclabExport {
        channel_width_um: 20.0,
        flow_rate_uls: 0.04,
        viscosity_mpas: 15.0,
        thickness_um: 0.8,
        identifier: "shell-test".into(),
    };
    let (meta, cols, rows) = read_dclab(&export_text(&t, &d).unwrap());
    assert_eq!(cols, ["area_um [um^2]", "deform", "emodulus [kPa]"]);
    for (k, v) in [
        ("channel_width_unit", "um"),
        ("flow_rate_unit", "uL/s"),
        ("fluid_viscosity_unit", "mPa s"),
        ("identifier", "shell-test"),
    ] {
        assert_eq!(meta[k].as_str(), Some(v), "{k}");
    }
    assert_eq!(meta["channel_width"].as_f64(), Some(20.0));
    assert_eq!(meta["flow_rate"].as_f64(), Some(0.04));
    assert_eq!(meta["fluid_viscosity"].as_f64(), Some(15.0));
    assert_eq!(meta["shell_thickness"].as_f64(), Some(0.8));
    assert_eq!(rows.len(), t.rows.len());
    for (r, row) in rows.iter().zip(&t.rows) {
        // Written with 11 significant digits: relative 1e-10.
        let rel = |a: f64, b: f64| (a / b - 1.0).abs() < 1e-10;
        assert!(rel(r[0], row.area_over_w2 * 400.0));
        assert!(rel(r[1], row.deform));
        // E = 3 Gs / t in kPa, Gs from SI units.
        assert!(
            rel(r[2], 3.0 * gs_si(row.ca) / 0.8e-6 / 1e3),
            "{} vs {}",
            r[2],
            gs_si(row.ca)
        );
    }
}

fn spec_err(text: &str) -> String {
    LutSpec::parse(Path::new("/tmp/t.toml"), text)
        .unwrap_err()
        .to_string()
}

#[test]
fn table_file_errors_name_the_key() {
    let ok = "[axes]\na_over_w = [0.2, 0.3]\nca = [0.1, 0.2]\n";
    let s = LutSpec::parse(Path::new("/tmp/t.toml"), ok).unwrap();
    assert_eq!(s.points().len(), 4);
    assert_eq!(s.scene, "duct");
    for (text, want) in [
        (format!("colour = 1\n{ok}"), "unknown key `colour`"),
        ("[axes]\na_over_w = [0.2, 0.3]\nca = { from = 0.1, to = 0.2, steps = 0 }\n".into(), "axes.ca"),
        ("[axes]\na_over_w = [0.2, 0.3]\nca = { from = 0.1, to = 0.2, steps = 3, spacing = \"cubic\" }\n".into(), "axes.ca: spacing"),
        ("[axes]\na_over_w = [0.2, 0.6]\nca = [0.1, 0.2]\n".into(), "axes.a_over_w: 0.6"),
        ("[axes]\na_over_w = [0.3, 0.2]\nca = [0.1, 0.2]\n".into(), "strictly increasing"),
        ("[axes]\na_over_w = [0.2, 0.3]\nca = [0.1]\n".into(), "at least 2"),
        ("[axes]\na_over_w = [0.2, 0.3]\nca = [0.1, 0.2]\nwidth = 3\n".into(), "axes.width"),
        (format!("{ok}[set]\n\"flow.ca\" = 0.1\n"), "set.flow.ca"),
        (format!("scene = \"S4\"\n{ok}"), "not a straight square duct"),
        (format!("scene = \"D6\"\n{ok}"), "measure = \"throat\""),
        (format!("measure = \"throat\"\n{ok}"), "not a square duct with an analytic constriction"),
        (format!("measure = \"throat\"\nscene = \"S4\"\n{ok}"), "not a square duct with an analytic constriction"),
        (format!("measure = \"throat\"\nscene = \"D6\"\n{ok}[set]\n\"geometry.gap\" = 1.2\n"), "set.geometry.gap"),
        (format!("measure = \"throat\"\nscene = \"D6\"\n{ok}[set]\n\"output.sections\" = [1.0]\n"), "set.output.sections"),
        (format!("measure = \"throat\"\nscene = \"D6\"\n{ok}[dclab]\nchannel_width_um = 20\nflow_rate_uls = 1\nviscosity_mpas = 1\nthickness_um = 1\n"), "[dclab]: the dclab export is of steady tables only"),
        (format!("{ok}[dclab]\nchannel_width_um = 20\n"), "dclab.flow_rate_uls"),
        (format!("{ok}[dclab]\nchannel_width_um = -20\nflow_rate_uls = 1\nviscosity_mpas = 1\nthickness_um = 1\n"), "dclab.channel_width_um"),
        (format!("measure = \"passage\"\n{ok}"), "measure = \"passage\""),
    ] {
        let e = spec_err(&text);
        assert!(e.contains(want), "`{want}` not in: {e}");
    }
    // A scene key that does not exist fails with the scene's own message.
    let e = spec_err(&format!("{ok}[set]\n\"membrane.colour\" = 1\n"));
    assert!(e.contains("membrane.colour"), "{e}");
}

#[test]
fn the_sweep_of_a_table_sets_the_duct_side_and_ca_of_each_point() {
    let dir = tmpdir("plan");
    let text = "fidelity = \"draft\"\n[axes]\na_over_w = [0.2, 0.25]\nca = { from = 0.1, to = 0.4, steps = 3, spacing = \"log\" }\n";
    let spec = LutSpec::parse(&dir.join("t.toml"), text).unwrap();
    let plan = build::plan(&spec, &dir).unwrap();
    assert_eq!(plan.points.len(), 6);
    for (p, (s, ca)) in plan.points.iter().zip(spec.points()) {
        let g = &p.resolved.geometry;
        assert_eq!(g.height, 1.0 / s);
        assert_eq!(g.depth, 1.0 / s);
        assert_eq!(p.resolved.flow.ca, ca);
        assert_eq!(p.resolved.flow.mean_velocity, 1.0);
        // W = 5 > 4: the section's Chebyshev counts grow with W (17 x 5/4 -> 23, odd).
        let want = if s == 0.2 { 23 } else { 17 };
        assert_eq!(p.resolved.resolution.global_ny, want);
        assert_eq!(p.resolved.resolution.global_nz, want);
    }
    // The middle Ca of the log range is the geometric mean.
    assert!((spec.ca[1] - 0.2).abs() < 1e-15);
    // Nothing is written by planning.
    assert!(!dir.join("runs").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn grid_counts_in_the_tables_set_are_scaled_with_the_side_unless_scaling_is_off() {
    let dir = tmpdir("plan-set");
    for (scale, want) in [("true", [27, 21]), ("false", [21, 21])] {
        let text = format!(
            "fidelity = \"draft\"\nscale_grid = {scale}\n[axes]\na_over_w = [0.2, 0.25]\nca = [0.1, 0.2]\n[set]\n\"resolution.global_ny\" = 21\n\"resolution.global_nz\" = 21\n"
        );
        let spec = LutSpec::parse(&dir.join("t.toml"), &text).unwrap();
        let plan = build::plan(&spec, &dir).unwrap();
        for (p, (s, _)) in plan.points.iter().zip(spec.points()) {
            // W = 5: 21 x 5/4 = 26.25 -> 27 (odd); W = 4 is the base side: as given.
            let n = if s == 0.2 { want[0] } else { want[1] };
            let r = &p.resolved.resolution;
            assert_eq!(
                (r.global_ny, r.global_nz),
                (n, n),
                "scale_grid = {scale}, a/W = {s}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// A throat table's point is the base constriction scaled by `s = W / H_0` as a whole (a
/// similarity: walls, capsule start and end, grid), measured at the crossing of `x_c = 0`.
#[test]
fn the_sweep_of_a_throat_table_scales_the_whole_constriction_with_the_side() {
    let dir = tmpdir("plan-throat");
    let text = "measure = \"throat\"\nscene = \"D6\"\nfidelity = \"draft\"\n[axes]\na_over_w = [0.2, 0.25, 0.3]\nca = [0.1, 0.3]\n";
    let spec = LutSpec::parse(&dir.join("t.toml"), text).unwrap();
    let base = spec.base_scene().unwrap();
    let plan = build::plan(&spec, &dir).unwrap();
    assert_eq!(plan.points.len(), 6);
    for (p, (a, ca)) in plan.points.iter().zip(spec.points()) {
        let sc = &p.resolved;
        let s = 1.0 / a / base.geometry.height;
        let (g, g0) = (&sc.geometry, &base.geometry);
        assert_eq!(sc.flow.ca, ca);
        assert_eq!((g.height, g.depth), (1.0 / a, 1.0 / a));
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-12 * y.abs().max(1.0);
        assert!(close(g.length, g0.length * s) && close(g.gap, g0.gap * s));
        assert!(close(g.constriction_length, g0.constriction_length * s));
        // The walls are the base walls scaled: at x s they are s times the base's at x.
        for k in 0..=40 {
            let x = -0.5 * g0.length + g0.length * k as f64 / 40.0;
            let (b0, t0) = g0.walls_at(x);
            let (b, t) = g.walls_at(x * s);
            assert!(close(b, b0 * s) && close(t, t0 * s), "x = {x}");
        }
        assert!(close(sc.capsule.x, base.capsule.x * s));
        assert!(close(sc.protocol.x_end, 0.25 * g0.constriction_length * s));
        assert_eq!(sc.output.sections, [0.0]);
        // W = 5 > 4 (a/W = 0.2): the grid grows with the scale in all three directions.
        let r = &sc.resolution;
        if a == 0.2 {
            assert_eq!((r.global_nx, r.global_ny, r.global_nz), (80, 23, 23));
        } else {
            assert_eq!((r.global_ny, r.global_nz), (17, 17));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The throat pair: events of perimeter [um] and velocity [m/s] on a table that is cubic in
/// `(a/W, ln Ca)` invert exactly, through the units `P = (P/W) W` and `V = (V/U) U` with
/// `U = Q / W^2` = 0.1 m/s; their noise propagates in those units (against finite differences
/// of the inverse); the output names the pair's columns.
#[test]
fn perimeter_velocity_events_invert_through_their_units() {
    // P/W = 2 pi s (1 + 0.3 s + 0.02 l), V/U = 1.8 - 0.9 s + 0.04 l: cubic, det J > 0.
    let pv = |s: f64, ca: f64| {
        let l = ca.ln();
        (
            2.0 * std::f64::consts::PI * s * (1.0 + 0.3 * s + 0.02 * l),
            1.8 - 0.9 * s + 0.04 * l,
        )
    };
    let mut t = synthetic(&lin_axis(0.15, 0.35, 6), &log_axis(0.05, 0.6, 7), |_, _| {
        (1.0, 0.1)
    });
    for r in t.rows.iter_mut() {
        (r.perimeter_over_w, r.v_cap_over_u) = pv(r.a_over_w, r.ca);
    }
    let u = phys().mean_velocity_m_s();
    assert!((u - 0.1).abs() < 1e-15);
    let (sigma_p, sigma_v) = (0.2, 0.003);
    let opts = InvertOptions {
        physical: phys(),
        observables: Observables::PerimeterVelocity,
        noise: [sigma_p, sigma_v],
        thickness_um: None,
    };
    let ev = |s: f64, ca: f64| {
        let (p, v) = pv(s, ca);
        Event {
            values: [p * 20.0, v * u],
        }
    };
    let inv = |e: Event| invert_events(&t, &[e], &opts)[0];
    let (s0, c0) = (0.27, 0.17);
    let r = inv(ev(s0, c0));
    assert_eq!(r.flag, Flag::Inside);
    // The table is cubic, so the interpolant is exact: only Newton's residual (1e-13, scaled)
    // times the Jacobian's condition (~1e2) and round-off remain, far below 1e-10.
    assert!((r.a_over_w - s0).abs() < 1e-10, "{}", r.a_over_w);
    assert!((r.ca / c0 - 1.0).abs() < 1e-10, "{}", r.ca);
    assert!((r.gs_n_m / gs_si(c0) - 1.0).abs() < 1e-10);
    // Noise: |d ln Ca / dP| sigma_P and |d ln Ca / dV| sigma_V by central differences.
    let e0 = ev(s0, c0);
    let dl = |i: usize, h: f64| {
        let (mut a, mut b) = (e0, e0);
        a.values[i] += h;
        b.values[i] -= h;
        (inv(a).ca.ln() - inv(b).ca.ln()) / (2.0 * h)
    };
    // The steps are ~3e-6 of P (36 um) and ~7e-6 of V (0.15 m/s): the central differences'
    // h^2 error is ~1e-11 relative, Newton's ~1e-13 residual in ln Ca over 2h adds ~1e-9 of
    // the derivatives (order 1 per um, ~250 per m/s); 1e-5 is margin.
    let want = (dl(0, 1e-4) * sigma_p).hypot(dl(1, 1e-6) * sigma_v);
    assert!(
        (r.gs_rel_noise / want - 1.0).abs() < 1e-5,
        "{} vs {want}",
        r.gs_rel_noise
    );
    let csv = results_csv(&[r], Observables::PerimeterVelocity);
    assert!(
        csv.starts_with("event,perimeter_um,velocity_m_s,in_table"),
        "{csv}"
    );
    // The events file of the pair: its columns are required, a velocity must be positive.
    let dir = tmpdir("pv-events");
    let p = dir.join("e.csv");
    std::fs::write(&p, "perimeter_um,velocity_m_s\n40,0.15\n").unwrap();
    let got = read_events(&p, Observables::PerimeterVelocity).unwrap();
    assert_eq!(got[0].values, [40.0, 0.15]);
    std::fs::write(&p, "perimeter_um,velocity_m_s\n40,0\n").unwrap();
    let e = read_events(&p, Observables::PerimeterVelocity)
        .unwrap_err()
        .to_string();
    assert!(e.contains("velocity_m_s"), "{e}");
    let e = read_events(&p, Observables::AreaDeform)
        .unwrap_err()
        .to_string();
    assert!(e.contains("area_um"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_events_are_refused_naming_the_column_and_nothing_is_written() {
    let dir = tmpdir("events");
    let check = |name: &str, text: &str, line: Option<usize>, column: Option<&str>| {
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        match read_events(&p, Observables::AreaDeform) {
            Err(DriverError::Events {
                line: l, column: c, ..
            }) => {
                assert_eq!(l, line, "{name}");
                assert_eq!(c.as_deref(), column, "{name}");
            }
            other => panic!("{name}: {other:?}"),
        }
    };
    check(
        "missing.csv",
        "area_um,circ\n50,0.9\n",
        None,
        Some("deform"),
    );
    check(
        "negative.csv",
        "area_um,deform\n50,0.01\n-3,0.02\n",
        Some(3),
        Some("area_um"),
    );
    check(
        "nan.csv",
        "deform,area_um\nNaN,50\n",
        Some(2),
        Some("deform"),
    );
    check(
        "text.csv",
        "area_um,deform\n50,abc\n",
        Some(2),
        Some("deform"),
    );
    let ok = dir.join("ok.csv");
    std::fs::write(&ok, "index,area_um,deform\n1, 50.5 ,0.02\n").unwrap();
    assert_eq!(
        read_events(&ok, Observables::AreaDeform).unwrap(),
        [Event::area_deform(50.5, 0.02)]
    );

    // Through the command: exit code 2, the message names the column, no output file.
    let t = synthetic(&lin_axis(0.1, 0.4, 4), &log_axis(0.05, 0.5, 4), poly);
    let tdir = dir.join("table");
    t.write(&tdir).unwrap();
    let bin = env!("CARGO_BIN_EXE_capsule-constriction");
    let out = dir.join("missing.gs.csv");
    let o = std::process::Command::new(bin)
        .args([
            "invert",
            dir.join("missing.csv").to_str().unwrap(),
            "--table",
        ])
        .arg(&tdir)
        .args([
            "--width",
            "20",
            "--flow-rate",
            "0.04",
            "--viscosity",
            "15",
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(err.contains("column `deform`"), "{err}");
    assert!(!out.exists());
    // Units absent: refused by the command line, nothing written.
    let o = std::process::Command::new(bin)
        .args(["invert", ok.to_str().unwrap(), "--table"])
        .arg(&tdir)
        .args(["--width", "20", "--viscosity", "15", "-o"])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--flow-rate"));
    assert!(!out.exists());
    // A good file: the CSV and the figure.
    let (f, g) = poly(0.25, 0.2);
    std::fs::write(&ok, format!("area_um,deform\n{},{g}\n", f * 400.0)).unwrap();
    let o = std::process::Command::new(bin)
        .args(["invert", ok.to_str().unwrap(), "--table"])
        .arg(&tdir)
        .args([
            "--width",
            "20",
            "--flow-rate",
            "0.04",
            "--viscosity",
            "15",
            "--noise-area",
            "1",
            "-o",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&out).unwrap();
    let row: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
    let gs: f64 = row[8].parse().unwrap();
    // Exact interpolant (cubic table): Newton's residual only, 1e-9.
    assert!((gs / gs_si(0.2) - 1.0).abs() < 1e-9, "{gs}");
    assert!(dir.join("missing.gs_isoelastics.png").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
#[ignore = "runs four duct steady states at draft fidelity (minutes); docs/lut.md lists it"]
fn tiny_real_table_runs_end_to_end() {
    // cargo test --profile ci -p capsule-constriction --test lut -- --ignored
    let dir = tmpdir("real");
    let file = dir.join("tiny.toml");
    std::fs::write(
        &file,
        "name = \"tiny\"\nfidelity = \"draft\"\n[axes]\na_over_w = [0.25, 0.3]\nca = [0.1, 0.3]\n\
         [set]\n\"output.plots\" = false\n\"output.vtk_every\" = 0\n\"protocol.hold_max_time\" = 3.0\n\
         [dclab]\nchannel_width_um = 20\nflow_rate_uls = 0.04\nviscosity_mpas = 15\nthickness_um = 1\n",
    )
    .unwrap();
    let out = dir.join("table");
    let bin = env!("CARGO_BIN_EXE_capsule-constriction");
    let o = std::process::Command::new(bin)
        .args(["lut", file.to_str().unwrap(), "--quiet", "--out"])
        .arg(&out)
        .env("RAYON_NUM_THREADS", "1")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let t = Table::read(&out).unwrap();
    assert_eq!(t.rows.len(), 4);
    for r in &t.rows {
        println!(
            "a/W = {}, Ca = {}: A/W^2 = {:.6}, deform = {:.6}, P/W = {:.6}, V/U = {:.5}, t = {}, converged {}",
            r.a_over_w,
            r.ca,
            r.area_over_w2,
            r.deform,
            r.perimeter_over_w,
            r.v_cap_over_u,
            r.t_steady,
            r.converged
        );
        // A deformed capsule: positive deformation, area near pi (a/W)^2 (within 20 %).
        assert!(r.deform > 0.0 && r.deform < 0.5);
        let disc = std::f64::consts::PI * r.a_over_w * r.a_over_w;
        assert!((r.area_over_w2 / disc - 1.0).abs() < 0.2);
    }
    // Softer capsule (larger Ca), same size: more deformed.
    assert!(t.rows[1].deform > t.rows[0].deform && t.rows[3].deform > t.rows[2].deform);
    // The export reads back, one row per point.
    let (meta, cols, rows) =
        read_dclab(&std::fs::read_to_string(out.join("dclab_lut.txt")).unwrap());
    assert_eq!(cols.len(), 3);
    assert_eq!(rows.len(), 4);
    assert_eq!(meta["channel_width"].as_f64(), Some(20.0));
    // Inverting a node's own observables returns the node (exact at nodes, Newton's 1e-9).
    let opts = InvertOptions {
        physical: phys(),
        observables: Observables::AreaDeform,
        noise: [0.0, 0.0],
        thickness_um: None,
    };
    for r in &t.rows {
        let ev = Event::area_deform(r.area_over_w2 * 400.0, r.deform);
        let res = invert_events(&t, &[ev], &opts)[0];
        assert_eq!(res.flag, Flag::Inside);
        assert!(
            (res.ca / r.ca - 1.0).abs() < 1e-9 && (res.a_over_w / r.a_over_w - 1.0).abs() < 1e-9
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// dclab itself reads the export and interpolates it: `register_lut` on the exported file, then
/// `get_emodulus` (linear interpolation on a triangulation of the table's points in the
/// normalized `(area_um, deform)` plane) on events drawn inside a synthetic 16 x 16 table,
/// against our bicubic inversion of the same events and the closed form they were drawn from.
/// Needs a Python with dclab: `scripts/dclab-check.sh` makes one in `target/dclab-venv` and runs
/// this test with `DCLAB_PYTHON` pointing at it.
#[test]
#[ignore = "needs Python with dclab (scripts/dclab-check.sh)"]
fn dclab_register_lut_loads_the_export_and_agrees_with_our_inversion() {
    let python = std::env::var("DCLAB_PYTHON").unwrap_or_else(|_| "python3".into());
    let dir = tmpdir("dclab");
    let thickness = 1.0;
    let mut worst = Vec::new();
    for n in [16, 32] {
        let s = lin_axis(0.1, 0.4, n);
        let ca = log_axis(0.05, 0.6, n);
        let t = synthetic(&s, &ca, smooth);
        let d = DclabExport {
            channel_width_um: 20.0,
            flow_rate_uls: 0.04,
            viscosity_mpas: 15.0,
            thickness_um: thickness,
            identifier: "capsule-constriction-dclab-check".into(),
        };
        let lut = dir.join("lut.txt");
        std::fs::write(&lut, export_text(&t, &d).unwrap()).unwrap();
        // Fifty events inside the table (a tenth of each range away from its edges).
        let mut rng = Lcg(2026);
        let mut events = Vec::new();
        let mut exact = Vec::new();
        for _ in 0..50 {
            let s0 = 0.1 + 0.3 * (0.1 + 0.8 * rng.next());
            let c0 = (0.05f64.ln() + 12f64.ln() * (0.1 + 0.8 * rng.next())).exp();
            let (f, g) = smooth(s0, c0);
            events.push(Event::area_deform(f * 400.0, g));
            exact.push(3.0 * gs_si(c0) / (thickness * 1e-6) / 1e3);
        }
        let ours = invert_events(
            &t,
            &events,
            &InvertOptions {
                physical: phys(),
                observables: Observables::AreaDeform,
                noise: [0.0, 0.0],
                thickness_um: Some(thickness),
            },
        );
        let areas: Vec<String> = events
            .iter()
            .map(|e| format!("{:.17e}", e.values[0]))
            .collect();
        let defs: Vec<String> = events
            .iter()
            .map(|e| format!("{:.17e}", e.values[1]))
            .collect();
        let script = format!(
            "import numpy as np\n\
         from dclab.features import emodulus as em\n\
         em.register_lut(r'{lut}')\n\
         e = em.get_emodulus(deform=np.array([{defs}]), area_um=np.array([{areas}]),\n\
             medium=15.0, channel_width=20.0, flow_rate=0.04, px_um=0.0, temperature=None,\n\
             visc_model=None, lut_data='capsule-constriction-dclab-check')\n\
         print('\\n'.join(repr(float(v)) for v in e))\n",
            lut = lut.display(),
            defs = defs.join(", "),
            areas = areas.join(", "),
        );
        let o = std::process::Command::new(&python)
            .args(["-W", "ignore", "-c", &script])
            .output()
            .expect("running DCLAB_PYTHON");
        assert!(
            o.status.success(),
            "dclab failed: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        let theirs: Vec<f64> = String::from_utf8_lossy(&o.stdout)
            .lines()
            .map(|l| l.trim().parse().unwrap())
            .collect();
        assert_eq!(theirs.len(), events.len());
        let (mut worst_ours, mut worst_theirs, mut worst_diff) = (0.0f64, 0.0f64, 0.0f64);
        let mut errs_theirs = Vec::new();
        for ((r, &e_d), &e_x) in ours.iter().zip(&theirs).zip(&exact) {
            assert_eq!(r.flag, Flag::Inside);
            assert!(
                e_d.is_finite(),
                "dclab left an interior event without a value"
            );
            worst_ours = worst_ours.max((r.emodulus_kpa / e_x - 1.0).abs());
            worst_theirs = worst_theirs.max((e_d / e_x - 1.0).abs());
            errs_theirs.push((e_d / e_x - 1.0).abs());
            worst_diff = worst_diff.max((e_d / r.emodulus_kpa - 1.0).abs());
        }
        errs_theirs.sort_by(f64::total_cmp);
        let median_theirs = errs_theirs[errs_theirs.len() / 2];
        println!(
            "{n} x {n} table: largest relative error of E: ours {worst_ours:.2e}, dclab \
             {worst_theirs:.2e} (median {median_theirs:.2e}); largest dclab/ours - 1: \
             {worst_diff:.2e}"
        );
        // Ours is the bicubic inversion over (a/W, ln Ca): fourth order.
        assert!(worst_ours < 1e-3, "ours {worst_ours:.2e}");
        worst.push((median_theirs, worst_theirs));
    }
    // dclab interpolates E itself (proportional to 1/Ca) linearly on a Delaunay triangulation
    // of the points in the normalized (area, deform) plane: second order where the table is
    // well conditioned, and slower where the isoelastics crowd (here small capsules at large
    // Ca, where deform saturates with Ca: the largest error, 4.7e-2 at 16 x 16, falls to only
    // 1.6e-2 at 32 x 32; the median from 3.9e-3 to 7.7e-4). Halving the spacing must cut dclab's median error by about 4
    // (asserted > 3): dclab's values converge to ours, so the export's units, columns and
    // conversion are read as we mean them (a mismatch would not converge).
    assert!(worst[0].1 < 1e-1, "dclab largest {:.2e}", worst[0].1);
    assert!(
        worst[0].0 / worst[1].0 > 3.0,
        "dclab (median, largest) errors {worst:?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The table files in `scenes/` plan (every run resolved and validated, nothing written) with
/// the grids docs/lut.md and docs/results/lut describe.
#[test]
fn the_table_files_in_scenes_plan() {
    let scenes = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    let d = tmpdir("scene-tables");
    for (file, n_aw, n_ca) in [
        ("lut-rtdc-20um.toml", 10, 15),
        ("lut-rtdc-20um-small.toml", 5, 4),
        ("lut-rtdc-20um-check.toml", 4, 3),
        ("lut-rtdc-20um-ca-line.toml", 2, 13),
        ("lut-rtdc-20um-random.toml", 4, 3),
        ("lut-rtdc-20um-13.toml", 10, 13),
        ("lut-rtdc-20um-random-full.toml", 4, 3),
        ("lut-d6-throat.toml", 3, 4),
        ("lut-d6-throat-check.toml", 2, 3),
        ("lut-d6-throat-random.toml", 4, 3),
        ("lut-d6-throat-fine.toml", 4, 8),
    ] {
        let spec = LutSpec::read(&scenes.join(file)).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!((spec.a_over_w.len(), spec.ca.len()), (n_aw, n_ca), "{file}");
        let out = d.join(file);
        let p = build::plan(&spec, &out).unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(p.points.len(), n_aw * n_ca, "{file}");
        assert!(!out.exists(), "planning writes nothing");
    }
    // The check runs sit at the centres of the small table's cells.
    let small = LutSpec::read(&scenes.join("lut-rtdc-20um-small.toml")).unwrap();
    let check = LutSpec::read(&scenes.join("lut-rtdc-20um-check.toml")).unwrap();
    for (i, a) in check.a_over_w.iter().enumerate() {
        assert!((a - 0.5 * (small.a_over_w[i] + small.a_over_w[i + 1])).abs() < 1e-12);
    }
    for (i, c) in check.ca.iter().enumerate() {
        assert!((c - (small.ca[i] * small.ca[i + 1]).sqrt()).abs() < 1e-12 * c);
    }
    // The random check's points are inside the small table and on none of its nodes.
    let random = LutSpec::read(&scenes.join("lut-rtdc-20um-random.toml")).unwrap();
    let inside = |v: f64, axis: &[f64]| {
        v > axis[0] && v < axis[axis.len() - 1] && axis.iter().all(|n| (v - n).abs() > 1e-3 * n)
    };
    assert!(random.a_over_w.iter().all(|&a| inside(a, &small.a_over_w)));
    assert!(random.ca.iter().all(|&c| inside(c, &small.ca)));
    // The 13-Ca table is the full table's runs without its two largest Ca: the same values to
    // the bit (so the same run directories), and the full random check lies inside the full
    // table's range.
    let full = LutSpec::read(&scenes.join("lut-rtdc-20um.toml")).unwrap();
    let t13 = LutSpec::read(&scenes.join("lut-rtdc-20um-13.toml")).unwrap();
    assert_eq!(t13.a_over_w, full.a_over_w);
    assert_eq!(t13.ca, full.ca[..13]);
    let rf = LutSpec::read(&scenes.join("lut-rtdc-20um-random-full.toml")).unwrap();
    assert!(rf.a_over_w.iter().all(|&a| inside(a, &full.a_over_w)));
    assert!(rf.ca.iter().all(|&c| inside(c, &full.ca)));
    // The throat checks: cell centres and random points of the throat table (the files write
    // 15 significant digits: 1e-12 is round-off margin).
    let throat = LutSpec::read(&scenes.join("lut-d6-throat.toml")).unwrap();
    let tc = LutSpec::read(&scenes.join("lut-d6-throat-check.toml")).unwrap();
    for (i, a) in tc.a_over_w.iter().enumerate() {
        assert!((a - 0.5 * (throat.a_over_w[i] + throat.a_over_w[i + 1])).abs() < 1e-12);
    }
    for (i, c) in tc.ca.iter().enumerate() {
        assert!((c - (throat.ca[i] * throat.ca[i + 1]).sqrt()).abs() < 1e-12 * c);
    }
    let tr = LutSpec::read(&scenes.join("lut-d6-throat-random.toml")).unwrap();
    assert!(tr.a_over_w.iter().all(|&a| inside(a, &throat.a_over_w)));
    // The fine throat table spans the same range, and both throat checks miss its nodes.
    let fine = LutSpec::read(&scenes.join("lut-d6-throat-fine.toml")).unwrap();
    let ends = |v: &[f64]| (v[0], v[v.len() - 1]);
    assert_eq!(ends(&fine.a_over_w), ends(&throat.a_over_w));
    assert_eq!(ends(&fine.ca), ends(&throat.ca));
    for check in [&tc, &tr] {
        assert!(check.a_over_w.iter().all(|&a| inside(a, &fine.a_over_w)));
        assert!(check.ca.iter().all(|&c| inside(c, &fine.ca)));
    }
    assert!(tr.ca.iter().all(|&c| inside(c, &throat.ca)));
    let _ = std::fs::remove_dir_all(&d);
}
