//! A solved velocity field on the grid and its evaluation at arbitrary points.
//!
//! Spectral evaluation is the exact Fourier x Chebyshev sum of the discrete solution,
//! `u(x, y, z) = sum_{m,q} w_q Re[ (sum_j l_j(eta) u_{m,q,j}) e^{i (kx (x-x0) + kz (z-z0))} ]`
//! (`l_j` = Chebyshev cardinal functions, `w_q` = 2 for interior r2c columns), cost
//! `O(nx nz ny)` per point. Local evaluation uses tensor Lagrange interpolation of order `p` in
//! the uniform directions and the full Chebyshev interpolant in `eta`, cost `O(p^2 ny)` per point.
//!
//! Duct: the spectral coefficients are the `x` Fourier amplitudes `m = 0..nx/2` on the
//! `(eta, zeta)` Chebyshev grid, `u = sum_m w_m Re[(sum_{j,k} l_j(eta) l_k(zeta) u_{m,j,k})
//! e^{i kx (x - x0)}]` (`w_m = 2` for `0 < m < nx/2`), cost `O(nx ny nz)` per point; local
//! evaluation is Lagrange in `x` and the full Chebyshev interpolants in `eta` and `zeta`,
//! `O(p ny nz)` per point.
//!
//! Non-uniform FFT evaluation ([`Interpolation::Nufft`], module `nufft`) computes the same sum
//! to a requested tolerance: an oversampled fine grid of the field (built once per field and
//! tolerance, `O(ny n log n)`), then `O(w^2 ny)` per point (duct: `O(w ny nz)`), `w` the kernel
//! width, parallel over points.

use crate::grid::Grid;
use crate::nufft::FineCache;
use crate::{ChannelError, cheb};
use rayon::prelude::*;
use realfft::num_complex::Complex64;

/// How velocities are evaluated off the grid.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub enum Interpolation {
    /// Exact spectral sum (slow: `O(nx nz ny)` per point): the reference.
    #[default]
    Spectral,
    /// The spectral sum by a type-2 non-uniform FFT in the Fourier directions (exponential of
    /// semicircle kernel, upsampling 2, `w = ceil(log10(1/tol)) + 1` points per direction) and
    /// the exact Chebyshev cardinal functions across the walls: error about `tol` relative to
    /// the field's coefficient sum (measured in the crate's tests); `O(w^2 ny)` per point after
    /// a fine-grid transform once per solved field; parallel over points, the same numbers for
    /// any thread count.
    Nufft {
        /// Requested relative accuracy, `0 < tol < 1` (clamped to `1e-15`).
        tol: f64,
    },
    /// Lagrange interpolation through `order` (even, >= 2) grid planes in `x` and in `z`,
    /// Chebyshev in `eta`: `O(order^2 ny)` per point; error measured in docs/validation.md.
    Local {
        /// Number of points per uniform direction.
        order: usize,
    },
}

/// Velocity (and pressure) of one solve: grid values and Fourier-Chebyshev coefficients.
#[derive(Clone, Debug)]
pub struct ChannelField {
    pub(crate) grid: Grid,
    /// Spectral coefficients of `u, v, w` (layout of [`crate::fourier`]; duct: `(m * ny + iy) *
    /// nz + iz`, `m = 0..=nx/2`).
    pub(crate) spec: [Vec<Complex64>; 3],
    /// Grid values of `u, v, w, p`.
    pub(crate) phys: [Vec<f64>; 4],
    /// Mean pressure gradient `[dP/dx, dP/dz]` of the solve.
    pub(crate) gradient: [f64; 2],
    /// Fine grid of [`Interpolation::Nufft`] (built on first use; stale after a new solve).
    fine: FineCache,
}

impl ChannelField {
    pub(crate) fn zeros(grid: Grid) -> Self {
        let n = grid.len();
        let ns = if grid.is_duct() {
            (grid.nx / 2 + 1) * grid.ny * grid.nz
        } else {
            grid.nx * (grid.nz / 2 + 1) * grid.ny
        };
        Self {
            spec: std::array::from_fn(|_| vec![Complex64::default(); ns]),
            phys: std::array::from_fn(|_| vec![0.0; n]),
            gradient: [0.0; 2],
            fine: FineCache::default(),
            grid,
        }
    }

    /// Marks derived data stale: called before the solver overwrites the coefficients.
    pub(crate) fn invalidate(&mut self) {
        self.fine.invalidate();
    }

    /// Marks the cached fine grid of [`Interpolation::Nufft`] stale, so that the next
    /// evaluation rebuilds it (what follows every solve): for benches of the per-solve cost.
    #[doc(hidden)]
    pub fn clear_evaluation_cache(&mut self) {
        self.invalidate();
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Grid values of velocity component `c` (0, 1, 2) or the pressure (`c = 3`), physical
    /// layout `(ix * ny + iy) * nz + iz`.
    pub fn grid_values(&self, c: usize) -> &[f64] {
        &self.phys[c]
    }

    /// Mean pressure gradient `[dP/dx, dP/dz]` (the periodic pressure excludes it).
    pub fn pressure_gradient(&self) -> [f64; 2] {
        self.gradient
    }

    /// Volume flux through the plane at grid abscissa `ix` (Clenshaw-Curtis in `eta`, trapezoid
    /// in `z`, exact for the discrete field; duct: Clenshaw-Curtis in `eta` and `zeta`).
    pub fn flux_at(&self, ix: usize) -> f64 {
        let g = &self.grid;
        let w = cheb::clenshaw_curtis(g.ny);
        let gap = g.top[ix][0] - g.bottom[ix][0];
        let mut q = 0.0;
        if g.is_duct() {
            let wz = cheb::clenshaw_curtis(g.nz);
            for iy in 0..g.ny {
                for iz in 0..g.nz {
                    q += w[iy] * wz[iz] * self.phys[0][g.index(ix, iy, iz)];
                }
            }
            return q * 0.25 * gap * g.depth;
        }
        for iy in 0..g.ny {
            for iz in 0..g.nz {
                q += w[iy] * self.phys[0][g.index(ix, iy, iz)];
            }
        }
        q * 0.5 * gap * g.dz()
    }

    /// Velocity at `targets` into `out`.
    pub fn velocity_into(
        &self,
        targets: &[[f64; 3]],
        out: &mut [[f64; 3]],
        how: Interpolation,
    ) -> Result<(), ChannelError> {
        if targets.len() != out.len() {
            return Err(ChannelError::LengthMismatch {
                name: "out",
                expected: targets.len(),
                got: out.len(),
            });
        }
        if let Interpolation::Nufft { tol } = how {
            return self.nufft_into(targets, out, tol);
        }
        let g = &self.grid;
        let mut l = vec![0.0; g.ny];
        let mut lz = vec![0.0; if g.is_duct() { g.nz } else { 0 }];
        let nzc = g.nz / 2 + 1;
        let mut ex = vec![Complex64::default(); g.nx];
        let mut ez = vec![Complex64::default(); nzc];
        for (i, (t, o)) in targets.iter().zip(out.iter_mut()).enumerate() {
            if let Some(k) = t.iter().position(|v| !v.is_finite()) {
                return Err(ChannelError::NonFinite {
                    name: "targets",
                    index: 3 * i + k,
                });
            }
            let eta = g.eta_of(t[0], t[1]);
            // Points on the walls up to round-off are accepted and clamped.
            if eta.abs() > 1.0 + 1e-10 {
                return Err(ChannelError::OutsideChannel {
                    index: i,
                    point: *t,
                });
            }
            cheb::cardinal_into(&g.eta, eta.clamp(-1.0, 1.0), &mut l);
            if g.is_duct() {
                let zeta = 2.0 * t[2] / g.depth;
                if zeta.abs() > 1.0 + 1e-10 {
                    return Err(ChannelError::OutsideChannel {
                        index: i,
                        point: *t,
                    });
                }
                cheb::cardinal_into(&g.zeta, zeta.clamp(-1.0, 1.0), &mut lz);
                *o = match how {
                    Interpolation::Local { order } => self.duct_local_at(t, &l, &lz, order.max(2)),
                    _ => self.duct_spectral_at(t, &l, &lz, &mut ex),
                };
                continue;
            }
            *o = match how {
                Interpolation::Local { order } => self.local_at(t, &l, order.max(2)),
                _ => self.spectral_at(t, &l, &mut ex, &mut ez),
            };
        }
        Ok(())
    }

    /// Mapped coordinates `[eta, zeta]` of target `i` (`zeta` = 0 for a periodic channel),
    /// clamped to the walls when within round-off of them.
    fn mapped_coordinates(&self, i: usize, t: &[f64; 3]) -> Result<[f64; 2], ChannelError> {
        let g = &self.grid;
        if let Some(k) = t.iter().position(|v| !v.is_finite()) {
            return Err(ChannelError::NonFinite {
                name: "targets",
                index: 3 * i + k,
            });
        }
        let eta = g.eta_of(t[0], t[1]);
        let zeta = if g.is_duct() {
            2.0 * t[2] / g.depth
        } else {
            0.0
        };
        // Points on the walls up to round-off are accepted and clamped.
        if eta.abs() > 1.0 + 1e-10 || zeta.abs() > 1.0 + 1e-10 {
            return Err(ChannelError::OutsideChannel {
                index: i,
                point: *t,
            });
        }
        Ok([eta.clamp(-1.0, 1.0), zeta.clamp(-1.0, 1.0)])
    }

    /// [`Interpolation::Nufft`]: checks every target, then evaluates them in parallel chunks.
    fn nufft_into(
        &self,
        targets: &[[f64; 3]],
        out: &mut [[f64; 3]],
        tol: f64,
    ) -> Result<(), ChannelError> {
        if !(tol > 0.0 && tol < 1.0) {
            return Err(ChannelError::InvalidParameter {
                name: "tol",
                got: tol,
                expected: "0 < tol < 1",
            });
        }
        let mapped = targets
            .iter()
            .enumerate()
            .map(|(i, t)| self.mapped_coordinates(i, t))
            .collect::<Result<Vec<_>, _>>()?;
        let g = &self.grid;
        // Chunks of a fixed size: each target is computed alone, in a fixed order.
        const CHUNK: usize = 32;
        self.fine.with(g, &self.spec, tol.max(1e-15), |fine| {
            out.par_chunks_mut(CHUNK)
                .zip(targets.par_chunks(CHUNK))
                .zip(mapped.par_chunks(CHUNK))
                .for_each(|((o, t), e)| {
                    let mut l = vec![0.0; g.ny];
                    let duct = g.is_duct();
                    let mut lz = vec![0.0; if duct { g.nz } else { 0 }];
                    let mut acc = vec![0.0; 3 * g.ny * if duct { g.nz } else { 1 }];
                    for ((o, t), e) in o.iter_mut().zip(t).zip(e) {
                        cheb::cardinal_into(&g.eta, e[0], &mut l);
                        *o = if duct {
                            cheb::cardinal_into(&g.zeta, e[1], &mut lz);
                            fine.duct_at(g, t, &l, &lz, &mut acc)
                        } else {
                            fine.channel_at(g, t, &l, &mut acc)
                        };
                    }
                });
        });
        Ok(())
    }

    fn spectral_at(
        &self,
        t: &[f64; 3],
        l: &[f64],
        ex: &mut [Complex64],
        ez: &mut [Complex64],
    ) -> [f64; 3] {
        let g = &self.grid;
        let nzc = g.nz / 2 + 1;
        let (xr, zr) = (t[0] - g.x0, t[2] - g.z0);
        for m in 0..g.nx {
            let mm = if m <= g.nx / 2 {
                m as f64
            } else {
                m as f64 - g.nx as f64
            };
            let ph = 2.0 * std::f64::consts::PI * mm * xr / g.length;
            ex[m] = Complex64::new(ph.cos(), ph.sin());
        }
        for q in 0..nzc {
            let ph = 2.0 * std::f64::consts::PI * q as f64 * zr / g.depth;
            let w = if q == 0 || (g.nz.is_multiple_of(2) && q == nzc - 1) {
                1.0
            } else {
                2.0
            };
            ez[q] = Complex64::new(ph.cos(), ph.sin()) * w;
        }
        let mut u = [0.0; 3];
        for c in 0..3 {
            let s = &self.spec[c];
            let mut acc = 0.0;
            for m in 0..g.nx {
                let mut row = Complex64::default();
                for q in 0..nzc {
                    let line = &s[(m * nzc + q) * g.ny..(m * nzc + q + 1) * g.ny];
                    let mut cy = Complex64::default();
                    for j in 0..g.ny {
                        cy += line[j] * l[j];
                    }
                    row += cy * ez[q];
                }
                acc += (row * ex[m]).re;
            }
            u[c] = acc;
        }
        u
    }

    fn duct_spectral_at(
        &self,
        t: &[f64; 3],
        l: &[f64],
        lz: &[f64],
        ex: &mut [Complex64],
    ) -> [f64; 3] {
        let g = &self.grid;
        let (ny, nz, nxc) = (g.ny, g.nz, g.nx / 2 + 1);
        let xr = t[0] - g.x0;
        for (m, e) in ex.iter_mut().enumerate().take(nxc) {
            let ph = 2.0 * std::f64::consts::PI * m as f64 * xr / g.length;
            let w = if m == 0 || m == g.nx / 2 { 1.0 } else { 2.0 };
            *e = Complex64::new(ph.cos(), ph.sin()) * w;
        }
        let mut u = [0.0; 3];
        for c in 0..3 {
            let s = &self.spec[c];
            let mut acc = 0.0;
            for m in 0..nxc {
                let mut cm = Complex64::default();
                for iy in 0..ny {
                    let line = &s[(m * ny + iy) * nz..(m * ny + iy + 1) * nz];
                    let mut cz = Complex64::default();
                    for iz in 0..nz {
                        cz += line[iz] * lz[iz];
                    }
                    cm += cz * l[iy];
                }
                acc += (cm * ex[m]).re;
            }
            u[c] = acc;
        }
        u
    }

    fn duct_local_at(&self, t: &[f64; 3], l: &[f64], lz: &[f64], order: usize) -> [f64; 3] {
        let g = &self.grid;
        let (ix0, wx) = lagrange_weights((t[0] - g.x0) / g.dx(), order);
        let mut u = [0.0; 3];
        for a in 0..order.min(16) {
            let ix = (ix0 + a as i64).rem_euclid(g.nx as i64) as usize;
            for j in 0..g.ny {
                let wl = wx[a] * l[j];
                for iz in 0..g.nz {
                    let k = g.index(ix, j, iz);
                    let w = wl * lz[iz];
                    for c in 0..3 {
                        u[c] += w * self.phys[c][k];
                    }
                }
            }
        }
        u
    }

    fn local_at(&self, t: &[f64; 3], l: &[f64], order: usize) -> [f64; 3] {
        let g = &self.grid;
        let (ix0, wx) = lagrange_weights((t[0] - g.x0) / g.dx(), order);
        let (iz0, wz) = if g.nz == 1 {
            (0, [1.0; 16])
        } else {
            lagrange_weights((t[2] - g.z0) / g.dz(), order)
        };
        let oz = if g.nz == 1 { 1 } else { order };
        let mut u = [0.0; 3];
        for a in 0..order {
            let ix = (ix0 + a as i64).rem_euclid(g.nx as i64) as usize;
            for b in 0..oz {
                let iz = (iz0 + b as i64).rem_euclid(g.nz as i64) as usize;
                let w = wx[a] * wz[b];
                for j in 0..g.ny {
                    let k = g.index(ix, j, iz);
                    let wl = w * l[j];
                    for c in 0..3 {
                        u[c] += wl * self.phys[c][k];
                    }
                }
            }
        }
        u
    }
}

/// First index and weights of the `order`-point Lagrange stencil around fractional index `s`.
fn lagrange_weights(s: f64, order: usize) -> (i64, [f64; 16]) {
    let order = order.min(16);
    let i0 = s.floor() as i64 - (order as i64 / 2 - 1);
    let mut w = [0.0; 16];
    for a in 0..order {
        let xa = (i0 + a as i64) as f64;
        let mut p = 1.0;
        for b in 0..order {
            if a != b {
                let xb = (i0 + b as i64) as f64;
                p *= (s - xb) / (xa - xb);
            }
        }
        w[a] = p;
    }
    (i0, w)
}
