//! The GGEM split composed once: "the velocity of this surface under this load" in the geometry
//! of a [`GlobalSolver`].
//!
//! For a closed surface `S` with force density `f` (force per area on the fluid) the velocity
//! on `S` is the single layer of the geometry's Green's function, split as
//!
//! ```text
//! u(x) = Int_S G_local(x - y) f(y) dS_y  +  u_smooth(x)
//! ```
//!
//! - **local part**: the [`LocalStokeslet`] single layer at the surface's own grid points, by the
//!   on-surface singular quadrature of [`SingleLayerPlan::on_surface_into`];
//! - **wall correction**: minus the local part at the wall nodes of `G`
//!   ([`GlobalSolver::wall_points`]), at the minimum image of each node in periodic directions,
//!   for the nodes within `r_cut` of the surface's bounding sphere (beyond it every source is
//!   farther than the cut-off: the local part there is below the split tolerance). Those nodes
//!   are evaluated with [`SingleLayerPlan::off_surface_into`]: plain, upsampled, or (very near
//!   the surface) normal interpolation of the Stokeslet part plus the upsampled sum of the
//!   smooth remainder. The correction is skipped altogether (all zero) when no wall node lies
//!   within `max(r_cut, wall_skip_distance)` of the bounding sphere;
//! - **flux compensation**: the local part carries its own mean flux through a cross-section,
//!   [`GlobalSolver::local_mean_flux`] (non-zero only where the surface meets a wall); the
//!   smooth part carries minus it, so the disturbance adds no net flux to the background's;
//! - **global part**: `G` spreads the point forces `f_i w_i` (`w_i` the area weights) with the
//!   smoothing function of width `1/alpha`, imposes the wall correction on its walls, solves,
//!   and is evaluated at the surface's grid points. With `refresh_global = false` the last
//!   global part is reused (the lagged global part of `docs/method.md`).
//!
//! The sum is the confined Green's function's single layer, independent of `alpha` up to the
//! split tolerance and the discretization errors of the three parts.
//!
//! Determinism: [`Parallelism::Sequential`] and [`Parallelism::Rayon`] give bitwise the same
//! velocities (the wall-node prefilter is sequential; every parallel stage has a fixed order per
//! target).

use crate::GgemError;
use crate::cells::{Parallelism, check_finite, check_len};
use crate::global::{GlobalSolver, PointForces, SolveInfo};
use crate::near::{NearParams, OffSurfaceRule};
use crate::single_layer::{SingleLayerPlan, SingleLayerWorkspace, SurfaceRef};
use crate::split::{LocalStokeslet, SplitParams, check_positive};

/// One surface crossing into the plan: grid values on the plan's degree-`p` grid.
#[derive(Clone, Copy, Debug)]
pub struct SplitSurface<'a> {
    /// Positions at the `(p+1) x (2p+2)` grid points.
    pub positions: &'a [[f64; 3]],
    /// Force density (force per area on the fluid) at the same points.
    pub forces: &'a [[f64; 3]],
    /// Quadrature (area) weights of the grid points: `f_i w_i` is the point force handed to the
    /// global solver.
    pub weights: &'a [f64],
}

/// What one [`SplitPlan::velocity_into`] did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SplitInfo {
    /// `true` if the global part was solved in this call (`false`: the last one was reused).
    pub global_solved: bool,
    /// Iterations and residual of the global solve (default when not solved).
    pub solve: SolveInfo,
    /// Wall-node evaluations of the local part (node images within `r_cut` of the bounding
    /// sphere; a node reached by several periodic images of the surface counts once per image).
    pub wall_nodes: usize,
    /// Of those, the nodes in the near zone of the surface (upsampled or interpolated rule).
    pub near_nodes: usize,
    /// `true` if the wall correction was skipped: no wall node within
    /// `max(r_cut, wall_skip_distance)` of the surface's bounding sphere.
    pub wall_skipped: bool,
    /// Smallest distance from the bounding sphere to a wall node (`+inf` without walls): a lower
    /// bound of the surface's distance to the wall nodes.
    pub wall_gap: f64,
    /// Mean flux of the local part through a cross-section; the smooth part carried minus it.
    pub local_flux: f64,
}

/// The GGEM split of one surface in the geometry of `G` (see the module doc). Plan once, then
/// [`SplitPlan::velocity_into`] per evaluation; buffers are reused (allocation only when the
/// number of wall nodes in reach grows).
pub struct SplitPlan<G: GlobalSolver> {
    split: SplitParams,
    local: LocalStokeslet,
    single: SingleLayerPlan,
    ws: SingleLayerWorkspace,
    global: G,
    exec: Parallelism,
    wall_skip: f64,
    local_vel: Vec<[f64; 3]>,
    point_forces: Vec<[f64; 3]>,
    smooth: Vec<[f64; 3]>,
    smooth_valid: bool,
    wall_velocity: Vec<[f64; 3]>,
    reach_index: Vec<usize>,
    reach_targets: Vec<[f64; 3]>,
    reach_out: Vec<[f64; 3]>,
}

impl<G: GlobalSolver> SplitPlan<G> {
    /// Plans the split with kernel parameters `split` (`alpha`, `r_cut`, `mu`), the single-layer
    /// plan of the surfaces' degree (its [`NearParams`] set the wall-correction accuracy; see
    /// [`SplitPlan::near_params`]) and the global solver `global`.
    pub fn new(
        split: SplitParams,
        single: SingleLayerPlan,
        global: G,
        exec: Parallelism,
    ) -> Result<Self, GgemError> {
        check_positive("alpha", split.alpha)?;
        check_positive("r_cut", split.r_cut)?;
        check_positive("mu", split.mu)?;
        let n = single.grid_len();
        let nw = global.wall_points().len();
        check_finite("wall_points", global.wall_points())?;
        let ws = single.workspace();
        Ok(Self {
            split,
            local: split.local(),
            single,
            ws,
            global,
            exec,
            wall_skip: 0.0,
            local_vel: vec![[0.0; 3]; n],
            point_forces: vec![[0.0; 3]; n],
            smooth: vec![[0.0; 3]; n],
            smooth_valid: false,
            wall_velocity: vec![[0.0; 3]; nw],
            reach_index: Vec::new(),
            reach_targets: Vec::new(),
            reach_out: Vec::new(),
        })
    }

    /// Off-surface parameters for surfaces of degree `p` with which the wall correction meets
    /// `1e-5` relative accuracy from a distance `0.1` (capsule radius 1) at `p = 8, 16, 24`
    /// (docs/validation.md, "Near-wall accuracy of the wall correction"): the default rule
    /// with an upsampled degree of at least 72 (`upsample = max(4, ceil(72/p))`). The error of
    /// the near zone is set by the upsampled spacing, not by `p`.
    pub fn near_params(p: usize) -> NearParams {
        NearParams {
            upsample: 72usize.div_ceil(p.max(1)).max(4),
            ..NearParams::default()
        }
    }

    /// Skips the wall correction when no wall node lies within `max(r_cut, distance)` of the
    /// surface's bounding sphere (default 0: skip only beyond the cut-off).
    pub fn with_wall_skip_distance(mut self, distance: f64) -> Result<Self, GgemError> {
        if !(distance.is_finite() && distance >= 0.0) {
            return Err(GgemError::InvalidParameter {
                name: "wall_skip_distance",
                value: distance,
                allowed: "finite and >= 0",
            });
        }
        self.wall_skip = distance;
        Ok(self)
    }

    /// Kernel parameters.
    pub fn split_params(&self) -> &SplitParams {
        &self.split
    }

    /// The single-layer plan.
    pub fn single_layer(&self) -> &SingleLayerPlan {
        &self.single
    }

    /// The global solver.
    pub fn global(&self) -> &G {
        &self.global
    }

    /// The global solver, mutable (e.g. to change its parameters; call
    /// [`SplitPlan::invalidate_global`] if that changes the solution).
    pub fn global_mut(&mut self) -> &mut G {
        &mut self.global
    }

    /// Wall velocity of the last global solve (minus the local part at the wall nodes).
    pub fn wall_velocity(&self) -> &[[f64; 3]] {
        &self.wall_velocity
    }

    /// Local part of the last evaluation at the surface points.
    pub fn local_velocity(&self) -> &[[f64; 3]] {
        &self.local_vel
    }

    /// The global part at the surface points of the last solve (`None` before any).
    pub fn smooth_velocity(&self) -> Option<&[[f64; 3]]> {
        self.smooth_valid.then_some(&self.smooth[..])
    }

    /// Restores a saved global part (e.g. from a checkpoint): the next evaluation with
    /// `refresh_global = false` reuses it.
    pub fn set_smooth_velocity(&mut self, v: &[[f64; 3]]) -> Result<(), GgemError> {
        check_len("smooth velocity", self.smooth.len(), v.len())?;
        check_finite("smooth velocity", v)?;
        self.smooth.copy_from_slice(v);
        self.smooth_valid = true;
        Ok(())
    }

    /// Forgets the last global part: the next evaluation solves.
    pub fn invalidate_global(&mut self) {
        self.smooth_valid = false;
    }

    fn check(&self, s: &SplitSurface<'_>) -> Result<(), GgemError> {
        let n = self.single.grid_len();
        check_len("positions", n, s.positions.len())?;
        check_len("forces", n, s.forces.len())?;
        check_len("weights", n, s.weights.len())?;
        check_finite("positions", s.positions)?;
        check_finite("forces", s.forces)?;
        if let Some(i) = s.weights.iter().position(|w| !w.is_finite()) {
            return Err(GgemError::NonFinite {
                name: "weights",
                index: i,
            });
        }
        Ok(())
    }

    /// Total split velocity (local + global part) at the surface's grid points into `out`;
    /// `refresh_global = false` reuses the last global part if there is one.
    pub fn velocity_into(
        &mut self,
        surface: SplitSurface<'_>,
        refresh_global: bool,
        out: &mut [[f64; 3]],
    ) -> Result<SplitInfo, GgemError> {
        self.check(&surface)?;
        check_len("out", self.single.grid_len(), out.len())?;
        let sref = SurfaceRef {
            positions: surface.positions,
            forces: surface.forces,
        };
        self.single.on_surface_into(
            &self.local,
            sref,
            &mut self.local_vel,
            &mut self.ws,
            self.exec,
        )?;
        let mut info = SplitInfo {
            wall_gap: f64::INFINITY,
            ..SplitInfo::default()
        };
        if refresh_global || !self.smooth_valid {
            for ((pf, f), w) in self
                .point_forces
                .iter_mut()
                .zip(surface.forces)
                .zip(surface.weights)
            {
                *pf = [f[0] * w, f[1] * w, f[2] * w];
            }
            let centre = self.wall_correction(surface, &mut info)?;
            info.local_flux = self.global.local_mean_flux(&self.wall_velocity, centre);
            info.solve = self.global.solve_with_flux(
                self.split.alpha,
                PointForces {
                    positions: surface.positions,
                    forces: &self.point_forces,
                },
                &self.wall_velocity,
                -info.local_flux,
            )?;
            self.global
                .velocity_into(surface.positions, &mut self.smooth)?;
            self.smooth_valid = true;
            info.global_solved = true;
        }
        for ((o, l), s) in out.iter_mut().zip(&self.local_vel).zip(&self.smooth) {
            *o = [l[0] + s[0], l[1] + s[1], l[2] + s[2]];
        }
        Ok(info)
    }

    /// The split velocity of `surface` at arbitrary `targets` (off the surface, on either side:
    /// the flow field around and inside the capsule) into `out`: the local part by the
    /// off-surface rule at the minimum image of each target with respect to the surface's
    /// centroid, plus the global part of the last solve.
    ///
    /// `solve = true` first solves the global part for `surface` (as
    /// [`SplitPlan::velocity_into`] with `refresh_global` does, and it becomes the lagged part);
    /// `solve = false` evaluates the last solve, which must have been for this same surface.
    pub fn field_into(
        &mut self,
        surface: SplitSurface<'_>,
        targets: &[[f64; 3]],
        out: &mut [[f64; 3]],
        solve: bool,
    ) -> Result<SplitInfo, GgemError> {
        self.check(&surface)?;
        check_len("out", targets.len(), out.len())?;
        check_finite("targets", targets)?;
        let mut info = SplitInfo {
            wall_gap: f64::INFINITY,
            ..SplitInfo::default()
        };
        if solve {
            let mut on = std::mem::take(&mut self.reach_out);
            on.resize(self.single.grid_len(), [0.0; 3]);
            info = self.velocity_into(surface, true, &mut on)?;
            self.reach_out = on;
        } else if !self.smooth_valid {
            return Err(GgemError::NotSolved);
        }
        let pos = surface.positions;
        let n = pos.len() as f64;
        let mut c = [0.0; 3];
        for p in pos {
            for k in 0..3 {
                c[k] += p[k] / n;
            }
        }
        let period = self.global.period();
        let images: Vec<[f64; 3]> = targets
            .iter()
            .map(|t| {
                let mut x = *t;
                for d in 0..3 {
                    if let Some(l) = period[d] {
                        x[d] -= l * ((x[d] - c[d]) / l).round();
                    }
                }
                x
            })
            .collect();
        let mut local = vec![[0.0; 3]; targets.len()];
        self.single.off_surface_into(
            &self.local,
            SurfaceRef {
                positions: surface.positions,
                forces: surface.forces,
            },
            &images,
            &mut local,
            &mut self.ws,
            self.exec,
        )?;
        self.global.velocity_into(targets, out)?;
        for (o, l) in out.iter_mut().zip(&local) {
            for k in 0..3 {
                o[k] += l[k];
            }
        }
        Ok(info)
    }

    /// Minus the local part at the wall nodes in reach, into `self.wall_velocity`; returns the
    /// centroid of the surface points.
    fn wall_correction(
        &mut self,
        surface: SplitSurface<'_>,
        info: &mut SplitInfo,
    ) -> Result<[f64; 3], GgemError> {
        let pos = surface.positions;
        let n = pos.len() as f64;
        let mut c = [0.0; 3];
        for p in pos {
            for k in 0..3 {
                c[k] += p[k] / n;
            }
        }
        let rad = pos.iter().map(|p| dist(*p, c)).fold(0.0, f64::max);
        self.wall_velocity.fill([0.0; 3]);
        let walls = self.global.wall_points();
        if walls.is_empty() {
            return Ok(c);
        }
        let period = self.global.period();
        let r_cut = self.split.r_cut;
        let reach = rad + r_cut;
        // Image shifts per periodic axis: every image of the surface whose bounding sphere
        // reaches a node contributes (more than one when the reach exceeds half the period).
        let shifts: [i64; 3] = std::array::from_fn(|d| match period[d] {
            Some(l) => (reach / l).ceil() as i64,
            None => 0,
        });
        self.reach_index.clear();
        self.reach_targets.clear();
        let mut gap = f64::INFINITY;
        for (i, w) in walls.iter().enumerate() {
            // Minimum image of the wall node with respect to the centroid, then its neighbours.
            let mut x0 = *w;
            for d in 0..3 {
                if let Some(l) = period[d] {
                    x0[d] -= l * ((x0[d] - c[d]) / l).round();
                }
            }
            for sx in -shifts[0]..=shifts[0] {
                for sy in -shifts[1]..=shifts[1] {
                    for sz in -shifts[2]..=shifts[2] {
                        let mut x = x0;
                        for (d, s) in [sx, sy, sz].into_iter().enumerate() {
                            if let Some(l) = period[d] {
                                x[d] += s as f64 * l;
                            }
                        }
                        let g = dist(x, c) - rad;
                        gap = gap.min(g);
                        if g <= r_cut {
                            self.reach_index.push(i);
                            self.reach_targets.push(x);
                        }
                    }
                }
            }
        }
        info.wall_gap = gap;
        if gap > r_cut.max(self.wall_skip) || self.reach_targets.is_empty() {
            info.wall_skipped = true;
            return Ok(c);
        }
        self.reach_out.resize(self.reach_targets.len(), [0.0; 3]);
        self.single.off_surface_into(
            &self.local,
            SurfaceRef {
                positions: pos,
                forces: surface.forces,
            },
            &self.reach_targets,
            &mut self.reach_out,
            &mut self.ws,
            self.exec,
        )?;
        // A node reached by several images sums them, in the fixed order of the list.
        for (&i, u) in self.reach_index.iter().zip(&self.reach_out) {
            let v = &mut self.wall_velocity[i];
            for k in 0..3 {
                v[k] -= u[k];
            }
        }
        info.wall_nodes = self.reach_targets.len();
        info.near_nodes = self
            .ws
            .off_surface_rules()
            .iter()
            .filter(|r| **r != OffSurfaceRule::Plain)
            .count();
        Ok(c)
    }
}

#[inline]
fn dist(a: [f64; 3], b: [f64; 3]) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::global::FreeSpace;
    use crate::kernels::Stokeslet;
    use crate::single_layer::SingleLayerParams;
    use std::f64::consts::PI;

    /// Grid points of a degree-`p` surface `r(u) = 1 + eps (u_x u_z + 0.5 u_y^2)` (a unit sphere
    /// for `eps = 0`) shifted by `c`, and a smooth load on it.
    fn surface(plan: &SingleLayerPlan, eps: f64, c: [f64; 3]) -> (Vec<[f64; 3]>, Vec<[f64; 3]>) {
        let (_, nlon) = plan.grid_shape();
        let mut pos = Vec::new();
        let mut f = Vec::new();
        for t in plan.colatitudes() {
            for k in 0..nlon {
                let ph = 2.0 * PI * k as f64 / nlon as f64;
                let u = [t.sin() * ph.cos(), t.sin() * ph.sin(), t.cos()];
                let r = 1.0 + eps * (u[0] * u[2] + 0.5 * u[1] * u[1]);
                pos.push([c[0] + r * u[0], c[1] + r * u[1], c[2] + r * u[2]]);
                f.push([
                    1.0 + 0.3 * u[0] - 0.2 * u[1] * u[2],
                    0.5 * u[0] * u[1] - 0.4,
                    0.6 * u[2] + 0.25 * u[0] * u[0],
                ]);
            }
        }
        (pos, f)
    }

    fn free_plan(p: usize, alpha: f64, exec: Parallelism) -> SplitPlan<FreeSpace> {
        // Split tolerance 1e-12: the truncated local sums are not used here (the single layer
        // sums every source), so the cut-off only sets the wall reach.
        let sp = SplitParams::from_tolerance(1e-12, alpha, 1.0).unwrap();
        let single = SingleLayerPlan::new(SingleLayerParams::new(p)).unwrap();
        SplitPlan::new(sp, single, FreeSpace::new(1.0, exec).unwrap(), exec).unwrap()
    }

    fn weights(plan: &SingleLayerPlan, pos: &[[f64; 3]]) -> Vec<f64> {
        let mut ws = plan.workspace();
        let mut w = vec![0.0; pos.len()];
        plan.area_weights_into(pos, &mut w, &mut ws).unwrap();
        w
    }

    fn max_diff(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
        a.iter()
            .zip(b)
            .flat_map(|(x, y)| (0..3).map(move |c| (x[c] - y[c]).abs()))
            .fold(0.0, f64::max)
    }

    #[test]
    fn translating_sphere_in_free_space_for_any_alpha() {
        // Uniform density f on the unit sphere: u = (2/(3 mu)) f on the surface (closed form).
        let p = 12;
        for alpha in [1.0, 1.5, 2.5] {
            let mut plan = free_plan(p, alpha, Parallelism::Rayon);
            let (pos, _) = surface(plan.single_layer(), 0.0, [0.3, -0.2, 0.1]);
            let f = vec![[0.4, -1.0, 0.7]; pos.len()];
            let w = weights(plan.single_layer(), &pos);
            let mut u = vec![[0.0; 3]; pos.len()];
            let info = plan
                .velocity_into(
                    SplitSurface {
                        positions: &pos,
                        forces: &f,
                        weights: &w,
                    },
                    true,
                    &mut u,
                )
                .unwrap();
            assert!(info.global_solved && !info.wall_skipped && info.wall_nodes == 0);
            assert_eq!(info.local_flux, 0.0);
            let exact = f[0].map(|c| 2.0 / 3.0 * c);
            let err = u
                .iter()
                .flat_map(|v| (0..3).map(move |c| (v[c] - exact[c]).abs()))
                .fold(0.0, f64::max);
            // The singular rule is exact to ~1e-12 on a sphere with a degree-0 density; the
            // smooth part's plain rule on the degree-12 grid converges like
            // exp(-(2p)^2/(4 alpha^2)) < 1e-11 at alpha = 2.5: 1e-9 is slack for both.
            assert!(err < 1e-9, "alpha {alpha}: {err:e}");
        }
    }

    #[test]
    fn free_space_split_equals_the_stokeslet_single_layer() {
        let p = 12;
        let single = SingleLayerPlan::new(SingleLayerParams::new(p)).unwrap();
        let (pos, f) = surface(&single, 0.2, [0.0; 3]);
        let mut ws = single.workspace();
        let mut direct = vec![[0.0; 3]; pos.len()];
        single
            .on_surface_into(
                &Stokeslet { mu: 1.0 },
                SurfaceRef {
                    positions: &pos,
                    forces: &f,
                },
                &mut direct,
                &mut ws,
                Parallelism::Rayon,
            )
            .unwrap();
        let scale = direct
            .iter()
            .flat_map(|v| v.iter().map(|c| c.abs()))
            .fold(0.0, f64::max);
        let w = weights(&single, &pos);
        for alpha in [1.0, 2.0] {
            let mut plan = free_plan(p, alpha, Parallelism::Rayon);
            let mut u = vec![[0.0; 3]; pos.len()];
            plan.velocity_into(
                SplitSurface {
                    positions: &pos,
                    forces: &f,
                    weights: &w,
                },
                true,
                &mut u,
            )
            .unwrap();
            // Both use the same singular rule for the Stokeslet part; the difference is the
            // plain rule of the smooth part (exp(-(2p)^2/(4 alpha^2)) ~ 1e-16 at alpha = 2) and
            // the remainder's plain rule in the local part, which cancel to round-off: 1e-10.
            let err = max_diff(&u, &direct);
            assert!(err < 1e-10 * scale, "alpha {alpha}: {:e}", err / scale);
        }
    }

    #[test]
    fn sequential_and_parallel_agree_bitwise_and_lagged_part_is_reused() {
        let p = 8;
        let mut a = free_plan(p, 1.5, Parallelism::Sequential);
        let mut b = free_plan(p, 1.5, Parallelism::Rayon);
        let (pos, f) = surface(a.single_layer(), 0.3, [0.1, 0.0, 0.0]);
        let w = weights(a.single_layer(), &pos);
        let s = SplitSurface {
            positions: &pos,
            forces: &f,
            weights: &w,
        };
        let mut ua = vec![[0.0; 3]; pos.len()];
        let mut ub = ua.clone();
        a.velocity_into(s, true, &mut ua).unwrap();
        b.velocity_into(s, true, &mut ub).unwrap();
        assert_eq!(ua, ub);
        // Moved surface, lagged global part: the smooth part is the old one, the local part new.
        let smooth_old = a.smooth_velocity().unwrap().to_vec();
        let moved: Vec<[f64; 3]> = pos.iter().map(|x| [x[0] + 0.05, x[1], x[2]]).collect();
        let s2 = SplitSurface {
            positions: &moved,
            ..s
        };
        let info = a.velocity_into(s2, false, &mut ua).unwrap();
        assert!(!info.global_solved);
        assert_eq!(a.smooth_velocity().unwrap(), &smooth_old[..]);
        for ((u, l), s) in ua.iter().zip(a.local_velocity()).zip(&smooth_old) {
            assert_eq!(*u, [l[0] + s[0], l[1] + s[1], l[2] + s[2]]);
        }
        // A restored global part is reused the same way.
        b.invalidate_global();
        assert!(b.smooth_velocity().is_none());
        b.set_smooth_velocity(&smooth_old).unwrap();
        b.velocity_into(s2, false, &mut ub).unwrap();
        assert_eq!(ua, ub);
    }

    /// Free space plus wall nodes (periodic in x): exercises the wall correction's reach,
    /// minimum image and skip logic.
    struct Walls {
        inner: FreeSpace,
        points: Vec<[f64; 3]>,
        period: f64,
        last_wall: Vec<[f64; 3]>,
    }

    impl GlobalSolver for Walls {
        fn wall_points(&self) -> &[[f64; 3]] {
            &self.points
        }
        fn solve(
            &mut self,
            alpha: f64,
            forces: PointForces<'_>,
            wall_velocity: &[[f64; 3]],
        ) -> Result<SolveInfo, GgemError> {
            self.last_wall = wall_velocity.to_vec();
            self.inner.solve(alpha, forces, &[])
        }
        fn velocity_into(
            &self,
            targets: &[[f64; 3]],
            out: &mut [[f64; 3]],
        ) -> Result<(), GgemError> {
            self.inner.velocity_into(targets, out)
        }
        fn period(&self) -> [Option<f64>; 3] {
            [Some(self.period), None, None]
        }
    }

    #[test]
    fn wall_correction_is_minus_the_local_part_at_the_nodes_in_reach() {
        let p = 8;
        let alpha = 2.0;
        let sp = SplitParams::from_tolerance(1e-10, alpha, 1.0).unwrap();
        let mut prm = SingleLayerParams::new(p);
        prm.near = SplitPlan::<FreeSpace>::near_params(p);
        let single = SingleLayerPlan::new(prm).unwrap();
        let l = 12.0;
        // A wall y = -1.2 (nodes every 0.25 in x and z) near a unit sphere at the origin, and
        // one node at x = l - 1: its minimum image is 1 from the sphere's centre, in reach.
        let mut points = Vec::new();
        for i in 0..48 {
            for k in 0..16 {
                points.push([-6.0 + 0.25 * i as f64, -1.2, -2.0 + 0.25 * k as f64]);
            }
        }
        points.push([l - 1.0, 0.0, 0.0]);
        let walls = Walls {
            inner: FreeSpace::new(1.0, Parallelism::Rayon).unwrap(),
            points: points.clone(),
            period: l,
            last_wall: Vec::new(),
        };
        let mut plan = SplitPlan::new(sp, single, walls, Parallelism::Rayon).unwrap();
        let (pos, f) = surface(plan.single_layer(), 0.0, [0.0; 3]);
        let w = weights(plan.single_layer(), &pos);
        let mut u = vec![[0.0; 3]; pos.len()];
        let s = SplitSurface {
            positions: &pos,
            forces: &f,
            weights: &w,
        };
        let info = plan.velocity_into(s, true, &mut u).unwrap();
        assert!(!info.wall_skipped);
        assert!((info.wall_gap - 0.0).abs() < 1e-12, "gap {}", info.wall_gap);
        assert!(info.near_nodes > 0 && info.near_nodes <= info.wall_nodes);
        // Independent evaluation: the off-surface rule at the (imaged) nodes within
        // reach, zero elsewhere.
        let mut ws = plan.single_layer().workspace();
        let imaged: Vec<[f64; 3]> = points
            .iter()
            .map(|x| [x[0] - l * (x[0] / l).round(), x[1], x[2]])
            .collect();
        let mut direct = vec![[0.0; 3]; points.len()];
        plan.single_layer()
            .off_surface_into(
                &sp.local(),
                SurfaceRef {
                    positions: &pos,
                    forces: &f,
                },
                &imaged,
                &mut direct,
                &mut ws,
                Parallelism::Rayon,
            )
            .unwrap();
        let wall = plan.global().last_wall.clone();
        let mut in_reach = 0;
        for (i, x) in imaged.iter().enumerate() {
            let r = dist(*x, [0.0; 3]);
            if r - 1.0 <= sp.r_cut + 1e-9 {
                in_reach += 1;
                assert_eq!(wall[i], direct[i].map(|c| -c));
            } else {
                assert_eq!(wall[i], [0.0; 3]);
                // Beyond the reach the local part is below the split tolerance.
                assert!(direct[i].iter().all(|c| c.abs() < 1e-9));
            }
        }
        assert_eq!(in_reach, info.wall_nodes);
        assert!(wall[points.len() - 1] != [0.0; 3]);
        // Far from every node: skipped, all zero.
        let far: Vec<[f64; 3]> = pos.iter().map(|x| [x[0], x[1] + 20.0, x[2]]).collect();
        let info = plan
            .velocity_into(
                SplitSurface {
                    positions: &far,
                    ..s
                },
                true,
                &mut u,
            )
            .unwrap();
        assert!(info.wall_skipped && info.wall_nodes == 0);
        assert!(plan.global().last_wall.iter().all(|v| *v == [0.0; 3]));
    }

    #[test]
    fn bad_inputs_give_typed_errors() {
        let mut plan = free_plan(8, 1.5, Parallelism::Sequential);
        let (pos, f) = surface(plan.single_layer(), 0.0, [0.0; 3]);
        let w = weights(plan.single_layer(), &pos);
        let mut u = vec![[0.0; 3]; pos.len()];
        let short = &w[1..];
        let e = plan.velocity_into(
            SplitSurface {
                positions: &pos,
                forces: &f,
                weights: short,
            },
            true,
            &mut u,
        );
        assert!(matches!(
            e,
            Err(GgemError::LengthMismatch {
                name: "weights",
                ..
            })
        ));
        let mut fb = f.clone();
        fb[3][1] = f64::NAN;
        let e = plan.velocity_into(
            SplitSurface {
                positions: &pos,
                forces: &fb,
                weights: &w,
            },
            true,
            &mut u,
        );
        assert!(matches!(
            e,
            Err(GgemError::NonFinite {
                name: "forces",
                index: 3
            })
        ));
        // A period shorter than twice the reach: every image of the surface within reach of a
        // node contributes, so the correction equals minus the local part summed over the
        // images `x + s L`, `|s| <= 2` (the reach 1 + r_cut ~ 3.9 is below 2 periods); with
        // `L = 2.5` the nearest non-minimum image is ~1.7 from the surface, where the local
        // part is far above round-off.
        let sp = SplitParams::from_tolerance(1e-8, 1.5, 1.0).unwrap();
        let l = 2.5;
        let node = [0.3, -1.5, 0.2];
        let walls = Walls {
            inner: FreeSpace::new(1.0, Parallelism::Sequential).unwrap(),
            points: vec![node],
            period: l,
            last_wall: Vec::new(),
        };
        let single = SingleLayerPlan::new(SingleLayerParams::new(8)).unwrap();
        let mut plan = SplitPlan::new(sp, single, walls, Parallelism::Sequential).unwrap();
        plan.velocity_into(
            SplitSurface {
                positions: &pos,
                forces: &f,
                weights: &w,
            },
            true,
            &mut u,
        )
        .unwrap();
        let images: Vec<[f64; 3]> = (-2..=2)
            .map(|s| [node[0] + s as f64 * l, node[1], node[2]])
            .collect();
        let mut direct = vec![[0.0; 3]; images.len()];
        let mut ws = plan.single_layer().workspace();
        plan.single_layer()
            .off_surface_into(
                &sp.local(),
                SurfaceRef {
                    positions: &pos,
                    forces: &f,
                },
                &images,
                &mut direct,
                &mut ws,
                Parallelism::Sequential,
            )
            .unwrap();
        let expect: [f64; 3] = std::array::from_fn(|k| -direct.iter().map(|d| d[k]).sum::<f64>());
        let got = plan.global().last_wall[0];
        // The images beyond |s| = 1 are out of reach (zero to the split tolerance); the rest are
        // the same evaluations summed in another order: round-off of the O(1) sum.
        for k in 0..3 {
            assert!((got[k] - expect[k]).abs() < 1e-8, "{got:?} vs {expect:?}");
        }
        // More than the minimum image contributes here.
        let side = direct[1]
            .iter()
            .chain(&direct[3])
            .fold(0.0_f64, |m, v| m.max(v.abs()));
        assert!(side > 1e-6, "non-minimum images contribute only {side:e}");
        // FreeSpace has no cross-section for a flux.
        let mut fs = FreeSpace::new(1.0, Parallelism::Sequential).unwrap();
        let e = fs.solve_with_flux(
            1.5,
            PointForces {
                positions: &pos,
                forces: &f,
            },
            &[],
            1.0,
        );
        assert!(matches!(
            e,
            Err(GgemError::InvalidParameter { name: "flux", .. })
        ));
    }
}
