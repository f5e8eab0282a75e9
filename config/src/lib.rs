//! Typed TOML configuration for every lfd process.
//!
//! A file is parsed into raw serde structs (`deny_unknown_fields`, every key optional), then
//! validated into typed values: a missing key takes the embedded default; an unknown key, a
//! wrong type or an out-of-range value fails with the file and the dotted key path. The
//! embedded defaults (no file at all) are what `config/presets/default.toml` spells out.
//!
//! Each section belongs to the crate that reads it: the owner deserializes its own raw struct
//! from [`Config::section`] and validates it with the shared checks of [`Section`] (lfd-loop
//! `[daemon]`, lfd-plant `[plant_process]`, lfd-client `[client]`, lfd-sim `[plant]`,
//! lfd-control `[controller]`, lfd-gateway `[gateway]`, lfdctl `[demo]`). This crate keeps the
//! layers, the key paths and layer names in errors, the presets, and the two sections every
//! process reads, `[robot]` and `[timing]`.
//!
//! One place per default: a literal default is a key of the embedded defaults
//! (`config/presets/default.toml`), which every load layers first, and owners read it with
//! [`Section::required`] rather than repeating it in code; a default computed from the arm
//! (the neutral pose, the plant's friction, the controller's gains) lives in the code that
//! computes it, and default.toml names the key without a value.
//!
//! The real-time loops never see this crate's types directly: binaries reduce them to the
//! plain `Copy` parameter structs of the algorithm libraries before arming.

pub mod credentials;
mod error;
mod layers;
pub mod preset;
mod raw;
mod section;
mod typed;

pub use credentials::CredentialsError;
pub use error::ConfigError;
pub use preset::{PRESETS, RobotPreset};
pub use section::{PATH_KEYS, RawRealtime, RawWait, Section, rebase_paths};
pub use typed::*;

use std::path::{Path, PathBuf};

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

/// The same five demonstrations with the gripper's orientation, shipped in
/// `config/demos/pick-and-place-oriented/` (gripper down with a wrist turn during the carry;
/// selected by `client.demonstrations.oriented = true`).
pub const SHIPPED_ORIENTED_DEMOS: [(&str, &str); 5] = [
    (
        "demo_1.csv",
        include_str!("../demos/pick-and-place-oriented/demo_1.csv"),
    ),
    (
        "demo_2.csv",
        include_str!("../demos/pick-and-place-oriented/demo_2.csv"),
    ),
    (
        "demo_3.csv",
        include_str!("../demos/pick-and-place-oriented/demo_3.csv"),
    ),
    (
        "demo_4.csv",
        include_str!("../demos/pick-and-place-oriented/demo_4.csv"),
    ),
    (
        "demo_5.csv",
        include_str!("../demos/pick-and-place-oriented/demo_5.csv"),
    ),
];

/// The documented default configuration, identical to what [`Config::default`] yields.
pub const DEFAULT_TOML: &str = include_str!("../presets/default.toml");

/// Name used in messages for configuration that came from no file.
pub const EMBEDDED: &str = "<embedded defaults>";

impl Config {
    /// Loads `path` if given, else the embedded defaults, on the default robot preset.
    pub fn load(path: Option<&Path>) -> Result<Config, ConfigError> {
        Config::load_for(path, None)
    }

    /// Loads `path` if given (else the embedded defaults) layered on the robot preset `robot`
    /// (`--robot`; `None`: the file's `[robot] preset`, or the default preset unless the file
    /// names its own URDF).
    pub fn load_for(path: Option<&Path>, robot: Option<&str>) -> Result<Config, ConfigError> {
        match path {
            Some(p) => {
                let text = std::fs::read_to_string(p).map_err(|source| ConfigError::Io {
                    path: p.to_owned(),
                    source,
                })?;
                let base = p.parent().map(Path::to_path_buf).unwrap_or_default();
                Config::from_toml_str_for(&text, &p.display().to_string(), &base, robot)
            }
            None => Config::from_toml_str_for("", EMBEDDED, &PathBuf::new(), robot),
        }
    }

    /// Reads and validates one TOML file. Relative paths inside it resolve against its folder.
    pub fn from_file(path: &Path) -> Result<Config, ConfigError> {
        Config::load_for(Some(path), None)
    }

    /// Parses and validates TOML text. `file` names it in errors; `base_dir` anchors relative
    /// paths.
    pub fn from_toml_str(text: &str, file: &str, base_dir: &Path) -> Result<Config, ConfigError> {
        Config::from_toml_str_for(text, file, base_dir, None)
    }

    /// [`Config::from_toml_str`] on the robot preset `robot` (see [`Config::load_for`]).
    pub fn from_toml_str_for(
        text: &str,
        file: &str,
        base_dir: &Path,
        robot: Option<&str>,
    ) -> Result<Config, ConfigError> {
        let layers = layers::Layers::build(DEFAULT_TOML, EMBEDDED, text, file, robot)?;
        // Every layer passed the raw parser on its own, so their merge has its shape too.
        let raw = toml::Value::Table(layers.merged.clone())
            .try_into()
            .map_err(|e: toml::de::Error| ConfigError::Parse {
                file: file.to_owned(),
                key: String::new(),
                line_col: None,
                message: e.message().to_owned(),
            })?;
        typed::validate(raw, &layers, file, base_dir)
    }
}

impl Default for Config {
    fn default() -> Self {
        // The embedded preset is tested to parse; a failure here is a build defect.
        Config::load(None).expect("embedded default config is valid (tested)")
    }
}

/// Calls `$f::<N>($args…)` with `N` the joint count `$n` (1 to [`MAX_JOINTS`], one arm per
/// value), so a binary
/// runs its generic, fixed-size code for the arm it was configured with. A count outside
/// that range (impossible for a validated [`RobotConfig`]) yields `Err($on_other)`.
#[macro_export]
macro_rules! for_joint_count {
    ($n:expr, $f:ident ( $($arg:expr),* $(,)? ), $on_other:expr) => {
        match $n {
            1 => $f::<1>($($arg),*),
            2 => $f::<2>($($arg),*),
            3 => $f::<3>($($arg),*),
            4 => $f::<4>($($arg),*),
            5 => $f::<5>($($arg),*),
            6 => $f::<6>($($arg),*),
            7 => $f::<7>($($arg),*),
            _ => Err($on_other),
        }
    };
}
