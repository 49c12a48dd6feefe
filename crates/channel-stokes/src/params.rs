//! Parameters and the solve report of a [`crate::ChannelSolver`].

use crate::field::Interpolation;

/// Resolution and tolerances of a [`crate::ChannelSolver`].
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelSolverParams {
    /// Fourier points in `x` (even).
    pub nx: usize,
    /// Chebyshev-Gauss-Lobatto points across the gap (both walls included).
    pub ny: usize,
    /// Fourier points in `z` (even, or 1 for a `z`-independent problem); for a duct
    /// (`Spanwise::Walls`) Chebyshev-Gauss-Lobatto points across the width (both side walls
    /// included, >= 5).
    pub nz: usize,
    /// Relative residual tolerance of the Krylov solve (deformed channels).
    pub tol: f64,
    /// Maximum Krylov iterations (= preconditioner applications; restart length is 40).
    pub max_iter: usize,
    /// A deformed-channel solve that stops at `max_iter` with a relative residual above `tol`
    /// but not above `accept_residual` is returned as `Ok`, its residual in
    /// [`SolveInfo::residual`] for the caller to judge; above both it is
    /// [`crate::ChannelError::NotConverged`]. The default `0.0` means only `tol` counts.
    pub accept_residual: f64,
    /// Tolerance of the smoothing-function cut-off when spreading point forces.
    pub spread_tol: f64,
    /// Off-grid velocity evaluation used by [`ggem_stokes::GlobalSolver::velocity_into`].
    pub interpolation: Interpolation,
    /// Start each deformed-channel solve from the previous solves (`false`: from zero).
    pub warm_start: bool,
    /// How many previous converged solves the warm start combines: the guess is the
    /// combination of their solutions whose right-hand sides best match the new one (least
    /// squares; 1 = the previous solution, scaled to the new data). Default 3 (docs/method.md).
    pub warm_history: usize,
    /// Run the per-mode solves on the rayon pool (same numbers as the sequential path).
    pub parallel: bool,
    /// Right preconditioner of the deformed `z`-periodic channel's Krylov solve.
    pub preconditioner: MappedPreconditioner,
    /// Largest memory (bytes) the finite-difference preconditioner's factors may take, estimated
    /// as `26 nx (4 ny)^2` bytes per spanwise block (`nz / 2` blocks, one for `nz = 1`); a grid
    /// whose factors would need more gets [`MappedPreconditioner::FlatMeanGap`] instead.
    pub preconditioner_memory: f64,
}

/// Right preconditioner of the deformed `z`-periodic channel (the duct keeps its flat one).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum MappedPreconditioner {
    /// Per spanwise wavenumber, a direct solve (block elimination along the periodic `x` line)
    /// of the mapped operator discretized by second-order differences in `x` on a staggered
    /// grid (Chebyshev in `eta`, the same metric, wall, flux and gauge rows), factored once per
    /// solver (docs/method.md).
    #[default]
    FiniteDifference,
    /// The flat channel's per-mode direct solve at the mean gap (no metric terms).
    FlatMeanGap,
}

/// Default of [`ChannelSolverParams::warm_history`].
pub const WARM_HISTORY: usize = 3;

/// Default of [`ChannelSolverParams::preconditioner_memory`].
pub const PRECONDITIONER_MEMORY: f64 = 4e9;

impl Default for ChannelSolverParams {
    fn default() -> Self {
        Self {
            nx: 64,
            ny: 33,
            nz: 32,
            tol: 1e-8,
            max_iter: 300,
            accept_residual: 0.0,
            spread_tol: 1e-12,
            interpolation: Interpolation::Spectral,
            warm_start: true,
            warm_history: WARM_HISTORY,
            parallel: false,
            preconditioner: MappedPreconditioner::default(),
            preconditioner_memory: PRECONDITIONER_MEMORY,
        }
    }
}

/// What a [`crate::ChannelSolver::solve`] did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SolveInfo {
    /// Krylov iterations (= preconditioner applications); 0 for the direct flat solve.
    pub iterations: usize,
    /// True relative residual `|b - A x| / |b|`, recomputed after the solve (0 for the direct
    /// flat solve, which is exact up to round-off).
    pub residual: f64,
    /// Mean pressure gradient `[dP/dx, dP/dz]`.
    pub pressure_gradient: [f64; 2],
}

impl From<SolveInfo> for ggem_stokes::SolveInfo {
    fn from(s: SolveInfo) -> Self {
        ggem_stokes::SolveInfo {
            iterations: s.iterations,
            residual: s.residual,
        }
    }
}
