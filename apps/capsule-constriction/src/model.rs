//! What moves the membrane: `dX/dt = u(X)` for every grid point.
//!
//! A [`VelocityModel`] returns the fluid velocity at the membrane points (background flow plus
//! the capsule's own disturbance). Models with a long-range part can keep it between calls:
//! `refresh_global = false` asks them to reuse the last long-range velocity (the lagged-global
//! mechanism of `docs/method.md`); such state must round-trip through
//! [`VelocityModel::save_state`]/[`VelocityModel::load_state`] for bit-exact restarts.
//!
//! The mock models here have closed-form trajectories and test the integrator and the run loop
//! independently of the physics crates.

use crate::error::DriverError;

/// Membrane mechanics at one configuration, for the diagnostics.
#[derive(Clone, Debug, Default)]
pub struct MembraneData {
    /// First principal tension at each grid point (units of `Gs`).
    pub tau1: Vec<f64>,
    /// Second principal tension at each grid point (units of `Gs`).
    pub tau2: Vec<f64>,
    /// Shear (in-plane elastic) energy, units of `Gs a^2`.
    pub energy_shear: f64,
    /// Bending energy, units of `Gs a^2`.
    pub energy_bending: f64,
    /// Spectrally accurate area, when the model has it.
    pub area: Option<f64>,
    /// Spectrally accurate volume, when the model has it.
    pub volume: Option<f64>,
    /// `[tau_maj, tau_iso]` over the continuous surface (units of `Gs`, `crate::extrema`), when
    /// the model has one; `None`: the maxima over the grid points of `tau1`, `tau2` are used.
    pub surface_tension_max: Option<[f64; 2]>,
}

/// Spectrally accurate geometry of the membrane (from the model's own surface representation).
#[derive(Clone, Debug, Default)]
pub struct SpectralDiag {
    /// Surface area.
    pub area: f64,
    /// Enclosed volume.
    pub volume: f64,
    /// Volume centroid.
    pub centroid: [f64; 3],
    /// Volume-centroid velocity `dx_c/dt = (1/V) Int_S (x - x_c)(u . n) dS`.
    pub centroid_velocity: [f64; 3],
    /// Inertia-ellipsoid Taylor deformation in the `x-y` plane.
    pub taylor_d: f64,
    /// Its inclination from `+x`, degrees.
    pub incl_deg: f64,
    /// `z = z_c` section: `(perimeter, enclosed area, bounding-box Taylor parameter)`.
    pub section: Option<(f64, f64, f64)>,
    /// Max/min-radius Taylor deformation `(r_max - r_min)/(r_max + r_min)` of the same section
    /// about the centroid, extremes located on the continuous curve (NaN if no section).
    pub taylor_d_radius: f64,
}

/// The velocity of the membrane points.
pub trait VelocityModel: Send {
    /// Writes the fluid velocity at the points `x` (flattened `[x0, y0, z0, x1, ...]`) at time
    /// `t` into `out` (same layout). `refresh_global = false` allows reusing the last
    /// long-range part.
    fn velocity(
        &mut self,
        t: f64,
        x: &[f64],
        out: &mut [f64],
        refresh_global: bool,
    ) -> Result<(), DriverError>;

    /// Length of the integrated state (default: the grid positions, `3 n_points`).
    fn state_len(&self, n_points: usize) -> usize {
        3 * n_points
    }

    /// Grid positions from the state (a linear map; default identity).
    fn to_grid(&mut self, state: &[f64], grid: &mut [f64]) -> Result<(), DriverError> {
        grid.copy_from_slice(state);
        Ok(())
    }

    /// State (rate) from grid values (the linear left inverse of [`VelocityModel::to_grid`];
    /// default identity).
    fn to_state(&mut self, grid: &[f64], state: &mut [f64]) -> Result<(), DriverError> {
        state.copy_from_slice(grid);
        Ok(())
    }

    /// Factor turning the RMS over state entries into an RMS position (1 for grid states;
    /// `sqrt(N_c / (4 pi))` for orthonormal SH coefficients, `N_c` per component).
    fn error_scale(&self) -> f64 {
        1.0
    }

    /// Tensions and energies at `x` (for the diagnostics; not on the stepping path).
    fn membrane(&mut self, x: &[f64]) -> Result<MembraneData, DriverError> {
        let n = x.len() / 3;
        Ok(MembraneData {
            tau1: vec![0.0; n],
            tau2: vec![0.0; n],
            ..Default::default()
        })
    }

    /// Spectrally accurate geometry at grid positions `x` with membrane velocity `u` (`None`:
    /// the driver's second-order triangulation measures are used).
    fn spectral_diagnostics(
        &mut self,
        _x: &[f64],
        _u: &[f64],
    ) -> Result<Option<SpectralDiag>, DriverError> {
        Ok(None)
    }

    /// Volume centroid of the surface at grid positions `x` from the model's own surface
    /// representation (`None`: the driver's triangulation centroid is used).
    fn centroid(&mut self, _x: &[f64]) -> Result<Option<[f64; 3]>, DriverError> {
        Ok(None)
    }

    /// Section curves of the surface at `x` with the planes `z = 0` (points `(x, y)`), `y = 0`
    /// (points `(x, z)`) and `x = x0` (points `(y, z)`), each a closed curve sampled in order
    /// (empty when the plane misses the surface). `None`: the model has no continuous surface.
    fn plane_sections(
        &mut self,
        _x: &[f64],
        _x0: f64,
    ) -> Result<Option<[Vec<[f64; 2]>; 3]>, DriverError> {
        Ok(None)
    }

    /// Lines for the log: what this model computes and which switches it made.
    fn describe(&self) -> Vec<String>;

    /// Number of long-range (global) solves so far.
    fn global_solves(&self) -> u64 {
        0
    }

    /// Internal state that influences future velocities (e.g. a lagged long-range field).
    fn save_state(&self) -> Vec<f64> {
        Vec::new()
    }

    /// Restores [`VelocityModel::save_state`].
    fn load_state(&mut self, _state: &[f64]) -> Result<(), DriverError> {
        Ok(())
    }

    /// Solver state that influences future velocities only through warm starts and is too
    /// large for the JSON checkpoint (the stored solves of a constriction's Krylov solve),
    /// as bytes; `None`: nothing to keep.
    fn save_solver_state(&self) -> Option<Vec<u8>> {
        None
    }

    /// Restores [`VelocityModel::save_solver_state`].
    fn load_solver_state(&mut self, _bytes: &[u8]) -> Result<(), DriverError> {
        Ok(())
    }

    /// Whether the model distinguishes `refresh_global` (has a lagged long-range part).
    fn has_global_part(&self) -> bool {
        false
    }

    /// Mean velocity `U` of the straight part of the channel at `x` divided by the local
    /// cross-section ratio: the cross-section-averaged flow velocity `V_f(x)`. `None` for
    /// unbounded flows.
    fn mean_flow_velocity(&self, _x: f64) -> Option<f64> {
        None
    }

    /// Log lines about switches made since the last call (e.g. the wall correction turning on).
    fn drain_events(&mut self) -> Vec<String> {
        Vec::new()
    }

    /// Minimum distance from the points to the walls (`None` without walls).
    fn wall_distance(&self, _x: &[f64]) -> Option<f64> {
        None
    }

    /// The fluid velocity at arbitrary points `targets` (off the membrane, inside or outside)
    /// with the membrane at grid positions `x`, into `out`; `Ok(false)` if the model cannot
    /// evaluate its flow off the membrane (then `out` is untouched). For output only: models
    /// may solve their long-range part again for it, which can change later warm-started
    /// solves within their tolerance.
    fn flow_at(
        &mut self,
        _x: &[f64],
        _targets: &[[f64; 3]],
        _out: &mut [[f64; 3]],
    ) -> Result<bool, DriverError> {
        Ok(false)
    }
}

/// Affine flow `u = G x + b`: every point follows `x(t) = exp(G t) x0 + ...` exactly.
#[derive(Clone, Debug)]
pub struct AffineFlow {
    /// Velocity gradient `G[i][j] = d u_i / d x_j`.
    pub gradient: [[f64; 3]; 3],
    /// Uniform part.
    pub offset: [f64; 3],
}

impl AffineFlow {
    /// Simple shear `u = gdot y e_x`.
    pub fn shear(gdot: f64) -> Self {
        AffineFlow {
            gradient: [[0.0, gdot, 0.0], [0.0; 3], [0.0; 3]],
            offset: [0.0; 3],
        }
    }
}

impl VelocityModel for AffineFlow {
    fn velocity(
        &mut self,
        _t: f64,
        x: &[f64],
        out: &mut [f64],
        _r: bool,
    ) -> Result<(), DriverError> {
        let g = &self.gradient;
        for (p, u) in x.chunks_exact(3).zip(out.chunks_exact_mut(3)) {
            for i in 0..3 {
                u[i] = self.offset[i] + g[i][0] * p[0] + g[i][1] * p[1] + g[i][2] * p[2];
            }
        }
        Ok(())
    }
    fn describe(&self) -> Vec<String> {
        vec!["mock model: affine flow u = G x + b (no membrane mechanics)".into()]
    }
}

/// Radial relaxation towards a sphere of radius `radius` around the mean `c` of the points,
/// plus a uniform drift: `u = drift - k (|x - c| - R) (x - c)/|x - c|`. A sphere stays a
/// sphere, its radius follows `r(t) = R + (r0 - R) e^{-k t}` exactly and its centre moves with
/// the drift (`c(t) = c0 + drift t` when nothing is subtracted). Large `k` makes it stiff
/// (eigenvalue `-k`).
///
/// With `lagged_drift`, the drift counts as the "global" part: it is reevaluated only on
/// `refresh_global` and otherwise reused, the way the long-range solve is.
#[derive(Clone, Debug)]
pub struct RadialRelaxation {
    /// Rate `k`.
    pub rate: f64,
    /// Target radius `R`.
    pub radius: f64,
    /// Initial centre.
    pub centre0: [f64; 3],
    /// Translation velocity (a function of time when `drift_omega != 0`).
    pub drift: [f64; 3],
    /// Drift modulation `drift * (1 + 0.5 sin(omega t))`, to give the lagged part an error.
    pub drift_omega: f64,
    /// Treat the drift as a lagged global part.
    pub lagged_drift: bool,
    /// Extrapolate the lagged drift linearly from its last two refreshes
    /// ([`crate::lagged::extrapolate_linear`]) instead of holding the last one.
    pub lag_linear: bool,
    /// The last refreshes of the lagged drift factor.
    solved: crate::lagged::SolveHistory,
    solves: u64,
}

impl RadialRelaxation {
    /// A relaxation with constant drift.
    pub fn new(rate: f64, radius: f64, centre0: [f64; 3], drift: [f64; 3]) -> Self {
        RadialRelaxation {
            rate,
            radius,
            centre0,
            drift,
            drift_omega: 0.0,
            lagged_drift: false,
            lag_linear: false,
            solved: Default::default(),
            solves: 0,
        }
    }

    fn drift_factor(&self, t: f64) -> f64 {
        if self.drift_omega == 0.0 {
            1.0
        } else {
            1.0 + 0.5 * (self.drift_omega * t).sin()
        }
    }

    /// Exact centre at `t` without hold (integral of the drift).
    pub fn centre(&self, t: f64) -> [f64; 3] {
        let s = if self.drift_omega == 0.0 {
            t
        } else {
            t + 0.5 * (1.0 - (self.drift_omega * t).cos()) / self.drift_omega
        };
        [
            self.centre0[0] + self.drift[0] * s,
            self.centre0[1] + self.drift[1] * s,
            self.centre0[2] + self.drift[2] * s,
        ]
    }
}

impl VelocityModel for RadialRelaxation {
    fn velocity(
        &mut self,
        t: f64,
        x: &[f64],
        out: &mut [f64],
        refresh: bool,
    ) -> Result<(), DriverError> {
        let f = if self.lagged_drift {
            let kind = if self.lag_linear {
                crate::scene::GlobalLagKind::Linear
            } else {
                crate::scene::GlobalLagKind::Hold
            };
            let mut lagged = [0.0];
            if !refresh && self.solved.value_at(t, kind, &mut lagged) {
                lagged[0]
            } else {
                let f = self.drift_factor(t);
                self.solved.record(t, &[f]);
                self.solves += 1;
                f
            }
        } else {
            self.solves += 1;
            self.drift_factor(t)
        };
        // Relaxing about the points' mean keeps the closed form under the hold correction too.
        let n = (x.len() / 3) as f64;
        let mut c = [0.0; 3];
        for p in x.chunks_exact(3) {
            for i in 0..3 {
                c[i] += p[i] / n;
            }
        }
        for (p, u) in x.chunks_exact(3).zip(out.chunks_exact_mut(3)) {
            let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
            let r = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            let s = -self.rate * (r - self.radius) / r;
            for i in 0..3 {
                u[i] = f * self.drift[i] + s * d[i];
            }
        }
        Ok(())
    }
    fn describe(&self) -> Vec<String> {
        vec![format!(
            "mock model: radial relaxation (rate {}, radius {}), drift {:?}{}",
            self.rate,
            self.radius,
            self.drift,
            if self.lagged_drift { " (lagged)" } else { "" }
        )]
    }
    fn global_solves(&self) -> u64 {
        self.solves
    }
    fn save_state(&self) -> Vec<f64> {
        // [solves, then (t, factor) of each kept refresh, oldest first].
        let mut v = vec![self.solves as f64];
        for (t, f) in self.solved.solves() {
            v.extend([t, f[0]]);
        }
        v
    }
    fn load_state(&mut self, s: &[f64]) -> Result<(), DriverError> {
        match s {
            [n, rest @ ..] if rest.len() <= 4 && rest.len() % 2 == 0 => {
                self.solves = *n as u64;
                self.solved.clear();
                for c in rest.chunks_exact(2) {
                    self.solved.record(c[0], &c[1..]);
                }
                Ok(())
            }
            _ => Err(DriverError::Checkpoint {
                path: "(model state)".into(),
                reason: format!("expected 1, 3 or 5 values, got {}", s.len()),
            }),
        }
    }
    fn has_global_part(&self) -> bool {
        self.lagged_drift
    }
    fn mean_flow_velocity(&self, _x: f64) -> Option<f64> {
        Some(self.drift[0].abs().max(1e-300))
    }
}
