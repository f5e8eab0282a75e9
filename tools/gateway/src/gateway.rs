//! The gateway's two loops: the publisher (iceoryx2 status and arm state in, Zenoh `status`,
//! `arm_state`, `stats` out) and the command server (Zenoh queries in, iceoryx2 requests out).
//! Each has its own iceoryx2 node, because a node belongs to the thread that made it.

use std::fmt;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crate::config::GatewayMode;
use lfd_ipc::{ArmState, ControlCommand, DaemonStatus};
use serde_json::Value;
use zenoh::Wait;

use crate::net::{Auth, Credentials, NetError, zenoh_err};
use crate::status::{stats_json, status_json};
use crate::wire::{self, Command, Refusal, WireArmState, WireControlReply, WireGoalReply};
use lfd_ipc::local::{Connection, LocalError};

/// Period of the `status` publication (10 Hz, lfdd's own status rate).
pub const STATUS_PERIOD: Duration = Duration::from_millis(100);
/// Period of the `stats` publication.
pub const STATS_PERIOD: Duration = Duration::from_secs(1);
/// How often the publisher looks at the iceoryx2 topics (the arm state rate's ceiling).
const POLL: Duration = Duration::from_millis(2);
/// A status older than this is not answered as current (the daemon stopped publishing).
pub const STATUS_FRESH: Duration = Duration::from_secs(1);

/// What one gateway serves.
#[derive(Debug, Clone)]
pub struct GatewayOptions {
    /// `lfd/<robot_id>/…`.
    pub robot_id: String,
    /// The local stack's iceoryx2 prefix.
    pub prefix: String,
    /// Zenoh peer or client.
    pub mode: GatewayMode,
    /// Endpoints to listen on.
    pub listen: Vec<String>,
    /// Endpoints to connect to.
    pub connect: Vec<String>,
    /// Downsampled `arm_state` rate, Hz.
    pub arm_state_hz: f64,
    /// Refuse every command.
    pub read_only: bool,
    /// Who may connect and who may command.
    pub security: Security,
}

/// The gateway's side of Zenoh's user/password authentication.
#[derive(Debug, Clone, Default)]
pub struct Security {
    /// The dictionary every session must authenticate against; `None`: no authentication,
    /// and every command is refused.
    pub users_file: Option<std::path::PathBuf>,
    /// The dictionary's users.
    pub users: Vec<String>,
    /// The users that may command; the others only read (Zenoh's access control).
    pub command_users: Vec<String>,
    /// This gateway's own user and password towards a router it connects to.
    pub own: Option<Credentials>,
}

impl Security {
    /// The dictionary's users that may only read.
    pub fn readers(&self) -> Vec<String> {
        self.users
            .iter()
            .filter(|u| !self.command_users.contains(u))
            .cloned()
            .collect()
    }

    fn auth(&self, robot_id: &str) -> Auth {
        let readers = self.readers();
        Auth {
            dictionary_file: self.users_file.clone(),
            credentials: self.own.clone(),
            access_control: (self.users_file.is_some() && !readers.is_empty())
                .then(|| crate::net::readers_acl(robot_id, &readers)),
        }
    }
}

/// Why the gateway stopped with an error.
#[derive(Debug)]
pub enum GatewayError {
    /// Zenoh failed.
    Net(NetError),
    /// iceoryx2 failed.
    Local(LocalError),
    /// A gateway thread could not start or panicked.
    Thread(String),
}

impl fmt::Display for GatewayError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            GatewayError::Net(e) => write!(f, "{e}"),
            GatewayError::Local(e) => write!(f, "{e}"),
            GatewayError::Thread(e) => write!(f, "gateway thread: {e}"),
        }
    }
}

impl std::error::Error for GatewayError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            GatewayError::Net(e) => Some(e),
            GatewayError::Local(e) => Some(e),
            GatewayError::Thread(_) => None,
        }
    }
}

impl From<NetError> for GatewayError {
    fn from(e: NetError) -> Self {
        GatewayError::Net(e)
    }
}

impl From<LocalError> for GatewayError {
    fn from(e: LocalError) -> Self {
        GatewayError::Local(e)
    }
}

/// What the gateway did, counted (published in `stats`, printed at exit).
#[derive(Debug, Default)]
pub struct Counters {
    /// `status` samples published.
    pub status_published: AtomicU64,
    /// `arm_state` samples published.
    pub arm_state_published: AtomicU64,
    /// Commands forwarded to the stack (whatever it answered).
    pub commands_forwarded: AtomicU64,
    /// Queries refused by the gateway itself (authentication, read-only, bad payload).
    pub queries_refused: AtomicU64,
}

impl Counters {
    fn json(&self) -> Value {
        let g = |c: &AtomicU64| c.load(Ordering::Relaxed);
        serde_json::json!({
            "status_published": g(&self.status_published),
            "arm_state_published": g(&self.arm_state_published),
            "commands_forwarded": g(&self.commands_forwarded),
            "queries_refused": g(&self.queries_refused),
        })
    }
}

/// When to stop: the caller's signal, or the other loop's failure (each loop ends both).
#[derive(Clone)]
struct Stop {
    signal: fn() -> bool,
    failed: Arc<std::sync::atomic::AtomicBool>,
}

impl Stop {
    fn now(&self) -> bool {
        (self.signal)() || self.failed.load(Ordering::Relaxed)
    }

    /// Passes `r` on, telling the other loop to stop if it is an error.
    fn unless_ok<T, E>(&self, r: Result<T, E>) -> Result<T, E> {
        if r.is_err() {
            self.failed.store(true, Ordering::Relaxed);
        }
        r
    }
}

/// The newest daemon status, as JSON, and when it arrived.
type Latest = Arc<Mutex<Option<(Value, Instant)>>>;

/// What both loops share.
#[derive(Clone)]
struct Shared {
    session: zenoh::Session,
    opts: GatewayOptions,
    counters: Arc<Counters>,
    latest: Latest,
    stop: Stop,
}

/// The status JSON a gateway publishes and answers: `lfdctl status --json`'s object plus the
/// robot's id and prefix and the status's age at the gateway.
fn robot_status(latest: &(Value, Instant), opts: &GatewayOptions) -> Value {
    let mut v = latest.0.clone();
    if let Some(o) = v.as_object_mut() {
        o.insert("robot_id".into(), opts.robot_id.clone().into());
        o.insert("prefix".into(), opts.prefix.clone().into());
        o.insert(
            "age_ms".into(),
            (latest.1.elapsed().as_secs_f64() * 1e3).into(),
        );
    }
    v
}

/// Runs the gateway until `stop()` returns true; returns its counters.
pub fn run(opts: GatewayOptions, stop: fn() -> bool) -> Result<Arc<Counters>, GatewayError> {
    let auth = opts.security.auth(&opts.robot_id);
    let config = crate::net::zenoh_config(opts.mode, &opts.listen, &opts.connect, &auth)?;
    let session = crate::net::open(config)?;
    let shared = Shared {
        session,
        opts,
        counters: Arc::new(Counters::default()),
        latest: Arc::new(Mutex::new(None)),
        stop: Stop {
            signal: stop,
            failed: Arc::default(),
        },
    };
    // The queryables before the token (declared by the publisher): a caller that sees the
    // robot can query it. One per key, so access control can hide the command keys from
    // readers while they still see status and stats; all feed one queue.
    let (tx, queries) = std::sync::mpsc::channel::<zenoh::query::Query>();
    let mut queryables = Vec::new();
    for leaf in ["status", "stats"].iter().chain(wire::COMMANDS.iter()) {
        let tx = tx.clone();
        let key = wire::key(&shared.opts.robot_id, leaf);
        queryables.push(
            shared
                .session
                .declare_queryable(&key)
                .callback(move |q| {
                    // The receiver goes only when the server stops; the query is then moot.
                    let _ = tx.send(q);
                })
                .wait()
                .map_err(zenoh_err(format!("declaring the queryable {key}")))?,
        );
    }
    drop(tx);
    let server = {
        let shared = shared.clone();
        std::thread::Builder::new()
            .name("gateway-commands".into())
            .spawn(move || shared.stop.unless_ok(serve_commands(&shared, &queries)))
            .map_err(|e| GatewayError::Thread(e.to_string()))?
    };
    let published = shared.stop.unless_ok(publish(&shared));
    let served = server
        .join()
        .map_err(|_| GatewayError::Thread("the command server panicked".into()))?;
    drop(queryables);
    let closed = shared
        .session
        .close()
        .wait()
        .map_err(zenoh_err("closing the Zenoh session"));
    published?;
    served?;
    closed?;
    Ok(shared.counters)
}

fn publish(shared: &Shared) -> Result<(), GatewayError> {
    let Shared {
        session,
        opts,
        counters,
        latest,
        stop,
    } = shared;
    let id = &opts.robot_id;
    let declare = |leaf: &str| {
        session
            .declare_publisher(wire::key(id, leaf))
            .wait()
            .map_err(zenoh_err(format!("declaring {}", wire::key(id, leaf))))
    };
    let status_pub = declare("status")?;
    let arm_pub = declare("arm_state")?;
    let stats_pub = declare("stats")?;
    let _token = session
        .liveliness()
        .declare_token(wire::robot_key(id))
        .wait()
        .map_err(zenoh_err("declaring the liveliness token"))?;

    let conn = Connection::open_as("lfd-gateway", &opts.prefix, "pub")?;
    let status_sub = conn.subscriber::<DaemonStatus>()?;
    let arm_sub = conn.subscriber::<ArmState>()?;
    let arm_period = Duration::from_secs_f64(1.0 / opts.arm_state_hz);
    let (mut last_status, mut last_arm, mut last_stats) = (None::<Instant>, None::<Instant>, None);
    let mut last_seq = None;
    let due = |last: Option<Instant>, period: Duration| last.is_none_or(|t| t.elapsed() >= period);
    let put = |p: &zenoh::pubsub::Publisher<'_>, v: String| {
        // A failed put is the network's problem, not the robot's: count on, try next period.
        if let Err(e) = p.put(v).wait() {
            eprintln!("lfd-gateway: publishing {}: {e}", p.key_expr());
        }
    };
    while !stop.now() {
        // Only a status lfdd published since the last one is news; an old one would make a
        // dead daemon look alive (the fleet view marks a robot stale when they stop).
        if let Some(s) = status_sub
            .receive_latest()
            .map_err(|source| LocalError::Ipc {
                what: "receiving the daemon status",
                source,
            })?
            && last_seq != Some(s.seq)
        {
            last_seq = Some(s.seq);
            *latest.lock().unwrap_or_else(|p| p.into_inner()) =
                Some((status_json(&s), Instant::now()));
        }
        let fresh = || {
            latest
                .lock()
                .unwrap_or_else(|p| p.into_inner())
                .clone()
                .filter(|(_, at)| at.elapsed() < STATUS_FRESH)
        };
        if (due(last_status, STATUS_PERIOD) || due(last_stats, STATS_PERIOD))
            && let Some(l) = &fresh()
        {
            if due(last_status, STATUS_PERIOD) {
                put(&status_pub, robot_status(l, opts).to_string());
                counters.status_published.fetch_add(1, Ordering::Relaxed);
                last_status = Some(Instant::now());
            }
            if due(last_stats, STATS_PERIOD) {
                let mut v = stats_json(&l.0);
                v["robot_id"] = id.clone().into();
                v["gateway"] = counters.json();
                put(&stats_pub, v.to_string());
                last_stats = Some(Instant::now());
            }
        }
        if due(last_arm, arm_period)
            && let Some(a) = arm_sub.receive_latest().map_err(|source| LocalError::Ipc {
                what: "receiving the arm state",
                source,
            })?
        {
            let v = serde_json::to_string(&WireArmState::from(&a)).unwrap_or_default();
            put(&arm_pub, v);
            counters.arm_state_published.fetch_add(1, Ordering::Relaxed);
            last_arm = Some(Instant::now());
        }
        std::thread::sleep(POLL);
    }
    Ok(())
}

fn serve_commands(
    shared: &Shared,
    queries: &std::sync::mpsc::Receiver<zenoh::query::Query>,
) -> Result<(), GatewayError> {
    let Shared {
        opts,
        counters,
        latest,
        stop,
        ..
    } = shared;
    let conn = Connection::open_as("lfd-gateway", &opts.prefix, "cmd")?;
    while !stop.now() {
        let query = match queries.recv_timeout(Duration::from_millis(100)) {
            Ok(q) => q,
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => continue,
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => {
                return Err(GatewayError::Thread("the queryables' queue closed".into()));
            }
        };
        let key = query.key_expr().as_str().to_owned();
        let payload = query
            .payload()
            .map(|p| p.try_to_string().map(|s| s.into_owned()));
        let answer = answer(&key, payload, opts, &conn, latest, counters);
        let sent = match answer {
            Ok((leaf, v)) => query
                .reply(wire::key(&opts.robot_id, &leaf), v.to_string())
                .wait(),
            Err(refusal) => {
                counters.queries_refused.fetch_add(1, Ordering::Relaxed);
                let json = serde_json::to_string(&refusal).unwrap_or_default();
                query.reply_err(json).wait()
            }
        };
        // The caller may have gone (timed out, crashed): nothing to do but go on.
        if let Err(e) = sent {
            eprintln!("lfd-gateway: answering {key}: {e}");
        }
    }
    Ok(())
}

fn refuse(code: &str, reason: impl Into<String>) -> Refusal {
    Refusal {
        code: code.to_owned(),
        reason: reason.into(),
    }
}

/// The answer to one query on `key`: the leaf and its JSON, or why the gateway refuses.
fn answer(
    key: &str,
    payload: Option<Result<String, std::str::Utf8Error>>,
    opts: &GatewayOptions,
    conn: &Connection,
    latest: &Latest,
    counters: &Counters,
) -> Result<(String, Value), Refusal> {
    let leaf = key.rsplit('/').next().unwrap_or_default().to_owned();
    if leaf == "status" || leaf == "stats" {
        let v = answer_status(&leaf, opts, latest, counters)?;
        return Ok((leaf, v));
    }
    let command = parse_command(key, &leaf, payload, &opts.robot_id)?;
    check_commands_allowed(&leaf, opts)?;
    let v = forward(&leaf, command, conn, counters)?;
    Ok((leaf, v))
}

/// The robot's latest status (`status`), or its statistics with the gateway's counters
/// (`stats`).
fn answer_status(
    leaf: &str,
    opts: &GatewayOptions,
    latest: &Latest,
    counters: &Counters,
) -> Result<Value, Refusal> {
    let l = latest.lock().unwrap_or_else(|p| p.into_inner()).clone();
    let Some(l) = l else {
        return Err(refuse(
            "no-status",
            format!("no lfdd status on prefix '{}' yet", opts.prefix),
        ));
    };
    let v = robot_status(&l, opts);
    if leaf == "status" {
        return Ok(v);
    }
    let mut s = stats_json(&v);
    s["gateway"] = counters.json();
    Ok(s)
}

/// The command a query on `key` carries: a known command leaf, on this one robot (`id`),
/// with a payload that parses.
fn parse_command(
    key: &str,
    leaf: &str,
    payload: Option<Result<String, std::str::Utf8Error>>,
    id: &str,
) -> Result<Command, Refusal> {
    if !wire::COMMANDS.contains(&leaf) {
        return Err(refuse(
            "unknown-key",
            format!("{key}: this gateway answers status, stats, goal, obstacle, reset and stop"),
        ));
    }
    // A wildcard (`lfd/*/stop`) would command every robot at once: commands name one.
    if key != wire::key(id, leaf) {
        return Err(refuse(
            "bad-request",
            format!(
                "{key}: a command must name one robot exactly ({})",
                wire::key(id, leaf)
            ),
        ));
    }
    match payload {
        None => Ok(Command::default()),
        Some(Ok(text)) => serde_json::from_str(&text).map_err(|e| {
            refuse(
                "bad-request",
                format!("{leaf}: payload is not a command: {e}"),
            )
        }),
        Some(Err(e)) => Err(refuse(
            "bad-request",
            format!("{leaf}: payload is not UTF-8: {e}"),
        )),
    }
}

/// Refuses commands on a read-only robot, and on one without authentication.
fn check_commands_allowed(leaf: &str, opts: &GatewayOptions) -> Result<(), Refusal> {
    let id = &opts.robot_id;
    if opts.read_only {
        return Err(refuse(
            "read-only",
            format!(
                "robot {id} is read-only ([gateway.security] read_only = true): {leaf} refused, nothing changed"
            ),
        ));
    }
    // Zenoh authenticated the session against the dictionary, and its access control never
    // shows a reader the command queryables: a command that gets here is a command user's.
    if opts.security.users_file.is_none() {
        return Err(refuse(
            "unauthenticated",
            format!(
                "robot {id} has no Zenoh user/password authentication configured ([gateway.security] users_file): {leaf} refused, nothing changed"
            ),
        ));
    }
    Ok(())
}

/// Forwards `command` to the local stack over the same request path a local `lfdctl` takes;
/// the reply as JSON.
fn forward(
    leaf: &str,
    command: Command,
    conn: &Connection,
    counters: &Counters,
) -> Result<Value, Refusal> {
    let local = |e: LocalError| refuse("local-error", e.to_string());
    let v = match leaf {
        "goal" | "obstacle" => {
            let Some(r) = command.request else {
                return Err(refuse(
                    "bad-request",
                    format!("{leaf}: the payload has no request"),
                ));
            };
            counters.commands_forwarded.fetch_add(1, Ordering::Relaxed);
            let reply = conn.goal(leaf, &r.to_request()).map_err(local)?;
            serde_json::to_value(WireGoalReply::from(&reply))
        }
        _ => {
            let cmd = if leaf == "reset" {
                ControlCommand::Reset
            } else {
                ControlCommand::Stop
            };
            counters.commands_forwarded.fetch_add(1, Ordering::Relaxed);
            let reply = conn.control(cmd).map_err(local)?;
            serde_json::to_value(WireControlReply::from(&reply))
        }
    };
    Ok(v.unwrap_or_default())
}
