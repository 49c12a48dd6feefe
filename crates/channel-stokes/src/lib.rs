//! Spectral Stokes solver in a channel periodic in `x` and `z` or in a straight square duct: the
//! long-range (smooth) part of the GGEM split and the background flow of the constricted-channel
//! geometry.
//!
//! # Equations
//!
//! With `mu = 1` (lengths in capsule radii):
//!
//! ```text
//! -lap u + grad p + G = f,   div u = 0          in  y_bot(x) < y < y_top(x)
//! u = u_wall                                    on  y = y_bot(x), y = y_top(x)
//! int_{cross-section} u_x dy dz = Q,  int_{z-plane} u_z dx dy = 0
//! ```
//!
//! `u`, `p` periodic in `x` (period `L`) and `z` (period `D`); `G = (Gx, 0, Gz)` is the mean
//! pressure gradient (total pressure `P = p + Gx x + Gz z`), an extra unknown fixed by the
//! imposed fluxes. `f` is a smooth body force (grid values, or GGEM-smoothed point forces
//! `f(x) = sum_s F_s g(|x - x_s|)`), `u_wall` the prescribed wall velocity (the GGEM wall
//! correction: minus the local part's velocity at the wall nodes).
//!
//! # Discretization and conventions
//!
//! - Grid: `x_i = -L/2 + i L/nx`, `z_k = -D/2 + k D/nz`, `eta_j = cos(pi j/(ny-1))` with
//!   `y = y_bot(x) + (eta + 1)/2 (y_top(x) - y_bot(x))`; node `j = 0` is the top wall.
//! - Physical fields are `f64` arrays in the layout `(ix * ny + iy) * nz + iz`; spectral
//!   coefficients are Fourier amplitudes (forward transform normalized by `1/(nx nz)`, Nyquist
//!   modes set to zero), layout `(m * (nz/2+1) + q) * ny + iy`.
//! - Flat walls: for each Fourier mode a real Chebyshev collocation system in the
//!   wavevector-aligned frame (module `flat`), solved by a stored inverse per distinct `k^2`;
//!   exact to round-off for polynomial-in-`y` solutions (Poiseuille, Couette).
//! - Deformed walls: the Stokes operator in `(x, eta, z)` with variable coefficients, solved by
//!   right-preconditioned flexible GMRES; the preconditioner is, per spanwise wavenumber, a
//!   direct solve of the same operator discretized by staggered second-order differences in
//!   `x` (module `mapped_fd`, factored by block elimination along the periodic `x` line, module
//!   `blockcyclic`; [`MappedPreconditioner`]), or the flat solve at the mean gap.
//!   The mean pressure's `T_{N-1}` mode, invisible to every collocation row, carries the left
//!   null vector of the operator as a slack column, so wall data whose discrete net injection
//!   is not zero stays solvable: the solution then satisfies every row but a multiple of that
//!   vector (a uniform divergence of the size of the injection). Each solve starts from the
//!   combination of the last `warm_history` converged solutions whose right-hand sides best
//!   match the new one (least squares in the solver's inner product, the residual norm's).
//!   Those stored solves are a [`WarmStart`] value ([`ChannelSolver::warm_start`],
//!   [`ChannelSolver::set_warm_start`], an exact little-endian byte form), so a restarted
//!   computation continues bit for bit.
//! - Wall points ([`GlobalSolver::wall_points`]): the grid nodes on the bottom wall, `(ix, iz)`
//!   row-major, then those on the top wall.
//! - Velocity at arbitrary points: [`Interpolation::Spectral`] (exact sum, the reference),
//!   [`Interpolation::Nufft`] (the same sum to a tolerance `tol`: type-2 non-uniform FFT in `x`
//!   and `z` with the exponential-of-semicircle kernel `exp(beta (sqrt(1 - (2t/w)^2) - 1))`,
//!   upsampling 2, `w = ceil(log10(1/tol)) + 1` fine points, `beta = 2.30 w` (Barnett, Magland &
//!   af Klinteberg, SIAM J. Sci. Comput. 2019), exact Chebyshev cardinal functions in `eta`;
//!   `O(w^2 ny)` per point after one oversampled-grid transform per solved field, cached in the
//!   field until the next solve) or [`Interpolation::Local`] (Lagrange in `x`, `z`, Chebyshev in
//!   `eta`).
//! - Threads: the transforms (grids of >= 8192 points), the mapped operator's line operations
//!   and inner products, the Krylov updates, the per-mode solves (`parallel`) and the `Nufft`
//!   evaluation run on the rayon pool; each task owns its lines or points and reductions add in
//!   the sequential order, so the numbers are bitwise the same for any thread count.
//!
//! # Square duct (`Spanwise::Walls`)
//!
//! No-slip side walls at `z = +-D/2`; the same equations with `G = (Gx, 0, 0)` fixed by
//! `int u_x dy dz = Q` over the cross-section (no spanwise flux condition).
//!
//! - Grid: `x_i` as above, `eta_j` as above, `z_k = (D/2) zeta_k`, `zeta_k = cos(pi k/(nz-1))`
//!   ([`Grid::zeta`]; node `k = 0` is the side wall `z = +D/2`, `nz >= 5`, any parity).
//!   Physical layout unchanged: `(ix * ny + iy) * nz + iz`.
//! - Spectral coefficients: real-to-complex in `x` only (forward normalized by `1/nx`,
//!   `m = 0..=nx/2`, Nyquist set to zero), layout `(m * ny + iy) * nz + iz`.
//! - Per Fourier mode a real `P_N - P_{N-2}` collocation system in `(y, z)` (velocity on the
//!   Gauss-Lobatto grid, pressure on the interior nodes), solved directly through a pressure
//!   Schur complement; the interior Helmholtz operator and the Schur matrix are split into four
//!   reflection-parity blocks each and LU-factored once per `|kx|` at planning (module `duct`). The grid pressure
//!   is the interior pressure interpolant evaluated at every node; the mean-mode pressure is
//!   gauged to zero sum over the interior nodes.
//! - Wall points: bottom wall `(ix, iz)` row-major (all `iz`), top wall, then the side wall
//!   `z = -D/2` as `(ix, iy)` row-major with `iy = 1..ny-1`, then the side wall `z = +D/2`
//!   (corner nodes belong to the bottom and top walls only): `2 nx nz + 2 nx (ny - 2)` points.
//! - Off-grid velocity: Chebyshev cardinal functions in `eta` and `zeta`, Fourier sum, the
//!   non-uniform FFT (1-D in `x` per `(eta, zeta)` node; `x` Nyquist halved) or Lagrange in `x`.
//! - Deformed duct walls (D6; side walls stay flat): the mapped operator in `(x, eta, z)` (module
//!   `duct_mapped`, the metric of the channel's in `y` only, `z` Chebyshev with constant
//!   coefficients), solved by flexible GMRES right-preconditioned with the flat duct at the mean
//!   gap; `tol`, `max_iter`, `accept_residual`, `warm_start` and `warm_history` act as for the
//!   channel.
//!
//! [`GlobalSolver::wall_points`]: ggem_stokes::GlobalSolver::wall_points

mod blockcyclic;
mod cheb;
mod dense;
mod duct;
mod duct_mapped;
mod engine;
mod error;
mod field;
mod flat;
mod fourier;
mod grid;
mod krylov;
mod mapped;
mod mapped_fd;
mod mode_loop;
mod nufft;
mod params;
mod solver;
mod spread;
mod warm;

pub use error::ChannelError;
pub use field::{ChannelField, Interpolation};
pub use grid::Grid;
pub use params::{
    ChannelSolverParams, MappedPreconditioner, PRECONDITIONER_MEMORY, SolveInfo, WARM_HISTORY,
};
pub use solver::ChannelSolver;
pub use spread::cutoff_s;
pub use warm::WarmStart;

/// Chebyshev-Gauss-Lobatto utilities (nodes, differentiation, Clenshaw-Curtis weights).
pub mod chebyshev {
    pub use crate::cheb::{cardinal_into, clenshaw_curtis, diff_matrix, nodes};
}
