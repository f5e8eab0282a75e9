//! Validated configuration: typed values with units, defaults filled in.

use std::path::{Path, PathBuf};

use crate::raw::{RawConfig, RawRealtime, RawWait};
use crate::{BAXTER_URDF, ConfigError, EMBEDDED};
pub use lfd_rt::{RealtimeSetup, WaitStrategy};

/// Everything any lfd process is configured with.
#[derive(Debug, Clone, PartialEq)]
pub struct Config {
    /// Where it came from, for messages.
    pub source: String,
    /// `[robot]`: which URDF and which arm.
    pub robot: RobotConfig,
    /// `[timing]`: the loop rate and how daemon and plant are coupled.
    pub timing: TimingConfig,
    /// `[daemon]`: lfdd's loop, supervision and state directory.
    pub daemon: DaemonConfig,
    /// `[plant_process]`: the lfd-plant process's own waiting and timeouts.
    pub plant_process: PlantProcessConfig,
    /// `[client]`: lfd-client's streaming.
    pub client: ClientConfig,
    /// `[plant]`: the simulated arm's unmodelled dynamics (validated).
    pub plant: lfd_sim::PlantParams,
    /// `[controller]`: gain overrides; see [`Config::controller_params`].
    pub controller: ControllerOverrides,
}

/// `[controller]` as written: overrides applied to the gains derived from the arm model.
#[derive(Debug, Clone, Default)]
pub struct ControllerOverrides {
    raw: crate::raw::RawController,
    file: String,
}

impl PartialEq for ControllerOverrides {
    fn eq(&self, other: &Self) -> bool {
        format!("{:?}", self.raw) == format!("{:?}", other.raw)
    }
}

/// Baxter's neutral pose, where the inertias that scale the default gains are taken.
pub const NEUTRAL_RAD: [f64; 7] = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];

impl Config {
    /// The loop core's parameters for `model`: the controller ([`Config::controller_params`]),
    /// the safety thresholds and setpoint rules of `[daemon]`, and the joint limits of the
    /// model. The daemon, `lfdctl sim` and `lfdctl replay` all build their core from this.
    pub fn core_params(
        &self,
        model: &lfd_model::BaxterArm,
    ) -> Result<lfd_loop::CoreParams, ConfigError> {
        use lfd_loop::JointVector;
        let controller = self.controller_params(model)?;
        let joints = model.joints();
        let d = &self.daemon;
        Ok(lfd_loop::CoreParams {
            period_ns: self.timing.period_ns,
            controller,
            safety: lfd_loop::safety::SafetyLimits {
                // The thresholds are counted in the loop's own ticks (a host stall that freezes
                // the loop too is not a lost peer): the configured time at the configured rate.
                plant_timeout_ticks: d.plant_timeout_ns.div_ceil(self.timing.period_ns),
                setpoint_timeout_ticks: d.setpoint_timeout_ns.div_ceil(self.timing.period_ns),
                overrun_fault_streak: d.overrun_fault_streak,
                auto_reset: d.auto_reset,
            },
            setpoint_limits: lfd_loop::setpoints::SetpointLimits {
                lower_rad: JointVector::from_fn(|i, _| joints[i].lower_rad),
                upper_rad: JointVector::from_fn(|i, _| joints[i].upper_rad),
                max_jump_rad: JointVector::from_fn(|i, _| controller.k_b_rad[i]),
            },
            setpoint_buffer: d.setpoint_buffer,
            hold_decel_rad_s2: d.hold_decel_rad_s2,
        })
    }
}

impl Config {
    /// The controller's parameters for `model`: gains scaled by the model's inertia at the
    /// neutral pose ([`lfd_control::ControllerParams::for_arm`]), then `[controller]`
    /// overrides, then validation (errors name `controller.<key>[joint]`).
    pub fn controller_params(
        &self,
        model: &lfd_model::BaxterArm,
    ) -> Result<lfd_control::ControllerParams<7>, ConfigError> {
        use lfd_control::{ControllerParams, JointLimits, SwitchingTerm};
        let joints = model.joints();
        let limits: [JointLimits; 7] = std::array::from_fn(|i| JointLimits {
            lower_rad: joints[i].lower_rad,
            upper_rad: joints[i].upper_rad,
            velocity_rad_s: joints[i].velocity_rad_s,
            effort_nm: joints[i].effort_nm,
        });
        // Gains scale with each joint's effective inertia 1/(M⁻¹)_jj at the neutral pose
        // (lfd-control `design`). The diagonal M_jj over-gains the coupled shoulder: measured
        // in lfdd, s0 then chatters between ±50 N·m at the Nyquist rate while holding.
        let m = model.mass_matrix(&nalgebra::SVector::from_column_slice(&NEUTRAL_RAD));
        let inertia = lfd_control::effective_inertia(&m).ok_or_else(|| {
            ConfigError::invalid(
                &self.source,
                "robot",
                "a singular mass matrix at the neutral pose",
                "a URDF whose moving bodies have mass and inertia",
            )
        })?;
        let mut p = ControllerParams::for_arm(&limits, &inertia);
        let o = &self.controller.raw;
        let file = &self.controller.file;
        macro_rules! set {
            ($($f:ident),*) => { $( if let Some(v) = o.$f { p.$f = v; } )* };
        }
        set!(k_e, k_p1, k_p2, k_s, k_b_rad, gamma, kappa, dead_zone_rad_s);
        if let Some(l) = o.learning {
            p.learning = l;
        }
        let width = o.boundary_layer_rad_s;
        p.switching = match o.switching.as_deref() {
            None => match (p.switching, width) {
                (SwitchingTerm::BoundaryLayer { .. }, Some(w)) => {
                    SwitchingTerm::BoundaryLayer { width_rad_s: w }
                }
                (s, _) => s,
            },
            Some("sign") => SwitchingTerm::Sign,
            Some("boundary_layer") => SwitchingTerm::BoundaryLayer {
                width_rad_s: width.unwrap_or(lfd_control::design::BOUNDARY_LAYER_RAD_S),
            },
            Some(other) => {
                return Err(ConfigError::invalid(
                    file,
                    "controller.switching",
                    format!("{other:?}"),
                    "\"sign\" or \"boundary_layer\"",
                ));
            }
        };
        if let Some(f) = &o.faults {
            if let Some(v) = f.error_fraction_of_bound {
                p.faults.error_fraction_of_bound = v;
            }
            if let Some(v) = f.max_saturation_s {
                p.faults.max_saturation_s = v;
            }
        }
        if let Some(c) = &o.cmac {
            if let Some(v) = c.layers {
                p.cmac.layers = v;
            }
            if let Some(v) = c.table_size {
                p.cmac.table_size = v;
            }
            if let Some(v) = c.receptive_width {
                p.cmac.receptive_width = v;
            }
            for i in 0..7 {
                if let Some(n) = c.position_cells {
                    p.cmac.position_rad[i].cells = n;
                }
                if let Some(n) = c.velocity_cells {
                    p.cmac.velocity_rad_s[i].cells = n;
                }
                if let Some(n) = c.acceleration_cells {
                    p.cmac.acceleration_rad_s2[i].cells = n;
                }
                if let Some(a) = c.acceleration_range_rad_s2 {
                    p.cmac.acceleration_rad_s2[i].low = -a;
                    p.cmac.acceleration_rad_s2[i].high = a;
                }
            }
        }
        p.validate().map_err(|e| {
            let key = match e.joint {
                Some(j) => format!("controller.{}[{j}]", e.field),
                None => format!("controller.{}", e.field),
            };
            ConfigError::invalid(file, key, e.value, e.allowed)
        })?;
        Ok(p)
    }
}

/// Where the robot description comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum UrdfSource {
    /// The Baxter URDF shipped with (and embedded in) the project: `urdf = "builtin:baxter"`.
    BuiltinBaxter,
    /// A URDF file on disk.
    File(PathBuf),
}

/// `[robot]`.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotConfig {
    /// The URDF.
    pub urdf: UrdfSource,
    /// The moving joints, root to tip.
    pub joints: Vec<String>,
    /// The frame whose pose is the end-effector pose.
    pub end_frame: String,
    /// Values at which other joints are locked (others not listed: 0).
    pub locked_joints_rad: Vec<(String, f64)>,
    /// Gravity in the URDF root frame.
    pub gravity_mps2: [f64; 3],
    /// Effort limits replacing the URDF's, by joint name. Baxter's URDF gives s1 50 N·m but
    /// gravity alone needs ~57 N·m there; Rethink's own description uses 100 N·m.
    pub effort_limit_overrides_nm: Vec<(String, f64)>,
}

impl RobotConfig {
    /// The arm description for the model library.
    pub fn arm_spec(&self) -> lfd_model::ArmSpec {
        lfd_model::ArmSpec {
            joints: self.joints.clone(),
            end_frame: self.end_frame.clone(),
            locked_joints: self.locked_joints_rad.clone(),
            gravity_mps2: self.gravity_mps2.into(),
        }
    }

    /// Loads the URDF and builds the 7-joint arm model, effort overrides applied.
    pub fn load_model(&self, file: &str) -> Result<lfd_model::BaxterArm, ConfigError> {
        let spec = self.arm_spec();
        let model_err = |source| ConfigError::Model {
            file: file.to_owned(),
            source,
        };
        let mut model = match &self.urdf {
            UrdfSource::BuiltinBaxter => {
                lfd_model::BaxterArm::from_urdf_str(BAXTER_URDF, &spec, "builtin:baxter")
            }
            UrdfSource::File(p) => lfd_model::BaxterArm::from_urdf_file(p, &spec),
        }
        .map_err(model_err)?;
        for (name, effort) in &self.effort_limit_overrides_nm {
            model.set_effort_limit(name, *effort).map_err(model_err)?;
        }
        Ok(model)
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

/// `[daemon]`.
#[derive(Debug, Clone, PartialEq)]
pub struct DaemonConfig {
    /// How the tick waits for its deadline.
    pub wait: WaitStrategy,
    /// Scheduling set-up.
    pub realtime: RealtimeSetup,
    /// Base of the state directory (see [`DaemonConfig::state_dir_for`]).
    pub state_dir: Option<PathBuf>,
    /// No fresh plant state for this long → fault `plant_lost`; the loop counts it in its own
    /// ticks at the configured rate ([`Config::core_params`]).
    pub plant_timeout_ns: u64,
    /// How long a tick polls for the plant's answer before counting it late.
    pub plant_wait_ns: u64,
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

/// `[plant_process]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantProcessConfig {
    /// How the plant waits for the next command (lockstep) or deadline (free-running).
    pub wait: WaitStrategy,
    /// Scheduling set-up.
    pub realtime: RealtimeSetup,
    /// No command for this long → brake and flag it.
    pub command_timeout_ns: u64,
}

/// `[client]`.
#[derive(Debug, Clone, PartialEq)]
pub struct ClientConfig {
    /// Learned model file; `None`: learn FGMM(2) from the shipped demonstrations at start.
    pub model: Option<PathBuf>,
    /// How many ticks ahead setpoints are streamed.
    pub lead_ticks: u32,
    /// Motion duration scale τ_s (eq. 1–2). Default 4 s: the shipped demonstrations' mean
    /// duration (learning normalizes them to 1 s, the paper's τ_s = 1).
    pub tau_s: f64,
    /// Fixed gripper orientation (the paper keeps [−π, 0, 0]).
    pub orientation_rpy_rad: [f64; 3],
    /// End-frame distance to the goal counted as arrival.
    pub arrival_tolerance_m: f64,
    /// Goals outside this box (URDF root frame) are refused.
    pub workspace_min_m: [f64; 3],
    /// Goals outside this box (URDF root frame) are refused.
    pub workspace_max_m: [f64; 3],
}

/// Turns the raw file into typed values, filling defaults and checking ranges.
pub(crate) fn validate(raw: RawConfig, file: &str, base: &Path) -> Result<Config, ConfigError> {
    let v = Validator { file, base };
    Ok(Config {
        source: file.to_owned(),
        robot: v.robot(raw.robot.unwrap_or_default())?,
        timing: v.timing(raw.timing.unwrap_or_default())?,
        daemon: v.daemon(raw.daemon.unwrap_or_default())?,
        plant_process: v.plant_process(raw.plant_process.unwrap_or_default())?,
        client: v.client(raw.client.unwrap_or_default())?,
        plant: v.plant(raw.plant.unwrap_or_default())?,
        controller: ControllerOverrides {
            raw: raw.controller.unwrap_or_default(),
            file: file.to_owned(),
        },
    })
}

struct Validator<'a> {
    file: &'a str,
    base: &'a Path,
}

const BAXTER_LEFT: [&str; 7] = [
    "left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2",
];

impl Validator<'_> {
    fn err(&self, key: &str, value: impl std::fmt::Display, allowed: &str) -> ConfigError {
        ConfigError::invalid(self.file, key, value, allowed)
    }

    fn path(&self, p: &str) -> PathBuf {
        let p = Path::new(p);
        if p.is_absolute() || self.file == EMBEDDED {
            p.to_owned()
        } else {
            self.base.join(p)
        }
    }

    fn finite_in(&self, key: &str, v: f64, lo: f64, hi: f64) -> Result<f64, ConfigError> {
        if v.is_finite() && v >= lo && v <= hi {
            Ok(v)
        } else {
            Err(self.err(key, v, &format!("a finite number in [{lo}, {hi}]")))
        }
    }

    fn ms_to_ns(&self, key: &str, ms: f64, lo_ms: f64, hi_ms: f64) -> Result<u64, ConfigError> {
        Ok((self.finite_in(key, ms, lo_ms, hi_ms)? * 1e6).round() as u64)
    }

    fn robot(&self, r: crate::raw::RawRobot) -> Result<RobotConfig, ConfigError> {
        let urdf = match r.urdf.as_deref() {
            None | Some("builtin:baxter") => UrdfSource::BuiltinBaxter,
            Some("") => return Err(self.err("robot.urdf", "\"\"", "\"builtin:baxter\" or a path")),
            Some(p) => UrdfSource::File(self.path(p)),
        };
        let side = r.arm.as_deref().unwrap_or("left");
        let prefix = match side {
            "left" | "right" => side,
            other => {
                return Err(self.err("robot.arm", format!("{other:?}"), "\"left\" or \"right\""));
            }
        };
        let joints = match r.joints {
            Some(j) => {
                if j.len() != 7 {
                    return Err(self.err(
                        "robot.joints",
                        format!("{} names", j.len()),
                        "exactly 7 joint names, root to tip",
                    ));
                }
                j
            }
            None => BAXTER_LEFT
                .iter()
                .map(|j| j.replacen("left", prefix, 1))
                .collect(),
        };
        let end_frame = r.end_frame.unwrap_or_else(|| format!("{prefix}_gripper"));
        let locked_joints_rad = r
            .locked_joints_rad
            .unwrap_or_default()
            .into_iter()
            .map(|(k, v)| {
                let key = format!("robot.locked_joints_rad.{k}");
                self.finite_in(&key, v, -1e3, 1e3).map(|v| (k, v))
            })
            .collect::<Result<_, _>>()?;
        let gravity_mps2 = r.gravity_mps2.unwrap_or([0.0, 0.0, -9.81]);
        for (i, g) in gravity_mps2.iter().enumerate() {
            self.finite_in(&format!("robot.gravity_mps2[{i}]"), *g, -100.0, 100.0)?;
        }
        let overrides = r
            .effort_limit_overrides_nm
            .unwrap_or_else(|| [(format!("{prefix}_s1"), 100.0)].into_iter().collect());
        let effort_limit_overrides_nm = overrides
            .into_iter()
            .map(|(k, v)| {
                let key = format!("robot.effort_limit_overrides_nm.{k}");
                if v.is_finite() && v > 0.0 && v <= 1e4 {
                    Ok((k, v))
                } else {
                    Err(self.err(&key, v, "a finite torque in (0, 10000] N·m"))
                }
            })
            .collect::<Result<_, _>>()?;
        Ok(RobotConfig {
            urdf,
            joints,
            end_frame,
            locked_joints_rad,
            gravity_mps2,
            effort_limit_overrides_nm,
        })
    }

    fn timing(&self, t: crate::raw::RawTiming) -> Result<TimingConfig, ConfigError> {
        let rate_hz = t.rate_hz.unwrap_or(1000);
        if !(100..=10_000).contains(&rate_hz) {
            return Err(self.err("timing.rate_hz", rate_hz, "an integer in [100, 10000]"));
        }
        let coupling = match t.coupling.as_deref().unwrap_or("lockstep") {
            "lockstep" => Coupling::Lockstep,
            "free_running" => Coupling::FreeRunning,
            other => {
                return Err(self.err(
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

    fn wait(
        &self,
        section: &str,
        w: Option<RawWait>,
        default: &str,
    ) -> Result<WaitStrategy, ConfigError> {
        let w = w.unwrap_or_default();
        let window_us = w.spin_window_us.unwrap_or(100);
        if window_us > 900 {
            return Err(self.err(
                &format!("{section}.wait.spin_window_us"),
                window_us,
                "an integer in [0, 900] µs",
            ));
        }
        match w.strategy.as_deref().unwrap_or(default) {
            "sleep" => Ok(WaitStrategy::Sleep),
            "hybrid" => Ok(WaitStrategy::Hybrid {
                spin_window_ns: u64::from(window_us) * 1000,
            }),
            "spin" => Ok(WaitStrategy::Spin),
            other => Err(self.err(
                &format!("{section}.wait.strategy"),
                format!("{other:?}"),
                "\"sleep\", \"hybrid\" or \"spin\"",
            )),
        }
    }

    fn realtime(
        &self,
        section: &str,
        r: Option<RawRealtime>,
        default_cpu: Option<usize>,
    ) -> Result<RealtimeSetup, ConfigError> {
        let r = r.unwrap_or_default();
        let cpu = match r.cpu {
            None => default_cpu,
            Some(c) if c < 0 => None,
            Some(c) if c < 1024 => Some(c as usize),
            Some(c) => {
                return Err(self.err(
                    &format!("{section}.realtime.cpu"),
                    c,
                    "a CPU index in [0, 1023], or -1 for none",
                ));
            }
        };
        let priority = match r.priority {
            None => Some(80),
            Some(0) => None,
            Some(p @ 1..=99) => Some(p as i32),
            Some(p) => {
                return Err(self.err(
                    &format!("{section}.realtime.priority"),
                    p,
                    "0 (no SCHED_FIFO) or 1–99",
                ));
            }
        };
        Ok(RealtimeSetup {
            cpu,
            priority,
            lock_memory: r.lock_memory.unwrap_or(true),
        })
    }

    fn daemon(&self, d: crate::raw::RawDaemon) -> Result<DaemonConfig, ConfigError> {
        let setpoint_buffer = d.setpoint_buffer.unwrap_or(64);
        if !(4..=4096).contains(&setpoint_buffer) {
            return Err(self.err(
                "daemon.setpoint_buffer",
                setpoint_buffer,
                "an integer in [4, 4096]",
            ));
        }
        let overrun_fault_streak = d.overrun_fault_streak.unwrap_or(20);
        if overrun_fault_streak == 0 {
            return Err(self.err("daemon.overrun_fault_streak", 0, "an integer ≥ 1"));
        }
        let plant_wait_us = d.plant_wait_us.unwrap_or(500);
        if plant_wait_us > 900 {
            return Err(self.err(
                "daemon.plant_wait_us",
                plant_wait_us,
                "an integer in [0, 900] µs",
            ));
        }
        Ok(DaemonConfig {
            wait: self.wait("daemon", d.wait, "hybrid")?,
            realtime: self.realtime("daemon", d.realtime, Some(1))?,
            state_dir: d.state_dir.as_deref().map(|p| self.path(p)),
            plant_timeout_ns: self.ms_to_ns(
                "daemon.plant_timeout_ms",
                d.plant_timeout_ms.unwrap_or(15.0),
                1.0,
                1000.0,
            )?,
            plant_wait_ns: u64::from(plant_wait_us) * 1000,
            setpoint_timeout_ns: self.ms_to_ns(
                "daemon.setpoint_timeout_ms",
                d.setpoint_timeout_ms.unwrap_or(20.0),
                2.0,
                1000.0,
            )?,
            setpoint_buffer: setpoint_buffer as usize,
            hold_decel_rad_s2: self.finite_in(
                "daemon.hold_decel_rad_s2",
                d.hold_decel_rad_s2.unwrap_or(4.0),
                0.1,
                100.0,
            )?,
            overrun_fault_streak,
            status_rate_hz: self.finite_in(
                "daemon.status_rate_hz",
                d.status_rate_hz.unwrap_or(10.0),
                0.5,
                100.0,
            )?,
            auto_reset: d.auto_reset.unwrap_or(false),
            telemetry_every_ticks: match d.telemetry_every_ticks.unwrap_or(10) {
                n @ 0..=100_000 => n,
                n => {
                    return Err(self.err(
                        "daemon.telemetry_every_ticks",
                        n,
                        "an integer in [0, 100000] (0: off)",
                    ));
                }
            },
            replay_log_max_bytes: match d.replay_log_max_mb.unwrap_or(256) {
                n @ 0..=65_536 => u64::from(n) << 20,
                n => {
                    return Err(self.err(
                        "daemon.replay_log_max_mb",
                        n,
                        "an integer in [0, 65536] MiB (0: off)",
                    ));
                }
            },
            replay_logs_kept: match d.replay_logs_kept.unwrap_or(3) {
                n @ 0..=100 => n,
                n => {
                    return Err(self.err("daemon.replay_logs_kept", n, "an integer in [0, 100]"));
                }
            },
        })
    }

    fn plant_process(
        &self,
        p: crate::raw::RawPlantProcess,
    ) -> Result<PlantProcessConfig, ConfigError> {
        Ok(PlantProcessConfig {
            // Not `spin`: a SCHED_FIFO thread that never sleeps is throttled by the kernel for
            // 50 ms every second (sched_rt_runtime_us), which stalls the lockstep.
            wait: self.wait("plant_process", p.wait, "hybrid")?,
            realtime: self.realtime("plant_process", p.realtime, Some(0))?,
            command_timeout_ns: self.ms_to_ns(
                "plant_process.command_timeout_ms",
                p.command_timeout_ms.unwrap_or(20.0),
                2.0,
                1000.0,
            )?,
        })
    }

    fn plant(&self, r: crate::raw::RawPlant) -> Result<lfd_sim::PlantParams, ConfigError> {
        // Effort limits come from `[robot] effort_limit_overrides_nm` through the model.
        let mut p = lfd_sim::PlantParams {
            effort_limit_nm: [None; 7],
            ..Default::default()
        };
        macro_rules! set {
            ($($f:ident),*) => { $( if let Some(v) = r.$f { p.$f = v; } )* };
        }
        set!(
            use_urdf_damping,
            viscous_friction_nms_per_rad,
            coulomb_friction_nm,
            coulomb_velocity_scale_rad_s,
            payload_mass_kg,
            payload_com_m,
            payload_inertia_kgm2,
            mass_scale,
            com_offset_m,
            stop_stiffness_nm_per_rad,
            stop_damping_ratio,
            substeps,
            initial_q_rad
        );
        if let Some(d) = r.disturbance {
            if let Some(v) = d.amplitude_nm {
                p.disturbance.amplitude_nm = v;
            }
            if let Some(v) = d.min_frequency_hz {
                p.disturbance.min_frequency_hz = v;
            }
            if let Some(v) = d.max_frequency_hz {
                p.disturbance.max_frequency_hz = v;
            }
            if let Some(v) = d.seed {
                p.disturbance.seed = v;
            }
        }
        p.validate().map_err(|e| {
            let key = if e.field.starts_with("plant.") {
                e.field.clone()
            } else {
                format!("plant.{}", e.field)
            };
            ConfigError::invalid(self.file, key, &e.value, e.allowed)
        })?;
        Ok(p)
    }

    fn client(&self, c: crate::raw::RawClient) -> Result<ClientConfig, ConfigError> {
        let lead_ticks = c.lead_ticks.unwrap_or(10);
        if !(1..=1000).contains(&lead_ticks) {
            return Err(self.err("client.lead_ticks", lead_ticks, "an integer in [1, 1000]"));
        }
        let orientation_rpy_rad =
            c.orientation_rpy_rad
                .unwrap_or([-std::f64::consts::PI, 0.0, 0.0]);
        for (i, a) in orientation_rpy_rad.iter().enumerate() {
            self.finite_in(&format!("client.orientation_rpy_rad[{i}]"), *a, -7.0, 7.0)?;
        }
        let workspace_min_m = c.workspace_min_m.unwrap_or([0.3, -0.3, -0.3]);
        let workspace_max_m = c.workspace_max_m.unwrap_or([1.2, 1.2, 0.8]);
        for i in 0..3 {
            self.finite_in(
                &format!("client.workspace_min_m[{i}]"),
                workspace_min_m[i],
                -5.0,
                5.0,
            )?;
            self.finite_in(
                &format!("client.workspace_max_m[{i}]"),
                workspace_max_m[i],
                -5.0,
                5.0,
            )?;
            if workspace_min_m[i] >= workspace_max_m[i] {
                return Err(self.err(
                    &format!("client.workspace_max_m[{i}]"),
                    workspace_max_m[i],
                    &format!(
                        "greater than client.workspace_min_m[{i}] = {}",
                        workspace_min_m[i]
                    ),
                ));
            }
        }
        Ok(ClientConfig {
            workspace_min_m,
            workspace_max_m,
            model: c.model.as_deref().map(|p| self.path(p)),
            lead_ticks,
            tau_s: self.finite_in("client.tau_s", c.tau_s.unwrap_or(4.0), 0.05, 100.0)?,
            orientation_rpy_rad,
            arrival_tolerance_m: self.finite_in(
                "client.arrival_tolerance_m",
                c.arrival_tolerance_m.unwrap_or(0.001),
                1e-5,
                0.1,
            )?,
        })
    }
}
