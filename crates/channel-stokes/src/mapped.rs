//! Deformed channel: the Stokes operator in mapped coordinates, solved by flexible GMRES
//! right-preconditioned with the flat-channel solver at the mean gap.
//!
//! With `eta = 2 (y - b(x))/h(x) - 1` (`b` = bottom wall, `h` = gap) and `X = x`, `Z = z`:
//!
//! ```text
//! d/dx = d/dX + eta_x d/deta,   d/dy = eta_y d/deta,   eta_y = 2/h,
//! eta_x  = -(2 b' + (eta + 1) h')/h,
//! eta_xx = -(2 b'' + (eta + 1) h'' + 2 eta_x h')/h,
//! lap u  = u_XX + u_ZZ + 2 eta_x u_Xeta + (eta_x^2 + eta_y^2) u_etaeta + eta_xx u_eta.
//! ```
//!
//! The unknowns are the Fourier(x, z) coefficients of `u, v, w, p` on the Chebyshev lines plus
//! `(Gx, Gz)` (stored as one extra complex number). The operator evaluates derivatives
//! spectrally, multiplies by the metric coefficients on the grid (pseudo-spectral), and returns
//! the spectral residual with Nyquist modes projected out; rows: momentum at interior nodes,
//! velocity at wall nodes, continuity at all nodes, and the two mean fluxes. The preconditioner
//! is the flat mode solve (no transforms), so one Krylov iteration costs one operator
//! application (23 x-z transforms) plus one flat mode solve. The slack column (the left null
//! vector `psi`, see [`Mapped::apply`]) is computed once per solver from a stalled solve.

use crate::ChannelError;
use crate::cheb;
use crate::engine::FlatEngine;
use crate::field::ChannelField;
use crate::grid::Grid;
use crate::krylov::{Fgmres, Preconditioned, PreviousSolves};
use crate::mapped_fd::MappedFd;
use crate::params::{ChannelSolverParams, MappedPreconditioner, SolveInfo};
use rayon::prelude::*;
use realfft::num_complex::Complex64;

type C = Complex64;

/// Metric coefficients of the map `eta = 2 (y - b(x))/h(x) - 1` on the grid (module doc),
/// shared by the deformed channel and the deformed duct: `eta_x`, `eta_xx` and
/// `eta_x^2 + eta_y^2` at `(ix, iy)` (index `ix * ny + iy`), `eta_y = 2/h` and `h/2` at `ix`.
pub(crate) struct Metric {
    pub ex: Vec<f64>,
    pub exx: Vec<f64>,
    pub c2: Vec<f64>,
    pub ey: Vec<f64>,
    pub half_gap: Vec<f64>,
}

impl Metric {
    pub fn new(grid: &Grid) -> Self {
        let (nx, ny) = (grid.nx, grid.ny);
        let mut ex = vec![0.0; nx * ny];
        let mut exx = vec![0.0; nx * ny];
        let mut c2 = vec![0.0; nx * ny];
        let mut ey = vec![0.0; nx];
        let mut half_gap = vec![0.0; nx];
        for ix in 0..nx {
            let [b, b1, b2] = grid.bottom[ix];
            let [t, t1, t2] = grid.top[ix];
            let (h, h1, h2) = (t - b, t1 - b1, t2 - b2);
            ey[ix] = 2.0 / h;
            half_gap[ix] = 0.5 * h;
            for iy in 0..ny {
                let e = grid.eta[iy];
                let etx = -(2.0 * b1 + (e + 1.0) * h1) / h;
                ex[ix * ny + iy] = etx;
                exx[ix * ny + iy] = -(2.0 * b2 + (e + 1.0) * h2 + 2.0 * etx * h1) / h;
                c2[ix * ny + iy] = etx * etx + ey[ix] * ey[ix];
            }
        }
        Metric {
            ex,
            exx,
            c2,
            ey,
            half_gap,
        }
    }
}

/// Mapped-operator state (metric coefficients, work fields, Krylov basis, warm start).
#[derive(Clone, Debug)]
pub(crate) struct Mapped {
    ns: usize,
    ex: Vec<f64>,
    exx: Vec<f64>,
    c2: Vec<f64>,
    ey: Vec<f64>,
    half_gap: Vec<f64>,
    d1: Vec<f64>,
    d2: Vec<f64>,
    wcc: Vec<f64>,
    /// Spectral weight per (m, q) entry for the inner product (Parseval).
    wq: Vec<f64>,
    nyquist: Vec<bool>,
    tmp: Vec<C>,
    work: Vec<C>,
    phys: Vec<Vec<f64>>,
    x: Vec<C>,
    b: Vec<C>,
    r: Vec<C>,
    krylov: Fgmres,
    /// The last solves, for the next initial guess (empty: a cold start).
    previous: PreviousSolves,
    /// Left null vector of the operator without slack (unit norm), once computed; `Some(empty)`
    /// when the operator turned out regular.
    psi: Option<Vec<C>>,
    /// Preconditioner applications of the last solve.
    pub last_applications: usize,
    /// The finite-difference preconditioner, once built (module `mapped_fd`).
    fd: Option<Box<MappedFd>>,
    /// Which preconditioner the solves use.
    kind: MappedPreconditioner,
    /// Preconditioner input after the slack part is removed.
    pv: Vec<C>,
    /// Run the finite-difference blocks on the rayon pool.
    parallel: bool,
}

impl Mapped {
    pub fn new(grid: &Grid) -> Result<Self, ChannelError> {
        let (nx, ny, nz) = (grid.nx, grid.ny, grid.nz);
        let nzc = nz / 2 + 1;
        let ns = nx * nzc * ny;
        let Metric {
            ex,
            exx,
            c2,
            ey,
            half_gap,
        } = Metric::new(grid);
        let d1 = cheb::diff_matrix(&grid.eta);
        let mut d2 = vec![0.0; ny * ny];
        for i in 0..ny {
            for j in 0..ny {
                d2[i * ny + j] = (0..ny).map(|l| d1[i * ny + l] * d1[l * ny + j]).sum();
            }
        }
        let mut wq = vec![0.0; nx * nzc];
        let mut nyquist = vec![false; nx * nzc];
        for m in 0..nx {
            for q in 0..nzc {
                let nyq = m == nx / 2 || (nz > 1 && q == nzc - 1);
                nyquist[m * nzc + q] = nyq;
                wq[m * nzc + q] = if nyq {
                    0.0
                } else if q == 0 {
                    1.0
                } else {
                    2.0
                };
            }
        }
        let n = grid.len();
        let len = 4 * ns + 1;
        Ok(Self {
            ns,
            ex,
            exx,
            c2,
            ey,
            half_gap,
            d1,
            d2,
            wcc: cheb::clenshaw_curtis(ny),
            wq,
            nyquist,
            tmp: vec![C::default(); ns],
            work: vec![C::default(); ns],
            phys: (0..8).map(|_| vec![0.0; n]).collect(),
            x: vec![C::default(); len],
            b: vec![C::default(); len],
            r: vec![C::default(); len],
            krylov: Fgmres::default(),
            previous: PreviousSolves::default(),
            psi: None,
            last_applications: 0,
            fd: None,
            kind: MappedPreconditioner::FlatMeanGap,
            pv: vec![C::default(); len],
            parallel: false,
        })
    }

    /// Switches to the preconditioner `params` asks for (building the finite-difference one on
    /// first use). `psi` and the warm start belong to the preconditioner they were computed
    /// with, so a switch forgets them.
    fn use_preconditioner(
        &mut self,
        grid: &Grid,
        eng: &FlatEngine,
        params: &ChannelSolverParams,
    ) -> Result<(), ChannelError> {
        let wanted = effective_preconditioner(grid, params);
        if wanted != self.kind {
            if wanted == MappedPreconditioner::FiniteDifference && self.fd.is_none() {
                self.fd = Some(Box::new(MappedFd::new(grid, &eng.modes.kx, &eng.modes.kz)?));
            }
            self.kind = wanted;
            self.psi = None;
            self.previous.clear();
        }
        Ok(())
    }

    /// The stored solves of the warm start, oldest first.
    pub fn warm_start(&self) -> Vec<(Vec<C>, Vec<C>)> {
        self.previous.snapshot()
    }

    /// Replaces the stored solves of the warm start (as [`Mapped::warm_start`] returned them
    /// from a solver of the same grid and parameters), after switching to the preconditioner
    /// of `params` so that the next solve keeps them.
    pub fn set_warm_start(
        &mut self,
        grid: &Grid,
        eng: &FlatEngine,
        params: &ChannelSolverParams,
        pairs: Vec<(Vec<C>, Vec<C>)>,
    ) -> Result<(), ChannelError> {
        // Switching first: a switch forgets the stored solves.
        self.use_preconditioner(grid, eng, params)?;
        self.previous.replace(pairs, self.x.len())
    }

    /// Assembled nonzeros, build seconds and stored factor bytes of the finite-difference
    /// preconditioner, once built.
    pub fn fd_build(&self) -> Option<(usize, f64, f64)> {
        self.fd
            .as_ref()
            .map(|f| (f.nnz, f.build_seconds, f.factor_bytes()))
    }

    fn dot(&self, ny: usize, a: &[C], b: &[C]) -> f64 {
        // Line sums in parallel, added in the sequential order (the same bits for any thread
        // count).
        let nl = self.wq.len();
        let lines: Vec<f64> = (0..4 * nl)
            .into_par_iter()
            .with_min_len(64)
            .map(|fl| {
                let (f, mq) = (fl / nl, fl % nl);
                if self.wq[mq] == 0.0 {
                    return 0.0;
                }
                let o = f * self.ns + mq * ny;
                let mut t = 0.0;
                for j in 0..ny {
                    t += a[o + j].re * b[o + j].re + a[o + j].im * b[o + j].im;
                }
                t
            })
            .collect();
        let mut s = 0.0;
        for (fl, t) in lines.iter().enumerate() {
            let w = self.wq[fl % nl];
            if w != 0.0 {
                s += w * t;
            }
        }
        let l = 4 * self.ns;
        s + a[l].re * b[l].re + a[l].im * b[l].im
    }

    /// Applies a derivative recipe to spectral field `src` (line length `ny`) into `self.tmp`:
    /// `tmp = mult(m, q) * (D src)`, `D` = identity, `d/deta` or `d^2/deta^2`.
    fn line_op(
        &mut self,
        grid: &Grid,
        src: &[C],
        dmat: u8,
        mult: impl Fn(f64, f64) -> C + Sync,
        kx: &[f64],
        kz: &[f64],
    ) {
        let (ny, nzc) = (grid.ny, grid.nz / 2 + 1);
        let (d1, d2) = (&self.d1, &self.d2);
        // One line per task group; each line alone, so the numbers do not depend on threads.
        self.tmp
            .par_chunks_mut(ny)
            .zip(src.par_chunks(ny))
            .enumerate()
            .with_min_len(64)
            .for_each(|(mq, (out, line))| {
                let f = mult(kx[mq / nzc], kz[mq % nzc]);
                match dmat {
                    0 => {
                        for j in 0..ny {
                            out[j] = line[j] * f;
                        }
                    }
                    _ => {
                        let d = if dmat == 1 { d1 } else { d2 };
                        for i in 0..ny {
                            let mut s = C::default();
                            for j in 0..ny {
                                s += line[j] * d[i * ny + j];
                            }
                            out[i] = s * f;
                        }
                    }
                }
            });
    }

    fn synthesize_slot(&mut self, grid: &Grid, eng: &mut FlatEngine, slot: usize) {
        self.work.copy_from_slice(&self.tmp);
        eng.fft
            .inverse(grid.ny, &mut self.work, &mut self.phys[slot], &mut eng.xs);
    }

    /// `out = A x` (spectral in, spectral out, Nyquist projected).
    pub(crate) fn apply(&mut self, grid: &Grid, eng: &mut FlatEngine, x: &[C], out: &mut [C]) {
        let (nx, ny, nz) = (grid.nx, grid.ny, grid.nz);
        let ns = self.ns;
        let kx = eng.modes.kx.clone();
        let kz = eng.modes.kz.clone();
        let g = x[4 * ns];
        // slots: 0..3 momentum/continuity results (u, v, w rows; 3 = continuity), 4 = A, 5 = B,
        // 6 = C, 7 = E (reused per component).
        for c in 0..3 {
            let src = &x[c * ns..(c + 1) * ns];
            self.line_op(grid, src, 0, |a, b| C::new(-(a * a + b * b), 0.0), &kx, &kz);
            self.synthesize_slot(grid, eng, 4);
            self.line_op(grid, src, 1, |a, _| C::new(0.0, a), &kx, &kz);
            self.synthesize_slot(grid, eng, 5);
            self.line_op(grid, src, 2, |_, _| C::new(1.0, 0.0), &kx, &kz);
            self.synthesize_slot(grid, eng, 6);
            self.line_op(grid, src, 1, |_, _| C::new(1.0, 0.0), &kx, &kz);
            self.synthesize_slot(grid, eng, 7);
            // Divergence contributions eta_x u_eta (c = 0) and eta_y v_eta (c = 1). One task
            // per `x` plane (pointwise: the same numbers for any thread count).
            let (lo, hi) = self.phys.split_at_mut(4);
            let (vel, cont) = lo.split_at_mut(3);
            let (p4, p5, p6, p7) = (&hi[0], &hi[1], &hi[2], &hi[3]);
            let (ex, exx, c2, ey) = (&self.ex, &self.exx, &self.c2, &self.ey);
            let plane = ny * nz;
            vel[c]
                .par_chunks_mut(plane)
                .zip(cont[0].par_chunks_mut(plane))
                .enumerate()
                .for_each(|(ix, (pc, p3))| {
                    for iy in 0..ny {
                        let (e, e2, cc) = (ex[ix * ny + iy], exx[ix * ny + iy], c2[ix * ny + iy]);
                        for iz in 0..nz {
                            let (kk, k) = (iy * nz + iz, grid.index(ix, iy, iz));
                            let lap = p4[k] + 2.0 * e * p5[k] + cc * p6[k] + e2 * p7[k];
                            pc[kk] = -lap;
                            let dv = match c {
                                0 => e * p7[k],
                                1 => ey[ix] * p7[k],
                                _ => 0.0,
                            };
                            if c == 0 {
                                p3[kk] = dv;
                            } else {
                                p3[kk] += dv;
                            }
                        }
                    }
                });
            // Wall rows: the velocity itself.
            self.line_op(grid, src, 0, |_, _| C::new(1.0, 0.0), &kx, &kz);
            self.synthesize_slot(grid, eng, 4);
            for ix in 0..nx {
                for iy in [0, ny - 1] {
                    for iz in 0..nz {
                        let k = grid.index(ix, iy, iz);
                        self.phys[c][k] = self.phys[4][k];
                    }
                }
            }
            // Flux rows from the physical velocity.
            if c == 0 || c == 2 {
                let mut q = 0.0;
                for ix in 0..nx {
                    for iy in 0..ny {
                        for iz in 0..nz {
                            q += self.half_gap[ix]
                                * self.wcc[iy]
                                * self.phys[4][grid.index(ix, iy, iz)];
                        }
                    }
                }
                // Qx = D mean_x int u dy dz-mean; Qz = L mean_z int w dy dx-mean.
                let span = if c == 0 { grid.depth } else { grid.length };
                let val = span * q / (nx * nz) as f64;
                if c == 0 {
                    out[4 * ns].re = val;
                } else {
                    out[4 * ns].im = val;
                }
            }
        }
        // Pressure: grad p and the mean gradient, interior rows only.
        let p = &x[3 * ns..4 * ns];
        self.line_op(grid, p, 0, |a, _| C::new(0.0, a), &kx, &kz);
        self.synthesize_slot(grid, eng, 4);
        self.line_op(grid, p, 1, |_, _| C::new(1.0, 0.0), &kx, &kz);
        self.synthesize_slot(grid, eng, 5);
        self.line_op(grid, p, 0, |_, b| C::new(0.0, b), &kx, &kz);
        self.synthesize_slot(grid, eng, 6);
        // Spanwise/streamwise part of the divergence: i kx u + i kz w.
        for (i, t) in self.tmp.iter_mut().enumerate() {
            let mq = i / ny;
            let (m, q) = (mq / (nz / 2 + 1), mq % (nz / 2 + 1));
            *t = (x[i] * kx[m] + x[2 * ns + i] * kz[q]) * C::new(0.0, 1.0);
        }
        self.synthesize_slot(grid, eng, 7);
        {
            // One task per `x` plane, pointwise.
            let (lo, hi) = self.phys.split_at_mut(3);
            let (p4, p5, p6) = (&hi[1], &hi[2], &hi[3]);
            let (ex, ey) = (&self.ex, &self.ey);
            let plane = ny * nz;
            let [u, v, w] = lo else {
                unreachable!("three velocity slots")
            };
            u.par_chunks_mut(plane)
                .zip(v.par_chunks_mut(plane))
                .zip(w.par_chunks_mut(plane))
                .enumerate()
                .for_each(|(ix, ((pu, pv), pw))| {
                    for iy in 1..ny - 1 {
                        let e = ex[ix * ny + iy];
                        for iz in 0..nz {
                            let (kk, k) = (iy * nz + iz, grid.index(ix, iy, iz));
                            pu[kk] += p4[k] + e * p5[k] + g.re;
                            pv[kk] += ey[ix] * p5[k];
                            pw[kk] += p6[k] + g.im;
                        }
                    }
                });
        }
        for k in 0..grid.len() {
            self.phys[3][k] += self.phys[7][k];
        }
        for f in 0..4 {
            eng.fft.forward(
                ny,
                &self.phys[f],
                &mut out[f * ns..(f + 1) * ns],
                &mut eng.xs,
            );
        }
        self.project(ny, out);
        // Slack column. The mean pressure's T_{N-1} component is invisible to every row (its
        // eta-derivative vanishes at the interior Gauss-Lobatto nodes), so the operator is
        // singular, and data whose discrete net wall injection is not zero (the GGEM wall
        // correction, any wall velocity on a curved wall) has a component `psi` outside its
        // range: GMRES then stalls at that level. Mapping the invisible mode onto `psi` makes the
        // operator regular; the solution satisfies every equation except a multiple of `psi`
        // (mostly a uniform divergence in the mean mode, of the size of the injection).
        if let Some(psi) = self.psi.as_ref().filter(|p| !p.is_empty()) {
            let c = tn_coefficient(&x[3 * ns..3 * ns + ny]);
            for (o, v) in out.iter_mut().zip(psi) {
                *o += *v * c;
            }
        }
    }

    fn project(&self, ny: usize, v: &mut [C]) {
        for f in 0..4 {
            for (mq, nyq) in self.nyquist.iter().enumerate() {
                if *nyq {
                    let o = f * self.ns + mq * ny;
                    v[o..o + ny].fill(C::default());
                }
            }
        }
    }

    /// `out = M^{-1} v` with the finite-difference blocks (module `mapped_fd`): the part of `v`
    /// along `psi` goes to the slack unknown, the rest to the per-`kz` sparse solves.
    fn precondition_fd(&mut self, ny: usize, v: &[C], out: &mut [C]) {
        let ns = self.ns;
        let psi = self.psi.as_ref().filter(|p| !p.is_empty());
        let alpha = psi.map_or(0.0, |p| self.dot(ny, v, p));
        self.pv.copy_from_slice(v);
        if let Some(p) = psi {
            for (r, q) in self.pv.iter_mut().zip(p) {
                *r -= *q * alpha;
            }
        }
        let fd = self.fd.as_mut().expect("built before the first solve");
        fd.solve(&self.pv, out, self.parallel);

        // The blocks fix the T_{N-1} coefficient of the mean pressure to zero (their gauge);
        // with the slack column it is the slack unknown.
        if psi.is_some() {
            for j in 0..ny {
                out[3 * ns + j].re += alpha * alt(j);
            }
        }
        self.project(ny, out);
    }

    /// `out = M^{-1} v` (flat mode solve at the mean gap).
    fn precondition(&self, ny: usize, eng: &mut FlatEngine, v: &[C], out: &mut [C]) {
        let ns = self.ns;
        // The part of `v` along `psi` is what only the slack column reaches: it goes to the
        // slack unknown (the mean pressure's T_{N-1} coefficient), the rest to the flat solve.
        let psi = self.psi.as_ref().filter(|p| !p.is_empty());
        let alpha = psi.map_or(0.0, |p| self.dot(ny, v, p));
        for f in 0..4 {
            eng.rs[f].copy_from_slice(&v[f * ns..(f + 1) * ns]);
            if let Some(p) = psi {
                for (r, q) in eng.rs[f].iter_mut().zip(&p[f * ns..(f + 1) * ns]) {
                    *r -= *q * alpha;
                }
            }
        }
        let c = tn_coefficient(&eng.rs[3][..ny]);
        for j in 0..ny {
            eng.rs[3][j].re -= c * alt(j);
        }
        let g = eng.solve_spectral([v[4 * ns].re, v[4 * ns].im]);
        for f in 0..4 {
            out[f * ns..(f + 1) * ns].copy_from_slice(&eng.ss[f]);
        }
        // With the slack column the flat (-1)^j part has no counterpart in the mapped operator
        // (whose x-dependent metric reaches it through the other unknowns): drop it.
        let slack = if psi.is_some() { alpha } else { c };
        for j in 0..ny {
            out[3 * ns + j].re += slack * alt(j);
        }
        out[4 * ns] = C::new(g[0], g[1]);
        self.project(ny, out);
    }

    /// Computes `psi`, the direction the slack-free operator cannot reach, as the stalled
    /// residual of a solve whose data is a uniform divergence in the mean mode (the residual
    /// left when GMRES stalls is the component of the data along the left null space).
    fn compute_psi(&mut self, grid: &Grid, eng: &mut FlatEngine) {
        let ny = grid.ny;
        let ns = self.ns;
        let len = 4 * ns + 1;
        self.psi = Some(Vec::new());
        let mut b = vec![C::default(); len];
        for j in 0..ny {
            b[3 * ns + j] = C::new(1.0, 0.0);
        }
        let mut x = vec![C::default(); len];
        let mut r = vec![C::default(); len];
        // 60 iterations reduce the part of the residual inside the range far below the
        // stalled part (a cold background solve converges to 3e-10 in 39 on the S4 draft grid);
        // any error left in `psi` only needs `psi` to stay outside the range.
        let (_, rel) = self.krylov_solve(grid, eng, &b, &mut x, &mut r, 1e-14, PSI_ITERATIONS, 0.0);
        if rel > 1e-6 {
            let n = self.dot(ny, &r, &r).sqrt();
            self.psi = Some(r.iter().map(|v| *v / n).collect());
        }
    }

    /// FGMRES on this operator (module `krylov`).
    #[allow(clippy::too_many_arguments)]
    fn krylov_solve(
        &mut self,
        grid: &Grid,
        eng: &mut FlatEngine,
        b: &[C],
        x: &mut [C],
        r: &mut [C],
        tol: f64,
        max_iter: usize,
        accept: f64,
    ) -> (usize, f64) {
        let mut kr = std::mem::take(&mut self.krylov);
        let out = kr.solve(
            &mut MappedOp { m: self, grid, eng },
            b,
            x,
            r,
            tol,
            max_iter,
            accept,
        );
        self.krylov = kr;
        out
    }

    /// Solves the mapped problem with physical right-hand sides (force at interior nodes, wall
    /// velocity at wall nodes) and flux `flux`; writes the physical solution into `field`.
    pub fn solve(
        &mut self,
        grid: &Grid,
        eng: &mut FlatEngine,
        rhs: &[Vec<f64>; 4],
        flux: f64,
        params: &ChannelSolverParams,
        field: &mut ChannelField,
    ) -> Result<SolveInfo, ChannelError> {
        self.parallel = params.parallel;
        self.use_preconditioner(grid, eng, params)?;
        if self.psi.is_none() {
            // `psi` belongs to the operator; the flat preconditioner finds it (the blocks of
            // `mapped_fd` border the very directions it is made of, so a stalled solve with
            // them would return the data itself).
            let kind = std::mem::replace(&mut self.kind, MappedPreconditioner::FlatMeanGap);
            self.compute_psi(grid, eng);
            self.kind = kind;
        }
        let ny = grid.ny;
        let ns = self.ns;
        let mut b = std::mem::take(&mut self.b);
        for f in 0..3 {
            eng.fft
                .forward(ny, &rhs[f], &mut b[f * ns..(f + 1) * ns], &mut eng.xs);
        }
        b[3 * ns..4 * ns].fill(C::default());
        b[4 * ns] = C::new(flux, 0.0);
        self.project(ny, &mut b);
        let mut x = std::mem::take(&mut self.x);
        // Warm start from the last solves; cold (from zero: the first Krylov vector is then the
        // preconditioned b) when none is stored.
        let mut previous = std::mem::take(&mut self.previous);
        previous.guess(|u, v| self.dot(ny, u, v), &b, &mut x);
        let mut r = std::mem::take(&mut self.r);
        let (iters, rel) = self.krylov_solve(
            grid,
            eng,
            &b,
            &mut x,
            &mut r,
            params.tol,
            params.max_iter,
            params.accept_residual,
        );
        self.last_applications = iters;
        // Physical solution and spectral velocity.
        for f in 0..4 {
            self.work.copy_from_slice(&x[f * ns..(f + 1) * ns]);
            eng.fft
                .inverse(ny, &mut self.work, &mut field.phys[f], &mut eng.xs);
        }
        for f in 0..3 {
            field.spec[f].copy_from_slice(&x[f * ns..(f + 1) * ns]);
        }
        let grad = [x[4 * ns].re, x[4 * ns].im];
        field.gradient = grad;
        let converged = rel <= params.tol.max(params.accept_residual);
        previous.after_solve(params.warm_start, converged, params.warm_history, &b, &x);
        self.previous = previous;
        self.x = x;
        self.b = b;
        self.r = r;
        if !converged {
            return Err(ChannelError::NotConverged {
                iterations: iters,
                residual: rel,
                tol: params.tol,
            });
        }
        Ok(SolveInfo {
            iterations: iters,
            residual: rel,
            pressure_gradient: grad,
        })
    }
}

/// The preconditioner a solve on `grid` uses: the one asked for, except finite differences
/// whose factors would exceed [`ChannelSolverParams::preconditioner_memory`] (then the flat one).
pub(crate) fn effective_preconditioner(
    grid: &Grid,
    params: &ChannelSolverParams,
) -> MappedPreconditioner {
    match params.preconditioner {
        MappedPreconditioner::FiniteDifference
            if MappedFd::estimated_bytes(grid) > params.preconditioner_memory =>
        {
            MappedPreconditioner::FlatMeanGap
        }
        k => k,
    }
}

/// Krylov iterations spent on `psi` (once per solver).
const PSI_ITERATIONS: usize = 60;
/// The mapped operator with its grid and flat engine, as FGMRES sees it.
struct MappedOp<'a> {
    m: &'a mut Mapped,
    grid: &'a Grid,
    eng: &'a mut FlatEngine,
}

impl Preconditioned for MappedOp<'_> {
    fn apply(&mut self, x: &[C], out: &mut [C]) {
        self.m.apply(self.grid, self.eng, x, out);
    }
    fn precondition(&mut self, v: &[C], out: &mut [C]) {
        if self.m.kind == MappedPreconditioner::FiniteDifference {
            self.m.precondition_fd(self.grid.ny, v, out);
        } else {
            self.m.precondition(self.grid.ny, self.eng, v, out);
        }
    }
    fn dot(&self, a: &[C], b: &[C]) -> f64 {
        self.m.dot(self.grid.ny, a, b)
    }
}

/// `(-1)^j`.
fn alt(j: usize) -> f64 {
    if j.is_multiple_of(2) { 1.0 } else { -1.0 }
}

/// Coefficient of `T_{N-1}` in the Gauss-Lobatto interpolant of a line:
/// `(1/(N-1)) sum_j (-1)^j delta_j v_j` (`delta` = 1/2 at the ends). Applied to the continuity
/// line of the mean mode it is the combination that flat collocation cannot produce
/// (`D v` has degree `N-2`); applied to the mean pressure line it extracts the spurious mode.
/// The operator adds `c(p) (-1)^j` to the mean continuity line; the preconditioner removes
/// `c(g) (-1)^j` from it before the flat solve and returns it as `c(g) T_{N-1}` in `p`.
fn tn_coefficient(line: &[C]) -> f64 {
    let n = line.len() - 1;
    let mut s = 0.0;
    for (j, v) in line.iter().enumerate() {
        let d = if j == 0 || j == n { 0.5 } else { 1.0 };
        s += alt(j) * d * v.re;
    }
    s / n as f64
}

#[cfg(test)]
mod fd_tests {
    //! The finite-difference preconditioner (module `mapped_fd`) against this module's
    //! spectral operator (here, not there: `mapped` already depends on `mapped_fd`).
    use super::*;
    use crate::engine::FlatEngine;
    use crate::mapped_fd::MappedFd;
    use channel_geometry::{Channel, ConstrictionWall, Spanwise, WallSide};
    use std::f64::consts::PI;
    use std::sync::Arc;

    /// Smooth periodic constriction (`l = L`, `d = 2`: `sin^2` over the whole period).
    fn smooth_channel() -> Arc<Channel> {
        let (l, h) = (8.0, 2.4);
        Arc::new(Channel {
            length: l,
            depth: 4.0,
            spanwise: Spanwise::Periodic,
            bottom: Box::new(ConstrictionWall::new(
                WallSide::Bottom,
                l,
                4.0,
                l,
                h,
                0.0,
                2.0,
            )),
            top: Box::new(ConstrictionWall::new(WallSide::Top, l, 4.0, l, h, 0.0, 2.0)),
        })
    }

    /// `max |B^{-1} A x - x|` over the velocity and the pressure gradient for a smooth field
    /// `x` (spanwise modes 0 and 1), `A` the spectral mapped operator, on an `nx x 17 x 4` grid.
    fn inverse_defect(nx: usize) -> f64 {
        let grid = Grid::new(smooth_channel(), nx, 17, 4).unwrap();
        let mut eng = FlatEngine::new(&grid, grid.mean_gap(), false).unwrap();
        let mut mapped = Mapped::new(&grid).unwrap();
        let (kx, kz) = (2.0 * PI / grid.length, 2.0 * PI / grid.depth);
        let field = |f: usize, x: f64, e: f64, z: f64| -> f64 {
            let a = (kx * x + 0.3 * f as f64).sin() * (1.3 * e + 0.2 * f as f64).cos();
            let b = (kx * x).cos() * (0.7 * e).sin() * (kz * z).cos();
            a + 0.5 * b + 0.1 * f as f64 * e * e
        };
        let ny = grid.ny;
        let ns = grid.nx * (grid.nz / 2 + 1) * ny;
        let mut x = vec![C::default(); 4 * ns + 1];
        for f in 0..4 {
            let mut phys = vec![0.0; grid.len()];
            for ix in 0..grid.nx {
                for iy in 0..ny {
                    for iz in 0..grid.nz {
                        let xx = grid.x0 + ix as f64 * grid.dx();
                        phys[grid.index(ix, iy, iz)] = field(f, xx, grid.eta[iy], grid.z(iz));
                    }
                }
            }
            eng.fft
                .forward(ny, &phys, &mut x[f * ns..(f + 1) * ns], &mut eng.xs);
        }
        x[4 * ns] = C::new(0.3, 0.1);
        let mut ax = vec![C::default(); 4 * ns + 1];
        mapped.apply(&grid, &mut eng, &x, &mut ax);
        let mut fd = MappedFd::new(&grid, &eng.modes.kx, &eng.modes.kz).unwrap();
        let mut y = vec![C::default(); 4 * ns + 1];
        fd.solve(&ax, &mut y, false);
        let mut err: f64 = 0.0;
        for k in 0..3 * ns {
            err = err.max((y[k] - x[k]).norm());
        }
        err.max((y[4 * ns] - x[4 * ns]).norm())
    }

    #[test]
    fn finite_difference_blocks_invert_the_spectral_operator_to_second_order() {
        // B approximates A to O(dx^2) on smooth fields (eta is spectral in both), so
        // B^{-1} A x - x = O(dx^2): each doubling of nx divides the defect by 4; 3 allows for
        // the pre-asymptotic range at 16 points.
        let e: Vec<f64> = [16, 32, 64].iter().map(|&n| inverse_defect(n)).collect();
        eprintln!("defects {e:?}");
        for w in e.windows(2) {
            assert!(w[1] < w[0] / 3.0, "{e:?}");
        }
    }
}
