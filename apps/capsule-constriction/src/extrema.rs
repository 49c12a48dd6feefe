//! The wall distance `eps` and the peak tensions over the continuous SH surface, not only its
//! grid nodes.
//!
//! The membrane is the degree-`p` surface `X(theta, phi)` whose synthesis is the working grid.
//! Its extrema are found by capsule-diagnostics ([`capsule_diagnostics::minimize_on_sphere`]):
//! samples on a Gauss-Legendre grid [`UPSAMPLE`] times finer than the working grid in each
//! direction (a degree-`p` plan on that grid: the coefficients are not changed), the best local
//! extrema of the samples refined by a simplex search on `(theta, phi)`, evaluating the surface
//! with [`ShtPlan::evaluate`] / [`ShtPlan::evaluate_derivatives`]:
//!
//! ```text
//! eps     = min over the surface of  d_wall(X(theta, phi))          (channel-geometry)
//! tau_maj = max over the surface of  max(tau1, tau2)(theta, phi)
//! tau_iso = max over the surface of  (tau1 + tau2)/2 (theta, phi)
//! ```
//!
//! The principal tensions are a pointwise function of the tangents `a = X_theta`,
//! `s = X_phi / sin(theta)` against the stress-free sphere of radius `a_ref` (the formula of
//! `membrane-sh`'s working-grid pass: `B = (a a + s s)/a_ref^2` in the orthonormal basis
//! `e1 = a/|a|`, `e2 = n x e1`, principal stretches from it, tensions from the law), so they are
//! evaluated exactly at any point of the continuous surface. At the working nodes they equal
//! `MembraneLoad`'s tensions to round-off (tested), and on the upsampled grid they equal the
//! tensions of `MembraneLoad` run at the upsampled degree on the zero-padded coefficients.
//!
//! Resolution error of the node-sampled values and the choice of [`UPSAMPLE`]: docs/validation.md.

use capsule_diagnostics::{
    LatLonGrid, RefineOptions, SurfaceExtremum, maximize_on_sphere, minimize_on_sphere,
};
use channel_geometry::{Channel, WallDistancePlan};
use membrane_sh::{ConstitutiveLaw, Grid, MembraneError, ShtPlan, ShtScratch};

use crate::error::DriverError;

/// Sample grid refinement factor per direction (`factor (p+1)` rings, `2 factor (p+1)` azimuths):
/// with the refinement from the best four local extrema, 2 already gives the very fine
/// reference's values on the measured shapes (docs/validation.md).
pub const UPSAMPLE: usize = 2;

/// The degree-`p` SH coefficients (membrane-sh order) of `x`, `y` and `z` of the surface whose
/// working-grid synthesis is `x` (flattened `[x0, y0, z0, ...]` on the `(p+1) x 2(p+1)` grid).
///
/// # Errors
/// `membrane-sh` errors for a degree out of range or `x` of the wrong length.
pub fn grid_coefficients(p: usize, x: &[f64]) -> Result<[Vec<f64>; 3], DriverError> {
    let work = ShtPlan::for_degree(p).map_err(DriverError::from)?;
    let mut ws = work.make_scratch();
    let n = work.n_points();
    if x.len() != 3 * n {
        return Err(DriverError::from(MembraneError::BufferLength {
            name: "grid positions",
            expected: 3 * n,
            got: x.len(),
        }));
    }
    let mut comp = vec![0.0; n];
    let mut coef = [
        vec![0.0; work.n_coeffs()],
        vec![0.0; work.n_coeffs()],
        vec![0.0; work.n_coeffs()],
    ];
    for (k, c) in coef.iter_mut().enumerate() {
        for (j, v) in comp.iter_mut().enumerate() {
            *v = x[3 * j + k];
        }
        work.analyze_into(&comp, c, &mut ws)
            .map_err(DriverError::from)?;
    }
    Ok(coef)
}

/// The continuous degree-`p` surface of a working grid, with a finer sample grid.
pub struct ContinuousSurface {
    /// Degree `p` on the sample grid.
    plan: ShtPlan,
    scratch: ShtScratch,
    coef: [Vec<f64>; 3],
    factor: usize,
}

impl ContinuousSurface {
    /// The degree-`p` surface whose working-grid synthesis is `x` (flattened `[x0, y0, z0, ...]`
    /// on the `(p+1) x 2(p+1)` grid), sampled on a grid `factor` times finer.
    ///
    /// # Errors
    /// `membrane-sh` errors for a degree out of range or `x` of the wrong length.
    pub fn from_grid(p: usize, x: &[f64], factor: usize) -> Result<Self, DriverError> {
        Self::from_coefficients(p, grid_coefficients(p, x)?, factor)
    }

    /// The surface with degree-`p` coefficients `[cx, cy, cz]` (membrane-sh order).
    ///
    /// # Errors
    /// `membrane-sh` errors for a degree out of range.
    pub fn from_coefficients(
        p: usize,
        coef: [Vec<f64>; 3],
        factor: usize,
    ) -> Result<Self, DriverError> {
        let f = factor.max(1);
        let grid = Grid::gauss_legendre(f * (p + 1), 2 * f * (p + 1)).map_err(DriverError::from)?;
        let plan = ShtPlan::new(p, grid).map_err(DriverError::from)?;
        let scratch = plan.make_scratch();
        Ok(Self {
            plan,
            scratch,
            coef,
            factor: f,
        })
    }

    /// Sample grid refinement factor.
    pub fn factor(&self) -> usize {
        self.factor
    }

    /// The sample grid (`theta` rings, `phi` azimuths; value `i * n_phi + k`).
    pub fn sample_grid(&self) -> &Grid {
        self.plan.grid()
    }

    /// Positions at the sample grid nodes.
    pub fn sample_positions(&mut self) -> Result<Vec<[f64; 3]>, DriverError> {
        let n = self.plan.n_points();
        let mut out = vec![[0.0; 3]; n];
        let mut v = vec![0.0; n];
        for k in 0..3 {
            self.plan
                .synthesize_into(&self.coef[k], &mut v, &mut self.scratch)
                .map_err(DriverError::from)?;
            for (o, vi) in out.iter_mut().zip(&v) {
                o[k] = *vi;
            }
        }
        Ok(out)
    }

    /// Principal tensions `(major, minor)` at the sample grid nodes (units of the law).
    pub fn sample_tensions<L: ConstitutiveLaw>(
        &mut self,
        law: &L,
        a_ref: f64,
    ) -> Result<Vec<(f64, f64)>, DriverError> {
        let n = self.plan.n_points();
        let (mut f, mut ft, mut fp) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let mut xt = vec![[0.0; 3]; n];
        let mut xp = vec![[0.0; 3]; n];
        for k in 0..3 {
            self.plan
                .synthesize_gradient_into(
                    &self.coef[k],
                    &mut f,
                    &mut ft,
                    &mut fp,
                    &mut self.scratch,
                )
                .map_err(DriverError::from)?;
            for j in 0..n {
                xt[j][k] = ft[j];
                xp[j][k] = fp[j];
            }
        }
        let grid = self.plan.grid();
        let nf = grid.n_phi();
        let sin_t = grid.sin_theta();
        Ok((0..n)
            .map(|j| {
                tensions_from_tangents(xt[j], xp[j], sin_t[j / nf], law, a_ref)
                    .unwrap_or((f64::NAN, f64::NAN))
            })
            .collect())
    }

    /// Position at `(theta, phi)`.
    pub fn position(&mut self, theta: f64, phi: f64) -> [f64; 3] {
        let mut r = [f64::NAN; 3];
        for (k, c) in self.coef.iter().enumerate() {
            r[k] = self
                .plan
                .evaluate(c, theta, phi, &mut self.scratch)
                .unwrap_or(f64::NAN);
        }
        r
    }

    /// Principal tensions `(major, minor)` at `(theta, phi)` (NaN within 1e-8 of a pole, where
    /// `X_phi / sin(theta)` loses its digits; the refinement steps away from NaN).
    pub fn tensions<L: ConstitutiveLaw>(
        &mut self,
        law: &L,
        a_ref: f64,
        theta: f64,
        phi: f64,
    ) -> (f64, f64) {
        let st = theta.sin();
        if st.is_nan() || st <= 1e-8 {
            return (f64::NAN, f64::NAN);
        }
        let mut xt = [0.0; 3];
        let mut xp = [0.0; 3];
        for (k, c) in self.coef.iter().enumerate() {
            match self
                .plan
                .evaluate_derivatives(c, theta, phi, &mut self.scratch)
            {
                Ok(d) => {
                    xt[k] = d.f_theta;
                    xp[k] = d.f_phi;
                }
                Err(_) => return (f64::NAN, f64::NAN),
            }
        }
        tensions_from_tangents(xt, xp, st, law, a_ref).unwrap_or((f64::NAN, f64::NAN))
    }
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Principal tensions `(major, minor)` from the tangents `X_theta`, `X_phi` at polar angle with
/// sine `sin_theta` (module docs); `None` for a degenerate area element.
pub fn tensions_from_tangents<L: ConstitutiveLaw>(
    x_theta: [f64; 3],
    x_phi: [f64; 3],
    sin_theta: f64,
    law: &L,
    a_ref: f64,
) -> Option<(f64, f64)> {
    let a = x_theta;
    let s = x_phi.map(|v| v / sin_theta);
    let nv = cross(a, s);
    let d = dot(nv, nv).sqrt();
    let aa = dot(a, a);
    if !(d > 1e-12 * (aa + dot(s, s)) && d.is_finite()) {
        return None;
    }
    let n = nv.map(|v| v / d);
    let la = aa.sqrt();
    let e1 = a.map(|v| v / la);
    let e2 = cross(n, e1);
    let (s1, s2) = (dot(e1, s), dot(e2, s));
    let inv_a2 = 1.0 / (a_ref * a_ref);
    let def = membrane_sh::law::Deformation::from_tensor(
        (aa + s1 * s1) * inv_a2,
        s1 * s2 * inv_a2,
        s2 * s2 * inv_a2,
    );
    let (t1, t2) = law.principal_tensions(def.l1, def.l2);
    Some((t1.max(t2), t1.min(t2)))
}

fn lat_lon(grid: &Grid) -> LatLonGrid<'_> {
    LatLonGrid {
        theta: grid.theta(),
        phi: grid.phi(),
    }
}

/// Minimum wall distance over the continuous surface (module docs).
///
/// # Errors
/// capsule-diagnostics errors when no sample distance is finite.
pub fn wall_distance(
    surf: &mut ContinuousSurface,
    walls: &WallDistancePlan<'_>,
) -> Result<SurfaceExtremum, DriverError> {
    let pts = surf.sample_positions()?;
    let vals: Vec<f64> = pts.iter().map(|&p| walls.signed_wall_distance(p)).collect();
    let grid = surf.plan.grid().clone();
    minimize_on_sphere(
        &lat_lon(&grid),
        &vals,
        |t, p| walls.signed_wall_distance(surf.position(t, p)),
        &RefineOptions::default(),
    )
    .map_err(DriverError::from)
}

/// `eps` of the surface whose working-grid synthesis at degree `p` is `x`, over the continuous
/// surface with the [`UPSAMPLE`] sample grid.
///
/// # Errors
/// As [`ContinuousSurface::from_grid`] and [`wall_distance`].
pub fn surface_wall_distance(channel: &Channel, p: usize, x: &[f64]) -> Result<f64, DriverError> {
    let mut surf = ContinuousSurface::from_grid(p, x, UPSAMPLE)?;
    let walls = WallDistancePlan::new(channel);
    Ok(wall_distance(&mut surf, &walls)?.value)
}

/// `(tau_maj, tau_iso)` over the continuous surface (module docs), in the units of `law`.
///
/// # Errors
/// capsule-diagnostics errors when no sample tension is finite.
pub fn tension_maxima<L: ConstitutiveLaw>(
    surf: &mut ContinuousSurface,
    law: &L,
    a_ref: f64,
) -> Result<(SurfaceExtremum, SurfaceExtremum), DriverError> {
    let t = surf.sample_tensions(law, a_ref)?;
    let grid = surf.plan.grid().clone();
    let g = lat_lon(&grid);
    let maj: Vec<f64> = t.iter().map(|v| v.0).collect();
    let iso: Vec<f64> = t.iter().map(|v| 0.5 * (v.0 + v.1)).collect();
    let opts = RefineOptions::default();
    let m = maximize_on_sphere(
        &g,
        &maj,
        |th, ph| surf.tensions(law, a_ref, th, ph).0,
        &opts,
    )
    .map_err(DriverError::from)?;
    let i = maximize_on_sphere(
        &g,
        &iso,
        |th, ph| {
            let v = surf.tensions(law, a_ref, th, ph);
            0.5 * (v.0 + v.1)
        },
        &opts,
    )
    .map_err(DriverError::from)?;
    Ok((m, i))
}
