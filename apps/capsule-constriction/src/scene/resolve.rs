//! The one resolve step: a [`SceneFile`] to a [`Scene`], every automatic value made explicit.
//!
//! - `resolution.*`: the scene's own value, else the fidelity preset's
//!   ([`Fidelity::resolution`](super::Fidelity::resolution)); in a duct `global_nz` (Chebyshev
//!   points across the width) defaults to `global_ny` (the 4 x 4 section is square), elsewhere
//!   to the preset's Fourier count over `D = 14`. In a constriction `global_nx` is at least
//!   [`constriction_nx`] and [`wall_resolution_nx`]: the preset's count is a floor, not a fixed
//!   value.
//! - `capsule.x`: `-(l/2 + 6)` in a constriction, 0 otherwise (docs/model.md, Run protocol); a
//!   rounded step likewise, a tabulated profile 6 before its narrowed part.
//! - `protocol.x_end`: `l/2 + 8` in a constriction (8 after a table's narrowed part),
//!   `capsule.x + L/2` otherwise.

use super::file::{CapsuleFile, ProtocolFile, ResolutionFile, SceneFile};
use super::resolved::{CapsuleConfig, ProtocolConfig, ResolutionConfig, Scene};
use super::sections::GeometryConfig;

impl SceneFile {
    /// Fills every automatic value (not validated: [`Scene::validate`] checks the ranges).
    pub fn resolve(self) -> Scene {
        let resolution = resolve_resolution(&self.resolution, self.fidelity, &self.geometry);
        let capsule = resolve_capsule(&self.capsule, &self.geometry);
        let protocol = resolve_protocol(&self.protocol, &self.geometry, capsule.x);
        Scene {
            base: self.base,
            name: self.name,
            fidelity: self.fidelity,
            geometry: self.geometry,
            flow: self.flow,
            membrane: self.membrane,
            capsule,
            resolution,
            protocol,
            output: self.output,
        }
    }
}

fn resolve_resolution(
    r: &ResolutionFile,
    fidelity: super::Fidelity,
    g: &GeometryConfig,
) -> ResolutionConfig {
    let f = fidelity.resolution();
    let global_ny = r.global_ny.unwrap_or(f.global_ny);
    let nz_default = if g.side_walls() {
        global_ny
    } else {
        f.global_nz
    };
    ResolutionConfig {
        sh_degree: r.sh_degree.unwrap_or(f.sh_degree),
        dealias: r.dealias.unwrap_or(f.dealias),
        alpha: r.alpha.unwrap_or(f.alpha),
        cutoff: r.cutoff.unwrap_or(f.cutoff),
        global_nx: r.global_nx.unwrap_or_else(|| {
            f.global_nx
                .max(constriction_nx(g))
                .max(wall_resolution_nx(g))
        }),
        global_ny,
        global_nz: r.global_nz.unwrap_or(nz_default),
        rtol: r.rtol.unwrap_or(f.rtol),
        dt_initial: r.dt_initial.unwrap_or(f.dt_initial),
        dt_min: r.dt_min.unwrap_or(f.dt_min),
        dt_max: r.dt_max.unwrap_or(f.dt_max),
        global_every: r.global_every.unwrap_or(f.global_every),
        global_lag: r.global_lag.unwrap_or(f.global_lag),
        wall_skip_distance: r.wall_skip_distance.unwrap_or(f.wall_skip_distance),
        preconditioner_memory_gb: r
            .preconditioner_memory_gb
            .unwrap_or(f.preconditioner_memory_gb),
        unbounded_split: r.unbounded_split.unwrap_or(f.unbounded_split),
        integrator: r.integrator.unwrap_or(f.integrator),
    }
}

/// Fourier points in `x` that resolve a constriction: at least [`POINTS_PER_CONSTRICTION`]
/// over its length `l`, rounded up to a multiple of 16 (FFT-friendly); 0 without one.
///
/// The wall profile's curvature jumps where it meets the flat wall (`|x| = l/2`), so the mapped
/// global solution converges only algebraically in `nx`, and between the nodes its velocity is
/// not divergence-free: at 7 points over `l` (S4 on 48 points) a capsule passing the throat at
/// `Ca = 0.05` lost 2e-3 of its volume; at 10-14 points over `l` the rate that moves the volume
/// drops 10-50x (docs/results/README.md, run 7). The rounded rectangle (`d = 48`) has flanks far
/// narrower than `l`, which this count does not resolve.
pub fn constriction_nx(g: &GeometryConfig) -> u32 {
    let Some((xa, xb)) = g.constriction_extent() else {
        return 0;
    };
    if xb <= xa {
        return 0;
    }
    let n = (POINTS_PER_CONSTRICTION * g.length / (xb - xa)).ceil();
    if !n.is_finite() || n > 4096.0 {
        // Validation reports the geometry; keep the resolution finite meanwhile.
        return 0;
    }
    (n as u32).div_ceil(16) * 16
}

/// Global grid points in `x` over the constriction length (see [`constriction_nx`]).
pub const POINTS_PER_CONSTRICTION: f64 = 12.0;

/// Fourier points in `x` that resolve the wall profile itself: the smallest multiple of 16 whose
/// trigonometric interpolant of both walls is within [`WALL_RESOLUTION_FRACTION`] of the
/// narrowest gap (`channel_geometry::resolving_nx`), at most [`WALL_RESOLUTION_MAX_NX`]; 0
/// without a constriction or for a geometry validation will reject (every constricted kind:
/// the `sin^d` family, the rounded step, a tabulated profile).
///
/// For the sinusoidal presets this is below [`constriction_nx`] (S4, S6, A6: 48; S8: 32); the
/// rounded rectangle R6 (`d = 48`) needs 144 (error 0.012 = 0.75 % of the gap): its flanks are
/// about as wide as the draft grid's spacing, and 48 points (`dx = 0.63`) miss the wall by 0.25
/// (15 % of the gap), the constriction floor's 64 by 0.11, 96 by 0.034.
pub fn wall_resolution_nx(g: &GeometryConfig) -> u32 {
    if !g.constricted() {
        return 0;
    }
    // Any constricted kind: the sin^d family, the rounded step, a table.
    match g.channel() {
        Ok(ch) => channel_geometry::resolving_nx(
            &ch,
            WALL_RESOLUTION_FRACTION,
            WALL_RESOLUTION_MAX_NX as usize,
        ) as u32,
        Err(_) => 0,
    }
}

/// Largest wall interpolation error, as a fraction of the narrowest gap, that
/// [`wall_resolution_nx`] accepts.
pub const WALL_RESOLUTION_FRACTION: f64 = 1e-2;
/// Cap of [`wall_resolution_nx`].
pub const WALL_RESOLUTION_MAX_NX: u32 = 512;

fn resolve_capsule(c: &CapsuleFile, g: &GeometryConfig) -> CapsuleConfig {
    let x_auto = g.constriction_extent().map_or(0.0, |(xa, _)| xa - 6.0);
    CapsuleConfig {
        radius: c.radius,
        x: c.x.unwrap_or(x_auto),
        y: c.y,
        z: c.z,
    }
}

fn resolve_protocol(p: &ProtocolFile, g: &GeometryConfig, x0: f64) -> ProtocolConfig {
    let x_end_auto = g
        .constriction_extent()
        .map_or(x0 + 0.5 * g.length, |(_, xb)| xb + 8.0);
    ProtocolConfig {
        hold: p.hold,
        hold_tol: p.hold_tol,
        hold_max_time: p.hold_max_time,
        release: p.release,
        x_end: p.x_end.unwrap_or(x_end_auto),
        t_end: p.t_end,
    }
}
