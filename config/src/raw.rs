//! Raw serde structs: exactly the file's shape, every key optional, unknown keys refused.

use std::collections::BTreeMap;

use serde::Deserialize;
use serde::de::IgnoredAny;

use crate::ConfigError;

/// The whole file: the sections this crate reads ([robot], [timing]) as raw structs, the
/// others only named, so a misspelt section is refused. Their owners read them through
/// [`crate::Config::section`]: lfd-loop `[daemon]`, lfd-plant `[plant_process]`, lfd-client
/// `[client]`, lfd-sim `[plant]`, lfd-control `[controller]`, lfdctl `[demo]`, lfd-gateway
/// `[gateway]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
#[allow(dead_code)]
pub(crate) struct RawConfig {
    pub robot: Option<RawRobot>,
    pub timing: Option<RawTiming>,
    pub daemon: Option<IgnoredAny>,
    pub plant_process: Option<IgnoredAny>,
    pub client: Option<IgnoredAny>,
    pub plant: Option<IgnoredAny>,
    pub controller: Option<IgnoredAny>,
    pub demo: Option<IgnoredAny>,
    pub gateway: Option<IgnoredAny>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRobot {
    // Read from the layers, which decide the preset before this struct exists.
    #[allow(dead_code)]
    pub preset: Option<String>,
    pub urdf: Option<String>,
    pub joints: Option<Vec<String>>,
    pub neutral_rad: Option<Vec<f64>>,
    pub end_frame: Option<String>,
    pub locked_joints_rad: Option<BTreeMap<String, f64>>,
    pub gravity_mps2: Option<[f64; 3]>,
    pub effort_limit_overrides_nm: Option<BTreeMap<String, f64>>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawTiming {
    pub rate_hz: Option<u32>,
    pub coupling: Option<String>,
}

/// Parses TOML text into the raw structs, reporting the key path of the first problem.
pub(crate) fn parse(text: &str, file: &str) -> Result<RawConfig, ConfigError> {
    let de = toml::Deserializer::parse(text).map_err(|e| parse_error(file, "", text, &e))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let key = e.path().to_string();
        let key = if key == "." { String::new() } else { key };
        parse_error(file, &key, text, e.inner())
    })
}

pub(crate) fn parse_error(file: &str, key: &str, text: &str, e: &toml::de::Error) -> ConfigError {
    let line_col = e.span().map(|span| line_col(text, span.start));
    ConfigError::Parse {
        file: file.to_owned(),
        key: key.to_owned(),
        line_col,
        message: e.message().to_owned(),
    }
}

fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before
        .rfind('\n')
        .map_or(before.len(), |nl| before.len() - nl - 1)
        + 1;
    (line, col)
}
