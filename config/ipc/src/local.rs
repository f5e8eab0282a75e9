//! The local side of every remote command: the iceoryx2 status topic and request-response
//! exchanges (`<prefix>/status`, `<prefix>/control`, `<prefix>/goal`) that `lfdctl` uses on
//! the robot's host and lfd-gateway uses on behalf of a remote caller. One implementation, so a
//! remote command takes exactly the path of a local one.

use std::cell::OnceCell;
use std::fmt;
use std::time::{Duration, Instant};

use crate::{
    ControlCommand, ControlReply, ControlRequest, DaemonStatus, GoalReply, GoalRequest, IpcError,
    IpcService, Message, PrefixError, RequestMessage, ServiceNames, monotonic_now_ns,
};

/// How long [`Connection::status`] waits for the daemon's first status (it publishes at 10 Hz).
pub const STATUS_WAIT: Duration = Duration::from_millis(1500);
/// How long [`Connection::request`] waits for the peer's server to appear.
pub const SERVER_WAIT: Duration = Duration::from_millis(1500);
/// How long [`Connection::request`] waits for the answer once sent.
pub const ANSWER_WAIT: Duration = Duration::from_secs(3);

/// Why a local exchange with the stack failed.
#[derive(Debug)]
pub enum LocalError {
    /// The prefix is not a valid iceoryx2 service-name prefix.
    Prefix {
        /// The prefix given.
        prefix: String,
        /// Why it is invalid.
        source: PrefixError,
    },
    /// iceoryx2 refused to create the node or open a port, or a receive failed.
    Ipc {
        /// What was being done.
        what: &'static str,
        /// iceoryx2's reason, as the contract reports it.
        source: IpcError,
    },
    /// No daemon status arrived within [`STATUS_WAIT`].
    NoStatus {
        /// The stack's prefix.
        prefix: String,
    },
    /// No server for the request's service within [`SERVER_WAIT`].
    NoServer {
        /// Who should serve it (`lfdd`, `lfd-client`).
        peer: String,
        /// The stack's prefix.
        prefix: String,
    },
    /// The server did not answer within [`ANSWER_WAIT`].
    NoAnswer {
        /// Who should have answered.
        peer: String,
        /// The request (`goal`, `reset`, …).
        what: String,
        /// The stack's prefix.
        prefix: String,
    },
}

impl fmt::Display for LocalError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LocalError::Prefix { prefix, source } => write!(f, "--prefix {prefix:?}: {source}"),
            LocalError::Ipc { what, source } => write!(f, "{what}: {source}"),
            LocalError::NoStatus { prefix } => write!(
                f,
                "no lfdd answers on prefix '{prefix}' (no status within {:.1} s); is it running?",
                STATUS_WAIT.as_secs_f64()
            ),
            LocalError::NoServer { peer, prefix } => write!(
                f,
                "no {peer} listens for requests on prefix '{prefix}'; is it running?"
            ),
            LocalError::NoAnswer { peer, what, prefix } => write!(
                f,
                "no {peer} answered '{what}' on prefix '{prefix}' within {} s; is it running?",
                ANSWER_WAIT.as_secs()
            ),
        }
    }
}

impl std::error::Error for LocalError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            LocalError::Prefix { source, .. } => Some(source),
            LocalError::Ipc { source, .. } => Some(source),
            _ => None,
        }
    }
}

fn ipc(what: &'static str) -> impl FnOnce(IpcError) -> LocalError {
    move |source| LocalError::Ipc { what, source }
}

/// A node and the service names of one stack, with its request clients opened on first use
/// and kept: a gateway or a soak sends many requests, and opening a client port per request
/// costs both sides the port's shared-memory set-up each time.
pub struct Connection {
    /// The node (one per command or gateway thread).
    pub node: iceoryx2::node::Node<IpcService>,
    /// Service names under the prefix.
    pub names: ServiceNames,
    /// The prefix, for messages.
    pub prefix: String,
    goal: OnceCell<crate::Client<IpcService, GoalRequest>>,
    control: OnceCell<crate::Client<IpcService, ControlRequest>>,
}

/// `cell`'s client, opened on `conn`'s node the first time.
fn client<'c, Req: RequestMessage>(
    conn: &Connection,
    cell: &'c OnceCell<crate::Client<IpcService, Req>>,
) -> Result<&'c crate::Client<IpcService, Req>, LocalError> {
    if let Some(open) = cell.get() {
        return Ok(open);
    }
    let opened = crate::open_client::<IpcService, Req>(&conn.node, &conn.names)
        .map_err(ipc("opening a request client"))?;
    Ok(cell.get_or_init(|| opened))
}

impl Connection {
    /// Opens a node named `lfdctl-<role>-<pid>` for talking to the stack on `prefix`.
    pub fn open(prefix: &str, role: &str) -> Result<Connection, LocalError> {
        Connection::open_as("lfdctl", prefix, role)
    }

    /// Opens a node named `<process>-<role>-<pid>` for talking to the stack on `prefix`.
    pub fn open_as(process: &str, prefix: &str, role: &str) -> Result<Connection, LocalError> {
        let names = ServiceNames::new(prefix).map_err(|source| LocalError::Prefix {
            prefix: prefix.to_owned(),
            source,
        })?;
        let node =
            crate::create_node::<IpcService>(&format!("{process}-{role}-{}", std::process::id()))
                .map_err(ipc("creating the iceoryx2 node"))?;
        Ok(Connection {
            node,
            names,
            prefix: prefix.to_owned(),
            goal: OnceCell::new(),
            control: OnceCell::new(),
        })
    }

    /// Opens a subscriber on `T`'s topic of this stack.
    pub fn subscriber<T: Message>(&self) -> Result<crate::Subscriber<IpcService, T>, LocalError> {
        crate::open_subscriber::<IpcService, T>(&self.node, &self.names)
            .map_err(ipc("opening a subscriber"))
    }

    /// Waits up to `timeout` for the first message on `T`'s topic.
    pub fn first<T: Message>(&self, timeout: Duration) -> Result<Option<T>, LocalError> {
        let sub = self.subscriber::<T>()?;
        let end = Instant::now() + timeout;
        while Instant::now() < end {
            if let Some(m) = sub.receive_latest().map_err(ipc("receiving"))? {
                return Ok(Some(m));
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        Ok(None)
    }

    /// The daemon's newest status, or an error saying no daemon answers on this prefix.
    pub fn status(&self) -> Result<DaemonStatus, LocalError> {
        self.first::<DaemonStatus>(STATUS_WAIT)?
            .ok_or_else(|| LocalError::NoStatus {
                prefix: self.prefix.clone(),
            })
    }

    /// Sends a control request and waits for the daemon's answer.
    pub fn control(&self, command: ControlCommand) -> Result<ControlReply, LocalError> {
        let request = ControlRequest::new(command, monotonic_now_ns());
        self.exchange(
            client(self, &self.control)?,
            "lfdd",
            command.as_str(),
            &request,
        )
    }

    /// Sends a goal (or obstacle, `what`) request and waits for lfd-client's answer.
    pub fn goal(&self, what: &str, request: &GoalRequest) -> Result<GoalReply, LocalError> {
        self.exchange(client(self, &self.goal)?, "lfd-client", what, request)
    }

    /// One request-response exchange with `peer` through `client`: waits up to
    /// [`SERVER_WAIT`] for the peer's server on the request's service, sends once (the peer
    /// answers each request once) and waits [`ANSWER_WAIT`] for the answer. iceoryx2 routes
    /// the answer to this request, so no id is matched here.
    fn exchange<Req: RequestMessage>(
        &self,
        client: &crate::Client<IpcService, Req>,
        peer: &str,
        what: &str,
        request: &Req,
    ) -> Result<Req::Response, LocalError> {
        let end = Instant::now() + SERVER_WAIT;
        while client.server_count() == 0 {
            if Instant::now() >= end {
                return Err(LocalError::NoServer {
                    peer: peer.to_owned(),
                    prefix: self.prefix.clone(),
                });
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        let pending = client.send(request).map_err(ipc("sending the request"))?;
        let end = Instant::now() + ANSWER_WAIT;
        while Instant::now() < end {
            if let Some(r) = pending.receive().map_err(ipc("receiving the answer"))? {
                return Ok(r);
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        Err(LocalError::NoAnswer {
            peer: peer.to_owned(),
            what: what.to_owned(),
            prefix: self.prefix.clone(),
        })
    }
}
