//! Serializable geometry descriptions (scene TOML), the six presets (docs/model.md, Geometry) and
//! their validation into a [`Channel`].

use serde::{Deserialize, Serialize};

use crate::profile::{ConstrictionWall, FlatWall, StepWall, TabulatedWall, WallSide};
use crate::{Channel, GeometryError, Spanwise};

/// Default channel height `H = 4` (walls at `y = +-2`), in capsule radii.
pub const DEFAULT_HEIGHT: f64 = 4.0;
/// Default constriction gap `h = 1.6`.
pub const DEFAULT_GAP: f64 = 1.6;

fn default_height() -> f64 {
    DEFAULT_HEIGHT
}
fn default_gap() -> f64 {
    DEFAULT_GAP
}
fn default_exponent() -> f64 {
    2.0
}
fn default_length() -> f64 {
    28.0
}
fn default_depth() -> f64 {
    14.0
}
fn default_duct_depth() -> f64 {
    4.0
}
fn default_duct_length() -> f64 {
    30.0
}
fn default_spanwise() -> Spanwise {
    Spanwise::Periodic
}

/// The constriction family of docs/model.md (Geometry) with every parameter.
///
/// TOML keys are the field names; the paper's symbols are accepted as aliases
/// (`L`, `D`, `l`, `h`, `d`, `H`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConstrictionParams {
    /// Channel period `L` in `x`.
    #[serde(alias = "L")]
    pub length: f64,
    /// Spanwise period (periodic) or width (duct) `D`.
    #[serde(alias = "D")]
    pub depth: f64,
    /// Constriction length `l` (the constriction spans `|x| < l/2`).
    #[serde(alias = "l")]
    pub constriction_length: f64,
    /// Gap `h` at the constriction centre, in `(0, H)`.
    #[serde(alias = "h", default = "default_gap")]
    pub gap: f64,
    /// Offset `yb` in `[-H/2, H/2]`: 0 symmetric, `H/2` asymmetric (flat bottom wall).
    #[serde(default)]
    pub yb: f64,
    /// Exponent `d >= 1` of `sin^d`: 2 sinusoidal, 48 rounded rectangle.
    #[serde(alias = "d", default = "default_exponent")]
    pub exponent: f64,
    /// Channel height `H` (walls at `+-H/2` outside the constriction).
    #[serde(alias = "H", default = "default_height")]
    pub height: f64,
    /// Spanwise boundary condition.
    #[serde(default = "default_spanwise")]
    pub spanwise: Spanwise,
}

/// A step constriction with rounded corners ([`StepWall`]): flat throat of gap `h` between the
/// inflection points `|x| = l/2`, corner arcs of radius `corner_radius`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepParams {
    /// Channel period `L` in `x`.
    #[serde(alias = "L")]
    pub length: f64,
    /// Spanwise period (periodic) or width (duct) `D`.
    #[serde(alias = "D")]
    pub depth: f64,
    /// Step length `l` between the inflection points of the two transitions.
    #[serde(alias = "l")]
    pub constriction_length: f64,
    /// Gap `h` in the throat, in `(0, H)`.
    #[serde(alias = "h", default = "default_gap")]
    pub gap: f64,
    /// Offset `yb`: 0 symmetric, `H/2` asymmetric (flat bottom wall).
    #[serde(default)]
    pub yb: f64,
    /// Corner radius `r` of the four arcs of each wall.
    #[serde(alias = "r")]
    pub corner_radius: f64,
    /// Channel height `H`.
    #[serde(alias = "H", default = "default_height")]
    pub height: f64,
    /// Spanwise boundary condition.
    #[serde(default = "default_spanwise")]
    pub spanwise: Spanwise,
}

/// Largest turn angle of a step's corner arcs, in degrees: the wall slope stays below
/// `tan 75 deg = 3.7`, which the coordinate map `eta = (2y - (y_top + y_bot)) / gap` resolves
/// (a vertical wall, 90 degrees, has no map).
pub const STEP_MAX_TURN_DEG: f64 = 75.0;

impl StepParams {
    /// Check every parameter against its allowed range.
    pub fn validate(&self) -> Result<(), GeometryError> {
        // The sin^d checks cover L, D, H, l, h and yb.
        self.as_constriction().validate()?;
        let r = self.corner_radius;
        let delta = self.drop();
        let r_min = delta / (2.0 * (1.0 - STEP_MAX_TURN_DEG.to_radians().cos()));
        if !(r.is_finite() && r >= r_min) {
            return Err(GeometryError::CornerRadiusTooSmall {
                value: r,
                min: r_min,
                max_turn_deg: STEP_MAX_TURN_DEG,
            });
        }
        // Both transitions must fit into the throat and into the straight part.
        let s = StepWall::half_width_of(delta, r);
        let room =
            (0.5 * self.constriction_length).min(0.5 * (self.length - self.constriction_length));
        if s > room {
            return Err(GeometryError::CornerRadiusTooLarge {
                value: r,
                half_width: s,
                room,
            });
        }
        Ok(())
    }

    /// The larger of the two walls' drops from the straight part to the throat.
    pub fn drop(&self) -> f64 {
        let yw = 0.5 * self.height;
        let r = self.gap / self.height;
        (yw + self.yb.abs()) * (1.0 - r)
    }

    fn as_constriction(&self) -> ConstrictionParams {
        ConstrictionParams {
            length: self.length,
            depth: self.depth,
            constriction_length: self.constriction_length,
            gap: self.gap,
            yb: self.yb,
            exponent: 2.0,
            height: self.height,
            spanwise: self.spanwise,
        }
    }

    /// Validate and build the channel.
    pub fn build(&self) -> Result<Channel, GeometryError> {
        self.validate()?;
        let wall = |side| {
            StepWall::new(
                side,
                self.length,
                self.height,
                self.constriction_length,
                self.gap,
                self.yb,
                self.corner_radius,
            )
        };
        Ok(Channel {
            length: self.length,
            depth: self.depth,
            spanwise: self.spanwise,
            bottom: Box::new(wall(WallSide::Bottom)),
            top: Box::new(wall(WallSide::Top)),
        })
    }
}

/// A straight channel (`kind = "straight"`, z-periodic) or straight duct (`kind = "duct"`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StraightParams {
    /// Channel period `L` in `x`.
    #[serde(alias = "L")]
    pub length: f64,
    /// Spanwise period (channel) or width (duct) `D`.
    #[serde(alias = "D")]
    pub depth: f64,
    /// Channel height `H`.
    #[serde(alias = "H", default = "default_height")]
    pub height: f64,
}

/// A tabulated channel: both walls sampled at the same strictly increasing `x`, covering one
/// period with both ends (`x.last = x.first + L`, `top.last = top.first`, same for `bottom`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TabulatedParams {
    /// Channel period `L`.
    #[serde(alias = "L")]
    pub length: f64,
    /// Spanwise period or width `D`.
    #[serde(alias = "D")]
    pub depth: f64,
    /// Spanwise boundary condition.
    #[serde(default = "default_spanwise")]
    pub spanwise: Spanwise,
    /// Sample positions.
    pub x: Vec<f64>,
    /// Top wall heights at `x`.
    pub top: Vec<f64>,
    /// Bottom wall heights at `x`.
    pub bottom: Vec<f64>,
}

/// A geometry as written in a scene file (`[geometry]` table, tagged by `kind`).
///
/// ```toml
/// [geometry]
/// kind = "preset"
/// name = "S4"
/// ```
/// or `kind = "constriction"` with the fields of [`ConstrictionParams`], `kind = "straight"` /
/// `kind = "duct"` with [`StraightParams`], `kind = "tabulated"` with [`TabulatedParams`],
/// `kind = "step"` with [`StepParams`].
///
/// A preset may override any of its parameters (`kind = "preset"`, `name = "S4"`, `gap = 1.4`);
/// [`GeometrySpec::resolved`] turns it into the explicit `constriction`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum GeometrySpec {
    /// One of the presets of [`PRESET_NAMES`], optionally with overridden parameters.
    Preset {
        /// Preset name (case-sensitive: `S4`, `S6`, `S8`, `A6`, `R6`, `D6`).
        name: String,
        /// Override of [`ConstrictionParams::length`].
        #[serde(default, skip_serializing_if = "Option::is_none", alias = "L")]
        length: Option<f64>,
        /// Override of [`ConstrictionParams::depth`].
        #[serde(default, skip_serializing_if = "Option::is_none", alias = "D")]
        depth: Option<f64>,
        /// Override of [`ConstrictionParams::constriction_length`].
        #[serde(default, skip_serializing_if = "Option::is_none", alias = "l")]
        constriction_length: Option<f64>,
        /// Override of [`ConstrictionParams::gap`].
        #[serde(default, skip_serializing_if = "Option::is_none", alias = "h")]
        gap: Option<f64>,
        /// Override of [`ConstrictionParams::yb`].
        #[serde(default, skip_serializing_if = "Option::is_none")]
        yb: Option<f64>,
        /// Override of [`ConstrictionParams::exponent`].
        #[serde(default, skip_serializing_if = "Option::is_none", alias = "d")]
        exponent: Option<f64>,
        /// Override of [`ConstrictionParams::height`].
        #[serde(default, skip_serializing_if = "Option::is_none", alias = "H")]
        height: Option<f64>,
        /// Override of [`ConstrictionParams::spanwise`].
        #[serde(default, skip_serializing_if = "Option::is_none")]
        spanwise: Option<Spanwise>,
    },
    /// The constriction family with explicit parameters.
    Constriction(ConstrictionParams),
    /// Straight z-periodic channel.
    Straight(StraightParams),
    /// Straight duct with side walls at `z = +-D/2`.
    Duct(StraightParams),
    /// Tabulated walls.
    Tabulated(TabulatedParams),
    /// A step constriction with rounded corners.
    Step(StepParams),
}

impl Default for StraightParams {
    fn default() -> Self {
        Self {
            length: default_length(),
            depth: default_depth(),
            height: default_height(),
        }
    }
}

impl StraightParams {
    /// The default straight duct: `L = 30`, square section `D = H = 4`.
    pub fn default_duct() -> Self {
        Self {
            length: default_duct_length(),
            depth: default_duct_depth(),
            height: default_height(),
        }
    }
}

/// Names of the six constriction presets of docs/model.md (Geometry).
pub const PRESET_NAMES: [&str; 6] = ["S4", "S6", "S8", "A6", "R6", "D6"];

/// The parameters of a preset (docs/model.md, Geometry: `h = 1.6`, `H = 4`).
pub fn preset(name: &str) -> Result<ConstrictionParams, GeometryError> {
    let (length, depth, l, yb, d, spanwise) = match name {
        "S4" => (28.0, 14.0, 4.0, 0.0, 2.0, Spanwise::Periodic),
        "S6" => (30.0, 14.0, 6.0, 0.0, 2.0, Spanwise::Periodic),
        "S8" => (32.0, 14.0, 8.0, 0.0, 2.0, Spanwise::Periodic),
        "A6" => (30.0, 14.0, 6.0, 2.0, 2.0, Spanwise::Periodic),
        "R6" => (30.0, 14.0, 6.0, 0.0, 48.0, Spanwise::Periodic),
        "D6" => (30.0, 4.0, 6.0, 0.0, 2.0, Spanwise::Walls),
        _ => {
            return Err(GeometryError::UnknownPreset {
                name: name.to_string(),
            });
        }
    };
    Ok(ConstrictionParams {
        length,
        depth,
        constriction_length: l,
        gap: DEFAULT_GAP,
        yb,
        exponent: d,
        height: DEFAULT_HEIGHT,
        spanwise,
    })
}

/// All presets with their parameters, in table order.
pub fn presets() -> Vec<(&'static str, ConstrictionParams)> {
    PRESET_NAMES
        .iter()
        .map(|&n| (n, preset(n).expect("preset table is complete")))
        .collect()
}

fn check_length(param: &'static str, value: f64) -> Result<(), GeometryError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(GeometryError::NonPositiveLength { param, value })
    }
}

impl ConstrictionParams {
    /// Check every parameter against its allowed range.
    pub fn validate(&self) -> Result<(), GeometryError> {
        check_length("length", self.length)?;
        check_length("depth", self.depth)?;
        check_length("height", self.height)?;
        check_length("constriction_length", self.constriction_length)?;
        if self.constriction_length > self.length {
            return Err(GeometryError::ConstrictionTooLong {
                value: self.constriction_length,
                length: self.length,
            });
        }
        if !(self.gap > 0.0 && self.gap < self.height) {
            return Err(GeometryError::GapOutOfRange {
                value: self.gap,
                height: self.height,
            });
        }
        if !(self.exponent >= 1.0 && self.exponent.is_finite()) {
            return Err(GeometryError::ExponentTooSmall {
                value: self.exponent,
            });
        }
        let yw = 0.5 * self.height;
        if self.yb.is_nan() || self.yb.abs() > yw {
            return Err(GeometryError::OffsetOutOfRange {
                value: self.yb,
                half_height: yw,
            });
        }
        Ok(())
    }

    /// Validate and build the channel.
    pub fn build(&self) -> Result<Channel, GeometryError> {
        self.validate()?;
        let wall = |side| {
            ConstrictionWall::new(
                side,
                self.length,
                self.height,
                self.constriction_length,
                self.gap,
                self.yb,
                self.exponent,
            )
        };
        Ok(Channel {
            length: self.length,
            depth: self.depth,
            spanwise: self.spanwise,
            bottom: Box::new(wall(WallSide::Bottom)),
            top: Box::new(wall(WallSide::Top)),
        })
    }
}

impl StraightParams {
    /// Validate and build a straight channel with the given spanwise condition.
    pub fn build(&self, spanwise: Spanwise) -> Result<Channel, GeometryError> {
        check_length("length", self.length)?;
        check_length("depth", self.depth)?;
        check_length("height", self.height)?;
        Ok(Channel {
            length: self.length,
            depth: self.depth,
            spanwise,
            bottom: Box::new(FlatWall {
                y: -0.5 * self.height,
            }),
            top: Box::new(FlatWall {
                y: 0.5 * self.height,
            }),
        })
    }
}

impl TabulatedParams {
    /// Validate the tables and build the spline walls.
    pub fn build(&self) -> Result<Channel, GeometryError> {
        check_length("length", self.length)?;
        check_length("depth", self.depth)?;
        let top = TabulatedWall::new("top", &self.x, &self.top, self.length)?;
        let bottom = TabulatedWall::new("bottom", &self.x, &self.bottom, self.length)?;
        for (i, (&t, &b)) in self.top.iter().zip(&self.bottom).enumerate() {
            if t <= b {
                return Err(GeometryError::WallsCross {
                    x: self.x[i],
                    top: t,
                    bottom: b,
                });
            }
        }
        let ch = Channel {
            length: self.length,
            depth: self.depth,
            spanwise: self.spanwise,
            bottom: Box::new(bottom),
            top: Box::new(top),
        };
        // The spline may overshoot between samples: check the gap on a fine grid as well.
        let n = 8 * self.x.len();
        for i in 0..n {
            let x = self.x[0] + self.length * i as f64 / n as f64;
            let (t, b) = (ch.top_at(x)[0], ch.bottom_at(x)[0]);
            if t <= b {
                return Err(GeometryError::WallsCross {
                    x,
                    top: t,
                    bottom: b,
                });
            }
        }
        Ok(ch)
    }
}

impl GeometrySpec {
    /// The preset `name` without overrides.
    pub fn preset(name: &str) -> Self {
        GeometrySpec::Preset {
            name: name.to_string(),
            length: None,
            depth: None,
            constriction_length: None,
            gap: None,
            yb: None,
            exponent: None,
            height: None,
            spanwise: None,
        }
    }

    /// Replace a preset (with its overrides applied) by its explicit parameters, for writing
    /// the resolved scene; other kinds are returned unchanged.
    pub fn resolved(&self) -> Result<GeometrySpec, GeometryError> {
        match self {
            GeometrySpec::Preset {
                name,
                length,
                depth,
                constriction_length,
                gap,
                yb,
                exponent,
                height,
                spanwise,
            } => {
                let mut p = preset(name)?;
                p.length = length.unwrap_or(p.length);
                p.depth = depth.unwrap_or(p.depth);
                p.constriction_length = constriction_length.unwrap_or(p.constriction_length);
                p.gap = gap.unwrap_or(p.gap);
                p.yb = yb.unwrap_or(p.yb);
                p.exponent = exponent.unwrap_or(p.exponent);
                p.height = height.unwrap_or(p.height);
                p.spanwise = spanwise.unwrap_or(p.spanwise);
                Ok(GeometrySpec::Constriction(p))
            }
            other => Ok(other.clone()),
        }
    }

    /// The constriction parameters, if this is a constriction (or a preset).
    pub fn constriction(&self) -> Result<Option<ConstrictionParams>, GeometryError> {
        Ok(match self.resolved()? {
            GeometrySpec::Constriction(p) => Some(p),
            _ => None,
        })
    }

    /// Validate and build the channel.
    pub fn build(&self) -> Result<Channel, GeometryError> {
        match self {
            GeometrySpec::Preset { .. } => self.resolved()?.build(),
            GeometrySpec::Constriction(p) => p.build(),
            GeometrySpec::Straight(p) => p.build(Spanwise::Periodic),
            GeometrySpec::Duct(p) => p.build(Spanwise::Walls),
            GeometrySpec::Tabulated(p) => p.build(),
            GeometrySpec::Step(p) => p.build(),
        }
    }
}
