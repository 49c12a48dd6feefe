//! Two-dimensional Fourier transform in the periodic directions `x` and `z` of grid fields.
//!
//! Physical layout: `(ix, iy, iz) -> (ix * ny + iy) * nz + iz` (`z` fastest). Spectral layout:
//! `(m, q, iy) -> (m * nzc + q) * ny + iy` with `nzc = nz/2 + 1`, so that the wall-normal line of
//! each Fourier mode is contiguous for the per-mode solves. `m` is the FFT index in `x`
//! (wavenumber `2 pi m'/L`, `m' = m` for `m < nx/2`, `m - nx` above), `q` the r2c index in `z`.
//! Forward transform is normalized by `1/(nx nz)` (coefficients are Fourier amplitudes: the
//! `(0, 0)` line is the `x`-`z` mean); the inverse is unnormalized. Wall planes use the same
//! code with `ny = 1`.
//!
//! Grids of at least [`PARALLEL_MIN`] points are transformed on the rayon pool: the `z` lines of
//! one `x` plane, then the `x` lines of one `(q, iy)`, per task, through a transposed copy in the
//! scratch. Every line is transformed by the same plan in the same way, so the numbers are
//! bitwise those of the sequential path for any thread count.

use rayon::prelude::*;
use realfft::num_complex::Complex64;
use realfft::{ComplexToReal, RealFftPlanner, RealToComplex};
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

/// Grid points from which the transforms run on the rayon pool (below: one task's worth).
pub const PARALLEL_MIN: usize = 8192;

/// A planned `x`-`z` transform (`Send + Sync`; scratch is passed in).
#[derive(Clone)]
pub struct XzFft {
    nx: usize,
    nz: usize,
    fx: Arc<dyn Fft<f64>>,
    bx: Arc<dyn Fft<f64>>,
    rz: Arc<dyn RealToComplex<f64>>,
    cz: Arc<dyn ComplexToReal<f64>>,
}

impl std::fmt::Debug for XzFft {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "XzFft({} x {})", self.nx, self.nz)
    }
}

/// Scratch buffers for [`XzFft`].
#[derive(Clone, Debug)]
pub struct XzScratch {
    rline: Vec<f64>,
    cline: Vec<Complex64>,
    xline: Vec<Complex64>,
    fscr: Vec<Complex64>,
    /// Transposed coefficients `[(q * ny + iy) * nx + m]` of the parallel path (sized on use).
    tr: Vec<Complex64>,
}

impl XzFft {
    /// Plans transforms of `nx` by `nz` periodic grids.
    pub fn new(nx: usize, nz: usize) -> Self {
        let mut p = FftPlanner::new();
        let mut rp = RealFftPlanner::new();
        Self {
            nx,
            nz,
            fx: p.plan_fft_forward(nx),
            bx: p.plan_fft_inverse(nx),
            rz: rp.plan_fft_forward(nz),
            cz: rp.plan_fft_inverse(nz),
        }
    }

    /// `nz/2 + 1`.
    pub fn nzc(&self) -> usize {
        self.nz / 2 + 1
    }

    /// Scratch sized for this plan.
    pub fn scratch(&self) -> XzScratch {
        let n = self
            .fx
            .get_inplace_scratch_len()
            .max(self.bx.get_inplace_scratch_len())
            .max(self.rz.get_scratch_len())
            .max(self.cz.get_scratch_len());
        XzScratch {
            rline: vec![0.0; self.nz],
            cline: vec![Complex64::default(); self.nzc()],
            xline: vec![Complex64::default(); self.nx],
            fscr: vec![Complex64::default(); n],
            tr: Vec::new(),
        }
    }

    fn scratch_len(&self) -> usize {
        self.fx
            .get_inplace_scratch_len()
            .max(self.bx.get_inplace_scratch_len())
            .max(self.rz.get_scratch_len())
            .max(self.cz.get_scratch_len())
    }

    /// Parallel [`XzFft::forward`] (same numbers).
    fn forward_par(&self, ny: usize, phys: &[f64], spec: &mut [Complex64], s: &mut XzScratch) {
        let (nx, nz, nzc) = (self.nx, self.nz, self.nzc());
        let scr = self.scratch_len();
        spec.par_chunks_mut(nzc * ny).enumerate().for_each_init(
            || (vec![0.0; nz], vec![Complex64::default(); nzc + scr]),
            |(rline, work), (ix, out)| {
                let (cline, fscr) = work.split_at_mut(nzc);
                for iy in 0..ny {
                    let o = (ix * ny + iy) * nz;
                    rline.copy_from_slice(&phys[o..o + nz]);
                    self.rz
                        .process_with_scratch(rline, cline, fscr)
                        .expect("r2c lengths are planned");
                    for q in 0..nzc {
                        out[q * ny + iy] = cline[q];
                    }
                }
            },
        );
        s.tr.resize(nx * nzc * ny, Complex64::default());
        let norm = 1.0 / (nx * nz) as f64;
        let src = &*spec;
        s.tr.par_chunks_mut(nx).enumerate().for_each_init(
            || vec![Complex64::default(); scr],
            |fscr, (qy, line)| {
                for (m, v) in line.iter_mut().enumerate() {
                    *v = src[m * nzc * ny + qy];
                }
                self.fx.process_with_scratch(line, fscr);
                for v in line.iter_mut() {
                    *v *= norm;
                }
            },
        );
        let tr = &s.tr;
        spec.par_chunks_mut(nzc * ny)
            .enumerate()
            .for_each(|(m, out)| {
                for (qy, v) in out.iter_mut().enumerate() {
                    *v = tr[qy * nx + m];
                }
            });
    }

    /// Parallel [`XzFft::inverse`] (same numbers; `spec` is left unchanged).
    fn inverse_par(&self, ny: usize, spec: &[Complex64], phys: &mut [f64], s: &mut XzScratch) {
        let (nx, nz, nzc) = (self.nx, self.nz, self.nzc());
        let scr = self.scratch_len();
        s.tr.resize(nx * nzc * ny, Complex64::default());
        s.tr.par_chunks_mut(nx).enumerate().for_each_init(
            || vec![Complex64::default(); scr],
            |fscr, (qy, line)| {
                for (m, v) in line.iter_mut().enumerate() {
                    *v = spec[m * nzc * ny + qy];
                }
                self.bx.process_with_scratch(line, fscr);
            },
        );
        let tr = &s.tr;
        phys.par_chunks_mut(ny * nz).enumerate().for_each_init(
            || vec![Complex64::default(); nzc + scr],
            |work, (ix, out)| {
                let (cline, fscr) = work.split_at_mut(nzc);
                for iy in 0..ny {
                    for q in 0..nzc {
                        cline[q] = tr[(q * ny + iy) * nx + ix];
                    }
                    // Real field: the DC and Nyquist z-coefficients are real (drop round-off).
                    cline[0].im = 0.0;
                    if nz.is_multiple_of(2) {
                        cline[nzc - 1].im = 0.0;
                    }
                    self.cz
                        .process_with_scratch(cline, &mut out[iy * nz..(iy + 1) * nz], fscr)
                        .expect("c2r lengths are planned");
                }
            },
        );
    }

    /// Forward transform of `ny` stacked lines: `phys` (physical layout) to `spec`.
    pub fn forward(&self, ny: usize, phys: &[f64], spec: &mut [Complex64], s: &mut XzScratch) {
        let (nx, nz, nzc) = (self.nx, self.nz, self.nzc());
        debug_assert_eq!(phys.len(), nx * ny * nz);
        debug_assert_eq!(spec.len(), nx * ny * nzc);
        if nx * ny * nz >= PARALLEL_MIN {
            return self.forward_par(ny, phys, spec, s);
        }
        for ix in 0..nx {
            for iy in 0..ny {
                let o = (ix * ny + iy) * nz;
                s.rline.copy_from_slice(&phys[o..o + nz]);
                self.rz
                    .process_with_scratch(&mut s.rline, &mut s.cline, &mut s.fscr)
                    .expect("r2c lengths are planned");
                for q in 0..nzc {
                    spec[(ix * nzc + q) * ny + iy] = s.cline[q];
                }
            }
        }
        let norm = 1.0 / (nx * nz) as f64;
        for q in 0..nzc {
            for iy in 0..ny {
                for m in 0..nx {
                    s.xline[m] = spec[(m * nzc + q) * ny + iy];
                }
                self.fx.process_with_scratch(&mut s.xline, &mut s.fscr);
                for m in 0..nx {
                    spec[(m * nzc + q) * ny + iy] = s.xline[m] * norm;
                }
            }
        }
    }

    /// Inverse transform: `spec` (destroyed: used as work space) to `phys`.
    pub fn inverse(&self, ny: usize, spec: &mut [Complex64], phys: &mut [f64], s: &mut XzScratch) {
        let (nx, nz, nzc) = (self.nx, self.nz, self.nzc());
        if nx * ny * nz >= PARALLEL_MIN {
            return self.inverse_par(ny, spec, phys, s);
        }
        for q in 0..nzc {
            for iy in 0..ny {
                for m in 0..nx {
                    s.xline[m] = spec[(m * nzc + q) * ny + iy];
                }
                self.bx.process_with_scratch(&mut s.xline, &mut s.fscr);
                for m in 0..nx {
                    spec[(m * nzc + q) * ny + iy] = s.xline[m];
                }
            }
        }
        for ix in 0..nx {
            for iy in 0..ny {
                for q in 0..nzc {
                    s.cline[q] = spec[(ix * nzc + q) * ny + iy];
                }
                // Real field: the DC and Nyquist z-coefficients are real (drop round-off).
                s.cline[0].im = 0.0;
                if nz.is_multiple_of(2) {
                    s.cline[nzc - 1].im = 0.0;
                }
                let o = (ix * ny + iy) * nz;
                self.cz
                    .process_with_scratch(&mut s.cline, &mut phys[o..o + nz], &mut s.fscr)
                    .expect("c2r lengths are planned");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Stacked `ny` planes above the threshold (parallel path) against each plane alone
    /// (`ny = 1`, below the threshold: the sequential path), bitwise, on 1 and 2 threads.
    #[test]
    fn parallel_transforms_equal_the_sequential_ones_bitwise() {
        let (nx, ny, nz) = (32, 17, 16);
        assert!(nx * ny * nz >= PARALLEL_MIN && nx * nz < PARALLEL_MIN);
        let fft = XzFft::new(nx, nz);
        let nzc = fft.nzc();
        let phys: Vec<f64> = (0..nx * ny * nz)
            .map(|i| ((i * 7919) % 1013) as f64 / 1013.0 - 0.5)
            .collect();
        let mut reference = vec![Complex64::default(); nx * ny * nzc];
        let mut s = fft.scratch();
        for iy in 0..ny {
            let plane: Vec<f64> = (0..nx * nz)
                .map(|k| phys[((k / nz) * ny + iy) * nz + k % nz])
                .collect();
            let mut sp = vec![Complex64::default(); nx * nzc];
            fft.forward(1, &plane, &mut sp, &mut s);
            for mq in 0..nx * nzc {
                reference[mq * ny + iy] = sp[mq];
            }
        }
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let (spec, back) = pool.install(|| {
                let mut s = fft.scratch();
                let mut spec = vec![Complex64::default(); nx * ny * nzc];
                fft.forward(ny, &phys, &mut spec, &mut s);
                let mut work = spec.clone();
                let mut back = vec![0.0; nx * ny * nz];
                fft.inverse(ny, &mut work, &mut back, &mut s);
                (spec, back)
            });
            assert_eq!(spec, reference, "forward, {threads} threads");
            let mut expected = vec![0.0; nx * ny * nz];
            for iy in 0..ny {
                let mut sp: Vec<Complex64> = (0..nx * nzc).map(|mq| spec[mq * ny + iy]).collect();
                let mut plane = vec![0.0; nx * nz];
                fft.inverse(1, &mut sp, &mut plane, &mut s);
                for k in 0..nx * nz {
                    expected[((k / nz) * ny + iy) * nz + k % nz] = plane[k];
                }
            }
            assert_eq!(back, expected, "inverse, {threads} threads");
        }
    }
}
