//! The Zenoh session both sides open: explicit endpoints only (multicast scouting off, so a
//! robot joins exactly the network it is configured for), TCP the only transport built in.

use std::fmt;

use lfd_config::GatewayMode;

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

/// A Zenoh configuration: `mode`, the endpoints to listen on (none: no listening socket) and to
/// connect to. Connections to `connect` endpoints are retried in the background, at start and
/// whenever one closes (Zenoh's peer connector), so a restarted gateway or router is found
/// again without anyone's help.
pub fn zenoh_config(
    mode: GatewayMode,
    listen: &[String],
    connect: &[String],
) -> Result<zenoh::Config, NetError> {
    let mut c = zenoh::Config::default();
    set(&mut c, "mode", format!("{:?}", mode.as_str()))?;
    set(&mut c, "listen/endpoints", json_list(listen))?;
    set(&mut c, "connect/endpoints", json_list(connect))?;
    set(&mut c, "scouting/multicast/enabled", "false".to_owned())?;
    Ok(c)
}

/// Opens a session (blocking).
pub fn open(config: zenoh::Config) -> Result<zenoh::Session, NetError> {
    use zenoh::Wait;
    zenoh::open(config)
        .wait()
        .map_err(zenoh_err("opening the Zenoh session"))
}
