//! Unbounded simple shear: `u(X) = gdot y e_x + Int_S G(X, y) . f(y) dS_y` with the free-space
//! single layer, either the Stokeslet by on-surface singular quadrature or the GGEM split plan
//! over `FreeSpace` (whose global part `resolution.global_every` can lag).

use ggem_stokes::single_layer::{Parallelism, SingleLayerPlan, SingleLayerWorkspace, SurfaceRef};
use ggem_stokes::{FreeSpace, SplitPlan, Stokeslet};

use crate::error::DriverError;
use crate::lagged::GlobalLag;
use crate::mechanics::{CapsuleMechanics, spectral_state_methods};
use crate::model::{MembraneData, SpectralDiag, VelocityModel};

/// How the free-space single layer is evaluated.
pub enum FreeSpaceFluid {
    /// The Stokeslet with the on-surface singular quadrature.
    Direct(Box<(SingleLayerPlan, SingleLayerWorkspace)>),
    /// The GGEM split with the closed-form smooth part (its global part can be lagged).
    Split(Box<SplitPlan<FreeSpace>>),
}

/// Unbounded simple shear `u = gdot y e_x` plus the free-space single layer.
pub struct ShearModel {
    mech: CapsuleMechanics,
    fluid: FreeSpaceFluid,
    gdot: f64,
    lag: GlobalLag,
    vel: Vec<[f64; 3]>,
    solves: u64,
}

impl ShearModel {
    /// The model of membrane mechanics `mech` in shear of rate `gdot` through `fluid`
    /// (`ShearModel::new` composes them from a scene).
    pub fn assemble(mech: CapsuleMechanics, fluid: FreeSpaceFluid, gdot: f64) -> Self {
        let n = mech.positions.len();
        ShearModel {
            mech,
            fluid,
            gdot,
            lag: GlobalLag::new(crate::scene::GlobalLagKind::Hold),
            vel: vec![[0.0; 3]; n],
            solves: 0,
        }
    }

    /// The model with the lag rule `kind` for the split's global part between refreshes.
    pub fn with_global_lag(mut self, kind: crate::scene::GlobalLagKind) -> Self {
        self.lag = GlobalLag::new(kind);
        self
    }
}

impl VelocityModel for ShearModel {
    fn velocity(
        &mut self,
        t: f64,
        x: &[f64],
        out: &mut [f64],
        refresh_global: bool,
    ) -> Result<(), DriverError> {
        let surface = self.mech.surface(x)?;
        match &mut self.fluid {
            FreeSpaceFluid::Direct(plan) => {
                let (sl, ws) = &mut **plan;
                let surface = SurfaceRef {
                    positions: surface.positions,
                    forces: surface.forces,
                };
                sl.on_surface_into(
                    &Stokeslet { mu: 1.0 },
                    surface,
                    &mut self.vel,
                    ws,
                    Parallelism::Rayon,
                )?;
                self.solves += 1;
            }
            FreeSpaceFluid::Split(plan) => {
                let info =
                    self.lag
                        .velocity_into(plan, surface, t, refresh_global, &mut self.vel)?;
                self.solves += u64::from(info.global_solved);
            }
        }
        for (j, v) in self.vel.iter().enumerate() {
            out[3 * j] = self.gdot * x[3 * j + 1] + v[0];
            out[3 * j + 1] = v[1];
            out[3 * j + 2] = v[2];
        }
        Ok(())
    }

    spectral_state_methods!();
    fn describe(&self) -> Vec<String> {
        let mut v = vec![format!(
            "unbounded simple shear u = {} y e_x; no walls: no mesh, no wall correction",
            self.gdot
        )];
        v.extend(self.mech.describe());
        v.push(match &self.fluid {
            FreeSpaceFluid::Direct(_) => {
                "single layer: free-space Stokeslet, on-surface singular quadrature".into()
            }
            FreeSpaceFluid::Split(s) => format!(
                "single layer: GGEM split plan, alpha = {}: LocalStokeslet (singular quadrature) \
                 + FreeSpace smooth part",
                s.split_params().alpha
            ),
        });
        v
    }
    fn global_solves(&self) -> u64 {
        self.solves
    }
    fn has_global_part(&self) -> bool {
        matches!(self.fluid, FreeSpaceFluid::Split(_))
    }
    fn save_state(&self) -> Vec<f64> {
        // [solves, lagged smooth velocity (split mode)].
        let mut s = vec![self.solves as f64];
        if let FreeSpaceFluid::Split(plan) = &self.fluid {
            self.lag.save(plan, &mut s);
        }
        s
    }
    fn load_state(&mut self, s: &[f64]) -> Result<(), DriverError> {
        if let Some(first) = s.first() {
            self.solves = *first as u64;
        }
        if let FreeSpaceFluid::Split(plan) = &mut self.fluid {
            self.lag.restore(plan, &s[s.len().min(1)..])?;
        }
        Ok(())
    }
}
