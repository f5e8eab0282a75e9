//! The caller's side: `lfdctl --remote ENDPOINT` opens a Zenoh peer session on the given
//! endpoints (no listening socket of its own), finds robots by their liveliness tokens, asks
//! their gateways and watches their status.

use std::collections::BTreeMap;
use std::fmt;
use std::time::{Duration, Instant};

use crate::config::GatewayMode;
use serde_json::Value;
use zenoh::Wait;

use crate::net::{Auth, Credentials, NetError, zenoh_err};
use crate::wire::{self, Refusal};

/// How long a command waits for its gateway's answer (the gateway's own local wait, 4.5 s at
/// most, plus the network).
pub const COMMAND_TIMEOUT: Duration = Duration::from_secs(6);
/// How long [`Remote::open`] waits for a connection and a robot to be seen.
pub const CONNECT_WAIT: Duration = Duration::from_secs(3);
/// How long a one-shot fleet view waits for the tokens' and the statuses' answers (each).
pub const FLEET_WAIT: Duration = Duration::from_millis(500);
/// A robot whose status is older than this is stale (its gateway publishes at 10 Hz).
pub const STALE_AFTER: Duration = Duration::from_secs(1);

/// Why a remote command could not be carried out (a refusal is not an error: see
/// [`Answer`]).
#[derive(Debug)]
pub enum RemoteError {
    /// Zenoh failed.
    Net(NetError),
    /// No peer could be reached on the endpoints.
    Unreachable {
        /// The endpoints tried.
        endpoints: Vec<String>,
    },
    /// Something listens on the endpoints but no Zenoh session came up: the gateway (or router)
    /// refused it, which is what Zenoh does when user/password authentication fails.
    Refused {
        /// The endpoints tried.
        endpoints: Vec<String>,
        /// The user presented, if any.
        user: Option<String>,
    },
    /// The robot is not (or no longer) reachable.
    NoRobot {
        /// The robot asked for, if one was named.
        robot: Option<String>,
        /// The robots that are reachable.
        seen: Vec<String>,
    },
    /// The gateway did not answer within [`COMMAND_TIMEOUT`].
    NoAnswer {
        /// The key queried.
        key: String,
    },
    /// The answer was not what the gateway sends.
    BadAnswer {
        /// The key queried.
        key: String,
        /// What was wrong.
        reason: String,
    },
}

impl fmt::Display for RemoteError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RemoteError::Net(e) => write!(f, "{e}"),
            RemoteError::Unreachable { endpoints } => write!(
                f,
                "no Zenoh peer reachable on {} within {} s; is lfd-gateway running there?",
                endpoints.join(", "),
                CONNECT_WAIT.as_secs()
            ),
            RemoteError::Refused {
                endpoints,
                user: Some(u),
            } => write!(
                f,
                "gateway at {} refused the session: Zenoh user/password authentication failed \
                 for user {u:?} (wrong password, or a user its dictionary does not hold)",
                endpoints.join(", ")
            ),
            RemoteError::Refused {
                endpoints,
                user: None,
            } => write!(
                f,
                "gateway at {} refused the session: Zenoh user/password authentication failed \
                 (no credentials given: --user NAME --password-file FILE)",
                endpoints.join(", ")
            ),
            RemoteError::NoRobot {
                robot: Some(r),
                seen,
            } => write!(
                f,
                "robot {r:?} is not reachable (robots seen: {})",
                list(seen)
            ),
            RemoteError::NoRobot { robot: None, seen } if seen.is_empty() => {
                write!(
                    f,
                    "no robot is reachable (no lfd/<robot_id> liveliness token seen)"
                )
            }
            RemoteError::NoRobot { robot: None, seen } => write!(
                f,
                "several robots are reachable ({}); name one with --robot ID",
                list(seen)
            ),
            RemoteError::NoAnswer { key } => write!(
                f,
                "no answer to {key} within {} s",
                COMMAND_TIMEOUT.as_secs()
            ),
            RemoteError::BadAnswer { key, reason } => write!(f, "bad answer to {key}: {reason}"),
        }
    }
}

fn list(v: &[String]) -> String {
    if v.is_empty() {
        "none".to_owned()
    } else {
        v.join(", ")
    }
}

impl std::error::Error for RemoteError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            RemoteError::Net(e) => Some(e),
            _ => None,
        }
    }
}

impl From<NetError> for RemoteError {
    fn from(e: NetError) -> Self {
        RemoteError::Net(e)
    }
}

/// A gateway's answer: the JSON of its reply, or its refusal.
pub type Answer = Result<Value, Refusal>;

/// A session on one or more gateways' (or a router's) endpoints.
pub struct Remote {
    session: zenoh::Session,
    endpoints: Vec<String>,
    user: Option<String>,
}

/// Whether a TCP connection to a `tcp/HOST:PORT` endpoint opens within `timeout` (something
/// listens there).
fn listening(endpoint: &str, timeout: Duration) -> bool {
    use std::net::ToSocketAddrs;
    let Some(addr) = endpoint.strip_prefix("tcp/") else {
        return false;
    };
    addr.to_socket_addrs().is_ok_and(|mut addrs| {
        addrs.any(|a| std::net::TcpStream::connect_timeout(&a, timeout).is_ok())
    })
}

impl Remote {
    /// Connects to `endpoints` as `credentials`' user, if given (at least one endpoint must
    /// admit the session within [`CONNECT_WAIT`]). Lost connections are retried in the
    /// background for as long as the session lives.
    pub fn open(
        endpoints: &[String],
        credentials: Option<Credentials>,
    ) -> Result<Remote, RemoteError> {
        let user = credentials.as_ref().map(|c| c.user.clone());
        let auth = Auth {
            credentials,
            ..Auth::default()
        };
        let config = crate::net::zenoh_config(GatewayMode::Peer, &[], endpoints, &auth)?;
        let session = crate::net::open(config)?;
        let remote = Remote {
            session,
            endpoints: endpoints.to_vec(),
            user,
        };
        let end = Instant::now() + CONNECT_WAIT;
        while remote.connected() == 0 {
            if Instant::now() >= end {
                // Zenoh closes a transport whose authentication fails without telling the
                // opener why; a listener that accepts TCP but no session is that case.
                let listened: Vec<String> = endpoints
                    .iter()
                    .filter(|e| listening(e, Duration::from_millis(500)))
                    .cloned()
                    .collect();
                if !listened.is_empty() {
                    return Err(RemoteError::Refused {
                        endpoints: listened,
                        user: remote.user.clone(),
                    });
                }
                return Err(RemoteError::Unreachable {
                    endpoints: endpoints.to_vec(),
                });
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        Ok(remote)
    }

    /// How many peers and routers the session is connected to now.
    pub fn connected(&self) -> usize {
        let info = self.session.info();
        info.peers_zid().wait().count() + info.routers_zid().wait().count()
    }

    /// The endpoints given.
    pub fn endpoints(&self) -> &[String] {
        &self.endpoints
    }

    /// The robots whose liveliness tokens are visible now, sorted.
    pub fn robots(&self, timeout: Duration) -> Result<Vec<String>, RemoteError> {
        let replies = self
            .session
            .liveliness()
            .get(format!("{}/*", wire::ROOT))
            .timeout(timeout)
            .wait()
            .map_err(zenoh_err("asking for liveliness tokens"))?;
        let mut ids: Vec<String> = by_robot(&replies).into_iter().map(|(id, _)| id).collect();
        ids.dedup();
        Ok(ids)
    }

    /// The robot to command: `robot` once its token is seen, or the only one reachable.
    /// Waits up to [`CONNECT_WAIT`] (declarations take a moment to arrive after connecting);
    /// seeing the token also means the gateway's queryable, declared before it, is known.
    pub fn pick_robot(&self, robot: Option<&str>) -> Result<String, RemoteError> {
        let end = Instant::now() + CONNECT_WAIT;
        loop {
            let seen = self.robots(Duration::from_millis(300))?;
            match robot {
                Some(r) if seen.iter().any(|s| s == r) => return Ok(r.to_owned()),
                None if seen.len() == 1 => return Ok(seen[0].clone()),
                None if seen.len() > 1 => return Err(RemoteError::NoRobot { robot: None, seen }),
                _ if Instant::now() >= end => {
                    return Err(RemoteError::NoRobot {
                        robot: robot.map(str::to_owned),
                        seen,
                    });
                }
                _ => std::thread::sleep(Duration::from_millis(20)),
            }
        }
    }

    /// Queries `lfd/<robot>/<leaf>` with `payload` and returns the first answer. Sent once:
    /// a command is never repeated behind the caller's back.
    pub fn query(
        &self,
        robot: &str,
        leaf: &str,
        payload: Option<String>,
    ) -> Result<Answer, RemoteError> {
        let key = wire::key(robot, leaf);
        let mut get = self.session.get(&key).timeout(COMMAND_TIMEOUT);
        if let Some(p) = payload {
            get = get.payload(p);
        }
        let sent = Instant::now();
        let replies = get.wait().map_err(zenoh_err(format!("querying {key}")))?;
        let Ok(reply) = replies.recv() else {
            // A query that ends before its timeout without an answer reached no queryable: the
            // gateway's access control hides the command keys from users that may only read.
            if wire::COMMANDS.contains(&leaf) && sent.elapsed() < COMMAND_TIMEOUT / 2 {
                let who = self
                    .user
                    .as_deref()
                    .map_or("this session".to_owned(), |u| format!("user {u:?}"));
                return Ok(Err(Refusal {
                    code: "forbidden".into(),
                    reason: format!(
                        "robot {robot}'s gateway offers no {leaf} to {who} (not among its \
                         [gateway.security] command_users; Zenoh access control): nothing changed"
                    ),
                }));
            }
            return Err(RemoteError::NoAnswer { key });
        };
        let bad = |reason: String| RemoteError::BadAnswer {
            key: key.clone(),
            reason,
        };
        match reply.result() {
            Ok(sample) => {
                let text = sample
                    .payload()
                    .try_to_string()
                    .map_err(|e| bad(e.to_string()))?;
                serde_json::from_str(&text)
                    .map(Ok)
                    .map_err(|e| bad(e.to_string()))
            }
            Err(err) => {
                let text = err
                    .payload()
                    .try_to_string()
                    .map_err(|e| bad(e.to_string()))?;
                // Zenoh itself answers with an error too (e.g. a timeout): its text is the reason.
                Ok(Err(serde_json::from_str(&text).unwrap_or(Refusal {
                    code: "zenoh".into(),
                    reason: text.into_owned(),
                })))
            }
        }
    }

    /// Every gateway's current status at once (`lfd/*/status`), by robot id.
    pub fn statuses(&self, timeout: Duration) -> Result<BTreeMap<String, Value>, RemoteError> {
        let replies = self
            .session
            .get(wire::key("*", "status"))
            .timeout(timeout)
            .wait()
            .map_err(zenoh_err("querying lfd/*/status"))?;
        let mut out = BTreeMap::new();
        for (id, payload) in by_robot(&replies) {
            if let Ok(v) = serde_json::from_str::<Value>(&payload) {
                out.insert(id, v);
            }
        }
        Ok(out)
    }

    /// The one-shot fleet view (`lfdctl fleet`): every robot with a liveliness token or a
    /// status answer, sorted by id. Waits up to [`CONNECT_WAIT`] for the first robot
    /// (declarations arrive a moment after the connection), then `wait` for the tokens and
    /// for the statuses.
    pub fn fleet(&self, wait: Duration) -> Result<Vec<FleetEntry>, RemoteError> {
        let end = Instant::now() + CONNECT_WAIT;
        let mut ids = self.robots(wait)?;
        while ids.is_empty() && Instant::now() < end {
            std::thread::sleep(Duration::from_millis(20));
            ids = self.robots(wait)?;
        }
        let mut all: BTreeMap<String, FleetEntry> = ids
            .into_iter()
            .map(|id| {
                let e = FleetEntry {
                    id: id.clone(),
                    status: None,
                    last_seen_ms: None,
                };
                (id, e)
            })
            .collect();
        for (id, v) in self.statuses(wait)? {
            let last_seen_ms = v["age_ms"].as_f64();
            all.insert(
                id.clone(),
                FleetEntry {
                    id,
                    status: Some(v),
                    last_seen_ms,
                },
            );
        }
        Ok(all.into_values().collect())
    }

    /// Subscribes to every robot's `status` publication.
    pub fn watch_statuses(
        &self,
    ) -> Result<
        zenoh::pubsub::Subscriber<zenoh::handlers::FifoChannelHandler<zenoh::sample::Sample>>,
        RemoteError,
    > {
        Ok(self
            .session
            .declare_subscriber(wire::key("*", "status"))
            .wait()
            .map_err(zenoh_err("subscribing to lfd/*/status"))?)
    }
}

/// The successful replies' robot ids and text payloads, in key order, until the query ends.
fn by_robot(
    replies: &zenoh::handlers::FifoChannelHandler<zenoh::query::Reply>,
) -> Vec<(String, String)> {
    let mut out = Vec::new();
    while let Ok(reply) = replies.recv() {
        if let Ok(sample) = reply.result()
            && let Some(id) = wire::robot_of(sample.key_expr().as_str())
        {
            let text = sample.payload().try_to_string().map(|t| t.into_owned());
            out.push((id.to_owned(), text.unwrap_or_default()));
        }
    }
    out.sort();
    out
}

/// One robot in the fleet view.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetEntry {
    /// The robot id.
    pub id: String,
    /// Its newest status (JSON as the gateway publishes it), if any arrived.
    pub status: Option<Value>,
    /// How old that status is, ms.
    pub last_seen_ms: Option<f64>,
}

impl FleetEntry {
    /// Whether the status stopped arriving (or never did).
    pub fn stale(&self) -> bool {
        self.last_seen_ms
            .is_none_or(|ms| ms > STALE_AFTER.as_secs_f64() * 1e3)
    }

    /// The state shown: the daemon's, or `stale`.
    pub fn state(&self) -> String {
        match &self.status {
            Some(s) if !self.stale() => s["state"].as_str().unwrap_or("unknown").to_owned(),
            _ => "stale".to_owned(),
        }
    }

    /// The entry as `fleet --json` prints it.
    pub fn json(&self) -> Value {
        let s = self.status.as_ref();
        let field = |k: &str| s.map_or(Value::Null, |s| s[k].clone());
        serde_json::json!({
            "id": self.id,
            "state": self.state(),
            "fault": field("fault"),
            "uptime_s": field("uptime_s"),
            "deadline_misses": field("deadline_misses"),
            "last_seen_ms": self.last_seen_ms.map(|ms| ms.round()),
        })
    }
}

/// `{"robots":[…]}` for `fleet --json`.
pub fn fleet_json(entries: &[FleetEntry]) -> Value {
    serde_json::json!({ "robots": entries.iter().map(FleetEntry::json).collect::<Vec<_>>() })
}

/// The table `fleet` prints.
pub fn fleet_text(entries: &[FleetEntry]) -> String {
    let mut out = format!(
        "{:<24} {:<18} {:<18} {:>10} {:>8} {:>12}\n",
        "robot", "state", "fault", "uptime s", "misses", "last seen ms"
    );
    for e in entries {
        let j = e.json();
        let text = |k: &str| match &j[k] {
            Value::Null => "-".to_owned(),
            Value::String(s) => s.clone(),
            Value::Number(n) => n
                .as_f64()
                .map_or_else(|| n.to_string(), |f| format!("{f:.0}")),
            other => other.to_string(),
        };
        out += &format!(
            "{:<24} {:<18} {:<18} {:>10} {:>8} {:>12}\n",
            e.id,
            text("state"),
            j["fault"].as_str().unwrap_or("none"),
            text("uptime_s"),
            text("deadline_misses"),
            text("last_seen_ms")
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_silent_robot_is_stale() {
        let status = serde_json::json!({"state": "holding", "fault": null, "uptime_s": 3.0,
                                        "deadline_misses": 0});
        let mut e = FleetEntry {
            id: "a".into(),
            status: Some(status),
            last_seen_ms: Some(120.0),
        };
        assert_eq!(e.state(), "holding");
        e.last_seen_ms = Some(1500.0);
        assert_eq!(e.state(), "stale");
        e.last_seen_ms = None;
        assert_eq!(fleet_json(&[e.clone()])["robots"][0]["state"], "stale");
        assert!(fleet_text(&[e]).lines().nth(1).unwrap().starts_with("a "));
    }
}
