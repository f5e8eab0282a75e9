//! lfd-plant: the arm simulator process (any configured arm), serving state and taking torque
//! commands over iceoryx2.
//!
//! `lfd-plant [--config FILE] [--robot NAME] [--prefix NAME] [--wait spin|hybrid|event]
//! [--free-running] [--substeps N] [--no-realtime]`.
//! Exit codes: 0 after SIGTERM/SIGINT (iceoryx2 resources released), 1 on an IPC failure
//! (e.g. another plant already serves the prefix), 2 on bad configuration or arguments.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::{Parser, ValueEnum};
use lfd_config::Config;
use lfd_ipc::{ArmIdentity, IpcService, ServiceNames};
use lfd_model::RobotSection;
use lfd_plant::{CommandWait, Coupling, PlantCore, PlantProcessSection, RunStats, ServeOptions};
use lfd_rt::clock::monotonic_ns;
use lfd_sim::Plant;
use lfd_sim::PlantSection;

/// Command-line flags (everything else comes from the config file).
#[derive(Parser, Debug)]
#[command(name = "lfd-plant", version, about = "The lfd arm simulator process")]
struct Cli {
    /// TOML configuration file (embedded defaults when absent).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Robot preset: baxter-left, baxter-right, panda, ur5 (overrides the file's
    /// `[robot] preset`).
    #[arg(long, value_name = "NAME")]
    robot: Option<String>,
    /// iceoryx2 service-name prefix (default `lfd`, or $LFD_PREFIX).
    #[arg(long, value_name = "NAME")]
    prefix: Option<String>,
    /// Override `[plant_process.wait]`: how the lockstep plant waits for commands.
    #[arg(long, value_enum)]
    wait: Option<WaitArg>,
    /// Spin window for `--wait hybrid`, µs (default: the config's `spin_window_us`).
    #[arg(long, value_name = "US")]
    spin_window_us: Option<u64>,
    /// Override `[timing] coupling`: run on the plant's own 1 kHz clock.
    #[arg(long)]
    free_running: bool,
    /// Skip mlockall / SCHED_FIFO / CPU pinning (tests, several plants on one machine).
    #[arg(long)]
    no_realtime: bool,
    /// Override the integrator's sub-steps per period (`PlantParams::substeps`, default 2).
    #[arg(long, value_name = "N")]
    substeps: Option<u32>,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum WaitArg {
    Spin,
    Hybrid,
    Event,
}

/// Everything needed to serve, built from flags and configuration (exit 2 on failure).
struct Setup<const N: usize> {
    names: ServiceNames,
    plant: Plant<N>,
    arm: ArmIdentity,
    coupling: Coupling,
    period_ns: u64,
    timeout_ns: u64,
    opts: ServeOptions,
    realtime: lfd_rt::RealtimeSetup,
}

/// Loads the configuration (the robot decides the joint count the rest is built for).
fn load_config(cli: &Cli) -> anyhow::Result<Config> {
    Ok(Config::load_for(
        cli.config.as_deref(),
        cli.robot.as_deref(),
    )?)
}

fn setup<const N: usize>(cli: &Cli, config: &Config) -> anyhow::Result<Setup<N>> {
    let prefix = lfd_ipc::resolve_prefix(cli.prefix.as_deref())?;
    let names = ServiceNames::new(&prefix)?;
    let nominal = config.robot.load_model::<N>(&config.source)?;
    let arm = ArmIdentity::new(&config.robot.joints)?;
    // Effort limits come from the model, whose `[robot]` overrides are already applied.
    let mut params = config.plant_params(&nominal)?;
    if let Some(n) = cli.substeps {
        params.substeps = n;
    }
    let plant =
        Plant::new(&nominal, &params).with_context(|| format!("{}: plant", config.source))?;
    let pp = config.plant_process()?;
    let mut wait = CommandWait::from_config(pp.wait);
    let config_window_ns = match pp.wait {
        lfd_rt::WaitStrategy::Hybrid { spin_window_ns } => spin_window_ns,
        _ => 100_000,
    };
    let window_ns = cli
        .spin_window_us
        .map_or(config_window_ns, |us| us.saturating_mul(1000));
    match cli.wait {
        Some(WaitArg::Spin) => wait = CommandWait::Spin,
        Some(WaitArg::Hybrid) => {
            wait = CommandWait::Hybrid {
                spin_window_ns: window_ns,
            }
        }
        Some(WaitArg::Event) => wait = CommandWait::Event,
        None => {
            if let CommandWait::Hybrid { .. } = wait {
                wait = CommandWait::Hybrid {
                    spin_window_ns: window_ns,
                };
            }
        }
    }
    let coupling = if cli.free_running {
        Coupling::FreeRunning
    } else {
        match config.timing.coupling {
            lfd_config::Coupling::Lockstep => Coupling::Lockstep,
            lfd_config::Coupling::FreeRunning => Coupling::FreeRunning,
        }
    };
    Ok(Setup {
        names,
        plant,
        arm,
        coupling,
        period_ns: config.timing.period_ns,
        timeout_ns: pp.command_timeout_ns,
        opts: ServeOptions {
            wait,
            ..ServeOptions::default()
        },
        realtime: if cli.no_realtime {
            lfd_rt::RealtimeSetup::NONE
        } else {
            pp.realtime
        },
    })
}

/// A SCHED_FIFO thread that spins all the time runs into the kernel's real-time throttling
/// (`kernel.sched_rt_runtime_us`, 950000 of 1000000 µs by default): it is stopped for the
/// remaining 50 ms of every second, which the daemon sees as a lost plant. Measured here:
/// ~470 of 10000 ticks without an answer with `--wait spin` under SCHED_FIFO.
fn spin_throttle_warning(wait: CommandWait, fifo_priority: Option<i32>) -> Option<String> {
    if wait != CommandWait::Spin || fifo_priority.is_none() {
        return None;
    }
    let runtime = std::fs::read_to_string("/proc/sys/kernel/sched_rt_runtime_us").ok()?;
    let runtime = runtime.trim();
    (runtime != "-1").then(|| {
        format!(
            "spinning under SCHED_FIFO with real-time throttling on (sched_rt_runtime_us = \
             {runtime}): the plant will stall ~50 ms every second; use --wait hybrid, or set \
             kernel.sched_rt_runtime_us = -1"
        )
    })
}

fn run<const N: usize>(s: Setup<N>) -> anyhow::Result<()> {
    lfd_rt::signals::install_stop_handler().context("installing the SIGTERM/SIGINT handler")?;
    let node = lfd_ipc::create_node::<IpcService>("lfd-plant")?;
    let cleaned = lfd_ipc::cleanup_dead_nodes(&node);
    let ports = lfd_plant::open_ports(&node, &s.names, s.opts.wait)?;
    let report = s.realtime.apply();
    for w in &report.warnings {
        eprintln!("lfd-plant: warning: {w}");
    }
    if let Some(w) = spin_throttle_warning(s.opts.wait, report.fifo_priority) {
        eprintln!("lfd-plant: warning: {w}");
    }
    let mut core = PlantCore::new(
        s.plant,
        s.arm,
        s.coupling,
        s.period_ns,
        s.timeout_ns,
        monotonic_ns(),
    );
    let mut stats = RunStats::default();
    eprintln!(
        "lfd-plant: serving '{}' ({N} joints, {}, {} µs period, wait {}, command timeout {} \
         ms, {} dead node(s) cleaned)",
        s.names.prefix(),
        s.coupling.name(),
        s.period_ns / 1000,
        s.opts.wait.name(),
        s.timeout_ns / 1_000_000,
        cleaned.cleaned
    );
    let stop = || lfd_rt::signals::stop_requested().is_some();
    let result = lfd_plant::serve(&mut core, &ports, &s.opts, &stop, &mut stats);
    let c = core.counters();
    let l = stats.latency_ns.summary();
    let sv = stats.service_ns.summary();
    eprintln!(
        "lfd-plant: stopped at tick {} after {} steps: {} commands accepted, {} rejected, {} \
         wrong version, {} timeouts, {} states published ({} heartbeats), {} overruns; {} p50 {} \
         p99 {} p99.9 {} max {} ns; command received → answer: p50 {} p99 {} max {} ns",
        core.tick(),
        c.steps,
        c.commands_accepted,
        c.commands_rejected,
        stats.wrong_version,
        c.timeouts,
        stats.published,
        stats.heartbeats,
        stats.overruns,
        match s.coupling {
            Coupling::Lockstep => "command sent → state published:",
            Coupling::FreeRunning => "clock wake-up error:",
        },
        l.p50,
        l.p99,
        l.p999,
        l.max,
        sv.p50,
        sv.p99,
        sv.max
    );
    // Ports, then the node, are dropped here: iceoryx2 removes this process's resources.
    drop(ports);
    drop(node);
    result.map_err(Into::into)
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    let config = match load_config(&cli) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("lfd-plant: {e:#}");
            return ExitCode::from(2);
        }
    };
    let n = config.robot.joint_count();
    lfd_config::for_joint_count!(n, setup_and_run(&cli, &config), ExitCode::from(2))
        .unwrap_or_else(|code| code)
}

/// Exit 2 on bad configuration, 1 on an IPC failure, 0 after a signal.
fn setup_and_run<const N: usize>(cli: &Cli, config: &Config) -> Result<ExitCode, ExitCode> {
    let s = setup::<N>(cli, config).map_err(|e| {
        eprintln!("lfd-plant: {e:#}");
        ExitCode::from(2)
    })?;
    match run(s) {
        Ok(()) => Ok(ExitCode::SUCCESS),
        Err(e) => {
            eprintln!("lfd-plant: {e:#}");
            Err(ExitCode::from(1))
        }
    }
}
