//! lfd-echo-probe: the floor of lfdd's two-process loop, what iceoryx2 and this machine allow
//! with nothing of ours in between.
//!
//! Roles, one process each, on one prefix:
//!
//! * `echo` — lfd-plant's lockstep loop (`lfd_plant::serve_lockstep`, the same command wait,
//!   `[plant_process]` scheduling and ports) around a core that answers each command of its
//!   tick at once with a [`PlantState`]: no plant step.
//! * `loop` — lfdd's tick without the controller: lfdd's tick driver (`lfd_loop::TickDriver`)
//!   and plant link (`lfd_plant::PlantLink`) with a torque law in the core's place, on
//!   `[daemon]` scheduling and the absolute-deadline wait of `[daemon.wait]`: one
//!   [`TorqueCommand`] per fresh state for that state's tick (and lfdd's `command_event`
//!   notify), then polling for the answer for `plant_wait_us`. Records wake-up error, receive →
//!   published ("compute"), round trip, deadline misses and overruns exactly where lfdd does,
//!   the wake-up as lfdd splits it: the sleep's own (`sleep_wake_error_ns`) and the tick's
//!   start (`wake_error_ns`).
//! * `pair` — `echo` and `loop` as child processes of this binary on a fresh unique prefix;
//!   prints one JSON object `{"loop": …, "echo": …}`.
//!
//! With `--hold-torque` and the overrides (`--cpu`, `--priority`, `--wait`,
//! `--answer-wait-us`) the `loop` role drives a real lfd-plant with a gravity-compensating PD
//! hold: scripts/bench-latency.sh's companion load for cyclictest; with `--plant-pid` it
//! reports that plant's CPU use (plant/scripts/measure-wait.sh).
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
    ArmIdentity, ArmMessage, IpcService, NO_COMMAND, PlantState, ServiceNames, TorqueCommand,
};
use lfd_loop::safety::Transition;
use lfd_loop::{
    DaemonSection, DaemonState, Door, Flow, LoopEffect, LoopInput, PlantSample, Recorded,
    Reference, Requests, TickCore, TickDriver, TickLog, TickOutput, TickPorts, TickReport,
};
use lfd_model::RobotSection;
use lfd_plant::{
    CommandOutcome, CommandWait, LockstepCore, PlantLink, PlantProcessSection, RunStats,
    ServeOptions,
};
use lfd_rt::latency::LatencyHistogram;
use lfd_rt::{RealtimeSetup, WaitStrategy, monotonic_ns, wait_until_warming};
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
    /// The plant's pid: report its CPU use over the run (from `/proc`).
    #[arg(long)]
    plant_pid: Option<u32>,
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

/// JSON of one histogram with the keys of lfdd's `stats.json`.
fn summary_json(h: &LatencyHistogram) -> Value {
    h.summary().to_json()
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

fn loop_settings(config: &Config, args: &LoopArgs) -> anyhow::Result<LoopSettings> {
    let d = config.daemon()?;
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
    Ok(LoopSettings {
        period_ns: config.timing.period_ns,
        wait,
        answer_wait_ns: args
            .answer_wait_us
            .map_or(d.plant_wait_ns, |us| us.saturating_mul(1000)),
        realtime,
    })
}

/// The loop's measurements over the measured window.
struct LoopMeasured {
    /// The tick's start − its deadline (lfdd's `wake_error_ns`).
    wake_error_ns: LatencyHistogram,
    /// The wait's sleep alone: how late it returned against the time it asked for.
    sleep_wake_error_ns: LatencyHistogram,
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
            sleep_wake_error_ns: LatencyHistogram::new(),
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

    /// One measured tick's figures, as lfdd records them.
    fn record<const N: usize>(&mut self, r: &TickReport<'_, N>) {
        self.ticks += 1;
        if r.deadline_missed {
            self.deadline_misses += 1;
        }
        if r.sent_at_ns.is_none() {
            self.stale_ticks += 1;
            return;
        }
        self.commands += 1;
        self.compute_ns.record(r.published_ns - r.read_ns);
        match r.plant_rtt_ns {
            Some(rtt) => self.plant_rtt_ns.record(rtt),
            None => self.answers_missing += 1,
        }
    }
}

/// The core phase without the controller: zero torque for the echo, a PD hold on gravity for
/// a real plant; it consumes only ticks and always answers a fresh state.
struct HoldCore<const N: usize> {
    model: Option<lfd_model::ArmModel<N>>,
    hold_q_rad: SVector<f64, N>,
}

impl<const N: usize> HoldCore<N> {
    /// Gains of the hold: stiff enough to keep the arm near its pose.
    const KP_NM_PER_RAD: f64 = 50.0;
    const KD_NMS_PER_RAD: f64 = 5.0;

    fn torque(&self, s: &PlantSample<N>) -> SVector<f64, N> {
        let Some(model) = &self.model else {
            return SVector::zeros();
        };
        model.gravity(&s.q_rad) + (self.hold_q_rad - s.q_rad) * Self::KP_NM_PER_RAD
            - s.qdot_rad_s * Self::KD_NMS_PER_RAD
    }
}

impl<const N: usize> TickCore<N> for HoldCore<N> {
    fn apply(&mut self, input: &LoopInput<N>) -> LoopEffect<N> {
        let LoopInput::Tick { plant, .. } = input else {
            return LoopEffect::Done;
        };
        LoopEffect::Tick(TickOutput {
            publish: plant.is_some(),
            brake: false,
            tau_nm: plant.map_or(SVector::zeros(), |p| self.torque(&p)),
            reference: Reference::at_rest(self.hold_q_rad),
            control: None,
            state: DaemonState::Holding,
            transition: Transition::None,
        })
    }
    fn recorded(&self, _effect: &LoopEffect<N>) -> Recorded<N> {
        Recorded::Done
    }
    fn warm(&self, _tick: u64) {}
}

/// The loop role's ports: lfdd's plant link on lfdd's clock, no client, no supervisor.
struct ProbePorts {
    _node: iceoryx2::node::Node<IpcService>,
    plant: PlantLink,
    settings: LoopSettings,
    measured: LoopMeasured,
    measure_from_ns: u64,
    end_ns: u64,
    measuring: bool,
    last_woke_ns: u64,
}

impl<const N: usize> TickPorts<N, HoldCore<N>> for ProbePorts {
    fn now_ns(&self) -> u64 {
        monotonic_ns()
    }

    fn wait(&mut self, deadline_ns: u64, _warm: &dyn Fn()) -> u64 {
        let waited = wait_until_warming(self.settings.wait, deadline_ns, || {});
        let woke = waited.start_ns;
        self.measuring = woke >= self.measure_from_ns;
        if self.measuring {
            let wake_error = woke.saturating_sub(deadline_ns);
            let m = &mut self.measured;
            if let Some(late) = waited.sleep_wake_error_ns {
                m.sleep_wake_error_ns.record(late);
            }
            m.wake_error_ns.record(wake_error);
            m.period_ns.record(woke - self.last_woke_ns);
            if wake_error > self.settings.period_ns {
                m.wake_over_period += 1;
            }
        }
        self.last_woke_ns = woke;
        woke
    }

    fn read_requests(&mut self, _tick: u64, _door: &mut Door<'_, N, HoldCore<N>>) -> Requests {
        if lfd_rt::signals::stop_requested().is_some() {
            Requests::End
        } else {
            Requests::Run
        }
    }

    fn read_plant(&mut self) -> Option<PlantSample<N>> {
        let (q_rad, qdot_rad_s) = self.plant.read_joints::<N>()?;
        Some(lfd_loop::input::plant_sample(&q_rad, &qdot_rad_s))
    }

    fn publish(&mut self, out: &TickOutput<N>) -> Option<u64> {
        if !out.publish {
            return None;
        }
        let tau_nm: [f64; N] = out.tau_nm.into();
        self.plant.answer(out.brake, &tau_nm)
    }

    fn await_answer(&mut self, sent_at_ns: u64, published_ns: u64) -> Option<u64> {
        self.plant
            .await_answer(sent_at_ns, published_ns + self.settings.answer_wait_ns)
    }

    fn bookkeeping(
        &mut self,
        r: &TickReport<'_, N>,
        _core: &HoldCore<N>,
        _log: &mut TickLog<N>,
    ) -> Flow {
        if self.measuring {
            self.measured.record(r);
        }
        Flow::Continue
    }

    /// As lfdd, whole lost periods are skipped (counted while measuring); the run ends at the
    /// first deadline past the measured window.
    fn next_deadline(&mut self, deadline_ns: u64, skipped_periods: u64) -> Flow {
        if self.measuring {
            self.measured.overruns += skipped_periods;
        }
        if deadline_ns >= self.end_ns {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }
}

/// The loop role's ports and core, the first plant state awaited (before arming).
fn arm_loop<const N: usize>(
    config: &Config,
    args: &LoopArgs,
) -> anyhow::Result<(ProbePorts, HoldCore<N>)> {
    let names = ServiceNames::new(&args.prefix)?;
    let arm = ArmIdentity::new(&config.robot.joints)?;
    let model = if args.hold_torque {
        Some(config.robot.load_model::<N>(&config.source)?)
    } else {
        None
    };
    let node =
        lfd_ipc::create_node::<IpcService>(&format!("lfd-echo-loop-{}", std::process::id()))?;
    lfd_ipc::cleanup_dead_nodes(&node);
    let mut plant = PlantLink::open(&node, &names, arm)?;
    let first = plant
        .first_state(5_000_000_000)
        .with_context(|| format!("no state on '{}' within 5 s", args.prefix))?;
    let core = HoldCore {
        model,
        hold_q_rad: SVector::from(lfd_ipc::from_wire::<N>(&first.q_rad)),
    };
    let ports = ProbePorts {
        _node: node,
        plant,
        settings: loop_settings(config, args)?,
        measured: LoopMeasured::new(),
        measure_from_ns: 0,
        end_ns: 0,
        measuring: false,
        last_woke_ns: 0,
    };
    Ok((ports, core))
}

fn run_loop<const N: usize>(config: &Config, args: &LoopArgs) -> anyhow::Result<Value> {
    lfd_rt::signals::install_stop_handler().context("installing the SIGTERM/SIGINT handler")?;
    let (mut ports, core) = arm_loop::<N>(config, args)?;
    let cpu0 = args.plant_pid.map(cpu_ticks).transpose()?;
    let setup = ports.settings.realtime.apply();
    for w in &setup.warnings {
        eprintln!("lfd-echo-probe loop: warning: {w}");
    }
    let start = monotonic_ns();
    ports.measure_from_ns = start + (args.warmup_s.max(0.0) * 1e9) as u64;
    ports.end_ns = ports.measure_from_ns + (args.seconds.max(0.0) * 1e9) as u64;
    ports.last_woke_ns = start;
    let period_ns = ports.settings.period_ns;
    // ---- armed: lfdd's tick, without the controller, the client and the supervisor ----
    let mut driver = TickDriver::new(core, ports, TickLog::off(), period_ns, start);
    driver.run();
    let elapsed_s = (monotonic_ns() - start) as f64 * 1e-9;
    let (_, ports) = driver.into_parts();
    let plant_cpu = match (args.plant_pid, cpu0) {
        (Some(pid), Some(t0)) => Some(cpu_percent(pid, t0, elapsed_s)?),
        _ => None,
    };
    Ok(loop_json(args, &ports, &setup, plant_cpu))
}

/// utime + stime of a process, in clock ticks.
fn cpu_ticks(pid: u32) -> anyhow::Result<u64> {
    let path = format!("/proc/{pid}/stat");
    let stat = std::fs::read_to_string(&path).with_context(|| format!("reading {path}"))?;
    // Fields after the parenthesised command name; utime and stime are fields 14 and 15.
    let rest = stat
        .rsplit_once(')')
        .with_context(|| format!("{path}: no ')' after the command name"))?
        .1;
    let fields: Vec<&str> = rest.split_whitespace().collect();
    let field = |i: usize, name: &str| -> anyhow::Result<u64> {
        let v = fields
            .get(i)
            .with_context(|| format!("{path}: no {name} field"))?;
        v.parse()
            .with_context(|| format!("{path}: {name} '{v}' is not a count"))
    };
    Ok(field(11, "utime")? + field(12, "stime")?)
}

/// A process's CPU use since `ticks0`, over `elapsed_s`, in percent of one CPU.
fn cpu_percent(pid: u32, ticks0: u64, elapsed_s: f64) -> anyhow::Result<f64> {
    // SAFETY: sysconf has no preconditions.
    let hz = unsafe { libc::sysconf(libc::_SC_CLK_TCK) } as f64;
    Ok((cpu_ticks(pid)?.saturating_sub(ticks0)) as f64 / hz / elapsed_s * 100.0)
}

fn loop_json(
    args: &LoopArgs,
    ports: &ProbePorts,
    setup: &lfd_rt::SetupReport,
    plant_cpu_percent: Option<f64>,
) -> Value {
    let (settings, m) = (&ports.settings, &ports.measured);
    let wait_name = match settings.wait {
        WaitStrategy::Hybrid { spin_window_ns } => {
            format!("hybrid {} us", spin_window_ns / 1000)
        }
        w => w.name().to_owned(),
    };
    json!({
        "role": "loop",
        "prefix": args.prefix,
        "wait": wait_name,
        "answer_wait_ns": settings.answer_wait_ns,
        "torque": if args.hold_torque { "hold" } else { "zero" },
        "setup": setup_json(setup),
        "seconds": args.seconds,
        "ticks": m.ticks,
        "commands": m.commands,
        "answers_missing": m.answers_missing,
        "stale_ticks": m.stale_ticks,
        "deadline_misses": m.deadline_misses,
        "wake_over_period": m.wake_over_period,
        "overruns": m.overruns,
        "plant_cpu_percent": plant_cpu_percent,
        "histograms": {
            "wake_error_ns": summary_json(&m.wake_error_ns),
            "sleep_wake_error_ns": summary_json(&m.sleep_wake_error_ns),
            "compute_ns": summary_json(&m.compute_ns),
            "plant_rtt_ns": summary_json(&m.plant_rtt_ns),
            "period_ns": summary_json(&m.period_ns),
        },
    })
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
    let pp = config.plant_process()?;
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
