//! A capsule in a channel: `u(X) = u_bg(X) + Int_S G_wall(X, y) . f(y) dS_y`, the background flow
//! of the geometry at the scene's mean velocity plus the GGEM split plan over the
//! `channel-stokes` solver (local part, near-singular wall correction, flux compensation so
//! that the background alone carries the flow rate, global solve: one call).

use channel_stokes::{ChannelField, ChannelSolver};
use ggem_stokes::{SplitInfo, SplitPlan};
use std::sync::Arc;

use crate::error::DriverError;
use crate::lagged::{GlobalLag, restore_smooth, save_smooth};
use crate::mechanics::{CapsuleMechanics, spectral_state_methods};
use crate::model::{MembraneData, SpectralDiag, VelocityModel};

/// Capsule in a channel: background flow + the split plan over the channel solver.
pub struct ChannelModel {
    mech: CapsuleMechanics,
    split: SplitPlan<ChannelSolver>,
    lag: GlobalLag,
    background: ChannelField,
    geometry: Arc<channel_geometry::Channel>,
    vel: Vec<[f64; 3]>,
    bg: Vec<[f64; 3]>,
    wall_skipped: Option<bool>,
    /// Straight walls (no coordinate map).
    flat: bool,
    u_mean: f64,
    solves: u64,
    gmres_iterations: u64,
    events: Vec<String>,
}

impl ChannelModel {
    /// The model of membrane mechanics `mech` in `geometry` (straight walls: `flat`) at mean
    /// velocity `u_mean`: `background` (solved for `u_mean`) plus `split`
    /// (`ChannelModel::new` composes them from a scene).
    pub fn assemble(
        mech: CapsuleMechanics,
        split: SplitPlan<ChannelSolver>,
        background: ChannelField,
        geometry: Arc<channel_geometry::Channel>,
        flat: bool,
        u_mean: f64,
    ) -> Self {
        let n = mech.positions.len();
        ChannelModel {
            mech,
            split,
            lag: GlobalLag::new(crate::scene::GlobalLagKind::Hold),
            background,
            geometry,
            vel: vec![[0.0; 3]; n],
            bg: vec![[0.0; 3]; n],
            wall_skipped: None,
            flat,
            u_mean,
            solves: 0,
            gmres_iterations: 0,
            events: Vec::new(),
        }
    }

    /// The model with the lag rule `kind` for the global part between refreshes.
    pub fn with_global_lag(mut self, kind: crate::scene::GlobalLagKind) -> Self {
        self.lag = GlobalLag::new(kind);
        self
    }

    /// Log lines of one split evaluation: the wall correction switching, a stagnated solve.
    fn record(&mut self, info: &SplitInfo) {
        if !info.global_solved {
            return;
        }
        self.solves += 1;
        self.gmres_iterations += info.solve.iterations as u64;
        if self.wall_skipped != Some(info.wall_skipped) {
            let plan = channel_geometry::WallDistancePlan::new(&self.geometry);
            let (eps, _) = plan.min_wall_distance(&self.mech.positions);
            self.events.push(if info.wall_skipped {
                format!(
                    "wall correction off: capsule {eps:.3} from the walls (every wall node \
                     farther than {:.3} from its bounding sphere)",
                    info.wall_gap
                )
            } else {
                format!(
                    "wall correction on: capsule {eps:.3} from the walls ({} wall nodes in reach)",
                    info.wall_nodes
                )
            });
            self.wall_skipped = Some(info.wall_skipped);
        }
        let params = self.split.global().params();
        let (tol, accept) = (params.tol, params.accept_residual);
        if info.solve.residual > tol {
            self.events.push(format!(
                "global solve stagnated: relative residual {:.2e} after {} iterations \
                 (tol {tol:e}, accepted up to {accept:e})",
                info.solve.residual, info.solve.iterations
            ));
        }
    }
}

impl VelocityModel for ChannelModel {
    fn velocity(
        &mut self,
        t: f64,
        x: &[f64],
        out: &mut [f64],
        refresh_global: bool,
    ) -> Result<(), DriverError> {
        let surface = self.mech.surface(x)?;
        let info =
            self.lag
                .velocity_into(&mut self.split, surface, t, refresh_global, &mut self.vel)?;
        self.record(&info);
        // The background is evaluated like the global part (the solver's interpolation).
        let how = self.split.global().params().interpolation;
        self.background
            .velocity_into(&self.mech.positions, &mut self.bg, how)?;
        for (j, (b, v)) in self.bg.iter().zip(&self.vel).enumerate() {
            for k in 0..3 {
                out[3 * j + k] = b[k] + v[k];
            }
        }
        Ok(())
    }
    spectral_state_methods!();
    fn describe(&self) -> Vec<String> {
        let sp = self.split.split_params();
        let g = &self.geometry;
        let mut v = vec![
            format!(
                "{}: {}; background flow from channel-stokes at the scene's mean velocity",
                if g.spanwise == channel_geometry::Spanwise::Walls {
                    "square duct (side walls at z = +-D/2, Chebyshev across the width)"
                } else {
                    "channel (periodic in z)"
                },
                if self.flat {
                    "straight walls: direct flat solve, no coordinate map"
                } else {
                    "constriction: mapped walls (coordinate map + GMRES)"
                }
            ),
            format!(
                "GGEM split plan: alpha = {}, local cut-off {:.3}; local part by singular \
                 quadrature, wall correction by near-singular quadrature (upsample {}) at the \
                 {} wall nodes in reach, local flux compensated, global part by channel-stokes",
                sp.alpha,
                sp.r_cut,
                self.split.single_layer().params().near.upsample,
                self.split.wall_velocity().len()
            ),
        ];
        let solver = self.split.global();
        if let Some((kind, bytes)) = solver.preconditioner_choice() {
            let budget = solver.params().preconditioner_memory;
            v.push(match kind {
                channel_stokes::MappedPreconditioner::FiniteDifference => format!(
                    "global solve preconditioner: finite differences per spanwise wavenumber \
                     ({:.2} GB of factors, within resolution.preconditioner_memory_gb = {})",
                    bytes / 1e9,
                    budget / 1e9
                ),
                channel_stokes::MappedPreconditioner::FlatMeanGap => format!(
                    "global solve preconditioner: flat channel at the mean gap (the \
                     finite-difference factors would take {:.2} GB > \
                     resolution.preconditioner_memory_gb = {}; 2-5x the iterations)",
                    bytes / 1e9,
                    budget / 1e9
                ),
            });
        }
        v.extend(self.mech.describe());
        v
    }
    fn global_solves(&self) -> u64 {
        self.solves
    }
    fn has_global_part(&self) -> bool {
        true
    }
    fn save_state(&self) -> Vec<f64> {
        // [solves, GMRES iterations, lagged global part (crate::lagged)].
        let mut s = vec![self.solves as f64, self.gmres_iterations as f64];
        self.lag.save(&self.split, &mut s);
        s
    }
    fn load_state(&mut self, s: &[f64]) -> Result<(), DriverError> {
        if s.len() >= 2 {
            self.solves = s[0] as u64;
            self.gmres_iterations = s[1] as u64;
        }
        self.lag.restore(&mut self.split, &s[s.len().min(2)..])
    }
    fn save_solver_state(&self) -> Option<Vec<u8>> {
        self.split.global().warm_start().map(|w| w.to_bytes())
    }
    fn load_solver_state(&mut self, bytes: &[u8]) -> Result<(), DriverError> {
        let warm = channel_stokes::WarmStart::from_bytes(bytes)?;
        Ok(self.split.global_mut().set_warm_start(&warm)?)
    }
    fn mean_flow_velocity(&self, x: f64) -> Option<f64> {
        let q = self.geometry.flow_rate_for_mean_velocity(self.u_mean);
        Some(self.geometry.mean_velocity(q, x))
    }
    fn wall_distance(&self, x: &[f64]) -> Option<f64> {
        // Over the continuous SH surface (crate::extrema), not only the grid points.
        crate::extrema::surface_wall_distance(&self.geometry, self.mech.degree(), x).ok()
    }
    fn drain_events(&mut self) -> Vec<String> {
        std::mem::take(&mut self.events)
    }
    fn flow_at(
        &mut self,
        x: &[f64],
        targets: &[[f64; 3]],
        out: &mut [[f64; 3]],
    ) -> Result<bool, DriverError> {
        // The lagged global part of the run must survive this extra solve.
        let mut saved = Vec::new();
        save_smooth(&self.split, &mut saved);
        let surface = self.mech.surface(x)?;
        let info = self.split.field_into(surface, targets, out, true);
        restore_smooth(&mut self.split, &saved)?;
        info?;
        let mut bg = vec![[0.0; 3]; targets.len()];
        let how = self.split.global().params().interpolation;
        self.background.velocity_into(targets, &mut bg, how)?;
        for (o, b) in out.iter_mut().zip(&bg) {
            for k in 0..3 {
                o[k] += b[k];
            }
        }
        Ok(true)
    }
}
