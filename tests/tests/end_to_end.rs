//! Cross-crate integration: the driver composed with the physics crates.

use capsule_constriction::model::VelocityModel;
use capsule_constriction::physics::{ChannelModel, ShearModel, build_model};
use capsule_constriction::run::{
    RunOptions, initial_positions, read_checkpoint, resume_run, run_scene,
};
use capsule_constriction::scene::{Scene, SceneSource, load_scene};
use std::path::PathBuf;

fn scene(name: &str, sets: &[&str]) -> Scene {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load_scene(&SceneSource::Preset(name.into()), None, &sets).unwrap()
}

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cc-e2e-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn opts(d: &std::path::Path, stop: Option<u64>) -> RunOptions {
    RunOptions {
        out_dir: d.to_path_buf(),
        progress: false,
        verbose: false,
        stop_after_rows: stop,
    }
}

#[test]
fn short_shear_run_writes_sane_outputs() {
    // p = 6, 0.1 time units: every output exists, every number is finite, the volume is
    // conserved to the discretization level (measured ~1e-5 at p = 8; 1e-3 is the bar),
    // and D(t) starts with slope gdot/2: at t = 0 the load vanishes and the sphere deforms
    // affinely; the first interval (0.01) sees the elastic response only at O(t/tau), tau ~ Ca,
    // so 5% at Ca = 0.3.
    let d = tmpdir("shear");
    let s = scene(
        "shear",
        &[
            "resolution.sh_degree=6",
            "protocol.t_end=0.1",
            "output.dt=0.01",
            "flow.ca=0.3",
        ],
    );
    let rep = run_scene(&s, build_model(&s).unwrap(), &opts(&d, None)).unwrap();
    for f in [
        "scene.toml",
        "timeseries.csv",
        "summary.json",
        "checkpoint.json",
        "membrane.pvd",
        "membrane_00000.vtp",
        "run.log",
        "area.png",
        "perimeter.png",
        "taylor.png",
        "velocity.png",
        "tensions.png",
    ] {
        assert!(d.join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(d.join("timeseries.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(lines.len(), 1 + 11);
    for l in &lines[1..] {
        for (k, cell) in l.split(',').enumerate() {
            // phi_v and eps_wall are NaN by definition in unbounded shear.
            if k == 1 || k == 7 || k == 15 {
                continue;
            }
            let v: f64 = cell.parse().unwrap();
            assert!(v.is_finite(), "{l}");
        }
    }
    assert!(
        rep.summary.volume_drift_max < 1e-3,
        "{}",
        rep.summary.volume_drift_max
    );
    let sh = rep.summary.shear.unwrap();
    assert!(
        (sh.initial_slope - 0.5).abs() < 0.025,
        "{}",
        sh.initial_slope
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn real_physics_resume_is_bit_exact() {
    let sets = [
        "resolution.sh_degree=5",
        "protocol.t_end=0.6",
        "output.dt=0.1",
        "output.checkpoint_every=2",
    ];
    let s = scene("shear", &sets);
    let (d1, d2) = (tmpdir("full"), tmpdir("split"));
    run_scene(&s, build_model(&s).unwrap(), &opts(&d1, None)).unwrap();
    run_scene(&s, build_model(&s).unwrap(), &opts(&d2, Some(3))).unwrap();
    let ck = read_checkpoint(&d2).unwrap();
    resume_run(ck, build_model(&s).unwrap(), &opts(&d2, None)).unwrap();
    let a = std::fs::read_to_string(d1.join("timeseries.csv")).unwrap();
    let b = std::fs::read_to_string(d2.join("timeseries.csv")).unwrap();
    assert_eq!(a, b);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(
        bits(&read_checkpoint(&d1).unwrap().state),
        bits(&read_checkpoint(&d2).unwrap().state)
    );
    let _ = std::fs::remove_dir_all(&d1);
    let _ = std::fs::remove_dir_all(&d2);
}

/// In a constriction the global part is a Krylov solve warm-started from the last solves
/// (three solutions of the global grid): the checkpoint keeps them in a binary file beside it,
/// so the resumed run repeats the uninterrupted one bit for bit. Without that file the first
/// solve after the resume starts from zero and converges to the same tolerance: the run then
/// agrees to the solve's tolerance, and its log says so (docs/outputs.md, `checkpoint.json`).
#[test]
fn a_resumed_constriction_run_is_bit_exact_and_without_its_solver_file_agrees_to_the_tolerance() {
    let sets = [
        "resolution.sh_degree=6",
        "resolution.global_nx=32",
        "resolution.global_ny=13",
        "resolution.global_nz=16",
        "protocol.hold_max_time=1",
        "protocol.x_end=-7",
        "output.dt=0.25",
        "output.vtk_every=0",
        "output.plots=false",
        "output.checkpoint_every=2",
    ];
    let s = scene("S4", &sets);
    let (d1, d2, d3) = (tmpdir("s4-full"), tmpdir("s4-split"), tmpdir("s4-cold"));
    run_scene(&s, build_model(&s).unwrap(), &opts(&d1, None)).unwrap();
    run_scene(&s, build_model(&s).unwrap(), &opts(&d2, Some(4))).unwrap();
    let ck = read_checkpoint(&d2).unwrap();
    let file = ck
        .solver_state
        .clone()
        .expect("a constriction keeps solver state");
    std::fs::create_dir_all(&d3).unwrap();
    for f in ["checkpoint.json", "scene.toml", "timeseries.csv"] {
        std::fs::copy(d2.join(f), d3.join(f)).unwrap();
    }
    resume_run(ck.clone(), build_model(&s).unwrap(), &opts(&d2, None)).unwrap();
    resume_run(ck, build_model(&s).unwrap(), &opts(&d3, None)).unwrap();
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let (a, b, c) = (
        read_checkpoint(&d1).unwrap(),
        read_checkpoint(&d2).unwrap(),
        read_checkpoint(&d3).unwrap(),
    );
    assert!(bits(&a.state) == bits(&b.state), "resumed state differs");
    assert_eq!(
        std::fs::read_to_string(d1.join("timeseries.csv")).unwrap(),
        std::fs::read_to_string(d2.join("timeseries.csv")).unwrap()
    );
    // A finished run keeps no solver state.
    for d in [&d1, &d2] {
        assert!(read_checkpoint(d).unwrap().solver_state.is_none());
        assert!(!d.join(&file.file).exists());
    }
    let log = std::fs::read_to_string(d3.join("run.log")).unwrap();
    assert!(log.contains("starts cold"), "{log}");
    assert_eq!(a.state.len(), c.state.len());
    let diff = a
        .state
        .iter()
        .zip(&c.state)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    eprintln!("largest coefficient difference after a cold resume: {diff:e}");
    // The global solves' tolerance is 0.1 rtol (draft: 1e-5 of the velocity); a run of a few
    // time units moves a coefficient by at most that relative error of a velocity ~1.5 over
    // t ~ 3: 5e-5. The bound is that, twice.
    assert!(diff > 0.0 && diff < 1e-4, "{diff:e}");
    for d in [&d1, &d2, &d3] {
        let _ = std::fs::remove_dir_all(d);
    }
}

#[test]
fn spectral_diagnostics_of_an_ellipsoid_match_closed_forms() {
    // The driver's wiring of membrane-sh (surface) and capsule-diagnostics (measures) on an
    // exact degree-1 ellipsoid x = (1.2 X, 0.9 Y, 0.8 Z): volume 4/3 pi abc and inertia D
    // (1.2-0.9)/(2.1) are exact to round-off at any degree; the section is the ellipse
    // 1.2 x 0.9 (area pi a b; Ramanujan perimeter, error ~1e-10 at this eccentricity).
    let s = scene("shear", &["resolution.sh_degree=10"]);
    let mut m = ShearModel::new(&s).unwrap();
    let (_, x) = initial_positions(&s);
    let x: Vec<f64> = x
        .chunks_exact(3)
        .flat_map(|p| [1.2 * p[0], 0.9 * p[1], 0.8 * p[2]])
        .collect();
    let u = vec![0.0; x.len()];
    let sd = m.spectral_diagnostics(&x, &u).unwrap().unwrap();
    let pi = std::f64::consts::PI;
    assert!((sd.volume - 4.0 / 3.0 * pi * 1.2 * 0.9 * 0.8).abs() < 1e-12);
    assert!((sd.taylor_d - 0.3 / 2.1).abs() < 1e-12, "{}", sd.taylor_d);
    assert!(sd.incl_deg.abs() < 1e-6 || (sd.incl_deg.abs() - 180.0).abs() < 1e-6);
    let (per, area, taylor) = sd.section.unwrap();
    let (a, b) = (1.2f64, 0.9f64);
    let h = ((a - b) / (a + b)).powi(2);
    let ram = pi * (a + b) * (1.0 + 3.0 * h / (10.0 + (4.0 - 3.0 * h).sqrt()));
    // Section accuracy: spectral in the samples; 1e-8 is far above round-off.
    assert!((area - pi * a * b).abs() < 1e-8, "{area}");
    assert!((per - ram).abs() < 1e-8, "{per} vs {ram}");
    assert!((taylor - 0.3 / 2.1).abs() < 1e-8);
}

#[test]
fn stress_free_capsule_in_a_straight_channel_moves_with_poiseuille() {
    // At t = 0 the capsule is its own stress-free sphere: the load vanishes (round-off times
    // Gs), so the membrane velocity is the background plane Poiseuille flow
    // u_x = (3/2) U (1 - (2y/H)^2), exact in the flat Chebyshev solve. The driver evaluates
    // the grid fields off the grid by non-uniform FFT at the relative tolerance 1e-3 rtol
    // (docs/conventions.md; measured error <= 2.4 tol against the exact sum): 10 tol of the
    // largest velocity 1.5, plus 1e-10 for the round-off of the load through the single layer.
    let s = scene("channel", &["resolution.sh_degree=6", "capsule.y=0.3"]);
    let bound = 10.0 * 1e-3 * s.resolution.rtol * 1.5 + 1e-10;
    let mut m = ChannelModel::new(&s).unwrap();
    let (_, x) = initial_positions(&s);
    let mut u = vec![0.0; x.len()];
    m.velocity(0.0, &x, &mut u, true).unwrap();
    for (p, v) in x.chunks_exact(3).zip(u.chunks_exact(3)) {
        let exact = 1.5 * (1.0 - (p[1] / 2.0).powi(2));
        assert!((v[0] - exact).abs() < bound, "{} vs {exact}", v[0]);
        assert!(v[1].abs() < bound && v[2].abs() < bound);
    }
    // phi_V denominator: the cross-section mean velocity of the straight channel is U.
    assert!((m.mean_flow_velocity(3.0).unwrap() - 1.0).abs() < 1e-12);
    // eps: the sphere at y = 0.3 is 2 - 1.3 = 0.7 from the top wall (grid points, not the
    // pole: within one grid spacing's sagitta ~ (pi/7)^2 / 2).
    let eps = m.wall_distance(&x).unwrap();
    assert!((0.7 - 1e-12..0.7 + 0.11).contains(&eps), "{eps}");
}

/// Square-duct Poiseuille flow at mean velocity 1 in the 4 x 4 duct (half-widths 2), from the
/// classic series: `u ~ sum_{n odd} (-1)^((n-1)/2) n^-3 [1 - cosh(n pi z/4)/cosh(n pi/2)]
/// cos(n pi y/4)`, normalized by its cross-section mean
/// `sum_{n odd} n^-3 (2/(n pi)) (1 - (2/(n pi)) tanh(n pi/2))`; 200 terms (terms decay like
/// n^-4: truncation below 1e-9).
fn duct_poiseuille(y: f64, z: f64) -> f64 {
    use std::f64::consts::PI;
    let (mut u, mut mean) = (0.0, 0.0);
    for k in 0..200 {
        let n = (2 * k + 1) as f64;
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        let a = n * PI / 4.0;
        u += sign / n.powi(3) * (1.0 - (a * z).cosh() / (2.0 * a).cosh()) * (a * y).cos();
        mean += 1.0 / n.powi(3) * (2.0 / (n * PI)) * (1.0 - 2.0 / (n * PI) * (n * PI / 2.0).tanh());
    }
    u / mean
}

#[test]
fn stress_free_capsule_in_the_square_duct_moves_with_duct_poiseuille() {
    // The series itself: centreline / mean = 2.0963 (mean / max = 0.4770410).
    assert!((duct_poiseuille(0.0, 0.0) - 1.0 / 0.4770410).abs() < 1e-6);
    // At t = 0 the load vanishes, so the membrane moves with the background duct flow. The
    // duct solve converges algebraically (corner singularities): channel-stokes measured a
    // max error of 5.3e-6 over the section at 17 Chebyshev points (tests/duct.rs); 2e-5
    // leaves a factor 4 for the interpolation to the off-node membrane points.
    let s = scene("duct", &["resolution.sh_degree=6", "capsule.z=0.4"]);
    let mut m = build_model(&s).unwrap();
    let (_, x) = initial_positions(&s);
    let mut u = vec![0.0; x.len()];
    m.velocity(0.0, &x, &mut u, true).unwrap();
    let mut worst: f64 = 0.0;
    for (p, v) in x.chunks_exact(3).zip(u.chunks_exact(3)) {
        worst = worst.max((v[0] - duct_poiseuille(p[1], p[2])).abs());
        assert!(v[1].abs() < 2e-5 && v[2].abs() < 2e-5, "{v:?}");
    }
    eprintln!("worst |u_x - series| = {worst:.2e}");
    assert!(worst < 2e-5, "{worst}");
}

#[test]
fn background_flow_through_the_s4_constriction_carries_no_volume_into_a_sphere() {
    // The net flux of a divergence-free flow through a closed surface vanishes. At t = 0 the
    // stress-free capsule carries no load, so its membrane moves with the background flow and
    // `dV/dt = int u . n dS` (unit sphere at x = -8: `n = x - c`, `dS` the Gauss-Legendre x
    // uniform solid-angle weights, exact for the band-limited integrand up to the spectral
    // error of the flow). On the draft global grid itself the S4 background (algebraic
    // convergence: the profile's y'' jumps at |x| = l/2) gave a flux of -1.36e-4 here (and
    // volume rates of ~5e-5 per time unit for a held capsule); the driver now solves it on its
    // own finer grid: measured -6.4e-7. Bound 5e-6: the coarse background fails it by 27x.
    let s = scene("S4", &["resolution.sh_degree=8"]);
    let mut m = ChannelModel::new(&s).unwrap();
    let (shape, x) = initial_positions(&s);
    let mut u = vec![0.0; x.len()];
    m.velocity(0.0, &x, &mut u, true).unwrap();
    let grid = membrane_sh::Grid::gauss_legendre(shape.n_lat, shape.n_lon).unwrap();
    let w = grid.point_weights();
    let c = [-8.0, 0.0, 0.0];
    let mut flux = 0.0;
    for (i, (p, v)) in x.chunks_exact(3).zip(u.chunks_exact(3)).enumerate() {
        flux += w[i] * ((p[0] - c[0]) * v[0] + (p[1] - c[1]) * v[1] + (p[2] - c[2]) * v[2]);
    }
    eprintln!("background volume flux into the sphere: {flux:.3e}");
    assert!(flux.abs() < 5e-6, "{flux}");
}
