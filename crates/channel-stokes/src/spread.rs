//! Spreading of GGEM-smoothed point forces onto the grid.
//!
//! `f(x) = sum_s F_s g(|x - x_s|)` summed over the periodic images in `x` and `z`, with `g` the
//! modified Gaussian of `ggem_stokes::split::smoothing_function` (unit integral). Each source
//! visits only the grid planes within the cut-off `r_c`, chosen so that
//! `exp(-s^2) max(1, s^2) <= tol` at `s = alpha r_c` (the neglected tail is below `tol` times
//! `g(0)`). Parts of the smoothed force outside the walls are dropped: the GGEM local solution
//! accounts for them in free space and the wall correction restores no slip. In the duct `z` is
//! not periodic: each source visits the Chebyshev planes `z_k` within `r_c` (no images in `z`).

use crate::grid::Grid;
use ggem_stokes::split::smoothing_function;
use rayon::prelude::*;

/// `alpha r_c` for a spreading tolerance `tol` (bisection on `exp(-s^2) max(1, s^2) = tol`).
pub fn cutoff_s(tol: f64) -> f64 {
    let f = |s: f64| (-s * s).exp() * (s * s).max(1.0) - tol;
    let (mut a, mut b) = (1.0, 12.0);
    for _ in 0..80 {
        let m = 0.5 * (a + b);
        if f(m) > 0.0 { a = m } else { b = m }
    }
    b
}

/// Adds the smoothed forces to the three grid force fields (physical layout), one task per
/// grid plane `x = x_i`: each task visits the sources in their input order (and their periodic
/// images in increasing order), so every grid value receives its contributions in the order of
/// the sequential loop and the result is bitwise the same for any thread count.
pub fn spread_into(
    grid: &Grid,
    alpha: f64,
    tol: f64,
    positions: &[[f64; 3]],
    forces: &[[f64; 3]],
    out: &mut [Vec<f64>; 3],
) {
    let rc = cutoff_s(tol) / alpha;
    let (dx, dz) = (grid.dx(), grid.dz());
    let (nx, nz, ny) = (grid.nx as i64, grid.nz as i64, grid.ny);
    let duct = grid.is_duct();
    let plane = grid.ny * grid.nz;
    let [o0, o1, o2] = out;
    o0.par_chunks_mut(plane)
        .zip(o1.par_chunks_mut(plane))
        .zip(o2.par_chunks_mut(plane))
        .enumerate()
        .for_each(|(ix, ((p0, p1), p2))| {
            let (b, t) = (grid.bottom[ix][0], grid.top[ix][0]);
            for (p, f) in positions.iter().zip(forces) {
                let ia = ((p[0] - rc - grid.x0) / dx).ceil() as i64;
                let ib = ((p[0] + rc - grid.x0) / dx).floor() as i64;
                let (ka, kb) = if duct {
                    (0, grid.nz as i64 - 1)
                } else if grid.nz == 1 {
                    (0, 0)
                } else {
                    (
                        ((p[2] - rc - grid.z0) / dz).ceil() as i64,
                        ((p[2] + rc - grid.z0) / dz).floor() as i64,
                    )
                };
                // The images `i` of this plane within the source's reach, increasing.
                let first = ia + (ix as i64 - ia).rem_euclid(nx);
                for i in (first..=ib).step_by(grid.nx) {
                    let ddx = grid.x0 + i as f64 * dx - p[0];
                    for k in ka..=kb {
                        let iz = k.rem_euclid(nz) as usize;
                        let ddz = if duct {
                            grid.z(iz) - p[2]
                        } else if grid.nz == 1 {
                            0.0
                        } else {
                            grid.z0 + k as f64 * dz - p[2]
                        };
                        let r2xz = ddx * ddx + ddz * ddz;
                        if r2xz > rc * rc {
                            continue;
                        }
                        for iy in 0..ny {
                            let y = b + 0.5 * (grid.eta[iy] + 1.0) * (t - b);
                            let ddy = y - p[1];
                            let r2 = r2xz + ddy * ddy;
                            if r2 > rc * rc {
                                continue;
                            }
                            let w = smoothing_function(alpha, r2.sqrt());
                            let idx = iy * grid.nz + iz;
                            p0[idx] += w * f[0];
                            p1[idx] += w * f[1];
                            p2[idx] += w * f[2];
                        }
                    }
                }
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use channel_geometry::{Channel, Spanwise, WallProfile};
    use std::sync::Arc;

    #[derive(Debug)]
    struct Flat(f64);
    impl WallProfile for Flat {
        fn eval(&self, _x: f64) -> [f64; 3] {
            [self.0, 0.0, 0.0]
        }
    }

    #[test]
    fn plane_tasks_match_a_direct_sum_and_do_not_depend_on_threads() {
        let ch = Arc::new(Channel {
            length: 6.0,
            depth: 4.0,
            spanwise: Spanwise::Periodic,
            bottom: Box::new(Flat(-2.0)),
            top: Box::new(Flat(2.0)),
        });
        let g = Grid::new(ch, 16, 9, 8).unwrap();
        let (alpha, tol) = (1.5, 1e-12);
        // Sources near the periodic edges and the walls.
        let pos: Vec<[f64; 3]> = (0..40)
            .map(|i| {
                let s = i as f64 / 40.0;
                [
                    -3.0 + 6.0 * s,
                    1.9 * (11.0 * s).sin(),
                    2.0 * (7.0 * s).cos(),
                ]
            })
            .collect();
        let frc: Vec<[f64; 3]> = (0..40)
            .map(|i| [1.0 + i as f64, -0.5, 0.25 * i as f64])
            .collect();
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut out: [Vec<f64>; 3] = std::array::from_fn(|_| vec![0.0; g.len()]);
            pool.install(|| spread_into(&g, alpha, tol, &pos, &frc, &mut out));
            out
        };
        let (a, b) = (run(1), run(2));
        assert_eq!(a, b);
        // Direct sum over every node and the nearest images (rc ~ 3.5 / alpha < L/2, D/2).
        let rc = cutoff_s(tol) / alpha;
        let mut scale = 0.0f64;
        let mut err = 0.0f64;
        for ix in 0..g.nx {
            for iy in 0..g.ny {
                for iz in 0..g.nz {
                    let x = g.node(ix, iy, iz);
                    let mut v = [0.0; 3];
                    for (p, f) in pos.iter().zip(&frc) {
                        for sx in [-1.0, 0.0, 1.0] {
                            for sz in [-1.0, 0.0, 1.0] {
                                let d = [
                                    x[0] - p[0] + sx * g.length,
                                    x[1] - p[1],
                                    x[2] - p[2] + sz * g.depth,
                                ];
                                let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                                if r <= rc {
                                    let w = smoothing_function(alpha, r);
                                    for c in 0..3 {
                                        v[c] += w * f[c];
                                    }
                                }
                            }
                        }
                    }
                    let k = g.index(ix, iy, iz);
                    for c in 0..3 {
                        scale = scale.max(v[c].abs());
                        err = err.max((a[c][k] - v[c]).abs());
                    }
                }
            }
        }
        // Same terms in another order: round-off of ~40 terms, plus points at distance ~rc
        // where the two cut-off tests may differ by one term of size <= tol g(0).
        assert!(
            scale > 0.0 && err <= 1e-12 * scale,
            "error {err:e}, scale {scale:e}"
        );
    }
}
