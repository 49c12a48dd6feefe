//! Scenes (docs/model.md, Scenes): one TOML file, all values defaulted, every key a dotted path for
//! `--set key=value`.
//!
//! Resolution order (later wins): the base preset (`base = "S4"` in the file, or the preset
//! named on the command line; `S4` for a file without `base`), the file's own keys, then each
//! `--set` in order; then one resolve step fills every automatic value (the fidelity preset's
//! resolution knobs for the `resolution.*` keys left unset, the capsule start and end position
//! from the geometry) and [`Scene::validate`] checks every range of docs/errors.md.
//!
//! Two types: [`SceneFile`] is a scene as a preset or a file states it (the automatic keys
//! optional); [`Scene`] is the resolved scene, every value concrete, and the only one the rest
//! of the driver reads. Modules by concern:
//!
//! | module | holds |
//! |---|---|
//! | `kinds` | the enumerated values (`geometry.kind`, `membrane.law`, ...) |
//! | `sections` | the sections with plain defaults, shared by file and resolved scene |
//! | `file` | the TOML schema [`SceneFile`] and its optional keys |
//! | `presets` | the scene presets and the fidelity table ([`Fidelity::resolution`]) |
//! | `resolve` | the one resolve step [`SceneFile::resolve`] |
//! | `resolved` | the concrete [`Scene`] |
//! | `validate` | [`Scene::validate`]: errors name key, value and allowed range |
//! | `overrides` | dotted keys, `--set key=value`, key checking with suggestions |
//! | `load` | [`load_scene`]: preset + file + overrides, resolved and validated |
//! | `walls` | the walls as a channel: `sin^d`, rounded step, tabulated CSV ([`WallTable`]) |

mod file;
mod kinds;
mod load;
mod overrides;
mod presets;
mod resolve;
mod resolved;
mod sections;
mod validate;
mod walls;

pub use file::{CapsuleFile, ProtocolFile, ResolutionFile, SceneFile};
pub use kinds::{
    BendingLawKind, FlowKind, GeometryKind, GlobalLagKind, IntegratorKind, LawKind, SpanwiseKind,
};
pub use load::{SceneSource, load_scene, scene_to_toml};
pub(crate) use overrides::flatten;
pub use overrides::{closest_key, parse_override, scene_keys};
pub use presets::{Fidelity, SCENE_PRESETS};
pub use resolve::{POINTS_PER_CONSTRICTION, constriction_nx};
pub use resolve::{WALL_RESOLUTION_FRACTION, WALL_RESOLUTION_MAX_NX, wall_resolution_nx};
pub use resolved::{CapsuleConfig, ProtocolConfig, ResolutionConfig, Scene};
pub use sections::{FlowConfig, GeometryConfig, MembraneConfig, OutputConfig};
pub use walls::WallTable;
