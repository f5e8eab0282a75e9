//! `[plant_process]`: how the lfd-plant process waits for commands and when it brakes, read
//! from its section of the configuration ([`PlantProcessSection`] on `lfd_config::Config`).
//! What the simulated arm is (`[plant]`) is lfd-sim's section.

use lfd_config::{Config, ConfigError, RawRealtime, RawWait};
use lfd_rt::{RealtimeSetup, WaitStrategy};
use serde::Deserialize;

/// `[plant_process]` as written; every literal default is in the embedded defaults.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlantProcess {
    wait: Option<RawWait>,
    realtime: Option<RawRealtime>,
    command_timeout_ms: Option<f64>,
}

/// `[plant_process]`, validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantProcessConfig {
    /// How the plant waits for the next command (lockstep) or deadline (free-running).
    pub wait: WaitStrategy,
    /// Scheduling set-up.
    pub realtime: RealtimeSetup,
    /// No command for this long → brake and flag it.
    pub command_timeout_ns: u64,
}

/// The `[plant_process]` section of a configuration.
pub trait PlantProcessSection {
    /// `[plant_process]` validated: errors name `plant_process.<key>` and the layer that set it.
    fn plant_process(&self) -> Result<PlantProcessConfig, ConfigError>;
}

impl PlantProcessSection for Config {
    fn plant_process(&self) -> Result<PlantProcessConfig, ConfigError> {
        let s = self.section("plant_process");
        let p: RawPlantProcess = s.read()?;
        let key = "plant_process.command_timeout_ms";
        Ok(PlantProcessConfig {
            wait: s.wait(p.wait)?,
            realtime: s.realtime(p.realtime)?,
            command_timeout_ns: s.ms_to_ns(
                key,
                s.required(key, p.command_timeout_ms)?,
                2.0,
                1000.0,
            )?,
        })
    }
}
