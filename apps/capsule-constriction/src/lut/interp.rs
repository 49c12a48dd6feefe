//! Interpolation of a table over the rectangle `(a/W, ln Ca)` and its inversion.
//!
//! The forward map `F(s, l) = (area_over_w2, deform)`, `s = a/W`, `l = ln Ca`, is known on the
//! tensor grid of the table. It is interpolated by tensor products of local Lagrange
//! polynomials on the (non-uniform) nodes of each axis: [`Order::Linear`] (the two nodes around
//! the point) or [`Order::Cubic`] (four nodes, the interval's two and one more on each side,
//! shifted inwards at the ends; three nodes on an axis of three). The cubic interpolant is
//! exact for polynomials of degree 3 in each variable; its error on a smooth map is
//! `O(h^4)`, the linear one's `O(h^2)`, so the difference of the two estimates (from above) the
//! error of the linear one and bounds that of the cubic one for a resolved table.
//!
//! Inversion: given measured `(area_over_w2, deform)`, Newton's method on `F(s, l) = target`
//! (the residual scaled by the table's ranges of each observable) with the interpolant's exact
//! Jacobian, started at the table node closest in the scaled observables. The iterates may
//! leave the rectangle by up to half its size (the polynomial pieces extend there); a solution
//! outside the rectangle means the event is outside the table's image (the "hull"), and it is
//! reported as such, never extrapolated.

/// Interpolant order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Order {
    /// Two nodes per axis (bilinear).
    Linear,
    /// Four nodes per axis (bicubic Lagrange), fewer on a shorter axis.
    Cubic,
}

/// Lagrange weights and their derivatives at `x` on the stencil of `order` of `nodes`:
/// `(first index, weights, derivative weights)`.
fn stencil(nodes: &[f64], x: f64, order: Order) -> (usize, Vec<f64>, Vec<f64>) {
    let n = nodes.len();
    // Interval [nodes[i], nodes[i+1]] holding x (clamped to the end intervals).
    let i = match nodes.iter().rposition(|&v| v <= x) {
        None => 0,
        Some(k) => k.min(n - 2),
    };
    let (lo, len) = match order {
        Order::Linear => (i, 2),
        Order::Cubic => {
            let len = n.min(4);
            let lo = i.saturating_sub(1).min(n - len);
            (lo, len)
        }
    };
    let xs = &nodes[lo..lo + len];
    let mut w = vec![0.0; len];
    let mut dw = vec![0.0; len];
    for j in 0..len {
        let mut l = 1.0;
        for m in 0..len {
            if m != j {
                l *= (x - xs[m]) / (xs[j] - xs[m]);
            }
        }
        w[j] = l;
        // d/dx prod_{m != j} (x - x_m)/(x_j - x_m) = sum_i 1/(x_j - x_i) prod_{m != i, j} ...
        let mut d = 0.0;
        for ii in 0..len {
            if ii == j {
                continue;
            }
            let mut t = 1.0 / (xs[j] - xs[ii]);
            for m in 0..len {
                if m != j && m != ii {
                    t *= (x - xs[m]) / (xs[j] - xs[m]);
                }
            }
            d += t;
        }
        dw[j] = d;
    }
    (lo, w, dw)
}

/// A table of two observables on the grid `s` x `l` (row-major, `s` outer).
#[derive(Clone, Debug, PartialEq)]
pub struct Interpolant {
    /// Nodes of the first variable (`a/W`), increasing.
    pub s: Vec<f64>,
    /// Nodes of the second variable (`ln Ca`), increasing.
    pub l: Vec<f64>,
    /// First observable (`area_over_w2`), `f[i * l.len() + j]` at `(s_i, l_j)`.
    pub f: Vec<f64>,
    /// Second observable (`deform`), same layout.
    pub g: Vec<f64>,
}

/// Value and Jacobian of the interpolated map at a point.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Evaluation {
    /// `(f, g)`.
    pub value: [f64; 2],
    /// `[[df/ds, df/dl], [dg/ds, dg/dl]]`.
    pub jacobian: [[f64; 2]; 2],
}

/// Where an inversion ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Inversion {
    /// Inside the table: the point `(s, l)` and the Jacobian there.
    Inside {
        /// `a/W`.
        s: f64,
        /// `ln Ca`.
        l: f64,
        /// Jacobian of `(f, g)` with respect to `(s, l)` at the solution.
        jacobian: [[f64; 2]; 2],
    },
    /// The solution lies outside the rectangle (at `(s, l)`): the event is outside the table.
    Outside {
        /// `a/W` of the solution found outside.
        s: f64,
        /// `ln Ca` of it.
        l: f64,
    },
    /// Newton did not converge (no preimage near the table).
    NoSolution,
}

impl Interpolant {
    /// Value and Jacobian at `(s, l)` with the interpolant of `order`.
    pub fn evaluate(&self, s: f64, l: f64, order: Order) -> Evaluation {
        let (i0, ws, dws) = stencil(&self.s, s, order);
        let (j0, wl, dwl) = stencil(&self.l, l, order);
        let nl = self.l.len();
        let mut v = [0.0; 2];
        let mut jac = [[0.0; 2]; 2];
        for (a, (&wa, &dwa)) in ws.iter().zip(&dws).enumerate() {
            for (b, (&wb, &dwb)) in wl.iter().zip(&dwl).enumerate() {
                let k = (i0 + a) * nl + j0 + b;
                for (q, t) in [&self.f, &self.g].iter().enumerate() {
                    v[q] += wa * wb * t[k];
                    jac[q][0] += dwa * wb * t[k];
                    jac[q][1] += wa * dwb * t[k];
                }
            }
        }
        Evaluation {
            value: v,
            jacobian: jac,
        }
    }

    /// The table nodes that the interpolant of `order` combines at `(s, l)`: the index ranges
    /// along `a/W` and along `ln Ca` (row `i`, column `j` is node `i * n_Ca + j`).
    pub fn stencil_nodes(
        &self,
        s: f64,
        l: f64,
        order: Order,
    ) -> (std::ops::Range<usize>, std::ops::Range<usize>) {
        let (i0, ws, _) = stencil(&self.s, s, order);
        let (j0, wl, _) = stencil(&self.l, l, order);
        (i0..i0 + ws.len(), j0..j0 + wl.len())
    }

    /// The largest difference `|F_cubic - F_linear|` (per observable) over the centre and the
    /// four edge midpoints of the table cell holding `(s, l)`. The bilinear error vanishes at
    /// the nodes and peaks inside the cell (at the centre for a map with constant second
    /// derivatives), so this measures the cell's interpolation error where a pointwise
    /// difference may happen to be small (near a node, or where the bilinear error changes
    /// sign).
    pub fn cell_discrepancy(&self, s: f64, l: f64) -> [f64; 2] {
        let cell = |nodes: &[f64], x: f64| {
            let n = nodes.len();
            let i = nodes
                .iter()
                .rposition(|&v| v <= x)
                .map_or(0, |k| k.min(n - 2));
            (nodes[i], nodes[i + 1])
        };
        let (sa, sb) = cell(&self.s, s);
        let (la, lb) = cell(&self.l, l);
        let (sm, lm) = (0.5 * (sa + sb), 0.5 * (la + lb));
        let mut d = [0.0f64; 2];
        for (x, y) in [(sm, lm), (sa, lm), (sb, lm), (sm, la), (sm, lb)] {
            let c = self.evaluate(x, y, Order::Cubic).value;
            let q = self.evaluate(x, y, Order::Linear).value;
            for k in 0..2 {
                d[k] = d[k].max((c[k] - q[k]).abs());
            }
        }
        d
    }

    /// Solves `(f, g)(s, l) = target` with the interpolant of `order` (module doc).
    pub fn invert(&self, target: [f64; 2], order: Order) -> Inversion {
        let range = |t: &[f64]| {
            let (lo, hi) = t
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
            (hi - lo).max(f64::MIN_POSITIVE)
        };
        let scale = [range(&self.f), range(&self.g)];
        let (s0, s1) = (self.s[0], *self.s.last().unwrap_or(&self.s[0]));
        let (l0, l1) = (self.l[0], *self.l.last().unwrap_or(&self.l[0]));
        let (ds, dl) = (s1 - s0, l1 - l0);
        // Start: the node closest in the scaled observables.
        let nl = self.l.len();
        let k0 = (0..self.f.len())
            .min_by(|&a, &b| {
                let d = |k: usize| {
                    ((self.f[k] - target[0]) / scale[0]).powi(2)
                        + ((self.g[k] - target[1]) / scale[1]).powi(2)
                };
                d(a).total_cmp(&d(b))
            })
            .unwrap_or(0);
        let (mut s, mut l) = (self.s[k0 / nl], self.l[k0 % nl]);
        let resid = |e: &Evaluation| {
            [
                (e.value[0] - target[0]) / scale[0],
                (e.value[1] - target[1]) / scale[1],
            ]
        };
        let norm = |r: [f64; 2]| r[0].hypot(r[1]);
        let mut e = self.evaluate(s, l, order);
        let mut r = resid(&e);
        for _ in 0..60 {
            // Converged: the scaled residual is at round-off (the observables ~ 1e-16
            // relative, times the Lagrange weights' amplification, ~ 1e2).
            if norm(r) < 1e-13 {
                break;
            }
            let j = [
                [e.jacobian[0][0] / scale[0], e.jacobian[0][1] / scale[0]],
                [e.jacobian[1][0] / scale[1], e.jacobian[1][1] / scale[1]],
            ];
            let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
            if !(det.abs() > 0.0 && det.is_finite()) {
                return Inversion::NoSolution;
            }
            let step_s = -(j[1][1] * r[0] - j[0][1] * r[1]) / det;
            let step_l = -(-j[1][0] * r[0] + j[0][0] * r[1]) / det;
            // Damped: halve until the residual decreases, inside the extended rectangle.
            let mut t = 1.0;
            let mut moved = false;
            for _ in 0..40 {
                let (sn, ln) = (s + t * step_s, l + t * step_l);
                let inside_ext = sn >= s0 - 0.5 * ds
                    && sn <= s1 + 0.5 * ds
                    && ln >= l0 - 0.5 * dl
                    && ln <= l1 + 0.5 * dl;
                if inside_ext {
                    let en = self.evaluate(sn, ln, order);
                    let rn = resid(&en);
                    if norm(rn) < norm(r) {
                        (s, l, e, r) = (sn, ln, en, rn);
                        moved = true;
                        break;
                    }
                }
                t *= 0.5;
            }
            if !moved {
                break;
            }
        }
        if norm(r) > 1e-9 {
            return Inversion::NoSolution;
        }
        // On the rectangle up to the solver's precision (relative 1e-12 of the axis span).
        let tol_s = 1e-12 * ds;
        let tol_l = 1e-12 * dl;
        if s < s0 - tol_s || s > s1 + tol_s || l < l0 - tol_l || l > l1 + tol_l {
            return Inversion::Outside { s, l };
        }
        Inversion::Inside {
            s,
            l,
            jacobian: e.jacobian,
        }
    }
}
