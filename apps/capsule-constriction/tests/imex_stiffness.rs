//! Largest stable fixed step of the explicit and the IMEX integrator (`resolution.integrator`)
//! in unbounded shear from the stress-free sphere, against `p` and `Ca`. Slow (p = 24: tens of
//! minutes on a loaded 2-core machine): `#[ignore]`d, run with
//! `IMEX_SCAN_P=8,16,24 IMEX_SCAN_CA=0.05,0.3 cargo test --profile ci -p capsule-constriction --test imex_stiffness --
//! --ignored --nocapture`; the table is quoted in docs/performance.md. Same criterion as
//! `tests/stiffness.rs`: 60 fixed steps stay bounded (an unstable mode grows geometrically past
//! 10 within 60 steps for any amplification above ~1.03 per step), bracket by doubling from
//! half the explicit estimate `2.9 Ca / p` (IMEX: 5x it), then 3 bisections (12 %).

use capsule_constriction::physics::build_model;
use capsule_constriction::run::StepHarness;
use capsule_constriction::scene::{Scene, SceneSource, load_scene};

fn scene(sets: &[String]) -> Scene {
    load_scene(&SceneSource::Preset("shear".into()), None, sets).unwrap()
}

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

fn largest_stable_step(s: &Scene, h0: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, h0);
    while stable(s, hi, 60) {
        lo = hi;
        hi *= 2.0;
        if hi > 4.0 {
            return lo;
        }
    }
    if lo == 0.0 {
        // Start below the limit.
        let mut h = h0;
        while !stable(s, h, 60) {
            h *= 0.5;
        }
        lo = h;
        hi = 2.0 * h;
    }
    for _ in 0..3 {
        let mid = 0.5 * (lo + hi);
        if stable(s, mid, 60) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[test]
#[ignore = "slow measurement, prints a table"]
fn largest_stable_step_explicit_and_imex() {
    let ps: Vec<u32> = std::env::var("IMEX_SCAN_P")
        .unwrap_or_else(|_| "8,16,24".into())
        .split(',')
        .map(|v| v.trim().parse().unwrap())
        .collect();
    println!("| p | Ca | explicit h | IMEX h | IMEX / explicit | wall s (explicit, IMEX) |");
    println!("|---|---|---|---|---|---|");
    for p in ps {
        let cas: Vec<f64> = std::env::var("IMEX_SCAN_CA")
            .unwrap_or_else(|_| "0.05,0.3".into())
            .split(',')
            .map(|v| v.trim().parse().unwrap())
            .collect();
        for &ca in &cas {
            let mut hs = [0.0; 2];
            let mut wall = [0.0; 2];
            for (k, integ) in ["explicit", "imex"].iter().enumerate() {
                let sets = vec![
                    format!("resolution.sh_degree={p}"),
                    format!("flow.ca={ca}"),
                    format!("resolution.integrator={integ}"),
                ];
                let t0 = std::time::Instant::now();
                // Doubling starts at half the explicit estimate, for IMEX at 5x it (fewer
                // expensive checks at p = 24; halving takes over if that is unstable).
                let h0 = if k == 0 { 1.45 } else { 14.5 } * ca / p as f64;
                hs[k] = largest_stable_step(&scene(&sets), h0);
                wall[k] = t0.elapsed().as_secs_f64();
                assert!(hs[k] > 0.0);
            }
            println!(
                "| {p} | {ca} | {:.4} | {:.4} | {:.1} | {:.0}, {:.0} |",
                hs[0],
                hs[1],
                hs[1] / hs[0],
                wall[0],
                wall[1]
            );
        }
    }
}

/// `f(y)`: the model rate in coefficient space.
fn rate(
    model: &mut Box<dyn capsule_constriction::model::VelocityModel>,
    y: &[f64],
    ngrid: usize,
) -> Vec<f64> {
    let mut x = vec![0.0; ngrid];
    model.to_grid(y, &mut x).unwrap();
    let mut u = vec![0.0; ngrid];
    model.velocity(0.0, &x, &mut u, true).unwrap();
    let mut out = vec![0.0; y.len()];
    model.to_state(&u, &mut out).unwrap();
    out
}

/// Power iteration for the largest |eigenvalue| of `v -> J v` (finite differences).
fn dominant_rate(mut jv: impl FnMut(&[f64]) -> Vec<f64>, n: usize, iters: usize) -> f64 {
    let mut v: Vec<f64> = (0..n)
        .map(|i| ((i * 7919) % 101) as f64 / 101.0 - 0.5)
        .collect();
    let mut lam = 0.0;
    for _ in 0..iters {
        let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        v.iter_mut().for_each(|x| *x /= norm);
        let w = jv(&v);
        lam = w.iter().map(|x| x * x).sum::<f64>().sqrt();
        v = w;
    }
    lam
}

#[test]
#[ignore = "slow measurement, prints a table"]
fn stiffness_of_the_explicit_remainder() {
    // The dominant rate of the Jacobian of f (what the explicit scheme must resolve) and of
    // f - A y (what the IMEX step treats explicitly), at the sphere and at the deformed shape
    // after an IMEX run to t = 1 (rtol 1e-4), by 30 power iterations on finite differences
    // (eps = 1e-6 relative to the state). `IMEX_SCAN_P`, `IMEX_SCAN_CA` as above.
    use capsule_constriction::imex::linear_params;
    use capsule_constriction::run::{RunOptions, read_checkpoint, run_scene};
    use membrane_sh::linear::SphereResponse;
    let ps: Vec<u32> = std::env::var("IMEX_SCAN_P")
        .unwrap_or_else(|_| "16".into())
        .split(',')
        .map(|v| v.trim().parse().unwrap())
        .collect();
    let cas: Vec<f64> = std::env::var("IMEX_SCAN_CA")
        .unwrap_or_else(|_| "0.05,0.3".into())
        .split(',')
        .map(|v| v.trim().parse().unwrap())
        .collect();
    println!("| p | Ca | state | D | rho(J_f) | rho(J_f - A) | ratio | rho(A) |");
    println!("|---|---|---|---|---|---|---|---|");
    for p in ps {
        for &ca in &cas {
            let sets = vec![
                format!("resolution.sh_degree={p}"),
                format!("flow.ca={ca}"),
                "resolution.integrator=imex".to_string(),
                "protocol.t_end=1".to_string(),
                "output.dt=0.5".to_string(),
                "output.vtk_every=0".to_string(),
                "output.plots=false".to_string(),
            ];
            let s = scene(&sets);
            let dir =
                std::env::temp_dir().join(format!("cc-remainder-{p}-{ca}-{}", std::process::id()));
            let rep = run_scene(
                &s,
                build_model(&s).unwrap(),
                &RunOptions {
                    out_dir: dir.clone(),
                    ..Default::default()
                },
            )
            .unwrap();
            let d_end = rep.summary.shear.map(|s| s.taylor_d).unwrap_or(f64::NAN);
            let deformed = read_checkpoint(&dir).unwrap().state;
            let _ = std::fs::remove_dir_all(&dir);
            let mut model = build_model(&s).unwrap();
            let (_, x0) = capsule_constriction::run::initial_positions(&s);
            let mut sphere = vec![0.0; deformed.len()];
            model.to_state(&x0, &mut sphere).unwrap();
            let mut op = SphereResponse::new(p as usize, linear_params(&s)).unwrap();
            let rho_a = -op.stiffest_rate();
            for (label, y, d) in [("sphere", &sphere, 0.0), ("t = 1", &deformed, d_end)] {
                let frame = op.rotation_of_shape(y).unwrap();
                op.set_frame(frame);
                let ngrid = x0.len();
                let f0 = rate(&mut model, y, ngrid);
                let eps = 1e-6;
                let mut jf = |v: &[f64]| -> Vec<f64> {
                    let yp: Vec<f64> = y.iter().zip(v).map(|(a, b)| a + eps * b).collect();
                    rate(&mut model, &yp, ngrid)
                        .iter()
                        .zip(&f0)
                        .map(|(a, b)| (a - b) / eps)
                        .collect()
                };
                let rho_f = dominant_rate(&mut jf, y.len(), 30);
                let mut jn = |v: &[f64]| -> Vec<f64> {
                    let mut av = vec![0.0; v.len()];
                    op.apply(v, &mut av).unwrap();
                    jf(v).iter().zip(&av).map(|(a, b)| a - b).collect()
                };
                let rho_n = dominant_rate(&mut jn, y.len(), 30);
                println!(
                    "| {p} | {ca} | {label} | {d:.4} | {rho_f:.1} | {rho_n:.1} | {:.3} | {rho_a:.1} |",
                    rho_n / rho_f
                );
            }
        }
    }
}
