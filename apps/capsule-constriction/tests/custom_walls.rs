//! Custom walls from a scene: the rounded step and a tabulated CSV profile (docs/model.md,
//! Geometry), for the z-periodic channel and the duct; the errors name `geometry.profile` or
//! `geometry.corner_radius`.

use std::f64::consts::PI;
use std::path::PathBuf;

use capsule_constriction::DriverError;
use capsule_constriction::scene::{Scene, SceneSource, constriction_nx, load_scene};

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cc-walls-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn from_file(path: &std::path::Path, sets: &[&str]) -> Result<Scene, DriverError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let source = SceneSource::from_arg(path.to_str().unwrap())?;
    load_scene(&source, None, &sets)
}

fn preset(name: &str, sets: &[&str]) -> Result<Scene, DriverError> {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load_scene(&SceneSource::Preset(name.into()), None, &sets)
}

fn invalid_key(r: Result<Scene, DriverError>) -> String {
    match r {
        Err(DriverError::InvalidValue { key, .. }) => key,
        other => panic!("expected InvalidValue, got {other:?}"),
    }
}

/// S4's top wall from the formula of docs/model.md (written out here, independent of the
/// geometry crate): `y_con = 2 (h/H) + 2 (1 - h/H) sin^2(pi x / l)` for `|x| < l/2`.
fn s4_top(x: f64) -> f64 {
    if x.abs() >= 2.0 {
        2.0
    } else {
        2.0 * 0.4 + 2.0 * 0.6 * (PI * x / 4.0).sin().powi(2)
    }
}

/// S4's walls sampled at `n` points over one period `[-14, 14)` (no closing row).
fn s4_csv(n: usize) -> String {
    let mut s = String::from("# S4 sampled\nx,y_bottom,y_top\n");
    for i in 0..n {
        let x = -14.0 + 28.0 * i as f64 / n as f64;
        s.push_str(&format!("{x},{},{}\n", -s4_top(x), s4_top(x)));
    }
    s
}

#[test]
fn rounded_step_scene_resolves_like_a_constriction() {
    let s = preset("S6", &["geometry.kind=step", "geometry.corner_radius=1.5"]).unwrap();
    // Protocol defaults from l = 6 as for the sin^2 family; the x-grid floor of l as well.
    assert_eq!(s.capsule.x, -9.0);
    assert_eq!(s.protocol.x_end, 11.0);
    assert!(s.resolution.global_nx >= constriction_nx(&s.geometry));
    assert_eq!(constriction_nx(&s.geometry), 64);
    let ch = s.geometry.channel().unwrap();
    // Gap h at the throat and the full height outside the transitions.
    assert!((ch.gap(0.0) - 1.6).abs() < 1e-14);
    assert_eq!(ch.gap(8.0), 4.0);
    // The duct variant builds the same walls with side walls.
    let d = preset("D6", &["geometry.kind=step", "geometry.corner_radius=1.5"]).unwrap();
    assert!(d.geometry.side_walls());
    assert!((d.geometry.channel().unwrap().gap(0.0) - 1.6).abs() < 1e-14);
    // Too sharp a corner for the drop 1.2 (r >= 0.81), too long transitions for l = 6.
    assert_eq!(
        invalid_key(preset(
            "S6",
            &["geometry.kind=step", "geometry.corner_radius=0.5"]
        )),
        "geometry.corner_radius"
    );
    assert_eq!(
        invalid_key(preset(
            "S6",
            &["geometry.kind=step", "geometry.corner_radius=9"]
        )),
        "geometry.corner_radius"
    );
}

#[test]
fn tabulated_profile_reproduces_the_analytic_walls() {
    let dir = tmpdir("tab");
    std::fs::write(dir.join("s4.csv"), s4_csv(448)).unwrap();
    // The path is relative to the scene file's directory, not to the current one.
    let scene = dir.join("scene.toml");
    std::fs::write(
        &scene,
        "base = \"S4\"\n[geometry]\nkind = \"tabulated\"\nprofile = \"s4.csv\"\n",
    )
    .unwrap();
    let s = from_file(&scene, &[]).unwrap();
    assert!(std::path::Path::new(&s.geometry.profile).is_absolute());
    let ch = s.geometry.channel().unwrap();
    // Spline through samples 1/16 apart: the error of the periodic cubic spline is
    // (5/384) dx^4 max|y''''| = (5/384) (1/16)^4 (2.4 (pi/2)^4) = 2.9e-6 away from the kinks of
    // y'' at |x| = 2 (where the spline smooths a curvature jump: O(dx^2 |[y'']|) = 1e-2 * 0.06);
    // a bound of 5e-4 everywhere holds both.
    let mut worst: f64 = 0.0;
    for i in 0..2800 {
        let x = -14.0 + 28.0 * (i as f64 + 0.37) / 2800.0;
        worst = worst.max((ch.top_at(x)[0] - s4_top(x)).abs());
        worst = worst.max((ch.bottom_at(x)[0] + s4_top(x)).abs());
    }
    assert!(worst < 5e-4, "max wall error {worst}");
    // The narrowed part is |x| < 2 up to a sample: the protocol starts 6 before it.
    assert!(
        (s.capsule.x + 8.0).abs() <= 28.0 / 448.0 + 1e-12,
        "{}",
        s.capsule.x
    );
    assert!((s.protocol.x_end - 10.0).abs() <= 28.0 / 448.0 + 1e-12);
    assert_eq!(constriction_nx(&s.geometry), 96);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn tabulated_profile_errors_name_the_key() {
    let dir = tmpdir("bad");
    let write = |name: &str, body: &str| {
        let p = dir.join(name);
        std::fs::write(&p, body).unwrap();
        p.to_str().unwrap().to_string()
    };
    let run = |csv: &str| {
        preset(
            "S4",
            &[
                "geometry.kind=tabulated",
                &format!("geometry.profile={csv}"),
            ],
        )
    };
    let missing = dir.join("nope.csv");
    assert_eq!(
        invalid_key(run(missing.to_str().unwrap())),
        "geometry.profile"
    );
    let header = write(
        "header.csv",
        "x,bottom,top\n0,-2,2\n1,-2,2\n2,-2,2\n3,-2,2\n",
    );
    assert_eq!(invalid_key(run(&header)), "geometry.profile");
    let text = write("text.csv", "x,y_bottom,y_top\n0,-2,2\n1,-2,two\n");
    match run(&text) {
        Err(DriverError::InvalidValue { allowed, .. }) => {
            assert!(allowed.contains("line 3"), "{allowed}");
        }
        other => panic!("{other:?}"),
    }
    let back = write(
        "back.csv",
        "x,y_bottom,y_top\n0,-2,2\n2,-2,2\n1,-2,2\n5,-2,2\n9,-2,2\n",
    );
    assert_eq!(invalid_key(run(&back)), "geometry.profile");
    let cross = write(
        "cross.csv",
        "x,y_bottom,y_top\n-14,-2,2\n-1,-2,2\n0,0.5,0.4\n1,-2,2\n7,-2,2\n",
    );
    assert_eq!(invalid_key(run(&cross)), "geometry.profile");
    let long = write("long.csv", "x,y_bottom,y_top\n-14,-2,2\n0,-1,1\n20,-2,2\n");
    assert_eq!(invalid_key(run(&long)), "geometry.profile");
    assert_eq!(
        invalid_key(preset("S4", &["geometry.kind=tabulated"])),
        "geometry.profile"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn set_base_selects_the_base_preset() {
    // `--set base=S6` on the S4 preset gives S6's geometry (L = 30, l = 6), as `base = "S6"`
    // in a file does.
    let s = preset("S4", &["base=S6"]).unwrap();
    assert_eq!(
        (s.geometry.length, s.geometry.constriction_length),
        (30.0, 6.0)
    );
    assert_eq!(s.capsule.x, -9.0);
    assert_eq!(invalid_key(preset("S4", &["base=S5"])), "base");
}
