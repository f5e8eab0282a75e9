//! Typed request-response ports over iceoryx2 (`<prefix>/goal`, `<prefix>/control`), with the
//! service settings in one place ([`RequestMessage::QOS`]) and iceoryx2's errors mapped to
//! [`IpcError`].
//!
//! iceoryx2 matches each response to its request, so the payloads carry no request id and a
//! client needs no reply topic subscribed before it asks. A request reaches only the servers
//! connected when it is sent (it is not kept for a later server): [`PendingResponse::
//! server_connections`] says how many got it. A server keeps the [`ActiveRequest`] until it
//! answers ([`ActiveRequest::respond`], once); dropping it unanswered tells the client no answer
//! will come ([`PendingResponse::is_connected`]).
//!
//! These ports are for the non-real-time threads (lfdd's supervisor, lfd-client's goal
//! handling, lfdctl): in iceoryx2 0.10 receiving a request and sending one or a response each
//! make small heap allocations. lfdd's loop thread never uses them.

use core::fmt;

use iceoryx2::active_request::ActiveRequest as IoxActiveRequest;
use iceoryx2::node::Node;
use iceoryx2::pending_response::PendingResponse as IoxPendingResponse;
use iceoryx2::port::client::Client as IoxClient;
use iceoryx2::port::server::Server as IoxServer;
use iceoryx2::prelude::ServiceName;
use iceoryx2::service::Service;
use iceoryx2::service::builder::request_response::{
    RequestResponseOpenError, RequestResponseOpenOrCreateError,
};
use iceoryx2::service::port_factory::PortFactory as _;
use iceoryx2::service::port_factory::request_response::PortFactory as RrFactory;

use crate::messages::{MESSAGE_VERSION, RequestMessage, ResponseMessage};
use crate::ports::{IpcError, MAX_NODES, service_name};

type Factory<S, Req> = RrFactory<S, Req, (), <Req as RequestMessage>::Response, ()>;

fn open_service<S: Service, Req: RequestMessage>(
    node: &Node<S>,
    names: &crate::ServiceNames,
) -> Result<(ServiceName, Factory<S, Req>), IpcError> {
    let service = service_name(names, Req::SERVICE)?;
    let qos = Req::QOS;
    let factory = node
        .service_builder(&service)
        .request_response::<Req, Req::Response>()
        .enable_safe_overflow_for_requests(true)
        .enable_safe_overflow_for_responses(true)
        .enable_fire_and_forget_requests(false)
        .max_active_requests_per_client(qos.max_active_requests_per_client)
        .max_loaned_requests(1)
        .max_response_buffer_size(qos.max_response_buffer_size)
        .max_borrowed_responses_per_pending_response(1)
        .max_servers(qos.max_servers)
        .max_clients(qos.max_clients)
        .max_nodes(MAX_NODES)
        .open_or_create()
        .map_err(|e| map_open_or_create::<Req>(service.as_str().to_owned(), e))?;
    Ok((service, factory))
}

fn map_open_or_create<Req: RequestMessage>(
    service: String,
    e: RequestResponseOpenOrCreateError,
) -> IpcError {
    use RequestResponseOpenError as O;
    match e {
        RequestResponseOpenOrCreateError::RequestResponseOpenError(reason) => match reason {
            O::IncompatibleRequestOrResponseType => IpcError::IncompatibleMessage {
                service,
                // SAFETY: reading the type name has no preconditions.
                expected_type: unsafe { <Req as iceoryx2::prelude::ZeroCopySend>::type_name() },
                size: core::mem::size_of::<Req>(),
                align: core::mem::align_of::<Req>(),
            },
            O::DoesNotSupportRequestedAmountOfClientRequestLoans
            | O::DoesNotSupportRequestedAmountOfActiveRequestsPerClient
            | O::DoesNotSupportRequestedResponseBufferSize
            | O::DoesNotSupportRequestedAmountOfServers
            | O::DoesNotSupportRequestedAmountOfClients
            | O::DoesNotSupportRequestedAmountOfNodes
            | O::DoesNotSupportRequestedAmountOfBorrowedResponsesPerPendingResponse
            | O::IncompatibleOverflowBehaviorForRequests
            | O::IncompatibleOverflowBehaviorForResponses
            | O::IncompatibleBehaviorForFireAndForgetRequests
            | O::IncompatibleMessagingPattern => {
                IpcError::IncompatibleRequestResponseQos { service, reason }
            }
            O::VersionMismatch => IpcError::Iceoryx2VersionMismatch { service },
            reason => IpcError::RequestResponseOpen { service, reason },
        },
        RequestResponseOpenOrCreateError::RequestResponseCreateError(reason) => {
            IpcError::RequestResponseCreate { service, reason }
        }
        RequestResponseOpenOrCreateError::SystemInFlux => IpcError::SystemInFlux { service },
    }
}

/// Answers requests `Req` on their service (lfdd's supervisor for [`crate::ControlRequest`],
/// lfd-client for [`crate::GoalRequest`]).
pub struct Server<S: Service, Req: RequestMessage> {
    service: ServiceName,
    factory: Factory<S, Req>,
    port: IoxServer<S, Req, (), Req::Response, ()>,
}

impl<S: Service, Req: RequestMessage> fmt::Debug for Server<S, Req> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Server")
            .field("service", &self.service.as_str())
            .finish()
    }
}

/// Opens (or creates) `Req`'s request-response service under `names` with the settings of
/// [`RequestMessage::QOS`] and creates a server on it.
pub fn open_server<S: Service, Req: RequestMessage>(
    node: &Node<S>,
    names: &crate::ServiceNames,
) -> Result<Server<S, Req>, IpcError> {
    let (service, factory) = open_service::<S, Req>(node, names)?;
    let port = factory
        .server_builder()
        .max_loaned_responses_per_request(1)
        .create()
        .map_err(|reason| IpcError::ServerCreate {
            service: service.as_str().to_owned(),
            reason,
        })?;
    Ok(Server {
        service,
        factory,
        port,
    })
}

impl<S: Service, Req: RequestMessage> Server<S, Req> {
    /// The oldest unanswered request, if any, to be answered with [`ActiveRequest::respond`].
    /// A request with a wrong `version` field is dropped unanswered and reported as
    /// [`IpcError::VersionMismatch`].
    pub fn receive(&self) -> Result<Option<ActiveRequest<S, Req>>, IpcError> {
        let topic = Req::SERVICE;
        match self.port.receive() {
            Ok(Some(inner)) => {
                let request = *inner.payload();
                if request.version() != MESSAGE_VERSION {
                    return Err(IpcError::VersionMismatch {
                        topic,
                        received: request.version(),
                    });
                }
                Ok(Some(ActiveRequest { request, inner }))
            }
            Ok(None) => Ok(None),
            Err(reason) => Err(IpcError::Receive { topic, reason }),
        }
    }

    /// Clients currently connected to the service (any process).
    pub fn client_count(&self) -> usize {
        self.factory.dynamic_config().number_of_clients()
    }

    /// The full service name.
    pub fn service_name(&self) -> &str {
        self.service.as_str()
    }
}

/// A received request, answered once with [`respond`](Self::respond); dropping it unanswered
/// tells the client that no answer will come.
pub struct ActiveRequest<S: Service, Req: RequestMessage> {
    request: Req,
    inner: IoxActiveRequest<S, Req, (), Req::Response, ()>,
}

impl<S: Service, Req: RequestMessage> fmt::Debug for ActiveRequest<S, Req> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("ActiveRequest")
            .field("request", &self.request)
            .finish()
    }
}

impl<S: Service, Req: RequestMessage> ActiveRequest<S, Req> {
    /// The request (its `version` already checked).
    pub fn request(&self) -> &Req {
        &self.request
    }

    /// Whether the client still waits for the answer (it has not dropped its
    /// [`PendingResponse`] or gone away).
    pub fn is_connected(&self) -> bool {
        self.inner.is_connected()
    }

    /// Sends `response` to the client that asked and ends the request.
    pub fn respond(self, response: &Req::Response) -> Result<(), IpcError> {
        self.inner
            .send_copy(*response)
            .map_err(|reason| IpcError::Send {
                topic: Req::SERVICE,
                reason,
            })
    }
}

/// Sends requests `Req` on their service and waits for the answers (lfdctl).
pub struct Client<S: Service, Req: RequestMessage> {
    service: ServiceName,
    factory: Factory<S, Req>,
    port: IoxClient<S, Req, (), Req::Response, ()>,
}

impl<S: Service, Req: RequestMessage> fmt::Debug for Client<S, Req> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Client")
            .field("service", &self.service.as_str())
            .finish()
    }
}

/// Opens (or creates) `Req`'s request-response service under `names` with the settings of
/// [`RequestMessage::QOS`] and creates a client on it.
pub fn open_client<S: Service, Req: RequestMessage>(
    node: &Node<S>,
    names: &crate::ServiceNames,
) -> Result<Client<S, Req>, IpcError> {
    let (service, factory) = open_service::<S, Req>(node, names)?;
    let port = factory
        .client_builder()
        .max_active_requests(Req::QOS.max_active_requests_per_client)
        .create()
        .map_err(|reason| IpcError::ClientCreate {
            service: service.as_str().to_owned(),
            reason,
        })?;
    Ok(Client {
        service,
        factory,
        port,
    })
}

impl<S: Service, Req: RequestMessage> Client<S, Req> {
    /// Sends `request` to every server connected now; its answers arrive on the returned
    /// [`PendingResponse`] (dropping it abandons the request).
    pub fn send(&self, request: &Req) -> Result<PendingResponse<S, Req>, IpcError> {
        self.port
            .send_copy(*request)
            .map(|inner| PendingResponse { inner })
            .map_err(|reason| IpcError::RequestSend {
                topic: Req::SERVICE,
                reason,
            })
    }

    /// Servers currently connected to the service (any process).
    pub fn server_count(&self) -> usize {
        self.factory.dynamic_config().number_of_servers()
    }

    /// The full service name.
    pub fn service_name(&self) -> &str {
        self.service.as_str()
    }
}

/// A sent request waiting for its answer.
pub struct PendingResponse<S: Service, Req: RequestMessage> {
    inner: IoxPendingResponse<S, Req, (), Req::Response, ()>,
}

impl<S: Service, Req: RequestMessage> fmt::Debug for PendingResponse<S, Req> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("PendingResponse")
            .field("server_connections", &self.server_connections())
            .finish()
    }
}

impl<S: Service, Req: RequestMessage> PendingResponse<S, Req> {
    /// The answer, if one has arrived. An answer with a wrong `version` field is dropped and
    /// reported as [`IpcError::VersionMismatch`].
    pub fn receive(&self) -> Result<Option<Req::Response>, IpcError> {
        let topic = Req::SERVICE;
        match self.inner.receive() {
            Ok(Some(sample)) => {
                let response = *sample.payload();
                if response.version() != MESSAGE_VERSION {
                    return Err(IpcError::VersionMismatch {
                        topic,
                        received: response.version(),
                    });
                }
                Ok(Some(response))
            }
            Ok(None) => Ok(None),
            Err(reason) => Err(IpcError::Receive { topic, reason }),
        }
    }

    /// Servers the request was delivered to (0: nobody was there to answer it).
    pub fn server_connections(&self) -> usize {
        self.inner.number_of_server_connections()
    }

    /// Whether at least one server that got the request may still answer it.
    pub fn is_connected(&self) -> bool {
        self.inner.is_connected()
    }
}
