//! Loading: base preset + file + overrides, resolved once and validated.

use super::file::SceneFile;
use super::overrides::{check_leaves, merge, parse_override, set_path};
use super::presets::SCENE_PRESETS;
use super::resolved::Scene;
use crate::error::DriverError;

/// Where a scene comes from.
#[derive(Clone, Debug)]
pub enum SceneSource {
    /// A preset name.
    Preset(String),
    /// TOML text (file contents) and a name for messages.
    Text {
        /// File name, for messages.
        name: String,
        /// TOML contents.
        text: String,
    },
}

impl SceneSource {
    /// A preset name if it is one, else the contents of the file of that name.
    pub fn from_arg(arg: &str) -> Result<SceneSource, DriverError> {
        if SceneFile::preset(arg).is_some() {
            return Ok(SceneSource::Preset(arg.to_string()));
        }
        match std::fs::read_to_string(arg) {
            Ok(text) => Ok(SceneSource::Text {
                name: arg.to_string(),
                text,
            }),
            Err(_) => Err(DriverError::UnknownScene {
                name: arg.to_string(),
                presets: SCENE_PRESETS.join(", "),
            }),
        }
    }
}

/// Loads, overrides, resolves and validates a scene.
///
/// `fidelity` (from `--fidelity`) acts like `--set fidelity=NAME` placed before the overrides.
pub fn load_scene(
    source: &SceneSource,
    fidelity: Option<&str>,
    overrides: &[String],
) -> Result<Scene, DriverError> {
    let (base_name, file_table) = match source {
        SceneSource::Preset(p) => (p.clone(), toml::Table::new()),
        SceneSource::Text { name, text } => {
            let t: toml::Table = toml::from_str(text).map_err(|e| DriverError::Toml {
                source_name: name.clone(),
                message: e.to_string(),
            })?;
            let base = match t.get("base") {
                Some(toml::Value::String(s)) => s.clone(),
                Some(other) => {
                    return Err(DriverError::invalid(
                        "base",
                        other,
                        format!("one of {}", SCENE_PRESETS.join(", ")),
                    ));
                }
                None => "S4".to_string(),
            };
            (base, t)
        }
    };
    // `--set base=NAME` picks the base preset like `base = "NAME"` in the file (the last wins).
    let mut base_name = base_name;
    for text in overrides {
        if let Ok((key, value)) = parse_override(text)
            && key == "base"
        {
            base_name = match value {
                toml::Value::String(v) => v,
                other => other.to_string(),
            };
        }
    }
    let base = SceneFile::preset(&base_name).ok_or_else(|| {
        DriverError::invalid(
            "base",
            &base_name,
            format!("one of {}", SCENE_PRESETS.join(", ")),
        )
    })?;
    let mut table = toml::Table::try_from(&base).expect("a scene serializes");
    check_leaves(&file_table)?;
    merge(&mut table, &file_table);
    let mut over = toml::Table::new();
    if let Some(f) = fidelity {
        set_path(&mut over, "fidelity", toml::Value::String(f.to_string()))?;
    }
    for text in overrides {
        let (key, value) = parse_override(text)?;
        set_path(&mut over, &key, value)?;
    }
    check_leaves(&over)?;
    merge(&mut table, &over);
    let file: SceneFile = table
        .try_into()
        .map_err(|e: toml::de::Error| DriverError::Toml {
            source_name: "resolved scene".into(),
            message: e.to_string(),
        })?;
    let mut file = file;
    if !file.geometry.profile.is_empty() {
        let dir = match source {
            SceneSource::Text { name, .. } => std::path::Path::new(name).parent(),
            SceneSource::Preset(_) => None,
        };
        file.geometry.profile = anchored_path(&file.geometry.profile, dir);
    }
    let scene = file.resolve();
    scene.validate()?;
    Ok(scene)
}

/// `path` made absolute: a relative path is taken relative to `dir` (the scene file's directory)
/// or else to the current directory. The resolved scene then names the same file wherever the
/// run is resumed from.
fn anchored_path(path: &str, dir: Option<&std::path::Path>) -> String {
    let p = std::path::Path::new(path);
    let joined = match dir {
        Some(d) if p.is_relative() => d.join(p),
        _ => p.to_path_buf(),
    };
    std::path::absolute(&joined)
        .unwrap_or(joined)
        .to_string_lossy()
        .into_owned()
}

/// The resolved scene as TOML text (every default explicit).
pub fn scene_to_toml(scene: &Scene) -> String {
    toml::to_string(scene).expect("a scene serializes")
}
