//! The Zenoh session both sides open: explicit endpoints only (multicast scouting off, so a
//! robot joins exactly the network it is configured for), TCP the only transport built in,
//! Zenoh's user/password authentication and access control when configured.

use std::fmt;
use std::path::PathBuf;

use crate::config::GatewayMode;

/// Why a Zenoh operation failed.
#[derive(Debug)]
pub enum NetError {
    /// A value was refused by Zenoh's configuration.
    Config {
        /// The Zenoh configuration key.
        key: &'static str,
        /// The value given.
        value: String,
        /// Zenoh's reason.
        source: zenoh::Error,
    },
    /// Opening the session, declaring or querying failed.
    Zenoh {
        /// What was being done.
        what: String,
        /// Zenoh's reason.
        source: zenoh::Error,
    },
}

impl fmt::Display for NetError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NetError::Config { key, value, source } => {
                write!(f, "Zenoh refuses {key} = {value}: {source}")
            }
            NetError::Zenoh { what, source } => write!(f, "{what}: {source}"),
        }
    }
}

impl std::error::Error for NetError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            NetError::Config { source, .. } | NetError::Zenoh { source, .. } => {
                Some(source.as_ref())
            }
        }
    }
}

/// `f`'s Zenoh error as a [`NetError::Zenoh`] saying `what` was being done.
pub fn zenoh_err(what: impl Into<String>) -> impl FnOnce(zenoh::Error) -> NetError {
    move |source| NetError::Zenoh {
        what: what.into(),
        source,
    }
}

fn set(config: &mut zenoh::Config, key: &'static str, value: String) -> Result<(), NetError> {
    config
        .insert_json5(key, &value)
        .map_err(|source| NetError::Config { key, value, source })
}

fn json_list(items: &[String]) -> String {
    serde_json::Value::from(items.to_vec()).to_string()
}

/// A user and the password it authenticates with (read from a file, never an argument).
#[derive(Clone)]
pub struct Credentials {
    /// The user name (a line of the gateway's dictionary).
    pub user: String,
    /// Its password.
    pub password: String,
}

impl fmt::Debug for Credentials {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // The password stays out of logs and panics.
        write!(
            f,
            "Credentials {{ user: {:?}, password: <hidden> }}",
            self.user
        )
    }
}

/// Who a session is and whom it lets in.
#[derive(Debug, Clone, Default)]
pub struct Auth {
    /// Zenoh's user/password dictionary: an incoming session that does not authenticate as one
    /// of its users is refused by Zenoh before any message passes.
    pub dictionary_file: Option<PathBuf>,
    /// The user this session authenticates as when it connects out.
    pub credentials: Option<Credentials>,
    /// Zenoh's `access_control` object, when some users are to be limited.
    pub access_control: Option<serde_json::Value>,
}

/// The `access_control` object that keeps `readers` (authenticated users that may only read)
/// away from `robot_id`'s command keys: their sessions are never told of the command
/// queryables (egress `declare_queryable` denied), so their queries end at once with no
/// answer, and a query that arrives anyway is dropped (ingress `query` denied). Everything
/// else (status, stats, publications, liveliness) stays allowed.
pub fn readers_acl(robot_id: &str, readers: &[String]) -> serde_json::Value {
    let keys: Vec<String> = crate::wire::COMMANDS
        .iter()
        .map(|leaf| crate::wire::key(robot_id, leaf))
        .collect();
    serde_json::json!({
        "enabled": true,
        "default_permission": "allow",
        "rules": [{
            "id": "lfd-commands",
            "permission": "deny",
            "flows": ["ingress", "egress"],
            "messages": ["query", "declare_queryable"],
            "key_exprs": keys,
        }],
        "subjects": [{ "id": "lfd-readers", "usernames": readers }],
        "policies": [{ "rules": ["lfd-commands"], "subjects": ["lfd-readers"] }],
    })
}

/// A Zenoh configuration: `mode`, the endpoints to listen on (none: no listening socket) and to
/// connect to. Connections to `connect` endpoints are retried in the background, at start and
/// whenever one closes (Zenoh's peer connector), so a restarted gateway or router is found
/// again without anyone's help.
pub fn zenoh_config(
    mode: GatewayMode,
    listen: &[String],
    connect: &[String],
    auth: &Auth,
) -> Result<zenoh::Config, NetError> {
    let mut c = zenoh::Config::default();
    set(&mut c, "mode", format!("{:?}", mode.as_str()))?;
    set(&mut c, "listen/endpoints", json_list(listen))?;
    set(&mut c, "connect/endpoints", json_list(connect))?;
    set(&mut c, "scouting/multicast/enabled", "false".to_owned())?;
    let json = |s: &str| serde_json::Value::from(s).to_string();
    if let Some(path) = &auth.dictionary_file {
        let path = path.to_string_lossy();
        set(&mut c, "transport/auth/usrpwd/dictionary_file", json(&path))?;
    }
    if let Some(cr) = &auth.credentials {
        set(&mut c, "transport/auth/usrpwd/user", json(&cr.user))?;
        // Not through `set`: its error would carry the password.
        c.insert_json5("transport/auth/usrpwd/password", &json(&cr.password))
            .map_err(|source| NetError::Config {
                key: "transport/auth/usrpwd/password",
                value: "<hidden>".to_owned(),
                source,
            })?;
    }
    if let Some(acl) = &auth.access_control {
        set(&mut c, "access_control", acl.to_string())?;
    }
    Ok(c)
}

/// Opens a session (blocking).
pub fn open(config: zenoh::Config) -> Result<zenoh::Session, NetError> {
    use zenoh::Wait;
    zenoh::open(config)
        .wait()
        .map_err(zenoh_err("opening the Zenoh session"))
}
