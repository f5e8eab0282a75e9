//! lfdd: the hard 1 kHz CMAC-BLF torque loop over iceoryx2.
//!
//! Thin: parse flags, load and validate the configuration (exit 2 naming the key), reduce it
//! to the loop's plain parameters, start the loop thread, and supervise it until SIGTERM,
//! SIGINT or `lfdctl stop`, after which the final statistics are on disk.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

use anyhow::Context;
use clap::Parser;
use lfd_config::Config;
use lfd_daemon::rt_loop::{self, LoopChannels, LoopConfig, LoopShared};
use lfd_daemon::supervisor::{self, SupervisorChannels, SupervisorConfig};
use lfd_ipc::ServiceNames;
use lfd_loop::replay::LogHeader;
use lfd_loop::{CoreParams, LoopCore};
use lfd_rt::notify::Notifier;

/// Command-line flags.
#[derive(Parser, Debug)]
#[command(
    name = "lfdd",
    version,
    about = "The lfd hard real-time CMAC-BLF torque loop"
)]
struct Cli {
    /// TOML configuration file (embedded defaults when absent).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// iceoryx2 service-name prefix (default `lfd`, or $LFD_PREFIX).
    #[arg(long, value_name = "NAME")]
    prefix: Option<String>,
}

/// Capacity of the replay channel, entries.
const REPLAY_CHANNEL_ENTRIES: usize = 2048;

fn core_params(config: &Config) -> anyhow::Result<CoreParams> {
    let model = config.robot.load_model(&config.source)?;
    Ok(config.core_params(&model)?)
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    let config = match Config::load(cli.config.as_deref()) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("lfdd: {e}");
            return Ok(ExitCode::from(2));
        }
    };
    let prefix = match lfd_ipc::resolve_prefix(cli.prefix.as_deref()) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("lfdd: --prefix: {e}");
            return Ok(ExitCode::from(2));
        }
    };
    let params = match core_params(&config) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("lfdd: {e:#}");
            return Ok(ExitCode::from(2));
        }
    };
    let names = ServiceNames::new(&prefix).context("service names")?;
    lfd_rt::signals::install_stop_handler().context("installing SIGTERM/SIGINT handlers")?;
    let notifier = Notifier::from_env().context("NOTIFY_SOCKET")?;
    let state_dir = config.daemon.state_dir_for(&prefix);

    let core = LoopCore::new(params).map_err(|e| anyhow::anyhow!("controller: {e}"))?;
    let (records_tx, records_rx) = crossbeam_channel::bounded(16_384);
    let (snap_req_tx, snap_req_rx) = crossbeam_channel::bounded(2);
    let (snap_tx, snap_rx) = crossbeam_channel::bounded(2);
    let (req_tx, req_rx) = crossbeam_channel::bounded(rt_loop::REQUESTS_PER_TICK_MAX);
    let (reply_tx, reply_rx) = crossbeam_channel::bounded(rt_loop::REQUESTS_PER_TICK_MAX);
    // About two inputs per tick in steady state: 1 s of room before a stalled supervisor
    // (it drains every 2 ms) makes the loop drop entries, in a ring small enough (0.6 MB)
    // to stay in the cache the loop thread uses.
    let recording = config.daemon.replay_log_max_bytes > 0;
    let (replay_tx, replay_rx) = if recording {
        let (tx, rx) = crossbeam_channel::bounded(REPLAY_CHANNEL_ENTRIES);
        (Some(tx), Some(rx))
    } else {
        (None, None)
    };
    let replay_header = recording.then(|| {
        (
            LogHeader {
                writer: format!("lfdd {} prefix {prefix}", env!("CARGO_PKG_VERSION")),
                params,
            },
            config.daemon.replay_log_max_bytes,
            config.daemon.replay_logs_kept,
        )
    });
    let (armed_tx, armed_rx) = crossbeam_channel::bounded(1);
    let shared = Arc::new(LoopShared::default());
    let loop_cfg = LoopConfig {
        names: names.clone(),
        node_name: format!("lfdd-loop-{}", std::process::id()),
        period_ns: config.timing.period_ns,
        wait: config.daemon.wait,
        plant_wait_ns: config.daemon.plant_wait_ns,
        realtime: config.daemon.realtime,
        stall_after_ticks: std::env::var("LFDD_FAULT_STALL_AFTER_TICKS")
            .ok()
            .and_then(|v| v.parse().ok()),
    };
    let loop_shared = shared.clone();
    let loop_thread = std::thread::Builder::new()
        .name("lfdd-loop".into())
        .spawn(move || {
            rt_loop::run(
                loop_cfg,
                core,
                loop_shared,
                LoopChannels {
                    records: records_tx,
                    snapshot_requests: snap_req_rx,
                    snapshots: snap_tx,
                    requests: req_rx,
                    replies: reply_tx,
                    replay: replay_tx,
                },
                armed_tx,
            )
        })
        .context("spawning the loop thread")?;
    match armed_rx.recv_timeout(Duration::from_secs(10)) {
        Ok(Ok(armed)) => {
            for w in &armed.setup.warnings {
                eprintln!("lfdd: warning: {w}");
            }
            eprintln!(
                "lfdd: armed on prefix '{prefix}' at {} Hz ({} wait; {}); state dir {}",
                config.timing.rate_hz,
                config.daemon.wait.name(),
                armed.setup.summary(),
                state_dir.display()
            );
            if armed.cleaned_dead_nodes > 0 {
                eprintln!(
                    "lfdd: removed the stale resources of {} dead node(s)",
                    armed.cleaned_dead_nodes
                );
            }
        }
        Ok(Err(e)) => {
            eprintln!("lfdd: {e}");
            let _ = loop_thread.join();
            return Ok(ExitCode::from(3));
        }
        Err(_) => anyhow::bail!("the loop thread did not arm within 10 s"),
    }
    let _ = notifier.notify("READY=1\nSTATUS=armed, waiting for plant");
    let report = supervisor::run(
        SupervisorConfig {
            names,
            node_name: format!("lfdd-supervisor-{}", std::process::id()),
            status_rate_hz: config.daemon.status_rate_hz,
            state_dir,
            telemetry_every_ticks: config.daemon.telemetry_every_ticks,
            replay: replay_header,
        },
        shared,
        SupervisorChannels {
            records: records_rx,
            snapshot_requests: snap_req_tx,
            snapshots: snap_rx,
            requests: req_tx,
            replies: reply_rx,
            replay: replay_rx,
        },
        loop_thread,
        &notifier,
    )
    .context("supervisor")?;
    for e in &report.write_errors {
        eprintln!("lfdd: warning: {e}");
    }
    let c = &report.stats.counters;
    eprintln!(
        "lfdd: stopped after {} ticks, {} deadline misses, {} overruns; statistics in {}",
        c.ticks,
        c.deadline_misses,
        c.overruns,
        report.state_dir.display()
    );
    Ok(ExitCode::SUCCESS)
}

fn main() -> ExitCode {
    // iceoryx2 reports missing optional config files as warnings; only errors matter here.
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    let cli = Cli::parse();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("lfdd: {e:#}");
            ExitCode::FAILURE
        }
    }
}
