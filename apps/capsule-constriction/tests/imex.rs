//! The IMEX integrator (`resolution.integrator = "imex"`, `capsule_constriction::imex`) on the
//! real shear model: the closed-form linear rates against the model's own velocity of a
//! perturbed sphere, stability and convergence at a step the explicit scheme cannot take, and a
//! bit-exact restart.

use capsule_constriction::imex::linear_params;
use capsule_constriction::physics::build_model;
use capsule_constriction::run::{
    RunOptions, StepHarness, initial_positions, read_checkpoint, resume_run, run_scene,
};
use capsule_constriction::scene::{Scene, SceneSource, load_scene};
use membrane_sh::linear::SphereResponse;
use membrane_sh::{coeff_index, n_coeffs};

fn scene(sets: &[&str]) -> Scene {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load_scene(&SceneSource::Preset("shear".into()), None, &sets).unwrap()
}

/// Largest relative deviation of the model's linearized rates from the closed form over a
/// few modes of each family: central differences (`eps = 1e-5`) of the model velocity (shear
/// `gdot y e_x` removed) about the stress-free sphere, analyzed into vector-SH coefficients.
fn rate_deviation(s: &Scene, modes: &[(usize, i64)]) -> f64 {
    let p = s.resolution.sh_degree as usize;
    let gdot = s.flow.shear_rate;
    let lp = linear_params(s);
    let mut op = SphereResponse::new(p, lp).unwrap();
    let mut model = build_model(s).unwrap();
    let (_, x0) = initial_positions(s);
    let mut s0 = vec![0.0; model.state_len(x0.len() / 3)];
    model.to_state(&x0, &mut s0).unwrap();
    let nc = n_coeffs(p + 1);
    let mut worst = 0.0f64;
    for &(n, m) in modes {
        let rates = lp.rates(n);
        for fam in 0..3 {
            let mut v = [vec![0.0; nc], vec![0.0; nc], vec![0.0; nc]];
            v[fam][coeff_index(n, m)] = 1.0;
            let w = op.cartesian_coefficients(&v).unwrap();
            let eps = 1e-5;
            let mut c = Vec::new();
            for sgn in [eps, -eps] {
                let st: Vec<f64> = s0.iter().zip(&w).map(|(a, b)| a + sgn * b).collect();
                let mut x = vec![0.0; x0.len()];
                model.to_grid(&st, &mut x).unwrap();
                let mut u = vec![0.0; x.len()];
                model.velocity(0.0, &x, &mut u, true).unwrap();
                for j in 0..x.len() / 3 {
                    u[3 * j] -= gdot * x[3 * j + 1];
                }
                let mut cu = vec![0.0; st.len()];
                model.to_state(&u, &mut cu).unwrap();
                c.push(cu);
            }
            let d: Vec<f64> = c[0]
                .iter()
                .zip(&c[1])
                .map(|(a, b)| (a - b) / (2.0 * eps))
                .collect();
            let got = op.vector_coefficients(&d).unwrap();
            let want = match fam {
                0 => [rates.block[0][0], rates.block[1][0], 0.0],
                1 => [rates.block[0][1], rates.block[1][1], 0.0],
                _ => [0.0, 0.0, rates.toroidal],
            };
            let scale = want.iter().fold(0.0f64, |a, b| a.max(b.abs()));
            let i = coeff_index(n, m);
            for k in 0..3 {
                let dev = (got[k][i] - want[k]).abs() / scale;
                println!(
                    "n {n} m {m} family {fam} -> {k}: model {:.6e} closed form {:.6e} (rel {dev:.2e})",
                    got[k][i], want[k]
                );
                worst = worst.max(dev);
            }
        }
    }
    worst
}

#[test]
fn model_velocity_of_a_perturbed_sphere_has_the_closed_form_rates() {
    // Neo-Hookean without and with bending (both laws). The deviation is the discretization
    // error of the single layer and the load at p = 16 for modes n <= 8 (measured: 5e-7 at
    // n = 8, 1e-8 at n = 4), plus O(eps^2) ~ 1e-10 of the central difference; 1e-5 leaves 20x.
    let modes = [(2usize, 1i64), (4, -3), (8, 5)];
    for sets in [
        vec!["resolution.sh_degree=16", "flow.ca=0.1"],
        vec![
            "resolution.sh_degree=16",
            "flow.ca=0.1",
            "membrane.cb=0.05",
            "membrane.bending=helfrich",
        ],
        vec![
            "resolution.sh_degree=16",
            "flow.ca=0.1",
            "membrane.cb=0.05",
            "membrane.bending=linear-isotropic",
        ],
    ] {
        let dev = rate_deviation(&scene(&sets), &modes);
        assert!(dev < 1e-5, "{sets:?}: deviation {dev:e}");
    }
}

fn harness_run(s: &Scene, h: f64, steps: usize) -> Result<Vec<f64>, String> {
    let mut hs = StepHarness::new(s, build_model(s).unwrap(), h).unwrap();
    for _ in 0..steps {
        match hs.step() {
            // An unstable mode grows geometrically past 10 (the sphere's coefficients are ~2).
            Ok(m) if m.is_finite() && m < 10.0 => {}
            Ok(m) => return Err(format!("max |state| = {m}")),
            Err(e) => return Err(e.to_string()),
        }
    }
    hs.positions().map_err(|e| e.to_string())
}

#[test]
fn imex_is_stable_and_converges_where_explicit_stepping_blows_up() {
    // p = 8, Ca = 0.05: the explicit limit is h ~ 0.018 (docs/performance.md). At h = 0.06
    // (3.3x) the explicit scheme must blow up within 60 steps; IMEX must stay bounded, and its
    // error against an explicit run at h = 0.0075 (well inside the explicit limit, error
    // (0.0075/0.03)^3 ~ 1/64 of IMEX's at 0.03 for equal constants) must fall by > 3x per
    // halving of h: order > 1.6 (measured 3.7, order 1.9: the stiff modes driven by the
    // explicit remainder converge at reduced order, see `imex`'s unit tests).
    let base = ["resolution.sh_degree=8", "flow.ca=0.05"];
    let ex = scene(&base);
    let mut im_sets = base.to_vec();
    im_sets.push("resolution.integrator=imex");
    let im = scene(&im_sets);
    assert!(
        harness_run(&ex, 0.06, 60).is_err(),
        "explicit stayed stable at h = 0.06"
    );
    harness_run(&im, 0.06, 60).expect("IMEX unstable at h = 0.06");
    let t = 1.2;
    let reference = harness_run(&ex, 0.0075, (t / 0.0075f64).round() as usize).unwrap();
    let err = |h: f64| {
        let x = harness_run(&im, h, (t / h).round() as usize).unwrap();
        x.iter()
            .zip(&reference)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let (e1, e2) = (err(0.06), err(0.03));
    println!("IMEX position error at t = {t}: h = 0.06: {e1:.3e}, h = 0.03: {e2:.3e}");
    assert!(e1 / e2 > 3.0, "errors {e1:e} {e2:e}");
    // At the explicit limit's step x 3.3 the shape is already right to a few 1e-4 of a.
    assert!(e1 < 2e-3, "{e1}");
}

#[test]
fn imex_run_resumes_bit_for_bit() {
    let sets = [
        "resolution.sh_degree=6",
        "resolution.integrator=imex",
        "flow.ca=0.1",
        "protocol.t_end=1",
        "output.dt=0.25",
        "output.checkpoint_every=1",
        "output.vtk_every=0",
        "output.plots=false",
    ];
    let s = scene(&sets);
    let tmp = |tag: &str| {
        let d = std::env::temp_dir().join(format!("cc-imex-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    };
    let (d1, d2) = (tmp("full"), tmp("split"));
    let o = |d: &std::path::Path, stop| RunOptions {
        out_dir: d.to_path_buf(),
        progress: false,
        verbose: false,
        stop_after_rows: stop,
    };
    run_scene(&s, build_model(&s).unwrap(), &o(&d1, None)).unwrap();
    let part = run_scene(&s, build_model(&s).unwrap(), &o(&d2, Some(2))).unwrap();
    assert!(!part.summary.finished);
    let ck = read_checkpoint(&d2).unwrap();
    resume_run(ck, build_model(&s).unwrap(), &o(&d2, None)).unwrap();
    let a = std::fs::read_to_string(d1.join("timeseries.csv")).unwrap();
    let b = std::fs::read_to_string(d2.join("timeseries.csv")).unwrap();
    assert_eq!(a, b);
    let (ca, cb) = (read_checkpoint(&d1).unwrap(), read_checkpoint(&d2).unwrap());
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&ca.state), bits(&cb.state));
    assert_eq!(ca.stepper, cb.stepper);
    let log = std::fs::read_to_string(d1.join("run.log")).unwrap();
    assert!(log.contains("integrator: IMEX"), "{log}");
    let _ = std::fs::remove_dir_all(&d1);
    let _ = std::fs::remove_dir_all(&d2);
}

#[test]
#[ignore = "measurement near the top degree, prints the numbers quoted in docs/performance.md"]
fn top_degree_rates_of_the_discrete_model() {
    // `cargo test --profile ci -p capsule-constriction --test imex top_degree -- --ignored
    // --nocapture`. p = 16: the full blocks at n = 10 .. p-1 (as in the default-suite test), then
    // the W-only modes n = p, p+1 and the toroidal n = p against the operator's projected rates.
    let s = scene(&["resolution.sh_degree=16", "flow.ca=0.1"]);
    for n in [10usize, 12, 14, 15] {
        let dev = rate_deviation(&s, &[(n, 1)]);
        println!("n = {n}: worst relative deviation {dev:.3e}");
        // Measured 1e-6 .. 5e-6: the discretization is still spectrally accurate here.
        assert!(dev < 1e-4, "n = {n}: {dev:e}");
    }
    let p = 16usize;
    let gdot = s.flow.shear_rate;
    let lp = linear_params(&s);
    let mut op = SphereResponse::new(p, lp).unwrap();
    let mut model = build_model(&s).unwrap();
    let (_, x0) = initial_positions(&s);
    let mut s0 = vec![0.0; model.state_len(x0.len() / 3)];
    model.to_state(&x0, &mut s0).unwrap();
    let nc = n_coeffs(p + 1);
    let cases = [
        (p, true, 1i64),
        (p, false, 1),
        (p + 1, true, 0),
        (p + 1, true, 1),
        (p + 1, true, -5),
        (p + 1, true, 12),
        (p + 1, true, 17),
        (p + 1, true, -17),
    ];
    for (n, w_mode, m) in cases {
        let nn = n as f64;
        let l = nn * (nn + 1.0);
        let mut v = [vec![0.0; nc], vec![0.0; nc], vec![0.0; nc]];
        let i = coeff_index(n, m);
        if w_mode {
            v[0][i] = nn;
            v[1][i] = 1.0;
        } else {
            v[2][i] = 1.0;
        }
        let w = op.cartesian_coefficients(&v).unwrap();
        let eps = 1e-5;
        let mut c = Vec::new();
        for sgn in [eps, -eps] {
            let st: Vec<f64> = s0.iter().zip(&w).map(|(a, b)| a + sgn * b).collect();
            let mut x = vec![0.0; x0.len()];
            model.to_grid(&st, &mut x).unwrap();
            let mut u = vec![0.0; x.len()];
            model.velocity(0.0, &x, &mut u, true).unwrap();
            for j in 0..x.len() / 3 {
                u[3 * j] -= gdot * x[3 * j + 1];
            }
            let mut cu = vec![0.0; st.len()];
            model.to_state(&u, &mut cu).unwrap();
            c.push(cu);
        }
        let d: Vec<f64> = c[0]
            .iter()
            .zip(&c[1])
            .map(|(a, b)| (a - b) / (2.0 * eps))
            .collect();
        let got = op.vector_coefficients(&d).unwrap();
        let r = op.effective_rates(n);
        let (model_rate, op_rate) = if w_mode {
            ((nn * got[0][i] + l * got[1][i]) / (nn * nn + l), r[0])
        } else {
            (got[2][i], r[2])
        };
        let name = if w_mode { "W" } else { "X" };
        println!("{name}_{n} m {m}: model {model_rate:.6e}, operator {op_rate:.6e}");
        if n == p {
            // Degree p is still resolved (measured 2e-6 relative).
            assert!((model_rate - op_rate).abs() < 1e-4 * op_rate.abs());
        }
    }
}
