//! Raw serde structs: exactly the file's shape, every key optional, unknown keys refused.

use std::collections::BTreeMap;

use serde::Deserialize;

use crate::ConfigError;

/// The whole file.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawConfig {
    pub robot: Option<RawRobot>,
    pub timing: Option<RawTiming>,
    pub daemon: Option<RawDaemon>,
    pub plant_process: Option<RawPlantProcess>,
    pub client: Option<RawClient>,
    // Only named here, so a misspelt section is refused; their owners (lfd-sim,
    // lfd-control) read them through `Config::section`.
    #[allow(dead_code)]
    pub plant: Option<serde::de::IgnoredAny>,
    #[allow(dead_code)]
    pub controller: Option<serde::de::IgnoredAny>,
    pub demo: Option<RawDemo>,
    pub gateway: Option<RawGateway>,
}

/// `[gateway]`: lfd-gateway's Zenoh identity, endpoints and security.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGateway {
    pub robot_id: Option<String>,
    pub mode: Option<String>,
    pub listen: Option<Vec<String>>,
    pub connect: Option<Vec<String>>,
    pub arm_state_hz: Option<f64>,
    pub security: Option<RawGatewaySecurity>,
}

/// `[gateway.security]`: who may command the arm through the gateway.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawGatewaySecurity {
    pub read_only: Option<bool>,
    pub users_file: Option<String>,
    pub command_users: Option<Vec<String>>,
    pub user: Option<String>,
    pub password_file: Option<String>,
}

/// `[demo]`: what `lfdctl demo` does by default on this robot.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDemo {
    pub goal_m: Option<[f64; 3]>,
    pub goal2_m: Option<[f64; 3]>,
}

/// `[client.demonstrations]`: where the shipped demonstrations are placed for this robot.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDemonstrations {
    pub oriented: Option<bool>,
    pub scale: Option<[f64; 3]>,
    pub from_m: Option<[f64; 3]>,
    pub to_m: Option<[f64; 3]>,
    pub from_rpy_rad: Option<[f64; 3]>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawObstacle {
    pub id: u32,
    pub centre_m: [f64; 3],
    pub radius_m: f64,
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

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawWait {
    pub strategy: Option<String>,
    pub spin_window_us: Option<u32>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawRealtime {
    pub cpu: Option<i64>,
    pub priority: Option<i64>,
    pub lock_memory: Option<bool>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawDaemon {
    pub wait: Option<RawWait>,
    pub realtime: Option<RawRealtime>,
    pub state_dir: Option<String>,
    pub plant_timeout_ms: Option<f64>,
    pub plant_wait_us: Option<u32>,
    pub warm_tick: Option<bool>,
    pub setpoint_timeout_ms: Option<f64>,
    pub setpoint_buffer: Option<u32>,
    pub hold_decel_rad_s2: Option<f64>,
    pub overrun_fault_streak: Option<u32>,
    pub status_rate_hz: Option<f64>,
    pub auto_reset: Option<bool>,
    pub telemetry_every_ticks: Option<u32>,
    pub replay_log_max_mb: Option<u32>,
    pub replay_logs_kept: Option<u32>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawPlantProcess {
    pub wait: Option<RawWait>,
    pub realtime: Option<RawRealtime>,
    pub command_timeout_ms: Option<f64>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RawClient {
    pub model: Option<String>,
    pub lead_ticks: Option<u32>,
    pub tau_s: Option<f64>,
    pub orientation_rpy_rad: Option<[f64; 3]>,
    pub arrival_tolerance_m: Option<f64>,
    pub arrival_tolerance_rad: Option<f64>,
    pub workspace_min_m: Option<[f64; 3]>,
    pub workspace_max_m: Option<[f64; 3]>,
    pub demonstrations: Option<RawDemonstrations>,
    pub max_obstacles: Option<u32>,
    pub obstacles: Option<Vec<RawObstacle>>,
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
