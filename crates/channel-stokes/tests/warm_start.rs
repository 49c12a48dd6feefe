//! The warm start as a value: a solver given the stored solves of another solver of the same
//! scene (through their binary form) continues bit for bit where that one would have gone,
//! in the deformed channel (finite-difference preconditioner) and the deformed duct.

mod common;

use channel_geometry::{Channel, Spanwise};
use channel_stokes::{ChannelError, ChannelSolver, ChannelSolverParams, WarmStart};
use common::Constriction;
use std::sync::Arc;

/// A symmetric sinusoidal constriction (`l = 4`, throat half-width 0.8) between `y = +-2`.
fn constricted(length: f64, depth: f64, spanwise: Spanwise) -> Arc<Channel> {
    let wall = |sign| Constriction {
        l: 4.0,
        h: 1.6,
        yb: 0.0,
        d: 2,
        sign,
    };
    Arc::new(Channel {
        length,
        depth,
        spanwise,
        bottom: Box::new(wall(-1.0)),
        top: Box::new(wall(1.0)),
    })
}

/// A Gaussian force blob at the `k`-th position of a path through the throat.
fn blob(s: &mut ChannelSolver, k: usize) {
    let c = [-1.5 + 0.1 * k as f64, 0.3, 0.2];
    s.set_force_with(common::gaussian_blob(c, [1.0, 0.3, -0.2]));
}

/// Bits of the solution of the `k`-th solve and its iteration count.
fn solve(s: &mut ChannelSolver, k: usize) -> (Vec<u64>, usize) {
    blob(s, k);
    let info = s.solve(1.0).unwrap();
    let bits = (0..3)
        .flat_map(|c| s.field().grid_values(c).to_vec())
        .map(f64::to_bits)
        .collect();
    (bits, info.iterations)
}

/// Solves 0..6 in one solver, against solves 0..3 in one and 3..6 in a second solver that
/// starts from the first one's stored solves read back from bytes.
fn assert_continues_bit_for_bit(ch: impl Fn() -> Arc<Channel>, p: ChannelSolverParams) {
    let mut whole = ChannelSolver::new(ch(), p.clone()).unwrap();
    let reference: Vec<_> = (0..6).map(|k| solve(&mut whole, k)).collect();
    let mut first = ChannelSolver::new(ch(), p.clone()).unwrap();
    for k in 0..3 {
        assert_eq!(
            solve(&mut first, k),
            reference[k],
            "solve {k} before the restart"
        );
    }
    let warm = first
        .warm_start()
        .expect("a deformed-wall solver keeps solves");
    assert_eq!(warm.len(), 3);
    let read = WarmStart::from_bytes(&warm.to_bytes()).unwrap();
    assert_eq!(read, warm);
    let mut second = ChannelSolver::new(ch(), p.clone()).unwrap();
    second.set_warm_start(&read).unwrap();
    for k in 3..6 {
        let got = solve(&mut second, k);
        assert_eq!(got.1, reference[k].1, "iterations of solve {k}");
        assert!(
            got.0 == reference[k].0,
            "solve {k} after the restart differs"
        );
    }
    // Without the stored solves the continuation starts cold: more iterations, other bits.
    let mut cold = ChannelSolver::new(ch(), p).unwrap();
    let got = solve(&mut cold, 3);
    assert!(got.1 > reference[3].1, "{} vs {}", got.1, reference[3].1);
}

#[test]
fn a_channel_solver_given_the_stored_solves_continues_bit_for_bit() {
    let p = ChannelSolverParams {
        nx: 32,
        ny: 17,
        nz: 8,
        tol: 1e-8,
        max_iter: 200,
        ..Default::default()
    };
    assert_continues_bit_for_bit(|| constricted(12.0, 6.0, Spanwise::Periodic), p);
}

#[test]
fn a_duct_solver_given_the_stored_solves_continues_bit_for_bit() {
    let p = ChannelSolverParams {
        nx: 32,
        ny: 13,
        nz: 13,
        tol: 1e-8,
        max_iter: 200,
        ..Default::default()
    };
    assert_continues_bit_for_bit(|| constricted(12.0, 4.0, Spanwise::Walls), p);
}

#[test]
fn stored_solves_of_another_grid_or_broken_bytes_are_refused() {
    let ch = || constricted(12.0, 6.0, Spanwise::Periodic);
    let p = |nx| ChannelSolverParams {
        nx,
        ny: 13,
        nz: 8,
        tol: 1e-6,
        ..Default::default()
    };
    let mut a = ChannelSolver::new(ch(), p(16)).unwrap();
    solve(&mut a, 0);
    let warm = a.warm_start().unwrap();
    let mut b = ChannelSolver::new(ch(), p(32)).unwrap();
    assert!(matches!(
        b.set_warm_start(&warm),
        Err(ChannelError::LengthMismatch { .. })
    ));
    let mut bytes = warm.to_bytes();
    bytes.pop();
    assert!(matches!(
        WarmStart::from_bytes(&bytes),
        Err(ChannelError::WarmStart { .. })
    ));
    assert!(matches!(
        WarmStart::from_bytes(b"not a warm start at all, no"),
        Err(ChannelError::WarmStart { .. })
    ));
    // A straight channel keeps nothing and takes nothing but the empty set.
    let flat = common::flat_channel(12.0, 6.0, -2.0, 2.0);
    let mut f = ChannelSolver::new(flat, p(16)).unwrap();
    assert!(f.warm_start().is_none());
    assert!(f.set_warm_start(&WarmStart::default()).is_ok());
    assert!(matches!(
        f.set_warm_start(&warm),
        Err(ChannelError::WarmStart { .. })
    ));
}
