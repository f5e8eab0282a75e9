//! Validated configuration: typed values with units, defaults filled in.

use std::path::{Path, PathBuf};

use crate::layers::Layers;
use crate::raw::RawConfig;
use crate::{ConfigError, Section};
pub use lfd_rt::{RealtimeSetup, WaitStrategy};

/// The layered configuration with the sections every process reads (`[robot]`, `[timing]`)
/// validated; each other section is read by its owner through [`Config::section`].
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Where it came from, for messages.
    pub source: String,
    /// `[robot]`: which URDF and which arm.
    pub robot: RobotConfig,
    /// `[timing]`: the loop rate and how daemon and plant are coupled.
    pub timing: TimingConfig,
    /// Which layer set each key, for errors found once the arm model is known and for the
    /// sections their owners read ([`Config::section`]).
    pub(crate) origins: Layers,
    /// The user's file's folder, against which its relative paths resolve.
    pub(crate) base_dir: PathBuf,
}

impl Config {
    /// The layer (file, preset or embedded defaults) that set `key`.
    pub fn origin_of(&self, key: &str) -> &str {
        self.origins.origin(key)
    }
}

/// A per-joint array key as `N` values; an error naming the key if its length differs.
pub fn per_joint<const N: usize>(
    file: &str,
    key: &str,
    v: &[f64],
) -> Result<[f64; N], ConfigError> {
    v.try_into().map_err(|_| {
        ConfigError::invalid(
            file,
            key,
            format!("{} values", v.len()),
            format!("{N} values, one per joint of robot.joints"),
        )
    })
}

/// Where the robot description comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum UrdfSource {
    /// A URDF shipped with (and embedded in) the project: `urdf = "builtin:<name>"`, one of
    /// [`crate::preset::BUILTIN_URDFS`].
    Builtin(String),
    /// A URDF file on disk.
    File(PathBuf),
}

impl std::fmt::Display for UrdfSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            UrdfSource::Builtin(name) => write!(f, "builtin:{name}"),
            UrdfSource::File(p) => write!(f, "{}", p.display()),
        }
    }
}

/// `[robot]`.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotConfig {
    /// The preset the configuration was layered on, if any.
    pub preset: Option<String>,
    /// The URDF.
    pub urdf: UrdfSource,
    /// The moving joints, root to tip (1 to [`MAX_JOINTS`]).
    pub joints: Vec<String>,
    /// The frame whose pose is the end-effector pose.
    pub end_frame: String,
    /// The pose the controller's gains are designed at and the plant starts in, one value per
    /// joint; `None`: the middle of each joint's limits (lfd-model's
    /// `RobotSection::neutral_for`).
    pub neutral_rad: Option<Vec<f64>>,
    /// Values at which other joints are locked (others not listed: 0).
    pub locked_joints_rad: Vec<(String, f64)>,
    /// Gravity in the URDF root frame.
    pub gravity_mps2: [f64; 3],
    /// Effort limits replacing the URDF's, by joint name (for URDFs known to be wrong).
    pub effort_limit_overrides_nm: Vec<(String, f64)>,
}

pub use lfd_vocab::MAX_JOINTS;

impl RobotConfig {
    /// The number of moving joints.
    pub fn joint_count(&self) -> usize {
        self.joints.len()
    }
}

/// How daemon and plant advance together.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Coupling {
    /// The plant integrates exactly one period per command (deterministic).
    Lockstep,
    /// The plant runs on its own clock with a zero-order hold on the last command.
    FreeRunning,
}

/// `[timing]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimingConfig {
    /// Loop rate.
    pub rate_hz: u32,
    /// `1e9 / rate_hz`.
    pub period_ns: u64,
    /// Daemon ↔ plant coupling.
    pub coupling: Coupling,
}

/// Turns the merged layers into typed values: the shared sections checked, the others left
/// to their owners.
pub(crate) fn validate(
    raw: RawConfig,
    layers: &Layers,
    file: &str,
    base: &Path,
) -> Result<Config, ConfigError> {
    let section = |name| Section {
        name,
        layers,
        file,
        base_dir: base,
    };
    Ok(Config {
        source: file.to_owned(),
        robot: section("robot").robot(raw.robot.unwrap_or_default())?,
        timing: section("timing").timing(raw.timing.unwrap_or_default())?,
        origins: layers.clone(),
        base_dir: base.to_owned(),
    })
}

impl Section<'_> {
    fn robot(&self, r: crate::raw::RawRobot) -> Result<RobotConfig, ConfigError> {
        let urdf = match r.urdf.as_deref() {
            None => {
                return Err(self.invalid(
                    "robot.urdf",
                    "nothing",
                    "a URDF: \"builtin:<name>\", a path, or a robot.preset that names one",
                ));
            }
            Some(p) => match p.strip_prefix("builtin:") {
                Some(name) if crate::preset::builtin_urdf(name).is_some() => {
                    UrdfSource::Builtin(name.to_owned())
                }
                Some(_) => {
                    return Err(self.invalid(
                        "robot.urdf",
                        format!("{p:?}"),
                        "\"builtin:baxter\", \"builtin:panda\", \"builtin:ur5\" or a path",
                    ));
                }
                None if p.is_empty() => {
                    return Err(self.invalid("robot.urdf", "\"\"", "a built-in URDF or a path"));
                }
                None => UrdfSource::File(self.path("robot.urdf", p)),
            },
        };
        let joints = r.joints.unwrap_or_default();
        if !(1..=MAX_JOINTS).contains(&joints.len()) {
            return Err(self.invalid(
                "robot.joints",
                format!("{} names", joints.len()),
                format!("1 to {MAX_JOINTS} joint names of {urdf}, root to tip"),
            ));
        }
        let end_frame = r.end_frame.ok_or_else(|| {
            self.invalid("robot.end_frame", "nothing", format!("a link of {urdf}"))
        })?;
        if let Some(n) = &r.neutral_rad {
            for (i, q) in n.iter().enumerate() {
                self.finite_in(&format!("robot.neutral_rad[{i}]"), *q, -1e3, 1e3)?;
            }
        }
        let locked_joints_rad = r
            .locked_joints_rad
            .unwrap_or_default()
            .into_iter()
            .map(|(k, v)| {
                let key = format!("robot.locked_joints_rad.{k}");
                self.finite_in(&key, v, -1e3, 1e3).map(|v| (k, v))
            })
            .collect::<Result<_, _>>()?;
        let gravity_mps2 = self.required("robot.gravity_mps2", r.gravity_mps2)?;
        for (i, g) in gravity_mps2.iter().enumerate() {
            self.finite_in(&format!("robot.gravity_mps2[{i}]"), *g, -100.0, 100.0)?;
        }
        let effort_limit_overrides_nm = r
            .effort_limit_overrides_nm
            .unwrap_or_default()
            .into_iter()
            .map(|(k, v)| {
                let key = format!("robot.effort_limit_overrides_nm.{k}");
                if v.is_finite() && v > 0.0 && v <= 1e4 {
                    Ok((k, v))
                } else {
                    Err(self.invalid(&key, v, "a finite torque in (0, 10000] N·m"))
                }
            })
            .collect::<Result<_, _>>()?;
        Ok(RobotConfig {
            preset: self.layers.preset.map(|p| p.name.to_owned()),
            urdf,
            joints,
            end_frame,
            neutral_rad: r.neutral_rad,
            locked_joints_rad,
            gravity_mps2,
            effort_limit_overrides_nm,
        })
    }

    fn timing(&self, t: crate::raw::RawTiming) -> Result<TimingConfig, ConfigError> {
        let rate_hz = self.required("timing.rate_hz", t.rate_hz)?;
        if !(100..=10_000).contains(&rate_hz) {
            return Err(self.invalid("timing.rate_hz", rate_hz, "an integer in [100, 10000]"));
        }
        let coupling = match self.required("timing.coupling", t.coupling)?.as_str() {
            "lockstep" => Coupling::Lockstep,
            "free_running" => Coupling::FreeRunning,
            other => {
                return Err(self.invalid(
                    "timing.coupling",
                    format!("{other:?}"),
                    "\"lockstep\" or \"free_running\"",
                ));
            }
        };
        Ok(TimingConfig {
            rate_hz,
            period_ns: 1_000_000_000 / u64::from(rate_hz),
            coupling,
        })
    }
}

/// Whether `id` can be one chunk of a Zenoh key expression and a file-name-safe label:
/// 1 to 64 of `A-Z a-z 0-9 _ - .` (robot ids and user names).
pub fn valid_robot_id(id: &str) -> bool {
    (1..=64).contains(&id.len())
        && id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.'))
}
