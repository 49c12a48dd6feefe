//! Composition of the physics crates into a [`VelocityModel`] for a scene: scene -> model, and
//! the background flow.
//!
//! State: the degree-`p` orthonormal SH coefficients of `x, y, z` (`[cx | cy | cz]`, each
//! `(p+1)^2` long, `membrane-sh` order); the grid positions are their synthesis. The velocity of
//! every grid point is
//!
//! ```text
//! u(X_i) = u_bg(X_i) + Int_S G(X_i, y) . f(y) dS_y        (viscosity ratio 1, mu = 1)
//! ```
//!
//! with `f` the membrane load of `membrane-sh` (force per area on the fluid, dealiased;
//! [`crate::mechanics`]) and the single layer of `ggem-stokes`: in unbounded shear the
//! free-space Stokeslet (on-surface singular quadrature) or, with
//! `resolution.unbounded_split = true`, the GGEM split [`SplitPlan`] over [`FreeSpace`]
//! ([`ShearModel`]); in a channel the [`SplitPlan`] over `channel-stokes`' [`ChannelSolver`]
//! (local part, near-singular wall correction, flux compensation, global solve: one call) plus
//! the background flow ([`ChannelModel`]). The lagged global part is the plan's
//! (`resolution.global_every`), held or extrapolated between refreshes by [`crate::lagged`]
//! (`resolution.global_lag`).
//!
//! The velocity is analyzed back to coefficients (exact on degree-`p` fields, the projection
//! otherwise), so the integrated shape is always the band-limited degree-`p` surface.

use channel_stokes::{ChannelField, ChannelSolver, ChannelSolverParams, Interpolation};
use ggem_stokes::single_layer::{Parallelism, SingleLayerParams, SingleLayerPlan};
use ggem_stokes::{FreeSpace, SplitParams, SplitPlan};
use std::sync::Arc;

use crate::error::DriverError;
use crate::lagged::RefreshRule;
use crate::model::VelocityModel;
use crate::scene::{FlowKind, GeometryKind, Scene};

pub use crate::channel_model::ChannelModel;
pub use crate::mechanics::CapsuleMechanics;
pub use crate::shear_model::{FreeSpaceFluid, ShearModel};

/// Largest relative residual of a stagnated global solve that a run accepts (and logs).
const GLOBAL_ACCEPT: f64 = 1e-3;

/// The velocity model a scene requires, with every "model only what the scene requires"
/// switch made automatically (and described by [`VelocityModel::describe`]).
pub fn build_model(scene: &Scene) -> Result<Box<dyn VelocityModel>, DriverError> {
    match (scene.flow.kind, scene.geometry.kind) {
        (FlowKind::Shear, GeometryKind::Unbounded) => Ok(Box::new(ShearModel::new(scene)?)),
        _ => Ok(Box::new(ChannelModel::new(scene)?)),
    }
}

impl ShearModel {
    /// Plans the model of an unbounded shear scene: `Gs = mu gdot a / Ca`.
    pub fn new(scene: &Scene) -> Result<Self, DriverError> {
        let gdot = scene.flow.shear_rate;
        let gs = gdot * scene.capsule.radius / scene.flow.ca;
        let mech = CapsuleMechanics::new(scene, gs)?;
        let single = single_layer_plan(scene)?;
        let fluid = if scene.resolution.unbounded_split {
            let sp = SplitParams::from_tolerance(1e-8, scene.resolution.alpha, 1.0)?;
            let global = FreeSpace::new(1.0, Parallelism::Rayon)?;
            FreeSpaceFluid::Split(Box::new(SplitPlan::new(
                sp,
                single,
                global,
                Parallelism::Rayon,
            )?))
        } else {
            let ws = single.workspace();
            FreeSpaceFluid::Direct(Box::new((single, ws)))
        };
        let lag = RefreshRule::of(&scene.resolution).model_lag();
        Ok(ShearModel::assemble(mech, fluid, gdot).with_global_lag(lag))
    }
}

impl ChannelModel {
    /// Plans the model of a channel scene: `Gs = mu U / Ca`.
    pub fn new(scene: &Scene) -> Result<Self, DriverError> {
        let u = scene.flow.mean_velocity;
        let mech = CapsuleMechanics::new(scene, u / scene.flow.ca)?;
        let r = &scene.resolution;
        let split = SplitParams {
            alpha: r.alpha,
            r_cut: r.cutoff / r.alpha,
            mu: 1.0,
        };
        let channel = Arc::new(build_channel(scene)?);
        let params = channel_solver_params(scene);
        let flat = scene.geometry.straight();
        let background = background_flow(&channel, &params, flat, u)?;
        let solver = ChannelSolver::new(channel.clone(), params)?;
        let split = SplitPlan::new(split, single_layer_plan(scene)?, solver, Parallelism::Rayon)?
            .with_wall_skip_distance(r.wall_skip_distance)?;
        Ok(
            ChannelModel::assemble(mech, split, background, channel, flat, u)
                .with_global_lag(RefreshRule::of(r).model_lag()),
        )
    }
}

/// The single-layer plan of a scene's degree, with the off-surface rule of the split plan's
/// measured wall-correction accuracy.
fn single_layer_plan(scene: &Scene) -> Result<SingleLayerPlan, DriverError> {
    let p = scene.resolution.sh_degree as usize;
    let mut params = SingleLayerParams::new(p);
    params.near = SplitPlan::<FreeSpace>::near_params(p);
    Ok(SingleLayerPlan::new(params)?)
}

/// The channel solver's parameters of a scene's resolution.
fn channel_solver_params(scene: &Scene) -> ChannelSolverParams {
    let r = &scene.resolution;
    ChannelSolverParams {
        nx: r.global_nx as usize,
        ny: r.global_ny as usize,
        nz: r.global_nz as usize,
        parallel: true,
        // The global part only needs the accuracy of the time step: its Krylov tolerance is
        // a tenth of the step tolerance (draft 1e-5, standard 1e-6, paper 1e-7).
        tol: 0.1 * r.rtol,
        // A solve that stagnates above `tol` (GMRES made < 1 % progress over 10 iterations)
        // is accepted up to 1e-3 and recorded in the run log instead of stopping the run.
        // Before the mapped operator got its slack column such stalls were systematic
        // (~1e-5 near the S4 constriction, docs/performance.md); now they are rare.
        accept_residual: GLOBAL_ACCEPT,
        // Off-grid evaluation by non-uniform FFT at a hundredth of the Krylov tolerance (draft
        // 1e-7, standard 1e-8, paper 1e-9): far below the solve's own error, ~20x cheaper than
        // the exact sum at the paper grid (docs/performance.md, channel-stokes).
        interpolation: Interpolation::Nufft { tol: 1e-3 * r.rtol },
        preconditioner_memory: r.preconditioner_memory_gb * 1e9,
        ..Default::default()
    }
}

/// The `channel-geometry` channel of a scene.
pub fn build_channel(scene: &Scene) -> Result<channel_geometry::Channel, DriverError> {
    scene.geometry.channel()
}

/// The background flow at mean velocity `u` (solved once per scene). Straight walls: the
/// solver's exact flat solution on the scene's grid. A constriction: the profile's `y''` jumps at
/// `|x| = l/2`, so the background converges only algebraically in `nx` and its interpolant is not
/// divergence-free between the nodes (on the draft grid an S4 capsule held at `x = -8` lost
/// volume at 5e-5 per time unit, 1.5e-6 on the standard grid); it gets its own finer grid: 4x
/// in `x` and 2x across the gap, `z`-independent in the z-periodic channel (`nz = 1`), 2x in `x`
/// only in a duct.
fn background_flow(
    channel: &Arc<channel_geometry::Channel>,
    params: &ChannelSolverParams,
    flat: bool,
    u: f64,
) -> Result<ChannelField, DriverError> {
    let mut bp = params.clone();
    if !flat {
        if channel.spanwise == channel_geometry::Spanwise::Periodic {
            bp.nx *= 4;
            bp.ny = 2 * bp.ny - 1;
            bp.nz = 1;
        } else {
            bp.nx *= 2;
        }
        bp.tol = bp.tol.min(1e-8);
        // A one-off solve: the flat preconditioner. The finite-difference one needs 3x fewer
        // iterations but its build costs more than they save (S4's draft background 192 x 33
        // x 1 at 1e-8: 2.44 s with it, of which 1.43 s build, against 1.16 s flat;
        // docs/performance.md).
        bp.preconditioner = channel_stokes::MappedPreconditioner::FlatMeanGap;
    }
    Ok(ChannelSolver::new(channel.clone(), bp)?.background(u)?.0)
}
