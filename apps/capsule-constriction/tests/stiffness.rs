//! Stiffness of explicit stepping: the largest stable fixed step against `Ca` and `p`, and the
//! accuracy and cost of the lagged long-range part. Slow: `#[ignore]`d, run with
//! `cargo test --release -p capsule-constriction --test stiffness -- --ignored --nocapture`
//! (tables go to stdout; they are quoted in docs/performance.md).

use capsule_constriction::physics::build_model;
use capsule_constriction::run::{RunOptions, StepHarness, run_scene};
use capsule_constriction::scene::{Scene, SceneSource, load_scene};

fn scene(name: &str, sets: &[String]) -> Scene {
    load_scene(&SceneSource::Preset(name.into()), None, sets).unwrap()
}

/// Stable if `n` fixed steps of size `h` stay finite and bounded (a sphere's x-coefficient is
/// sqrt(4 pi / 3) = 2.05; an unstable mode grows geometrically, passing 10 within n = 60 steps
/// for any amplification above ~1.03 per step).
fn stable(s: &Scene, h: f64, n: usize) -> bool {
    let mut hs = StepHarness::new(s, build_model(s).unwrap(), h).unwrap();
    for _ in 0..n {
        match hs.step() {
            Ok(m) if m.is_finite() && m < 10.0 => {}
            _ => return false,
        }
    }
    true
}

fn largest_stable_step(s: &Scene) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 0.004f64);
    while stable(s, hi, 60) {
        lo = hi;
        hi *= 2.0;
        if hi > 2.0 {
            return lo;
        }
    }
    for _ in 0..3 {
        let mid = 0.5 * (lo + hi);
        if mid > 0.0 && stable(s, mid, 60) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[test]
#[ignore]
fn largest_stable_step_against_ca_and_p() {
    println!("| scene | Cb | p | Ca | largest stable h | h / Ca |");
    println!("|---|---|---|---|---|---|");
    let name = "shear";
    let cases = [
        ("0", 8, 0.05),
        ("0", 8, 0.1),
        ("0", 8, 0.3),
        ("0", 12, 0.05),
        ("0", 12, 0.1),
        ("0", 12, 0.3),
        ("0.01", 8, 0.05),
        ("0.01", 8, 0.3),
    ];
    for (cb, p, ca) in cases {
        let sets = vec![
            format!("resolution.sh_degree={p}"),
            format!("flow.ca={ca}"),
            format!("membrane.cb={cb}"),
        ];
        let s = scene(name, &sets);
        let h = largest_stable_step(&s);
        println!("| {name} | {cb} | {p} | {ca} | {h:.4} | {:.3} |", h / ca);
    }
}

#[test]
#[ignore]
fn lagged_global_part_accuracy_and_cost() {
    // Unbounded shear through the GGEM split (local + FreeSpace smooth part), smooth part
    // refreshed every k steps. Reference: k = 1.
    println!(
        "| global_every | D(t=4) | |D - D_ref| | incl (deg) | global solves | velocity evals | wall s |"
    );
    println!("|---|---|---|---|---|---|---|");
    let mut d_ref = f64::NAN;
    for k in [1, 2, 4, 8] {
        let sets = vec![
            "resolution.sh_degree=8".to_string(),
            "flow.ca=0.1".into(),
            "protocol.t_end=4".into(),
            "resolution.unbounded_split=true".into(),
            "resolution.alpha=1.0".into(),
            format!("resolution.global_every={k}"),
            "resolution.global_lag=hold".into(),
            "output.vtk_every=0".into(),
            "output.plots=false".into(),
        ];
        let s = scene("shear", &sets);
        let dir = std::env::temp_dir().join(format!("cc-lag-{k}-{}", std::process::id()));
        let rep = run_scene(
            &s,
            build_model(&s).unwrap(),
            &RunOptions {
                out_dir: dir.clone(),
                ..Default::default()
            },
        )
        .unwrap();
        let sh = rep.summary.shear.clone().unwrap();
        let last = capsule_constriction::run::read_checkpoint(&dir).unwrap();
        let d = last.rows.last().unwrap().taylor_d;
        if k == 1 {
            d_ref = d;
        }
        let c = &rep.summary.cost;
        println!(
            "| {k} | {d:.6} | {:.2e} | {:.3} | {} | {} | {:.1} |",
            (d - d_ref).abs(),
            sh.incl_deg,
            c.global_solves,
            c.solver_calls,
            c.wall_seconds
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
