//! lfd-echo-probe: the floor of lfdd's two-process loop, what iceoryx2 and this machine allow
//! with nothing of ours in between.
//!
//! Roles, one process each, on one prefix:
//!
//! * `echo` — lfd-plant's lockstep loop (`lfd_plant::serve_lockstep`, the same command wait,
//!   `[plant_process]` scheduling and ports) around a core that answers each command of its
//!   tick at once with a [`PlantState`]: no plant step.
//! * `loop` — lfdd's tick without the controller: `[daemon]` scheduling, the absolute-deadline
//!   wait of `[daemon.wait]`, one [`TorqueCommand`] per fresh state for that state's tick (and
//!   lfdd's `command_event` notify), then polling for the answer for `plant_wait_us`. Records
//!   wake-up error, receive → published ("compute"), round trip, deadline misses and overruns
//!   exactly where lfdd does.
//! * `pair` — `echo` and `loop` as child processes of this binary on a fresh unique prefix;
//!   prints one JSON object `{"loop": …, "echo": …}`.
//!
//! With `--hold-torque` and the overrides (`--cpu`, `--priority`, `--wait`,
//! `--answer-wait-us`) the `loop` role drives a real lfd-plant with a gravity-compensating PD
//! hold: scripts/bench-latency.sh's companion load for cyclictest.
//!
//! `lfd-echo-probe [--config FILE] [--robot NAME] [--json FILE] loop|echo|pair …`. The JSON
//! (to FILE, else stdout) names its histograms like lfdd's `stats.json` (ns; count, p50, p90,
//! p99, p999, p9999, max, mean).

use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

use anyhow::{Context, bail};
use clap::{Args, Parser, Subcommand, ValueEnum};
use lfd_config::Config;
use lfd_ipc::{
    ArmIdentity, ArmMessage, CommandFlags, IpcService, MESSAGE_VERSION, NO_COMMAND, PlantState,
    ServiceNames, Topic, TorqueCommand,
};
use lfd_model::RobotSection;
use lfd_plant::{CommandOutcome, CommandWait, LockstepCore, RunStats, ServeOptions};
use lfd_rt::latency::LatencyHistogram;
use lfd_rt::{RealtimeSetup, WaitStrategy, monotonic_ns, wait_until};
use nalgebra::SVector;
use serde_json::{Value, json};

#[derive(Parser, Debug)]
#[command(
    name = "lfd-echo-probe",
    version,
    about = "A bare iceoryx2 echo pair with lfdd's and lfd-plant's scheduling: the loop's floor"
)]
struct Cli {
    /// TOML configuration file, the one lfdd and lfd-plant are given (embedded defaults when
    /// absent).
    #[arg(long, value_name = "FILE", global = true)]
    config: Option<PathBuf>,
    /// Robot preset (the arm identity stamped on messages; `--hold-torque`'s model).
    #[arg(long, value_name = "NAME", global = true)]
    robot: Option<String>,
    /// Write the JSON report here instead of stdout.
    #[arg(long, value_name = "FILE", global = true)]
    json: Option<PathBuf>,
    #[command(subcommand)]
    role: Role,
}

#[derive(Subcommand, Debug)]
enum Role {
    /// lfdd's side: command every period, poll for the answer.
    Loop(LoopArgs),
    /// lfd-plant's side: answer every command at once, until SIGTERM/SIGINT.
    Echo(EchoArgs),
    /// Both, as child processes on a unique prefix.
    Pair(PairArgs),
}

#[derive(Args, Debug, Clone)]
struct LoopArgs {
    /// Prefix of the peer (an `echo` role or a real lfd-plant).
    #[arg(long)]
    prefix: String,
    /// Measured time, s (after the warm-up).
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// Ticks run before measuring, s.
    #[arg(long, default_value_t = 1.0)]
    warmup_s: f64,
    /// Override `[daemon.realtime] cpu` (-1: not pinned).
    #[arg(long, allow_hyphen_values = true)]
    cpu: Option<i64>,
    /// Override `[daemon.realtime] priority` (0: SCHED_OTHER).
    #[arg(long)]
    priority: Option<i32>,
    /// Override `[daemon.wait] strategy`.
    #[arg(long, value_enum)]
    wait: Option<WaitArg>,
    /// Override `[daemon] plant_wait_us`: how long a tick polls for the answer (0: once).
    #[arg(long)]
    answer_wait_us: Option<u64>,
    /// Command a gravity-compensating PD hold of the first state's pose (to drive a real
    /// lfd-plant) instead of zero torque.
    #[arg(long)]
    hold_torque: bool,
}

#[derive(Args, Debug, Clone)]
struct EchoArgs {
    /// Prefix to serve.
    #[arg(long)]
    prefix: String,
}

#[derive(Args, Debug, Clone)]
struct PairArgs {
    /// Measured time, s (after the warm-up).
    #[arg(long, default_value_t = 10.0)]
    seconds: f64,
    /// Ticks run before measuring, s.
    #[arg(long, default_value_t = 1.0)]
    warmup_s: f64,
    /// Prefix (default: a fresh `lfd_ipc::unique_prefix`).
    #[arg(long)]
    prefix: Option<String>,
}

#[derive(Debug, Clone, Copy, ValueEnum)]
enum WaitArg {
    Sleep,
    Hybrid,
    Spin,
}

/// Histogram summary with the keys of lfdd's `stats.json`.
/// JSON of one histogram with the keys of lfdd's `stats.json`.
fn summary_json(h: &LatencyHistogram) -> Value {
    lfd_daemon::report::summary_json(&h.summary())
}

fn setup_json(r: &lfd_rt::SetupReport) -> Value {
    json!({ "summary": r.summary(), "warnings": r.warnings })
}

fn write_json(path: Option<&Path>, value: &Value) -> anyhow::Result<()> {
    let text = serde_json::to_string_pretty(value)? + "\n";
    match path {
        Some(p) => std::fs::write(p, text).with_context(|| format!("writing {}", p.display())),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}

// ---------------------------------------------------------------------------------------------
// loop

/// What the loop role runs with: `[daemon]` of the configuration, then the overrides.
struct LoopSettings {
    period_ns: u64,
    wait: WaitStrategy,
    answer_wait_ns: u64,
    realtime: RealtimeSetup,
}

fn loop_settings(config: &Config, args: &LoopArgs) -> LoopSettings {
    let d = &config.daemon;
    let mut realtime = d.realtime;
    if let Some(cpu) = args.cpu {
        realtime.cpu = usize::try_from(cpu).ok();
    }
    if let Some(p) = args.priority {
        realtime.priority = (p > 0).then_some(p);
    }
    let window_ns = match d.wait {
        WaitStrategy::Hybrid { spin_window_ns } => spin_window_ns,
        _ => 100_000,
    };
    let wait = match args.wait {
        None => d.wait,
        Some(WaitArg::Sleep) => WaitStrategy::Sleep,
        Some(WaitArg::Hybrid) => WaitStrategy::Hybrid {
            spin_window_ns: window_ns,
        },
        Some(WaitArg::Spin) => WaitStrategy::Spin,
    };
    LoopSettings {
        period_ns: config.timing.period_ns,
        wait,
        answer_wait_ns: args
            .answer_wait_us
            .map_or(d.plant_wait_ns, |us| us.saturating_mul(1000)),
        realtime,
    }
}

/// The loop's measurements over the measured window.
struct LoopMeasured {
    wake_error_ns: LatencyHistogram,
    compute_ns: LatencyHistogram,
    plant_rtt_ns: LatencyHistogram,
    period_ns: LatencyHistogram,
    ticks: u64,
    commands: u64,
    answers_missing: u64,
    stale_ticks: u64,
    deadline_misses: u64,
    wake_over_period: u64,
    overruns: u64,
}

impl LoopMeasured {
    fn new() -> Self {
        LoopMeasured {
            wake_error_ns: LatencyHistogram::new(),
            compute_ns: LatencyHistogram::new(),
            plant_rtt_ns: LatencyHistogram::new(),
            period_ns: LatencyHistogram::new(),
            ticks: 0,
            commands: 0,
            answers_missing: 0,
            stale_ticks: 0,
            deadline_misses: 0,
            wake_over_period: 0,
            overruns: 0,
        }
    }
}

/// The torque of one command: zero for the echo, a PD hold on gravity for a real plant.
struct Torque<const N: usize> {
    model: Option<lfd_model::ArmModel<N>>,
    hold_q_rad: SVector<f64, N>,
}

impl<const N: usize> Torque<N> {
    /// Gains of lfd-plant-probe's hold: stiff enough to keep the arm near its pose.
    const KP_NM_PER_RAD: f64 = 50.0;
    const KD_NMS_PER_RAD: f64 = 5.0;

    fn of(&self, s: &PlantState) -> [f64; N] {
        let Some(model) = &self.model else {
            return [0.0; N];
        };
        let q = SVector::<f64, N>::from(lfd_ipc::from_wire::<N>(&s.q_rad));
        let qdot = SVector::<f64, N>::from(lfd_ipc::from_wire::<N>(&s.qdot_rad_s));
        let tau = model.gravity(&q) + (self.hold_q_rad - q) * Self::KP_NM_PER_RAD
            - qdot * Self::KD_NMS_PER_RAD;
        tau.into()
    }
}

fn run_loop<const N: usize>(config: &Config, args: &LoopArgs) -> anyhow::Result<Value> {
    let settings = loop_settings(config, args);
    let names = ServiceNames::new(&args.prefix)?;
    let arm = ArmIdentity::new(&config.robot.joints)?;
    let model = if args.hold_torque {
        Some(config.robot.load_model::<N>(&config.source)?)
    } else {
        None
    };
    lfd_rt::signals::install_stop_handler().context("installing the SIGTERM/SIGINT handler")?;
    let node =
        lfd_ipc::create_node::<IpcService>(&format!("lfd-echo-loop-{}", std::process::id()))?;
    lfd_ipc::cleanup_dead_nodes(&node);
    // The command publisher first, as in lfdd: it is the single-daemon lock.
    let command = lfd_ipc::open_publisher::<IpcService, TorqueCommand>(&node, &names)?;
    let state = lfd_ipc::open_subscriber::<IpcService, PlantState>(&node, &names)?;
    let command_event = lfd_ipc::open_notifier::<IpcService>(&node, &names, Topic::CommandEvent)?;

    // The peer heartbeats every few ms: wait for its first state.
    let give_up = monotonic_ns() + 5_000_000_000;
    let first = loop {
        if let Some(s) = state.receive_latest()? {
            break s;
        }
        if monotonic_ns() > give_up {
            bail!("no state on '{}' within 5 s", args.prefix);
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    };
    let torque = Torque {
        model,
        hold_q_rad: SVector::from(lfd_ipc::from_wire::<N>(&first.q_rad)),
    };
    let setup = settings.realtime.apply();
    for w in &setup.warnings {
        eprintln!("lfd-echo-probe loop: warning: {w}");
    }

    let period = settings.period_ns;
    let mut m = LoopMeasured::new();
    let mut pending = Some(first);
    let (mut last_seq, mut command_seq) = (0u64, 0u64);
    let start = monotonic_ns();
    let measure_from = start + (args.warmup_s.max(0.0) * 1e9) as u64;
    let end = measure_from + (args.seconds.max(0.0) * 1e9) as u64;
    let mut deadline = start + period;
    let mut last_woke = start;
    // ---- armed: the tick, as lfdd's, without inputs other than the state and no core ----
    while deadline < end && lfd_rt::signals::stop_requested().is_none() {
        let woke = wait_until(settings.wait, deadline);
        let measuring = woke >= measure_from;
        let wake_error = woke.saturating_sub(deadline);
        let t0 = monotonic_ns();
        if let Some(s) = state.receive_latest()? {
            pending = Some(s);
        }
        let fresh = pending.take().filter(|s| s.seq != last_seq);
        let mut sent_at = None;
        if let Some(s) = fresh {
            last_seq = s.seq;
            command_seq += 1;
            let at = monotonic_ns();
            let mut cmd = TorqueCommand {
                version: MESSAGE_VERSION,
                flags: CommandFlags::EMPTY.0,
                seq: command_seq,
                tick: s.tick,
                sent_at_ns: at,
                tau_nm: lfd_ipc::to_wire(&torque.of(&s)),
                ..TorqueCommand::default()
            };
            cmd.set_arm(&arm);
            if command.publish(&cmd).is_ok() {
                let _ = command_event.notify();
                sent_at = Some(at);
            }
        }
        let done = monotonic_ns();
        // Lockstep: the answer comes in µs; polled within the window like lfdd's phase 5.
        let mut rtt = None;
        if let Some(at) = sent_at {
            let window_end = done + settings.answer_wait_ns;
            loop {
                if let Some(s) = state.receive_latest()? {
                    if s.command_seq == command_seq {
                        rtt = Some(monotonic_ns().saturating_sub(at));
                    }
                    pending = Some(s);
                    break;
                }
                if monotonic_ns() >= window_end {
                    break;
                }
                std::hint::spin_loop();
            }
        }
        if measuring {
            m.ticks += 1;
            m.wake_error_ns.record(wake_error);
            m.period_ns.record(woke - last_woke);
            if wake_error > period {
                m.wake_over_period += 1;
            }
            if done > deadline + period {
                m.deadline_misses += 1;
            }
            match (sent_at, rtt) {
                (None, _) => m.stale_ticks += 1,
                (Some(_), None) => {
                    m.commands += 1;
                    m.answers_missing += 1;
                    m.compute_ns.record(done - t0);
                }
                (Some(_), Some(r)) => {
                    m.commands += 1;
                    m.compute_ns.record(done - t0);
                    m.plant_rtt_ns.record(r);
                }
            }
        }
        last_woke = woke;
        // As lfdd: if a whole period was lost, skip ahead (counted) rather than burst.
        deadline += period;
        let now = monotonic_ns();
        if now > deadline + period {
            let behind = (now - deadline) / period;
            if measuring {
                m.overruns += behind;
            }
            deadline += behind * period;
        }
    }
    let wait_name = match settings.wait {
        WaitStrategy::Hybrid { spin_window_ns } => {
            format!("hybrid {} us", spin_window_ns / 1000)
        }
        w => w.name().to_owned(),
    };
    Ok(json!({
        "role": "loop",
        "prefix": args.prefix,
        "wait": wait_name,
        "answer_wait_ns": settings.answer_wait_ns,
        "torque": if args.hold_torque { "hold" } else { "zero" },
        "setup": setup_json(&setup),
        "seconds": args.seconds,
        "ticks": m.ticks,
        "commands": m.commands,
        "answers_missing": m.answers_missing,
        "stale_ticks": m.stale_ticks,
        "deadline_misses": m.deadline_misses,
        "wake_over_period": m.wake_over_period,
        "overruns": m.overruns,
        "histograms": {
            "wake_error_ns": summary_json(&m.wake_error_ns),
            "compute_ns": summary_json(&m.compute_ns),
            "plant_rtt_ns": summary_json(&m.plant_rtt_ns),
            "period_ns": summary_json(&m.period_ns),
        },
    }))
}

// ---------------------------------------------------------------------------------------------
// echo

/// A lockstep core without a plant: every command of the current tick is answered with the
/// next tick's state at once; the arm never moves and the command never times out.
struct EchoCore {
    arm: ArmIdentity,
    period_ns: u64,
    tick: u64,
    seq: u64,
    last_seq: u64,
    last_tick: u64,
    last_sent_at_ns: u64,
    rejected: u64,
}

impl LockstepCore for EchoCore {
    fn period_ns(&self) -> u64 {
        self.period_ns
    }
    fn timed_out(&self) -> bool {
        false
    }
    fn timeout_deadline_ns(&self) -> u64 {
        u64::MAX
    }
    fn last_command_sent_at_ns(&self) -> u64 {
        self.last_sent_at_ns
    }
    fn on_command(&mut self, cmd: &TorqueCommand, _now_ns: u64) -> CommandOutcome {
        if cmd.tick != self.tick {
            self.rejected += 1;
            return CommandOutcome::TickMismatch;
        }
        self.tick += 1;
        self.last_seq = cmd.seq;
        self.last_tick = cmd.tick;
        self.last_sent_at_ns = cmd.sent_at_ns;
        CommandOutcome::Stepped
    }
    fn check_timeout(&mut self, _now_ns: u64) -> bool {
        false
    }
    fn state_message(&mut self, now_ns: u64) -> PlantState {
        self.seq += 1;
        let mut s = PlantState {
            seq: self.seq,
            tick: self.tick,
            command_seq: self.last_seq,
            command_tick: self.last_tick,
            command_sent_at_ns: self.last_sent_at_ns,
            sim_time_ns: self.tick * self.period_ns,
            stamp_ns: now_ns,
            commands_rejected: self.rejected,
            ..PlantState::default()
        };
        s.set_arm(&self.arm);
        s
    }
    fn prepare(&mut self) {}
}

fn run_echo(config: &Config, args: &EchoArgs) -> anyhow::Result<Value> {
    let names = ServiceNames::new(&args.prefix)?;
    let pp = &config.plant_process;
    let opts = ServeOptions {
        wait: CommandWait::from_config(pp.wait),
        ..ServeOptions::default()
    };
    lfd_rt::signals::install_stop_handler().context("installing the SIGTERM/SIGINT handler")?;
    let node = lfd_ipc::create_node::<IpcService>(&format!("lfd-echo-{}", std::process::id()))?;
    lfd_ipc::cleanup_dead_nodes(&node);
    let ports = lfd_plant::open_ports(&node, &names, opts.wait)?;
    let setup = pp.realtime.apply();
    for w in &setup.warnings {
        eprintln!("lfd-echo-probe echo: warning: {w}");
    }
    let mut core = EchoCore {
        arm: ArmIdentity::new(&config.robot.joints)?,
        period_ns: config.timing.period_ns,
        tick: 0,
        seq: 0,
        last_seq: NO_COMMAND,
        last_tick: NO_COMMAND,
        last_sent_at_ns: 0,
        rejected: 0,
    };
    let mut stats = RunStats::default();
    eprintln!(
        "lfd-echo-probe: echo serving '{}' (wait {}; {})",
        args.prefix,
        opts.wait.name(),
        setup.summary()
    );
    let stop = || lfd_rt::signals::stop_requested().is_some();
    lfd_plant::serve_lockstep(&mut core, &ports, &opts, &stop, &mut stats)?;
    Ok(json!({
        "role": "echo",
        "prefix": args.prefix,
        "wait": opts.wait.name(),
        "setup": setup_json(&setup),
        "answered": core.tick,
        "rejected": core.rejected,
        "published": stats.published,
        "heartbeats": stats.heartbeats,
        "histograms": {
            "sent_to_published_ns": summary_json(&stats.latency_ns),
            "service_ns": summary_json(&stats.service_ns),
        },
    }))
}

// ---------------------------------------------------------------------------------------------
// pair

/// This binary with the global flags, for a child role.
fn child(cli: &Cli, json_path: &Path) -> anyhow::Result<Command> {
    let mut cmd = Command::new(std::env::current_exe().context("locating this binary")?);
    if let Some(c) = &cli.config {
        cmd.arg("--config").arg(c);
    }
    if let Some(r) = &cli.robot {
        cmd.arg("--robot").arg(r);
    }
    cmd.arg("--json").arg(json_path);
    Ok(cmd)
}

fn read_json(path: &Path) -> anyhow::Result<Value> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("parsing {}", path.display()))
}

fn run_pair(cli: &Cli, args: &PairArgs) -> anyhow::Result<Value> {
    let prefix = args
        .prefix
        .clone()
        .unwrap_or_else(|| lfd_ipc::unique_prefix("echoprobe"));
    let dir = std::env::temp_dir().join(&prefix);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let (echo_json, loop_json) = (dir.join("echo.json"), dir.join("loop.json"));
    let mut echo = child(cli, &echo_json)?
        .args(["echo", "--prefix", &prefix])
        .spawn()
        .context("starting the echo role")?;
    let looped = child(cli, &loop_json)?
        .args(["loop", "--prefix", &prefix])
        .args(["--seconds", &args.seconds.to_string()])
        .args(["--warmup-s", &args.warmup_s.to_string()])
        .status();
    // SIGTERM: the echo leaves its loop, writes its JSON and releases its iceoryx2 resources.
    // SAFETY: kill takes a pid and a signal number; the pid is our own live child's.
    unsafe { libc::kill(echo.id() as libc::pid_t, libc::SIGTERM) };
    let echo_status = echo.wait().context("waiting for the echo role")?;
    let looped = looped.context("running the loop role")?;
    if !looped.success() || !echo_status.success() {
        bail!("loop role {looped}, echo role {echo_status}");
    }
    let out = json!({
        "prefix": prefix,
        "loop": read_json(&loop_json)?,
        "echo": read_json(&echo_json)?,
    });
    let _ = std::fs::remove_dir_all(&dir);
    Ok(out)
}

fn run(cli: &Cli) -> anyhow::Result<Value> {
    let config = Config::load_for(cli.config.as_deref(), cli.robot.as_deref())?;
    match &cli.role {
        Role::Loop(args) => {
            let n = config.robot.joint_count();
            lfd_config::for_joint_count!(n, run_loop(&config, args), anyhow::anyhow!("{n} joints"))
        }
        Role::Echo(args) => run_echo(&config, args),
        Role::Pair(args) => run_pair(cli, args),
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(&cli).and_then(|v| write_json(cli.json.as_deref(), &v)) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("lfd-echo-probe: {e:#}");
            ExitCode::FAILURE
        }
    }
}
