//! Finite-difference preconditioner of the mapped channel operator (module `mapped`): per
//! spanwise wavenumber `kz` a low-order discretization of the SAME mapped Stokes operator, with
//! the same metric coefficients, wall rows, flux rows and mean-pressure gauge, factored once per
//! solver by block elimination along the periodic `x` line (module `blockcyclic`).
//!
//! The wall depends on `x` only, so the `kz` modes of the mapped operator decouple exactly. For
//! each `kz` the preconditioner keeps `eta` spectral (the Gauss-Lobatto differentiation
//! matrices of the operator) and replaces the Fourier derivatives in `x` by second-order
//! differences on a grid staggered in `x`: `v, w, p` and continuity at the nodes `x_i`, `u`
//! and the `x`-momentum rows at the faces `x_i + dx/2` (as in a marker-and-cell grid):
//!
//! ```text
//! x-momentum (face f = i + 1/2):  -lap_h u + (p_{i+1} - p_i)/dx + eta_x D (p_i + p_{i+1})/2 + Gx
//! y-momentum (node i):            -lap_h v + eta_y D p_i
//! z-momentum (node i):            -lap_h w + i kz p_i + Gz
//! continuity (node i, all eta):   (u_f - u_{f-1})/dx + eta_x D (u_f + u_{f-1})/2 + eta_y D v_i + i kz w_i
//! lap_h = delta_xx - kz^2 + 2 eta_x D delta_x + (eta_x^2 + eta_y^2) D^2 + eta_xx D
//! ```
//!
//! (`delta_xx` the three-point second difference, `delta_x` the central difference over `2 dx`,
//! `D` = `d/deta`; metric coefficients at the row's own abscissa, from the exact wall profile.)
//! The staggering keeps pressure and velocity coupled at every `kx`: a collocated central
//! difference has the symbol `sin(kx dx)/dx`, which vanishes near the Nyquist mode, while the
//! one-sided pair here has `2 sin(kx dx/2)/dx`, between `2/pi` and 1 times `kx`, and its
//! composition is the three-point Laplacian. The spectral residual is carried to this grid by an
//! exact Fourier shift (`u` and its rows by `dx/2`) and the correction back by the inverse shift.
//!
//! At `kz = 0` the constant pressure and the mean pressure's `T_{N-1}` line are invisible to
//! every row (as in the spectral operator): the system is bordered by the gauges
//! `sum p = 0`, `T_{N-1}(mean_x p) = 0` and two columns (uniform continuity, `(-1)^j`
//! continuity) that take up the data they cannot reach. For `kz > 0` the real substitution
//! `w = i w~` (z-momentum rows divided by `i`) makes every block real; the real and imaginary
//! parts of the data are its two right-hand sides.

use crate::ChannelError;
use crate::blockcyclic::{BlockCyclic, Entry};
use crate::cheb;
use crate::grid::Grid;
use realfft::num_complex::Complex64;
use rustfft::{Fft, FftPlanner};
use std::sync::Arc;

type C = Complex64;

/// Metric coefficients of the map at one abscissa: `eta_x`, `eta_xx`, `eta_x^2 + eta_y^2` per
/// Gauss-Lobatto node, `eta_y` and `h/2`.
struct ColumnMetric {
    ex: Vec<f64>,
    exx: Vec<f64>,
    c2: Vec<f64>,
    ey: f64,
    half_gap: f64,
}

impl ColumnMetric {
    /// From the walls `b = [y_bot, y_bot', y_bot'']`, `t` (same) at this abscissa (the formulas
    /// of module `mapped`).
    fn new(b: [f64; 3], t: [f64; 3], eta: &[f64]) -> Self {
        let (h, h1, h2) = (t[0] - b[0], t[1] - b[1], t[2] - b[2]);
        let ey = 2.0 / h;
        let ex: Vec<f64> = eta
            .iter()
            .map(|e| -(2.0 * b[1] + (e + 1.0) * h1) / h)
            .collect();
        let exx = eta
            .iter()
            .zip(&ex)
            .map(|(e, etx)| -(2.0 * b[2] + (e + 1.0) * h2 + 2.0 * etx * h1) / h)
            .collect();
        let c2 = ex.iter().map(|etx| etx * etx + ey * ey).collect();
        Self {
            ex,
            exx,
            c2,
            ey,
            half_gap: 0.5 * h,
        }
    }
}

/// The factored per-`kz` blocks and the transfer between the spectral residual and the
/// staggered grid.
#[derive(Clone)]
pub(crate) struct MappedFd {
    nx: usize,
    ny: usize,
    nzc: usize,
    ns: usize,
    /// `exp(i kx dx/2)` per FFT index (0 at the Nyquist index).
    shift: Vec<C>,
    /// Factors of the block of each `q` (`None` for the spanwise Nyquist index, kept zero).
    blocks: Vec<Option<BlockCyclic>>,

    fwd: Arc<dyn Fft<f64>>,
    inv: Arc<dyn Fft<f64>>,
    work: Vec<BlockWork>,
    /// Stored nonzeros of the assembled blocks (before factorization).
    pub nnz: usize,
    /// Wall time of assembly and factorization, seconds.
    pub build_seconds: f64,
}

impl std::fmt::Debug for MappedFd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "MappedFd({} x {} x {} modes, nnz {})",
            self.nx, self.ny, self.nzc, self.nnz
        )
    }
}

/// Extra unknowns and rows of the `kz = 0` block: `Gx`, `Gz`, the two bordering multipliers.
const MEAN_EXTRA: usize = 4;

/// `(-1)^j`.
fn alt(j: usize) -> f64 {
    if j.is_multiple_of(2) { 1.0 } else { -1.0 }
}

impl MappedFd {
    /// Estimated bytes of the factors for `grid`, the budget rule that chooses this
    /// preconditioner (module `mapped`, [`crate::ChannelSolverParams::preconditioner_memory`]):
    /// the block elimination stores three dense `f64` blocks of `(4 ny)^2` per column (`M_i`,
    /// `S_i^{-1}` and the rows of `W`) and the sparse `U_i` and `C` (module `blockcyclic`), taken
    /// as a quarter block more: `26 nx (4 ny)^2` bytes per block. Measured against the stored
    /// bytes (`ChannelSolver::preconditioner_build`): 7 % above them on the draft S4 grid
    /// (docs/performance.md).
    pub fn estimated_bytes(grid: &Grid) -> f64 {
        let nzc = grid.nz / 2 + 1;
        let blocks = if grid.nz > 1 { nzc - 1 } else { 1 };
        let nb = (4 * grid.ny) as f64;
        26.0 * blocks as f64 * grid.nx as f64 * nb * nb
    }

    /// Bytes of the stored factors (the dense blocks and the sparse ones with their indices).
    pub fn factor_bytes(&self) -> f64 {
        self.blocks
            .iter()
            .flatten()
            .map(BlockCyclic::bytes)
            .sum::<usize>() as f64
    }

    /// Assembles and factors the blocks of every `kz` of `grid` (a `z`-periodic channel).
    pub fn new(grid: &Grid, kx: &[f64], kz: &[f64]) -> Result<Self, ChannelError> {
        let start = std::time::Instant::now();
        let (nx, ny, nz) = (grid.nx, grid.ny, grid.nz);
        let nzc = nz / 2 + 1;
        let dx = grid.dx();
        let d1 = cheb::diff_matrix(&grid.eta);
        let mut d2 = vec![0.0; ny * ny];
        for i in 0..ny {
            for j in 0..ny {
                d2[i * ny + j] = (0..ny).map(|l| d1[i * ny + l] * d1[l * ny + j]).sum();
            }
        }
        let nodes: Vec<ColumnMetric> = (0..nx)
            .map(|i| ColumnMetric::new(grid.bottom[i], grid.top[i], &grid.eta))
            .collect();
        let faces: Vec<ColumnMetric> = (0..nx)
            .map(|i| {
                let x = grid.x0 + (i as f64 + 0.5) * dx;
                ColumnMetric::new(grid.channel.bottom_at(x), grid.channel.top_at(x), &grid.eta)
            })
            .collect();
        let wcc = cheb::clenshaw_curtis(ny);
        let geo = Geometry {
            nx,
            ny,
            dx,
            d1: &d1,
            d2: &d2,
            nodes: &nodes,
            faces: &faces,
            wcc: &wcc,
            length: grid.length,
            depth: grid.depth,
        };
        // The blocks are independent: factored in parallel (each one's arithmetic is fixed).
        use rayon::prelude::*;
        let built: Vec<Result<Option<(usize, BlockCyclic)>, ChannelError>> = kz
            .par_iter()
            .enumerate()
            .map(|(q, &k)| {
                if nz > 1 && q == nzc - 1 {
                    return Ok(None);
                }
                let entries = geo.assemble(q == 0, k);
                let extra = if q == 0 { MEAN_EXTRA } else { 0 };
                let f = BlockCyclic::factor(nx, 4 * ny, extra, &entries, "finite-difference block")
                    .map_err(|e| ChannelError::Preconditioner {
                        block: q,
                        reason: format!("block elimination: {e}"),
                    })?;
                Ok(Some((entries.len(), f)))
            })
            .collect();
        let mut blocks = Vec::with_capacity(nzc);
        let mut nnz = 0;
        for b in built {
            blocks.push(b?.map(|(n, f)| {
                nnz += n;
                f
            }));
        }
        let shift = (0..nx)
            .map(|m| {
                if m == nx / 2 {
                    C::default()
                } else {
                    C::from_polar(1.0, 0.5 * kx[m] * dx)
                }
            })
            .collect();
        let mut planner = FftPlanner::new();
        let fwd = planner.plan_fft_forward(nx);
        let inv = planner.plan_fft_inverse(nx);
        let scr = fwd
            .get_inplace_scratch_len()
            .max(inv.get_inplace_scratch_len());
        Ok(Self {
            nx,
            ny,
            nzc,
            ns: nx * nzc * ny,
            shift,
            blocks,
            fwd,
            inv,
            work: (0..nzc)
                .map(|_| BlockWork {
                    rhs: [
                        vec![0.0; 4 * nx * ny + MEAN_EXTRA],
                        vec![0.0; 4 * nx * ny + MEAN_EXTRA],
                    ],
                    scratch: Vec::new(),
                    line: vec![C::default(); nx],
                    fscr: vec![C::default(); scr],
                    out: vec![C::default(); 4 * nx * ny + 1],
                })
                .collect(),
            nnz,
            build_seconds: start.elapsed().as_secs_f64(),
        })
    }

    /// `out = B^{-1} v` per `kz` (spectral in, spectral out; the slack and Nyquist handling is
    /// the caller's). `v` and `out` have the layout of the mapped operator's unknowns. With
    /// `parallel` the blocks run on the rayon pool (each block's arithmetic is the same, so
    /// are the numbers).
    pub fn solve(&mut self, v: &[C], out: &mut [C], parallel: bool) {
        let (nx, ny, nzc, ns) = (self.nx, self.ny, self.nzc, self.ns);
        let plan = Plan {
            nx,
            ny,
            nzc,
            ns,
            shift: &self.shift,
            fwd: &*self.fwd,
            inv: &*self.inv,
        };
        let run = |(q, (lu, w)): (usize, BlockPair<'_>)| {
            plan.block(q, lu.as_ref(), v, w);
        };
        if parallel {
            use rayon::prelude::*;
            self.blocks
                .par_iter()
                .zip(self.work.par_iter_mut())
                .enumerate()
                .for_each(run);
        } else {
            self.blocks
                .iter()
                .zip(self.work.iter_mut())
                .enumerate()
                .for_each(run);
        }
        for (q, w) in self.work.iter().enumerate() {
            for f in 0..4 {
                for m in 0..nx {
                    let o = f * ns + (m * nzc + q) * ny;
                    let l = (f * nx + m) * ny;
                    out[o..o + ny].copy_from_slice(&w.out[l..l + ny]);
                }
            }
        }
        out[4 * ns] = self.work[0].out[4 * nx * ny];
    }
}

/// A block's factor and its scratch, as the block loop yields them.
type BlockPair<'a> = (&'a Option<BlockCyclic>, &'a mut BlockWork);

/// Scratch of one block solve; `out` holds its spectral lines `(f, m, j)` and, for `kz = 0`,
/// `(Gx, Gz)` last.
#[derive(Clone)]
struct BlockWork {
    /// The two real right-hand sides (real and imaginary parts), solved in place.
    rhs: [Vec<f64>; 2],
    scratch: Vec<f64>,
    line: Vec<C>,
    fscr: Vec<C>,
    out: Vec<C>,
}

/// The shared, read-only part of a block solve.
struct Plan<'a> {
    nx: usize,
    ny: usize,
    nzc: usize,
    ns: usize,
    shift: &'a [C],
    fwd: &'a dyn Fft<f64>,
    inv: &'a dyn Fft<f64>,
}

impl Plan<'_> {
    /// Block `q` of `B^{-1} v` into `w.out` (zero for a block without factor).
    fn block(&self, q: usize, lu: Option<&BlockCyclic>, v: &[C], w: &mut BlockWork) {
        let (nx, ny, nzc, ns) = (self.nx, self.ny, self.nzc, self.ns);
        let nb = 4 * nx * ny;
        let Some(lu) = lu else {
            w.out.fill(C::default());
            return;
        };
        let n = if q == 0 { nb + MEAN_EXTRA } else { nb };
        debug_assert_eq!(lu.n(), n);
        let [r0, r1] = &mut w.rhs;
        let (r0, r1) = (&mut r0[..n], &mut r1[..n]);
        // Spectral lines to the staggered grid (unnormalized inverse DFT in x).
        for f in 0..4 {
            for j in 0..ny {
                for m in 0..nx {
                    let c = v[f * ns + (m * nzc + q) * ny + j];
                    w.line[m] = if f == 0 { c * self.shift[m] } else { c };
                }
                self.inv.process_with_scratch(&mut w.line, &mut w.fscr);
                for i in 0..nx {
                    let mut c = w.line[i];
                    if f == 2 && q > 0 {
                        // z-momentum and w-wall rows divided by i.
                        c = C::new(c.im, -c.re);
                    }
                    let k = idx(ny, f, i, j);
                    r0[k] = c.re;
                    r1[k] = c.im;
                }
            }
        }
        if q == 0 {
            let g = v[4 * ns];
            for (e, val) in [g.re, g.im, 0.0, 0.0].into_iter().enumerate() {
                r0[nb + e] = val;
                r1[nb + e] = 0.0;
            }
        }
        lu.solve2(r0, r1, &mut w.scratch);
        let (r0, r1) = (&w.rhs[0], &w.rhs[1]);
        let norm = 1.0 / nx as f64;
        for f in 0..4 {
            for j in 0..ny {
                for i in 0..nx {
                    let k = idx(ny, f, i, j);
                    let mut c = C::new(r0[k], r1[k]);
                    if f == 2 && q > 0 {
                        // w = i w~.
                        c = C::new(-c.im, c.re);
                    }
                    w.line[i] = c;
                }
                self.fwd.process_with_scratch(&mut w.line, &mut w.fscr);
                for m in 0..nx {
                    let c = w.line[m] * norm;
                    w.out[(f * nx + m) * ny + j] =
                        if f == 0 { c * self.shift[m].conj() } else { c };
                }
            }
        }
        if q == 0 {
            w.out[nb] = C::new(r0[nb], r0[nb + 1]);
        }
    }
}

/// Unknown (and row) index of field `f` at abscissa `i` (face for `u`), node `j`.
fn idx(ny: usize, f: usize, i: usize, j: usize) -> usize {
    (i * 4 + f) * ny + j
}

/// What assembly needs of the grid.
struct Geometry<'a> {
    nx: usize,
    ny: usize,
    dx: f64,
    d1: &'a [f64],
    d2: &'a [f64],
    nodes: &'a [ColumnMetric],
    faces: &'a [ColumnMetric],
    wcc: &'a [f64],
    length: f64,
    depth: f64,
}

impl Geometry<'_> {
    /// Triplets of the block at spanwise wavenumber `kz` (`mean`: the `kz = 0` block with its
    /// pressure gradient, flux rows and bordering), duplicates merged.
    fn assemble(&self, mean: bool, kz: f64) -> Vec<Entry> {
        let (nx, ny, dx) = (self.nx, self.ny, self.dx);
        let nb = 4 * nx * ny;
        let mut e: Vec<(usize, usize, f64)> = Vec::new();
        let (d1, d2) = (self.d1, self.d2);
        let up = |i: usize| (i + 1) % nx;
        let dn = |i: usize| (i + nx - 1) % nx;
        // -lap_h of field f at abscissa i with metric m, row r = idx(f, i, j).
        let lap =
            |e: &mut Vec<(usize, usize, f64)>, f: usize, i: usize, j: usize, m: &ColumnMetric| {
                let r = idx(ny, f, i, j);
                let idx2 = 1.0 / (dx * dx);
                e.push((r, idx(ny, f, up(i), j), -idx2));
                e.push((r, idx(ny, f, dn(i), j), -idx2));
                e.push((r, idx(ny, f, i, j), 2.0 * idx2 + kz * kz));
                for l in 0..ny {
                    let cross = -2.0 * m.ex[j] * d1[j * ny + l] / (2.0 * dx);
                    e.push((r, idx(ny, f, up(i), l), cross));
                    e.push((r, idx(ny, f, dn(i), l), -cross));
                    e.push((
                        r,
                        idx(ny, f, i, l),
                        -m.c2[j] * d2[j * ny + l] - m.exx[j] * d1[j * ny + l],
                    ));
                }
            };
        for i in 0..nx {
            let (mf, mn) = (&self.faces[i], &self.nodes[i]);
            for j in 0..ny {
                let wall = j == 0 || j == ny - 1;
                // x-momentum at the face i + 1/2 (u-wall rows at the walls).
                let r = idx(ny, 0, i, j);
                if wall {
                    e.push((r, r, 1.0));
                } else {
                    lap(&mut e, 0, i, j, mf);
                    e.push((r, idx(ny, 3, up(i), j), 1.0 / dx));
                    e.push((r, idx(ny, 3, i, j), -1.0 / dx));
                    for l in 0..ny {
                        let a = 0.5 * mf.ex[j] * d1[j * ny + l];
                        e.push((r, idx(ny, 3, i, l), a));
                        e.push((r, idx(ny, 3, up(i), l), a));
                    }
                    if mean {
                        e.push((r, nb, 1.0));
                    }
                }
                // y-momentum at the node i.
                let r = idx(ny, 1, i, j);
                if wall {
                    e.push((r, r, 1.0));
                } else {
                    lap(&mut e, 1, i, j, mn);
                    for l in 0..ny {
                        e.push((r, idx(ny, 3, i, l), mn.ey * d1[j * ny + l]));
                    }
                }
                // z-momentum at the node i (divided by i for kz > 0, w = i w~).
                let r = idx(ny, 2, i, j);
                if wall {
                    e.push((r, r, 1.0));
                } else {
                    lap(&mut e, 2, i, j, mn);
                    if mean {
                        e.push((r, nb + 1, 1.0));
                    } else {
                        e.push((r, idx(ny, 3, i, j), kz));
                    }
                }
                // Continuity at the node i (faces i - 1/2 = dn(i) and i + 1/2 = i).
                let r = idx(ny, 3, i, j);
                e.push((r, idx(ny, 0, i, j), 1.0 / dx));
                e.push((r, idx(ny, 0, dn(i), j), -1.0 / dx));
                for l in 0..ny {
                    let a = 0.5 * mn.ex[j] * d1[j * ny + l];
                    e.push((r, idx(ny, 0, i, l), a));
                    e.push((r, idx(ny, 0, dn(i), l), a));
                    e.push((r, idx(ny, 1, i, l), mn.ey * d1[j * ny + l]));
                }
                if mean {
                    e.push((r, nb + 2, 1.0));
                    e.push((r, nb + 3, alt(j)));
                } else {
                    // i kz w = -kz w~.
                    e.push((r, idx(ny, 2, i, j), -kz));
                }
            }
        }
        if mean {
            // Fluxes Qx = D mean_x int u dy, Qz = L mean_x int w dy; gauges of the mean pressure:
            // its sum and the T_{N-1} coefficient of its x-mean.
            let norm = 1.0 / nx as f64;
            for i in 0..nx {
                for j in 0..ny {
                    e.push((
                        nb,
                        idx(ny, 0, i, j),
                        self.depth * norm * self.faces[i].half_gap * self.wcc[j],
                    ));
                    e.push((
                        nb + 1,
                        idx(ny, 2, i, j),
                        self.length * norm * self.nodes[i].half_gap * self.wcc[j],
                    ));
                    e.push((nb + 2, idx(ny, 3, i, j), norm / ny as f64));
                    let d = if j == 0 || j == ny - 1 { 0.5 } else { 1.0 };
                    e.push((
                        nb + 3,
                        idx(ny, 3, i, j),
                        norm * alt(j) * d / (ny - 1) as f64,
                    ));
                }
            }
        }
        // Merge duplicates (sorted by column, then row).
        e.sort_by_key(|a| (a.1, a.0));
        let mut merged: Vec<Entry> = Vec::with_capacity(e.len());
        for (r, c, v) in e {
            match merged.last_mut() {
                Some(t) if t.0 == r && t.1 == c => t.2 += v,
                _ => merged.push((r, c, v)),
            }
        }
        merged.retain(|t| t.2 != 0.0);
        merged
    }
}
