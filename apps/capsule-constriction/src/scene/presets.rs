//! The presets: scene presets (docs/model.md, geometry table) and fidelity presets (the
//! resolution knobs set together).

use serde::{Deserialize, Serialize};

use super::file::{ProtocolFile, SceneFile};
use super::kinds::{FlowKind, GeometryKind, SpanwiseKind};
use super::resolved::{ResolutionConfig, Scene};
use super::sections::{FlowConfig, GeometryConfig, MembraneConfig, OutputConfig};

/// Names of the scene presets, in the order `presets` lists them.
pub const SCENE_PRESETS: [&str; 9] = [
    "shear", "channel", "duct", "S4", "S6", "S8", "A6", "R6", "D6",
];

/// Fidelity presets: resolution knobs set together.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Fidelity {
    /// Fastest setting that keeps the qualitative physics (`p = 8`).
    #[default]
    Draft,
    /// Intermediate (`p = 16`).
    Standard,
    /// The reference study's resolution (`p = 24`).
    Paper,
}

impl Fidelity {
    /// All presets.
    pub const ALL: [Fidelity; 3] = [Fidelity::Draft, Fidelity::Standard, Fidelity::Paper];

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Fidelity::Draft => "draft",
            Fidelity::Standard => "standard",
            Fidelity::Paper => "paper",
        }
    }

    /// Parses a lower-case name.
    pub fn from_name(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|f| f.name() == s)
    }

    /// The resolution knobs of this preset: the one table of the resolution defaults.
    /// `global_nz` is the z-periodic count (Fourier points over `D = 14`); in a duct the scene
    /// resolves it to `global_ny` instead ([`SceneFile::resolve`]).
    pub fn resolution(self) -> ResolutionConfig {
        let (p, dealias, alpha, nx, ny, nz, rtol) = match self {
            Fidelity::Draft => (8, 2, 1.5, 48, 17, 24, 1e-4),
            Fidelity::Standard => (16, 2, 2.0, 96, 25, 48, 1e-5),
            Fidelity::Paper => (24, 2, 2.5, 128, 33, 64, 1e-6),
        };
        ResolutionConfig {
            sh_degree: p,
            dealias,
            alpha,
            cutoff: 4.0,
            global_nx: nx,
            global_ny: ny,
            global_nz: nz,
            rtol,
            dt_initial: 1e-3,
            dt_min: 1e-8,
            dt_max: 0.25,
            global_every: 1,
            // Every preset solves the global part once per step and extrapolates it through
            // the step's stages: draft 2.8-3.3x less CPU on the S4 passages, the capsule's
            // motion moved by <= 0.07 % and the shape by <= 0.16 %; standard (with IMEX)
            // 2.3-3.7x less wall time, shape within 0.02 %; paper (with IMEX) 2.8x less CPU
            // than the explicit every-stage passage, every headline observable within
            // 0.021 % of it (docs/performance.md, "The lagged global part", "Standard: ...";
            // docs/results/study/README.md, "The paper preset").
            global_lag: super::GlobalLagKind::Linear,
            wall_skip_distance: 2.0,
            // The solver's default, 4 GB: the paper grid's factors on S4 take about 1.85 GB
            // (docs/performance.md).
            preconditioner_memory_gb: channel_stokes::PRECONDITIONER_MEMORY / 1e9,
            unbounded_split: false,
            // Standard and paper step with IMEX: at p = 16 and 24 the explicit step sits at its
            // elastic stability limit even at Ca = 0.6 (S4 passages at Ca = 0.3: standard 381
            // steps against 620, the observables within 0.02 % but x_99; paper 670 against
            // 1442; docs/performance.md, "Stiff step"). Draft stays explicit (at Ca >= 0.3 its
            // steps are set by accuracy; IMEX at Ca = 0.05 needs rtol = 1e-5 to match it).
            integrator: if self == Fidelity::Draft {
                super::IntegratorKind::Explicit
            } else {
                super::IntegratorKind::Imex
            },
        }
    }

    /// One line on what the preset is for.
    pub fn describe(self) -> &'static str {
        match self {
            // Measured on S4 passages (docs/results/study, "The trade study").
            Fidelity::Draft => {
                "fastest; S4 against paper passages: within 0.17 % at Ca 0.3 and 0.03 % at Ca 0.05 on the headline observables but the throat gap (0.7 % at 0.05); at Ca 0.6 the throat gap 3.2 %, perimeter 0.4 %, peak positions <= 0.09 a, x_99 0.8 a, the rest <= 0.12 %; the once-per-step lag adds <= 0.16 %"
            }
            Fidelity::Standard => {
                "an S4 passage takes 6-8 min on 2 cores (Ca 0.3, 0.6), 2.3-3.7x less than with the explicit step and every stage solved, whose motion and shape it matches to <= 0.02 % (x_99, a fitted extrapolation, 0.4 %); within 0.09 % of paper passages at Ca 0.05, 0.3 and 0.6 on every headline observable (the throat gap; the rest <= 0.03 %)"
            }
            Fidelity::Paper => {
                "the reference study's resolution (p = 24, 25 x 50 points); an S4 passage takes 21 min on 2 cores (Ca 0.3), a third of the CPU of the explicit step with every stage solved, whose headline observables it matches to 0.021 % (x_99, a fitted extrapolation, 0.1 %)"
            }
        }
    }
}

impl SceneFile {
    /// A scene preset by name (`shear`, `channel`, `duct`, `S4`, `S6`, `S8`, `A6`, `R6`, `D6`),
    /// its automatic values unset.
    pub fn preset(name: &str) -> Option<SceneFile> {
        let base = SceneFile {
            base: name.to_string(),
            name: name.to_string(),
            fidelity: Fidelity::Draft,
            geometry: GeometryConfig::default(),
            flow: FlowConfig::default(),
            membrane: MembraneConfig::default(),
            capsule: Default::default(),
            resolution: Default::default(),
            protocol: ProtocolFile::default(),
            output: OutputConfig::default(),
        };
        let constriction = |length: f64, depth: f64, l: f64, yb: f64, d: u32, span| SceneFile {
            geometry: GeometryConfig {
                kind: GeometryKind::Constriction,
                length,
                depth,
                height: 4.0,
                spanwise: span,
                constriction_length: l,
                gap: 1.6,
                yb,
                exponent: d,
                ..GeometryConfig::default()
            },
            ..base.clone()
        };
        use SpanwiseKind::{Periodic, Walls};
        Some(match name {
            "shear" => SceneFile {
                geometry: GeometryConfig {
                    kind: GeometryKind::Unbounded,
                    ..GeometryConfig::default()
                },
                flow: FlowConfig {
                    kind: FlowKind::Shear,
                    ca: 0.1,
                    ..FlowConfig::default()
                },
                membrane: MembraneConfig {
                    cb: 0.0,
                    ..MembraneConfig::default()
                },
                protocol: ProtocolFile {
                    hold: false,
                    release: false,
                    t_end: 20.0,
                    ..ProtocolFile::default()
                },
                output: OutputConfig {
                    dt: 0.1,
                    vtk_every: 20,
                    checkpoint_every: 10,
                    plots: true,
                    ..OutputConfig::default()
                },
                ..base.clone()
            },
            "channel" => SceneFile {
                geometry: GeometryConfig {
                    kind: GeometryKind::Channel,
                    ..GeometryConfig::default()
                },
                protocol: ProtocolFile {
                    release: false,
                    ..ProtocolFile::default()
                },
                ..base.clone()
            },
            "duct" => SceneFile {
                geometry: GeometryConfig {
                    kind: GeometryKind::Duct,
                    depth: 4.0,
                    spanwise: Walls,
                    ..GeometryConfig::default()
                },
                protocol: ProtocolFile {
                    release: false,
                    ..ProtocolFile::default()
                },
                ..base.clone()
            },
            "S4" => constriction(28.0, 14.0, 4.0, 0.0, 2, Periodic),
            "S6" => constriction(30.0, 14.0, 6.0, 0.0, 2, Periodic),
            "S8" => constriction(32.0, 14.0, 8.0, 0.0, 2, Periodic),
            "A6" => constriction(30.0, 14.0, 6.0, 2.0, 2, Periodic),
            "R6" => constriction(30.0, 14.0, 6.0, 0.0, 48, Periodic),
            "D6" => constriction(30.0, 4.0, 6.0, 0.0, 2, Walls),
            _ => return None,
        })
    }
}

impl Scene {
    /// A scene preset by name, resolved (not validated: every preset is valid).
    pub fn preset(name: &str) -> Option<Scene> {
        SceneFile::preset(name).map(SceneFile::resolve)
    }

    /// One line describing a preset.
    pub fn describe_preset(name: &str) -> &'static str {
        match name {
            "shear" => "unbounded simple shear u = gdot y e_x, neo-Hookean, Cb = 0 (validation)",
            "channel" => "straight plane channel H = 4, hold phase to the steady state",
            "duct" => "straight square duct 4 x 4, hold phase to the steady state",
            "S4" => "symmetric sinusoidal constriction, l = 4, L = 28, gap 1.6",
            "S6" => "symmetric sinusoidal constriction, l = 6, L = 30",
            "S8" => "symmetric sinusoidal constriction, l = 8, L = 32",
            "A6" => "asymmetric (flat bottom wall) constriction, l = 6, L = 30",
            "R6" => "rounded-rectangle constriction (d = 48), l = 6, L = 30",
            "D6" => "square duct 4 x 4 with a sinusoidal constriction, l = 6, L = 30",
            _ => "",
        }
    }
}
