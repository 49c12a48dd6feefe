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
    /// Fine points in `z` (periodic channel; 1 for `nz = 1`; the duct's Chebyshev `nz`).
    nfz: usize,
    inv_hat_x: Vec<f64>,
    inv_hat_z: Vec<f64>,
    bx: Arc<dyn Fft<f64>>,
    cz: Option<Arc<dyn ComplexToReal<f64>>>,
    /// Channel: `data[c][(j * nfx + ix) * nfz + iz]`; duct: `data[c][(j * nz + k) * nfx + ix]`.
    data: [Vec<f64>; 3],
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
        let (bx, cz, len) = if duct {
            let rx = rp.plan_fft_inverse(nfx);
            (
                FftPlanner::new().plan_fft_inverse(nfx),
                Some(rx),
                grid.ny * grid.nz * nfx,
            )
        } else {
            (
                FftPlanner::new().plan_fft_inverse(nfx),
                (nfz > 1).then(|| rp.plan_fft_inverse(nfz)),
                grid.ny * nfx * nfz,
            )
        };
        Self {
            tol,
            valid: false,
            kernel,
            nfx,
            nfz,
            inv_hat_x,
            inv_hat_z,
            bx,
            cz,
            data: std::array::from_fn(|_| vec![0.0; len]),
        }
    }

    /// Deconvolves, zero-pads and transforms the coefficients to the fine grid, one task per
    /// (component, Chebyshev plane).
    fn build(&mut self, grid: &Grid, spec: &[Vec<Complex64>; 3]) {
        let plane = if grid.is_duct() {
            grid.nz * self.nfx
        } else {
            self.nfx * self.nfz
        };
        let mut data = std::mem::take(&mut self.data);
        let this = &*self;
        for (c, d) in data.iter_mut().enumerate() {
            d.par_chunks_mut(plane)
                .enumerate()
                .for_each_init(Vec::new, |work, (j, out)| {
                    if grid.is_duct() {
                        this.duct_plane(grid, &spec[c], j, out, work);
                    } else {
                        this.channel_plane(grid, &spec[c], j, out, work);
                    }
                });
        }
        self.data = data;
    }

    fn channel_plane(
        &self,
        g: &Grid,
        spec: &[Complex64],
        j: usize,
        out: &mut [f64],
        work: &mut Vec<Complex64>,
    ) {
        let (nx, ny, nzc, nfx, nfz) = (g.nx, g.ny, g.nz / 2 + 1, self.nfx, self.nfz);
        let nfzc = nfz / 2 + 1;
        let scr = self
            .bx
            .get_inplace_scratch_len()
            .max(self.cz.as_ref().map_or(0, |p| p.get_scratch_len()));
        work.clear();
        work.resize(nzc * nfx + nfzc + scr, Complex64::default());
        let (lines, rest) = work.split_at_mut(nzc * nfx);
        let (cline, fscr) = rest.split_at_mut(nfzc);
        for q in 0..nzc {
            // The reference sum weights an even `nz`'s Nyquist column by 1, the fine c2r by 2.
            let half = if nfz > 1 && g.nz.is_multiple_of(2) && q == nzc - 1 {
                0.5
            } else {
                1.0
            };
            let line = &mut lines[q * nfx..(q + 1) * nfx];
            for m in 0..nx {
                let (mf, k) = if m <= nx / 2 {
                    (m, m)
                } else {
                    (m + nfx - nx, nx - m)
                };
                line[mf] =
                    spec[(m * nzc + q) * ny + j] * (self.inv_hat_x[k] * self.inv_hat_z[q] * half);
            }
            self.bx.process_with_scratch(line, &mut fscr[..scr]);
        }
        if let Some(cz) = &self.cz {
            for ix in 0..nfx {
                cline.fill(Complex64::default());
                for q in 0..nzc {
                    cline[q] = lines[q * nfx + ix];
                }
                // Real field: the imaginary part of the mean is the discarded `Re`.
                cline[0].im = 0.0;
                cz.process_with_scratch(
                    cline,
                    &mut out[ix * nfz..(ix + 1) * nfz],
                    &mut fscr[..scr],
                )
                .expect("c2r lengths are planned");
            }
        } else {
            for ix in 0..nfx {
                out[ix] = lines[ix].re;
            }
        }
    }

    fn duct_plane(
        &self,
        g: &Grid,
        spec: &[Complex64],
        j: usize,
        out: &mut [f64],
        work: &mut Vec<Complex64>,
    ) {
        let (nx, ny, nz, nfx) = (g.nx, g.ny, g.nz, self.nfx);
        let nxc = nx / 2 + 1;
        let nfxc = nfx / 2 + 1;
        let cx = self.cz.as_ref().expect("the duct plans a c2r in x");
        let scr = cx.get_scratch_len();
        work.clear();
        work.resize(nfxc + scr, Complex64::default());
        let (cline, fscr) = work.split_at_mut(nfxc);
        for k in 0..nz {
            cline.fill(Complex64::default());
            for m in 0..nxc {
                // The reference weights the Nyquist mode by 1, the fine c2r by 2.
                let half = if m == nx / 2 { 0.5 } else { 1.0 };
                cline[m] = spec[(m * ny + j) * nz + k] * (self.inv_hat_x[m] * half);
            }
            cline[0].im = 0.0;
            cx.process_with_scratch(cline, &mut out[k * nfx..(k + 1) * nfx], fscr)
                .expect("c2r lengths are planned");
        }
    }

    /// Velocity at one channel target from its cardinal weights `l` in `eta`.
    pub(crate) fn channel_at(&self, g: &Grid, t: &[f64; 3], l: &[f64]) -> [f64; 3] {
        let (w, nfx, nfz) = (self.kernel.w, self.nfx, self.nfz);
        let mut wx = [0.0; MAX_WIDTH];
        let sx = (t[0] - g.x0) / g.length * nfx as f64;
        let ix0 = self.kernel.weights(sx, &mut wx);
        let mut ixs = [0usize; MAX_WIDTH];
        for a in 0..w {
            ixs[a] = (ix0 + a as i64).rem_euclid(nfx as i64) as usize;
        }
        let (mut wz, mut izs) = ([0.0; MAX_WIDTH], [0usize; MAX_WIDTH]);
        let wzn = if nfz > 1 { w } else { 1 };
        if nfz > 1 {
            let sz = (t[2] - g.z0) / g.depth * nfz as f64;
            let iz0 = self.kernel.weights(sz, &mut wz);
            for b in 0..w {
                izs[b] = (iz0 + b as i64).rem_euclid(nfz as i64) as usize;
            }
        } else {
            wz[0] = 1.0;
        }
        let mut u = [0.0; 3];
        for (c, uc) in u.iter_mut().enumerate() {
            let d = &self.data[c];
            let mut acc = 0.0;
            for (j, &lj) in l.iter().enumerate() {
                if lj == 0.0 {
                    continue;
                }
                let mut pj = 0.0;
                for a in 0..w {
                    let row = &d[(j * nfx + ixs[a]) * nfz..(j * nfx + ixs[a] + 1) * nfz];
                    let mut r = 0.0;
                    for b in 0..wzn {
                        r += wz[b] * row[izs[b]];
                    }
                    pj += wx[a] * r;
                }
                acc += lj * pj;
            }
            *uc = acc;
        }
        u
    }

    /// Velocity at one duct target from its cardinal weights `l` (`eta`) and `lz` (`zeta`).
    pub(crate) fn duct_at(&self, g: &Grid, t: &[f64; 3], l: &[f64], lz: &[f64]) -> [f64; 3] {
        let (w, nfx, nz) = (self.kernel.w, self.nfx, g.nz);
        let mut wx = [0.0; MAX_WIDTH];
        let sx = (t[0] - g.x0) / g.length * nfx as f64;
        let ix0 = self.kernel.weights(sx, &mut wx);
        let mut ixs = [0usize; MAX_WIDTH];
        for a in 0..w {
            ixs[a] = (ix0 + a as i64).rem_euclid(nfx as i64) as usize;
        }
        let mut u = [0.0; 3];
        for (c, uc) in u.iter_mut().enumerate() {
            let d = &self.data[c];
            let mut acc = 0.0;
            for (j, &lj) in l.iter().enumerate() {
                if lj == 0.0 {
                    continue;
                }
                let mut pj = 0.0;
                for (k, &lk) in lz.iter().enumerate() {
                    if lk == 0.0 {
                        continue;
                    }
                    let line = &d[(j * nz + k) * nfx..(j * nz + k + 1) * nfx];
                    let mut r = 0.0;
                    for a in 0..w {
                        r += wx[a] * line[ixs[a]];
                    }
                    pj += lk * r;
                }
                acc += lj * pj;
            }
            *uc = acc;
        }
        u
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
