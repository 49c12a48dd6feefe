//! Shared test helpers: wall profiles written here (channel-geometry's constriction family is
//! another crate's work; these are the formulas of docs/model.md, Geometry).
#![allow(dead_code)]

use channel_geometry::{Channel, Spanwise, WallProfile};
use std::f64::consts::PI;
use std::sync::Arc;

/// Flat wall `y = c`.
#[derive(Debug)]
pub struct Flat(pub f64);
impl WallProfile for Flat {
    fn eval(&self, _x: f64) -> [f64; 3] {
        [self.0, 0.0, 0.0]
    }
}

/// `y_con(x)` (docs/model.md, Geometry; top wall) or its mirror (`sign = -1`), centred at 0, and
/// flat (`y_w` resp. `-y_w`) outside `|x| < l/2`. For even `d` and `l = L` it is smooth and
/// periodic (`sin^d(pi x/l)` has period `l`).
#[derive(Debug)]
pub struct Constriction {
    /// Constriction length.
    pub l: f64,
    /// Constriction width (gap at `x = 0` for `yb = 0`).
    pub h: f64,
    /// Asymmetry parameter (0 symmetric, 2 flat bottom).
    pub yb: f64,
    /// Exponent (2 sinusoidal, 48 rounded rectangle).
    pub d: i32,
    /// +1 top wall, -1 mirrored bottom wall.
    pub sign: f64,
}
impl WallProfile for Constriction {
    fn eval(&self, x: f64) -> [f64; 3] {
        let (yw, hh) = (2.0, 4.0);
        let amp = (yw + self.yb) * (1.0 - self.h / hh);
        let base = (yw + self.yb) * (self.h / hh) - self.yb;
        if x.abs() > 0.5 * self.l {
            return [self.sign * yw, 0.0, 0.0];
        }
        let t = PI * x / self.l;
        let (s, c) = t.sin_cos();
        let d = self.d as f64;
        let k = PI / self.l;
        // y = base + amp s^d, s = sin(pi x / l): y = base at x = 0, y = y_w at |x| = l/2.
        let sd = s.powi(self.d);
        let y = base + amp * sd;
        let y1 = amp * d * s.powi(self.d - 1) * c * k;
        let y2 = amp * d * k * k * ((d - 1.0) * s.powi(self.d - 2) * c * c - s.powi(self.d));
        [self.sign * y, self.sign * y1, self.sign * y2]
    }
}

/// Flat channel between `yb` and `yt`, periodic in `x` and `z`.
pub fn flat_channel(length: f64, depth: f64, yb: f64, yt: f64) -> Arc<Channel> {
    Arc::new(Channel {
        length,
        depth,
        spanwise: Spanwise::Periodic,
        bottom: Box::new(Flat(yb)),
        top: Box::new(Flat(yt)),
    })
}

/// Force density of a Gaussian blob `exp(-|x - c|^2 / 0.5) * amp` (a capsule-sized load).
pub fn gaussian_blob(c: [f64; 3], amp: [f64; 3]) -> impl Fn([f64; 3]) -> [f64; 3] {
    move |x| {
        let r2 = (x[0] - c[0]).powi(2) + (x[1] - c[1]).powi(2) + (x[2] - c[2]).powi(2);
        let g = (-r2 / 0.5).exp();
        [amp[0] * g, amp[1] * g, amp[2] * g]
    }
}
