//! lfdd: the hard 1 kHz CMAC-BLF torque loop over iceoryx2.
//!
//! Thin: parse flags, load and validate the configuration (exit 2 naming the key), reduce it
//! to the loop's plain parameters, start the loop thread, and supervise it until SIGTERM,
//! SIGINT or `lfdctl stop`, after which the final statistics are on disk.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Duration;

use anyhow::Context;
use clap::Parser;
use lfd_config::Config;
use lfd_daemon::rt_loop::{self, Armed, LoopChannels, LoopConfig, LoopError, LoopShared};
use lfd_daemon::supervisor::{self, SupervisorChannels, SupervisorConfig};
use lfd_daemon::telemetry::LoopStats;
use lfd_ipc::{ArmIdentity, ServiceNames};
use lfd_loop::replay::LogHeader;
use lfd_loop::{CoreParams, LoopCore};
use lfd_loop::{CoreSection, DaemonConfig, DaemonSection};
use lfd_model::RobotSection;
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
    /// Robot preset: baxter-left, baxter-right, panda, ur5 (overrides the file's [robot]
    /// preset).
    #[arg(long, value_name = "NAME")]
    robot: Option<String>,
    /// iceoryx2 service-name prefix (default `lfd`, or $LFD_PREFIX).
    #[arg(long, value_name = "NAME")]
    prefix: Option<String>,
}

/// Capacity of the replay channel, entries.
const REPLAY_CHANNEL_ENTRIES: usize = 2048;
/// Capacity of the tick-record channel: 16 s of ticks at 1 kHz before records are dropped.
const RECORD_CHANNEL_TICKS: usize = 16_384;
/// How long the loop thread may take to open its ports and arm.
const ARM_TIMEOUT: Duration = Duration::from_secs(10);

/// What the arm-independent start found: the validated configuration and the prefix.
struct Start {
    config: Config,
    /// `[daemon]`, validated before anything starts.
    daemon: DaemonConfig,
    prefix: String,
}

/// What the loop needs of the configuration, reduced before arming; a failure here is a
/// configuration error (exit 2).
struct ArmSetup<const N: usize> {
    params: CoreParams<N>,
    arm: ArmIdentity,
}

fn arm_setup<const N: usize>(config: &Config) -> anyhow::Result<ArmSetup<N>> {
    let model = config.robot.load_model::<N>(&config.source)?;
    let params = config.core_params(&model)?;
    let arm = ArmIdentity::new(&config.robot.joints).context("robot.joints")?;
    Ok(ArmSetup { params, arm })
}

/// Both ends of every channel between the loop thread and the supervisor.
struct Channels<const N: usize> {
    to_loop: LoopChannels<N>,
    to_supervisor: SupervisorChannels<N>,
}

fn channels<const N: usize>(recording: bool) -> Channels<N> {
    let (records_tx, records_rx) = crossbeam_channel::bounded(RECORD_CHANNEL_TICKS);
    let (snap_req_tx, snap_req_rx) = crossbeam_channel::bounded(2);
    let (snap_tx, snap_rx) = crossbeam_channel::bounded(2);
    let (req_tx, req_rx) = crossbeam_channel::bounded(rt_loop::REQUESTS_PER_TICK_MAX);
    let (reply_tx, reply_rx) = crossbeam_channel::bounded(rt_loop::REQUESTS_PER_TICK_MAX);
    // About two inputs per tick in steady state: 1 s of room before a stalled supervisor
    // (it drains every 2 ms) makes the loop drop entries, in a ring small enough (0.6 MB)
    // to stay in the cache the loop thread uses.
    let (replay_tx, replay_rx) = if recording {
        let (tx, rx) = crossbeam_channel::bounded(REPLAY_CHANNEL_ENTRIES);
        (Some(tx), Some(rx))
    } else {
        (None, None)
    };
    Channels {
        to_loop: LoopChannels {
            records: records_tx,
            snapshot_requests: snap_req_rx,
            snapshots: snap_tx,
            requests: req_rx,
            replies: reply_tx,
            replay: replay_tx,
        },
        to_supervisor: SupervisorChannels {
            records: records_rx,
            snapshot_requests: snap_req_tx,
            snapshots: snap_rx,
            requests: req_tx,
            replies: reply_rx,
            replay: replay_rx,
        },
    }
}

fn loop_config(start: &Start, names: &ServiceNames, arm: ArmIdentity) -> LoopConfig {
    let config = &start.config;
    LoopConfig {
        names: names.clone(),
        node_name: format!("lfdd-loop-{}", std::process::id()),
        arm,
        period_ns: config.timing.period_ns,
        wait: start.daemon.wait,
        warm_tick: start.daemon.warm_tick,
        plant_wait_ns: start.daemon.plant_wait_ns,
        realtime: start.daemon.realtime,
        stall_after_ticks: std::env::var("LFDD_FAULT_STALL_AFTER_TICKS")
            .ok()
            .and_then(|v| v.parse().ok()),
    }
}

fn supervisor_config<const N: usize>(
    start: &Start,
    names: ServiceNames,
    setup: &ArmSetup<N>,
) -> SupervisorConfig<N> {
    let prefix = &start.prefix;
    let replay = (start.daemon.replay_log_max_bytes > 0).then(|| {
        (
            LogHeader {
                writer: format!("lfdd {} prefix {prefix}", env!("CARGO_PKG_VERSION")),
                params: setup.params,
            },
            start.daemon.replay_log_max_bytes,
            start.daemon.replay_logs_kept,
        )
    });
    SupervisorConfig {
        names,
        node_name: format!("lfdd-supervisor-{}", std::process::id()),
        arm: setup.arm,
        status_rate_hz: start.daemon.status_rate_hz,
        state_dir: start.daemon.state_dir_for(prefix),
        telemetry_every_ticks: start.daemon.telemetry_every_ticks,
        replay,
    }
}

/// Logs the arming outcome; `Err(exit code)` when the loop could not arm.
fn report_armed(
    start: &Start,
    setup_joints: u32,
    state_dir: &std::path::Path,
    armed: Result<Armed, LoopError>,
) -> Result<(), ExitCode> {
    let armed = armed.map_err(|e| {
        eprintln!("lfdd: {e}");
        ExitCode::from(3)
    })?;
    for w in &armed.setup.warnings {
        eprintln!("lfdd: warning: {w}");
    }
    let config = &start.config;
    eprintln!(
        "lfdd: armed on prefix '{}' for {} ({setup_joints} joints) at {} Hz ({} wait; {}); \
         state dir {}",
        start.prefix,
        config
            .robot
            .preset
            .as_deref()
            .unwrap_or("the configured arm"),
        config.timing.rate_hz,
        start.daemon.wait.name(),
        armed.setup.summary(),
        state_dir.display()
    );
    if armed.cleaned_dead_nodes > 0 {
        eprintln!(
            "lfdd: removed the stale resources of {} dead node(s)",
            armed.cleaned_dead_nodes
        );
    }
    Ok(())
}

fn spawn_loop<const N: usize>(
    cfg: LoopConfig,
    core: LoopCore<N>,
    shared: Arc<LoopShared>,
    ch: LoopChannels<N>,
    armed_tx: crossbeam_channel::Sender<Result<Armed, LoopError>>,
) -> anyhow::Result<JoinHandle<Box<LoopStats>>> {
    std::thread::Builder::new()
        .name("lfdd-loop".into())
        .spawn(move || rt_loop::run(cfg, core, shared, ch, armed_tx))
        .context("spawning the loop thread")
}

fn print_final(report: &supervisor::FinalReport) {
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
}

/// Moves this (the supervisor's) thread off the loop's CPU: on a 2-CPU host it otherwise
/// wakes next to the loop hundreds of times a second, and with a non-preemptible kernel a
/// loop wake-up waits for the supervisor's system call to finish.
fn supervise_off(loop_cpu: usize) {
    match lfd_rt::setup::avoid_cpu(loop_cpu) {
        Ok(Some(cpus)) => {
            eprintln!("lfdd: supervisor on CPU(s) {cpus:?}, off the loop's CPU {loop_cpu}")
        }
        Ok(None) => eprintln!(
            "lfdd: warning: CPU {loop_cpu} is the only one allowed: the supervisor shares it with the loop"
        ),
        Err(e) => eprintln!(
            "lfdd: warning: could not move the supervisor off the loop's CPU {loop_cpu}: {e}"
        ),
    }
}

/// The daemon for an `N`-joint arm: arm the loop thread, then supervise it until stopped.
fn run_arm<const N: usize>(start: Start) -> anyhow::Result<ExitCode> {
    let setup = match arm_setup::<N>(&start.config) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("lfdd: {e:#}");
            return Ok(ExitCode::from(2));
        }
    };
    let names = ServiceNames::new(&start.prefix).context("service names")?;
    lfd_rt::signals::install_stop_handler().context("installing SIGTERM/SIGINT handlers")?;
    let notifier = Notifier::from_env().context("NOTIFY_SOCKET")?;
    let core = LoopCore::new(setup.params).map_err(|e| anyhow::anyhow!("controller: {e}"))?;
    let ch = channels::<N>(start.daemon.replay_log_max_bytes > 0);
    let (armed_tx, armed_rx) = crossbeam_channel::bounded(1);
    let shared = Arc::new(LoopShared::default());
    let loop_cfg = loop_config(&start, &names, setup.arm);
    let loop_thread = spawn_loop(loop_cfg, core, shared.clone(), ch.to_loop, armed_tx)?;
    let sup_cfg = supervisor_config(&start, names, &setup);
    let armed = armed_rx
        .recv_timeout(ARM_TIMEOUT)
        .map_err(|_| anyhow::anyhow!("the loop thread did not arm within {ARM_TIMEOUT:?}"))?;
    let loop_cpu = armed.as_ref().ok().and_then(|a| a.setup.pinned_cpu);
    if let Err(code) = report_armed(&start, setup.arm.joint_count, &sup_cfg.state_dir, armed) {
        let _ = loop_thread.join();
        return Ok(code);
    }
    if let Some(cpu) = loop_cpu {
        supervise_off(cpu);
    }
    let _ = notifier.notify("READY=1\nSTATUS=armed, waiting for plant");
    let report = supervisor::run(sup_cfg, shared, ch.to_supervisor, loop_thread, &notifier)
        .context("supervisor")?;
    print_final(&report);
    Ok(ExitCode::SUCCESS)
}

/// Loads the configuration and the prefix (exit 2 on either's error), then runs the daemon
/// for the configured arm's joint count.
fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    let config = match Config::load_for(cli.config.as_deref(), cli.robot.as_deref()) {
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
    let daemon = match config.daemon() {
        Ok(d) => d,
        Err(e) => {
            eprintln!("lfdd: {e}");
            return Ok(ExitCode::from(2));
        }
    };
    let joints = config.robot.joint_count();
    let start = Start {
        config,
        daemon,
        prefix,
    };
    lfd_config::for_joint_count!(
        joints,
        run_arm(start),
        anyhow::anyhow!("{joints} moving joints: lfdd runs arms of 1 to 7 joints")
    )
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
