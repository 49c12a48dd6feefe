//! Deformed channels: manufactured smooth solutions with spectral convergence, background flow
//! symmetry and flux conservation.

mod common;
use channel_geometry::{Channel, Spanwise};
use channel_stokes::{ChannelError, ChannelSolver, ChannelSolverParams, MappedPreconditioner};
use common::{Constriction, Flat};
use std::f64::consts::PI;
use std::sync::Arc;

fn constricted(length: f64, depth: f64, l: f64, yb: f64, d: i32) -> Arc<Channel> {
    let top = Constriction {
        l,
        h: 1.6,
        yb,
        d,
        sign: 1.0,
    };
    let bottom: Box<dyn channel_geometry::WallProfile> = if yb == 0.0 {
        Box::new(Constriction {
            l,
            h: 1.6,
            yb,
            d,
            sign: -1.0,
        })
    } else {
        Box::new(Flat(-2.0))
    };
    Arc::new(Channel {
        length,
        depth,
        spanwise: Spanwise::Periodic,
        bottom,
        top: Box::new(top),
    })
}

/// Div-free field `u = curl(psi e_z) + curl(chi e_x)`, `psi = sin(a x) sin(c y + ph)`,
/// `chi = sin(a x) cos(b z) cos(d y)`, pressure `cos(a x) sin(b z) sin(e y)`: every term is a
/// Laplacian eigenfunction, so the force is closed-form.
struct Mf {
    a: f64,
    b: f64,
}
const C: f64 = 0.6;
const PH: f64 = 0.4;
const D: f64 = 0.5;
const E: f64 = 0.7;
impl Mf {
    fn u(&self, p: [f64; 3]) -> [f64; 3] {
        let (a, b) = (self.a, self.b);
        let [x, y, z] = p;
        [
            C * (a * x).sin() * (C * y + PH).cos() + 0.5 * (E * y).cos(),
            -a * (a * x).cos() * (C * y + PH).sin()
                - b * (a * x).sin() * (b * z).sin() * (D * y).cos(),
            D * (a * x).sin() * (b * z).cos() * (D * y).sin(),
        ]
    }
    fn f(&self, p: [f64; 3]) -> [f64; 3] {
        let (a, b) = (self.a, self.b);
        let [x, y, z] = p;
        let l1 = a * a + C * C;
        let l2 = a * a + b * b + D * D;
        [
            l1 * C * (a * x).sin() * (C * y + PH).cos() + 0.5 * E * E * (E * y).cos()
                - a * (a * x).sin() * (b * z).sin() * (E * y).sin(),
            -l1 * a * (a * x).cos() * (C * y + PH).sin()
                - l2 * b * (a * x).sin() * (b * z).sin() * (D * y).cos()
                + E * (a * x).cos() * (b * z).sin() * (E * y).cos(),
            l2 * D * (a * x).sin() * (b * z).cos() * (D * y).sin()
                + b * (a * x).cos() * (b * z).cos() * (E * y).sin(),
        ]
    }
    /// `D mean_x int_{b(x)}^{t(x)} u dy` by the trapezoid rule on 4096 points (spectrally
    /// accurate for the smooth periodic integrand).
    fn flux(&self, ch: &Channel) -> f64 {
        let n = 4096;
        let mut s = 0.0;
        for i in 0..n {
            let x = -0.5 * ch.length + ch.length * i as f64 / n as f64;
            let (yb, yt) = (ch.bottom_at(x)[0], ch.top_at(x)[0]);
            s += C * (self.a * x).sin() * ((C * yt + PH).sin() - (C * yb + PH).sin()) / C
                + 0.5 * ((E * yt).sin() - (E * yb).sin()) / E;
        }
        ch.depth * s / n as f64
    }
}

fn mf_error(ch: Arc<Channel>, nx: usize, ny: usize) -> (f64, usize, f64) {
    let m = Mf {
        a: 2.0 * PI / ch.length,
        b: 2.0 * PI / ch.depth,
    };
    let q = m.flux(&ch);
    let p = ChannelSolverParams {
        nx,
        ny,
        nz: 4,
        tol: 1e-10,
        max_iter: 300,
        ..Default::default()
    };
    let mut s = ChannelSolver::new(ch, p).unwrap();
    s.set_force_with(|x| m.f(x));
    s.set_wall_velocity_with(|x| m.u(x));
    // Coarse grids stall slightly above 1e-10 (aliasing of the metric products); the field of
    // a stalled solve is still returned and its error is what the convergence study measures.
    let (it, res) = match s.solve(q) {
        Ok(i) => (i.iterations, i.residual),
        Err(ChannelError::NotConverged {
            iterations,
            residual,
            ..
        }) if residual < 1e-6 => (iterations, residual),
        Err(e) => panic!("{e}"),
    };
    let f = s.field();
    let g = f.grid();
    let mut err: f64 = 0.0;
    for ix in 0..g.nx {
        for iy in 0..g.ny {
            for iz in 0..g.nz {
                let e = m.u(g.node(ix, iy, iz));
                let k = g.index(ix, iy, iz);
                for c in 0..3 {
                    err = err.max((f.grid_values(c)[k] - e[c]).abs());
                }
            }
        }
    }
    (err, it, res)
}

fn assert_spectral(name: &str, ch: impl Fn() -> Arc<Channel>, grids: &[(usize, usize)], last: f64) {
    let mut errs = Vec::new();
    for &(nx, ny) in grids {
        let (e, it, res) = mf_error(ch(), nx, ny);
        eprintln!("{name} nx={nx} ny={ny}: err {e:.3e}, {it} iterations, residual {res:.1e}");
        errs.push(e);
    }
    // Spectral (geometric) decay: each refinement gains at least a factor 10 until the
    // GMRES tolerance level (1e-10 relative, ~1e-8 absolute after amplification) is reached.
    for w in errs.windows(2) {
        assert!(w[1] < 0.1 * w[0] || w[1] < 1e-8, "{name}: {errs:?}");
    }
    assert!(*errs.last().unwrap() < last, "{name}: {errs:?}");
}

#[test]
fn manufactured_symmetric_constriction_converges_spectrally() {
    // Smooth periodic walls: the constriction spans the period (l = L, d = 2), gap 4 -> 1.6.
    assert_spectral(
        "symmetric",
        || constricted(8.0, 4.0, 8.0, 0.0, 2),
        &[(8, 9), (12, 13), (16, 17), (24, 21)],
        1e-7,
    );
}

#[test]
fn manufactured_asymmetric_constriction_converges_spectrally() {
    // yb = 2: flat bottom wall at -2, top wall down to -0.4 (gap 1.6).
    assert_spectral(
        "asymmetric",
        || constricted(8.0, 4.0, 8.0, 2.0, 2),
        &[(8, 9), (12, 13), (16, 17), (24, 21)],
        1e-7,
    );
}

#[test]
#[ignore = "slow: d = 48 needs nx ~ 96; cargo test --profile ci -p channel-stokes --test mapped -- --ignored"]
fn manufactured_rounded_rectangle_converges_spectrally() {
    // d = 48 rounded rectangle with l = L = 6: sin^48 is analytic, its walls vary on a scale
    // l/(pi sqrt(48)) ~ 0.28, so the x-resolution needed is much finer.
    assert_spectral(
        "rounded d=48",
        || constricted(6.0, 4.0, 6.0, 0.0, 48),
        &[(32, 13), (48, 17), (64, 21), (96, 25)],
        1e-5,
    );
}

#[test]
fn symmetric_constriction_background_is_mirror_symmetric_and_conserves_flux() {
    // Background flow through a constriction in the middle of a longer period (S-like).
    let ch = constricted(12.0, 4.0, 12.0, 0.0, 2);
    let p = ChannelSolverParams {
        nx: 24,
        ny: 17,
        nz: 4,
        tol: 1e-10,
        max_iter: 200,
        ..Default::default()
    };
    let mut s = ChannelSolver::new(ch, p).unwrap();
    let (bg, info) = s.background(1.0).unwrap();
    eprintln!("background: {info:?}");
    let g = bg.grid();
    let q = 1.0 * 4.0 * 4.0; // U * inlet gap * depth
    let (u, v, w) = (bg.grid_values(0), bg.grid_values(1), bg.grid_values(2));
    let mut asym: f64 = 0.0;
    for ix in 0..g.nx {
        let mx = (g.nx - ix) % g.nx; // x -> -x on the grid x_i = -L/2 + i dx
        for iy in 0..g.ny {
            let my = g.ny - 1 - iy; // y -> -y (symmetric walls, symmetric nodes)
            for iz in 0..g.nz {
                let k = g.index(ix, iy, iz);
                asym = asym
                    .max((u[k] - u[g.index(mx, iy, iz)]).abs())
                    .max((u[k] - u[g.index(ix, my, iz)]).abs())
                    .max((v[k] + v[g.index(mx, iy, iz)]).abs())
                    .max((v[k] + v[g.index(ix, my, iz)]).abs())
                    .max(w[k].abs());
            }
        }
        // Flux through every grid plane: the mean flux is imposed exactly, the per-plane flux is
        // constant only up to the discretization error of div u = 0 (measured 3.4e-8 at this
        // grid); 1e-6 leaves a margin of 30.
        let qx = bg.flux_at(ix);
        assert!((qx - q).abs() < 1e-6 * q, "flux at ix={ix}: {qx} vs {q}");
    }
    // Mirror symmetry holds to the solver tolerance (the discretization is symmetric).
    assert!(asym < 1e-8, "asymmetry {asym}");
    // The constriction raises the pressure drop above plane Poiseuille (-12 U / H^2 = -0.75).
    assert!(
        info.pressure_gradient[0] < -0.75,
        "{:?}",
        info.pressure_gradient
    );
}

#[test]
fn warm_start_needs_fewer_iterations() {
    let ch = constricted(8.0, 4.0, 8.0, 0.0, 2);
    let m = Mf {
        a: 2.0 * PI / 8.0,
        b: 2.0 * PI / 4.0,
    };
    let p = ChannelSolverParams {
        nx: 16,
        ny: 13,
        nz: 4,
        tol: 1e-8,
        max_iter: 200,
        ..Default::default()
    };
    let mut s = ChannelSolver::new(ch, p).unwrap();
    s.set_force_with(|x| m.f(x));
    s.set_wall_velocity_with(|x| m.u(x));
    let cold = s.solve(1.0).unwrap();
    // Perturb the data by 1 % (a time step): the warm start begins 1e-2 away from the answer.
    s.set_force_with(|x| m.f(x).map(|v| 1.01 * v));
    let warm = s.solve(1.0).unwrap();
    eprintln!("cold {cold:?}\nwarm {warm:?}");
    assert!(
        warm.iterations < cold.iterations,
        "{} vs {}",
        warm.iterations,
        cold.iterations
    );
    assert!(warm.residual <= 1e-8);
}

#[test]
#[ignore = "diagnostic: cold-start iterations vs constriction depth"]
fn iterations_vs_amplitude() {
    for h in [3.99, 3.9, 3.5, 2.5, 1.6] {
        let top = Constriction {
            l: 8.0,
            h,
            yb: 0.0,
            d: 2,
            sign: 1.0,
        };
        let bot = Constriction {
            l: 8.0,
            h,
            yb: 0.0,
            d: 2,
            sign: -1.0,
        };
        let ch = Arc::new(Channel {
            length: 8.0,
            depth: 4.0,
            spanwise: Spanwise::Periodic,
            bottom: Box::new(bot),
            top: Box::new(top),
        });
        let m = Mf {
            a: 2.0 * PI / ch.length,
            b: 2.0 * PI / ch.depth,
        };
        let q = m.flux(&ch);
        let p = ChannelSolverParams {
            nx: 16,
            ny: 13,
            nz: 4,
            tol: 1e-10,
            max_iter: 80,
            ..Default::default()
        };
        let mut s = ChannelSolver::new(ch, p).unwrap();
        s.set_force_with(|x| m.f(x));
        s.set_wall_velocity_with(|x| m.u(x));
        let r = s.solve(q);
        eprintln!("h={h}: {r:?}");
    }
}

#[test]
fn accept_residual_turns_a_stalled_solve_into_a_reported_one() {
    // Two Krylov iterations cannot reach 1e-12 on a constricted background flow: with the
    // default `accept_residual` the solve fails, with a generous one it returns the residual.
    let params = |accept_residual| ChannelSolverParams {
        nx: 16,
        ny: 13,
        nz: 4,
        tol: 1e-12,
        max_iter: 2,
        warm_start: false,
        accept_residual,
        ..Default::default()
    };
    let mut strict = ChannelSolver::new(constricted(12.0, 4.0, 12.0, 0.0, 2), params(0.0)).unwrap();
    match strict.background(1.0) {
        Err(ChannelError::NotConverged { residual, tol, .. }) => assert!(residual > tol),
        other => panic!("expected NotConverged, got {other:?}"),
    }
    let mut lenient =
        ChannelSolver::new(constricted(12.0, 4.0, 12.0, 0.0, 2), params(1.0)).unwrap();
    let (_, info) = lenient.background(1.0).unwrap();
    // The reported residual is the stalled one: above tol, at most the accepted level.
    assert!(info.residual > 1e-12 && info.residual <= 1.0, "{info:?}");
}

#[test]
fn wall_velocity_with_discrete_net_injection_converges() {
    // The normal wall velocity of a smooth divergence-free field on the curved S4 walls has a
    // net injection of zero, but not its discrete version: without the slack column the
    // mapped operator is singular and GMRES stalled at a relative residual of 5e-2 for this
    // data (6e-4 for the full wall velocity, 2e-4 with the force as well; S4 draft grid
    // 48 x 17 x 24, measured before the fix). Now each converges to the requested 1e-8.
    let ch = Arc::new(channel_geometry::preset("S4").unwrap().build().unwrap());
    let m = Mf {
        a: 2.0 * PI / ch.length,
        b: 2.0 * PI / ch.depth,
    };
    let p = ChannelSolverParams {
        nx: 48,
        ny: 17,
        nz: 8,
        tol: 1e-8,
        max_iter: 400,
        warm_start: false,
        ..Default::default()
    };
    let mut s = ChannelSolver::new(ch, p).unwrap();
    s.set_force_with(|_| [0.0; 3]);
    s.set_wall_velocity_with(|x| [0.0, m.u(x)[1], 0.0]);
    let wall_v = s.solve(0.0).unwrap();
    s.set_force_with(|x| m.f(x));
    s.set_wall_velocity_with(|x| m.u(x));
    let full = s.solve(0.0).unwrap();
    eprintln!("wall v only: {wall_v:?}\nforce and wall velocity: {full:?}");
    for info in [wall_v, full] {
        assert!(info.residual <= 1e-8, "{info:?}");
    }
}

#[test]
#[ignore = "measurement (docs/performance.md): cargo test --profile ci -p channel-stokes --test mapped s4_draft -- --ignored --nocapture"]
fn s4_draft_grid_cold_and_warm_iterations() {
    // The driver's draft grid on S4: cold background, then a GGEM-like wall bump (a capsule
    // near the top wall at x = -1.5) cold, then the same bump moved by 0.01 (one time step)
    // warm-started, at the tolerances the fidelity presets use.
    let ch = Arc::new(channel_geometry::preset("S4").unwrap().build().unwrap());
    let bump = |xc: f64| {
        move |x: [f64; 3]| {
            let r2 = (x[0] - xc).powi(2) + x[2].powi(2);
            let g = (-r2 / 0.8).exp();
            [0.3 * g, -0.5 * g * x[1].signum(), 0.1 * g * x[2]]
        }
    };
    for tol in [1e-5, 1e-8] {
        let p = ChannelSolverParams {
            nx: 48,
            ny: 17,
            nz: 24,
            tol,
            max_iter: 300,
            ..Default::default()
        };
        let mut s = ChannelSolver::new(ch.clone(), p).unwrap();
        let t = std::time::Instant::now();
        let (_, bg) = s.background(1.0).unwrap();
        let t_bg = t.elapsed();
        s.set_force_with(|_| [0.0; 3]);
        s.set_wall_velocity_with(bump(-1.5));
        let t = std::time::Instant::now();
        let cold = s.solve(0.0).unwrap();
        let t_cold = t.elapsed();
        s.set_wall_velocity_with(bump(-1.49));
        let t = std::time::Instant::now();
        let warm = s.solve(0.0).unwrap();
        let t_warm = t.elapsed();
        eprintln!(
            "tol {tol:.0e}: background {} its ({t_bg:?}, incl. the one-off null vector), bump cold {} its ({t_cold:?}), warm {} its ({t_warm:?})",
            bg.iterations, cold.iterations, warm.iterations
        );
        assert!(warm.iterations < cold.iterations);
    }
}

/// Resident set size of this process (Linux `/proc/self/status`), MiB; 0 elsewhere.
fn rss_mib() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|t| {
            t.lines().find(|l| l.starts_with("VmRSS:")).and_then(|l| {
                l.split_whitespace()
                    .nth(1)
                    .and_then(|v| v.parse::<f64>().ok())
            })
        })
        .map_or(0.0, |kb| kb / 1024.0)
}

/// The iterations of a solve, `max_iter` (300) for one that did not converge.
fn solved(r: Result<channel_stokes::SolveInfo, ChannelError>) -> channel_stokes::SolveInfo {
    match r {
        Ok(i) => i,
        Err(ChannelError::NotConverged {
            iterations,
            residual,
            ..
        }) => {
            eprintln!("not converged: residual {residual:.1e} after {iterations}");
            channel_stokes::SolveInfo {
                iterations,
                residual,
                ..Default::default()
            }
        }
        Err(e) => panic!("{e}"),
    }
}

/// One preset at one grid: background cold, the wall bump cold and moved by 0.01 warm, with
/// each preconditioner; prints iterations and times.
fn preset_iterations(name: &str, nx: usize, tol: f64, kind: MappedPreconditioner) -> [usize; 3] {
    let ch = Arc::new(channel_geometry::preset(name).unwrap().build().unwrap());
    let bump = |xc: f64| {
        move |x: [f64; 3]| {
            let r2 = (x[0] - xc).powi(2) + x[2].powi(2);
            let g = (-r2 / 0.8).exp();
            [0.3 * g, -0.5 * g * x[1].signum(), 0.1 * g * x[2]]
        }
    };
    let env = |k: &str, d: usize| {
        std::env::var(k)
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(d)
    };
    let (ny, nz) = (env("MAPPED_NY", 17), env("MAPPED_NZ", 24));
    let p = ChannelSolverParams {
        nx,
        ny,
        nz,
        tol,
        max_iter: 300,
        preconditioner: kind,
        // The measurement compares the two preconditioners on every grid asked for.
        preconditioner_memory: f64::INFINITY,
        ..Default::default()
    };
    let mut s = ChannelSolver::new(ch, p).unwrap();
    let rss0 = rss_mib();
    let t = std::time::Instant::now();
    let (_, bg) = s.background(1.0).unwrap();
    let t_bg = t.elapsed();
    if let Some((nnz, secs, bytes)) = s.preconditioner_build() {
        eprintln!(
            "{name} {nx}x{ny}x{nz}: preconditioner {nnz} assembled nonzeros, built in {secs:.2} s, factors {:.3} GB (estimate {:.3} GB), resident memory +{:.0} MiB over the first solve",
            bytes / 1e9,
            s.preconditioner_choice().map_or(f64::NAN, |(_, e)| e) / 1e9,
            rss_mib() - rss0
        );
    }
    s.set_force_with(|_| [0.0; 3]);
    s.set_wall_velocity_with(bump(-1.5));
    let t = std::time::Instant::now();
    let cold = solved(s.solve(0.0));
    let t_cold = t.elapsed();
    s.set_wall_velocity_with(bump(-1.49));
    let t = std::time::Instant::now();
    let warm = solved(s.solve(0.0));
    let t_warm = t.elapsed();
    // The bump keeps moving by 0.01 per solve: from the fourth solve on, the guess combines
    // three previous moving solves (`warm_history` = 3), as in a run's time steps.
    let mut moving = Vec::new();
    let t = std::time::Instant::now();
    for k in 2..7 {
        s.set_wall_velocity_with(bump(-1.5 + 0.01 * k as f64));
        moving.push(solved(s.solve(0.0)).iterations);
    }
    let t_moving = t.elapsed() / moving.len() as u32;
    eprintln!(
        "{name} {nx}x{ny}x{nz} {kind:?} tol {tol:.0e}: background {} its ({t_bg:.2?}, incl. setup and null vector), bump cold {} its ({t_cold:.2?}), warm {} its ({t_warm:.2?}), moving on {moving:?} its ({t_moving:.2?} per solve)",
        bg.iterations, cold.iterations, warm.iterations
    );
    [bg.iterations, cold.iterations, warm.iterations]
}

#[test]
#[ignore = "measurement (docs/performance.md): cargo test --profile ci -p channel-stokes --test mapped presets_draft -- --ignored --nocapture"]
fn presets_draft_grid_iterations_by_preconditioner() {
    let only = std::env::var("MAPPED_PRESETS").unwrap_or_else(|_| "S4,S6,S8,A6,R6".into());
    let nx_env = std::env::var("MAPPED_NX").ok().and_then(|v| v.parse().ok());
    for name in only.split(',') {
        let nx = nx_env.unwrap_or(48);
        let mut fd = [0; 3];
        for kind in [
            MappedPreconditioner::FiniteDifference,
            MappedPreconditioner::FlatMeanGap,
        ] {
            if kind == MappedPreconditioner::FlatMeanGap
                && std::env::var("MAPPED_SKIP_FLAT").is_ok()
            {
                continue;
            }
            let its = preset_iterations(name, nx, 1e-8, kind);
            if kind == MappedPreconditioner::FiniteDifference {
                fd = its;
            } else {
                // The finite-difference blocks never need more iterations than the flat one.
                assert!(
                    fd.iter().zip(&its).all(|(a, b)| a <= b),
                    "{name}: {fd:?} vs {its:?}"
                );
            }
        }
    }
}

/// The wall-bump problem of the S4 draft test on a small constricted grid, with a given
/// preconditioner: `(cold iterations, field)`.
fn small_bump_solve(
    kind: MappedPreconditioner,
    tol: f64,
) -> (usize, usize, channel_stokes::ChannelField) {
    let ch = constricted(12.0, 4.0, 6.0, 0.0, 2);
    let p = ChannelSolverParams {
        nx: 24,
        ny: 13,
        nz: 8,
        tol,
        max_iter: 300,
        preconditioner: kind,
        ..Default::default()
    };
    let mut s = ChannelSolver::new(ch, p).unwrap();
    let bump = |xc: f64| {
        move |x: [f64; 3]| {
            let r2 = (x[0] - xc).powi(2) + x[2].powi(2);
            let g = (-r2 / 0.8).exp();
            [0.3 * g, -0.5 * g * x[1].signum(), 0.1 * g * x[2]]
        }
    };
    s.set_force_with(|x| [0.2 * (-(x[0] * x[0])).exp(), 0.0, 0.0]);
    s.set_wall_velocity_with(bump(-1.5));
    let cold = s.solve(1.0).unwrap();
    s.set_wall_velocity_with(bump(-1.49));
    let warm = s.solve(1.0).unwrap();
    (cold.iterations, warm.iterations, s.field().clone())
}

#[test]
fn finite_difference_preconditioner_converges_to_the_flat_preconditioned_solution() {
    // Both solves reach a relative residual of 1e-10; the solutions then differ by at most
    // the condition number times that: 1e-7 of the largest velocity leaves a factor 1000.
    let (_, _, a) = small_bump_solve(MappedPreconditioner::FiniteDifference, 1e-10);
    let (_, _, b) = small_bump_solve(MappedPreconditioner::FlatMeanGap, 1e-10);
    let (mut diff, mut scale): (f64, f64) = (0.0, 0.0);
    for c in 0..3 {
        for (x, y) in a.grid_values(c).iter().zip(b.grid_values(c)) {
            diff = diff.max((x - y).abs());
            scale = scale.max(x.abs());
        }
    }
    assert!(diff < 1e-7 * scale, "difference {diff:e}, scale {scale:e}");
}

#[test]
fn finite_difference_preconditioner_iteration_counts_stay_low() {
    // Regression guard, measured on this 24 x 13 x 8 grid (l = 6, gap 4 -> 1.6) at 1e-8 when
    // the finite-difference preconditioner was introduced: cold 15 / warm 12 iterations (flat
    // preconditioner: 40 / 34). The bounds leave a 1/3 margin over the measured counts and stay
    // far below the flat ones.
    let (cold, warm, _) = small_bump_solve(MappedPreconditioner::FiniteDifference, 1e-8);
    let (fcold, fwarm, _) = small_bump_solve(MappedPreconditioner::FlatMeanGap, 1e-8);
    eprintln!("finite differences: cold {cold}, warm {warm}; flat: cold {fcold}, warm {fwarm}");
    assert!(cold <= COLD_BOUND && warm <= WARM_BOUND, "{cold} / {warm}");
    assert!(cold < fcold && warm < fwarm);
}
/// Bounds of `finite_difference_preconditioner_iteration_counts_stay_low` (measured 15 / 12).
const COLD_BOUND: usize = 20;
const WARM_BOUND: usize = 16;

/// Iterations of a sequence of solves whose force is a Gaussian blob moving along the S4
/// constriction by `0.05` per solve (a capsule's time steps), with `warm_history` previous
/// solves combined into each initial guess; every solve to `1e-8`.
fn moving_blob_iterations(history: usize, solves: usize) -> Vec<usize> {
    let ch = constricted(12.0, 6.0, 4.0, 0.0, 2);
    let p = ChannelSolverParams {
        nx: 32,
        ny: 17,
        nz: 8,
        tol: 1e-8,
        max_iter: 200,
        warm_history: history,
        ..Default::default()
    };
    let mut s = ChannelSolver::new(ch, p).unwrap();
    let mut its = Vec::new();
    for k in 0..solves {
        let c = [-1.5 + 0.05 * k as f64, 0.3, 0.2];
        s.set_force_with(common::gaussian_blob(c, [1.0, 0.3, 0.0]));
        let info = s.solve(1.0).unwrap();
        assert!(info.residual <= 1e-8, "{info:?}");
        its.push(info.iterations);
    }
    its
}

/// The warm start from several previous solves (the projection onto their right-hand sides)
/// needs fewer iterations than the previous solution alone when the data move smoothly: its
/// initial residual is the data's second or third difference instead of the first.
#[test]
fn a_guess_from_three_solves_beats_the_previous_solution() {
    let (one, three) = (moving_blob_iterations(1, 8), moving_blob_iterations(3, 8));
    eprintln!("history 1: {one:?}\nhistory 3: {three:?}");
    // The first solve is cold in both, the second has one previous solve in both.
    assert_eq!(one[..2], three[..2]);
    let (s1, s3) = (
        one[3..].iter().sum::<usize>(),
        three[3..].iter().sum::<usize>(),
    );
    assert!(s3 * 10 <= s1 * 8, "{s3} vs {s1}: less than 20 % saved");
}
