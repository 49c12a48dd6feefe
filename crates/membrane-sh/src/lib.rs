//! Spherical-harmonic membrane mechanics: transforms, surface geometry, elasticity, bending,
//! membrane load.
//!
//! The model these pieces implement is described in `docs/model.md` (Membrane mechanics,
//! Discretization) of the repository; `examples/deformed_load.rs` computes the load on a
//! deformed capsule.
//!
//! # Example
//!
//! The load of an inflated capsule: a neo-Hookean membrane (`Gs = 1`) whose stress-free shape is
//! the unit sphere, stretched isotropically to radius `lam`. Its tension is isotropic,
//! `T = Gs (1 - lam^-6)`, and the load on the fluid is the Laplace pressure `-(2T/lam) n`.
//!
//! ```
//! use membrane_sh::{LoadParams, MembraneLoad, NeoHookean, ReferenceSphere, shapes};
//!
//! let (p, lam) = (8, 1.1);
//! let shape = shapes::sphere(p, lam, [0.0; 3])?; // SH coefficients of x, y, z
//! let law = NeoHookean::new(1.0)?;
//! let reference = ReferenceSphere::new(1.0)?; // stress-free radius
//! let mut load = MembraneLoad::new(p, law, reference, None, LoadParams::default())?;
//! let out = load.compute(&shape.x, &shape.y, &shape.z)?;
//!
//! let t = 1.0 - lam.powi(-6);
//! let area: f64 = out.area_weights.iter().sum();
//! assert!((area - 4.0 * std::f64::consts::PI * lam * lam).abs() < 1e-12);
//! for (f, tau) in out.force.iter().zip(&out.tau_major) {
//!     let f_norm = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
//!     // Round-off amplified by the spectral derivatives (~ eps q^2 with q = 16): 1e-10.
//!     assert!((f_norm - 2.0 * t / lam).abs() < 1e-10);
//!     assert!((tau - t).abs() < 1e-13);
//! }
//! # Ok::<(), membrane_sh::MembraneError>(())
//! ```
//!
//! # Transforms and geometry: conventions
//!
//! **Parametrization.** A closed surface is `x(theta, phi)`, each Cartesian component a
//! spherical-harmonic series of degree `p` on the parametric unit sphere; the material point
//! `(theta, phi)` of the unit sphere `u = (sin t cos p, sin t sin p, cos t)` maps to `x`; `z` is
//! the polar axis, `theta in [0, pi]` the polar angle, `phi in [0, 2 pi)` the azimuth.
//!
//! **Real spherical harmonics** (orthonormal on the unit sphere, `Int Y_n^m Y_k^l dOmega =
//! delta_nk delta_ml`), **no Condon-Shortley phase**:
//!
//! ```text
//! Y_n^0      = Pbar_n^0(cos theta)
//! Y_n^m      = sqrt(2) Pbar_n^m(cos theta) cos(m phi)      m > 0
//! Y_n^{-m}   = sqrt(2) Pbar_n^m(cos theta) sin(m phi)      m > 0
//! Pbar_n^m(x) = sqrt((2n+1)/(4 pi) (n-m)!/(n+m)!) P_n^m(x),
//! P_n^m(x)    = (1 - x^2)^{m/2} d^m/dx^m P_n(x)            (no (-1)^m factor)
//! ```
//!
//! so `u_x = sqrt(4pi/3) Y_1^1`, `u_y = sqrt(4pi/3) Y_1^{-1}`, `u_z = sqrt(4pi/3) Y_1^0`,
//! `1 = sqrt(4 pi) Y_0^0`. (Relation to the complex, Condon-Shortley-phased `Ycs_n^m` used by
//! SHTns/ducc0: `Y_n^m = sqrt(2) (-1)^m Re Ycs_n^m`, `Y_n^{-m} = sqrt(2) (-1)^m Im Ycs_n^m`.)
//!
//! **Coefficient order.** `c[n*n + n + m]` for `0 <= n <= p`, `-n <= m <= n`: `(p+1)^2`
//! coefficients ([`sht::coeff_index`]). Sets of different degrees are prefixes of one another.
//!
//! **Grid.** Gauss-Legendre nodes in `cos(theta)` (`n_theta` of them, increasing `theta`, no
//! node at a pole), uniform `phi_k = 2 pi k / n_phi`; default `(p+1) x 2(p+1)`, admissible any
//! `n_theta >= p+1`, `n_phi >= 2p+1`. Values are row-major, theta outer:
//! `v[i * n_phi + k] = f(theta_i, phi_k)` ([`grid::Grid`]). Unit-sphere quadrature weights
//! `w_i 2 pi / n_phi` (sum `4 pi`).
//!
//! **Transforms** ([`sht::ShtPlan`]): synthesis `f_j = sum c_nm Y_n^m(theta_j, phi_j)`; analysis
//! by Gauss quadrature, the exact inverse on degree-`p` fields; derivatives with respect to
//! the surface parameters `theta`, `phi` (not arc length). Plans are immutable and
//! `Send + Sync`; each thread passes its own [`sht::ShtScratch`] (executions never allocate).
//!
//! **Geometry** ([`geometry::Surface`]): outward unit normal `n = x_theta x x_phi / W`;
//! mean curvature **`H = +1/R` on a sphere of radius `R`** (`H = (1/2) div_s n`,
//! `H = -(EN - 2FM + GL) / (2(EG - F^2))` with `L = x_tt.n` etc.), Gaussian curvature
//! `K = (LN - M^2)/(EG - F^2)`; area element `W = |x_theta x x_phi|`; area weights
//! `(W / sin theta) w_i 2pi/n_phi`; volume `(1/3) Int x.n dS`.
//!
//! **Change of degree and filters** ([`resample`]): zero-padding (upsampling), truncation, and
//! per-degree filters ([`resample::SpectralFilter`]).
//!
//! **Shapes** ([`shapes`]): sphere, ellipsoid/spheroid, star-shaped `r(theta, phi)`.
//!
//! # Mechanics
//!
//! Constitutive laws and kinematics ([`law`]: energies per reference area, principal tensions
//! per current length), bending ([`bending`]: the linear isotropic moment law and Helfrich) and
//! the membrane load ([`load`]: `f = div_s T + f_b`, the force per area the membrane exerts on
//! the fluid) state their conventions in their own module docs.
//!
//! **Bending conventions** ([`bending`]). Curvature tensor `B = grad_s n` with the outward
//! normal (`P/R` on a sphere of radius `R`); reference `B_ref = H_ref P`, `H_ref = 1/a_ref`;
//! `Gb = Cb a^2 Gs`. [`BendingLaw::LinearIsotropic`] (the default kind): moment tensor
//! `m = Gb (B - B_ref)`, transverse shear `q = P . div_s m`, load `f_b = B . q + (div_s q) n`,
//! not variational (`bending_energy` is the quadratic form `(Gb/2) Int |B - B_ref|^2 dS`).
//! [`BendingLaw::Helfrich`]: `E_b = (Gb/2) Int (2H - 2H_ref)^2 dS`, `f_b = -dE_b/dx`. Principal
//! moments (`LoadOutput::moment_major >= moment_minor`) are positive where the surface is more
//! curved than the reference. No bending law (`None`) is `Cb = 0`: nothing of bending is
//! allocated or computed.
//!
//! **Linearized response** ([`linear`]): the rate of small displacements of the stress-free
//! sphere in Stokes flow (viscosity ratio 1), per vector spherical harmonic `(zeta Y r, eta
//! grad_1 Y, chi r x grad_1 Y)` of the unit sphere, as an operator on the Cartesian
//! coefficient sets `[cx | cy | cz]`; rates are negative for decay.

pub mod bending;
pub mod error;
pub mod geometry;
pub mod grid;
mod index;
pub mod law;
pub mod legendre;
pub mod linear;
pub mod load;
pub mod resample;
pub mod rotation;
pub mod shapes;
pub mod sht;

pub use bending::{BendingKind, BendingLaw, HelfrichBending, LinearIsotropicBending};
pub use error::MembraneError;
pub use geometry::{Surface, SurfaceCoeffs};
pub use grid::Grid;
pub use law::{ConstitutiveLaw, MembraneLaw, NeoHookean, ReferenceSphere, Skalak};
pub use linear::{DegreeRates, LinearParams, SphereResponse};
pub use load::{LoadOutput, LoadParams, LoadTerms, MembraneLoad, StrongForm};
pub use resample::SpectralFilter;
pub use sht::{
    FieldDerivatives, FieldDerivativesMut, PointDerivatives, ShtPlan, ShtScratch, coeff_index,
    n_coeffs,
};
