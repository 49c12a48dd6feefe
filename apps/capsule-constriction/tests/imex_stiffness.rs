//! Largest stable fixed step of the explicit and the IMEX integrator (`resolution.integrator`)
//! in unbounded shear from the stress-free sphere, against `p` and `Ca`. Slow (p = 24: tens of
//! minutes on a loaded 2-core machine): `#[ignore]`d, run with
//! `IMEX_SCAN_P=8,16,24 cargo test --profile ci -p capsule-constriction --test imex_stiffness --
//! --ignored --nocapture`; the table is quoted in docs/performance.md. Same criterion as
//! `tests/stiffness.rs`: 60 fixed steps stay bounded (an unstable mode grows geometrically past
//! 10 within 60 steps for any amplification above ~1.03 per step), bracket by doubling from
//! half the explicit estimate `2.9 Ca / p`, then 3 bisections (12 %).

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
        for ca in [0.05, 0.3] {
            let mut hs = [0.0; 2];
            let mut wall = [0.0; 2];
            for (k, integ) in ["explicit", "imex"].iter().enumerate() {
                let sets = vec![
                    format!("resolution.sh_degree={p}"),
                    format!("flow.ca={ca}"),
                    format!("resolution.integrator={integ}"),
                ];
                let t0 = std::time::Instant::now();
                hs[k] = largest_stable_step(&scene(&sets), 1.45 * ca / p as f64);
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
