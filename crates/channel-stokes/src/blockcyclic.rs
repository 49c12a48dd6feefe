//! Direct solver for a bordered periodic block-tridiagonal matrix: the structure of the
//! finite-difference preconditioner's per-`kz` blocks (module `mapped_fd`).
//!
//! The unknowns come in `nx` columns of `b` (column `i` couples to `i - 1`, `i`, `i + 1`
//! modulo `nx` only), followed by `e` extra unknowns coupled to everything. The first `nx - 1`
//! columns form the chain `T`, a plain block-tridiagonal matrix; the last column and the extras
//! form the border (`s = b + e` unknowns):
//!
//! ```text
//! A = [ T  B ]      T = tridiag(L_i, D_i, U_i),  i = 0 .. nx-2
//!     [ C  G ]
//! ```
//!
//! Block elimination of the chain (no pivoting across columns, partial pivoting inside each
//! column's Schur complement, stored as its explicit inverse):
//!
//! ```text
//! S_0 = D_0,   M_i = L_i S_{i-1}^{-1},   S_i = D_i - M_i U_{i-1}
//! W = T^{-1} B,   Sigma = G - C W   (the border's Schur complement, inverted)
//! ```
//!
//! and a solve is one pass over the stored blocks: forward `z_i = r_i - M_i z_{i-1}`, back
//! `y_i = S_i^{-1} (z_i - U_i y_{i+1})`, then `x_border = Sigma^{-1} (r_border - C y)` and
//! `x_chain = y - W x_border`. Storage: the dense `M_i` and `S_i^{-1}` per column and the
//! dense `W` (`n_chain x s`), about `3 nx b^2` entries, where a general sparse LU of the same
//! matrix needs about 8 (and repacks its panels at every solve); `U_i` (the finite-difference
//! coupling to the next column) and `C` (the border's rows) keep their nonzeros only, by
//! columns, a tenth of a dense block or less. A solve streams every stored entry once, so
//! its cost is the memory traffic of those `3 nx b^2` values; the sparse products add the same
//! terms in the same order as dense ones would, minus the zero terms (the same bits).
//!
//! The factorization is done and stored in `f64` (single-precision blocks were measured and
//! dropped, docs/performance.md), column-major, so that the solve is a sequence of vectorizable
//! column updates applied to two right-hand sides in one pass.
//!
//! No pivoting across columns means a column's Schur complement `S_i` must be invertible: a
//! singular or tiny pivot inside one is reported as [`ChannelError::SingularSystem`].

use crate::ChannelError;
use crate::dense::invert;

/// `(row, column, value)` entries, duplicates summed.
pub(crate) type Entry = (usize, usize, f64);

/// Factors of a bordered periodic block-tridiagonal matrix (module docs).
#[derive(Clone, Debug)]
pub(crate) struct BlockCyclic {
    nx: usize,
    b: usize,
    s: usize,
    /// Per chain column `i`: `M_i` (zero for `i = 0`) and `S_i^{-1}`, each `b x b`
    /// column-major (both mostly full).
    m: Vec<f64>,
    sinv: Vec<f64>,
    /// Per chain column `i`: `U_i` (empty for the last), sparse: the finite-difference coupling
    /// to the next column, about a tenth of the block.
    up: Vec<SparseCols>,
    /// `W = T^{-1} B`, `n_chain x s` column-major.
    w: Vec<f64>,
    /// `C`, `s x n_chain`, sparse: the border rows couple to the two chain ends and, for the
    /// extras, to a few entries per column.
    c: SparseCols,
    /// `Sigma^{-1}`, `s x s` column-major.
    sigma_inv: Vec<f64>,
}

/// Row-major dense products and updates used by the factorization (`f64`).
fn matmul(a: &[f64], b: &[f64], n: usize, k: usize, m: usize, out: &mut [f64]) {
    // out (n x m) = a (n x k) * b (k x m), row-major, i-l-j order (contiguous inner loop).
    out[..n * m].fill(0.0);
    for i in 0..n {
        let oi = &mut out[i * m..(i + 1) * m];
        for l in 0..k {
            let v = a[i * k + l];
            if v != 0.0 {
                for (o, &x) in oi.iter_mut().zip(&b[l * m..(l + 1) * m]) {
                    *o += v * x;
                }
            }
        }
    }
}

/// Row-major `n x m` to column-major `f64`.
fn to_col(a: &[f64], n: usize, m: usize) -> Vec<f64> {
    let mut out: Vec<f64> = vec![0.0; n * m];
    for i in 0..n {
        for j in 0..m {
            out[j * n + i] = a[i * m + j];
        }
    }
    out
}

/// `y (n) += sign A x` for a column-major `n x m` block `a`, two right-hand sides at once
/// (`sign = -1.0` subtracts, bitwise as `y -= A x`: `c (-u) = -(c u)` exactly).
#[inline]
fn gemv2(a: &[f64], n: usize, sign: f64, x: [&[f64]; 2], y0: &mut [f64], y1: &mut [f64]) {
    for (j, col) in a.chunks_exact(n).enumerate() {
        let (u, v) = (sign * x[0][j], sign * x[1][j]);
        if u == 0.0 && v == 0.0 {
            continue;
        }
        for ((p, q), &c) in y0.iter_mut().zip(y1.iter_mut()).zip(col) {
            *p += c * u;
            *q += c * v;
        }
    }
}

/// A matrix stored by columns, the nonzero entries only (compressed sparse columns, rows
/// ascending within a column). Built from a dense block by dropping exact zeros, so that a
/// product with it adds the same terms in the same order as the dense product, minus the
/// `0 x` terms.
#[derive(Clone, Debug, Default)]
struct SparseCols {
    /// Start of column `j`'s entries in `rows` / `vals`; `ncols + 1` offsets.
    start: Vec<u32>,
    rows: Vec<u32>,
    vals: Vec<f64>,
}

impl SparseCols {
    /// From a row-major dense `n x m` matrix.
    fn from_row_major(a: &[f64], n: usize, m: usize) -> Self {
        assert!(n * m <= a.len() && n <= u32::MAX as usize);
        let mut out = Self {
            start: Vec::with_capacity(m + 1),
            ..Self::default()
        };
        out.start.push(0);
        for j in 0..m {
            for i in 0..n {
                let v = a[i * m + j];
                if v != 0.0 {
                    out.rows.push(i as u32);
                    out.vals.push(v);
                }
            }
            let len = u32::try_from(out.vals.len()).expect("sparse block under 2^32 entries");
            out.start.push(len);
        }
        out
    }

    /// Stored entries.
    #[cfg(test)]
    fn nnz(&self) -> usize {
        self.vals.len()
    }

    /// Bytes of the values and indices.
    fn bytes(&self) -> usize {
        8 * self.vals.len() + 4 * (self.rows.len() + self.start.len())
    }

    /// `y += sign A x` for two right-hand sides, as [`gemv2`] on the dense matrix.
    #[inline]
    fn gemv2(&self, sign: f64, x: [&[f64]; 2], y0: &mut [f64], y1: &mut [f64]) {
        for (j, w) in self.start.windows(2).enumerate() {
            let (u, v) = (sign * x[0][j], sign * x[1][j]);
            if u == 0.0 && v == 0.0 {
                continue;
            }
            let (lo, hi) = (w[0] as usize, w[1] as usize);
            for (&r, &c) in self.rows[lo..hi].iter().zip(&self.vals[lo..hi]) {
                let r = r as usize;
                y0[r] += c * u;
                y1[r] += c * v;
            }
        }
    }
}

impl BlockCyclic {
    /// Factors the matrix of order `nx b + e` given by `entries` (every entry must couple
    /// columns at most one apart, modulo `nx`, or involve an extra unknown).
    pub(crate) fn factor(
        nx: usize,
        b: usize,
        e: usize,
        entries: &[Entry],
        what: &'static str,
    ) -> Result<Self, ChannelError> {
        assert!(nx >= 3, "a periodic chain needs at least 3 columns");
        let nc = nx - 1;
        let nch = nc * b;
        let s = b + e;
        let bb = b * b;
        // Dense pieces, row-major f64.
        let mut d = vec![0.0; nc * bb];
        let mut lo = vec![0.0; nc * bb];
        let mut up = vec![0.0; nc * bb];
        let mut bm = vec![0.0; nch * s];
        let mut cm = vec![0.0; s * nch];
        let mut g = vec![0.0; s * s];
        for &(r, c, v) in entries {
            match (r < nch, c < nch) {
                (true, true) => {
                    let (bi, oi) = (r / b, r % b);
                    let (bj, oj) = (c / b, c % b);
                    let at = oi * b + oj;
                    if bj == bi {
                        d[bi * bb + at] += v;
                    } else if bj + 1 == bi {
                        lo[bi * bb + at] += v;
                    } else if bi + 1 == bj {
                        up[bi * bb + at] += v;
                    } else {
                        panic!("{what}: entry ({r}, {c}) couples columns {bi} and {bj}");
                    }
                }
                (true, false) => bm[r * s + (c - nch)] += v,
                (false, true) => cm[(r - nch) * nch + c] += v,
                (false, false) => g[(r - nch) * s + (c - nch)] += v,
            }
        }
        // Chain elimination.
        let mut m = vec![0.0; nc * bb];
        let mut sinv = vec![0.0; nc * bb];
        let mut tmp = vec![0.0; bb];
        for i in 0..nc {
            let mut si = d[i * bb..(i + 1) * bb].to_vec();
            if i > 0 {
                let mi = &mut m[i * bb..(i + 1) * bb];
                let prev = &sinv[(i - 1) * bb..i * bb];
                matmul(&lo[i * bb..(i + 1) * bb], prev, b, b, b, mi);
                matmul(mi, &up[(i - 1) * bb..i * bb], b, b, b, &mut tmp);
                for (x, t) in si.iter_mut().zip(&tmp) {
                    *x -= t;
                }
            }
            let inv = invert(si, b, what)?;
            sinv[i * bb..(i + 1) * bb].copy_from_slice(&inv);
        }
        // W = T^{-1} B, all s columns at once (row-major nch x s).
        let mut w = bm;
        let mut rows = vec![0.0; b * s];
        for i in 1..nc {
            // z_i -= M_i z_{i-1}
            let (head, tail) = w.split_at_mut(i * b * s);
            matmul(
                &m[i * bb..(i + 1) * bb],
                &head[(i - 1) * b * s..],
                b,
                b,
                s,
                &mut rows,
            );
            for (x, t) in tail[..b * s].iter_mut().zip(&rows) {
                *x -= t;
            }
        }
        let mut zi = vec![0.0; b * s];
        for i in (0..nc).rev() {
            zi.copy_from_slice(&w[i * b * s..(i + 1) * b * s]);
            if i + 1 < nc {
                matmul(
                    &up[i * bb..(i + 1) * bb],
                    &w[(i + 1) * b * s..(i + 2) * b * s],
                    b,
                    b,
                    s,
                    &mut rows,
                );
                for (x, t) in zi.iter_mut().zip(&rows) {
                    *x -= t;
                }
            }
            matmul(
                &sinv[i * bb..(i + 1) * bb],
                &zi,
                b,
                b,
                s,
                &mut w[i * b * s..(i + 1) * b * s],
            );
        }
        // Sigma = G - C W.
        let mut cw = vec![0.0; s * s];
        matmul(&cm, &w, s, nch, s, &mut cw);
        for (x, t) in g.iter_mut().zip(&cw) {
            *x -= t;
        }
        // Rows equilibrated before the inversion, Sigma^{-1} = (D Sigma)^{-1} D: the border mixes
        // momentum rows (entries ~ 1/dx^2) with gauge rows (~ 1/ny), and the singularity test of
        // `invert` is relative to the largest entry.
        let dr: Vec<f64> = g
            .chunks_exact(s)
            .map(|row| {
                1.0 / row
                    .iter()
                    .fold(0.0f64, |m, v| m.max(v.abs()))
                    .max(f64::MIN_POSITIVE)
            })
            .collect();
        for (row, d) in g.chunks_exact_mut(s).zip(&dr) {
            row.iter_mut().for_each(|v| *v *= d);
        }
        let mut sigma_inv = invert(g, s, what)?;
        for row in sigma_inv.chunks_exact_mut(s) {
            row.iter_mut().zip(&dr).for_each(|(v, d)| *v *= d);
        }
        let blocks = |a: &[f64]| -> Vec<f64> {
            a.chunks_exact(bb)
                .flat_map(|blk| to_col(blk, b, b))
                .collect()
        };
        Ok(Self {
            nx,
            b,
            s,
            m: blocks(&m),
            sinv: blocks(&sinv),
            up: up
                .chunks_exact(bb)
                .map(|blk| SparseCols::from_row_major(blk, b, b))
                .collect(),
            w: to_col(&w, nch, s),
            c: SparseCols::from_row_major(&cm, s, nch),
            sigma_inv: to_col(&sigma_inv, s, s),
        })
    }

    /// Bytes of the stored factors.
    pub(crate) fn bytes(&self) -> usize {
        let dense = self.m.len() + self.sinv.len() + self.w.len() + self.sigma_inv.len();
        8 * dense + self.up.iter().map(SparseCols::bytes).sum::<usize>() + self.c.bytes()
    }

    /// Order of the matrix.
    pub(crate) fn n(&self) -> usize {
        (self.nx - 1) * self.b + self.s
    }

    /// Solves `A x = r` for two right-hand sides in place (`x0`, `x1`: length [`Self::n`]);
    /// `scratch` holds `2 (b + s)` values.
    pub(crate) fn solve2(&self, x0: &mut [f64], x1: &mut [f64], scratch: &mut Vec<f64>) {
        let (b, s) = (self.b, self.s);
        let nc = self.nx - 1;
        let nch = nc * b;
        let bb = b * b;
        scratch.clear();
        scratch.resize(2 * (b + s), 0.0);
        let (t0, rest) = scratch.split_at_mut(b);
        let (t1, rest) = rest.split_at_mut(b);
        let (u0, u1) = rest.split_at_mut(s);
        // Forward: z_i = r_i - M_i z_{i-1}.
        for i in 1..nc {
            let (h0, r0) = x0.split_at_mut(i * b);
            let (h1, r1) = x1.split_at_mut(i * b);
            gemv2(
                &self.m[i * bb..(i + 1) * bb],
                b,
                -1.0,
                [&h0[(i - 1) * b..], &h1[(i - 1) * b..]],
                &mut r0[..b],
                &mut r1[..b],
            );
        }
        // Back: y_i = S_i^{-1} (z_i - U_i y_{i+1}).
        for i in (0..nc).rev() {
            let (h0, r0) = x0.split_at_mut((i + 1) * b);
            let (h1, r1) = x1.split_at_mut((i + 1) * b);
            let (z0, z1) = (&mut h0[i * b..], &mut h1[i * b..]);
            if i + 1 < nc {
                self.up[i].gemv2(-1.0, [&r0[..b], &r1[..b]], z0, z1);
            }
            t0.fill(0.0);
            t1.fill(0.0);
            gemv2(&self.sinv[i * bb..(i + 1) * bb], b, 1.0, [z0, z1], t0, t1);
            z0.copy_from_slice(t0);
            z1.copy_from_slice(t1);
        }
        // Border: x_b = Sigma^{-1} (r_b - C y).
        {
            let (y0, rb0) = x0.split_at_mut(nch);
            let (y1, rb1) = x1.split_at_mut(nch);
            self.c.gemv2(-1.0, [y0, y1], rb0, rb1);
            u0.fill(0.0);
            u1.fill(0.0);
            gemv2(&self.sigma_inv, s, 1.0, [rb0, rb1], u0, u1);
            rb0.copy_from_slice(u0);
            rb1.copy_from_slice(u1);
            // Chain: x_c = y - W x_b.
            gemv2(&self.w, nch, -1.0, [rb0, rb1], y0, y1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sparse product adds the dense product's nonzero terms in the dense product's order,
    /// so the two agree bit for bit (the solve's results do not depend on the storage).
    #[test]
    fn sparse_columns_multiply_as_the_dense_block() {
        let (n, m) = (9, 7);
        let mut rng = capsule_test_support::Rng(20_261_224);
        let a: Vec<f64> = (0..n * m)
            .map(|_| {
                let v = rng.symmetric();
                if v.abs() < 0.6 { 0.0 } else { v }
            })
            .collect();
        let sp = SparseCols::from_row_major(&a, n, m);
        assert!(sp.nnz() > 0 && sp.nnz() < n * m);
        let mut x: Vec<f64> = (0..m).map(|_| rng.symmetric()).collect();
        x[2] = 0.0;
        let x1: Vec<f64> = (0..m).map(|_| rng.symmetric()).collect();
        let y: Vec<f64> = (0..n).map(|_| rng.symmetric()).collect();
        let (mut d0, mut d1, mut s0, mut s1) = (y.clone(), y.clone(), y.clone(), y.clone());
        gemv2(&to_col(&a, n, m), n, -1.0, [&x, &x1], &mut d0, &mut d1);
        sp.gemv2(-1.0, [&x, &x1], &mut s0, &mut s1);
        for (d, s) in d0.iter().chain(&d1).zip(s0.iter().chain(&s1)) {
            assert_eq!(d.to_bits(), s.to_bits());
        }
        // And the product is the product: against a plain sum. Bound: 7 terms of size <= 1 plus
        // |y| <= 1 round to a few 2.2e-16 each, about 2e-15; 1e-14 leaves 5x, a wrong row index
        // or sign is O(0.1).
        for i in 0..n {
            let want = y[i] - (0..m).map(|j| a[i * m + j] * x[j]).sum::<f64>();
            assert!((s0[i] - want).abs() < 1e-14);
        }
    }

    /// A random bordered periodic block-tridiagonal matrix (diagonally weighted so that the
    /// chain's Schur complements are regular, with pressure-like zero diagonal entries inside
    /// the blocks as in the Stokes blocks), solved against the dense LU of the same matrix.
    #[test]
    fn solves_a_bordered_periodic_block_tridiagonal_system() {
        let (nx, b, e) = (7, 5, 3);
        let n = nx * b + e;
        let mut rng = capsule_test_support::Rng(20_261_218);
        let mut entries = Vec::new();
        let mut dense = vec![0.0; n * n];
        let mut push = |r: usize, c: usize, v: f64, entries: &mut Vec<Entry>| {
            entries.push((r, c, v));
            dense[r * n + c] += v;
        };
        for i in 0..nx {
            for oi in 0..b {
                let r = i * b + oi;
                for di in [nx - 1, 0, 1] {
                    let j = (i + di) % nx;
                    for oj in 0..b {
                        let c = j * b + oj;
                        let mut v = 0.3 * rng.symmetric();
                        if r == c {
                            // One "pressure" unknown per column without a diagonal entry.
                            v = if oi == b - 1 { 0.0 } else { 4.0 + v };
                        }
                        if v != 0.0 {
                            push(r, c, v, &mut entries);
                        }
                    }
                }
                for k in 0..e {
                    push(r, nx * b + k, 0.2 * rng.symmetric(), &mut entries);
                    push(nx * b + k, r, 0.2 * rng.symmetric(), &mut entries);
                }
            }
        }
        for k in 0..e {
            push(
                nx * b + k,
                nx * b + k,
                1.0 + 0.1 * rng.symmetric(),
                &mut entries,
            );
        }
        // A duplicate entry is summed.
        push(3, 4, 0.05, &mut entries);
        let f = BlockCyclic::factor(nx, b, e, &entries, "test").unwrap();
        assert_eq!(f.n(), n);
        let r0: Vec<f64> = (0..n).map(|_| rng.symmetric()).collect();
        let r1: Vec<f64> = (0..n).map(|_| rng.symmetric()).collect();
        let mut x0 = r0.clone();
        let mut x1 = r1.clone();
        f.solve2(&mut x0, &mut x1, &mut Vec::new());
        // Residual of the f64 solution in f64 against the assembled matrix. Bound: a stable
        // elimination leaves n eps = 38 x 2.2e-16 = 8e-15 times |A| |x| / |r|; measured 1.4e-14
        // of |r|, so 1e-12 leaves 70x; a sign slip in the border update (C y added) gives 5.8.
        for (x, r) in [(&x0, &r0), (&x1, &r1)] {
            let mut worst = 0.0f64;
            for i in 0..n {
                let ax: f64 = (0..n).map(|j| dense[i * n + j] * x[j]).sum();
                worst = worst.max((ax - r[i]).abs());
            }
            let scale = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(worst < 1e-12 * scale, "residual {worst:.2e}");
        }
    }
}
