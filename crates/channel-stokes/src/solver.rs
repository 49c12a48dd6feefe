//! The channel Stokes solver: plan once, then spread / set walls / solve / evaluate many times.

use crate::duct::DuctEngine;
use crate::duct_mapped::DuctMapped;
use crate::engine::FlatEngine;
use crate::field::{ChannelField, Interpolation};
use crate::grid::Grid;
use crate::mapped::Mapped;
use crate::params::{ChannelSolverParams, MappedPreconditioner, SolveInfo};
use crate::warm::WarmStart;
use crate::{ChannelError, spread};
use channel_geometry::{Channel, Spanwise};
use ggem_stokes::{GgemError, GlobalSolver, PointForces};
use std::sync::Arc;

/// What solves: the periodic channel (flat direct solve, optionally inside the mapped GMRES) or
/// the straight duct.
#[derive(Clone, Debug)]
#[allow(
    clippy::large_enum_variant,
    reason = "one backend per solver, never moved in a hot path"
)]
enum Backend {
    Channel {
        engine: FlatEngine,
        mapped: Option<Box<Mapped>>,
    },
    Duct {
        engine: Box<DuctEngine>,
        mapped: Option<Box<DuctMapped>>,
    },
}

/// Spectral Stokes solver in a channel periodic in `x` and `z`, or in a straight square duct
/// (see the crate doc).
#[derive(Clone, Debug)]
pub struct ChannelSolver {
    params: ChannelSolverParams,
    grid: Grid,
    backend: Backend,
    /// Physical force density `[fx, fy, fz]` on the grid.
    force: [Vec<f64>; 3],
    /// Wall velocities in [`ChannelSolver::wall_points`] order.
    wall_velocity: Vec<[f64; 3]>,
    wall_points: Vec<[f64; 3]>,
    /// Grid index of each wall point.
    wall_index: Vec<usize>,
    /// Outflow quadrature weights of the wall points ([`wall_outflow_weights`]).
    wall_outflow: Vec<[f64; 3]>,
    rhs: [Vec<f64>; 4],
    field: ChannelField,
    solved: bool,
}

impl ChannelSolver {
    /// Plans a solver for `channel` (flat walls: direct solve; otherwise mapped + GMRES). For a
    /// duct (`Spanwise::Walls`) the flat-duct mode factors (`nx/2` wavenumbers, four parity
    /// blocks each) are computed here, on the rayon pool if `params.parallel`; deformed duct
    /// walls are solved by the mapped duct operator preconditioned with them (mean gap).
    pub fn new(channel: Arc<Channel>, params: ChannelSolverParams) -> Result<Self, ChannelError> {
        if !(params.tol > 0.0 && params.tol < 1.0) {
            return Err(ChannelError::InvalidParameter {
                name: "tol",
                got: params.tol,
                expected: "0 < tol < 1",
            });
        }
        if !(params.spread_tol > 0.0 && params.spread_tol < 1.0) {
            return Err(ChannelError::InvalidParameter {
                name: "spread_tol",
                got: params.spread_tol,
                expected: "0 < spread_tol < 1",
            });
        }
        let duct = channel.spanwise == Spanwise::Walls;
        let grid = Grid::new(channel, params.nx, params.ny, params.nz)?;
        let backend = if duct {
            let gap = if grid.flat {
                grid.inlet_gap()
            } else {
                grid.mean_gap()
            };
            let engine = Box::new(DuctEngine::new(&grid, gap, params.parallel)?);
            let mapped = if grid.flat {
                None
            } else {
                Some(Box::new(DuctMapped::new(&grid, &engine)?))
            };
            Backend::Duct { engine, mapped }
        } else {
            let gap = if grid.flat {
                grid.inlet_gap()
            } else {
                grid.mean_gap()
            };
            let engine = FlatEngine::new(&grid, gap, params.parallel)?;
            let mapped = if grid.flat {
                None
            } else {
                Some(Box::new(Mapped::new(&grid)?))
            };
            Backend::Channel { engine, mapped }
        };
        let n = grid.len();
        let mut wall_index = Vec::with_capacity(2 * grid.nx * grid.nz);
        for iy in [grid.ny - 1, 0] {
            for ix in 0..grid.nx {
                for iz in 0..grid.nz {
                    wall_index.push(grid.index(ix, iy, iz));
                }
            }
        }
        if duct {
            // Side walls z = -D/2 (iz = nz-1), then z = +D/2 (iz = 0), without the corner nodes
            // (already on the bottom and top walls).
            for iz in [grid.nz - 1, 0] {
                for ix in 0..grid.nx {
                    for iy in 1..grid.ny - 1 {
                        wall_index.push(grid.index(ix, iy, iz));
                    }
                }
            }
        }
        let wall_points: Vec<[f64; 3]> = wall_index
            .iter()
            .map(|&k| {
                let (ix, r) = (k / (grid.ny * grid.nz), k % (grid.ny * grid.nz));
                grid.node(ix, r / grid.nz, r % grid.nz)
            })
            .collect();
        Ok(Self {
            params,
            backend,
            force: std::array::from_fn(|_| vec![0.0; n]),
            wall_velocity: vec![[0.0; 3]; wall_points.len()],
            wall_outflow: wall_outflow_weights(&grid, wall_points.len()),
            wall_points,
            wall_index,
            rhs: std::array::from_fn(|_| vec![0.0; n]),
            field: ChannelField::zeros(grid.clone()),
            grid,
            solved: false,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &ChannelSolverParams {
        &self.params
    }

    /// The grid.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Number of distinct `k^2` whose mode factors are stored (duct: wavenumbers `|kx|`).
    pub fn factor_count(&self) -> usize {
        match &self.backend {
            Backend::Channel { engine, .. } => engine.modes.factor_count(),
            Backend::Duct { engine, .. } => engine.modes.factor_count(),
        }
    }

    /// Assembled nonzeros, wall seconds (assembly and factorization) and stored factor bytes of
    /// the finite-difference preconditioner of a deformed `z`-periodic channel, once the first
    /// solve has built it.
    pub fn preconditioner_build(&self) -> Option<(usize, f64, f64)> {
        match &self.backend {
            Backend::Channel {
                mapped: Some(m), ..
            } => m.fd_build(),
            _ => None,
        }
    }

    /// The right preconditioner a deformed `z`-periodic channel's solve uses, with the
    /// finite-difference factors' estimated bytes (the memory rule of
    /// [`ChannelSolverParams::preconditioner_memory`]); `None` for straight walls (a direct
    /// solve) and for the duct (its flat preconditioner).
    pub fn preconditioner_choice(&self) -> Option<(MappedPreconditioner, f64)> {
        match &self.backend {
            Backend::Channel {
                mapped: Some(_), ..
            } => {
                let bytes = crate::mapped_fd::MappedFd::estimated_bytes(&self.grid);
                let kind = crate::mapped::effective_preconditioner(&self.grid, &self.params);
                Some((kind, bytes))
            }
            _ => None,
        }
    }

    /// `true` for a duct (side walls at `z = +-D/2`).
    pub fn is_duct(&self) -> bool {
        matches!(self.backend, Backend::Duct { .. })
    }

    /// Wall nodes: bottom wall `(ix, iz)` row-major, then the top wall; for a duct then the side
    /// wall `z = -D/2` (`(ix, iy)` row-major, `iy = 1..ny-1`: corners belong to the bottom and
    /// top walls), then the side wall `z = +D/2`.
    pub fn wall_points(&self) -> &[[f64; 3]] {
        &self.wall_points
    }

    /// Mutable grid force density component `c` (physical layout `(ix * ny + iy) * nz + iz`).
    pub fn force_mut(&mut self, c: usize) -> &mut [f64] {
        &mut self.force[c]
    }

    /// Sets the force density from a function of position.
    pub fn set_force_with(&mut self, f: impl Fn([f64; 3]) -> [f64; 3]) {
        let g = &self.grid;
        for ix in 0..g.nx {
            for iy in 0..g.ny {
                for iz in 0..g.nz {
                    let v = f(g.node(ix, iy, iz));
                    let k = g.index(ix, iy, iz);
                    for c in 0..3 {
                        self.force[c][k] = v[c];
                    }
                }
            }
        }
    }

    /// Replaces the force density by the GGEM-smoothed point forces (width `1/alpha`).
    pub fn spread_forces(
        &mut self,
        alpha: f64,
        forces: PointForces<'_>,
    ) -> Result<(), ChannelError> {
        if !(alpha.is_finite() && alpha > 0.0) {
            return Err(ChannelError::InvalidParameter {
                name: "alpha",
                got: alpha,
                expected: "finite and > 0",
            });
        }
        if forces.positions.len() != forces.forces.len() {
            return Err(ChannelError::LengthMismatch {
                name: "forces",
                expected: forces.positions.len(),
                got: forces.forces.len(),
            });
        }
        for (name, arr) in [("positions", forces.positions), ("forces", forces.forces)] {
            if let Some(i) = arr.iter().flatten().position(|v| !v.is_finite()) {
                return Err(ChannelError::NonFinite { name, index: i });
            }
        }
        for f in &mut self.force {
            f.fill(0.0);
        }
        spread::spread_into(
            &self.grid,
            alpha,
            self.params.spread_tol,
            forces.positions,
            forces.forces,
            &mut self.force,
        );
        Ok(())
    }

    /// Sets the wall velocities (in [`ChannelSolver::wall_points`] order).
    pub fn set_wall_velocity(&mut self, v: &[[f64; 3]]) -> Result<(), ChannelError> {
        if v.len() != self.wall_points.len() {
            return Err(ChannelError::LengthMismatch {
                name: "wall_velocity",
                expected: self.wall_points.len(),
                got: v.len(),
            });
        }
        if let Some(i) = v.iter().flatten().position(|x| !x.is_finite()) {
            return Err(ChannelError::NonFinite {
                name: "wall_velocity",
                index: i,
            });
        }
        self.wall_velocity.copy_from_slice(v);
        Ok(())
    }

    /// Sets the wall velocities from a function of the wall point.
    pub fn set_wall_velocity_with(&mut self, f: impl Fn([f64; 3]) -> [f64; 3]) {
        for (w, p) in self.wall_velocity.iter_mut().zip(&self.wall_points) {
            *w = f(*p);
        }
    }

    /// Solves for the velocity with the current force and wall velocities, imposing the volume
    /// flux `flux` through every plane `x = const` (one spanwise period) and zero net spanwise
    /// flux.
    pub fn solve(&mut self, flux: f64) -> Result<SolveInfo, ChannelError> {
        let ny = self.grid.ny;
        self.field.invalidate();
        for c in 0..3 {
            self.rhs[c].copy_from_slice(&self.force[c]);
        }
        for (v, &k) in self.wall_velocity.iter().zip(&self.wall_index) {
            for c in 0..3 {
                self.rhs[c][k] = v[c];
            }
        }
        let (engine, mapped) = match &mut self.backend {
            Backend::Duct { engine, mapped } => {
                let [a, b, c, _] = &self.rhs;
                if let Some(mp) = mapped.as_mut() {
                    let info = mp.solve(engine, [a, b, c], flux, &self.params, &mut self.field)?;
                    self.solved = true;
                    return Ok(info);
                }
                let gx = engine.solve([a, b, c], flux, &mut self.field.phys);
                for c in 0..3 {
                    self.field.spec[c].copy_from_slice(&engine.ss[c]);
                }
                self.field.gradient = [gx, 0.0];
                self.solved = true;
                return Ok(SolveInfo {
                    iterations: 0,
                    residual: 0.0,
                    pressure_gradient: [gx, 0.0],
                });
            }
            Backend::Channel { engine, mapped } => (engine, mapped),
        };
        let info = if let Some(mp) = mapped.as_mut() {
            mp.solve(
                &self.grid,
                engine,
                &self.rhs,
                flux,
                &self.params,
                &mut self.field,
            )?
        } else {
            let [a, b, c, d] = &self.rhs;
            let grad = engine.solve(
                ny,
                [a, b, c, d],
                true,
                [flux, 0.0],
                &mut self.field.phys,
                true,
            );
            for c in 0..3 {
                self.field.spec[c].copy_from_slice(&engine.ss[c]);
            }
            self.field.gradient = grad;
            SolveInfo {
                iterations: 0,
                residual: 0.0,
                pressure_gradient: grad,
            }
        };
        self.solved = true;
        Ok(info)
    }

    /// Runs only the `x`-`z` transforms a flat solve performs (3 forward, 4 inverse) on the
    /// current data: the baseline of the "solve cost / transform cost" ratio in the benches
    /// (duct: the `x` transforms).
    #[doc(hidden)]
    pub fn transforms_only(&mut self) {
        let ny = self.grid.ny;
        let engine = match &mut self.backend {
            Backend::Duct { engine, .. } => {
                engine.transforms_only(&self.force, &mut self.field.phys);
                return;
            }
            Backend::Channel { engine, .. } => engine,
        };
        for c in 0..3 {
            engine
                .fft
                .forward(ny, &self.force[c], &mut engine.rs[c], &mut engine.xs);
        }
        for c in 0..4 {
            engine.work.copy_from_slice(&engine.ss[c]);
            engine.fft.inverse(
                ny,
                &mut engine.work,
                &mut self.field.phys[c],
                &mut engine.xs,
            );
        }
    }

    /// The solves the next one starts from (deformed walls; `ChannelSolverParams::warm_start`):
    /// keep it with a checkpoint and give it back with [`ChannelSolver::set_warm_start`] to
    /// continue bit for bit. `None` for straight walls (direct solve, nothing is kept).
    pub fn warm_start(&self) -> Option<WarmStart> {
        let pairs = match &self.backend {
            Backend::Channel {
                mapped: Some(mp), ..
            } => mp.warm_start(),
            Backend::Duct {
                mapped: Some(mp), ..
            } => mp.warm_start(),
            _ => return None,
        };
        Some(WarmStart { pairs })
    }

    /// Restores [`ChannelSolver::warm_start`] of a solver of the same channel, grid and
    /// parameters. Errors: vectors of another length or non-finite entries; stored solves for
    /// a solver with straight walls.
    pub fn set_warm_start(&mut self, warm: &WarmStart) -> Result<(), ChannelError> {
        let pairs = warm.pairs.clone();
        match &mut self.backend {
            Backend::Channel {
                engine,
                mapped: Some(mp),
            } => mp.set_warm_start(&self.grid, engine, &self.params, pairs),
            Backend::Duct {
                mapped: Some(mp), ..
            } => mp.set_warm_start(pairs),
            _ if pairs.is_empty() => Ok(()),
            _ => Err(ChannelError::WarmStart {
                reason: "stored solves for straight walls (a direct solve keeps none)".into(),
            }),
        }
    }

    /// The field of the last solve.
    pub fn field(&self) -> &ChannelField {
        &self.field
    }

    /// Velocity of the last solve at `targets`.
    pub fn velocity_with(
        &self,
        targets: &[[f64; 3]],
        out: &mut [[f64; 3]],
        how: Interpolation,
    ) -> Result<(), ChannelError> {
        self.field.velocity_into(targets, out, how)
    }

    /// Background flow of this geometry at mean velocity `u_mean` in the inlet cross-section
    /// (plane Poiseuille for a straight channel, the discrete square-duct Poiseuille flow for
    /// the duct, the solver's own solution otherwise), with no force and no-slip walls: flux
    /// `u_mean * gap * depth`. Returns the frozen field (cache it per scene).
    pub fn background(&mut self, u_mean: f64) -> Result<(ChannelField, SolveInfo), ChannelError> {
        for f in &mut self.force {
            f.fill(0.0);
        }
        self.wall_velocity.fill([0.0; 3]);
        let flux = u_mean * self.grid.inlet_gap() * self.grid.depth;
        let info = self.solve(flux)?;
        Ok((self.field.clone(), info))
    }
}

/// Outflow weights of the wall nodes: `a_i` with `Int_walls u . n dA ~ sum_i a_i . u_i`
/// (`n` out of the fluid; trapezoid in `x` and in a periodic `z`, Clenshaw-Curtis across a
/// duct's width and height, the walls' slopes in `n dA`). Duct corner nodes carry the parts
/// of both walls they belong to. Grid-only: computed once per solver.
fn wall_outflow_weights(g: &Grid, n_wall: usize) -> Vec<[f64; 3]> {
    let (nx, ny, nz) = (g.nx, g.ny, g.nz);
    let dx = g.dx();
    let duct = g.is_duct();
    let wz: Vec<f64> = if duct {
        crate::cheb::clenshaw_curtis(nz)
            .iter()
            .map(|w| 0.5 * g.depth * w)
            .collect()
    } else {
        vec![g.dz(); nz]
    };
    let wy = crate::cheb::clenshaw_curtis(ny);
    let mut a = Vec::with_capacity(n_wall);
    // Bottom (iy = ny-1) then top (iy = 0), `(ix, iz)` row-major, as in `new`.
    for (iy, sign) in [(ny - 1, -1.0), (0, 1.0)] {
        for ix in 0..nx {
            let slope = if iy == 0 {
                g.top[ix][1]
            } else {
                g.bottom[ix][1]
            };
            let half_gap = 0.5 * (g.top[ix][0] - g.bottom[ix][0]);
            for iz in 0..nz {
                // n dA = sign (-y', 1, 0) dx dz on y = y_wall(x).
                let w = dx * wz[iz];
                let mut v = [-sign * slope * w, sign * w, 0.0];
                if duct && (iz == 0 || iz == nz - 1) {
                    let side = if iz == 0 { 1.0 } else { -1.0 };
                    v[2] += side * dx * half_gap * wy[iy];
                }
                a.push(v);
            }
        }
    }
    if duct {
        // Side wall z = -D/2 (iz = nz-1), then z = +D/2 (iz = 0).
        for side in [-1.0, 1.0] {
            for ix in 0..nx {
                let half_gap = 0.5 * (g.top[ix][0] - g.bottom[ix][0]);
                for iy in 1..ny - 1 {
                    a.push([0.0, 0.0, side * dx * half_gap * wy[iy]]);
                }
            }
        }
    }
    a
}

impl GlobalSolver for ChannelSolver {
    fn wall_points(&self) -> &[[f64; 3]] {
        &self.wall_points
    }

    /// Zero flux on the smooth part (see [`GlobalSolver::solve_with_flux`] for the GGEM split).
    fn solve(
        &mut self,
        alpha: f64,
        forces: PointForces<'_>,
        wall_velocity: &[[f64; 3]],
    ) -> Result<ggem_stokes::SolveInfo, GgemError> {
        self.solve_with_flux(alpha, forces, wall_velocity, 0.0)
    }

    fn velocity_into(&self, targets: &[[f64; 3]], out: &mut [[f64; 3]]) -> Result<(), GgemError> {
        Ok(self
            .field
            .velocity_into(targets, out, self.params.interpolation)?)
    }

    /// Periodic in `x`; in `z` too unless the channel is a duct.
    fn period(&self) -> [Option<f64>; 3] {
        let z = (!self.is_duct()).then_some(self.grid.depth);
        [Some(self.grid.length), None, z]
    }

    /// `(1/L) Int_walls (x - x_c) u_local . n dA` with `u_local = -wall_velocity`, `x` the
    /// image of the wall node nearest to `centre[0]` (the trait's formula) and the quadrature
    /// of the grid's wall nodes (trapezoid in `x` and periodic `z`, Clenshaw-Curtis across a
    /// duct). Accurate when the grid resolves the wall correction along the wall, which the
    /// global solve needs anyway.
    fn local_mean_flux(&self, wall_velocity: &[[f64; 3]], centre: [f64; 3]) -> f64 {
        if wall_velocity.len() != self.wall_points.len() {
            return f64::NAN;
        }
        if wall_velocity.iter().all(|v| *v == [0.0; 3]) {
            return 0.0;
        }
        let l = self.grid.length;
        let mut m = 0.0;
        for ((p, a), v) in self
            .wall_points
            .iter()
            .zip(&self.wall_outflow)
            .zip(wall_velocity)
        {
            let mut dx = p[0] - centre[0];
            dx -= l * (dx / l).round();
            m -= dx * (a[0] * v[0] + a[1] * v[1] + a[2] * v[2]);
        }
        m / l
    }

    fn solve_with_flux(
        &mut self,
        alpha: f64,
        forces: PointForces<'_>,
        wall_velocity: &[[f64; 3]],
        flux: f64,
    ) -> Result<ggem_stokes::SolveInfo, GgemError> {
        if !flux.is_finite() {
            return Err(GgemError::InvalidParameter {
                name: "flux",
                value: flux,
                allowed: "finite",
            });
        }
        self.spread_forces(alpha, forces)?;
        self.set_wall_velocity(wall_velocity)?;
        Ok(ChannelSolver::solve(self, flux)?.into())
    }
}
