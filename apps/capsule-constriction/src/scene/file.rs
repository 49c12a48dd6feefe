//! The TOML schema: a scene as a preset or a file states it. Keys with an automatic value
//! (capsule start, end position, the resolution knobs of the fidelity preset) are `Option`s
//! here and nowhere else; [`SceneFile::resolve`](super::SceneFile::resolve) fills them.

use serde::{Deserialize, Serialize};

use super::presets::Fidelity;
use super::sections::{FlowConfig, GeometryConfig, MembraneConfig, OutputConfig};

/// A scene as written: every key optional, the automatic ones unset until resolved.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SceneFile {
    /// Preset this scene starts from (only meaningful in files).
    pub base: String,
    /// Free-form name (used in plot titles and the summary).
    pub name: String,
    /// Fidelity preset that fills unset `resolution.*` keys.
    pub fidelity: Fidelity,
    /// Walls.
    pub geometry: GeometryConfig,
    /// Driving flow.
    pub flow: FlowConfig,
    /// Constitutive law and moduli.
    pub membrane: MembraneConfig,
    /// Initial capsule.
    pub capsule: CapsuleFile,
    /// Numerical resolution.
    pub resolution: ResolutionFile,
    /// Hold-then-release protocol.
    pub protocol: ProtocolFile,
    /// What gets written.
    pub output: OutputConfig,
}

impl Default for SceneFile {
    fn default() -> Self {
        SceneFile::preset("S4").expect("S4 is a preset")
    }
}

/// Initial capsule: a sphere.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CapsuleFile {
    /// Radius `a` (the length unit: keep 1).
    pub radius: f64,
    /// Initial centre `x`; automatic: `-(l/2 + 6)` in a constriction, 0 otherwise.
    pub x: Option<f64>,
    /// Initial centre `y`.
    pub y: f64,
    /// Initial centre `z`.
    pub z: f64,
}

impl Default for CapsuleFile {
    fn default() -> Self {
        CapsuleFile {
            radius: 1.0,
            x: None,
            y: 0.0,
            z: 0.0,
        }
    }
}

/// Resolution knobs; unset ones come from the fidelity preset
/// ([`Fidelity::resolution`](super::Fidelity::resolution) documents each).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ResolutionFile {
    /// Spherical-harmonic degree `p`.
    pub sh_degree: Option<u32>,
    /// Dealiasing factor.
    pub dealias: Option<u32>,
    /// GGEM splitting parameter `alpha`.
    pub alpha: Option<f64>,
    /// Local-sum cut-off in units of `1/alpha`.
    pub cutoff: Option<f64>,
    /// Global grid: Fourier modes in `x`.
    pub global_nx: Option<u32>,
    /// Global grid: Chebyshev points across the walls.
    pub global_ny: Option<u32>,
    /// Global grid in `z`; automatic in a duct: `global_ny`.
    pub global_nz: Option<u32>,
    /// Time-step error tolerance.
    pub rtol: Option<f64>,
    /// First trial step.
    pub dt_initial: Option<f64>,
    /// Step floor.
    pub dt_min: Option<f64>,
    /// Step ceiling.
    pub dt_max: Option<f64>,
    /// Recompute the global velocity every this many steps.
    pub global_every: Option<u32>,
    /// Between refreshes: `hold` the last global part or extrapolate it (`linear`).
    pub global_lag: Option<super::GlobalLagKind>,
    /// Skip the wall correction while the capsule is farther than this from every wall.
    pub wall_skip_distance: Option<f64>,
    /// Memory (GB) the global solver's finite-difference preconditioner may take.
    pub preconditioner_memory_gb: Option<f64>,
    /// Unbounded scenes: use the GGEM split instead of the plain free-space Stokeslet.
    pub unbounded_split: Option<bool>,
    /// Time integrator: `explicit` or `imex`.
    pub integrator: Option<super::IntegratorKind>,
}

/// Hold-then-release protocol (docs/model.md, Run protocol) and run length.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProtocolFile {
    /// Hold phase (centroid's streamwise velocity removed) until the area is steady.
    pub hold: bool,
    /// Steady-state criterion `|A(t+1) - A(t)| < hold_tol`.
    pub hold_tol: f64,
    /// Longest hold before giving up and releasing anyway.
    pub hold_max_time: f64,
    /// Release after the hold (false: the run ends at the steady state).
    pub release: bool,
    /// End position of the centroid; automatic: `l/2 + 8` in a constriction, half a period
    /// downstream of the start otherwise.
    pub x_end: Option<f64>,
    /// End time (shear scenes; safety limit otherwise).
    pub t_end: f64,
}

impl Default for ProtocolFile {
    fn default() -> Self {
        ProtocolFile {
            hold: true,
            hold_tol: 1e-3,
            hold_max_time: 60.0,
            release: true,
            x_end: None,
            t_end: 400.0,
        }
    }
}
