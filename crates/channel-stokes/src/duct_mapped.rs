//! Deformed duct (walls `y = y_bot(x)`, `y_top(x)`, flat side walls `z = +-D/2`): the Stokes
//! operator in mapped coordinates `(X, eta, Z)`, solved by flexible GMRES right-preconditioned
//! with the flat-duct mode solve at the mean gap.
//!
//! With `eta = 2 (y - b(x))/h(x) - 1` (module `mapped` has the channel version):
//!
//! ```text
//! d/dx = d/dX + eta_x d/deta,  d/dy = eta_y d/deta,  d/dz = d/dZ,
//! lap u = u_XX + u_ZZ + 2 eta_x u_Xeta + (eta_x^2 + eta_y^2) u_etaeta + eta_xx u_eta.
//! ```
//!
//! Unknowns: the `x` Fourier coefficients (`m = 0..=nx/2`, Nyquist kept zero) of `u, v, w` on
//! the `(eta, zeta)` Gauss-Lobatto grid and of `p` on its interior nodes (`P_N - P_{N-2}` as in
//! the flat duct), plus one complex number holding `(Gx, lambda)`. Rows: momentum at interior
//! nodes (metric products on the grid, pseudo-spectral), velocity on the four walls,
//! continuity at the interior nodes plus `lambda` on the mean mode, the mean flux
//! `mean_x int u dy dz = Q` and the gauge `sum_interior p_0 = 0`. The constant mean pressure is
//! a null vector of the operator and `lambda` spans the continuity combination outside its
//! range, so the bordered system is nonsingular for any wall data (as in the flat duct, whose
//! mode solve is the preconditioner and shares the bordering).

use crate::ChannelError;
use crate::cheb;
use crate::duct::{DuctEngine, DuctScratch};
use crate::field::ChannelField;
use crate::grid::Grid;
use crate::krylov::{Fgmres, Preconditioned, PreviousSolves};
use crate::params::{ChannelSolverParams, SolveInfo};
use realfft::num_complex::Complex64;

type C = Complex64;

/// The `(u, v, w, p)` output lines of one mode, as zipped chunk iterators yield them.
type ModeLines<'a> = (((&'a mut [C], &'a mut [C]), &'a mut [C]), &'a mut [C]);

/// Mapped-duct operator state (metric, work fields, Krylov basis, warm start).
#[derive(Clone, Debug)]
pub(crate) struct DuctMapped {
    nx: usize,
    ny: usize,
    nz: usize,
    nxc: usize,
    /// Unknowns per velocity field (`nxc ny nz`) and for the pressure (`nxc (ny-2)(nz-2)`).
    nv: usize,
    np: usize,
    depth: f64,
    /// `eta_x`, `eta_xx`, `eta_x^2 + eta_y^2` per `(ix, iy)`; `eta_y`, `h/2` per `ix`.
    ex: Vec<f64>,
    exx: Vec<f64>,
    c2: Vec<f64>,
    ey: Vec<f64>,
    half_gap: Vec<f64>,
    /// `d/deta`, `d^2/deta^2` (Gauss-Lobatto), `d/deta` of the interior-node interpolant.
    d1: Vec<f64>,
    d2: Vec<f64>,
    pd1: Vec<f64>,
    /// `d/dz`, `d^2/dz^2` (scaled), `d/dz` of the interior interpolant.
    dz: Vec<f64>,
    dzz: Vec<f64>,
    pdz: Vec<f64>,
    wy: Vec<f64>,
    wz: Vec<f64>,
    kx: Vec<f64>,
    tmp: Vec<C>,
    phys: Vec<Vec<f64>>,
    x: Vec<C>,
    b: Vec<C>,
    r: Vec<C>,
    krylov: Fgmres,
    gline: Vec<C>,
    ms: DuctScratch,
    /// The last solves, for the next initial guess (empty: a cold start).
    previous: PreviousSolves,
}

impl DuctMapped {
    pub fn new(grid: &Grid, eng: &DuctEngine) -> Result<Self, ChannelError> {
        let (nx, ny, nz) = (grid.nx, grid.ny, grid.nz);
        let nxc = nx / 2 + 1;
        let (nn, npl) = (ny * nz, (ny - 2) * (nz - 2));
        let crate::mapped::Metric {
            ex,
            exx,
            c2,
            ey,
            half_gap,
        } = crate::mapped::Metric::new(grid);
        let sq = |d: &[f64], n: usize| {
            let mut o = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    o[i * n + j] = (0..n).map(|l| d[i * n + l] * d[l * n + j]).sum();
                }
            }
            o
        };
        let d1 = cheb::diff_matrix(&grid.eta);
        let d2 = sq(&d1, ny);
        let pd1 = cheb::diff_matrix_nodes(&grid.eta[1..ny - 1]);
        let sz = 2.0 / grid.depth;
        let mut dz = cheb::diff_matrix(&grid.zeta);
        dz.iter_mut().for_each(|v| *v *= sz);
        let dzz = sq(&dz, nz);
        let mut pdz = cheb::diff_matrix_nodes(&grid.zeta[1..nz - 1]);
        pdz.iter_mut().for_each(|v| *v *= sz);
        let nv = nxc * nn;
        let np = nxc * npl;
        let len = 3 * nv + np + 1;
        Ok(Self {
            nx,
            ny,
            nz,
            nxc,
            nv,
            np,
            depth: grid.depth,
            ex,
            exx,
            c2,
            ey,
            half_gap,
            d1,
            d2,
            pd1,
            dz,
            dzz,
            pdz,
            wy: cheb::clenshaw_curtis(ny),
            wz: cheb::clenshaw_curtis(nz),
            kx: eng.modes.kx.clone(),
            tmp: vec![C::default(); nv],
            phys: (0..9).map(|_| vec![0.0; nx * nn]).collect(),
            x: vec![C::default(); len],
            b: vec![C::default(); len],
            r: vec![C::default(); len],
            krylov: Fgmres::default(),
            gline: vec![C::default(); npl],
            ms: eng.modes.scratch(),
            previous: PreviousSolves::default(),
        })
    }

    fn len(&self) -> usize {
        3 * self.nv + self.np + 1
    }

    /// Parseval inner product (weight 1 for `m = 0`, 2 for `0 < m < nx/2`, 0 for Nyquist).
    fn dot(&self, a: &[C], b: &[C]) -> f64 {
        let (nn, npl) = (self.ny * self.nz, (self.ny - 2) * (self.nz - 2));
        let mut s = 0.0;
        let seg = |off: usize, line: usize, s: &mut f64| {
            for m in 0..self.nxc - 1 {
                let w = if m == 0 { 1.0 } else { 2.0 };
                let o = off + m * line;
                let mut t = 0.0;
                for j in o..o + line {
                    t += a[j].re * b[j].re + a[j].im * b[j].im;
                }
                *s += w * t;
            }
        };
        for f in 0..3 {
            seg(f * self.nv, nn, &mut s);
        }
        seg(3 * self.nv, npl, &mut s);
        let l = self.len() - 1;
        s + a[l].re * b[l].re + a[l].im * b[l].im
    }

    /// Zeroes the Nyquist lines and the imaginary parts of the mean mode (real fields).
    fn project(&self, v: &mut [C]) {
        let (nn, npl) = (self.ny * self.nz, (self.ny - 2) * (self.nz - 2));
        let mq = self.nxc - 1;
        for f in 0..3 {
            let o = f * self.nv;
            v[o + mq * nn..o + (mq + 1) * nn].fill(C::default());
            v[o..o + nn].iter_mut().for_each(|c| c.im = 0.0);
        }
        let o = 3 * self.nv;
        v[o + mq * npl..o + (mq + 1) * npl].fill(C::default());
        v[o..o + npl].iter_mut().for_each(|c| c.im = 0.0);
    }

    /// `tmp = mult(kx) * (D src)` with `D` along `eta`: `dmat` 0 identity, 1 `d/deta`,
    /// 2 `d^2/deta^2`.
    fn eta_op(&mut self, src: &[C], dmat: u8, mult: impl Fn(f64) -> C) {
        let (ny, nz) = (self.ny, self.nz);
        let nn = ny * nz;
        for m in 0..self.nxc {
            let f = mult(self.kx[m]);
            let line = &src[m * nn..(m + 1) * nn];
            let out = &mut self.tmp[m * nn..(m + 1) * nn];
            match dmat {
                0 => {
                    for (o, v) in out.iter_mut().zip(line) {
                        *o = *v * f;
                    }
                }
                _ => {
                    let d = if dmat == 1 { &self.d1 } else { &self.d2 };
                    for iy in 0..ny {
                        for iz in 0..nz {
                            let mut s = C::default();
                            for j in 0..ny {
                                s += line[j * nz + iz] * d[iy * ny + j];
                            }
                            out[iy * nz + iz] = s * f;
                        }
                    }
                }
            }
        }
    }

    /// `tmp = mult(kx) * src + (Dz^k src)` (`zk` = 1 or 2 selects `d/dz` or `d^2/dz^2`).
    fn z_op(&mut self, src: &[C], zk: u8, mult: impl Fn(f64) -> C) {
        let (ny, nz) = (self.ny, self.nz);
        let nn = ny * nz;
        let d = if zk == 1 { &self.dz } else { &self.dzz };
        for m in 0..self.nxc {
            let f = mult(self.kx[m]);
            let line = &src[m * nn..(m + 1) * nn];
            let out = &mut self.tmp[m * nn..(m + 1) * nn];
            for iy in 0..ny {
                for iz in 0..nz {
                    let mut s = line[iy * nz + iz] * f;
                    for j in 0..nz {
                        s += line[iy * nz + j] * d[iz * nz + j];
                    }
                    out[iy * nz + iz] = s;
                }
            }
        }
    }

    /// Pressure derivative recipe into `tmp` (full-grid layout, zero on wall nodes):
    /// `which` 0: `i kx p`, 1: `dp/deta`, 2: `dp/dz`.
    fn p_op(&mut self, p: &[C], which: u8) {
        let (ny, nz) = (self.ny, self.nz);
        let (py, pz) = (ny - 2, nz - 2);
        let (nn, npl) = (ny * nz, py * pz);
        self.tmp.fill(C::default());
        for m in 0..self.nxc {
            let line = &p[m * npl..(m + 1) * npl];
            let out = &mut self.tmp[m * nn..(m + 1) * nn];
            for jy in 0..py {
                for jz in 0..pz {
                    let v = match which {
                        0 => line[jy * pz + jz] * C::new(0.0, self.kx[m]),
                        1 => (0..py)
                            .map(|j| line[j * pz + jz] * self.pd1[jy * py + j])
                            .sum(),
                        _ => (0..pz)
                            .map(|j| line[jy * pz + j] * self.pdz[jz * pz + j])
                            .sum(),
                    };
                    out[(jy + 1) * nz + jz + 1] = v;
                }
            }
        }
    }

    fn synth(&mut self, eng: &mut DuctEngine, slot: usize) {
        let mut ph = std::mem::take(&mut self.phys[slot]);
        eng.inverse(&self.tmp, &mut ph);
        self.phys[slot] = ph;
    }

    /// `out = A x`.
    fn apply(&mut self, eng: &mut DuctEngine, x: &[C], out: &mut [C]) {
        let (nx, ny, nz) = (self.nx, self.ny, self.nz);
        let (nn, npl) = (ny * nz, (ny - 2) * (nz - 2));
        let nv = self.nv;
        let gl = x[self.len() - 1];
        let (gx, lambda) = (gl.re, gl.im);
        let wall = |iy: usize, iz: usize| iy == 0 || iy == ny - 1 || iz == 0 || iz == nz - 1;
        // Slots: 0..3 momentum rows, 3 continuity, 4 A, 5 B, 6 C, 7 E, 8 value.
        let mut flux = 0.0;
        for c in 0..3 {
            let src = &x[c * nv..(c + 1) * nv];
            self.z_op(src, 2, |k| C::new(-k * k, 0.0));
            self.synth(eng, 4);
            self.eta_op(src, 1, |k| C::new(0.0, k));
            self.synth(eng, 5);
            self.eta_op(src, 2, |_| C::new(1.0, 0.0));
            self.synth(eng, 6);
            self.eta_op(src, 1, |_| C::new(1.0, 0.0));
            self.synth(eng, 7);
            self.eta_op(src, 0, |_| C::new(1.0, 0.0));
            self.synth(eng, 8);
            for ix in 0..nx {
                for iy in 0..ny {
                    let q = ix * ny + iy;
                    let (e, e2, cc, eyy) = (self.ex[q], self.exx[q], self.c2[q], self.ey[ix]);
                    for iz in 0..nz {
                        let k = q * nz + iz;
                        let ph = &mut self.phys;
                        ph[c][k] = if wall(iy, iz) {
                            ph[8][k]
                        } else {
                            -(ph[4][k] + 2.0 * e * ph[5][k] + cc * ph[6][k] + e2 * ph[7][k])
                        };
                        let dv = match c {
                            0 => e * ph[7][k],
                            1 => eyy * ph[7][k],
                            _ => 0.0,
                        };
                        if c == 0 {
                            ph[3][k] = dv;
                        } else {
                            ph[3][k] += dv;
                        }
                    }
                }
            }
            if c == 0 {
                for ix in 0..nx {
                    let mut q = 0.0;
                    for iy in 0..ny {
                        for iz in 0..nz {
                            q += self.wy[iy] * self.wz[iz] * self.phys[8][(ix * ny + iy) * nz + iz];
                        }
                    }
                    flux += self.half_gap[ix] * 0.5 * self.depth * q;
                }
                flux /= nx as f64;
            }
        }
        // Streamwise and spanwise parts of the divergence: i kx u + Dz w (spectral).
        for m in 0..self.nxc {
            let k = self.kx[m];
            for iy in 0..ny {
                for iz in 0..nz {
                    let i = m * nn + iy * nz + iz;
                    let mut s = x[i] * C::new(0.0, k);
                    for j in 0..nz {
                        s += x[2 * nv + m * nn + iy * nz + j] * self.dz[iz * nz + j];
                    }
                    self.tmp[i] = s;
                }
            }
        }
        self.synth(eng, 4);
        for k in 0..self.phys[3].len() {
            self.phys[3][k] += self.phys[4][k];
        }
        // Pressure gradient and the mean gradient at the interior momentum rows.
        let p = &x[3 * nv..3 * nv + self.np];
        self.p_op(p, 0);
        self.synth(eng, 4);
        self.p_op(p, 1);
        self.synth(eng, 5);
        self.p_op(p, 2);
        self.synth(eng, 6);
        for ix in 0..nx {
            for iy in 1..ny - 1 {
                let e = self.ex[ix * ny + iy];
                for iz in 1..nz - 1 {
                    let k = (ix * ny + iy) * nz + iz;
                    let ph = &mut self.phys;
                    ph[0][k] += ph[4][k] + e * ph[5][k] + gx;
                    ph[1][k] += self.ey[ix] * ph[5][k];
                    ph[2][k] += ph[6][k];
                }
            }
        }
        for f in 0..3 {
            eng.forward(&self.phys[f], &mut out[f * nv..(f + 1) * nv]);
        }
        eng.forward(&self.phys[3], &mut self.tmp);
        let op = &mut out[3 * nv..3 * nv + self.np];
        for m in 0..self.nxc {
            for iy in 1..ny - 1 {
                for iz in 1..nz - 1 {
                    op[m * npl + (iy - 1) * (nz - 2) + iz - 1] = self.tmp[m * nn + iy * nz + iz];
                }
            }
        }
        let mut gauge = 0.0;
        for v in op[..npl].iter_mut() {
            v.re += lambda;
        }
        for v in &p[..npl] {
            gauge += v.re;
        }
        let l = self.len() - 1;
        out[l] = C::new(flux, gauge);
        self.project(out);
    }

    /// `out = M^{-1} v` (flat duct mode solves at the mean gap; modes on the rayon pool if
    /// `parallel`, same numbers).
    fn precondition(&mut self, eng: &DuctEngine, v: &[C], out: &mut [C], parallel: bool) {
        let (ny, nz) = (self.ny, self.nz);
        let (nn, npl) = (ny * nz, (ny - 2) * (nz - 2));
        let (nv, np) = (self.nv, self.np);
        let modes = &eng.modes;
        let (ou, rest) = out.split_at_mut(nv);
        let (ov, rest) = rest.split_at_mut(nv);
        let (ow, rest) = rest.split_at_mut(nv);
        let (opp, extra) = rest.split_at_mut(np);
        let nxc = self.nxc;
        let body = |m: usize, (((a, b), c), d): ModeLines<'_>, s: &mut DuctScratch| {
            if m == 0 || m == nxc - 1 {
                return;
            }
            let (o, po) = (m * nn, m * npl);
            modes.solve_mode_interior(
                m,
                [
                    &v[o..o + nn],
                    &v[nv + o..nv + o + nn],
                    &v[2 * nv + o..2 * nv + o + nn],
                ],
                &v[3 * nv + po..3 * nv + po + npl],
                [a, b, c],
                d,
                s,
            );
        };
        if parallel {
            use rayon::prelude::*;
            ou.par_chunks_mut(nn)
                .zip(ov.par_chunks_mut(nn))
                .zip(ow.par_chunks_mut(nn))
                .zip(opp.par_chunks_mut(npl))
                .enumerate()
                .for_each_init(|| modes.scratch(), |s, (m, t)| body(m, t, s));
        } else {
            for (m, t) in ou
                .chunks_mut(nn)
                .zip(ov.chunks_mut(nn))
                .zip(ow.chunks_mut(nn))
                .zip(opp.chunks_mut(npl))
                .enumerate()
            {
                body(m, t, &mut self.ms);
            }
        }
        let l = v.len() - 1;
        self.gline.copy_from_slice(&v[3 * nv..3 * nv + npl]);
        let (gx, lambda) = modes.solve_mean_interior(
            [&v[..nn], &v[nv..nv + nn], &v[2 * nv..2 * nv + nn]],
            &self.gline,
            v[l].re,
            v[l].im,
            [&mut ou[..nn], &mut ov[..nn], &mut ow[..nn]],
            &mut opp[..npl],
            &mut self.ms,
        );
        extra[0] = C::new(gx, lambda);
        self.project(out);
    }

    /// The stored solves of the warm start, oldest first.
    pub fn warm_start(&self) -> Vec<(Vec<C>, Vec<C>)> {
        self.previous.snapshot()
    }

    /// Replaces the stored solves of the warm start (as [`DuctMapped::warm_start`] returned
    /// them from a solver of the same grid).
    pub fn set_warm_start(&mut self, pairs: Vec<(Vec<C>, Vec<C>)>) -> Result<(), ChannelError> {
        self.previous.replace(pairs, self.x.len())
    }

    /// Solves with physical right-hand sides (force at interior nodes, wall velocity at wall
    /// nodes) and flux `q`; writes the physical solution into `field`.
    pub fn solve(
        &mut self,
        eng: &mut DuctEngine,
        rhs: [&[f64]; 3],
        q: f64,
        params: &ChannelSolverParams,
        field: &mut ChannelField,
    ) -> Result<SolveInfo, ChannelError> {
        let nv = self.nv;
        let len = self.len();
        let mut b = std::mem::take(&mut self.b);
        for f in 0..3 {
            eng.forward(rhs[f], &mut b[f * nv..(f + 1) * nv]);
        }
        b[3 * nv..].fill(C::default());
        b[len - 1] = C::new(q, 0.0);
        self.project(&mut b);
        let mut x = std::mem::take(&mut self.x);
        let mut previous = std::mem::take(&mut self.previous);
        previous.guess(|u, v| self.dot(u, v), &b, &mut x);
        let mut r = std::mem::take(&mut self.r);
        let mut kr = std::mem::take(&mut self.krylov);
        let (iters, rel) = kr.solve(
            &mut DuctOp {
                m: self,
                eng,
                parallel: params.parallel,
            },
            &b,
            &mut x,
            &mut r,
            params.tol,
            params.max_iter,
            params.accept_residual,
        );
        self.krylov = kr;
        // Physical solution: velocity, and the interior pressure on every node.
        for f in 0..3 {
            eng.inverse(&x[f * nv..(f + 1) * nv], &mut field.phys[f]);
            field.spec[f].copy_from_slice(&x[f * nv..(f + 1) * nv]);
        }
        let (nn, npl) = (self.ny * self.nz, (self.ny - 2) * (self.nz - 2));
        for m in 0..self.nxc {
            let mut line = std::mem::take(&mut self.tmp);
            eng.modes.interior_pressure_to_grid(
                &x[3 * nv + m * npl..3 * nv + (m + 1) * npl],
                &mut line[m * nn..(m + 1) * nn],
                &mut self.ms,
            );
            self.tmp = line;
        }
        let t = std::mem::take(&mut self.tmp);
        eng.inverse(&t, &mut field.phys[3]);
        self.tmp = t;
        let gx = x[len - 1].re;
        field.gradient = [gx, 0.0];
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
            pressure_gradient: [gx, 0.0],
        })
    }
}

/// The deformed-duct operator with its engine, as FGMRES sees it.
struct DuctOp<'a> {
    m: &'a mut DuctMapped,
    eng: &'a mut DuctEngine,
    parallel: bool,
}

impl Preconditioned for DuctOp<'_> {
    fn apply(&mut self, x: &[C], out: &mut [C]) {
        self.m.apply(self.eng, x, out);
    }
    fn precondition(&mut self, v: &[C], out: &mut [C]) {
        self.m.precondition(self.eng, v, out, self.parallel);
    }
    fn dot(&self, a: &[C], b: &[C]) -> f64 {
        self.m.dot(a, b)
    }
}
