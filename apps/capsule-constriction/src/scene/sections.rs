//! The scene sections whose every key has a plain default (no automatic value): the same type
//! in a scene file and in the resolved scene. Their `Default` is the one place of those defaults.

use serde::{Deserialize, Serialize};

use super::kinds::{BendingLawKind, FlowKind, GeometryKind, LawKind, SpanwiseKind};

/// Walls (docs/model.md, Geometry). Lengths in capsule radii.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GeometryConfig {
    /// Domain kind.
    pub kind: GeometryKind,
    /// Channel period `L` in `x`.
    pub length: f64,
    /// Spanwise period or duct width `D`.
    pub depth: f64,
    /// Channel height `H` (walls at `y = +-H/2` in the straight part).
    pub height: f64,
    /// Spanwise boundary condition.
    pub spanwise: SpanwiseKind,
    /// Constriction length `l` (centred at `x = 0`).
    pub constriction_length: f64,
    /// Constriction gap `h`.
    pub gap: f64,
    /// Offset `yb`: 0 symmetric, `H/2` asymmetric (flat bottom wall).
    pub yb: f64,
    /// Exponent `d` of `sin^d` (2 sinusoidal, 48 rounded rectangle).
    pub exponent: u32,
    /// Corner radius `r` of the rounded step (`kind = "step"`).
    pub corner_radius: f64,
    /// CSV file of a tabulated profile (`kind = "tabulated"`; columns `x,y_bottom,y_top`).
    pub profile: String,
}

impl Default for GeometryConfig {
    fn default() -> Self {
        GeometryConfig {
            kind: GeometryKind::Constriction,
            length: 28.0,
            depth: 14.0,
            height: 4.0,
            spanwise: SpanwiseKind::Periodic,
            constriction_length: 4.0,
            gap: 1.6,
            yb: 0.0,
            exponent: 2,
            corner_radius: 1.0,
            profile: String::new(),
        }
    }
}

impl GeometryConfig {
    /// Whether the domain has no-slip side walls at `z = +-D/2` (a duct): `kind = "duct"`, or
    /// `spanwise = "walls"` for any walled kind. Every "is this a duct" question asks this.
    pub fn side_walls(&self) -> bool {
        self.kind == GeometryKind::Duct || self.spanwise == SpanwiseKind::Walls
    }

    /// Whether the walls are straight (`channel`, `duct`; `unbounded` has none).
    pub fn straight(&self) -> bool {
        !self.constricted()
    }

    /// `(y_bot(x), y_top(x))` of the `sin^d` family of docs/model.md, Geometry (straight walls
    /// at `+-H/2` for channel and duct); `x` is wrapped into one period. The rounded step and
    /// tabulated walls are read through [`GeometryConfig::channel`].
    pub fn walls_at(&self, x: f64) -> (f64, f64) {
        let yw = 0.5 * self.height;
        if self.kind != GeometryKind::Constriction {
            return (-yw, yw);
        }
        let xw = x - self.length * (x / self.length).round();
        if 2.0 * xw.abs() >= self.constriction_length {
            return (-yw, yw);
        }
        let s = (std::f64::consts::PI * xw / self.constriction_length).sin();
        let hr = self.gap / self.height;
        let top = (yw + self.yb) * hr + (yw + self.yb) * (1.0 - hr) * s.powi(self.exponent as i32)
            - self.yb;
        let bot = if self.yb > 0.0 { -yw } else { -top };
        (bot, top)
    }
}

/// Driving flow.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FlowConfig {
    /// Flow kind.
    pub kind: FlowKind,
    /// Capillary number, based on the surface shear modulus `Gs` (not `Es = 3 Gs`).
    pub ca: f64,
    /// Mean velocity `U` of the straight part (channel flows).
    pub mean_velocity: f64,
    /// Shear rate `gdot` (shear flow).
    pub shear_rate: f64,
}

impl Default for FlowConfig {
    fn default() -> Self {
        FlowConfig {
            kind: FlowKind::Channel,
            ca: 0.3,
            mean_velocity: 1.0,
            shear_rate: 1.0,
        }
    }
}

/// Membrane law and moduli.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MembraneConfig {
    /// Constitutive law.
    pub law: LawKind,
    /// Skalak area-dilatation parameter `C`.
    pub skalak_c: f64,
    /// Bending capillary ratio `Cb = Gb / (a^2 Gs)`; 0 switches bending off.
    pub cb: f64,
    /// Bending law (used when `cb > 0`).
    pub bending: BendingLawKind,
    /// Radius of the stress-free sphere (`< capsule.radius` gives a pre-stress).
    pub reference_radius: f64,
}

impl Default for MembraneConfig {
    fn default() -> Self {
        MembraneConfig {
            law: LawKind::NeoHookean,
            skalak_c: 1.0,
            cb: 0.01,
            bending: BendingLawKind::LinearIsotropic,
            reference_radius: 1.0,
        }
    }
}

/// What gets written.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputConfig {
    /// Interval between time-series rows (hold phase, shear scenes).
    pub dt: f64,
    /// Spacing in centroid position `x_c` between time-series rows after release (rows at the
    /// multiples of `dx`, interpolated by the integrator's dense output).
    pub dx: f64,
    /// Centroid positions `x_c` at which the membrane's cross-sections and a VTK snapshot are
    /// written (release phase).
    pub sections: Vec<f64>,
    /// A VTK snapshot every this many rows (0: none).
    pub vtk_every: u32,
    /// A checkpoint every this many rows (0: only at the end).
    pub checkpoint_every: u32,
    /// Write PNG plots at the end.
    pub plots: bool,
    /// SH degree at which VTK snapshots show the membrane (at least the run's own degree): the
    /// coefficients are zero-padded, so the surface is the same, only drawn smoother.
    pub vtk_degree: u32,
    /// Write flow-field slices (plane `z = z_c` around the capsule) with the VTK snapshots and
    /// when the centroid passes `x = 0`.
    pub flow_slices: bool,
    /// Grid spacing of a flow slice.
    pub flow_spacing: f64,
    /// Half length in `x` of a flow slice (it spans `x_c +- flow_half_length`).
    pub flow_half_length: f64,
}

impl Default for OutputConfig {
    fn default() -> Self {
        // 0.2: in the S4 gap the capsule moves at ~2.4 U, so rows are 0.48 a apart there (the
        // peak finder fits a parabola through them). Rows also cap the step (the integrator
        // lands on every output time): 0.1 cost the default run 25 % more steps (306 vs ~245)
        // and took it over 5 minutes; 0.2 rarely binds at draft (stable step ~0.11 at
        // Ca = 0.3). Snapshots every 2, checkpoints every 1 time unit.
        // dx = 0.05: 1/10 of the narrowest gap half-width of the presets and ~10 rows per
        // a of travel, so the peaks of the passage are sampled finely without a fit.
        OutputConfig {
            dt: 0.2,
            dx: 0.05,
            sections: vec![-1.5, 0.0, 1.5, 2.5],
            vtk_every: 10,
            checkpoint_every: 5,
            plots: true,
            vtk_degree: 32,
            flow_slices: false,
            flow_spacing: 0.1,
            flow_half_length: 4.0,
        }
    }
}
