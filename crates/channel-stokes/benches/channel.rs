//! `channel-stokes/<operation>/<grid>`: time per solve (execute only, planning excluded),
//! straight vs constricted, cold vs warm start, 1 and 2 threads, and the transform baseline.
//! `CHANNEL_BENCH_STRAIGHT_ONLY=1` skips the (slow) constricted rows. `duct_*` rows: the
//! straight 4 x 4 square duct at the draft and standard grids (planning time, dominated by the
//! per-`|kx|` LU factors, printed to stderr), and the D6 duct cold / warm at the draft grid; `CHANNEL_BENCH_DUCT_PAPER=1` adds 128 x 33 x 33
//! (~2.3 GB of factors); `CHANNEL_BENCH_DUCT_ONLY=1` skips the channel rows.

use channel_geometry::{Channel, Spanwise, WallProfile};
use channel_stokes::{ChannelSolver, ChannelSolverParams, Interpolation, MappedPreconditioner};
use criterion::{Criterion, criterion_group, criterion_main};
use std::f64::consts::PI;
use std::sync::Arc;
use std::time::Duration;

#[derive(Debug)]
struct Flat(f64);
impl WallProfile for Flat {
    fn eval(&self, _x: f64) -> [f64; 3] {
        [self.0, 0.0, 0.0]
    }
}

/// Symmetric sinusoidal constriction (docs/model.md, Geometry; S6-like: l = 6, h = 1.6), period L.
#[derive(Debug)]
struct Con {
    l: f64,
    sign: f64,
}
impl WallProfile for Con {
    fn eval(&self, x: f64) -> [f64; 3] {
        if x.abs() > 0.5 * self.l {
            return [2.0 * self.sign, 0.0, 0.0];
        }
        let (base, amp, k) = (0.8, 1.2, PI / self.l);
        let (s, c) = (k * x).sin_cos();
        let y = [
            base + amp * s * s,
            2.0 * amp * k * s * c,
            2.0 * amp * k * k * (c * c - s * s),
        ];
        y.map(|v| v * self.sign)
    }
}

fn channel(constricted: bool) -> Arc<Channel> {
    let (bottom, top): (Box<dyn WallProfile>, Box<dyn WallProfile>) = if constricted {
        (
            Box::new(Con { l: 6.0, sign: -1.0 }),
            Box::new(Con { l: 6.0, sign: 1.0 }),
        )
    } else {
        (Box::new(Flat(-2.0)), Box::new(Flat(2.0)))
    };
    Arc::new(Channel {
        length: 30.0,
        depth: 14.0,
        spanwise: Spanwise::Periodic,
        bottom,
        top,
    })
}

/// `p` with one stored solve for the warm start: the warm rows alternate between two data
/// sets, which the default guess from three solves would reproduce exactly (no iteration); one
/// stored solve keeps them the warm start from a single previous solution (the change of one
/// time step).
fn one_stored_solve(p: &ChannelSolverParams) -> ChannelSolverParams {
    ChannelSolverParams {
        warm_history: 1,
        ..p.clone()
    }
}

fn forcing(s: &mut ChannelSolver, scale: f64) {
    // A smooth capsule-sized force blob near x = -9 (the hold position of S6).
    s.set_force_with(|p| {
        let r2 = (p[0] + 9.0).powi(2) + p[1] * p[1] + p[2] * p[2];
        [scale * (-r2).exp(), 0.3 * scale * (-r2).exp(), 0.0]
    });
}

fn duct() -> Arc<Channel> {
    Arc::new(Channel {
        length: 30.0,
        depth: 4.0,
        spanwise: Spanwise::Walls,
        bottom: Box::new(Flat(-2.0)),
        top: Box::new(Flat(2.0)),
    })
}

fn bench_duct(c: &mut Criterion) {
    if std::env::var_os("CHANNEL_BENCH_EVAL_ONLY").is_some()
        || std::env::var_os("CHANNEL_BENCH_PRESETS_ONLY").is_some()
    {
        return;
    }
    let mut g = c.benchmark_group("channel-stokes");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    let mut grids = vec![(48, 17, 17), (96, 25, 25)];
    if std::env::var_os("CHANNEL_BENCH_DUCT_PAPER").is_some() {
        grids.push((128, 33, 33));
    }
    for (nx, ny, nz) in grids {
        let tag = format!("{nx}x{ny}x{nz}");
        for threads in [1usize, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let p = ChannelSolverParams {
                nx,
                ny,
                nz,
                parallel: threads > 1,
                ..Default::default()
            };
            let t = std::time::Instant::now();
            let mut s = pool.install(|| ChannelSolver::new(duct(), p.clone()).unwrap());
            eprintln!(
                "duct plan {tag} t{threads}: {:.3} s ({} factors)",
                t.elapsed().as_secs_f64(),
                s.factor_count()
            );
            forcing(&mut s, 1.0);
            g.bench_function(format!("duct_solve_t{threads}/{tag}"), |b| {
                b.iter(|| pool.install(|| s.solve(16.0).unwrap()))
            });
            if threads == 1 {
                g.bench_function(format!("duct_transforms_only/{tag}"), |b| {
                    b.iter(|| s.transforms_only())
                });
            }
            if nx > 48 {
                // D6 rows at the draft grid only (a cold solve is ~35 Krylov iterations).
                continue;
            }
            let d6 = Arc::new(channel_geometry::preset("D6").unwrap().build().unwrap());
            let cold = ChannelSolverParams {
                warm_start: false,
                ..p.clone()
            };
            let mut s = pool.install(|| ChannelSolver::new(d6.clone(), cold).unwrap());
            forcing(&mut s, 1.0);
            let info = pool.install(|| s.solve(16.0).unwrap());
            eprintln!("D6 cold {tag} t{threads}: {info:?}");
            g.bench_function(format!("duct_d6_cold_t{threads}/{tag}"), |b| {
                b.iter(|| pool.install(|| s.solve(16.0).unwrap()))
            });
            let one = one_stored_solve(&p);
            let mut s = pool.install(|| ChannelSolver::new(d6.clone(), one).unwrap());
            forcing(&mut s, 1.0);
            pool.install(|| s.solve(16.0).unwrap());
            let mut k = 0u32;
            let mut its = Vec::new();
            g.bench_function(format!("duct_d6_warm_t{threads}/{tag}"), |b| {
                b.iter(|| {
                    k += 1;
                    forcing(&mut s, 1.0 + 1e-3 * (k % 2) as f64);
                    let i = pool.install(|| s.solve(16.0).unwrap());
                    its.push(i.iterations);
                })
            });
            its.sort();
            eprintln!(
                "D6 warm {tag} t{threads}: median iterations {}",
                its[its.len() / 2]
            );
        }
    }
    g.finish();
}

fn bench(c: &mut Criterion) {
    if std::env::var_os("CHANNEL_BENCH_DUCT_ONLY").is_some()
        || std::env::var_os("CHANNEL_BENCH_EVAL_ONLY").is_some()
        || std::env::var_os("CHANNEL_BENCH_PRESETS_ONLY").is_some()
    {
        return;
    }
    let mut g = c.benchmark_group("channel-stokes");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    // 32x17x16 and 64x33x32: the earlier tables; 48x17x24, 96x25x48, 128x33x64: the driver's
    // draft, standard and paper grids (the geometry here is `L = 30` rather than S4's 28).
    for (nx, ny, nz) in [
        (32, 17, 16),
        (48, 17, 24),
        (64, 33, 32),
        (96, 25, 48),
        (128, 33, 64),
    ] {
        let tag = format!("{nx}x{ny}x{nz}");
        for threads in [1usize, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let p = ChannelSolverParams {
                nx,
                ny,
                nz,
                parallel: threads > 1,
                ..Default::default()
            };
            let mut s = ChannelSolver::new(channel(false), p.clone()).unwrap();
            forcing(&mut s, 1.0);
            g.bench_function(format!("straight_solve_t{threads}/{tag}"), |b| {
                b.iter(|| pool.install(|| s.solve(56.0).unwrap()))
            });
            if threads == 1 {
                g.bench_function(format!("straight_transforms_only/{tag}"), |b| {
                    b.iter(|| s.transforms_only())
                });
            }
            let all = std::env::var_os("CHANNEL_BENCH_CONSTRICTED_ALL").is_some();
            if (nx > 48 && !all) || std::env::var_os("CHANNEL_BENCH_STRAIGHT_ONLY").is_some() {
                // Constricted solves above the draft grid take seconds each: only with
                // CHANNEL_BENCH_CONSTRICTED_ALL (time budget of the bench run).
                continue;
            }
            let mut s = ChannelSolver::new(
                channel(true),
                ChannelSolverParams {
                    warm_start: false,
                    ..p.clone()
                },
            )
            .unwrap();
            forcing(&mut s, 1.0);
            let info = pool.install(|| s.solve(56.0).unwrap());
            eprintln!("constricted cold {tag} t{threads}: {info:?}");
            g.bench_function(format!("constricted_cold_t{threads}/{tag}"), |b| {
                b.iter(|| pool.install(|| s.solve(56.0).unwrap()))
            });
            let one = one_stored_solve(&p);
            let mut s = ChannelSolver::new(channel(true), one).unwrap();
            forcing(&mut s, 1.0);
            pool.install(|| s.solve(56.0).unwrap());
            // Warm start: the data change by 1e-3 relative between solves (one time step).
            let mut k = 0u32;
            let mut its = Vec::new();
            g.bench_function(format!("constricted_warm_t{threads}/{tag}"), |b| {
                b.iter(|| {
                    k += 1;
                    forcing(&mut s, 1.0 + 1e-3 * (k % 2) as f64);
                    let i = pool.install(|| s.solve(56.0).unwrap());
                    its.push(i.iterations);
                })
            });
            its.sort();
            // Empty when a filter skipped the row.
            if let Some(m) = its.get(its.len() / 2) {
                eprintln!("constricted warm {tag} t{threads}: median iterations {m}");
            }
        }
    }
    g.finish();
}

/// `mapped_{cold,warm}_{fd,flat}/<preset>`: the presets' mapped solve at 1e-8 on the draft grid
/// 48 x 17 x 24 (R6 also at its wall-resolving floor 144 x 17 x 24), one thread, with the
/// finite-difference and the flat preconditioner; data: a capsule-sized wall-velocity bump at
/// `x = -1.5` near the top wall, moved by 0.01 between warm solves (one time step). Opt-in
/// (`CHANNEL_BENCH_PRESETS=1`, about 10 minutes; `CHANNEL_BENCH_PRESETS_ONLY=1` runs only these);
/// `CHANNEL_BENCH_PRESET_NAMES=S4,R6` selects.
fn bench_presets(c: &mut Criterion) {
    if std::env::var_os("CHANNEL_BENCH_PRESETS").is_none()
        && std::env::var_os("CHANNEL_BENCH_PRESETS_ONLY").is_none()
    {
        return;
    }
    let names =
        std::env::var("CHANNEL_BENCH_PRESET_NAMES").unwrap_or_else(|_| "S4,S6,S8,A6,R6".into());
    let mut g = c.benchmark_group("channel-stokes");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    let bump = |xc: f64| {
        move |x: [f64; 3]| {
            let r2 = (x[0] - xc).powi(2) + x[2].powi(2);
            let e = (-r2 / 0.8).exp();
            [0.3 * e, -0.5 * e * x[1].signum(), 0.1 * e * x[2]]
        }
    };
    for name in names.split(',') {
        let ch = Arc::new(channel_geometry::preset(name).unwrap().build().unwrap());
        let grids: &[usize] = if name == "R6" { &[48, 144] } else { &[48] };
        for &nx in grids {
            for (kind, tag) in [
                (MappedPreconditioner::FiniteDifference, "fd"),
                (MappedPreconditioner::FlatMeanGap, "flat"),
            ] {
                let p = ChannelSolverParams {
                    nx,
                    ny: 17,
                    nz: 24,
                    tol: 1e-8,
                    max_iter: 300,
                    accept_residual: 1.0,
                    preconditioner: kind,
                    ..Default::default()
                };
                let mut s = ChannelSolver::new(
                    ch.clone(),
                    ChannelSolverParams {
                        warm_start: false,
                        ..p.clone()
                    },
                )
                .unwrap();
                s.set_force_with(|_| [0.0; 3]);
                s.set_wall_velocity_with(bump(-1.5));
                let t = std::time::Instant::now();
                let info = s.solve(0.0).unwrap();
                eprintln!(
                    "{name} {nx}x17x24 {tag}: first solve (incl. setup) {:.2?}, cold {info:?}, preconditioner build {:?}",
                    t.elapsed(),
                    s.preconditioner_build()
                );
                g.bench_function(format!("mapped_cold_{tag}/{name}_{nx}"), |b| {
                    b.iter(|| s.solve(0.0).unwrap())
                });
                let one = one_stored_solve(&p);
                let mut s = ChannelSolver::new(ch.clone(), one).unwrap();
                s.set_force_with(|_| [0.0; 3]);
                s.set_wall_velocity_with(bump(-1.5));
                s.solve(0.0).unwrap();
                let mut k = 0u32;
                let mut its = Vec::new();
                g.bench_function(format!("mapped_warm_{tag}/{name}_{nx}"), |b| {
                    b.iter(|| {
                        k += 1;
                        s.set_wall_velocity_with(bump(-1.5 + 0.01 * (k % 2) as f64));
                        its.push(s.solve(0.0).unwrap().iterations);
                    })
                });
                its.sort();
                eprintln!(
                    "{name} {nx}x17x24 {tag}: warm median iterations {}",
                    its[its.len() / 2]
                );
            }
        }
    }
    g.finish();
}

// No plots: the workspace's plotters is built without system fonts (ab_glyph), so
// criterion's plotters backend cannot draw text (FontUnavailable).
/// 1250 points of a unit sphere at `(-9, 0.4, 0.3)` (a degree-24 capsule's 25 x 50 grid).
fn capsule_points() -> Vec<[f64; 3]> {
    let mut p = Vec::with_capacity(1250);
    for i in 0..25 {
        let th = PI * (i as f64 + 0.5) / 25.0;
        for k in 0..50 {
            let ph = 2.0 * PI * k as f64 / 50.0;
            p.push([
                -9.0 + th.sin() * ph.cos(),
                0.4 + th.sin() * ph.sin(),
                0.3 + th.cos(),
            ]);
        }
    }
    p
}

/// `eval_*`: velocity at 1250 capsule points against one flat solve on the same grid, side by
/// side: the exact spectral sum (`eval_spectral`), the non-uniform FFT per solve (fine grid
/// rebuilt each time: `eval_nufft_<tol>_t<threads>`) and from a cached fine grid
/// (`eval_nufft_cached`). `CHANNEL_BENCH_EVAL_ONLY=1` runs only these rows.
fn bench_eval(c: &mut Criterion) {
    if std::env::var_os("CHANNEL_BENCH_DUCT_ONLY").is_some()
        || std::env::var_os("CHANNEL_BENCH_PRESETS_ONLY").is_some()
    {
        return;
    }
    let mut g = c.benchmark_group("channel-stokes");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(3))
        .warm_up_time(Duration::from_millis(500));
    let pts = capsule_points();
    let mut out = vec![[0.0; 3]; pts.len()];
    for (nx, ny, nz) in [(48, 17, 24), (128, 33, 64)] {
        let tag = format!("{nx}x{ny}x{nz}");
        for threads in [1usize, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let p = ChannelSolverParams {
                nx,
                ny,
                nz,
                parallel: threads > 1,
                ..Default::default()
            };
            let mut s = ChannelSolver::new(channel(false), p).unwrap();
            forcing(&mut s, 1.0);
            g.bench_function(format!("eval_flat_solve_t{threads}/{tag}"), |b| {
                b.iter(|| pool.install(|| s.solve(56.0).unwrap()))
            });
            let mut field = s.field().clone();
            if threads == 1 {
                g.bench_function(format!("eval_spectral/{tag}"), |b| {
                    b.iter(|| {
                        field
                            .velocity_into(&pts, &mut out, Interpolation::Spectral)
                            .unwrap()
                    })
                });
            }
            for tol in [1e-6, 1e-9, 1e-12] {
                let how = Interpolation::Nufft { tol };
                g.bench_function(format!("eval_nufft_{tol:e}_t{threads}/{tag}"), |b| {
                    b.iter(|| {
                        field.clear_evaluation_cache();
                        pool.install(|| field.velocity_into(&pts, &mut out, how).unwrap())
                    })
                });
            }
            let how = Interpolation::Nufft { tol: 1e-9 };
            g.bench_function(format!("eval_nufft_cached_1e-9_t{threads}/{tag}"), |b| {
                b.iter(|| pool.install(|| field.velocity_into(&pts, &mut out, how).unwrap()))
            });
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().without_plots();
    targets = bench, bench_duct, bench_eval, bench_presets
}
criterion_main!(benches);
