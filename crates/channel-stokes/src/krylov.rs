//! Restarted flexible GMRES with right preconditioning, shared by the deformed-channel and
//! deformed-duct solvers: the operator, the preconditioner and the inner product come from the
//! caller; the Krylov basis lives in a reusable [`Fgmres`] workspace.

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
