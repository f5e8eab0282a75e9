//! lfdctl's side of the IPC: reading the daemon's status and request-response exchanges
//! (iceoryx2 request-response services `<prefix>/control` and `<prefix>/goal`).

use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use lfd_ipc::{
    ControlCommand, ControlReply, ControlRequest, DaemonStatus, IpcService, Message,
    RequestMessage, ServiceNames, monotonic_now_ns,
};

/// A node and the service names of one stack.
pub struct Connection {
    /// The node (one per lfdctl invocation).
    pub node: iceoryx2::node::Node<IpcService>,
    /// Service names under the prefix.
    pub names: ServiceNames,
    /// The prefix, for messages.
    pub prefix: String,
}

impl Connection {
    /// Opens a node for talking to the stack on `prefix`.
    pub fn open(prefix: &str, role: &str) -> anyhow::Result<Connection> {
        let names = ServiceNames::new(prefix).with_context(|| format!("--prefix {prefix:?}"))?;
        let node =
            lfd_ipc::create_node::<IpcService>(&format!("lfdctl-{role}-{}", std::process::id()))
                .context("creating the iceoryx2 node")?;
        Ok(Connection {
            node,
            names,
            prefix: prefix.to_owned(),
        })
    }

    /// Waits up to `timeout` for the first message on `T`'s topic.
    pub fn first<T: Message>(&self, timeout: Duration) -> anyhow::Result<Option<T>> {
        let sub = lfd_ipc::open_subscriber::<IpcService, T>(&self.node, &self.names)?;
        let end = Instant::now() + timeout;
        while Instant::now() < end {
            if let Some(m) = sub.receive_latest()? {
                return Ok(Some(m));
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        Ok(None)
    }

    /// The daemon's newest status, or an error saying no daemon answers on this prefix.
    pub fn status(&self) -> anyhow::Result<DaemonStatus> {
        match self.first::<DaemonStatus>(Duration::from_millis(1500))? {
            Some(s) => Ok(s),
            None => bail!(
                "no lfdd answers on prefix '{}' (no status within 1.5 s); is it running?",
                self.prefix
            ),
        }
    }

    /// Sends a control request and waits for the daemon's answer.
    pub fn control(&self, command: ControlCommand) -> anyhow::Result<ControlReply> {
        self.request(
            "lfdd",
            command.as_str(),
            &ControlRequest::new(command, monotonic_now_ns()),
        )
    }

    /// One request-response exchange with `peer`: waits up to 1.5 s for the peer's server on
    /// the request's service, sends once (the peer answers each request once) and waits 3 s
    /// for the answer. iceoryx2 routes the answer to this request, so nothing is opened
    /// beforehand and no id is matched here.
    pub fn request<Req: RequestMessage>(
        &self,
        peer: &str,
        what: &str,
        request: &Req,
    ) -> anyhow::Result<Req::Response> {
        let client = lfd_ipc::open_client::<IpcService, Req>(&self.node, &self.names)?;
        let end = Instant::now() + Duration::from_millis(1500);
        while client.server_count() == 0 {
            if Instant::now() >= end {
                bail!(
                    "no {peer} listens for requests on prefix '{}'; is it running?",
                    self.prefix
                );
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        let pending = client.send(request)?;
        let end = Instant::now() + Duration::from_secs(3);
        while Instant::now() < end {
            if let Some(r) = pending.receive()? {
                return Ok(r);
            }
            std::thread::sleep(Duration::from_millis(1));
        }
        bail!(
            "no {peer} answered '{what}' on prefix '{}' within 3 s; is it running?",
            self.prefix
        )
    }
}
