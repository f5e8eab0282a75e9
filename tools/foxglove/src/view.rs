//! `lfd-foxglove view`: the recorder's channels served live over the Foxglove WebSocket
//! protocol until SIGTERM/SIGINT, so Foxglove connects with `ws://HOST:PORT`.
//!
//! One set of [`Channels`] on one context, its sink a WebSocket server in place of the MCAP
//! writer: what a viewer sees is what a recording holds. The server runs on the SDK's own
//! tokio runtime (threads of this process only); the main thread drains the stack's topics
//! as the recorder does. A slow viewer loses its oldest queued messages (the SDK's backlog),
//! never the stack's samples: lfdd's publish overwrites what this process has not read.

use std::net::{IpAddr, Ipv4Addr, SocketAddr, TcpListener};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use anyhow::Context as _;
use foxglove::websocket::{ChannelView, Client, ServerListener};
use foxglove::{Context, WebSocketServer};

use crate::arm::RecordedArm;
use crate::channels::{Channels, Converter, LATCHED_TOPICS};
use crate::front;
use crate::source::Source;

/// `lfd-foxglove view`.
#[derive(clap::Args, Debug)]
pub struct ViewArgs {
    /// TCP port to listen on (0: any free port; the one taken is printed).
    #[arg(long, value_name = "PORT", default_value_t = 8765)]
    pub port: u16,
    /// IP address to listen on: loopback unless told otherwise (0.0.0.0 or :: for every
    /// interface; the protocol has no authentication, so only on a trusted network).
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1")]
    pub bind: IpAddr,
    /// Send joint states, link transforms and the loop's time series every this many ticks
    /// (the default 10 is 100 Hz at lfdd's 1 kHz: smoother than a screen refreshes).
    #[arg(long, value_name = "K", default_value_t = 10, value_parser = clap::value_parser!(u64).range(1..=1000))]
    pub every_ticks: u64,
}

/// How often the topics are drained (the telemetry buffer holds 256 ms).
const POLL_PERIOD: Duration = Duration::from_millis(2);

/// Raises a flag when a viewer subscribes to a latched topic; the main thread then sends
/// that topic's last message again (the callback must not block, so it does not log).
struct LatchOnSubscribe {
    pending: Arc<AtomicBool>,
}

impl ServerListener for LatchOnSubscribe {
    fn on_subscribe(&self, _client: Client, channel: ChannelView) {
        if LATCHED_TOPICS.contains(&channel.topic()) {
            self.pending.store(true, Ordering::Release);
        }
    }
}

/// Why the viewers' address could not be taken, naming the flags and values that chose it.
fn bind_error(io: std::io::Error, args: &ViewArgs) -> anyhow::Error {
    let hint = match io.kind() {
        std::io::ErrorKind::AddrInUse => {
            "; another process listens there: choose another --port (0: any free one)"
        }
        std::io::ErrorKind::AddrNotAvailable => {
            "; no interface of this host has that address: choose another --bind"
        }
        std::io::ErrorKind::PermissionDenied => {
            "; ports below 1024 need privileges: choose another --port"
        }
        _ => "",
    };
    anyhow::anyhow!(
        "cannot listen on --bind {} --port {}: {io}{hint}",
        args.bind,
        args.port
    )
}

/// The SDK's server, on a loopback port of its own behind the front.
fn start_server(
    ctx: &Arc<Context>,
    prefix: &str,
    latched: &Arc<AtomicBool>,
) -> anyhow::Result<foxglove::WebSocketServerHandle> {
    WebSocketServer::new()
        .name(format!("lfd {prefix}"))
        .bind(Ipv4Addr::LOCALHOST.to_string(), 0)
        .context(ctx)
        .listener(Arc::new(LatchOnSubscribe {
            pending: latched.clone(),
        }))
        .start_blocking()
        .context("starting the WebSocket server on loopback")
}

/// Serves `prefix` with the arm of `config` until SIGTERM/SIGINT; returns once the server
/// has shut down.
pub fn run(args: &ViewArgs, config: &lfd_config::Config, prefix: &str) -> anyhow::Result<()> {
    lfd_rt::signals::install_stop_handler().context("signal handlers")?;
    // Default niceness, like the recorder: at nice 19 a busy host starves it (measured in
    // BENCHMARKS.md).
    let arm = RecordedArm::load(config)?;
    let ctx = Context::new();
    let channels = Channels::new(&ctx)?;
    let latched = Arc::new(AtomicBool::new(false));
    // Viewers connect to the front, which also admits the protocol's older name (front.rs).
    let listener = TcpListener::bind((args.bind, args.port)).map_err(|e| bind_error(e, args))?;
    let addr = listener.local_addr().context("the viewers' address")?;
    let server = start_server(&ctx, prefix, &latched)?;
    let sdk = SocketAddr::from((Ipv4Addr::LOCALHOST, server.port()));
    front::spawn(listener, sdk).context("starting the viewers' front thread")?;
    eprintln!("lfd-foxglove: the SDK's server on ws://{sdk}, behind the front");
    let mut conv = Converter::new(arm, channels, args.every_ticks);
    let served = serve(&mut conv, prefix, addr, &latched);
    // Close every connection (viewers see the close frame) before reporting.
    server.stop().wait_blocking();
    let c = conv.counts();
    eprintln!(
        "lfd-foxglove: server on ws://{addr} stopped; {} telemetry samples received, {} sent, {} lost",
        c.samples, c.logged, c.lost
    );
    served
}

fn serve(
    conv: &mut Converter,
    prefix: &str,
    addr: SocketAddr,
    latched: &AtomicBool,
) -> anyhow::Result<()> {
    let source = Source::open(prefix)?;
    eprintln!(
        "lfd-foxglove: serving '{prefix}' live at ws://{addr} (Foxglove: Open connection → \
         Foxglove WebSocket)"
    );
    loop {
        if let Some(sig) = lfd_rt::signals::stop_requested() {
            eprintln!("lfd-foxglove: signal {sig}: stopping the server");
            return Ok(());
        }
        source.poll(conv)?;
        if latched.swap(false, Ordering::AcqRel) {
            conv.republish_latched();
        }
        std::thread::sleep(POLL_PERIOD);
    }
}
