//! The enumerated scene values (`geometry.kind`, `geometry.spanwise`, `flow.kind`,
//! `membrane.law`, `membrane.bending`), spelled in kebab-case in the TOML.

use serde::{Deserialize, Serialize};

/// Kind of domain.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum GeometryKind {
    /// No walls (simple-shear validation).
    Unbounded,
    /// Straight plane channel, periodic in `x` and `z`.
    Channel,
    /// Straight square duct, periodic in `x`, walls in `y` and `z`.
    Duct,
    /// Channel with the constriction of docs/model.md, Geometry.
    Constriction,
    /// A step constriction with rounded corners (`geometry.corner_radius`).
    Step,
    /// Walls tabulated in the CSV file `geometry.profile`.
    Tabulated,
}

/// Spanwise boundary condition.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpanwiseKind {
    /// Periodic in `z` with period `depth`.
    Periodic,
    /// No-slip walls at `z = +-depth/2`.
    Walls,
}

/// Kind of driving flow.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FlowKind {
    /// Unbounded simple shear `u = gdot y e_x`.
    Shear,
    /// Pressure-driven channel flow at fixed flow rate.
    Channel,
}

/// Constitutive law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LawKind {
    /// `W = (Gs/2)(I1 + 1/(I2+1) - 1)`.
    NeoHookean,
    /// `W = (Gs/4)(I1^2 + 2 I1 - 2 I2 + C I2^2)`.
    Skalak,
}

/// Bending law (`membrane.bending`; the laws of `membrane_sh::bending`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum BendingLawKind {
    /// Linear isotropic moment `m = Gb (B - B_ref)`, transverse shear `q = P . div_s m`
    /// (the reference study's law; default of every scene).
    #[default]
    LinearIsotropic,
    /// Helfrich energy `(Gb/2) Int (2H - 2H_ref)^2 dS` and its first variation.
    Helfrich,
}

impl BendingLawKind {
    /// The membrane-sh kind.
    pub fn to_membrane(self) -> membrane_sh::BendingKind {
        match self {
            BendingLawKind::LinearIsotropic => membrane_sh::BendingKind::LinearIsotropic,
            BendingLawKind::Helfrich => membrane_sh::BendingKind::Helfrich,
        }
    }
}

/// Time integrator (`resolution.integrator`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorKind {
    /// Explicit adaptive Bogacki-Shampine 3(2) (`crate::integrate`).
    #[default]
    Explicit,
    /// Implicit-explicit ARS(4,4,3) with the linearized membrane response implicit
    /// (`crate::imex`).
    Imex,
}

/// How the global part is carried between its refreshes (`resolution.global_lag`, with
/// `resolution.global_every > 1`; docs/method.md, Time stepping).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum GlobalLagKind {
    /// The last solve's velocity at each surface point, held constant.
    #[default]
    Hold,
    /// Extrapolated linearly in time from the last two solves, point by point.
    Linear,
}

/// The allowed spellings of an enumerated key, or `None` for a free-form one.
pub(super) fn enum_choices(key: &str) -> Option<Vec<&'static str>> {
    Some(match key {
        "fidelity" => vec!["draft", "standard", "paper"],
        "geometry.kind" => vec![
            "unbounded",
            "channel",
            "duct",
            "constriction",
            "step",
            "tabulated",
        ],
        "geometry.spanwise" => vec!["periodic", "walls"],
        "flow.kind" => vec!["shear", "channel"],
        "membrane.law" => vec!["neo-hookean", "skalak"],
        "membrane.bending" => vec!["linear-isotropic", "helfrich"],
        "resolution.integrator" => vec!["explicit", "imex"],
        "resolution.global_lag" => vec!["hold", "linear"],
        "base" => super::presets::SCENE_PRESETS.to_vec(),
        _ => return None,
    })
}
