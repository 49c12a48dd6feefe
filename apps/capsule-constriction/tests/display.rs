//! Display outputs: the upsampled membrane, the walls surface, flow slices (docs/outputs.md).

use capsule_constriction::display::{upsample, walls_vtp_text};
use capsule_constriction::physics::{build_channel, build_model};
use capsule_constriction::run::{RunOptions, run_scene};
use capsule_constriction::scene::{Scene, SceneSource, load_scene};
use capsule_constriction::surface::GridShape;

fn scene(name: &str, sets: &[&str]) -> Scene {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load_scene(&SceneSource::Preset(name.into()), None, &sets).unwrap()
}

/// Unit-sphere grid points of degree `p` (the membrane grid: Gauss-Legendre rows, uniform
/// columns), from the grid's own definition in `surface.rs`.
fn sphere_points(p: usize) -> Vec<[f64; 3]> {
    let s = GridShape::for_degree(p).sphere(1.0, [0.0; 3]);
    s.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
}

#[test]
fn upsampled_fields_are_the_same_function_on_the_finer_grid() {
    // A degree-3 polynomial restricted to the sphere lies in the span of degree <= 3: the
    // degree-8 samples determine it and the degree-32 synthesis must reproduce it exactly
    // (round-off of two transforms, ~1e-14).
    let f = |q: [f64; 3]| q[0] * q[0] * q[2] - 0.5 * q[1] + 0.3 * q[0] * q[1] * q[2] + 0.1;
    let coarse: Vec<f64> = sphere_points(8).into_iter().map(f).collect();
    let fine = upsample(8, 32, &[&coarse]).unwrap();
    let pts = sphere_points(32);
    assert_eq!(fine[0].len(), pts.len());
    let err = pts
        .iter()
        .zip(&fine[0])
        .map(|(q, v)| (f(*q) - v).abs())
        .fold(0.0, f64::max);
    assert!(err < 1e-12, "max error {err:.2e}");
}

#[test]
fn walls_surface_lies_on_the_walls() {
    for name in ["S4", "D6"] {
        let s = scene(name, &[]);
        let ch = build_channel(&s).unwrap();
        let txt = walls_vtp_text(&ch, 56, 7, 4);
        // (nx+1)(nz+1) points per wall; a duct adds two side walls of (nx+1)(ny+1).
        let side = if name == "D6" { 2 * 57 * 5 } else { 0 };
        let npts = 2 * 57 * 8 + side;
        assert!(
            txt.contains(&format!("NumberOfPoints=\"{npts}\"")),
            "{name}"
        );
        // Every point of the top and bottom walls is on a wall: y = y_bot(x) or y_top(x).
        let body = txt.split("<Points>").nth(1).unwrap();
        let lines: Vec<&str> = body.lines().skip(2).take(2 * 57 * 8).collect();
        for l in lines {
            let v: Vec<f64> = l.split(' ').map(|t| t.parse().unwrap()).collect();
            let (b, t) = (ch.bottom_at(v[0])[0], ch.top_at(v[0])[0]);
            assert!(
                (v[1] - b).abs() < 1e-12 || (v[1] - t).abs() < 1e-12,
                "{name}: {l}"
            );
        }
    }
}

/// The flow around a deformed capsule in the straight channel at draft, evaluated off the
/// membrane, against three physical facts that do not come from the code: no slip on the
/// walls, plane Poiseuille `u = 1.5 U (1 - (y/2)^2)` far from the capsule (the disturbance of
/// a force-free particle decays like `exp(-pi |x| / H)`), and continuity of the single layer
/// across the membrane (the flow at the membrane points is the membrane velocity).
#[test]
fn flow_off_the_membrane_obeys_no_slip_poiseuille_and_continuity() {
    let s = scene("channel", &["resolution.sh_degree=8"]);
    let mut model = build_model(&s).unwrap();
    // An ellipsoid (1.25, 0.9, 0.9) centred at x = 0: a loaded, force-free membrane.
    let mut x = GridShape::for_degree(8).sphere(1.0, [0.0; 3]);
    for c in x.chunks_exact_mut(3) {
        c[0] *= 1.25;
        c[1] *= 0.9;
        c[2] *= 0.9;
    }
    let mut on = vec![0.0; x.len()];
    model.velocity(0.0, &x, &mut on, true).unwrap();
    let u_mem: Vec<[f64; 3]> = on.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    // The disturbance scale: the membrane velocity minus the background there.
    let dist = x
        .chunks_exact(3)
        .zip(&u_mem)
        .map(|(p, u)| {
            let bg = 1.5 * (1.0 - 0.25 * p[1] * p[1]);
            ((u[0] - bg).powi(2) + u[1].powi(2) + u[2].powi(2)).sqrt()
        })
        .fold(0.0, f64::max);
    assert!(dist > 0.05, "the ellipsoid must disturb the flow: {dist}");

    let walls: Vec<[f64; 3]> = (0..24)
        .flat_map(|i| {
            let xx = -3.0 + 0.25 * i as f64;
            [[xx, -2.0, 0.3 * i as f64], [xx, 2.0, -0.2 * i as f64]]
        })
        .collect();
    let far: Vec<[f64; 3]> = [-1.5, -0.5, 0.0, 0.7, 1.6]
        .iter()
        .map(|&y| [12.0, y, 1.0])
        .collect();
    let mem: Vec<[f64; 3]> = x.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    let mut targets = walls.clone();
    targets.extend(&far);
    targets.extend(&mem);
    let mut out = vec![[0.0; 3]; targets.len()];
    assert!(model.flow_at(&x, &targets, &mut out).unwrap());
    let norm = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    let wall_max = out[..walls.len()]
        .iter()
        .map(|v| norm(*v))
        .fold(0.0, f64::max);
    // The wall correction imposes minus the local part at the wall nodes; between them the
    // global field interpolates spectrally: measured 6e-6 of the disturbance (0.63) at draft.
    // Without the wall correction or with a missing part the wall velocity is O(disturbance).
    assert!(
        wall_max < 1e-4 * dist,
        "wall velocity {wall_max:.2e} (disturbance {dist:.2e})"
    );
    for (p, v) in far.iter().zip(&out[walls.len()..walls.len() + far.len()]) {
        let bg = 1.5 * (1.0 - 0.25 * p[1] * p[1]);
        let e = norm([v[0] - bg, v[1], v[2]]);
        // 12 radii downstream of the centre (half the period 28 away from its image):
        // exp(-pi 10 / 4) = 4e-4 of the disturbance, plus the solve tolerance.
        assert!(
            e < 5e-3 * dist,
            "far field at {p:?}: {v:?} vs {bg} ({e:.2e})"
        );
    }
    let on_err = mem
        .iter()
        .zip(&out[walls.len() + far.len()..])
        .zip(&u_mem)
        .map(|((_, v), u)| norm([v[0] - u[0], v[1] - u[1], v[2] - u[2]]))
        .fold(0.0, f64::max);
    // On the membrane the off-surface rule interpolates along the normal: measured 7e-4 of the
    // disturbance at p = 8.
    assert!(
        on_err < 5e-3 * dist,
        "membrane points: {on_err:.2e} (disturbance {dist:.2e})"
    );
}

#[test]
fn a_run_with_flow_slices_writes_them_with_the_snapshots() {
    let dir = std::env::temp_dir().join(format!("cc-display-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let s = scene(
        "channel",
        &[
            "resolution.sh_degree=6",
            "protocol.t_end=0.2",
            "output.dt=0.1",
            "output.vtk_every=2",
            "output.flow_slices=true",
            "output.flow_spacing=0.5",
            "output.flow_half_length=2",
            "output.plots=false",
        ],
    );
    let model = build_model(&s).unwrap();
    let opts = RunOptions {
        out_dir: dir.clone(),
        progress: false,
        verbose: false,
        stop_after_rows: None,
    };
    run_scene(&s, model, &opts).unwrap();
    for f in [
        "walls.vtp",
        "flow.pvd",
        "flow/slice_z0_00000.csv",
        "flow/slice_z0_00000.vts",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    let csv = std::fs::read_to_string(dir.join("flow/slice_z0_00000.csv")).unwrap();
    let mut lines = csv.lines();
    assert!(lines.next().unwrap().starts_with("# t=0.0, x_c="));
    assert_eq!(lines.next().unwrap(), "x,y,z,u,v,w");
    // 9 x 9 points (x_c +- 2 at 0.5, y from -2 to 2 at 0.5): the wall rows are outside.
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|t| t.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 81);
    for r in &rows {
        assert!(r[0..3].iter().all(|v| v.is_finite()));
        let on_wall = (r[1].abs() - 2.0).abs() < 1e-12;
        assert_eq!(r[3].is_nan(), on_wall, "{r:?}");
    }
    // The membrane snapshot is drawn at the display degree 32: 33 x 66 + 2 pole points.
    let vtp = std::fs::read_to_string(dir.join("membrane_00000.vtp")).unwrap();
    assert!(vtp.contains(&format!("NumberOfPoints=\"{}\"", 33 * 66 + 2)));
    let pvd = std::fs::read_to_string(dir.join("membrane.pvd")).unwrap();
    assert!(pvd.contains("part=\"1\" file=\"walls.vtp\""));
    let _ = std::fs::remove_dir_all(&dir);
}
