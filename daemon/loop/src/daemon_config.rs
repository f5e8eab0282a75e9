//! `[daemon]`: lfdd's wait, scheduling, supervision thresholds and state directory, read from
//! its section of the configuration ([`DaemonSection`] on `lfd_config::Config`). The loop
//! core takes its thresholds from here ([`crate::CoreSection`]); lfdd and the echo probe,
//! which waits and schedules as lfdd does, take the rest.

use std::path::PathBuf;

use lfd_config::{Config, ConfigError, RawRealtime, RawWait, Section};
use lfd_rt::{RealtimeSetup, WaitStrategy};
use serde::Deserialize;

/// `[daemon]` as written; every literal default is in the embedded defaults.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDaemon {
    wait: Option<RawWait>,
    realtime: Option<RawRealtime>,
    state_dir: Option<String>,
    plant_timeout_ms: Option<f64>,
    plant_wait_us: Option<u32>,
    warm_tick: Option<bool>,
    setpoint_timeout_ms: Option<f64>,
    setpoint_buffer: Option<u32>,
    hold_decel_rad_s2: Option<f64>,
    overrun_fault_streak: Option<u32>,
    status_rate_hz: Option<f64>,
    auto_reset: Option<bool>,
    telemetry_every_ticks: Option<u32>,
    replay_log_max_mb: Option<u32>,
    replay_logs_kept: Option<u32>,
}

/// `[daemon]`, validated.
#[derive(Debug, Clone, PartialEq)]
pub struct DaemonConfig {
    /// How the tick waits for its deadline.
    pub wait: WaitStrategy,
    /// Scheduling set-up.
    pub realtime: RealtimeSetup,
    /// Base of the state directory (see [`DaemonConfig::state_dir_for`]).
    pub state_dir: Option<PathBuf>,
    /// No fresh plant state for this long → fault `plant_lost`; the loop counts it in its own
    /// ticks at the configured rate ([`crate::CoreSection::core_params`]).
    pub plant_timeout_ns: u64,
    /// How long a tick polls for the plant's answer before counting it late.
    pub plant_wait_ns: u64,
    /// Whether the hybrid wait runs a dry run of the controller on the last plant state when
    /// it wakes into its spin window (warm caches for the tick); only with `wait` hybrid, and
    /// on by default with it.
    pub warm_tick: bool,
    /// No setpoint due for this long while tracking → hold, `setpoint_lost`; counted in ticks
    /// like `plant_timeout_ns`.
    pub setpoint_timeout_ns: u64,
    /// Setpoints buffered ahead (preallocated ring).
    pub setpoint_buffer: usize,
    /// Deceleration used to bring the hold target to rest.
    pub hold_decel_rad_s2: f64,
    /// Consecutive overruns that fault the loop.
    pub overrun_fault_streak: u32,
    /// Status publication rate.
    pub status_rate_hz: f64,
    /// Leave SafeStop by itself once the cause has been gone for a second.
    pub auto_reset: bool,
    /// Telemetry CSV decimation: one row every this many ticks (0: no telemetry file).
    pub telemetry_every_ticks: u32,
    /// Size bound of the replay log of one run, bytes (0: no replay log); past it recording
    /// stops, so the log stays replayable from the start.
    pub replay_log_max_bytes: u64,
    /// Replay logs of earlier runs kept beside the current one (`replay.1.lfdlog`, …).
    pub replay_logs_kept: u32,
}

impl DaemonConfig {
    /// The state directory of the daemon on `prefix`: `state_dir` if configured, else
    /// `$STATE_DIRECTORY` (systemd), else `$XDG_STATE_HOME/lfd`, else `~/.local/state/lfd`,
    /// else the system temporary directory's `lfd` — with the prefix appended, so daemons on
    /// different prefixes never share files. lfdd and lfdctl agree on it through this function.
    pub fn state_dir_for(&self, prefix: &str) -> PathBuf {
        let env = |k: &str| {
            std::env::var_os(k)
                .filter(|v| !v.is_empty())
                .map(PathBuf::from)
        };
        let base = self
            .state_dir
            .clone()
            .or_else(|| env("STATE_DIRECTORY"))
            .or_else(|| env("XDG_STATE_HOME").map(|p| p.join("lfd")))
            .or_else(|| env("HOME").map(|p| p.join(".local/state/lfd")))
            .unwrap_or_else(|| std::env::temp_dir().join("lfd"));
        base.join(prefix)
    }
}

/// The `[daemon]` section of a configuration.
pub trait DaemonSection {
    /// `[daemon]` validated: errors name `daemon.<key>` and the layer that set it.
    fn daemon(&self) -> Result<DaemonConfig, ConfigError>;
}

impl DaemonSection for Config {
    fn daemon(&self) -> Result<DaemonConfig, ConfigError> {
        let s = self.section("daemon");
        validate(&s, s.read()?)
    }
}

fn validate(s: &Section<'_>, d: RawDaemon) -> Result<DaemonConfig, ConfigError> {
    let ms =
        |key: &str, v: Option<f64>, lo: f64, hi: f64| s.ms_to_ns(key, s.required(key, v)?, lo, hi);
    let wait = s.wait(d.wait)?;
    let hybrid = matches!(wait, WaitStrategy::Hybrid { .. });
    // On with the hybrid wait unless turned off (a lower compute time for the same CPU);
    // asked for with another wait, it would have no window to run in.
    let warm_tick = d.warm_tick.unwrap_or(hybrid);
    if warm_tick && !hybrid {
        return Err(s.invalid(
            "daemon.warm_tick",
            true,
            "false unless daemon.wait.strategy = \"hybrid\" (the dry run fills its spin window)",
        ));
    }
    let plant_wait_us = s.int_in(
        "daemon.plant_wait_us",
        d.plant_wait_us,
        0..=900,
        "an integer in [0, 900] µs",
    )?;
    let replay_log_max_mb = s.int_in(
        "daemon.replay_log_max_mb",
        d.replay_log_max_mb,
        0..=65_536,
        "an integer in [0, 65536] MiB (0: off)",
    )?;
    Ok(DaemonConfig {
        wait,
        warm_tick,
        realtime: s.realtime(d.realtime)?,
        state_dir: d.state_dir.map(|p| s.path("daemon.state_dir", &p)),
        plant_timeout_ns: ms("daemon.plant_timeout_ms", d.plant_timeout_ms, 1.0, 1000.0)?,
        plant_wait_ns: u64::from(plant_wait_us) * 1000,
        setpoint_timeout_ns: ms(
            "daemon.setpoint_timeout_ms",
            d.setpoint_timeout_ms,
            2.0,
            1000.0,
        )?,
        setpoint_buffer: s.int_in(
            "daemon.setpoint_buffer",
            d.setpoint_buffer,
            4..=4096,
            "an integer in [4, 4096]",
        )? as usize,
        hold_decel_rad_s2: s.finite_in(
            "daemon.hold_decel_rad_s2",
            s.required("daemon.hold_decel_rad_s2", d.hold_decel_rad_s2)?,
            0.1,
            100.0,
        )?,
        overrun_fault_streak: s.int_in(
            "daemon.overrun_fault_streak",
            d.overrun_fault_streak,
            1..=u32::MAX,
            "an integer ≥ 1",
        )?,
        status_rate_hz: s.finite_in(
            "daemon.status_rate_hz",
            s.required("daemon.status_rate_hz", d.status_rate_hz)?,
            0.5,
            100.0,
        )?,
        auto_reset: s.required("daemon.auto_reset", d.auto_reset)?,
        telemetry_every_ticks: s.int_in(
            "daemon.telemetry_every_ticks",
            d.telemetry_every_ticks,
            0..=100_000,
            "an integer in [0, 100000] (0: off)",
        )?,
        replay_log_max_bytes: u64::from(replay_log_max_mb) << 20,
        replay_logs_kept: s.int_in(
            "daemon.replay_logs_kept",
            d.replay_logs_kept,
            0..=100,
            "an integer in [0, 100]",
        )?,
    })
}
