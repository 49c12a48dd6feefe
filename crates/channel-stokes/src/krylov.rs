//! Restarted flexible GMRES with right preconditioning, shared by the deformed-channel and
//! deformed-duct solvers: the operator, the preconditioner and the inner product come from the
//! caller; the Krylov basis lives in a reusable [`Fgmres`] workspace.

use crate::ChannelError;
use rayon::prelude::*;
use realfft::num_complex::Complex64;

type C = Complex64;

/// `y += a x` elementwise on the rayon pool (fixed chunks; each element alone: the same bits
/// for any thread count).
fn axpy(y: &mut [C], a: f64, x: &[C]) {
    y.par_chunks_mut(4096)
        .zip(x.par_chunks(4096))
        .for_each(|(y, x)| {
            for (y, x) in y.iter_mut().zip(x) {
                *y += *x * a;
            }
        });
}

/// Krylov restart length.
pub(crate) const RESTART: usize = 40;
/// Iterations over which a residual decrease below 1 % counts as stagnation.
const STALL_WINDOW: usize = 10;

/// What FGMRES needs of a linear system.
pub(crate) trait Preconditioned {
    /// `out = A x`.
    fn apply(&mut self, x: &[C], out: &mut [C]);
    /// `out = M^{-1} v`.
    fn precondition(&mut self, v: &[C], out: &mut [C]);
    /// The inner product of the residual norm.
    fn dot(&self, a: &[C], b: &[C]) -> f64;
}

/// Krylov basis `v` and preconditioned directions `z`, grown on demand and kept between solves.
#[derive(Clone, Debug, Default)]
pub(crate) struct Fgmres {
    v: Vec<Vec<C>>,
    z: Vec<Vec<C>>,
}

impl Fgmres {
    /// Solves `A x = b` from the given `x`; leaves the final residual in `r` and returns
    /// `(iterations, relative residual)`. Stops at `tol`, at `max_iter`, or when the residual
    /// has stagnated (less than 1 % decrease over 10 iterations) at a level not above `accept`.
    #[allow(clippy::too_many_arguments)]
    pub fn solve(
        &mut self,
        op: &mut impl Preconditioned,
        b: &[C],
        x: &mut [C],
        r: &mut [C],
        tol: f64,
        max_iter: usize,
        accept: f64,
    ) -> (usize, f64) {
        let len = b.len();
        let bnorm = op.dot(b, b).sqrt().max(f64::MIN_POSITIVE);
        let restart = max_iter.clamp(1, RESTART);
        while self.v.len() < restart + 1 {
            self.v.push(vec![C::default(); len]);
            self.z.push(vec![C::default(); len]);
        }
        let mut h = vec![0.0; (restart + 1) * restart];
        let (mut cs, mut sn, mut gv) = (
            vec![0.0; restart],
            vec![0.0; restart],
            vec![0.0; restart + 1],
        );
        // Residual estimates of the last iterations, for the stagnation test.
        let mut history: Vec<f64> = Vec::new();
        let stagnated = |hist: &[f64]| {
            let n = hist.len();
            n > STALL_WINDOW && hist[n - 1] > 0.99 * hist[n - 1 - STALL_WINDOW]
        };
        let mut iters = 0;
        let mut rel;
        loop {
            op.apply(x, r);
            for i in 0..len {
                r[i] = b[i] - r[i];
            }
            let beta = op.dot(r, r).sqrt();
            rel = beta / bnorm;
            if rel <= tol || iters >= max_iter || (rel <= accept && stagnated(&history)) {
                break;
            }
            for i in 0..len {
                self.v[0][i] = r[i] / beta;
            }
            gv.fill(0.0);
            gv[0] = beta;
            let mut k = 0;
            while k < restart && iters < max_iter {
                let (vk, mut zk) = (
                    std::mem::take(&mut self.v[k]),
                    std::mem::take(&mut self.z[k]),
                );
                op.precondition(&vk, &mut zk);
                let mut w = std::mem::take(&mut self.v[k + 1]);
                op.apply(&zk, &mut w);
                self.v[k] = vk;
                self.z[k] = zk;
                iters += 1;
                for i in 0..=k {
                    let hij = op.dot(&w, &self.v[i]);
                    h[i * restart + k] = hij;
                    axpy(&mut w, -hij, &self.v[i]);
                }
                let hn = op.dot(&w, &w).sqrt();
                h[(k + 1) * restart + k] = hn;
                if hn > 0.0 {
                    for l in 0..len {
                        w[l] /= hn;
                    }
                }
                self.v[k + 1] = w;
                for i in 0..k {
                    let (a, bb) = (h[i * restart + k], h[(i + 1) * restart + k]);
                    h[i * restart + k] = cs[i] * a + sn[i] * bb;
                    h[(i + 1) * restart + k] = -sn[i] * a + cs[i] * bb;
                }
                let (a, bb) = (h[k * restart + k], h[(k + 1) * restart + k]);
                let d = a.hypot(bb);
                cs[k] = a / d;
                sn[k] = bb / d;
                h[k * restart + k] = d;
                h[(k + 1) * restart + k] = 0.0;
                gv[k + 1] = -sn[k] * gv[k];
                gv[k] *= cs[k];
                k += 1;
                let est = gv[k].abs() / bnorm;
                history.push(est);
                if est <= 0.5 * tol || hn == 0.0 || (est <= accept && stagnated(&history)) {
                    break;
                }
            }
            // Back substitution and update x += Z y.
            let mut y = vec![0.0; k];
            for i in (0..k).rev() {
                let mut s = gv[i];
                for j in i + 1..k {
                    s -= h[i * restart + j] * y[j];
                }
                y[i] = s / h[i * restart + i];
            }
            for (i, yi) in y.iter().enumerate() {
                axpy(x, *yi, &self.z[i]);
            }
        }
        (iters, rel)
    }
}

/// The initial guess of a solve from the last few solves of the same operator: the combination
/// of their solutions whose right-hand sides come closest to the new right-hand side (least
/// squares in the solver's inner product; the projection method for successive right-hand
/// sides, Fischer 1998, Comput. Methods Appl. Mech. Engrg. 163). With `A x_i = b_i`, the guess
/// `sum c_i x_i` leaves the residual `b - sum c_i b_i`: the part of `b` outside the span of the
/// stored right-hand sides. For right-hand sides that vary smoothly (time steps, Runge-Kutta
/// stages) that part falls like the data's change to the power of the number stored, where the
/// previous solution alone leaves the change itself.
#[derive(Clone, Debug, Default)]
pub(crate) struct PreviousSolves {
    /// `(right-hand side, solution)` of converged solves, newest last.
    pairs: std::collections::VecDeque<(Vec<C>, Vec<C>)>,
    /// Orthonormalized right-hand sides and the matching combinations of solutions (scratch).
    q: Vec<Vec<C>>,
    y: Vec<Vec<C>>,
}

/// A stored right-hand side whose part outside the newer ones is below this fraction of its
/// norm is left out of the guess: its coefficient would amplify the solutions' own residuals
/// (`tol`) by up to the inverse fraction.
const DEPENDENT: f64 = 1e-3;

impl PreviousSolves {
    /// Forgets every stored solve (the operator or the preconditioner changed).
    pub fn clear(&mut self) {
        self.pairs.clear();
    }

    /// Writes the guess for `b` into `x` and returns the number of stored solves it combines;
    /// 0 (and `x` zeroed) when none is stored.
    pub fn guess(&mut self, dot: impl Fn(&[C], &[C]) -> f64, b: &[C], x: &mut [C]) -> usize {
        x.fill(C::default());
        let len = b.len();
        let mut used = 0;
        // Modified Gram-Schmidt, newest first: the newest solve is the nearest one.
        for (bi, xi) in self.pairs.iter().rev() {
            if self.q.len() <= used {
                self.q.push(vec![C::default(); len]);
                self.y.push(vec![C::default(); len]);
            }
            let (mut w, mut v) = (
                std::mem::take(&mut self.q[used]),
                std::mem::take(&mut self.y[used]),
            );
            w.copy_from_slice(bi);
            v.copy_from_slice(xi);
            let norm0 = dot(&w, &w).sqrt();
            for j in 0..used {
                let c = dot(&w, &self.q[j]);
                axpy(&mut w, -c, &self.q[j]);
                axpy(&mut v, -c, &self.y[j]);
            }
            let norm = dot(&w, &w).sqrt();
            let keep = norm > DEPENDENT * norm0 && norm > 0.0;
            if keep {
                let s = 1.0 / norm;
                for (w, v) in w.iter_mut().zip(v.iter_mut()) {
                    *w *= s;
                    *v *= s;
                }
            }
            self.q[used] = w;
            self.y[used] = v;
            if keep {
                used += 1;
            }
        }
        for j in 0..used {
            let c = dot(b, &self.q[j]);
            axpy(x, c, &self.y[j]);
        }
        used
    }

    /// After a solve: stores it (keeping the newest `depth`) when warm starts are on and it
    /// converged; forgets every stored solve when warm starts are off.
    pub fn after_solve(
        &mut self,
        warm_start: bool,
        converged: bool,
        depth: usize,
        b: &[C],
        x: &[C],
    ) {
        if !warm_start {
            self.clear();
        } else if converged {
            self.record(depth, b, x);
        }
    }

    /// A copy of the stored `(right-hand side, solution)` pairs, oldest first.
    pub fn snapshot(&self) -> Vec<(Vec<C>, Vec<C>)> {
        self.pairs.iter().cloned().collect()
    }

    /// Replaces the stored solves by `pairs` (oldest first, as [`PreviousSolves::snapshot`]
    /// returned them) after checking that they fit a solver whose vectors have `len` entries
    /// and hold finite numbers; on an error nothing changes.
    pub fn replace(
        &mut self,
        pairs: Vec<(Vec<C>, Vec<C>)>,
        len: usize,
    ) -> Result<(), ChannelError> {
        check_pairs(&pairs, len)?;
        self.pairs = pairs.into();
        Ok(())
    }

    /// Stores a converged solve, keeping the newest `depth`.
    pub fn record(&mut self, depth: usize, b: &[C], x: &[C]) {
        if depth == 0 {
            self.pairs.clear();
            return;
        }
        let (mut bs, mut xs) = if self.pairs.len() >= depth {
            self.pairs.pop_front().unwrap()
        } else {
            (Vec::new(), Vec::new())
        };
        while self.pairs.len() >= depth {
            self.pairs.pop_front();
        }
        bs.clear();
        bs.extend_from_slice(b);
        xs.clear();
        xs.extend_from_slice(x);
        self.pairs.push_back((bs, xs));
    }
}

/// Checks that stored solves fit a solver whose vectors have `len` entries and hold finite
/// numbers.
fn check_pairs(pairs: &[(Vec<C>, Vec<C>)], len: usize) -> Result<(), ChannelError> {
    for (b, x) in pairs {
        for (name, v) in [
            ("warm start right-hand side", b),
            ("warm start solution", x),
        ] {
            if v.len() != len {
                return Err(ChannelError::LengthMismatch {
                    name,
                    expected: len,
                    got: v.len(),
                });
            }
            if let Some(index) = v
                .iter()
                .position(|c| !(c.re.is_finite() && c.im.is_finite()))
            {
                return Err(ChannelError::NonFinite { name, index });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A diagonal operator `A = diag(1 + i)` and the plain real inner product.
    fn apply(x: &[C]) -> Vec<C> {
        x.iter()
            .enumerate()
            .map(|(i, v)| *v * (1.0 + i as f64))
            .collect()
    }
    fn dot(a: &[C], b: &[C]) -> f64 {
        a.iter()
            .zip(b)
            .map(|(a, b)| a.re * b.re + a.im * b.im)
            .sum()
    }
    fn vector(seed: f64, n: usize) -> Vec<C> {
        (0..n)
            .map(|i| C::new((seed * (i + 1) as f64).sin(), (seed + i as f64).cos()))
            .collect()
    }

    #[test]
    fn a_right_hand_side_in_the_span_of_the_stored_ones_is_solved_exactly() {
        let n = 12;
        let mut p = PreviousSolves::default();
        let mut x = vec![C::default(); n];
        assert_eq!(
            p.guess(dot, &vector(0.3, n), &mut x),
            0,
            "nothing stored: cold"
        );
        assert!(x.iter().all(|v| *v == C::default()));
        let (x1, x2, x3) = (vector(0.7, n), vector(1.9, n), vector(2.3, n));
        for xi in [&x1, &x2, &x3] {
            p.record(3, &apply(xi), xi);
        }
        // b = A (0.3 x1 - 2 x2 + 0.5 x3): the guess is that combination of the solutions.
        let want: Vec<C> = (0..n)
            .map(|i| x1[i] * 0.3 - x2[i] * 2.0 + x3[i] * 0.5)
            .collect();
        assert_eq!(p.guess(dot, &apply(&want), &mut x), 3);
        let err = x
            .iter()
            .zip(&want)
            .map(|(a, b)| (a - b).norm())
            .fold(0.0, f64::max);
        assert!(err < 1e-12, "{err:e}");
        // Outside the span the guess's residual is the data's part orthogonal to the span:
        // never larger than the data itself.
        let b = vector(4.1, n);
        p.guess(dot, &b, &mut x);
        let r: Vec<C> = b.iter().zip(apply(&x)).map(|(b, ax)| b - ax).collect();
        assert!(dot(&r, &r) <= dot(&b, &b));
    }

    #[test]
    fn the_newest_solves_are_kept_and_a_repeated_one_counts_once() {
        let n = 8;
        let mut p = PreviousSolves::default();
        let mut x = vec![C::default(); n];
        let x1 = vector(0.7, n);
        p.record(2, &apply(&x1), &x1);
        p.record(2, &apply(&x1), &x1);
        // The repeat lies in the span of the first: left out (1e-3 dependence threshold).
        assert_eq!(p.guess(dot, &apply(&x1), &mut x), 1);
        for s in [1.1, 1.3, 1.7] {
            let xi = vector(s, n);
            p.record(2, &apply(&xi), &xi);
        }
        assert_eq!(p.pairs.len(), 2);
        // Only the last two remain: x1's data is no longer reproduced exactly.
        let b = apply(&x1);
        p.guess(dot, &b, &mut x);
        assert!(x.iter().zip(&x1).any(|(a, b)| (a - b).norm() > 1e-6));
        // Depth 0 keeps nothing.
        p.record(0, &b, &x1);
        assert_eq!(p.guess(dot, &b, &mut x), 0);
    }
}
