//! The resolved scene: every value concrete, built once by
//! [`SceneFile::resolve`](super::SceneFile::resolve) and read by every consumer (physics, run,
//! output, summary). Its serialized form (`scene.toml` of a run, the scene inside a checkpoint)
//! has the keys of the schema, each explicit; reading one back goes through the schema, so a
//! scene written before a key existed still loads, the key resolved to its default.

use serde::{Deserialize, Serialize};

use super::file::SceneFile;
use super::presets::Fidelity;
use super::sections::{FlowConfig, GeometryConfig, MembraneConfig, OutputConfig};

/// A fully described run, every default filled.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "SceneFile")]
pub struct Scene {
    /// Preset this scene started from.
    pub base: String,
    /// Free-form name (used in plot titles and the summary).
    pub name: String,
    /// Fidelity preset the unset `resolution.*` keys came from.
    pub fidelity: Fidelity,
    /// Walls.
    pub geometry: GeometryConfig,
    /// Driving flow.
    pub flow: FlowConfig,
    /// Constitutive law and moduli.
    pub membrane: MembraneConfig,
    /// Initial capsule.
    pub capsule: CapsuleConfig,
    /// Numerical resolution.
    pub resolution: ResolutionConfig,
    /// Hold-then-release protocol.
    pub protocol: ProtocolConfig,
    /// What gets written.
    pub output: OutputConfig,
}

impl Default for Scene {
    fn default() -> Self {
        Scene::preset("S4").expect("S4 is a preset")
    }
}

impl From<SceneFile> for Scene {
    fn from(file: SceneFile) -> Scene {
        file.resolve()
    }
}

/// Initial capsule: a sphere of radius `radius` centred at `(x, y, z)`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CapsuleConfig {
    /// Radius `a` (the length unit: keep 1).
    pub radius: f64,
    /// Initial centre `x`.
    pub x: f64,
    /// Initial centre `y`.
    pub y: f64,
    /// Initial centre `z`.
    pub z: f64,
}

/// Resolution knobs.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ResolutionConfig {
    /// Spherical-harmonic degree `p` (grid `(p+1) x 2(p+1)`).
    pub sh_degree: u32,
    /// Dealiasing factor: nonlinear membrane quantities are formed at degree `dealias * p`.
    pub dealias: u32,
    /// GGEM splitting parameter `alpha` (smoothing width `1/alpha`).
    pub alpha: f64,
    /// Local-sum cut-off in units of `1/alpha`.
    pub cutoff: f64,
    /// Global grid: Fourier modes in `x`.
    pub global_nx: u32,
    /// Global grid: Chebyshev points across the walls.
    pub global_ny: u32,
    /// Global grid: Fourier modes (periodic) or Chebyshev points (duct) in `z`.
    pub global_nz: u32,
    /// Time-step error tolerance (RMS local error of positions, in `a`).
    pub rtol: f64,
    /// First trial step.
    pub dt_initial: f64,
    /// Step floor: a step below it means the run went unstable.
    pub dt_min: f64,
    /// Step ceiling.
    pub dt_max: f64,
    /// Recompute the long-range (global) velocity every this many steps (1 = every stage).
    pub global_every: u32,
    /// Between refreshes the global part is held, or extrapolated linearly in time from the
    /// last two solves.
    pub global_lag: super::GlobalLagKind,
    /// Skip the wall correction while the capsule is farther than this from every wall.
    pub wall_skip_distance: f64,
    /// Memory (GB, 1e9 bytes) the finite-difference preconditioner of a constricted
    /// z-periodic channel may take (estimated `26 nx (4 ny)^2 nz/2` bytes); above it the global
    /// solve uses the flat one (2-5x the iterations; docs/performance.md).
    pub preconditioner_memory_gb: f64,
    /// Unbounded scenes: use the GGEM split (local + free-space smooth part, which
    /// `global_every` can lag) instead of the plain free-space Stokeslet.
    pub unbounded_split: bool,
    /// Time integrator: explicit Bogacki-Shampine, or IMEX with the linearized membrane
    /// response implicit (docs/method.md, Time stepping).
    pub integrator: super::IntegratorKind,
}

/// Hold-then-release protocol (docs/model.md, Run protocol) and run length.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ProtocolConfig {
    /// Hold phase (centroid's streamwise velocity removed) until the area is steady.
    pub hold: bool,
    /// Steady-state criterion `|A(t+1) - A(t)| < hold_tol`.
    pub hold_tol: f64,
    /// Longest hold before giving up and releasing anyway.
    pub hold_max_time: f64,
    /// Release after the hold (false: the run ends at the steady state).
    pub release: bool,
    /// End position of the centroid.
    pub x_end: f64,
    /// End time (shear scenes; safety limit otherwise).
    pub t_end: f64,
}
