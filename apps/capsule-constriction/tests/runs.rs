//! The run loop with closed-form mock models: protocol, outputs, restart equality, failure.

use capsule_constriction::DriverError;
use capsule_constriction::model::{AffineFlow, RadialRelaxation, VelocityModel};
use capsule_constriction::run::{RunOptions, read_checkpoint, resume_run, run_scene};
use capsule_constriction::scene::{Scene, SceneSource, load_scene};
use std::path::PathBuf;

fn tmpdir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cc-runs-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn scene(name: &str, sets: &[&str]) -> Scene {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    load_scene(&SceneSource::Preset(name.into()), None, &sets).unwrap()
}

fn opts(dir: &std::path::Path, stop: Option<u64>) -> RunOptions {
    RunOptions {
        out_dir: dir.to_path_buf(),
        progress: false,
        verbose: false,
        stop_after_rows: stop,
    }
}

/// A relaxing, drifting sphere: the channel protocol with a closed-form answer.
fn relax(s: &Scene, lagged: bool) -> Box<dyn VelocityModel> {
    let mut m = RadialRelaxation::new(2.0, 1.1, [s.capsule.x, 0.0, 0.0], [1.0, 0.0, 0.0]);
    m.drift_omega = 1.3;
    m.lagged_drift = lagged;
    // The rule the driver gives its models (rows of an unlagged run extrapolate).
    m.lag_linear = capsule_constriction::lagged::RefreshRule::of(&s.resolution).model_lag()
        == capsule_constriction::scene::GlobalLagKind::Linear;
    Box::new(m)
}

#[test]
fn affine_shear_gives_the_exact_taylor_deformation() {
    // u = y e_x deforms the unit sphere affinely: F = [[1, t], [0, 1]] in the shear plane, so the
    // ellipse semi-axes are sqrt(1 + t^2/4) +- t/2 and D = (t/2)/sqrt(1 + t^2/4) exactly,
    // inclination (1/2) atan(2/t). The mesh measures are second order: at p = 16 the relative
    // error of the inertia ellipsoid is ~(pi/17)^2/10 ~ 3e-3.
    let dir = tmpdir("affine");
    let s = scene(
        "shear",
        &[
            "protocol.t_end=1",
            "resolution.sh_degree=16",
            "output.dt=0.25",
        ],
    );
    let rep = run_scene(&s, Box::new(AffineFlow::shear(1.0)), &opts(&dir, None)).unwrap();
    let text = std::fs::read_to_string(dir.join("timeseries.csv")).unwrap();
    let mut rdr = csv::Reader::from_reader(text.as_bytes());
    let hdr = rdr.headers().unwrap().clone();
    let col = |n: &str| hdr.iter().position(|h| h == n).unwrap();
    let (it, id, ii, iv) = (col("t"), col("taylor_D"), col("incl_deg"), col("volume"));
    let mut n = 0;
    for rec in rdr.records() {
        let r = rec.unwrap();
        let t: f64 = r[it].parse().unwrap();
        let d: f64 = r[id].parse().unwrap();
        let exact = 0.5 * t / (1.0 + 0.25 * t * t).sqrt();
        assert!(
            (d - exact).abs() < 3e-3 * exact.max(0.1),
            "t = {t}: D = {d}, exact {exact}"
        );
        if t > 0.0 {
            let inc: f64 = r[ii].parse().unwrap();
            let exact_inc = 0.5 * (2.0 / t).atan().to_degrees();
            assert!(
                (inc - exact_inc).abs() < 0.2,
                "t = {t}: {inc} vs {exact_inc}"
            );
        }
        // Affine shear preserves volume exactly; the integrator is exact for linear flows up
        // to round-off and the mesh volume is a polynomial of the positions: 1e-12.
        let v: f64 = r[iv].parse().unwrap();
        assert!(v.is_finite());
        n += 1;
    }
    assert_eq!(n, 5);
    assert!(
        rep.summary.volume_drift_max < 1e-12,
        "{}",
        rep.summary.volume_drift_max
    );
    // Initial slope from the first interval: D(0.25)/0.25 = 0.496.. ; theory gdot/2 = 0.5.
    let sh = rep.summary.shear.unwrap();
    assert!(
        (sh.initial_slope - 0.5).abs() < 0.01,
        "{}",
        sh.initial_slope
    );
    for f in [
        "scene.toml",
        "summary.json",
        "checkpoint.json",
        "membrane.pvd",
        "run.log",
        "taylor.png",
    ] {
        assert!(dir.join(f).exists(), "{f} missing");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn hold_then_release_follows_the_closed_form() {
    // Radial relaxation r(t) = R + (r0 - R) e^{-k t}: the hold ends when
    // |A(t) - A(t-1)| < tol, with A = 4 pi r^2 (second-order mesh area, same factor for both).
    let dir = tmpdir("hold");
    let s = scene(
        "S4",
        &[
            "output.dt=0.25",
            "output.vtk_every=0",
            "resolution.sh_degree=8",
            "protocol.hold_tol=1e-3",
        ],
    );
    let rep = run_scene(&s, relax(&s, false), &opts(&dir, None)).unwrap();
    let st = rep.summary.steady.clone().unwrap();
    assert!(st.converged);
    // Closed form: dA(t) = 8 pi R (r0-R) e^{-kt} (e^k - 1) to first order in (r0 - R) = -0.1.
    // Solving dA = 1e-3 gives t* = 3.42 + ln(...)/k; the output grid (0.25) and the mesh area
    // factor (~0.98) move it by < 0.25 + 0.01.
    let (k, big_r, d0) = (2.0f64, 1.1f64, 0.1f64);
    let amp = 8.0 * std::f64::consts::PI * big_r * d0 * (k.exp() - 1.0);
    let t_star = (amp / 1e-3).ln() / k;
    assert!(
        st.t_steady >= t_star - 0.05 && st.t_steady <= t_star + 0.3,
        "{} vs {t_star}",
        st.t_steady
    );
    // Release: the centre drifts with the modulated velocity; the run ends past x_end = 10.
    assert!(rep.summary.finished);
    // Rows by x_c every 0.05 after the release: the last one is the row at x_end = 10 (to the
    // root finder's 1e-12).
    assert!(
        (rep.summary.x_final - 10.0).abs() < 1e-9,
        "{}",
        rep.summary.x_final
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn run_uninterrupted_and_resumed(lagged: bool, extra: &[&str]) {
    let mut sets = vec![
        "output.dt=0.25",
        "output.vtk_every=3",
        "output.checkpoint_every=2",
        "resolution.sh_degree=6",
        "protocol.hold_max_time=2",
        "protocol.x_end=-5",
    ];
    sets.extend_from_slice(extra);
    let s = scene("S4", &sets);
    // One directory name per variant (the tests run in parallel).
    let tag: String = extra
        .concat()
        .chars()
        .filter(char::is_ascii_alphanumeric)
        .collect();
    let d1 = tmpdir(&format!("full{lagged}{tag}"));
    run_scene(&s, relax(&s, lagged), &opts(&d1, None)).unwrap();
    // Interrupted in the hold (row 7) and among the rows by x_c after the release (row 20).
    for stop in [7, 20] {
        let d2 = tmpdir(&format!("split{lagged}{tag}{stop}"));
        let part = run_scene(&s, relax(&s, lagged), &opts(&d2, Some(stop))).unwrap();
        assert!(!part.summary.finished);
        let ck = read_checkpoint(&d2).unwrap();
        assert!(!ck.finished);
        assert_eq!(ck.x_rows.is_some(), stop == 20, "{stop}: {:?}", ck.phase);
        resume_run(ck, relax(&s, lagged), &opts(&d2, None)).unwrap();
        // Bit-for-bit: identical time series text and identical final state bits.
        let a = std::fs::read_to_string(d1.join("timeseries.csv")).unwrap();
        let b = std::fs::read_to_string(d2.join("timeseries.csv")).unwrap();
        assert_eq!(a, b);
        let (ca, cb) = (read_checkpoint(&d1).unwrap(), read_checkpoint(&d2).unwrap());
        let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(&ca.state), bits(&cb.state));
        assert_eq!(ca.stepper.accepted, cb.stepper.accepted);
        assert_eq!(ca.model_state, cb.model_state);
        let _ = std::fs::remove_dir_all(&d2);
    }
    let _ = std::fs::remove_dir_all(&d1);
}

#[test]
fn resume_reproduces_an_uninterrupted_run_bit_for_bit() {
    run_uninterrupted_and_resumed(false, &["resolution.global_every=1"]);
}

#[test]
fn resume_is_bit_exact_with_a_lagged_global_part() {
    run_uninterrupted_and_resumed(
        true,
        &["resolution.global_every=3", "resolution.global_lag=hold"],
    );
}

#[test]
fn resume_is_bit_exact_with_an_extrapolated_global_part() {
    run_uninterrupted_and_resumed(
        true,
        &["resolution.global_every=3", "resolution.global_lag=linear"],
    );
}

/// RMS centroid error against the closed form, and global solves per velocity evaluation, of
/// the lagged mock (relaxation `rate`) for each `(global_every, global_lag)`, over the rows up
/// to the time every run reaches (the error oscillates with the drift's modulation: a single
/// time would compare different phases).
fn lag_errors(rate: f64, variants: &[(&str, &str)]) -> Vec<(f64, f64)> {
    let base = [
        "output.dt=0.25",
        "output.vtk_every=0",
        "resolution.sh_degree=6",
        "protocol.hold=false",
        "protocol.x_end=-4",
    ];
    let mut res = Vec::new();
    for (ge, lag) in variants {
        let mut sets: Vec<&str> = base.to_vec();
        let g = format!("resolution.global_every={ge}");
        let l = format!("resolution.global_lag={lag}");
        sets.push(&g);
        sets.push(&l);
        let s = scene("S4", &sets);
        let d = tmpdir(&format!("lag{rate}{ge}{lag}"));
        let mut m = RadialRelaxation::new(rate, 1.1, [s.capsule.x, 0.0, 0.0], [1.0, 0.0, 0.0]);
        m.drift_omega = 1.3;
        m.lagged_drift = true;
        m.lag_linear = *lag == "linear";
        let rep = run_scene(&s, Box::new(m), &opts(&d, None)).unwrap();
        let ck = read_checkpoint(&d).unwrap();
        // Centroid error at the row times (rows by x_c after the release lie inside steps, at
        // times set by the trajectory itself, so the runs are compared in the time domain).
        let ex = exact_relax(&s);
        let errs: Vec<(f64, f64)> = ck
            .rows
            .iter()
            .map(|r| (r.t, r.x_c - ex.centre(r.t)[0]))
            .collect();
        let c = rep.summary.cost;
        res.push((errs, c.global_solves as f64 / c.solver_calls as f64));
        let _ = std::fs::remove_dir_all(&d);
    }
    let t_common = res
        .iter()
        .map(|r| r.0.last().unwrap().0)
        .fold(f64::INFINITY, f64::min);
    let rms = |e: &[(f64, f64)]| {
        let w: Vec<f64> = e.iter().filter(|p| p.0 <= t_common).map(|p| p.1).collect();
        (w.iter().map(|v| v * v).sum::<f64>() / w.len() as f64).sqrt()
    };
    res.iter().map(|(e, r)| (rms(e), *r)).collect()
}

/// Largest error of the rows' `V_cap` against the drift's closed form, for the mock whose
/// drift is the global part, in an unlagged run (every stage solves), the rows carrying it by
/// `lag` between solves.
fn unlagged_row_velocity_error(lag: capsule_constriction::scene::GlobalLagKind) -> f64 {
    let s = scene(
        "S4",
        &[
            "output.vtk_every=0",
            "resolution.sh_degree=6",
            "protocol.hold=false",
            "protocol.x_end=-4",
            "resolution.dt_max=0.05",
        ],
    );
    let d = tmpdir(&format!("rowvel{lag:?}"));
    let mut m = RadialRelaxation::new(2.0, 1.1, [s.capsule.x, 0.0, 0.0], [1.0, 0.0, 0.0]);
    m.drift_omega = 1.3;
    m.lagged_drift = true;
    m.lag_linear = lag == capsule_constriction::scene::GlobalLagKind::Linear;
    run_scene(&s, Box::new(m), &opts(&d, None)).unwrap();
    let ck = read_checkpoint(&d).unwrap();
    let _ = std::fs::remove_dir_all(&d);
    // The radial relaxation averages out of the centroid velocity: V_cap = 1 + sin(1.3 t) / 2.
    ck.rows
        .iter()
        .map(|r| (r.v_cap - (1.0 + 0.5 * (1.3 * r.t).sin())).abs())
        .fold(0.0, f64::max)
}

#[test]
fn rows_of_an_unlagged_run_interpolate_the_global_part() {
    // Every stage solves, so the only evaluations without a solve are the output rows' (at
    // times inside the last step). Holding the last solve gives a row the global part of the
    // step's end, an error first order in the step (0.19 % on V_cap(0) of the standard S4
    // passage at Ca 0.3); the rule the driver gives the models under "every stage"
    // (`RefreshRule::model_lag`) extrapolates the step's last two stage solves, second order.
    // Measured (steps <= 0.05): held 3.1e-2, the driver's rule 1.8e-3.
    use capsule_constriction::lagged::RefreshRule;
    use capsule_constriction::scene::GlobalLagKind;
    let rule = RefreshRule::new(1, GlobalLagKind::Hold).model_lag();
    let (held, driver) = (
        unlagged_row_velocity_error(GlobalLagKind::Hold),
        unlagged_row_velocity_error(rule),
    );
    eprintln!("row V_cap error: held {held:.3e}, the driver's rule {driver:.3e}");
    assert!(held > 1e-3, "the test lost its sensitivity: {held:.3e}");
    assert!(driver < held / 4.0, "held {held:.3e}, driver {driver:.3e}");
}

#[test]
fn lagged_global_part_error_grows_with_the_lag() {
    // Drift modulated at omega = 1.3 as the "global" part, frozen over `global_every` steps.
    // A frozen value is a first-order (in the lag window k h) approximation, so the centroid
    // error grows roughly like (k - 1): lags 2 and 4 differ by a factor ~3 (accept 1.5..6;
    // measured as the RMS error over the rows up to a common time),
    // lag 1 is exact up to the step tolerance, and global solves drop by ~k.
    let r = lag_errors(2.0, &[("1", "hold"), ("2", "hold"), ("4", "hold")]);
    let (e1, e2, e4) = (r[0].0, r[1].0, r[2].0);
    // Draft tolerance 1e-3 per step on positions: lag 1 within 1e-2 over 4 radii of travel.
    // Measured about 1.2e-5, 5e-2, 1e-1 (RMS over every fifth row).
    assert!(e1 < 1e-2, "{e1}");
    assert!(e2 > e1 && e4 / e2 > 1.5 && e4 / e2 < 6.0, "{e1} {e2} {e4}");
    // Lagging cuts the global solves per velocity evaluation: 1 at lag 1, ~1/(3k) after.
    assert!(r[0].1 > 0.99 && r[2].1 < 0.2, "{r:?}");
}

#[test]
fn extrapolated_global_part_is_second_order_in_the_lag() {
    // The same drift, with a stiffer relaxation (rate 100) so that the steps, and the lag
    // window k h, are short against the modulation's period: the hold's error is first order
    // in the window (doubling k doubles it), the linear extrapolation's second order (doubling
    // k quadruples it) and much smaller. Measured (RMS centroid error): hold 9.0e-3 (k = 2),
    // 1.77e-2 (k = 4); linear 9.0e-4, 3.5e-3. With long windows (rate 2, omega k h ~ 2) the
    // extrapolation is worse than the hold (5.5e-2 against 4.7e-2 at k = 2: the extrapolated
    // sine overshoots), which is why it is not the default without a measurement.
    // `global_every = 1` with `linear` solves once per step (at its first stage) and
    // extrapolates through the other stages: the smallest window, about a quarter of the
    // solves of the unlagged run (1 of 4 evaluations, the first stage no longer reused).
    let r = lag_errors(
        100.0,
        &[
            ("2", "hold"),
            ("4", "hold"),
            ("2", "linear"),
            ("4", "linear"),
            ("1", "linear"),
        ],
    );
    let (h2, h4, l2, l4, l1) = (r[0].0, r[1].0, r[2].0, r[3].0, r[4].0);
    eprintln!("rate 100: hold {h2:.3e} {h4:.3e}, linear {l1:.3e} {l2:.3e} {l4:.3e}; {r:?}");
    assert!(l1 < l2 / 2.0 && r[4].1 > 0.2 && r[4].1 < 0.3, "{r:?}");
    assert!(l2 < h2 / 5.0 && l4 < h4 / 2.5, "{r:?}");
    assert!(
        h4 / h2 > 1.5 && h4 / h2 < 2.5,
        "hold not first order: {r:?}"
    );
    assert!(
        l4 / l2 > 3.0 && l4 / l2 < 5.0,
        "linear not second order: {r:?}"
    );
}

fn exact_relax(s: &Scene) -> RadialRelaxation {
    let mut m = RadialRelaxation::new(2.0, 1.1, [s.capsule.x, 0.0, 0.0], [1.0, 0.0, 0.0]);
    m.drift_omega = 1.3;
    m
}

/// A small shear scene with a row every 0.1 and a checkpoint at every row (the failing models').
fn checkpointed_shear() -> Scene {
    scene(
        "shear",
        &[
            "output.dt=0.1",
            "output.checkpoint_every=1",
            "resolution.sh_degree=4",
        ],
    )
}

/// A model whose velocity blows up after t = 0.5.
struct Exploding;
impl VelocityModel for Exploding {
    fn velocity(
        &mut self,
        t: f64,
        x: &[f64],
        out: &mut [f64],
        _r: bool,
    ) -> Result<(), DriverError> {
        for (u, p) in out.iter_mut().zip(x) {
            *u = if t > 0.5 { f64::NAN } else { 0.1 * p };
        }
        Ok(())
    }
    fn describe(&self) -> Vec<String> {
        vec!["exploding test model".into()]
    }
}

/// A model whose evaluation a library refuses from `t_fail` on (as a folded membrane's volume
/// or a point outside the walls is refused).
struct Refused {
    t_fail: f64,
}
impl VelocityModel for Refused {
    fn velocity(
        &mut self,
        t: f64,
        x: &[f64],
        out: &mut [f64],
        _r: bool,
    ) -> Result<(), DriverError> {
        if t >= self.t_fail {
            return Err(capsule_diagnostics::DiagnosticsError::NonFinite {
                what: "enclosed volume",
                index: 0,
                value: f64::NAN,
            }
            .into());
        }
        for (u, p) in out.iter_mut().zip(x) {
            *u = 0.1 * p;
        }
        Ok(())
    }
    fn describe(&self) -> Vec<String> {
        vec!["refused test model".into()]
    }
}

#[test]
fn a_state_a_library_refuses_mid_run_is_an_instability_and_at_the_start_the_error_itself() {
    let d = tmpdir("refused");
    let s = checkpointed_shear();
    let e = run_scene(&s, Box::new(Refused { t_fail: 0.5 }), &opts(&d, None)).unwrap_err();
    match &e {
        DriverError::Unstable {
            t,
            step,
            what,
            checkpoint,
            ..
        } => {
            // Rows every 0.1 end the steps there, so the last accepted step is at or after
            // 0.4 (0.3: one row's margin) and before the refusal at 0.5.
            assert!(*t < 0.5 && *t > 0.3 && *step > 0, "t = {t}, step {step}");
            assert!(what.contains("enclosed volume"), "{what}");
            assert!(checkpoint.ends_with("checkpoint.json"));
            assert!(read_checkpoint(&d).unwrap().stepper.t < 0.5);
        }
        other => panic!("{other:?}"),
    }
    // Refused at the first evaluation: the scene's error, not an instability.
    let d0 = tmpdir("refused-at-start");
    let e = run_scene(&s, Box::new(Refused { t_fail: 0.0 }), &opts(&d0, None)).unwrap_err();
    assert!(matches!(e, DriverError::Diagnostics(_)), "{e:?}");
    let _ = std::fs::remove_dir_all(&d);
    let _ = std::fs::remove_dir_all(&d0);
}

#[test]
fn unstable_run_stops_with_advice_and_keeps_the_checkpoint() {
    let d = tmpdir("explode");
    let s = checkpointed_shear();
    let e = run_scene(&s, Box::new(Exploding), &opts(&d, None)).unwrap_err();
    match &e {
        DriverError::Unstable {
            t,
            checkpoint,
            advice,
            ..
        } => {
            assert!(*t >= 0.5 - 1e-12 && *t < 0.6, "{t}");
            assert!(!advice.is_empty());
            let ck = read_checkpoint(&d).unwrap();
            assert!(ck.state.iter().all(|v| v.is_finite()));
            assert!(ck.stepper.t <= 0.5 + 1e-12);
            assert!(checkpoint.ends_with("checkpoint.json"));
        }
        other => panic!("{other:?}"),
    }
    let _ = std::fs::remove_dir_all(&d);
}
