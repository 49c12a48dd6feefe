//! Constricted channel geometry (docs/model.md, Geometry): wall profiles, presets, distances, the
//! coordinate map to the computational box.
//!
//! # Equations and conventions
//!
//! Lengths are in capsule radii `a`. The channel is periodic in `x` with period `L`
//! ([`Channel::length`]); the walls are `y = y_bot(x)` and `y = y_top(x)`; in `z` it is periodic
//! with period `D` ([`Spanwise::Periodic`]) or bounded by side walls at `z = +-D/2`
//! ([`Spanwise::Walls`], the duct). Straight parts have walls at `y = +-H/2 = +-2`.
//!
//! The constriction family, centred at `x = 0`, `|x| < l/2`, with `y_w = H/2`:
//!
//! ```text
//! y_top(x) = (y_w + yb)(h/H) + (y_w + yb)(1 - h/H) |sin(pi x/l)|^d - yb
//! y_bot(x) = -[(y_w - yb)(h/H) + (y_w - yb)(1 - h/H) |sin(pi x/l)|^d + yb]
//! ```
//!
//! `yb = 0`: symmetric (`y_bot = -y_top`); `yb = y_w`: asymmetric with a flat bottom wall. The gap
//! is `h + (H - h)|sin(pi x/l)|^d`: `h` at `x = 0`, `H` at `|x| = l/2`. See [`profile`].
//!
//! Coordinate map to the box (`eta in [-1, 1]`, bottom wall at `eta = -1`):
//! `eta = (2y - (y_top + y_bot)) / (y_top - y_bot)`, [`Channel::map_to_box`],
//! [`Channel::map_from_box`].
//!
//! Cross-section area is `gap(x) * D` for both spanwise conditions; the local mean velocity is
//! `V_f(x) = Q / area(x)`. Wall normals of [`WallPoint`] point out of the fluid.
//!
//! Distances are true Euclidean distances to the curved walls ([`Channel::wall_distance`]);
//! for the minimum over many points keep a [`WallDistancePlan`] (per-bin slope bounds prune the
//! search and give the exhaustive result).
//!
//! A scene reads a [`GeometrySpec`] (serde, tagged by `kind`) and calls
//! [`GeometrySpec::build`]; every impossible geometry is a typed [`GeometryError`].

pub mod error;
pub mod profile;
pub mod query;
pub mod spec;
pub mod spectrum;

pub use error::GeometryError;
pub use profile::{ConstrictionWall, FlatWall, FnWall, StepWall, TabulatedWall, WallSide};
pub use query::{
    BoxMap, BoxMapInverse, DISTANCE_SCAN_STEP, Wall, WallDistance, WallDistancePlan, WallPoint,
};
pub use spec::{
    ConstrictionParams, DEFAULT_GAP, DEFAULT_HEIGHT, GeometrySpec, PRESET_NAMES, STEP_MAX_TURN_DEG,
    StepParams, StraightParams, TabulatedParams, preset, presets,
};
pub use spectrum::{narrowest_gap, resolving_nx, wall_interpolation_error};

/// A wall `y = h(x)`, periodic in `x` with the channel length.
pub trait WallProfile: Send + Sync + std::fmt::Debug {
    /// `[h(x), h'(x), h''(x)]`.
    fn eval(&self, x: f64) -> [f64; 3];
}

/// Boundary condition in the spanwise direction `z`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Spanwise {
    /// Periodic in `z` with period `depth`.
    Periodic,
    /// No-slip walls at `z = +-depth/2` (square or rectangular duct).
    Walls,
}

/// A channel periodic in `x` (period `length`) between a bottom and a top wall.
#[derive(Debug)]
pub struct Channel {
    /// Period in `x`.
    pub length: f64,
    /// Spanwise period (periodic) or width (walls).
    pub depth: f64,
    /// Spanwise boundary condition.
    pub spanwise: Spanwise,
    /// Bottom wall `y = y_bot(x)`.
    pub bottom: Box<dyn WallProfile>,
    /// Top wall `y = y_top(x)`.
    pub top: Box<dyn WallProfile>,
}

impl Channel {
    /// `[y_bot, y_bot', y_bot'']` at `x`.
    pub fn bottom_at(&self, x: f64) -> [f64; 3] {
        self.bottom.eval(x)
    }
    /// `[y_top, y_top', y_top'']` at `x`.
    pub fn top_at(&self, x: f64) -> [f64; 3] {
        self.top.eval(x)
    }
}

#[cfg(test)]
mod tests;
