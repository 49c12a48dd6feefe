//! Wall profiles: flat, the `sin^d` constrictions (docs/model.md, Geometry), the rounded step
//! ([`StepWall`]) and tabulated walls interpolated by a periodic cubic spline.
//!
//! Constriction (centred at `x = 0`, `|x| < l/2`, period `L`, `y_w = H/2`, `r = h/H`,
//! `s(x) = |sin(pi x / l)|^d`):
//!
//! ```text
//! top:    y_top(x) =   (y_w + yb) (r + (1 - r) s(x)) - yb
//! bottom: y_bot(x) = -((y_w - yb) (r + (1 - r) s(x)) + yb)
//! ```
//!
//! The top wall is the formula of the paper verbatim; the bottom wall is its mirror image with
//! `yb -> -yb`, which gives `-y_con` for `yb = 0` and the flat wall `-y_w` for `yb = y_w`, and a
//! gap `y_top - y_bot = h + (H - h) s(x)` independent of `yb`. Outside the constriction both walls
//! are flat at `+-y_w`. The profile is `C^1` at `|x| = l/2` (`s' = 0` there) but its second
//! derivative jumps from `-d (pi/l)^2 (y_w +- yb)(1 - r)` to 0 (see docs/method.md).

use crate::{GeometryError, WallProfile};

/// Wrap `x` into `[-period/2, period/2)`.
#[inline]
pub(crate) fn wrap(x: f64, period: f64) -> f64 {
    let w = x - period * (x / period + 0.5).floor();
    // `floor` can round a value just below `period/2` onto it; keep the half-open interval.
    if w >= 0.5 * period { w - period } else { w }
}

/// A flat wall `y = y0`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlatWall {
    /// Height of the wall.
    pub y: f64,
}

impl WallProfile for FlatWall {
    fn eval(&self, _x: f64) -> [f64; 3] {
        [self.y, 0.0, 0.0]
    }
}

/// Which wall of a constriction a [`ConstrictionWall`] describes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum WallSide {
    /// The bottom wall `y = y_bot(x)`.
    Bottom,
    /// The top wall `y = y_top(x)`.
    Top,
}

/// One wall of the constriction family (see the module docs for the formula).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ConstrictionWall {
    period: f64,
    half_len: f64,
    k: f64,
    d: f64,
    ratio: f64,
    coef: f64,
    offset: f64,
    sign: f64,
    int_d: Option<i32>,
}

impl ConstrictionWall {
    /// The wall `side` of a constriction of length `l`, gap `h` and exponent `d` in a channel of
    /// height `H = height` and period `L = period`, with offset `yb`. Parameters are validated by
    /// [`crate::ConstrictionParams::validate`]; this constructor assumes valid input.
    pub fn new(side: WallSide, period: f64, height: f64, l: f64, h: f64, yb: f64, d: f64) -> Self {
        let yw = 0.5 * height;
        let (coef, offset, sign) = match side {
            WallSide::Top => (yw + yb, -yb, 1.0),
            WallSide::Bottom => (yw - yb, yb, -1.0),
        };
        Self {
            period,
            half_len: 0.5 * l,
            k: std::f64::consts::PI / l,
            d,
            ratio: h / height,
            coef,
            offset,
            sign,
            int_d: (d.fract() == 0.0 && (1.0..=256.0).contains(&d)).then_some(d as i32),
        }
    }

    /// `[s, s', s'']` with `s = |sin(k x)|^d` for `|x| < l/2`.
    fn shape(&self, x: f64) -> [f64; 3] {
        let (sn, cs) = (self.k * x).sin_cos();
        let a = sn.abs();
        let d = self.d;
        // |s|^(d-2), |s|^(d-1), |s|^d; integer exponents (d = 2, 48) by repeated products.
        let (q2, q1, p) = if let Some(n) = self.int_d {
            let q2 = if n >= 2 { a.powi(n - 2) } else { f64::INFINITY };
            let q1 = a.powi(n - 1);
            (q2, q1, q1 * a)
        } else {
            (a.powf(d - 2.0), a.powf(d - 1.0), a.powf(d))
        };
        let p1 = if a == 0.0 && d == 1.0 {
            // |sin|: a kink at x = 0; return the mean of the one-sided slopes.
            0.0
        } else {
            d * q1 * sn.signum() * cs * self.k
        };
        // d(d-1)|s|^(d-2) c^2: zero for d = 1 (a delta function at the kink is dropped).
        let t1 = if d == 1.0 {
            0.0
        } else {
            d * (d - 1.0) * q2 * cs * cs
        };
        let p2 = self.k * self.k * (t1 - d * p);
        [p, p1, p2]
    }
}

impl WallProfile for ConstrictionWall {
    fn eval(&self, x: f64) -> [f64; 3] {
        let xw = wrap(x, self.period);
        let c = self.sign * self.coef;
        if xw.abs() >= self.half_len {
            return [c + self.sign * self.offset, 0.0, 0.0];
        }
        let [s, s1, s2] = self.shape(xw);
        let amp = c * (1.0 - self.ratio);
        [
            c * self.ratio + amp * s + self.sign * self.offset,
            amp * s1,
            amp * s2,
        ]
    }
}

/// One wall of a step constriction whose corners are rounded by circular arcs of radius `r`
/// (the rounded step of docs/model.md, Geometry).
///
/// The wall is flat at its straight-part height `y_w` for `|x| >= l/2 + s` and at its throat
/// height `y_t` for `|x| <= l/2 - s`; in between two arcs of radius `r` meet tangentially at the
/// inflection point `|x| = l/2`, `y = (y_w + y_t)/2`. With the drop `Delta = |y_w - y_t|`, each
/// arc turns by `theta` with `cos theta = 1 - Delta / (2 r)`, and `s = r sin theta`. With
/// `u = |x| - l/2` and `sigma = sign(y_w - y_t)` (the top wall comes down, the bottom wall up):
///
/// ```text
/// -s <= u <= 0:  y = y_t + sigma (r - sqrt(r^2 - (u + s)^2))
///  0 <= u <= s:  y = y_w - sigma (r - sqrt(r^2 - (u - s)^2))
/// ```
///
/// The profile is `C^1` (slope `tan theta` at the inflection); its curvature jumps between 0 and
/// `1/r` at `|u| = s` and changes sign at `u = 0`. Throat heights are those of the `sin^d`
/// family (gap `h` for any `yb`). Requires `Delta <= 2 r` (`theta <= 90 deg`); the scene limits
/// `theta` further (see [`crate::StepParams::validate`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepWall {
    period: f64,
    half_len: f64,
    radius: f64,
    half_width: f64,
    outer: f64,
    throat: f64,
}

impl StepWall {
    /// The wall `side` of a step of length `l` (between the inflection points), gap `h`, corner
    /// radius `r`, offset `yb`, in a channel of height `H` and period `L`. Assumes parameters
    /// checked by [`crate::StepParams::validate`].
    pub fn new(side: WallSide, period: f64, height: f64, l: f64, h: f64, yb: f64, r: f64) -> Self {
        // The throat and straight-part heights of the sin^d wall of the same l, h, yb.
        let c = ConstrictionWall::new(side, period, height, l, h, yb, 2.0);
        let throat = c.eval(0.0)[0];
        let outer = c.eval(0.5 * period * (1.0 - 1e-12))[0];
        Self {
            period,
            half_len: 0.5 * l,
            radius: r,
            half_width: Self::half_width_of((outer - throat).abs(), r),
            outer,
            throat,
        }
    }

    /// Half the horizontal extent `s = r sin theta` of one rounded transition of drop `delta`.
    pub fn half_width_of(delta: f64, r: f64) -> f64 {
        let c = 1.0 - delta / (2.0 * r);
        r * (1.0 - c * c).max(0.0).sqrt()
    }

    /// The angle `theta` (radians) by which each corner arc turns for a drop `delta`.
    pub fn turn_angle(delta: f64, r: f64) -> f64 {
        (1.0 - delta / (2.0 * r)).clamp(-1.0, 1.0).acos()
    }
}

impl WallProfile for StepWall {
    fn eval(&self, x: f64) -> [f64; 3] {
        let xw = wrap(x, self.period);
        let u = xw.abs() - self.half_len;
        let (s, r) = (self.half_width, self.radius);
        if self.outer == self.throat || u >= s {
            return [self.outer, 0.0, 0.0];
        }
        if u <= -s {
            return [self.throat, 0.0, 0.0];
        }
        let sigma = (self.outer - self.throat).signum();
        // Derivatives in u; d/dx = sign(x) d/du, d2/dx2 = d2/du2.
        let sx = if xw < 0.0 { -1.0 } else { 1.0 };
        let (base, v, sg) = if u <= 0.0 {
            (self.throat, u + s, sigma)
        } else {
            (self.outer, u - s, -sigma)
        };
        let q = (r * r - v * v).max(0.0).sqrt();
        // y = base + sg (r - q); dy/du = sg v / q; d2y/du2 = sg r^2 / q^3.
        [
            base + sg * (r - q),
            sx * sg * v / q,
            sg * r * r / (q * q * q),
        ]
    }
}

/// A wall tabulated at `x_0 < x_1 < ... < x_n = x_0 + L` with `y_n = y_0`, interpolated by the
/// periodic cubic spline (`C^2`, fourth-order accurate for smooth profiles).
#[derive(Clone, Debug, PartialEq)]
pub struct TabulatedWall {
    x: Vec<f64>,
    y: Vec<f64>,
    m: Vec<f64>,
    period: f64,
}

/// Relative tolerance on `y_last = y_first` and `x_last - x_first = L` of a table: values read
/// from text files carry ~1e-12 relative rounding; anything above 1e-9 is a real mismatch.
pub const TABLE_PERIODIC_RTOL: f64 = 1e-9;

impl TabulatedWall {
    /// Build the periodic spline through `(x[i], y[i])`. `x` must increase strictly, span one
    /// period `L` (`x.last - x.first = L`) and `y.last = y.first` (both within
    /// [`TABLE_PERIODIC_RTOL`]); at least 4 samples.
    pub fn new(
        wall: &'static str,
        x: &[f64],
        y: &[f64],
        period: f64,
    ) -> Result<Self, GeometryError> {
        const MIN: usize = 4;
        if !(period.is_finite() && period > 0.0) {
            return Err(GeometryError::NonPositiveLength {
                param: "length",
                value: period,
            });
        }
        if x.len() < MIN {
            return Err(GeometryError::TableTooShort {
                got: x.len(),
                min: MIN,
            });
        }
        if y.len() != x.len() {
            return Err(GeometryError::TableLengthMismatch {
                wall,
                expected: x.len(),
                got: y.len(),
            });
        }
        for i in 1..x.len() {
            if x[i] <= x[i - 1] || !x[i].is_finite() || !x[i - 1].is_finite() {
                return Err(GeometryError::TableNotMonotone {
                    index: i,
                    value: x[i],
                    previous: x[i - 1],
                });
            }
        }
        for (i, &v) in y.iter().enumerate() {
            if !v.is_finite() {
                return Err(GeometryError::NonFiniteValue {
                    wall,
                    index: i,
                    value: v,
                });
            }
        }
        let n = x.len() - 1;
        let span = x[n] - x[0];
        if (span - period).abs() > TABLE_PERIODIC_RTOL * period {
            return Err(GeometryError::TableSpan {
                span,
                length: period,
            });
        }
        let scale = y.iter().fold(1.0_f64, |m, v| m.max(v.abs()));
        let tol = TABLE_PERIODIC_RTOL * scale;
        if (y[n] - y[0]).abs() > tol {
            return Err(GeometryError::TableNotPeriodic {
                wall,
                first: y[0],
                last: y[n],
                tol,
            });
        }
        let xs: Vec<f64> = x[..n].to_vec();
        let ys: Vec<f64> = y[..n].to_vec();
        let h = |i: usize| {
            if i + 1 < n {
                x[i + 1] - x[i]
            } else {
                x[0] + period - x[n - 1]
            }
        };
        let yy = |i: usize| ys[i % n];
        let mut a = vec![0.0; n];
        let mut b = vec![0.0; n];
        let mut c = vec![0.0; n];
        let mut r = vec![0.0; n];
        for i in 0..n {
            let hm = h((i + n - 1) % n);
            let hp = h(i);
            a[i] = hm;
            b[i] = 2.0 * (hm + hp);
            c[i] = hp;
            r[i] = 6.0 * ((yy(i + 1) - yy(i)) / hp - (yy(i) - yy(i + n - 1)) / hm);
        }
        let m = solve_cyclic(&a, &b, &c, &r);
        Ok(Self {
            x: xs,
            y: ys,
            m,
            period,
        })
    }
}

/// Solve the cyclic tridiagonal system `a_i u_{i-1} + b_i u_i + c_i u_{i+1} = r_i` (indices mod
/// n) by the Sherman-Morrison correction of the Thomas algorithm; `b` dominates here (spline
/// systems are strictly diagonally dominant), so no pivoting is needed.
fn solve_cyclic(a: &[f64], b: &[f64], c: &[f64], r: &[f64]) -> Vec<f64> {
    let n = b.len();
    let alpha = c[n - 1]; // bottom-left corner
    let beta = a[0]; // top-right corner
    let gamma = -b[0];
    let mut bb = b.to_vec();
    bb[0] = b[0] - gamma;
    bb[n - 1] = b[n - 1] - alpha * beta / gamma;
    let thomas = |rhs: &[f64]| -> Vec<f64> {
        let mut cp = vec![0.0; n];
        let mut dp = vec![0.0; n];
        cp[0] = c[0] / bb[0];
        dp[0] = rhs[0] / bb[0];
        for i in 1..n {
            let den = bb[i] - a[i] * cp[i - 1];
            cp[i] = c[i] / den;
            dp[i] = (rhs[i] - a[i] * dp[i - 1]) / den;
        }
        let mut u = vec![0.0; n];
        u[n - 1] = dp[n - 1];
        for i in (0..n - 1).rev() {
            u[i] = dp[i] - cp[i] * u[i + 1];
        }
        u
    };
    let xv = thomas(r);
    let mut uvec = vec![0.0; n];
    uvec[0] = gamma;
    uvec[n - 1] = alpha;
    let z = thomas(&uvec);
    let fact = (xv[0] + beta * xv[n - 1] / gamma) / (1.0 + z[0] + beta * z[n - 1] / gamma);
    xv.iter().zip(&z).map(|(x, z)| x - fact * z).collect()
}

impl WallProfile for TabulatedWall {
    fn eval(&self, x: f64) -> [f64; 3] {
        let n = self.x.len();
        let x0 = self.x[0];
        // Shift into [x0, x0 + L).
        let mut t = x - x0;
        t -= self.period * (t / self.period).floor();
        let xq = x0 + t;
        let i = match self.x.partition_point(|&v| v <= xq) {
            0 => 0,
            k => k - 1,
        };
        let (xi, xj) = (
            self.x[i],
            if i + 1 < n {
                self.x[i + 1]
            } else {
                x0 + self.period
            },
        );
        let j = (i + 1) % n;
        let h = xj - xi;
        let (mi, mj, yi, yj) = (self.m[i], self.m[j], self.y[i], self.y[j]);
        let tt = xq - xi;
        let u = xj - xq;
        let ci = yi / h - mi * h / 6.0;
        let cj = yj / h - mj * h / 6.0;
        let s = mi * u * u * u / (6.0 * h) + mj * tt * tt * tt / (6.0 * h) + ci * u + cj * tt;
        let s1 = -mi * u * u / (2.0 * h) + mj * tt * tt / (2.0 * h) - ci + cj;
        let s2 = (mi * u + mj * tt) / h;
        [s, s1, s2]
    }
}

/// A wall given by a user closure returning `[h, h', h'']` (must be periodic with the channel
/// length; not checked).
pub struct FnWall<F>(pub F);

impl<F> std::fmt::Debug for FnWall<F> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("FnWall(..)")
    }
}

impl<F: Fn(f64) -> [f64; 3] + Send + Sync> WallProfile for FnWall<F> {
    fn eval(&self, x: f64) -> [f64; 3] {
        (self.0)(x)
    }
}
