//! Error functions for `x >= 0` (the kernels' `s = alpha r >= 0`).
//!
//! Every kernel goes through here. The local kernel needs `erfc(s)` and `exp(-s^2)` together for
//! `s >= 0.5` (below, it uses its own series), so [`erfc_and_gaussian`] computes the Gaussian
//! once and multiplies it by the scaled function `erfcx(s) = exp(s^2) erfc(s)`, a smooth,
//! slowly varying function evaluated from a table of polynomials:
//!
//! - on `[0.5, 8)`, 15 intervals of width 0.5, a degree-12 polynomial each in the interval's
//!   local variable in `[-1, 1]` (Chebyshev interpolants converted to monomials);
//! - on `[8, inf)`, `x sqrt(pi) erfcx(x)` as a degree-12 polynomial in `u = (8/x)^2`.
//!
//! The coefficients come from `tools/erfcx_fit.py` (50-digit values from mpmath); its measured
//! worst relative error of the `f64` evaluation (Estrin's scheme, `estrin13`) is 5.1e-16 (the
//! table's header). The product with `exp(-x^2)` carries the Gaussian's own rounding, `x^2`
//! ulps (the rounded `x * x` in the exponent), the same the kernel's Gaussian term has. This
//! replaced `libm::erfc`, whose software exponential was 19 % of the README default run's
//! samples (docs/performance.md); `libm` stays the reference in the tests and the fallback
//! below 0.5.

#[rustfmt::skip]
mod table {
    include!("erfcx_table.rs");
}
use table::{ERFCX_INV_H, ERFCX_PIECES, ERFCX_TAIL, ERFCX_X0, ERFCX_X1};

/// `1 / sqrt(pi)` (half of std's `2 / sqrt(pi)`: exact).
const FRAC_1_SQRT_PI: f64 = 0.5 * std::f64::consts::FRAC_2_SQRT_PI;

/// `sum_k c_k s^k` for 13 coefficients by Estrin's scheme: pairs, then pairs of pairs, so the
/// dependency chain is 4 multiply-adds deep instead of Horner's 12 (the table evaluation is
/// latency-bound otherwise).
#[inline(always)]
fn estrin13(c: &[f64; 13], s: f64) -> f64 {
    let s2 = s * s;
    let s4 = s2 * s2;
    let s8 = s4 * s4;
    let q0 = (c[0] + c[1] * s) + (c[2] + c[3] * s) * s2;
    let q1 = (c[4] + c[5] * s) + (c[6] + c[7] * s) * s2;
    let q2 = (c[8] + c[9] * s) + (c[10] + c[11] * s) * s2;
    (q0 + q1 * s4) + (q2 + c[12] * s4) * s8
}

/// `exp(x^2) erfc(x)` for `x >= 0.5` (relative error at most 5.1e-16, the table's header).
#[inline(always)]
fn erfcx_table(x: f64) -> f64 {
    debug_assert!(x >= ERFCX_X0);
    if x < ERFCX_X1 {
        let y = (x - ERFCX_X0) * ERFCX_INV_H;
        let p = y as usize;
        estrin13(&ERFCX_PIECES[p], 2.0 * (y - p as f64) - 1.0)
    } else {
        let v = ERFCX_X1 / x;
        estrin13(&ERFCX_TAIL, 2.0 * v * v - 1.0) * FRAC_1_SQRT_PI / x
    }
}

/// `(erfc(x), exp(-x^2))` for `x >= 0`.
#[inline]
pub(crate) fn erfc_and_gaussian(x: f64) -> (f64, f64) {
    debug_assert!(x >= 0.0);
    let gauss = (-x * x).exp();
    if x < ERFCX_X0 {
        return (libm::erfc(x), gauss);
    }
    (gauss * erfcx_table(x), gauss)
}

/// `erfc(x)` for `x >= 0` (to about 1 ulp; the kernels' parameter choices, not a hot path).
#[inline]
pub(crate) fn erfc(x: f64) -> f64 {
    debug_assert!(x >= 0.0);
    libm::erfc(x)
}

/// `erf(x)` for `x >= 0` (to about 1 ulp); the kernels use `1 - erfc`, so only tests need it.
#[cfg(test)]
#[inline]
pub(crate) fn erf(x: f64) -> f64 {
    debug_assert!(x >= 0.0);
    libm::erf(x)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The table against `libm::erfc` (an independent implementation, about 1 ulp) over the
    /// whole range the kernels reach (`s^2 <= 700`; beyond, `exp(-x^2)` is subnormal), at
    /// points that are not the fit's nodes: relative error within the Gaussian's `x^2` ulps
    /// plus a few.
    #[test]
    fn table_matches_libm_erfc() {
        let mut worst = 0.0f64;
        let mut x = 0.5;
        while x * x <= 700.0 {
            let (ec, g) = erfc_and_gaussian(x);
            let r = libm::erfc(x);
            assert!(r > 0.0);
            let rel = (ec - r).abs() / r;
            let allowed = (6.0 + 2.0 * x * x) * f64::EPSILON;
            assert!(
                rel <= allowed,
                "x = {x}: {ec} vs {r} ({rel:.2e} > {allowed:.2e})"
            );
            assert_eq!(g, (-x * x).exp());
            worst = worst.max(rel / (1.0 + x * x));
            x += 0.000_731_3;
        }
        // Away from the Gaussian's x^2 ulps the table's own 5.1e-16 (2.3 eps) plus libm's ulp.
        assert!(worst < 4.0 * f64::EPSILON, "{worst:.2e}");
        // Piece boundaries and the switch to the tail, from both sides.
        for k in 1..=15 {
            let b = 0.5 + 0.5 * k as f64;
            for x in [b.next_down(), b, b.next_up()] {
                let rel = (erfc_and_gaussian(x).0 - libm::erfc(x)).abs() / libm::erfc(x);
                assert!(
                    rel < (6.0 + 2.0 * x * x) * f64::EPSILON,
                    "x = {x}: {rel:.2e}"
                );
            }
        }
    }

    /// `erfcx` itself, where `erfc` underflows: the asymptotic series
    /// `erfcx(x) = (1 - u + 3u^2 - 15u^3 + 105u^4 - 945u^5) / (x sqrt(pi))`, `u = 1/(2x^2)`
    /// (error below the next term, `10395 u^6`: 3e-16 relative at `x = 30`). Bound: that 3e-16
    /// plus the table's 5.1e-16 is 3.7 eps, so 4 eps.
    #[test]
    fn tail_follows_the_asymptotic_series() {
        for x in [30.0, 50.0, 1e3, 1e6, 1e9] {
            let u = 1.0 / (2.0 * x * x);
            let series = (1.0 + u * (-1.0 + u * (3.0 + u * (-15.0 + u * (105.0 - 945.0 * u)))))
                * FRAC_1_SQRT_PI
                / x;
            let rel = (erfcx_table(x) - series).abs() / series;
            assert!(rel < 4.0 * f64::EPSILON, "x = {x}: {rel:.2e}");
        }
    }
}
