//! Typed ports over iceoryx2, with the service settings every process must agree on in one
//! place ([`Message::QOS`](crate::Message::QOS)) and iceoryx2's errors mapped to [`IpcError`].
//!
//! Setup (`create_node`, `open_*`) allocates. At run time `receive`, `receive_latest`,
//! `has_messages`, `notify`, `wait` and `try_wait` do not allocate; `publish` makes exactly one
//! small heap allocation inside iceoryx2 0.10 (`Publisher::loan_uninit` wraps each loaned
//! chunk's bookkeeping in an `Rc`, freed by `send`; there is no public API around it). The
//! first send after a new subscriber appears also allocates while iceoryx2 builds that
//! connection. Counted in lfd-plant's `tests/alloc.rs`.

use core::fmt;
use core::time::Duration;

use iceoryx2::node::{Node, NodeBuilder, NodeCreationFailure};
use iceoryx2::port::client::RequestSendError;
use iceoryx2::port::listener::Listener as IoxListener;
use iceoryx2::port::notifier::Notifier as IoxNotifier;
use iceoryx2::port::publisher::{Publisher as IoxPublisher, PublisherCreateError};
use iceoryx2::port::subscriber::{Subscriber as IoxSubscriber, SubscriberCreateError};
use iceoryx2::port::{LoanError, ReceiveError, SendError};
use iceoryx2::prelude::{NodeName, ServiceName, SignalHandlingMode};
use iceoryx2::service::Service;
use iceoryx2::service::builder::event::EventOpenOrCreateError;
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeCreateError, PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};
use iceoryx2::service::builder::request_response::{
    RequestResponseCreateError, RequestResponseOpenError,
};
use iceoryx2::service::port_factory::PortFactory as _;
use iceoryx2::service::port_factory::client::ClientCreateError;
use iceoryx2::service::port_factory::publish_subscribe::PortFactory as PubSubFactory;
use iceoryx2::service::port_factory::server::ServerCreateError;

use crate::messages::{MESSAGE_VERSION, Message};
use crate::names::{ServiceNames, Topic};

/// The iceoryx2 service flavour all lfd processes use: inter-process, single-threaded ports
/// (no mutex on the send/receive path). Create the node and its ports on the thread that
/// uses them.
pub type IpcService = iceoryx2::service::ipc::Service;

/// Most nodes that may open one service (plant, daemon, client, a few lfdctl, tests).
pub const MAX_NODES: usize = 16;

/// Service settings of one publish-subscribe topic. Every process uses the same values
/// (those in [`Message::QOS`]), so whichever process creates a service, the others can open it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Qos {
    /// Samples a newly connected subscriber receives from before it connected.
    pub history_size: usize,
    /// Samples a subscriber buffers; the oldest is overwritten when full (safe overflow).
    pub buffer_size: usize,
    /// Most publishers at once. 1 makes a second publisher (a second daemon on the same
    /// prefix) fail with [`IpcError::PublisherLimit`].
    pub max_publishers: usize,
    /// Most subscribers at once.
    pub max_subscribers: usize,
}

/// Service settings of one request-response service ([`RequestMessage::QOS`](
/// crate::RequestMessage::QOS)). Every process uses the same values, so whichever process
/// creates the service, the others can open it. Requests and responses never overflow
/// silently into the wrong hands: a request reaches only the servers connected when it is
/// sent, and its responses only the client that sent it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RequestResponseQos {
    /// Most servers at once (lfdd's supervisor, or lfd-client).
    pub max_servers: usize,
    /// Most clients at once (lfdctl invocations, tests).
    pub max_clients: usize,
    /// Requests one client may have unanswered at once.
    pub max_active_requests_per_client: usize,
    /// Responses buffered per pending request.
    pub max_response_buffer_size: usize,
}

/// Settings of the two event services (at most two notifiers and two listeners each).
pub const EVENT_MAX_PORTS: usize = 2;

/// An IPC failure, naming the service concerned.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum IpcError {
    /// A service name could not be formed (too long).
    InvalidServiceName {
        /// Bytes of the name that was refused.
        len: usize,
    },
    /// The node name was refused by iceoryx2 (empty, too long or invalid characters).
    InvalidNodeName,
    /// The iceoryx2 node could not be created.
    NodeCreation(NodeCreationFailure),
    /// The service exists with a different payload type name, size or alignment: the peer
    /// was built with a different message version or layout.
    IncompatibleMessage {
        /// The full service name.
        service: String,
        /// The type name this process uses.
        expected_type: &'static str,
        /// Its size in bytes.
        size: usize,
        /// Its alignment in bytes.
        align: usize,
    },
    /// The service exists with other settings (history, buffer, publisher or subscriber
    /// limits, overflow): the peer was built with different service settings.
    IncompatibleQos {
        /// The full service name.
        service: String,
        /// iceoryx2's reason.
        reason: PublishSubscribeOpenError,
    },
    /// The service was created by a process using another iceoryx2 version.
    Iceoryx2VersionMismatch {
        /// The full service name.
        service: String,
    },
    /// Any other failure to open the service.
    ServiceOpen {
        /// The full service name.
        service: String,
        /// iceoryx2's reason.
        reason: PublishSubscribeOpenError,
    },
    /// Any failure to create the service.
    ServiceCreate {
        /// The full service name.
        service: String,
        /// iceoryx2's reason.
        reason: PublishSubscribeCreateError,
    },
    /// Another process changed the service while it was being opened; try again.
    SystemInFlux {
        /// The full service name.
        service: String,
    },
    /// The service already has its maximum number of publishers.
    PublisherLimit {
        /// The full service name.
        service: String,
        /// The limit.
        max: usize,
    },
    /// Any other failure to create a publisher.
    PublisherCreate {
        /// The full service name.
        service: String,
        /// iceoryx2's reason.
        reason: PublisherCreateError,
    },
    /// A subscriber could not be created.
    SubscriberCreate {
        /// The full service name.
        service: String,
        /// iceoryx2's reason.
        reason: SubscriberCreateError,
    },
    /// An event service or port could not be opened or created.
    Event {
        /// The topic.
        topic: Topic,
        /// What failed.
        what: &'static str,
    },
    /// No sample could be loaned for publishing.
    Loan {
        /// The topic (runtime errors carry no allocated name).
        topic: Topic,
        /// iceoryx2's reason.
        reason: LoanError,
    },
    /// A sample could not be delivered.
    Send {
        /// The topic (runtime errors carry no allocated name).
        topic: Topic,
        /// iceoryx2's reason.
        reason: SendError,
    },
    /// Receiving failed.
    Receive {
        /// The topic (runtime errors carry no allocated name).
        topic: Topic,
        /// iceoryx2's reason.
        reason: ReceiveError,
    },
    /// The request-response service exists with other settings (server, client, active
    /// request or buffer limits, overflow): the peer was built from another lfd-ipc version.
    IncompatibleRequestResponseQos {
        /// The full service name.
        service: String,
        /// iceoryx2's reason.
        reason: RequestResponseOpenError,
    },
    /// Any other failure to open a request-response service.
    RequestResponseOpen {
        /// The full service name.
        service: String,
        /// iceoryx2's reason.
        reason: RequestResponseOpenError,
    },
    /// Any failure to create a request-response service.
    RequestResponseCreate {
        /// The full service name.
        service: String,
        /// iceoryx2's reason.
        reason: RequestResponseCreateError,
    },
    /// A server port could not be created (e.g. the service has its maximum of servers).
    ServerCreate {
        /// The full service name.
        service: String,
        /// iceoryx2's reason.
        reason: ServerCreateError,
    },
    /// A client port could not be created (e.g. the service has its maximum of clients).
    ClientCreate {
        /// The full service name.
        service: String,
        /// iceoryx2's reason.
        reason: ClientCreateError,
    },
    /// A request could not be sent.
    RequestSend {
        /// The service (runtime errors carry no allocated name).
        topic: Topic,
        /// iceoryx2's reason.
        reason: RequestSendError,
    },
    /// A received message carries another `version` than [`MESSAGE_VERSION`]; it was dropped.
    VersionMismatch {
        /// The topic (runtime errors carry no allocated name).
        topic: Topic,
        /// The version received.
        received: u32,
    },
}

impl fmt::Display for IpcError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            IpcError::InvalidServiceName { len } => write!(
                f,
                "service name of {len} bytes is too long for iceoryx2 (at most 255)"
            ),
            IpcError::InvalidNodeName => write!(f, "node name refused by iceoryx2"),
            IpcError::NodeCreation(e) => write!(f, "cannot create the iceoryx2 node: {e:?}"),
            IpcError::IncompatibleMessage {
                service,
                expected_type,
                size,
                align,
            } => write!(
                f,
                "service '{}' carries a different message type: the peer was built with a \
                 different message version or layout (this process uses {expected_type}, \
                 {size} bytes, alignment {align}, message version {MESSAGE_VERSION}); refusing it",
                service
            ),
            IpcError::IncompatibleQos { service, reason } => write!(
                f,
                "service '{}' exists with different service settings ({reason:?}): the peer \
                 was built from another lfd-ipc version",
                service
            ),
            IpcError::Iceoryx2VersionMismatch { service } => write!(
                f,
                "service '{}' was created by a process using a different iceoryx2 version",
                service
            ),
            IpcError::ServiceOpen { service, reason } => {
                write!(f, "cannot open service '{}': {reason:?}", service)
            }
            IpcError::ServiceCreate { service, reason } => {
                write!(f, "cannot create service '{}': {reason:?}", service)
            }
            IpcError::SystemInFlux { service } => write!(
                f,
                "service '{}' changed while being opened; try again",
                service
            ),
            IpcError::PublisherLimit { service, max } => write!(
                f,
                "service '{}' already has {max} publisher(s), the most allowed: another \
                 process on this prefix is already publishing it (is a second instance running \
                 with the same --prefix?)",
                service
            ),
            IpcError::PublisherCreate { service, reason } => {
                write!(f, "cannot create a publisher on '{}': {reason:?}", service)
            }
            IpcError::SubscriberCreate { service, reason } => {
                write!(f, "cannot create a subscriber on '{}': {reason:?}", service)
            }
            IpcError::Event { topic, what } => {
                write!(f, "event service '<prefix>/{}': {what}", topic.suffix())
            }
            IpcError::Loan { topic, reason } => write!(
                f,
                "cannot loan a sample on '<prefix>/{}': {reason:?}",
                topic.suffix()
            ),
            IpcError::Send { topic, reason } => write!(
                f,
                "cannot send on '<prefix>/{}': {reason:?}",
                topic.suffix()
            ),
            IpcError::Receive { topic, reason } => write!(
                f,
                "cannot receive on '<prefix>/{}': {reason:?}",
                topic.suffix()
            ),
            IpcError::IncompatibleRequestResponseQos { service, reason } => write!(
                f,
                "request-response service '{}' exists with different service settings \
                 ({reason:?}): the peer was built from another lfd-ipc version",
                service
            ),
            IpcError::RequestResponseOpen { service, reason } => {
                write!(f, "cannot open service '{}': {reason:?}", service)
            }
            IpcError::RequestResponseCreate { service, reason } => {
                write!(f, "cannot create service '{}': {reason:?}", service)
            }
            IpcError::ServerCreate { service, reason } => {
                write!(f, "cannot create a server on '{}': {reason:?}", service)
            }
            IpcError::ClientCreate { service, reason } => {
                write!(f, "cannot create a client on '{}': {reason:?}", service)
            }
            IpcError::RequestSend { topic, reason } => write!(
                f,
                "cannot send a request on '<prefix>/{}': {reason:?}",
                topic.suffix()
            ),
            IpcError::VersionMismatch { topic, received } => write!(
                f,
                "message on '<prefix>/{}' has version {received}, this process speaks version \
                 {MESSAGE_VERSION}; dropped",
                topic.suffix()
            ),
        }
    }
}

impl std::error::Error for IpcError {}

/// Creates an iceoryx2 node named `name` with iceoryx2's own signal handling disabled (lfd
/// binaries install their own SIGTERM/SIGINT handlers). Creating a node also removes the
/// stale resources of dead nodes (iceoryx2's `cleanup_dead_nodes_on_creation` default).
pub fn create_node<S: Service>(name: &str) -> Result<Node<S>, IpcError> {
    let node_name = NodeName::new(name).map_err(|_| IpcError::InvalidNodeName)?;
    NodeBuilder::new()
        .name(&node_name)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<S>()
        .map_err(IpcError::NodeCreation)
}

/// What [`cleanup_dead_nodes`] did.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct CleanupReport {
    /// Dead nodes whose resources were removed.
    pub cleaned: u64,
    /// Dead nodes that could not be cleaned (permissions, or another process is at it).
    pub failed: u64,
}

/// Removes the stale resources (ports, service registrations) of every dead node — e.g. a
/// plant or daemon killed with SIGKILL — so a restarted process can take its place. Call it
/// at startup before opening ports, and when a peer is found lost.
pub fn cleanup_dead_nodes<S: Service>(node: &Node<S>) -> CleanupReport {
    let state = node.try_cleanup_dead_nodes();
    CleanupReport {
        cleaned: state.cleanups,
        failed: state.failed_cleanups,
    }
}

pub(crate) fn service_name(names: &ServiceNames, topic: Topic) -> Result<ServiceName, IpcError> {
    let full = names.name(topic);
    ServiceName::new(&full).map_err(|_| IpcError::InvalidServiceName { len: full.len() })
}

fn open_service<S: Service, T: Message>(
    node: &Node<S>,
    names: &ServiceNames,
) -> Result<(ServiceName, PubSubFactory<S, T, ()>), IpcError> {
    let service = service_name(names, T::TOPIC)?;
    let qos = T::QOS;
    let factory = node
        .service_builder(&service)
        .publish_subscribe::<T>()
        .enable_safe_overflow(true)
        .history_size(qos.history_size)
        .subscriber_max_buffer_size(qos.buffer_size)
        .subscriber_max_borrowed_samples(2)
        .max_publishers(qos.max_publishers)
        .max_subscribers(qos.max_subscribers)
        .max_nodes(MAX_NODES)
        .open_or_create()
        .map_err(|e| map_open_or_create::<T>(service.as_str().to_owned(), e))?;
    Ok((service, factory))
}

fn map_open_or_create<T: Message>(
    service: String,
    e: PublishSubscribeOpenOrCreateError,
) -> IpcError {
    use PublishSubscribeOpenError as O;
    match e {
        PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(reason) => match reason {
            O::IncompatibleTypes => IpcError::IncompatibleMessage {
                service,
                // SAFETY: reading the type name has no preconditions.
                expected_type: unsafe { <T as iceoryx2::prelude::ZeroCopySend>::type_name() },
                size: core::mem::size_of::<T>(),
                align: core::mem::align_of::<T>(),
            },
            O::DoesNotSupportRequestedMinBufferSize
            | O::DoesNotSupportRequestedMinHistorySize
            | O::DoesNotSupportRequestedMinSubscriberBorrowedSamples
            | O::DoesNotSupportRequestedAmountOfPublishers
            | O::DoesNotSupportRequestedAmountOfSubscribers
            | O::DoesNotSupportRequestedAmountOfNodes
            | O::IncompatibleOverflowBehavior
            | O::IncompatibleMessagingPattern => IpcError::IncompatibleQos { service, reason },
            O::VersionMismatch => IpcError::Iceoryx2VersionMismatch { service },
            reason => IpcError::ServiceOpen { service, reason },
        },
        PublishSubscribeOpenOrCreateError::PublishSubscribeCreateError(reason) => {
            IpcError::ServiceCreate { service, reason }
        }
        PublishSubscribeOpenOrCreateError::SystemInFlux => IpcError::SystemInFlux { service },
    }
}

/// A publisher of message `T` on its topic.
pub struct Publisher<S: Service, T: Message> {
    service: ServiceName,
    factory: PubSubFactory<S, T, ()>,
    port: IoxPublisher<S, T, ()>,
}

impl<S: Service, T: Message> fmt::Debug for Publisher<S, T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Publisher")
            .field("service", &self.service.as_str())
            .finish()
    }
}

/// Opens (or creates) `T`'s service under `names` and creates a publisher on it.
pub fn open_publisher<S: Service, T: Message>(
    node: &Node<S>,
    names: &ServiceNames,
) -> Result<Publisher<S, T>, IpcError> {
    let (service, factory) = open_service::<S, T>(node, names)?;
    let port = factory
        .publisher_builder()
        .max_loaned_samples(2)
        .create()
        .map_err(|reason| match reason {
            PublisherCreateError::ExceedsMaxSupportedPublishers => IpcError::PublisherLimit {
                service: service.as_str().to_owned(),
                max: T::QOS.max_publishers,
            },
            reason => IpcError::PublisherCreate {
                service: service.as_str().to_owned(),
                reason,
            },
        })?;
    Ok(Publisher {
        service,
        factory,
        port,
    })
}

impl<S: Service, T: Message> Publisher<S, T> {
    /// Copies `msg` into a loaned shared-memory sample and sends it; returns the number of
    /// subscribers it was delivered to. One small allocation inside iceoryx2 (see the module
    /// docs), none of its own.
    pub fn publish(&self, msg: &T) -> Result<usize, IpcError> {
        let topic = T::TOPIC;
        let sample = self
            .port
            .loan_uninit()
            .map_err(|reason| IpcError::Loan { topic, reason })?;
        let sample = sample.write_payload(*msg);
        sample
            .send()
            .map_err(|reason| IpcError::Send { topic, reason })
    }

    /// Subscribers currently connected to the service (any process).
    pub fn subscriber_count(&self) -> usize {
        self.factory.dynamic_config().number_of_subscribers()
    }

    /// The full service name.
    pub fn service_name(&self) -> &str {
        self.service.as_str()
    }
}

/// A subscriber of message `T` on its topic.
pub struct Subscriber<S: Service, T: Message> {
    service: ServiceName,
    factory: PubSubFactory<S, T, ()>,
    port: IoxSubscriber<S, T, ()>,
}

impl<S: Service, T: Message> fmt::Debug for Subscriber<S, T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Subscriber")
            .field("service", &self.service.as_str())
            .finish()
    }
}

/// Opens (or creates) `T`'s service under `names` and creates a subscriber with the full
/// buffer of [`Message::QOS`].
pub fn open_subscriber<S: Service, T: Message>(
    node: &Node<S>,
    names: &ServiceNames,
) -> Result<Subscriber<S, T>, IpcError> {
    let (service, factory) = open_service::<S, T>(node, names)?;
    let port = factory
        .subscriber_builder()
        .buffer_size(T::QOS.buffer_size)
        .create()
        .map_err(|reason| IpcError::SubscriberCreate {
            service: service.as_str().to_owned(),
            reason,
        })?;
    Ok(Subscriber {
        service,
        factory,
        port,
    })
}

impl<S: Service, T: Message> Subscriber<S, T> {
    /// The oldest unread message, if any. A message with a wrong `version` field is dropped
    /// and reported as [`IpcError::VersionMismatch`]. Allocation-free.
    pub fn receive(&self) -> Result<Option<T>, IpcError> {
        let topic = T::TOPIC;
        match self.port.receive() {
            Ok(Some(sample)) => {
                let msg = *sample.payload();
                if msg.version() != MESSAGE_VERSION {
                    return Err(IpcError::VersionMismatch {
                        topic,
                        received: msg.version(),
                    });
                }
                Ok(Some(msg))
            }
            Ok(None) => Ok(None),
            Err(reason) => Err(IpcError::Receive { topic, reason }),
        }
    }

    /// Drains the buffer and returns the newest valid message, if any (older ones are
    /// dropped; messages with a wrong version are skipped). Allocation-free.
    pub fn receive_latest(&self) -> Result<Option<T>, IpcError> {
        let mut latest = None;
        loop {
            match self.receive() {
                Ok(Some(msg)) => latest = Some(msg),
                Ok(None) => return Ok(latest),
                Err(IpcError::VersionMismatch { .. }) => continue,
                Err(e) => return Err(e),
            }
        }
    }

    /// Whether unread messages are waiting. Allocation-free.
    pub fn has_messages(&self) -> Result<bool, IpcError> {
        self.port.has_samples().map_err(|e| IpcError::Receive {
            topic: T::TOPIC,
            reason: ReceiveError::ConnectionFailure(e),
        })
    }

    /// Publishers currently connected to the service (any process).
    pub fn publisher_count(&self) -> usize {
        self.factory.dynamic_config().number_of_publishers()
    }

    /// The full service name.
    pub fn service_name(&self) -> &str {
        self.service.as_str()
    }
}

type EventFactory<S> = iceoryx2::service::port_factory::event::PortFactory<S>;

fn open_event<S: Service>(
    node: &Node<S>,
    names: &ServiceNames,
    topic: Topic,
) -> Result<EventFactory<S>, IpcError> {
    let service = service_name(names, topic)?;
    node.service_builder(&service)
        .event()
        .max_notifiers(EVENT_MAX_PORTS)
        .max_listeners(EVENT_MAX_PORTS)
        .max_nodes(MAX_NODES)
        .open_or_create()
        .map_err(|e| IpcError::Event {
            topic,
            what: match e {
                EventOpenOrCreateError::EventOpenError(_) => {
                    "cannot open (exists with other settings, or no permission)"
                }
                EventOpenOrCreateError::EventCreateError(_) => "cannot create",
                _ => "changed while being opened; try again",
            },
        })
}

/// Wakes listeners of an event topic ([`Topic::CommandEvent`] or [`Topic::StateEvent`]).
pub struct Notifier<S: Service> {
    topic: Topic,
    port: IoxNotifier<S>,
}

impl<S: Service> fmt::Debug for Notifier<S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Notifier")
            .field("topic", &self.topic)
            .finish()
    }
}

/// Opens (or creates) an event topic and creates a notifier on it.
pub fn open_notifier<S: Service>(
    node: &Node<S>,
    names: &ServiceNames,
    topic: Topic,
) -> Result<Notifier<S>, IpcError> {
    let factory = open_event(node, names, topic)?;
    let port = factory
        .notifier_builder()
        .create()
        .map_err(|_| IpcError::Event {
            topic,
            what: "cannot create notifier (too many notifiers?)",
        })?;
    Ok(Notifier { topic, port })
}

impl<S: Service> Notifier<S> {
    /// Wakes every listener; returns how many were notified. Allocation-free.
    pub fn notify(&self) -> Result<usize, IpcError> {
        let topic = self.topic;
        self.port.notify().map_err(|_| IpcError::Event {
            topic,
            what: "notify failed",
        })
    }
}

/// Waits for notifications on an event topic.
pub struct Listener<S: Service> {
    topic: Topic,
    port: IoxListener<S>,
}

impl<S: Service> fmt::Debug for Listener<S> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Listener")
            .field("topic", &self.topic)
            .finish()
    }
}

/// Opens (or creates) an event topic and creates a listener on it.
pub fn open_listener<S: Service>(
    node: &Node<S>,
    names: &ServiceNames,
    topic: Topic,
) -> Result<Listener<S>, IpcError> {
    let factory = open_event(node, names, topic)?;
    let port = factory
        .listener_builder()
        .create()
        .map_err(|_| IpcError::Event {
            topic,
            what: "cannot create listener (too many listeners?)",
        })?;
    Ok(Listener { topic, port })
}

impl<S: Service> Listener<S> {
    /// Blocks up to `timeout` for a notification; returns how many arrived (0 on timeout).
    pub fn wait(&self, timeout: Duration) -> Result<u64, IpcError> {
        let topic = self.topic;
        self.port
            .timed_wait(|_| {}, timeout)
            .map_err(|_| IpcError::Event {
                topic,
                what: "wait failed",
            })
    }

    /// Collects pending notifications without blocking; returns how many there were.
    pub fn try_wait(&self) -> Result<u64, IpcError> {
        let topic = self.topic;
        self.port.try_wait(|_| {}).map_err(|_| IpcError::Event {
            topic,
            what: "wait failed",
        })
    }
}
