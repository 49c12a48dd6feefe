//! The capsule as an RT-DC camera sees it: the convex hull of the membrane's projection on the
//! `x-y` plane (flow direction `x`, one transverse axis `y`; the camera looks along `z`), its
//! area, perimeter and deformation as dclab defines them (docs/lut.md, "Definitions (as dclab's)"):
//!
//! ```text
//! circularity = 2 sqrt(pi A) / P,     deform = 1 - circularity,
//! ```
//!
//! with `A` and `P` the area and perimeter of the **convex hull** of the projected contour
//! (dclab computes `area_um` and `deform` from the convex contour).
//!
//! Method. The convex hull of the projection of the surface `X(theta, phi)` is described
//! exactly by its support function `h(alpha) = max over the surface of X . u(alpha)`,
//! `u = (cos alpha, sin alpha)` (a set and its convex hull have the same support function). For
//! `K` directions `alpha_k = 2 pi k / K`, `h` and the contact point `c_k` (the maximizer) are
//! found on the continuous degree-`p` surface: the best node of a sample grid [`UPSAMPLE`]
//! times finer than the working grid (and the previous direction's contact point), refined by
//! safeguarded Newton iterations on `(theta, phi)` with the exact SH derivatives. Then
//!
//! ```text
//! P = Int_0^{2 pi} h(alpha) d alpha                 (Cauchy's formula; trapezoid rule)
//! A = shoelace area of the contact polygon c_0 .. c_{K-1}
//!     + (2/3) sum_k area of the triangle (c_k, v_k, c_{k+1}),
//! ```
//!
//! `v_k` the intersection of the support lines `k` and `k+1`: the arc of the hull between two
//! contact points lies in that triangle, and `2/3` of it is the area under the parabola through
//! the arc (error `O(K^-4)` on smooth arcs, exact on straight faces). The trapezoid rule is
//! spectrally accurate for a smooth strictly convex hull and second order where the hull has
//! a straight face (`h` has a kink there).

use membrane_sh::{Grid, ShtPlan};
use serde::{Deserialize, Serialize};

use crate::error::DriverError;

/// Sample grid refinement factor per direction for the starting points of the refinement.
pub const UPSAMPLE: usize = 4;

/// Number of support directions `K` (a multiple of 4, so the bounding box is among them).
pub const DIRECTIONS: usize = 512;

/// The convex hull of the projected contour on the `x-y` plane, in the run's length unit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProjectedContour {
    /// Area `A` of the convex hull.
    #[serde(with = "crate::output::flt")]
    pub area: f64,
    /// Perimeter `P` of the convex hull.
    #[serde(with = "crate::output::flt")]
    pub perimeter: f64,
    /// `2 sqrt(pi A) / P`.
    #[serde(with = "crate::output::flt")]
    pub circularity: f64,
    /// `1 - circularity`.
    #[serde(with = "crate::output::flt")]
    pub deform: f64,
    /// Extent along `x` (the flow direction).
    #[serde(with = "crate::output::flt")]
    pub length_x: f64,
    /// Extent along `y`.
    #[serde(with = "crate::output::flt")]
    pub height_y: f64,
}

impl ProjectedContour {
    /// From the hull's area and perimeter (and extents).
    pub fn from_area_perimeter(area: f64, perimeter: f64, length_x: f64, height_y: f64) -> Self {
        let circularity = 2.0 * (std::f64::consts::PI * area).sqrt() / perimeter;
        ProjectedContour {
            area,
            perimeter,
            circularity,
            deform: 1.0 - circularity,
            length_x,
            height_y,
        }
    }
}

/// The projected contour of the degree-`p` surface whose working-grid synthesis is `x`
/// (flattened `[x0, y0, z0, ...]` on the `(p+1) x 2(p+1)` grid).
///
/// # Errors
/// `membrane-sh` errors for a degree out of range or `x` of the wrong length.
pub fn project_xy_from_grid(p: usize, x: &[f64]) -> Result<ProjectedContour, DriverError> {
    let [cx, cy, _] = crate::extrema::grid_coefficients(p, x)?;
    project_xy(p, &cx, &cy)
}

/// The projected contour of the surface with degree-`p` coefficients `cx`, `cy` of `x` and `y`
/// (membrane-sh order; `z` does not enter the projection).
///
/// # Errors
/// `membrane-sh` errors for a degree out of range or coefficient sets of the wrong length.
pub fn project_xy(p: usize, cx: &[f64], cy: &[f64]) -> Result<ProjectedContour, DriverError> {
    let f = UPSAMPLE;
    let grid = Grid::gauss_legendre(f * (p + 1), 2 * f * (p + 1))?;
    let plan = ShtPlan::new(p, grid)?;
    let mut scratch = plan.make_scratch();
    let (sx, sy) = (plan.synthesize(cx)?, plan.synthesize(cy)?);
    let g = plan.grid();
    let k_dirs = DIRECTIONS;
    let d_alpha = 2.0 * std::f64::consts::PI / k_dirs as f64;
    let mut h = vec![0.0; k_dirs];
    let mut c = vec![[0.0; 2]; k_dirs];
    let mut prev: Option<(f64, f64)> = None;
    for k in 0..k_dirs {
        let (sa, ca) = (k as f64 * d_alpha).sin_cos();
        let (best, _) = sx
            .iter()
            .zip(&sy)
            .map(|(a, b)| a * ca + b * sa)
            .enumerate()
            .fold(
                (0, f64::MIN),
                |acc, (j, v)| if v > acc.1 { (j, v) } else { acc },
            );
        let mut starts = vec![g.point(best)];
        if let Some(q) = prev {
            starts.push(q);
        }
        let mut top = (f64::MIN, (0.0, 0.0), [0.0; 2]);
        for (t0, p0) in starts {
            let (val, tp, pt) = refine(&plan, cx, cy, ca, sa, t0, p0, &mut scratch)?;
            if val > top.0 {
                top = (val, tp, pt);
            }
        }
        h[k] = top.0;
        c[k] = top.2;
        prev = Some(top.1);
    }
    let perimeter = d_alpha * h.iter().sum::<f64>();
    let mut area = 0.0;
    for k in 0..k_dirs {
        let k1 = (k + 1) % k_dirs;
        let (a, b) = (c[k], c[k1]);
        area += 0.5 * (a[0] * b[1] - a[1] * b[0]);
        // Intersection of the support lines x . u_k = h_k and x . u_k1 = h_k1.
        let (s0, c0) = (k as f64 * d_alpha).sin_cos();
        let (s1, c1) = (k1 as f64 * d_alpha).sin_cos();
        let det = c0 * s1 - s0 * c1;
        let v = [
            (h[k] * s1 - h[k1] * s0) / det,
            (c0 * h[k1] - c1 * h[k]) / det,
        ];
        let tri = 0.5 * ((v[0] - a[0]) * (b[1] - a[1]) - (v[1] - a[1]) * (b[0] - a[0])).abs();
        area += 2.0 / 3.0 * tri;
    }
    let q = k_dirs / 4;
    Ok(ProjectedContour::from_area_perimeter(
        area,
        perimeter,
        h[0] + h[2 * q],
        h[q] + h[3 * q],
    ))
}

/// A refined support point: the value `g`, the parameters `(theta, phi)` and the point `(x, y)`.
type Support = (f64, (f64, f64), [f64; 2]);

/// Maximizes `g = x cos(alpha) + y sin(alpha)` over `(theta, phi)` from `(t0, p0)`: Newton steps
/// where the Hessian is negative definite, gradient steps otherwise, each accepted only when it
/// increases `g` (halving up to 30 times). Returns `(g, (theta, phi), (x, y))`.
#[allow(clippy::too_many_arguments)] // the plan, both coefficient sets, direction, start, scratch
fn refine(
    plan: &ShtPlan,
    cx: &[f64],
    cy: &[f64],
    ca: f64,
    sa: f64,
    t0: f64,
    p0: f64,
    scratch: &mut membrane_sh::ShtScratch,
) -> Result<Support, DriverError> {
    let (mut t, mut ph) = (t0, p0);
    let eval = |t: f64, ph: f64, s: &mut membrane_sh::ShtScratch| -> Result<_, DriverError> {
        let dx = plan.evaluate_derivatives(cx, t, ph, s)?;
        let dy = plan.evaluate_derivatives(cy, t, ph, s)?;
        Ok((dx, dy))
    };
    let (mut dx, mut dy) = eval(t, ph, scratch)?;
    let mut val = dx.f * ca + dy.f * sa;
    for _ in 0..40 {
        let gt = dx.f_theta * ca + dy.f_theta * sa;
        let gp = dx.f_phi * ca + dy.f_phi * sa;
        let htt = dx.f_theta_theta * ca + dy.f_theta_theta * sa;
        let htp = dx.f_theta_phi * ca + dy.f_theta_phi * sa;
        let hpp = dx.f_phi_phi * ca + dy.f_phi_phi * sa;
        let det = htt * hpp - htp * htp;
        let (mut st, mut sp) = if htt < 0.0 && det > 0.0 {
            (-(hpp * gt - htp * gp) / det, -(htt * gp - htp * gt) / det)
        } else {
            (0.1 * gt, 0.1 * gp)
        };
        if st.hypot(sp) < 1e-14 {
            break;
        }
        let mut accepted = false;
        for _ in 0..30 {
            let (tn, pn) = ((t + st).clamp(1e-9, std::f64::consts::PI - 1e-9), ph + sp);
            let (nx, ny) = eval(tn, pn, scratch)?;
            let v = nx.f * ca + ny.f * sa;
            if v >= val {
                (t, ph, dx, dy, val) = (tn, pn, nx, ny, v);
                accepted = true;
                break;
            }
            st *= 0.5;
            sp *= 0.5;
        }
        if !accepted {
            break;
        }
    }
    Ok((val, (t, ph), [dx.f, dy.f]))
}
