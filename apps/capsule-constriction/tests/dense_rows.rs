//! Rows by centroid position after the release (dense output) and the cross-section outputs.

use capsule_constriction::model::{RadialRelaxation, VelocityModel};
use capsule_constriction::output::Phase;
use capsule_constriction::physics::build_model;
use capsule_constriction::run::{RunOptions, read_checkpoint, run_scene};
use capsule_constriction::scene::{Scene, SceneSource, load_scene};
use std::path::PathBuf;

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cc-dense-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn scene(name: &str, sets: &[&str]) -> Scene {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load_scene(&SceneSource::Preset(name.into()), None, &sets).unwrap()
}

fn opts(dir: &std::path::Path) -> RunOptions {
    RunOptions {
        out_dir: dir.to_path_buf(),
        progress: false,
        verbose: false,
        stop_after_rows: None,
    }
}

/// Release rows: `x_c` at consecutive multiples of `dx` (to `tol_x`).
fn assert_rows_on_the_x_grid(rows: &[capsule_constriction::output::Row], dx: f64, tol_x: f64) {
    let rel: Vec<f64> = rows
        .iter()
        .filter(|r| r.phase == Phase::Release)
        .map(|r| r.x_c)
        .collect();
    assert!(rel.len() >= 5, "{} release rows", rel.len());
    // The last row may be the t_end row; every other one sits on the grid.
    for w in rel.windows(2) {
        assert!((w[1] - w[0] - dx).abs() < 2.0 * tol_x, "spacing {:?}", w);
    }
    for x in &rel {
        let k = (x / dx).round();
        assert!((x - k * dx).abs() < tol_x, "{x} not on the {dx} grid");
    }
}

#[test]
fn rows_follow_the_centroid_at_uniform_spacing() {
    // A drifting sphere (velocity 1 + 0.5 sin(1.3 t)) released at once from x = -8: the
    // rows lie at the multiples of dx = 0.05 (1e-11: the root finder stops at 1e-12 in x_c),
    // and the row's time is the time the exact centre reaches that x to the integrator's
    // accuracy: position error per unit time ~ rtol (1e-3 at draft) over 4 time units,
    // divided by the velocity (>= 0.5); 1e-2 with slack. The step is not capped by the rows:
    // fewer steps than rows.
    let d = tmpdir("mock");
    let s = scene(
        "S4",
        &[
            "output.dx=0.05",
            "output.vtk_every=0",
            "output.sections=[-6.0, -5.03]",
            "resolution.sh_degree=6",
            "protocol.hold=false",
            "protocol.x_end=-4",
        ],
    );
    let mut m = RadialRelaxation::new(2.0, 1.1, [s.capsule.x, 0.0, 0.0], [1.0, 0.0, 0.0]);
    m.drift_omega = 1.3;
    let exact = m.clone();
    let model: Box<dyn VelocityModel> = Box::new(m);
    let rep = run_scene(&s, model, &opts(&d)).unwrap();
    assert!(rep.summary.finished);
    let ck = read_checkpoint(&d).unwrap();
    assert_rows_on_the_x_grid(&ck.rows, 0.05, 1e-11);
    let last = ck.rows.last().unwrap().x_c;
    assert!((last + 4.0).abs() < 1e-11, "{last}");
    let rel: Vec<_> = ck
        .rows
        .iter()
        .filter(|r| r.phase == Phase::Release)
        .collect();
    // 4 a of travel at 0.05: 80 rows (+ the t = 0 row).
    assert!(rel.len() >= 79, "{}", rel.len());
    for r in &rel {
        let xe = exact.centre(r.t)[0];
        assert!(
            (xe - r.x_c).abs() < 1e-2,
            "t {}: {} vs exact {xe}",
            r.t,
            r.x_c
        );
    }
    assert!(
        ck.stepper.accepted < rel.len() as u64,
        "{}",
        ck.stepper.accepted
    );
    // Sections: the VTK snapshot at each position (the mock has no continuous surface, so no
    // section curves).
    for stem in ["x-6.00", "x-5.03"] {
        assert!(
            d.join(format!("sections/membrane_{stem}.vtp")).exists(),
            "{stem}"
        );
    }
    // The record of each crossing in summary.json: -6.0 is also a row (on the dx grid), -5.03
    // is not (its row is computed for the record alone). Each holds the row at the section's
    // x_c and the projected contour of the (spherical) shape there: the disc of the mock's
    // radius r(t) = 1.1 - 0.1 e^{-2 t} (to the integrator's accuracy, 1e-3 at draft).
    let sum: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
    let recs = sum["at_sections"].as_array().unwrap();
    assert_eq!(recs.len(), 2);
    for (r, x) in recs.iter().zip([-6.0, -5.03]) {
        assert_eq!(r["x"].as_f64(), Some(x));
        let row = &r["row"];
        let xc = row["x_c"].as_f64().unwrap();
        assert!((xc - x).abs() < 1e-11, "{xc}");
        let t = row["t"].as_f64().unwrap();
        assert!((exact.centre(t)[0] - x).abs() < 1e-2, "t {t}");
        let pc = &r["projected"];
        let (area, deform) = (pc["area"].as_f64().unwrap(), pc["deform"].as_f64().unwrap());
        let disc = std::f64::consts::PI * (1.1 - 0.1 * (-2.0 * t).exp()).powi(2);
        assert!((area / disc - 1.0).abs() < 2e-3, "{area} vs {disc}");
        assert!(deform.abs() < 1e-6, "{deform}");
    }
    assert!(ck.rows.iter().any(|r| (r.x_c + 6.0).abs() < 1e-11));
    assert!(!ck.rows.iter().any(|r| (r.x_c + 5.03).abs() < 1e-9));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn real_channel_release_has_rows_at_the_x_spacing_and_sections() {
    // The straight-channel preset released at once at p = 4 for 0.4 a of travel: rows at the
    // multiples of 0.05 and the three section curves of the nearly spherical capsule at
    // x_c = 0.2 (radius 1 to the small deformation of 0.2 time units at Ca = 0.3: within 0.1).
    let d = tmpdir("real");
    let s = scene(
        "channel",
        &[
            "resolution.sh_degree=4",
            "protocol.hold=false",
            "protocol.release=true",
            "protocol.x_end=0.4",
            "output.vtk_every=0",
            "output.plots=false",
            "output.sections=[0.2]",
        ],
    );
    let rep = run_scene(&s, build_model(&s).unwrap(), &opts(&d)).unwrap();
    assert!(rep.summary.finished, "{}", rep.summary.stop_reason);
    let ck = read_checkpoint(&d).unwrap();
    assert_rows_on_the_x_grid(&ck.rows, 0.05, 1e-11);
    // The run ends at the row on x_end (a multiple of dx).
    let last = ck.rows.last().unwrap().x_c;
    assert!((last - 0.4).abs() < 1e-11, "{last}");
    let text = std::fs::read_to_string(d.join("sections/section_x0.20.csv")).unwrap();
    let mut lines = text.lines();
    let first = lines.next().unwrap();
    assert!(
        first.starts_with("# t=") && first.contains("x_c=0.2"),
        "{first}"
    );
    assert_eq!(lines.next(), Some("plane,u,v"));
    let mut counts = [0usize; 3];
    for l in lines {
        let f: Vec<&str> = l.split(',').collect();
        let (u, v): (f64, f64) = (f[1].parse().unwrap(), f[2].parse().unwrap());
        let (k, cu) = match f[0] {
            "z0" => (0, 0.2),
            "y0" => (1, 0.2),
            "xc" => (2, 0.0),
            other => panic!("plane {other}"),
        };
        counts[k] += 1;
        let r = ((u - cu).powi(2) + v * v).sqrt();
        assert!((r - 1.0).abs() < 0.1, "{l}: r = {r}");
    }
    assert!(counts.iter().all(|&c| c >= 32), "{counts:?}");
    assert!(d.join("sections/membrane_x0.20.vtp").exists());
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn bad_row_spacing_and_section_lists_are_typed_errors() {
    use capsule_constriction::DriverError;
    let load = |set: &str| load_scene(&SceneSource::Preset("S4".into()), None, &[set.into()]);
    for (set, key) in [
        ("output.dx=0", "output.dx"),
        ("output.dx=-0.05", "output.dx"),
        ("output.sections=[0.0, \"a\"]", "output.sections"),
        ("output.sections=0.5", "output.sections"),
    ] {
        match load(set) {
            Err(DriverError::InvalidValue { key: k, .. }) => assert_eq!(k, key, "{set}"),
            other => panic!("{set}: {other:?}"),
        }
    }
    // Integers are numbers; the defaults are the four positions of the study.
    let s = load("output.sections=[-1, 0, 2.5]").unwrap();
    assert_eq!(s.output.sections, vec![-1.0, 0.0, 2.5]);
    let s = load("flow.ca=0.3").unwrap();
    assert_eq!(s.output.sections, vec![-1.5, 0.0, 1.5, 2.5]);
    assert!(s.output.dx <= 0.05);
}
