//! Typed TOML configuration for every lfd process.
//!
//! A file is parsed into raw serde structs (`deny_unknown_fields`, every key optional), then
//! validated into typed values: a missing key takes the embedded default, an unknown key, a
//! wrong type or an out-of-range value fails with the file and the dotted key path. The
//! embedded defaults (no file at all) are what `config/presets/default.toml` spells out.
//!
//! The real-time loops never see this crate's types directly: binaries reduce them to the
//! plain `Copy` parameter structs of the algorithm libraries before arming.

mod error;
mod raw;
mod typed;

pub use error::ConfigError;
pub use typed::*;

use std::path::{Path, PathBuf};

/// The Baxter URDF shipped with the project (`config/robots/baxter/`), embedded so every
/// binary runs from any directory without a config file.
pub const BAXTER_URDF: &str = include_str!("../robots/baxter/baxter.urdf");

/// The five pick-and-place demonstrations shipped in `config/demos/pick-and-place/` (file
/// name, CSV text), embedded so learning works from any directory.
pub const SHIPPED_DEMOS: [(&str, &str); 5] = [
    (
        "demo_1.csv",
        include_str!("../demos/pick-and-place/demo_1.csv"),
    ),
    (
        "demo_2.csv",
        include_str!("../demos/pick-and-place/demo_2.csv"),
    ),
    (
        "demo_3.csv",
        include_str!("../demos/pick-and-place/demo_3.csv"),
    ),
    (
        "demo_4.csv",
        include_str!("../demos/pick-and-place/demo_4.csv"),
    ),
    (
        "demo_5.csv",
        include_str!("../demos/pick-and-place/demo_5.csv"),
    ),
];

/// The documented default configuration, identical to what [`Config::default`] yields.
pub const DEFAULT_TOML: &str = include_str!("../presets/default.toml");

/// Name used in messages for configuration that came from no file.
pub const EMBEDDED: &str = "<embedded defaults>";

impl Config {
    /// Loads `path` if given, else the embedded defaults.
    pub fn load(path: Option<&Path>) -> Result<Config, ConfigError> {
        match path {
            Some(p) => Config::from_file(p),
            None => Ok(Config::default()),
        }
    }

    /// Reads and validates one TOML file. Relative paths inside it resolve against its folder.
    pub fn from_file(path: &Path) -> Result<Config, ConfigError> {
        let text = std::fs::read_to_string(path).map_err(|source| ConfigError::Io {
            path: path.to_owned(),
            source,
        })?;
        let base = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Config::from_toml_str(&text, &path.display().to_string(), &base)
    }

    /// Parses and validates TOML text. `file` names it in errors; `base_dir` anchors relative
    /// paths.
    pub fn from_toml_str(text: &str, file: &str, base_dir: &Path) -> Result<Config, ConfigError> {
        let raw = raw::parse(text, file)?;
        typed::validate(raw, file, base_dir)
    }
}

impl Default for Config {
    fn default() -> Self {
        // The embedded preset is tested to parse; a failure here is a build defect.
        Config::from_toml_str(DEFAULT_TOML, EMBEDDED, &PathBuf::new())
            .expect("embedded default config is valid (tested)")
    }
}
