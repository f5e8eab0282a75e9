//! `[gateway]`: the robot's name on the network, its Zenoh endpoints and who may command it,
//! read by lfd-gateway from its section of the configuration ([`GatewaySection`] on
//! `lfd_config::Config`).

use std::path::PathBuf;

use lfd_config::{Config, ConfigError, Section, valid_robot_id};
use serde::Deserialize;

/// The `[gateway]` section of a configuration.
pub trait GatewaySection {
    /// `[gateway]` validated: errors name `gateway.<key>` and the layer that set it.
    fn gateway(&self) -> Result<GatewayConfig, ConfigError>;
}

impl GatewaySection for Config {
    fn gateway(&self) -> Result<GatewayConfig, ConfigError> {
        let s = self.section("gateway");
        validate(&s, s.read()?)
    }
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
        let users = lfd_config::credentials::read_users(path).map_err(|source| {
            ConfigError::Credentials {
                file: config_file.to_owned(),
                key: "gateway.security.users_file".to_owned(),
                source,
            }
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

/// Whether `e` is a TCP endpoint `tcp/HOST:PORT` (the one transport the gateway is built
/// with), with a port number.
pub fn valid_tcp_endpoint(e: &str) -> bool {
    e.strip_prefix("tcp/")
        .and_then(|rest| rest.rsplit_once(':'))
        .is_some_and(|(host, port)| !host.is_empty() && port.parse::<u16>().is_ok())
}

/// `[gateway]`: lfd-gateway's Zenoh identity, endpoints and security.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGateway {
    robot_id: Option<String>,
    mode: Option<String>,
    listen: Option<Vec<String>>,
    connect: Option<Vec<String>>,
    arm_state_hz: Option<f64>,
    security: Option<RawGatewaySecurity>,
}

/// `[gateway.security]`: who may command the arm through the gateway.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawGatewaySecurity {
    read_only: Option<bool>,
    users_file: Option<String>,
    command_users: Option<Vec<String>>,
    user: Option<String>,
    password_file: Option<String>,
}

/// Each endpoint of `key` a TCP endpoint, else an error naming its index.
fn endpoints(s: &Section<'_>, key: &str, v: Vec<String>) -> Result<Vec<String>, ConfigError> {
    for (i, e) in v.iter().enumerate() {
        if !valid_tcp_endpoint(e) {
            return Err(s.invalid(
                &format!("{key}[{i}]"),
                format!("{e:?}"),
                "a Zenoh TCP endpoint \"tcp/HOST:PORT\" (the only transport built in)",
            ));
        }
    }
    Ok(v)
}

/// `[gateway.security]`: valid user names, command users only with their dictionary, and a
/// user of one's own only with its password file.
fn check_security(
    s: &Section<'_>,
    sec: &RawGatewaySecurity,
    command_users: &[String],
) -> Result<(), ConfigError> {
    for (i, u) in command_users.iter().enumerate() {
        if !lfd_config::credentials::valid_user_name(u) {
            return Err(s.invalid(
                &format!("gateway.security.command_users[{i}]"),
                format!("{u:?}"),
                "1 to 64 characters of A-Z a-z 0-9 _ - .",
            ));
        }
    }
    if !command_users.is_empty() && sec.users_file.is_none() {
        return Err(s.invalid(
            "gateway.security.command_users",
            format!("{command_users:?}"),
            "no command users unless gateway.security.users_file names their dictionary",
        ));
    }
    if let Some(u) = &sec.user
        && !lfd_config::credentials::valid_user_name(u)
    {
        return Err(s.invalid(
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
        return Err(s.invalid(
            key,
            "(missing)",
            "gateway.security.user and password_file set together",
        ));
    }
    Ok(())
}

fn validate(s: &Section<'_>, g: RawGateway) -> Result<GatewayConfig, ConfigError> {
    if let Some(id) = &g.robot_id
        && !valid_robot_id(id)
    {
        return Err(s.invalid(
            "gateway.robot_id",
            format!("{id:?}"),
            "1 to 64 characters of A-Z a-z 0-9 _ - .",
        ));
    }
    let mode = match s.required("gateway.mode", g.mode)?.as_str() {
        "peer" => GatewayMode::Peer,
        "client" => GatewayMode::Client,
        other => {
            return Err(s.invalid(
                "gateway.mode",
                format!("{other:?}"),
                "\"peer\" or \"client\"",
            ));
        }
    };
    // A client reaches everyone through its router and has nothing to listen for; a
    // listener of its own would only take the port a router on the same host wants.
    let default_listen: &[&str] = match mode {
        GatewayMode::Peer => &[GATEWAY_DEFAULT_LISTEN],
        GatewayMode::Client => &[],
    };
    let listen = endpoints(
        s,
        "gateway.listen",
        g.listen
            .unwrap_or_else(|| default_listen.iter().map(|e| (*e).to_owned()).collect()),
    )?;
    let connect = endpoints(
        s,
        "gateway.connect",
        s.required("gateway.connect", g.connect)?,
    )?;
    if mode == GatewayMode::Client && connect.is_empty() {
        return Err(s.invalid(
            "gateway.connect",
            "[]",
            "at least one router endpoint when gateway.mode = \"client\"",
        ));
    }
    let arm_state_hz = s.finite_in(
        "gateway.arm_state_hz",
        s.required("gateway.arm_state_hz", g.arm_state_hz)?,
        0.1,
        1000.0,
    )?;
    let sec = g.security.unwrap_or_default();
    let command_users = sec.command_users.clone().unwrap_or_default();
    check_security(s, &sec, &command_users)?;
    Ok(GatewayConfig {
        robot_id: g.robot_id,
        mode,
        listen,
        connect,
        arm_state_hz,
        read_only: s.required("gateway.security.read_only", sec.read_only)?,
        users_file: sec
            .users_file
            .map(|p| s.path("gateway.security.users_file", &p)),
        command_users,
        user: sec.user,
        password_file: sec
            .password_file
            .map(|p| s.path("gateway.security.password_file", &p)),
    })
}
