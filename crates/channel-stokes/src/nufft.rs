//! Off-grid evaluation of a solved field by a type-2 non-uniform FFT in the Fourier directions
//! and the Chebyshev cardinal functions across the walls.
//!
//! The field is `u(x, eta, z) = sum_j l_j(eta) F_j(x, z)` with `F_j` the trigonometric
//! interpolant of Chebyshev plane `j` (channel: a 2-D Fourier series in `x` and `z`; duct:
//! `u = sum_{j,k} l_j(eta) l_k(zeta) F_{jk}(x)`, a 1-D series in `x`). Each series is evaluated
//! by the classical non-uniform FFT (Dutt & Rokhlin 1993; here with the "exponential of
//! semicircle" kernel of Barnett, Magland & af Klinteberg, SIAM J. Sci. Comput. 41, C479, 2019):
//!
//! 1. deconvolve: `b_k = c_k / psi_hat(2 pi k / n_f)`, `psi_hat` the Fourier transform of the
//!    kernel in fine-grid units;
//! 2. zero-pad to the oversampled grid of `n_f = 2 n` points per direction and transform back
//!    (unnormalized inverse FFT): `g_l = sum_k b_k e^{2 pi i k l / n_f}`;
//! 3. interpolate: `F(x) = sum_l g_l psi(s - l)` with `s = n_f (x - x0) / L` the fine-grid
//!    coordinate and `l` the `w` fine points nearest to `s` (periodic).
//!
//! By Poisson summation step 3 reproduces `sum_k c_k e^{i k x}` up to the kernel's aliasing
//! error. The kernel in fine-grid units is `psi(t) = exp(beta (sqrt(1 - (2t/w)^2) - 1))` for
//! `|t| <= w/2`, zero outside; with upsampling 2 the paper's choices are
//! `w = ceil(log10(1/tol)) + 1` points and `beta = 2.30 w`, for an error of about `tol` relative
//! to `sum_k |c_k|`.
//! `psi_hat(omega) = int psi(t) cos(omega t) dt` has no closed form and is computed once per plan
//! by Gauss-Legendre quadrature (the kernel is smooth inside its support and `e^{-beta}` at its
//! ends).
//!
//! Cost: `O(ny (n_fx n_fz) log(n_fx n_fz))` for the fine grid of a solved field (built once per
//! field and tolerance, then reused), `O(w^2 ny)` per target (duct: `O(w ny nz)`), parallel over
//! targets with each target's sum in a fixed order: the numbers do not depend on the thread count.

use crate::grid::Grid;
use rayon::prelude::*;
use realfft::num_complex::Complex64;
use realfft::{ComplexToReal, RealFftPlanner};
use rustfft::{Fft, FftPlanner};
use std::sync::{Arc, Mutex};

/// Upsampling factor of the fine grid (the kernel parameters below are those for 2).
const SIGMA: usize = 2;
/// Widest kernel (`tol` ~ 1e-15).
const MAX_WIDTH: usize = 16;

/// Kernel width in fine-grid points for a tolerance (upsampling 2).
pub(crate) fn width_for(tol: f64) -> usize {
    ((1.0 / tol).log10().ceil() as usize + 1).clamp(2, MAX_WIDTH)
}

/// The "exponential of semicircle" kernel in fine-grid units, support `|t| <= w/2`.
#[derive(Clone, Debug)]
struct EsKernel {
    w: usize,
    beta: f64,
}

impl EsKernel {
    fn new(w: usize) -> Self {
        Self {
            w,
            beta: 2.30 * w as f64,
        }
    }

    fn eval(&self, t: f64) -> f64 {
        let z = 2.0 * t / self.w as f64;
        let r = 1.0 - z * z;
        if r <= 0.0 {
            return 0.0;
        }
        (self.beta * (r.sqrt() - 1.0)).exp()
    }

    /// First fine index and the `w` weights `psi(s - (i0 + a))` of the stencil around `s`.
    fn weights(&self, s: f64, out: &mut [f64; MAX_WIDTH]) -> i64 {
        let i0 = (s - 0.5 * self.w as f64).ceil() as i64;
        for (a, o) in out.iter_mut().enumerate().take(self.w) {
            *o = self.eval(s - (i0 + a as i64) as f64);
        }
        i0
    }

    /// `psi_hat(omega) = int psi(t) cos(omega t) dt` by Gauss-Legendre on the support.
    fn hat(&self, omega: f64, gl: &(Vec<f64>, Vec<f64>)) -> f64 {
        let h = 0.5 * self.w as f64;
        gl.0.iter()
            .zip(&gl.1)
            .map(|(&z, &wt)| wt * self.eval(h * z) * (omega * h * z).cos())
            .sum::<f64>()
            * h
    }
}

/// Gauss-Legendre nodes and weights on `[-1, 1]` (Newton on the three-term recurrence).
fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
    let (mut x, mut w) = (vec![0.0; n], vec![0.0; n]);
    for i in 0..n.div_ceil(2) {
        let mut z = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
        let mut dp = 1.0;
        for _ in 0..100 {
            let (mut p0, mut p1) = (1.0, z);
            for k in 2..=n {
                let p2 = ((2 * k - 1) as f64 * z * p1 - (k - 1) as f64 * p0) / k as f64;
                p0 = p1;
                p1 = p2;
            }
            dp = n as f64 * (z * p1 - p0) / (z * z - 1.0);
            let dz = p1 / dp;
            z -= dz;
            if dz.abs() < 1e-16 {
                break;
            }
        }
        x[i] = z;
        x[n - 1 - i] = -z;
        w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
        w[n - 1 - i] = w[i];
    }
    (x, w)
}

/// `1 / psi_hat(2 pi k / nf)` for the wavenumbers `k = 0..=n/2` (the kernel is even: the
/// negative ones share them).
fn inverse_hat(kernel: &EsKernel, n: usize, nf: usize) -> Vec<f64> {
    let gl = gauss_legendre(4 * kernel.w + 32);
    (0..=n / 2)
        .map(|k| 1.0 / kernel.hat(2.0 * std::f64::consts::PI * k as f64 / nf as f64, &gl))
        .collect()
}

/// The oversampled grid of one solved field at one tolerance, with its plan.
#[derive(Clone)]
pub(crate) struct FineGrid {
    tol: f64,
    /// `false` once the field's coefficients changed (buffers kept for the next build).
    valid: bool,
    kernel: EsKernel,
    nfx: usize,
    /// Fine points in `z` (periodic channel; 1 for `nz = 1` and for the duct).
    nfz: usize,
    /// Values per fine node: `3 ny` (channel), `3 ny nz` (duct).
    per_node: usize,
    inv_hat_x: Vec<f64>,
    inv_hat_z: Vec<f64>,
    bx: Arc<dyn Fft<f64>>,
    /// c2r in `z` (channel, `nz > 1`) or in `x` (duct).
    cr: Option<Arc<dyn ComplexToReal<f64>>>,
    /// Stage 1 of a build: channel `x`-transformed lines `[c][j][ix][q]` (`q < nz/2 + 1`);
    /// duct the fine `x` lines `[c][j][k][ix]` (real parts in `re`).
    lines: Vec<Complex64>,
    /// Fine values, all components and Chebyshev nodes of a fine node contiguous: channel
    /// `data[(ix * nfz + iz) * 3 ny + c ny + j]`, duct `data[ix * 3 ny nz + (c ny + j) nz + k]`.
    data: Vec<f64>,
}

/// Interior-mutable cache of a field's fine grid (rebuilt when the tolerance or the field
/// changes; a clone starts empty).
#[derive(Default)]
pub(crate) struct FineCache(Mutex<Option<Box<FineGrid>>>);

impl Clone for FineCache {
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl std::fmt::Debug for FineCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("FineCache")
    }
}

impl FineCache {
    /// Marks the cached grid stale (the field's coefficients are about to change).
    pub(crate) fn invalidate(&mut self) {
        let slot = self.0.get_mut().unwrap_or_else(|e| e.into_inner());
        if let Some(f) = slot.as_mut() {
            f.valid = false;
        }
    }

    /// Runs `f` with the fine grid of `spec` at `tol`, building it if needed.
    pub(crate) fn with<R>(
        &self,
        grid: &Grid,
        spec: &[Vec<Complex64>; 3],
        tol: f64,
        f: impl FnOnce(&FineGrid) -> R,
    ) -> R {
        let mut slot = self.0.lock().unwrap_or_else(|e| e.into_inner());
        let stale = match slot.as_ref() {
            Some(fg) => !fg.valid || fg.tol != tol,
            None => true,
        };
        if stale {
            let reuse = slot
                .as_ref()
                .is_some_and(|fg| fg.kernel.w == width_for(tol));
            if !reuse {
                *slot = Some(Box::new(FineGrid::plan(grid, tol)));
            }
            let fg = slot.as_mut().expect("planned above");
            fg.tol = tol;
            fg.build(grid, spec);
            fg.valid = true;
        }
        f(slot.as_ref().expect("built above"))
    }
}

impl FineGrid {
    fn plan(grid: &Grid, tol: f64) -> Self {
        let kernel = EsKernel::new(width_for(tol));
        let nfx = SIGMA * grid.nx;
        let duct = grid.is_duct();
        let nfz = if duct || grid.nz == 1 {
            1
        } else {
            SIGMA * grid.nz
        };
        let inv_hat_x = inverse_hat(&kernel, grid.nx, nfx);
        let inv_hat_z = if nfz > 1 {
            inverse_hat(&kernel, grid.nz, nfz)
        } else {
            vec![1.0]
        };
        let mut rp = RealFftPlanner::<f64>::new();
        let cr = if duct {
            Some(rp.plan_fft_inverse(nfx))
        } else {
            (nfz > 1).then(|| rp.plan_fft_inverse(nfz))
        };
        let (per_node, nlines) = if duct {
            (3 * grid.ny * grid.nz, 3 * grid.ny * grid.nz * (nfx / 2 + 1))
        } else {
            (3 * grid.ny, 3 * grid.ny * (grid.nz / 2 + 1) * nfx)
        };
        Self {
            tol,
            valid: false,
            kernel,
            nfx,
            nfz,
            per_node,
            inv_hat_x,
            inv_hat_z,
            bx: FftPlanner::new().plan_fft_inverse(nfx),
            cr,
            lines: vec![Complex64::default(); nlines],
            data: vec![0.0; per_node * nfx * nfz],
        }
    }

    fn scratch_len(&self) -> usize {
        self.bx
            .get_inplace_scratch_len()
            .max(self.cr.as_ref().map_or(0, |p| p.get_scratch_len()))
    }

    /// Deconvolves, zero-pads and transforms the coefficients to the fine grid: stage 1 one
    /// task per (component, Chebyshev plane), stage 2 one task per fine `x` plane (each task
    /// writes its own slice: the result does not depend on the thread count).
    fn build(&mut self, grid: &Grid, spec: &[Vec<Complex64>; 3]) {
        let mut lines = std::mem::take(&mut self.lines);
        let mut data = std::mem::take(&mut self.data);
        let this = &*self;
        let scr = this.scratch_len();
        let (ny, nfx) = (grid.ny, this.nfx);
        if grid.is_duct() {
            let nz = grid.nz;
            let nfxc = nfx / 2 + 1;
            // Stage 1: deconvolved, zero-padded half spectra `[c][j][k][m]`.
            lines
                .par_chunks_mut(nz * nfxc)
                .enumerate()
                .for_each(|(cj, out)| this.duct_spectra(grid, &spec[cj / ny], cj % ny, out));
            // Stage 2: c2r per line, then the values of fine plane `ix` gathered.
            let mut fine = vec![0.0; 3 * ny * nz * nfx];
            fine.par_chunks_mut(nfx)
                .zip(lines.par_chunks_mut(nfxc))
                .for_each_init(
                    || vec![Complex64::default(); scr],
                    |fscr, (out, line)| {
                        line[0].im = 0.0;
                        this.cr
                            .as_ref()
                            .expect("the duct plans a c2r in x")
                            .process_with_scratch(line, out, fscr)
                            .expect("c2r lengths are planned");
                    },
                );
            let per = this.per_node;
            data.par_chunks_mut(per).enumerate().for_each(|(ix, d)| {
                for (i, v) in d.iter_mut().enumerate() {
                    *v = fine[i * nfx + ix];
                }
            });
        } else {
            let nzc = grid.nz / 2 + 1;
            lines.par_chunks_mut(nzc * nfx).enumerate().for_each_init(
                || vec![Complex64::default(); nfx + scr],
                |work, (cj, out)| {
                    let (line, fscr) = work.split_at_mut(nfx);
                    this.channel_lines(grid, &spec[cj / ny], cj % ny, out, line, fscr)
                },
            );
            let (nfz, per) = (this.nfz, this.per_node);
            let nfzc = nfz / 2 + 1;
            data.par_chunks_mut(nfz * per).enumerate().for_each_init(
                || (vec![Complex64::default(); nfzc + scr], vec![0.0; nfz]),
                |(work, row), (ix, d)| {
                    let (cline, fscr) = work.split_at_mut(nfzc);
                    for cj in 0..per {
                        let src = &lines[cj * nzc * nfx..(cj + 1) * nzc * nfx];
                        match &this.cr {
                            Some(cz) => {
                                cline[..nzc].copy_from_slice(&src[ix * nzc..(ix + 1) * nzc]);
                                cline[nzc..].fill(Complex64::default());
                                // Real field: the imaginary part of the mean is the discarded
                                // `Re` of the reference sum.
                                cline[0].im = 0.0;
                                cz.process_with_scratch(cline, row, fscr)
                                    .expect("c2r lengths are planned");
                            }
                            None => row[0] = src[ix * nzc].re,
                        }
                        for (iz, v) in row.iter().enumerate() {
                            d[iz * per + cj] = *v;
                        }
                    }
                },
            );
        }
        self.lines = lines;
        self.data = data;
    }

    /// Channel stage 1 for component plane `j`: per `z` mode `q` the deconvolved, zero-padded
    /// `x` line, transformed back (`out[ix * (nz/2 + 1) + q]`; `line` is scratch of `nfx`).
    fn channel_lines(
        &self,
        g: &Grid,
        spec: &[Complex64],
        j: usize,
        out: &mut [Complex64],
        line: &mut [Complex64],
        fscr: &mut [Complex64],
    ) {
        let (nx, ny, nzc, nfx, nfz) = (g.nx, g.ny, g.nz / 2 + 1, self.nfx, self.nfz);
        for q in 0..nzc {
            // The reference sum weights an even `nz`'s Nyquist column by 1, the fine c2r by 2.
            let half = if nfz > 1 && g.nz.is_multiple_of(2) && q == nzc - 1 {
                0.5
            } else {
                1.0
            };
            line.fill(Complex64::default());
            for m in 0..nx {
                let (mf, k) = if m <= nx / 2 {
                    (m, m)
                } else {
                    (m + nfx - nx, nx - m)
                };
                line[mf] =
                    spec[(m * nzc + q) * ny + j] * (self.inv_hat_x[k] * self.inv_hat_z[q] * half);
            }
            self.bx.process_with_scratch(line, fscr);
            for (ix, v) in line.iter().enumerate() {
                out[ix * nzc + q] = *v;
            }
        }
    }

    /// Duct stage 1 for component plane `j`: per `zeta` node `k` the deconvolved, zero-padded
    /// half spectrum in `x` (`out[k * (nfx/2 + 1) + m]`).
    fn duct_spectra(&self, g: &Grid, spec: &[Complex64], j: usize, out: &mut [Complex64]) {
        let (nx, ny, nz) = (g.nx, g.ny, g.nz);
        let nfxc = self.nfx / 2 + 1;
        out.fill(Complex64::default());
        for k in 0..nz {
            for m in 0..=nx / 2 {
                // The reference weights the Nyquist mode by 1, the fine c2r by 2.
                let half = if m == nx / 2 { 0.5 } else { 1.0 };
                out[k * nfxc + m] = spec[(m * ny + j) * nz + k] * (self.inv_hat_x[m] * half);
            }
        }
    }

    /// Stencil of fine indices (periodic) and weights around coordinate `x` of period `len`
    /// measured from `x0`, on `nf` fine points.
    fn stencil(
        &self,
        x: f64,
        x0: f64,
        len: f64,
        nf: usize,
    ) -> ([usize; MAX_WIDTH], [f64; MAX_WIDTH]) {
        let mut w = [0.0; MAX_WIDTH];
        let mut idx = [0usize; MAX_WIDTH];
        let i0 = self.kernel.weights((x - x0) / len * nf as f64, &mut w);
        for (a, i) in idx.iter_mut().enumerate().take(self.kernel.w) {
            *i = (i0 + a as i64).rem_euclid(nf as i64) as usize;
        }
        (idx, w)
    }

    /// Velocity at one channel target from its cardinal weights `l` in `eta`; `acc` is
    /// scratch of length `3 ny`.
    pub(crate) fn channel_at(
        &self,
        g: &Grid,
        t: &[f64; 3],
        l: &[f64],
        acc: &mut [f64],
    ) -> [f64; 3] {
        let (nfz, per) = (self.nfz, self.per_node);
        let (ixs, wx) = self.stencil(t[0], g.x0, g.length, self.nfx);
        let (izs, wz, nb) = if nfz > 1 {
            let (i, w) = self.stencil(t[2], g.z0, g.depth, nfz);
            (i, w, self.kernel.w)
        } else {
            let mut w = [0.0; MAX_WIDTH];
            w[0] = 1.0;
            ([0; MAX_WIDTH], w, 1)
        };
        acc.fill(0.0);
        for a in 0..self.kernel.w {
            for b in 0..nb {
                let wab = wx[a] * wz[b];
                let o = (ixs[a] * nfz + izs[b]) * per;
                for (s, v) in acc.iter_mut().zip(&self.data[o..o + per]) {
                    *s += wab * v;
                }
            }
        }
        let ny = g.ny;
        std::array::from_fn(|c| {
            acc[c * ny..(c + 1) * ny]
                .iter()
                .zip(l)
                .map(|(s, lj)| s * lj)
                .sum()
        })
    }

    /// Velocity at one duct target from its cardinal weights `l` (`eta`) and `lz` (`zeta`);
    /// `acc` is scratch of length `3 ny nz`.
    pub(crate) fn duct_at(
        &self,
        g: &Grid,
        t: &[f64; 3],
        l: &[f64],
        lz: &[f64],
        acc: &mut [f64],
    ) -> [f64; 3] {
        let per = self.per_node;
        let (ixs, wx) = self.stencil(t[0], g.x0, g.length, self.nfx);
        acc.fill(0.0);
        for a in 0..self.kernel.w {
            let o = ixs[a] * per;
            for (s, v) in acc.iter_mut().zip(&self.data[o..o + per]) {
                *s += wx[a] * v;
            }
        }
        let (ny, nz) = (g.ny, g.nz);
        std::array::from_fn(|c| {
            (0..ny)
                .map(|j| {
                    let row = &acc[(c * ny + j) * nz..(c * ny + j + 1) * nz];
                    l[j] * row.iter().zip(lz).map(|(s, lk)| s * lk).sum::<f64>()
                })
                .sum()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_polynomials_exactly() {
        let (x, w) = gauss_legendre(12);
        for p in 0..24 {
            let q: f64 = x.iter().zip(&w).map(|(x, w)| w * x.powi(p)).sum();
            let exact = if p % 2 == 0 {
                2.0 / (p + 1) as f64
            } else {
                0.0
            };
            // Exact for degree <= 23 up to round-off of 12 terms of size <= 1.
            assert!((q - exact).abs() < 1e-14, "p = {p}: {q} vs {exact}");
        }
    }

    #[test]
    fn kernel_transform_matches_a_fine_trapezoid_sum() {
        // The kernel vanishes at the ends of its support with all derivatives up to size
        // e^{-beta}: the trapezoid rule on 20000 points is accurate to ~1e-12 there.
        let k = EsKernel::new(8);
        let gl = gauss_legendre(4 * 8 + 32);
        for omega in [0.0, 0.3, 1.0, std::f64::consts::FRAC_PI_2] {
            let n = 20000;
            let h = 8.0 / n as f64;
            let trap: f64 = (0..=n)
                .map(|i| {
                    let t = -4.0 + i as f64 * h;
                    let wt = if i == 0 || i == n { 0.5 } else { 1.0 };
                    wt * k.eval(t) * (omega * t).cos()
                })
                .sum::<f64>()
                * h;
            let q = k.hat(omega, &gl);
            // Both rules resolve the integrand; their difference is the trapezoid's error at the
            // kink of size e^{-beta} = e^{-18.4} ~ 1e-8 times the O(h^2) corner term.
            assert!(
                (q - trap).abs() < 1e-9 * q.abs(),
                "omega {omega}: {q} vs {trap}"
            );
        }
    }
}
