//! Validated configuration: typed values with units, defaults filled in.

use std::path::{Path, PathBuf};

use crate::ConfigError;
use crate::layers::Layers;
use crate::raw::{RawConfig, RawRealtime, RawWait};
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
    /// `[demo]`: `lfdctl demo`'s goals on this robot.
    pub demo: DemoConfig,
    /// `[gateway]`: lfd-gateway's Zenoh side.
    pub gateway: GatewayConfig,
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
    /// ticks at the configured rate (lfd-loop's `CoreSection::core_params`).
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
    /// Motion duration scale τ_s (eq. 1–2) overriding the learned model's own (the
    /// demonstrations' mean duration); `None`: the model's.
    pub tau_s: Option<f64>,
    /// Fixed gripper orientation (the paper keeps [−π, 0, 0]).
    pub orientation_rpy_rad: [f64; 3],
    /// End-frame distance to the goal counted as arrival.
    pub arrival_tolerance_m: f64,
    /// End-frame angle to the goal orientation counted as arrival.
    pub arrival_tolerance_rad: f64,
    /// Goals outside this box (URDF root frame) are refused.
    pub workspace_min_m: [f64; 3],
    /// Goals outside this box (URDF root frame) are refused.
    pub workspace_max_m: [f64; 3],
    /// Where the shipped demonstrations are placed for this robot.
    pub demonstrations: DemonstrationPlacement,
    /// Most obstacles the client holds at once (`lfdctl obstacle add` beyond it is refused).
    pub max_obstacles: usize,
    /// Obstacles present from the start (`[[client.obstacles]]`).
    pub obstacles: Vec<ObstacleConfig>,
}

/// One `[[client.obstacles]]` entry: a sphere the motion keeps out of.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleConfig {
    /// Identifier (`lfdctl obstacle move|remove ID`), unique.
    pub id: u32,
    /// Centre in the URDF root frame, m.
    pub centre_m: [f64; 3],
    /// Radius, m, in (0, 2].
    pub radius_m: f64,
}

/// `[client.demonstrations]`: which shipped set, and where it goes. A demonstrated position p is
/// used as `to_m + scale ⊙ (p − from_m)` — the shipped pick-and-place demonstrations, recorded
/// in Baxter's base frame, moved (and mirrored by a negative scale) to where another arm can do
/// them. A demonstrated orientation q is used as M(q ∗ q̄_from) ∗ q_task: its rotation away from
/// the demonstrations' task orientation q_from (`from_rpy_rad`, Baxter's gripper down), mirrored
/// like the positions (M), applied to this robot's task orientation `client.orientation_rpy_rad`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DemonstrationPlacement {
    /// Use the set with orientation (`config/demos/pick-and-place-oriented`).
    pub oriented: bool,
    /// Per-axis scale (negative mirrors).
    pub scale: [f64; 3],
    /// A point in the demonstrations' frame, m.
    pub from_m: [f64; 3],
    /// Where that point goes in this robot's URDF root frame, m.
    pub to_m: [f64; 3],
    /// The task orientation the demonstrations were recorded with (roll, pitch, yaw).
    pub from_rpy_rad: [f64; 3],
}

impl DemonstrationPlacement {
    /// Leaves every position where it is; the position-only set.
    pub const IDENTITY: Self = Self {
        oriented: false,
        scale: [1.0; 3],
        from_m: [0.0; 3],
        to_m: [0.0; 3],
        from_rpy_rad: [-std::f64::consts::PI, 0.0, 0.0],
    };

    /// Whether positions are left exactly as recorded (scale 1, from = to).
    pub fn moves_nothing(&self) -> bool {
        self.scale == [1.0; 3] && self.from_m == self.to_m
    }

    /// Where the demonstrated position `p_m` goes.
    pub fn place(&self, p_m: [f64; 3]) -> [f64; 3] {
        std::array::from_fn(|i| self.to_m[i] + self.scale[i] * (p_m[i] - self.from_m[i]))
    }

    /// Where the demonstrated orientation `q` goes for a robot whose task orientation is
    /// `task_rpy_rad` (see the type's doc).
    pub fn place_orientation(
        &self,
        q: &nalgebra::UnitQuaternion<f64>,
        task_rpy_rad: [f64; 3],
    ) -> nalgebra::UnitQuaternion<f64> {
        use nalgebra::{Quaternion, UnitQuaternion};
        let rpy = |[r, p, y]: [f64; 3]| UnitQuaternion::from_euler_angles(r, p, y);
        let delta = q * rpy(self.from_rpy_rad).inverse();
        // Reflecting a rotation by S = diag(±1) maps its axis v to det(S)·S·v, angle kept.
        let s = self.scale.map(f64::signum);
        let det = s[0] * s[1] * s[2];
        let v = delta.imag();
        let mirrored = UnitQuaternion::new_unchecked(Quaternion::new(
            delta.w,
            det * s[0] * v.x,
            det * s[1] * v.y,
            det * s[2] * v.z,
        ));
        mirrored * rpy(task_rpy_rad)
    }

    /// The shipped set this placement uses (file name, CSV text).
    pub fn shipped_texts(&self) -> &'static [(&'static str, &'static str)] {
        if self.oriented {
            &crate::SHIPPED_ORIENTED_DEMOS
        } else {
            &crate::SHIPPED_DEMOS
        }
    }

    /// The repository folder of [`DemonstrationPlacement::shipped_texts`] (for messages).
    pub fn shipped_dir(&self) -> &'static str {
        if self.oriented {
            "config/demos/pick-and-place-oriented"
        } else {
            "config/demos/pick-and-place"
        }
    }
}

/// `[demo]`: the two goals `lfdctl demo` sends on this robot when none are given.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DemoConfig {
    /// The goal sent at the start, m in the URDF root frame.
    pub goal_m: Option<[f64; 3]>,
    /// The goal the motion is moved to halfway, m.
    pub goal2_m: Option<[f64; 3]>,
}

/// How lfd-gateway joins the Zenoh network.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GatewayMode {
    /// A Zenoh peer: listens and connects directly to other peers (the default).
    Peer,
    /// A Zenoh client: connects to a router (a site's `zenohd`) and routes through it.
    Client,
}

impl GatewayMode {
    /// The name Zenoh's `mode` key takes.
    pub fn as_str(self) -> &'static str {
        match self {
            GatewayMode::Peer => "peer",
            GatewayMode::Client => "client",
        }
    }
}

/// `[gateway]`: the robot's name on the network, its Zenoh endpoints and who may command it.
#[derive(Debug, Clone, PartialEq)]
pub struct GatewayConfig {
    /// The robot's key-expression chunk (`lfd/<robot_id>/…`); `None`: the host name plus the
    /// prefix, decided by lfd-gateway.
    pub robot_id: Option<String>,
    /// Peer or client.
    pub mode: GatewayMode,
    /// Zenoh endpoints to listen on (`tcp/HOST:PORT`); default loopback only in peer mode,
    /// none in client mode.
    pub listen: Vec<String>,
    /// Zenoh endpoints to connect to (a router, other peers).
    pub connect: Vec<String>,
    /// Rate of the downsampled `arm_state` publication, Hz.
    pub arm_state_hz: f64,
    /// Commands: refused entirely (read-only), or allowed to [`Self::command_users`].
    pub read_only: bool,
    /// Zenoh's user/password dictionary (`user:password` lines): every session must
    /// authenticate as one of its users. `None`: no authentication, and every command is
    /// refused (nothing moves the arm unauthenticated).
    pub users_file: Option<PathBuf>,
    /// The users of [`Self::users_file`] that may command; the others may only read.
    pub command_users: Vec<String>,
    /// The user this gateway authenticates as when it connects out (to a site's router).
    pub user: Option<String>,
    /// The file holding [`Self::user`]'s password.
    pub password_file: Option<PathBuf>,
}

impl GatewayConfig {
    /// Reads [`Self::users_file`] (Zenoh reads it again when the session opens) and checks
    /// that every command user is in it: the dictionary's user names, or an error naming the
    /// config file, the key and the dictionary's line. Only lfd-gateway calls this, so no
    /// other process needs to read the dictionary.
    pub fn users(&self, config_file: &str) -> Result<Vec<String>, ConfigError> {
        let Some(path) = &self.users_file else {
            return Ok(Vec::new());
        };
        let users =
            crate::credentials::read_users(path).map_err(|source| ConfigError::Credentials {
                file: config_file.to_owned(),
                key: "gateway.security.users_file".to_owned(),
                source,
            })?;
        for (i, u) in self.command_users.iter().enumerate() {
            if !users.contains(u) {
                return Err(ConfigError::invalid(
                    config_file,
                    format!("gateway.security.command_users[{i}]"),
                    format!("{u:?}"),
                    format!("a user of {} ({})", path.display(), users.join(", ")),
                ));
            }
        }
        Ok(users)
    }
}

/// The default `[gateway] listen` in peer mode: loopback, Zenoh's port.
pub const GATEWAY_DEFAULT_LISTEN: &str = "tcp/127.0.0.1:7447";

/// Whether `id` can be one chunk of a Zenoh key expression and a file-name-safe label:
/// 1 to 64 of `A-Z a-z 0-9 _ - .`.
pub fn valid_robot_id(id: &str) -> bool {
    (1..=64).contains(&id.len())
        && id
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || matches!(b, b'_' | b'-' | b'.'))
}

/// Whether `e` is a TCP endpoint `tcp/HOST:PORT` (the one transport the gateway is built
/// with), with a port number.
pub fn valid_tcp_endpoint(e: &str) -> bool {
    e.strip_prefix("tcp/")
        .and_then(|rest| rest.rsplit_once(':'))
        .is_some_and(|(host, port)| !host.is_empty() && port.parse::<u16>().is_ok())
}

/// Turns the merged layers into typed values, filling defaults and checking ranges.
pub(crate) fn validate(
    raw: RawConfig,
    layers: &Layers,
    file: &str,
    base: &Path,
) -> Result<Config, ConfigError> {
    let v = Validator { layers, file, base };
    Ok(Config {
        source: file.to_owned(),
        robot: v.robot(raw.robot.unwrap_or_default())?,
        timing: v.timing(raw.timing.unwrap_or_default())?,
        daemon: v.daemon(raw.daemon.unwrap_or_default())?,
        plant_process: v.plant_process(raw.plant_process.unwrap_or_default())?,
        client: v.client(raw.client.unwrap_or_default())?,
        demo: v.demo(raw.demo.unwrap_or_default())?,
        gateway: v.gateway(raw.gateway.unwrap_or_default())?,
        origins: layers.clone(),
        base_dir: base.to_owned(),
    })
}

struct Validator<'a> {
    layers: &'a Layers,
    /// The user's file (or [`crate::EMBEDDED`]).
    file: &'a str,
    /// Its folder, against which its relative paths resolve.
    base: &'a Path,
}

impl Validator<'_> {
    /// An error for `key`, named after the layer that set it.
    fn err(&self, key: &str, value: impl std::fmt::Display, allowed: &str) -> ConfigError {
        ConfigError::invalid(self.layers.origin(key), key, value, allowed)
    }

    /// `p` (the value of `key`) resolved against the folder of the user's file when that file
    /// set it; absolute otherwise.
    fn path(&self, key: &str, p: &str) -> PathBuf {
        crate::section::resolve(self.layers, self.file, self.base, key, p)
    }

    /// A 3-vector key, each component finite within ±`bound`.
    fn xyz(
        &self,
        key: &str,
        v: Option<[f64; 3]>,
        default: [f64; 3],
        bound: f64,
    ) -> Result<[f64; 3], ConfigError> {
        let v = v.unwrap_or(default);
        for (i, x) in v.iter().enumerate() {
            self.finite_in(&format!("{key}[{i}]"), *x, -bound, bound)?;
        }
        Ok(v)
    }

    fn demo(&self, d: crate::raw::RawDemo) -> Result<DemoConfig, ConfigError> {
        let goal = |key: &str, v: Option<[f64; 3]>| -> Result<_, ConfigError> {
            v.map(|v| self.xyz(key, Some(v), v, 5.0)).transpose()
        };
        Ok(DemoConfig {
            goal_m: goal("demo.goal_m", d.goal_m)?,
            goal2_m: goal("demo.goal2_m", d.goal2_m)?,
        })
    }

    fn gateway(&self, g: crate::raw::RawGateway) -> Result<GatewayConfig, ConfigError> {
        if let Some(id) = &g.robot_id
            && !valid_robot_id(id)
        {
            return Err(self.err(
                "gateway.robot_id",
                format!("{id:?}"),
                "1 to 64 characters of A-Z a-z 0-9 _ - .",
            ));
        }
        let mode = match g.mode.as_deref().unwrap_or("peer") {
            "peer" => GatewayMode::Peer,
            "client" => GatewayMode::Client,
            other => {
                return Err(self.err(
                    "gateway.mode",
                    format!("{other:?}"),
                    "\"peer\" or \"client\"",
                ));
            }
        };
        let endpoints = |key: &str, v: Option<Vec<String>>, default: &[&str]| {
            let v = v.unwrap_or_else(|| default.iter().map(|s| (*s).to_owned()).collect());
            for (i, e) in v.iter().enumerate() {
                if !valid_tcp_endpoint(e) {
                    return Err(self.err(
                        &format!("{key}[{i}]"),
                        format!("{e:?}"),
                        "a Zenoh TCP endpoint \"tcp/HOST:PORT\" (the only transport built in)",
                    ));
                }
            }
            Ok(v)
        };
        // A client reaches everyone through its router and has nothing to listen for; a
        // listener of its own would only take the port a router on the same host wants.
        let default_listen: &[&str] = match mode {
            GatewayMode::Peer => &[GATEWAY_DEFAULT_LISTEN],
            GatewayMode::Client => &[],
        };
        let listen = endpoints("gateway.listen", g.listen, default_listen)?;
        let connect = endpoints("gateway.connect", g.connect, &[])?;
        if mode == GatewayMode::Client && connect.is_empty() {
            return Err(self.err(
                "gateway.connect",
                "[]",
                "at least one router endpoint when gateway.mode = \"client\"",
            ));
        }
        let arm_state_hz = self.finite_in(
            "gateway.arm_state_hz",
            g.arm_state_hz.unwrap_or(50.0),
            0.1,
            1000.0,
        )?;
        let sec = g.security.unwrap_or_default();
        let command_users = sec.command_users.unwrap_or_default();
        for (i, u) in command_users.iter().enumerate() {
            if !crate::credentials::valid_user_name(u) {
                return Err(self.err(
                    &format!("gateway.security.command_users[{i}]"),
                    format!("{u:?}"),
                    "1 to 64 characters of A-Z a-z 0-9 _ - .",
                ));
            }
        }
        if !command_users.is_empty() && sec.users_file.is_none() {
            return Err(self.err(
                "gateway.security.command_users",
                format!("{command_users:?}"),
                "no command users unless gateway.security.users_file names their dictionary",
            ));
        }
        if let Some(u) = &sec.user
            && !crate::credentials::valid_user_name(u)
        {
            return Err(self.err(
                "gateway.security.user",
                format!("{u:?}"),
                "1 to 64 characters of A-Z a-z 0-9 _ - .",
            ));
        }
        if sec.user.is_some() != sec.password_file.is_some() {
            let key = if sec.user.is_some() {
                "gateway.security.password_file"
            } else {
                "gateway.security.user"
            };
            return Err(self.err(
                key,
                "(missing)",
                "gateway.security.user and password_file set together",
            ));
        }
        Ok(GatewayConfig {
            robot_id: g.robot_id,
            mode,
            listen,
            connect,
            arm_state_hz,
            read_only: sec.read_only.unwrap_or(false),
            users_file: sec
                .users_file
                .map(|p| self.path("gateway.security.users_file", &p)),
            command_users,
            user: sec.user,
            password_file: sec
                .password_file
                .map(|p| self.path("gateway.security.password_file", &p)),
        })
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
            None => {
                return Err(self.err(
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
                    return Err(self.err(
                        "robot.urdf",
                        format!("{p:?}"),
                        "\"builtin:baxter\", \"builtin:panda\", \"builtin:ur5\" or a path",
                    ));
                }
                None if p.is_empty() => {
                    return Err(self.err("robot.urdf", "\"\"", "a built-in URDF or a path"));
                }
                None => UrdfSource::File(self.path("robot.urdf", p)),
            },
        };
        let joints = r.joints.unwrap_or_default();
        if !(1..=MAX_JOINTS).contains(&joints.len()) {
            return Err(self.err(
                "robot.joints",
                format!("{} names", joints.len()),
                &format!("1 to {MAX_JOINTS} joint names of {urdf}, root to tip"),
            ));
        }
        let end_frame = r
            .end_frame
            .ok_or_else(|| self.err("robot.end_frame", "nothing", &format!("a link of {urdf}")))?;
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
        let gravity_mps2 = r.gravity_mps2.unwrap_or([0.0, 0.0, -9.81]);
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
                    Err(self.err(&key, v, "a finite torque in (0, 10000] N·m"))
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
        let wait = self.wait("daemon", d.wait, "hybrid")?;
        let hybrid = matches!(wait, WaitStrategy::Hybrid { .. });
        // On with the hybrid wait unless turned off (BENCHMARKS.md: lower compute time for
        // the same CPU); asked for with another wait, it would have no window to run in.
        let warm_tick = d.warm_tick.unwrap_or(hybrid);
        if warm_tick && !hybrid {
            return Err(self.err(
                "daemon.warm_tick",
                true,
                "false unless daemon.wait.strategy = \"hybrid\" (the dry run fills its spin \
                 window)",
            ));
        }
        Ok(DaemonConfig {
            wait,
            warm_tick,
            realtime: self.realtime("daemon", d.realtime, Some(1))?,
            state_dir: d
                .state_dir
                .as_deref()
                .map(|p| self.path("daemon.state_dir", p)),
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

    fn client(&self, c: crate::raw::RawClient) -> Result<ClientConfig, ConfigError> {
        let lead_ticks = c.lead_ticks.unwrap_or(10);
        if !(1..=1000).contains(&lead_ticks) {
            return Err(self.err("client.lead_ticks", lead_ticks, "an integer in [1, 1000]"));
        }
        let orientation_rpy_rad = c
            .orientation_rpy_rad
            .unwrap_or([std::f64::consts::PI, 0.0, 0.0]);
        for (i, a) in orientation_rpy_rad.iter().enumerate() {
            self.finite_in(&format!("client.orientation_rpy_rad[{i}]"), *a, -7.0, 7.0)?;
        }
        let workspace_min_m = c.workspace_min_m.unwrap_or([-1.0; 3]);
        let workspace_max_m = c.workspace_max_m.unwrap_or([1.0; 3]);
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
        let max_obstacles = c.max_obstacles.unwrap_or(16);
        if !(1..=256).contains(&max_obstacles) {
            return Err(self.err(
                "client.max_obstacles",
                max_obstacles,
                "an integer in [1, 256]",
            ));
        }
        let max_obstacles = max_obstacles as usize;
        let obstacles = self.obstacles(c.obstacles, max_obstacles)?;
        let d = c.demonstrations.unwrap_or_default();
        let id = DemonstrationPlacement::IDENTITY;
        let demonstrations = DemonstrationPlacement {
            oriented: d.oriented.unwrap_or(false),
            scale: self.xyz("client.demonstrations.scale", d.scale, id.scale, 10.0)?,
            from_m: self.xyz("client.demonstrations.from_m", d.from_m, id.from_m, 5.0)?,
            to_m: self.xyz("client.demonstrations.to_m", d.to_m, id.to_m, 5.0)?,
            from_rpy_rad: self.xyz(
                "client.demonstrations.from_rpy_rad",
                d.from_rpy_rad,
                id.from_rpy_rad,
                7.0,
            )?,
        };
        if let Some(i) = demonstrations.scale.iter().position(|s| s.abs() < 1e-3) {
            return Err(self.err(
                &format!("client.demonstrations.scale[{i}]"),
                demonstrations.scale[i],
                "a scale of magnitude in [0.001, 10] (negative mirrors)",
            ));
        }
        Ok(ClientConfig {
            workspace_min_m,
            workspace_max_m,
            demonstrations,
            model: c.model.as_deref().map(|p| self.path("client.model", p)),
            lead_ticks,
            tau_s: c
                .tau_s
                .map(|t| self.finite_in("client.tau_s", t, 0.05, 100.0))
                .transpose()?,
            orientation_rpy_rad,
            arrival_tolerance_m: self.finite_in(
                "client.arrival_tolerance_m",
                c.arrival_tolerance_m.unwrap_or(0.001),
                1e-5,
                0.1,
            )?,
            arrival_tolerance_rad: self.finite_in(
                "client.arrival_tolerance_rad",
                c.arrival_tolerance_rad.unwrap_or(0.002),
                1e-5,
                0.5,
            )?,
            max_obstacles,
            obstacles,
        })
    }

    /// `[[client.obstacles]]`: finite centres inside ±5 m, radii in (0, 2] m, unique ids, at
    /// most `max_obstacles`.
    fn obstacles(
        &self,
        raw: Option<Vec<crate::raw::RawObstacle>>,
        max_obstacles: usize,
    ) -> Result<Vec<ObstacleConfig>, ConfigError> {
        let raw = raw.unwrap_or_default();
        if raw.len() > max_obstacles {
            return Err(self.err(
                "client.obstacles",
                raw.len(),
                &format!("at most client.max_obstacles = {max_obstacles} entries"),
            ));
        }
        let mut out: Vec<ObstacleConfig> = Vec::with_capacity(raw.len());
        for (k, o) in raw.into_iter().enumerate() {
            let key = format!("client.obstacles[{k}]");
            let centre_m = self.xyz(&format!("{key}.centre_m"), Some(o.centre_m), [0.0; 3], 5.0)?;
            if !(o.radius_m.is_finite() && o.radius_m > 0.0 && o.radius_m <= 2.0) {
                return Err(self.err(&format!("{key}.radius_m"), o.radius_m, "in (0, 2] m"));
            }
            if out.iter().any(|p| p.id == o.id) {
                return Err(self.err(&format!("{key}.id"), o.id, "an id no other obstacle has"));
            }
            out.push(ObstacleConfig {
                id: o.id,
                centre_m,
                radius_m: o.radius_m,
            });
        }
        Ok(out)
    }
}
