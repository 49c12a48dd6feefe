//! Non-uniform FFT evaluation against the exact spectral sum: the periodic channel (3-D and
//! `nz = 1`), a constricted channel and the square duct, random targets including points within
//! 1e-3 of every wall and on them; error vs requested tolerance; the same numbers on 1 and 2
//! threads; a new solve invalidates the cached fine grid; bad tolerances.

mod common;
use capsule_test_support::Rng;
use channel_geometry::{Channel, Spanwise};
use channel_stokes::{ChannelError, ChannelSolver, ChannelSolverParams, Interpolation};
use common::{Constriction, Flat, flat_channel};
use std::sync::Arc;

fn params(nx: usize, ny: usize, nz: usize) -> ChannelSolverParams {
    ChannelSolverParams {
        nx,
        ny,
        nz,
        tol: 1e-10,
        ..Default::default()
    }
}

/// A solve whose spectrum is broad: a narrow force blob and random tangential wall velocities
/// (white noise over the wall nodes: every Fourier mode present).
fn broad_solve(s: &mut ChannelSolver, seed: u64) {
    let mut rng = Rng(seed);
    s.set_force_with(|p| {
        let r2 = (p[0] - 0.7).powi(2) + (p[1] - 0.3).powi(2) + (p[2] + 0.4).powi(2);
        let g = (-4.0 * r2).exp();
        [3.0 * g, -g, 2.0 * g]
    });
    let walls: Vec<[f64; 3]> = s
        .wall_points()
        .iter()
        .map(|_| [rng.symmetric(), 0.0, rng.symmetric()])
        .collect();
    s.set_wall_velocity(&walls).unwrap();
    s.solve(1.0).unwrap();
}

/// Random targets: a third anywhere, a third within 1e-3 of a wall, a sixth on a wall (and for
/// the duct the same next to and on the side walls).
fn targets(s: &ChannelSolver, n: usize, seed: u64) -> Vec<[f64; 3]> {
    let g = s.grid();
    let ch = &g.channel;
    let mut rng = Rng(seed);
    let duct = g.is_duct();
    (0..n)
        .map(|i| {
            let x = g.x0 + g.length * rng.uniform();
            let z = if duct {
                0.5 * g.depth * rng.symmetric()
            } else {
                g.z0 + g.depth * rng.uniform()
            };
            let (b, t) = (ch.bottom_at(x)[0], ch.top_at(x)[0]);
            let near = 1e-3 * rng.uniform();
            let top = rng.uniform() < 0.5;
            let y = match i % 6 {
                0 | 1 => b + (t - b) * rng.uniform(),
                2 | 3 => {
                    if top {
                        t - near
                    } else {
                        b + near
                    }
                }
                _ => {
                    if top {
                        t
                    } else {
                        b
                    }
                }
            };
            let z = if duct && i % 4 == 1 {
                let side = if top { 1.0 } else { -1.0 };
                side * (0.5 * g.depth - if i % 8 == 1 { 0.0 } else { near })
            } else {
                z
            };
            [x, y, z]
        })
        .collect()
}

/// Max error of `how` relative to the largest exact velocity component.
fn relative_error(s: &ChannelSolver, pts: &[[f64; 3]], how: Interpolation) -> f64 {
    let mut exact = vec![[0.0; 3]; pts.len()];
    let mut fast = vec![[0.0; 3]; pts.len()];
    s.velocity_with(pts, &mut exact, Interpolation::Spectral)
        .unwrap();
    s.velocity_with(pts, &mut fast, how).unwrap();
    let scale = exact.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let err = exact
        .iter()
        .flatten()
        .zip(fast.iter().flatten())
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    err / scale
}

/// The error stays below `SLACK * tol` and falls with `tol`.
fn check_sweep(s: &ChannelSolver, pts: &[[f64; 3]], what: &str) {
    // The kernel's aliasing error is ~tol relative to the coefficients' sum, which for a broad
    // spectrum exceeds the largest velocity by a modest factor (0.8-2.4 tol measured here).
    const SLACK: f64 = 10.0;
    let mut last = f64::INFINITY;
    for tol in [1e-6, 1e-9, 1e-12] {
        let e = relative_error(s, pts, Interpolation::Nufft { tol });
        eprintln!("{what}: tol {tol:e}: relative max error {e:.2e}");
        assert!(e < SLACK * tol, "{what}: tol {tol:e}: error {e:e}");
        assert!(e < last, "{what}: error {e:e} did not fall below {last:e}");
        last = e;
    }
}

#[test]
fn periodic_channel_matches_the_spectral_sum() {
    let mut s = ChannelSolver::new(flat_channel(6.0, 3.0, -2.0, 2.0), params(32, 17, 16)).unwrap();
    broad_solve(&mut s, 11);
    let pts = targets(&s, 300, 5);
    check_sweep(&s, &pts, "channel 32x17x16");
}

#[test]
fn z_independent_channel_matches_the_spectral_sum() {
    let mut s = ChannelSolver::new(flat_channel(6.0, 3.0, -1.5, 2.0), params(24, 13, 1)).unwrap();
    broad_solve(&mut s, 12);
    let pts = targets(&s, 200, 6);
    check_sweep(&s, &pts, "channel 24x13x1");
}

#[test]
fn constricted_channel_matches_the_spectral_sum() {
    let ch = Arc::new(Channel {
        length: 8.0,
        depth: 4.0,
        spanwise: Spanwise::Periodic,
        bottom: Box::new(Constriction {
            l: 8.0,
            h: 2.4,
            yb: 0.0,
            d: 2,
            sign: -1.0,
        }),
        top: Box::new(Constriction {
            l: 8.0,
            h: 2.4,
            yb: 0.0,
            d: 2,
            sign: 1.0,
        }),
    });
    let mut s = ChannelSolver::new(ch, params(16, 13, 8)).unwrap();
    broad_solve(&mut s, 13);
    let pts = targets(&s, 200, 7);
    check_sweep(&s, &pts, "constricted 16x13x8");
}

#[test]
fn duct_matches_the_spectral_sum() {
    let ch = Arc::new(Channel {
        length: 6.0,
        depth: 4.0,
        spanwise: Spanwise::Walls,
        bottom: Box::new(Flat(-2.0)),
        top: Box::new(Flat(2.0)),
    });
    let mut s = ChannelSolver::new(ch, params(24, 13, 11)).unwrap();
    broad_solve(&mut s, 14);
    let pts = targets(&s, 300, 8);
    check_sweep(&s, &pts, "duct 24x13x11");
}

#[test]
fn numbers_do_not_depend_on_the_thread_count() {
    let mut s = ChannelSolver::new(flat_channel(6.0, 3.0, -2.0, 2.0), params(16, 13, 8)).unwrap();
    broad_solve(&mut s, 15);
    let pts = targets(&s, 500, 9);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let s = s.clone();
        pool.install(|| {
            let mut out = vec![[0.0; 3]; pts.len()];
            s.velocity_with(&pts, &mut out, Interpolation::Nufft { tol: 1e-9 })
                .unwrap();
            out
        })
    };
    // Bitwise: every target is summed alone in a fixed order, every fine plane by one task.
    assert_eq!(run(1), run(2));
}

#[test]
fn a_new_solve_replaces_the_cached_fine_grid() {
    let mut s = ChannelSolver::new(flat_channel(6.0, 3.0, -2.0, 2.0), params(16, 13, 8)).unwrap();
    let pts = targets(&s, 100, 10);
    broad_solve(&mut s, 16);
    let how = Interpolation::Nufft { tol: 1e-10 };
    let mut first = vec![[0.0; 3]; pts.len()];
    s.velocity_with(&pts, &mut first, how).unwrap();
    broad_solve(&mut s, 17);
    // The new field differs at O(1); a stale cache would give an O(1) error here.
    let e = relative_error(&s, &pts, how);
    assert!(e < 10.0 * 1e-10, "error after a new solve {e:e}");
    let mut second = vec![[0.0; 3]; pts.len()];
    s.velocity_with(&pts, &mut second, how).unwrap();
    assert_ne!(first, second);
}

#[test]
fn bad_tolerances_and_targets_give_typed_errors() {
    let mut s = ChannelSolver::new(flat_channel(6.0, 3.0, -2.0, 2.0), params(16, 13, 8)).unwrap();
    broad_solve(&mut s, 18);
    let mut out = [[0.0; 3]];
    for tol in [0.0, -1e-6, 1.0, f64::NAN] {
        assert!(matches!(
            s.velocity_with(&[[0.0, 0.0, 0.0]], &mut out, Interpolation::Nufft { tol }),
            Err(ChannelError::InvalidParameter { name: "tol", .. })
        ));
    }
    let how = Interpolation::Nufft { tol: 1e-8 };
    assert!(matches!(
        s.velocity_with(&[[0.0, 0.0, 0.0], [0.0, 2.5, 0.0]], &mut [[0.0; 3]; 2], how),
        Err(ChannelError::OutsideChannel { index: 1, .. })
    ));
    assert!(matches!(
        s.velocity_with(&[[f64::NAN, 0.0, 0.0]], &mut out, how),
        Err(ChannelError::NonFinite { index: 0, .. })
    ));
    assert!(matches!(
        s.velocity_with(&[[0.0; 3]; 2], &mut out, how),
        Err(ChannelError::LengthMismatch { .. })
    ));
}
