//! How many Fourier points in `x` resolve a channel's walls.
//!
//! A global solver on `nx` uniform points in `x` (Nyquist mode dropped) sees each wall only
//! through its trigonometric interpolant on those points. [`wall_interpolation_error`] measures
//! how far that interpolant is from the exact wall (maximum over both walls and over eight
//! points per grid cell); [`resolving_nx`] is the smallest multiple of 16 whose error is within
//! a given fraction of the narrowest gap.

use crate::Channel;
use std::f64::consts::PI;

/// Sample points per grid cell at which the interpolation error is measured.
pub const SAMPLES_PER_CELL: usize = 8;

/// Maximum over both walls of `|y(x) - I_nx y(x)|`, where `I_nx` is the trigonometric
/// interpolant of `y` on the `nx` points `x_i = -L/2 + i L/nx` without its Nyquist mode,
/// measured at [`SAMPLES_PER_CELL`] points per cell. `nx` must be even and at least 2.
pub fn wall_interpolation_error(channel: &Channel, nx: usize) -> f64 {
    let length = channel.length;
    let x0 = -0.5 * length;
    let dx = length / nx as f64;
    let mut err: f64 = 0.0;
    for wall in [&channel.bottom, &channel.top] {
        let y: Vec<f64> = (0..nx).map(|i| wall.eval(x0 + i as f64 * dx)[0]).collect();
        // Coefficients c_m = (1/nx) sum_i y_i exp(-2 pi i m i/nx), m = 0..nx/2 - 1 (real data:
        // the negative modes are conjugates; the Nyquist mode is dropped).
        let half = nx / 2;
        let coef: Vec<(f64, f64)> = (0..half)
            .map(|m| {
                let (mut re, mut im) = (0.0, 0.0);
                for (i, yi) in y.iter().enumerate() {
                    let th = 2.0 * PI * ((m * i) % nx) as f64 / nx as f64;
                    re += yi * th.cos();
                    im -= yi * th.sin();
                }
                (re / nx as f64, im / nx as f64)
            })
            .collect();
        for s in 0..nx * SAMPLES_PER_CELL {
            let t = s as f64 / (nx * SAMPLES_PER_CELL) as f64; // (x - x0)/L
            let mut v = coef[0].0;
            for (m, &(re, im)) in coef.iter().enumerate().skip(1) {
                let th = 2.0 * PI * m as f64 * t;
                v += 2.0 * (re * th.cos() - im * th.sin());
            }
            err = err.max((v - wall.eval(x0 + t * length)[0]).abs());
        }
    }
    err
}

/// Narrowest gap `y_top - y_bot` of the channel over [`SAMPLES_PER_CELL`] `x 4096` points.
pub fn narrowest_gap(channel: &Channel) -> f64 {
    let n = 4096 * SAMPLES_PER_CELL;
    (0..n)
        .map(|i| {
            let x = -0.5 * channel.length + channel.length * i as f64 / n as f64;
            channel.top_at(x)[0] - channel.bottom_at(x)[0]
        })
        .fold(f64::INFINITY, f64::min)
}

/// Smallest `nx`, a multiple of 16 not above `max_nx`, whose wall interpolation error
/// ([`wall_interpolation_error`]) is at most `fraction` times the narrowest gap; `max_nx`
/// (rounded down to a multiple of 16, at least 16) when none is.
pub fn resolving_nx(channel: &Channel, fraction: f64, max_nx: usize) -> usize {
    let target = fraction * narrowest_gap(channel);
    let top = (max_nx / 16).max(1) * 16;
    (16..=top)
        .step_by(16)
        .find(|&nx| wall_interpolation_error(channel, nx) <= target)
        .unwrap_or(top)
}
