//! The parallel loops (transforms, mapped-operator lines and dot products, per-mode solves,
//! off-grid evaluation) give bitwise the same numbers on 1 and 2 threads: a constricted channel
//! solved cold on a grid above the transforms' parallel threshold.

mod common;
use channel_geometry::{Channel, Spanwise};
use channel_stokes::{ChannelSolver, ChannelSolverParams, Interpolation};
use common::Constriction;
use std::sync::Arc;

#[test]
fn constricted_solve_and_evaluation_do_not_depend_on_the_thread_count() {
    let wall = |sign| Constriction {
        l: 8.0,
        h: 3.0,
        yb: 0.0,
        d: 2,
        sign,
    };
    let ch = Arc::new(Channel {
        length: 8.0,
        depth: 4.0,
        spanwise: Spanwise::Periodic,
        bottom: Box::new(wall(-1.0)),
        top: Box::new(wall(1.0)),
    });
    let params = ChannelSolverParams {
        nx: 32,
        ny: 17,
        nz: 16,
        tol: 1e-8,
        parallel: true,
        ..Default::default()
    };
    let pts: Vec<[f64; 3]> = (0..200)
        .map(|i| {
            let t = i as f64 / 200.0;
            [-4.0 + 8.0 * t, 0.9 * (7.0 * t).sin(), -2.0 + 4.0 * t]
        })
        .collect();
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut s = ChannelSolver::new(ch.clone(), params.clone()).unwrap();
            s.set_force_with(|p| {
                let g = (-(p[0] + 1.0).powi(2) - p[1] * p[1] - p[2] * p[2]).exp();
                [g, 0.5 * g, -0.2 * g]
            });
            let info = s.solve(4.0).unwrap();
            let mut u = vec![[0.0; 3]; pts.len()];
            s.velocity_with(&pts, &mut u, Interpolation::Nufft { tol: 1e-10 })
                .unwrap();
            (info, s.field().grid_values(0).to_vec(), u)
        })
    };
    let (a, b) = (run(1), run(2));
    assert!(a.0.iterations > 0, "a mapped solve: {:?}", a.0);
    // Bitwise: every parallel loop writes disjoint lines and reduces in a fixed order.
    assert_eq!(a.0, b.0);
    assert_eq!(a.1, b.1);
    assert_eq!(a.2, b.2);
}
