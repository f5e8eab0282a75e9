//! The plant process's loops over iceoryx2: lockstep (wait for the command of the current
//! tick, step, answer) and free-running (own absolute clock, zero-order hold). Once the ports
//! are open nothing here allocates; iceoryx2 0.10's `loan_uninit` makes one small allocation
//! per published state.

use lfd_ipc::{
    IpcError, IpcService, Listener, Notifier, PlantState, Publisher, ServiceNames, Subscriber,
    Topic, TorqueCommand,
};
use lfd_rt::clock::{WaitStrategy, monotonic_ns, sleep_until_ns, wait_until};
use lfd_rt::latency::LatencyHistogram;

use crate::protocol::{CommandOutcome, Coupling, PlantCore};

/// What the lockstep serving loop asks of the core it serves: [`PlantCore`] (a plant step per
/// command), or a core that answers without stepping (the echo probe's floor of the IPC path),
/// so both wait for and answer commands through the same code.
pub trait LockstepCore {
    /// The tick period, ns.
    fn period_ns(&self) -> u64;
    /// Whether the command timeout has engaged the brakes.
    fn timed_out(&self) -> bool;
    /// When the command timeout fires (if it has not yet).
    fn timeout_deadline_ns(&self) -> u64;
    /// `sent_at_ns` of the last accepted command (0 before the first).
    fn last_command_sent_at_ns(&self) -> u64;
    /// Handles one received command at `now_ns`.
    fn on_command(&mut self, cmd: &TorqueCommand, now_ns: u64) -> CommandOutcome;
    /// Engages the brakes once the timeout has passed; returns whether that happened now.
    fn check_timeout(&mut self, now_ns: u64) -> bool;
    /// The state message of the current tick.
    fn state_message(&mut self, now_ns: u64) -> PlantState;
    /// Work done off the round trip, after an answer is published.
    fn prepare(&mut self);
}

impl<const N: usize> LockstepCore for PlantCore<N> {
    fn period_ns(&self) -> u64 {
        PlantCore::period_ns(self)
    }
    fn timed_out(&self) -> bool {
        PlantCore::timed_out(self)
    }
    fn timeout_deadline_ns(&self) -> u64 {
        PlantCore::timeout_deadline_ns(self)
    }
    fn last_command_sent_at_ns(&self) -> u64 {
        PlantCore::last_command_sent_at_ns(self)
    }
    fn on_command(&mut self, cmd: &TorqueCommand, now_ns: u64) -> CommandOutcome {
        PlantCore::on_command(self, cmd, now_ns)
    }
    fn check_timeout(&mut self, now_ns: u64) -> bool {
        PlantCore::check_timeout(self, now_ns)
    }
    fn state_message(&mut self, now_ns: u64) -> PlantState {
        PlantCore::state_message(self, now_ns)
    }
    fn prepare(&mut self) {
        PlantCore::prepare(self)
    }
}

/// How the lockstep plant waits for the next command.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CommandWait {
    /// Poll the command buffer continuously: lowest latency, one core busy.
    Spin,
    /// Sleep until `spin_window_ns` before the command is expected (previous command's send
    /// time + one period), then poll: low latency for a fraction of a core, as long as the
    /// daemon's tick jitter stays inside the window.
    Hybrid {
        /// How early before the expected command polling starts, ns.
        spin_window_ns: u64,
    },
    /// Block on the `command_event` event service; the daemon must `notify()` it after each
    /// command. No busy CPU; wake-up latency as the kernel gives it (tens of µs, measured in
    /// BENCHMARKS.md).
    Event,
}

impl CommandWait {
    /// The name used on the command line and in reports.
    pub fn name(&self) -> &'static str {
        match self {
            CommandWait::Spin => "spin",
            CommandWait::Hybrid { .. } => "hybrid",
            CommandWait::Event => "event",
        }
    }

    /// From the config's `[plant_process.wait]` strategy: `spin` and `hybrid` as they are;
    /// `sleep` means the plant sleeps in the kernel until the daemon's event wakes it.
    pub fn from_config(wait: WaitStrategy) -> Self {
        match wait {
            WaitStrategy::Spin => CommandWait::Spin,
            WaitStrategy::Hybrid { spin_window_ns } => CommandWait::Hybrid { spin_window_ns },
            WaitStrategy::Sleep => CommandWait::Event,
        }
    }

    /// The clock wait used in free-running mode (which waits for its own deadline, not for a
    /// command): `event` sleeps.
    pub fn clock_strategy(&self) -> WaitStrategy {
        match *self {
            CommandWait::Spin => WaitStrategy::Spin,
            CommandWait::Hybrid { spin_window_ns } => WaitStrategy::Hybrid { spin_window_ns },
            CommandWait::Event => WaitStrategy::Sleep,
        }
    }
}

/// The plant's iceoryx2 ports.
#[derive(Debug)]
pub struct PlantPorts {
    /// `<prefix>/state` (this process is its only publisher: a second plant is refused).
    pub state: Publisher<IpcService, PlantState>,
    /// `<prefix>/command`.
    pub command: Subscriber<IpcService, TorqueCommand>,
    /// `<prefix>/command_event` listener ([`CommandWait::Event`] only).
    pub command_listener: Option<Listener<IpcService>>,
    /// `<prefix>/state_event` notifier ([`CommandWait::Event`] only): wakes a daemon that
    /// waits for states by event.
    pub state_notifier: Option<Notifier<IpcService>>,
}

/// Opens the plant's ports on `node`.
pub fn open_ports(
    node: &iceoryx2::node::Node<IpcService>,
    names: &ServiceNames,
    wait: CommandWait,
) -> Result<PlantPorts, IpcError> {
    let state = lfd_ipc::open_publisher::<IpcService, PlantState>(node, names)?;
    let command = lfd_ipc::open_subscriber::<IpcService, TorqueCommand>(node, names)?;
    let (command_listener, state_notifier) = if wait == CommandWait::Event {
        (
            Some(lfd_ipc::open_listener(node, names, Topic::CommandEvent)?),
            Some(lfd_ipc::open_notifier(node, names, Topic::StateEvent)?),
        )
    } else {
        (None, None)
    };
    Ok(PlantPorts {
        state,
        command,
        command_listener,
        state_notifier,
    })
}

/// Loop settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ServeOptions {
    /// How the lockstep plant waits for commands (and, mapped, how the free-running plant
    /// waits for its clock).
    pub wait: CommandWait,
    /// While no command is applied, the current state is republished this often so a
    /// (re)starting daemon sees it, ns.
    pub heartbeat_ns: u64,
}

impl Default for ServeOptions {
    fn default() -> Self {
        Self {
            wait: CommandWait::Spin,
            heartbeat_ns: 5_000_000,
        }
    }
}

/// What the loop measured and counted.
#[derive(Debug)]
pub struct RunStats {
    /// States published (answers, heartbeats, rejections).
    pub published: u64,
    /// Of which heartbeats.
    pub heartbeats: u64,
    /// Messages dropped because their version field was wrong.
    pub wrong_version: u64,
    /// Free-running: deadlines missed by a whole period (skipped ahead).
    pub overruns: u64,
    /// Lockstep: daemon's `sent_at_ns` → this plant's answer published, ns. Free-running:
    /// wake-up error of the plant's clock, ns.
    pub latency_ns: LatencyHistogram,
    /// Lockstep: command received → its answer about to be published (the step), ns.
    pub service_ns: LatencyHistogram,
}

impl Default for RunStats {
    fn default() -> Self {
        Self {
            published: 0,
            heartbeats: 0,
            wrong_version: 0,
            overruns: 0,
            latency_ns: LatencyHistogram::new(),
            service_ns: LatencyHistogram::new(),
        }
    }
}

fn publish<C: LockstepCore>(
    core: &mut C,
    ports: &PlantPorts,
    stats: &mut RunStats,
) -> Result<u64, IpcError> {
    let now = monotonic_ns();
    let msg = core.state_message(now);
    ports.state.publish(&msg)?;
    if let Some(n) = &ports.state_notifier {
        n.notify()?;
    }
    stats.published += 1;
    Ok(now)
}

/// The next command, skipping (and counting) messages of another version.
fn next_command(
    ports: &PlantPorts,
    stats: &mut RunStats,
) -> Result<Option<TorqueCommand>, IpcError> {
    loop {
        match ports.command.receive() {
            Err(IpcError::VersionMismatch { .. }) => stats.wrong_version += 1,
            other => return other,
        }
    }
}

/// Polling step of [`CommandWait::Hybrid`] once its spin phase is over (a late command).
const HYBRID_LATE_POLL_NS: u64 = 50_000;

/// Waits until a command is buffered or `deadline_ns` passes; returns whether one is there.
/// `expected_ns` is when the next command should arrive, `period_ns` the tick period.
fn wait_for_command(
    ports: &PlantPorts,
    wait: CommandWait,
    deadline_ns: u64,
    expected_ns: u64,
    period_ns: u64,
) -> Result<bool, IpcError> {
    if ports.command.has_messages()? {
        return Ok(true);
    }
    let spin_end = match wait {
        CommandWait::Spin => deadline_ns,
        CommandWait::Hybrid { spin_window_ns } => {
            let wake = expected_ns.saturating_sub(spin_window_ns).min(deadline_ns);
            if monotonic_ns() < wake {
                sleep_until_ns(wake);
            }
            // Spin through the window around the expected arrival (the daemon's wake-up
            // jitter); a command later than half a period is polled for in short sleeps.
            (expected_ns + period_ns / 2).min(deadline_ns)
        }
        CommandWait::Event => {
            if let Some(listener) = &ports.command_listener {
                let now = monotonic_ns();
                if now < deadline_ns {
                    listener.wait(core::time::Duration::from_nanos(deadline_ns - now))?;
                }
                return ports.command.has_messages();
            }
            deadline_ns
        }
    };
    loop {
        if ports.command.has_messages()? {
            return Ok(true);
        }
        let now = monotonic_ns();
        if now >= deadline_ns {
            return Ok(false);
        }
        if now >= spin_end {
            sleep_until_ns((now + HYBRID_LATE_POLL_NS).min(deadline_ns));
        } else {
            core::hint::spin_loop();
        }
    }
}

/// Runs the loop for the core's coupling until `stop()` returns true (checked at least every
/// heartbeat period). Allocates nothing of its own (iceoryx2: one small allocation per
/// published state).
pub fn serve<const N: usize>(
    core: &mut PlantCore<N>,
    ports: &PlantPorts,
    opts: &ServeOptions,
    stop: &dyn Fn() -> bool,
    stats: &mut RunStats,
) -> Result<(), IpcError> {
    match core.coupling() {
        Coupling::Lockstep => serve_lockstep(core, ports, opts, stop, stats),
        Coupling::FreeRunning => serve_free_running(core, ports, opts, stop, stats),
    }
}

/// The lockstep loop (wait for the command of the current tick, answer at once) for any
/// [`LockstepCore`], until `stop()` returns true. Allocates nothing of its own.
pub fn serve_lockstep<C: LockstepCore>(
    core: &mut C,
    ports: &PlantPorts,
    opts: &ServeOptions,
    stop: &dyn Fn() -> bool,
    stats: &mut RunStats,
) -> Result<(), IpcError> {
    let period = core.period_ns();
    let mut last_publish = publish(core, ports, stats)?;
    while !stop() {
        let mut deadline = last_publish + opts.heartbeat_ns;
        if !core.timed_out() {
            deadline = deadline.min(core.timeout_deadline_ns());
        }
        // The daemon sends once per period: expect the next command one period after the
        // last one was sent; when idle, look once per period.
        let sent = core.last_command_sent_at_ns();
        let now = monotonic_ns();
        let expected = if core.timed_out() || sent == 0 || sent + period < now {
            now + period
        } else {
            sent + period
        };
        wait_for_command(ports, opts.wait, deadline, expected, period)?;

        let mut answer_due = false;
        while let Some(cmd) = next_command(ports, stats)? {
            let received = monotonic_ns();
            match core.on_command(&cmd, received) {
                CommandOutcome::Stepped => {
                    last_publish = publish(core, ports, stats)?;
                    stats
                        .latency_ns
                        .record(last_publish.saturating_sub(cmd.sent_at_ns));
                    stats.service_ns.record(last_publish - received);
                    answer_due = false;
                    // Off the round trip: the next step's torque-independent part.
                    core.prepare();
                }
                // Republish at once so the daemon resyncs on the current tick.
                CommandOutcome::TickMismatch
                | CommandOutcome::Invalid
                | CommandOutcome::ArmMismatch(_) => answer_due = true,
                CommandOutcome::Held => {}
            }
        }
        let now = monotonic_ns();
        if core.check_timeout(now) {
            answer_due = true;
        }
        if answer_due {
            last_publish = publish(core, ports, stats)?;
        } else if now >= last_publish + opts.heartbeat_ns {
            last_publish = publish(core, ports, stats)?;
            stats.heartbeats += 1;
        }
    }
    Ok(())
}

fn serve_free_running<const N: usize>(
    core: &mut PlantCore<N>,
    ports: &PlantPorts,
    opts: &ServeOptions,
    stop: &dyn Fn() -> bool,
    stats: &mut RunStats,
) -> Result<(), IpcError> {
    let period = core.period_ns();
    let clock = opts.wait.clock_strategy();
    publish(core, ports, stats)?;
    let mut deadline = monotonic_ns() + period;
    while !stop() {
        let woke = wait_until(clock, deadline);
        stats.latency_ns.record(woke.saturating_sub(deadline));
        // Zero-order hold: every buffered command replaces the held one; the newest wins.
        while let Some(cmd) = next_command(ports, stats)? {
            core.on_command(&cmd, woke);
        }
        core.check_timeout(woke);
        core.step_free_running();
        publish(core, ports, stats)?;
        deadline += period;
        let now = monotonic_ns();
        if now > deadline + period {
            // A whole period lost: skip ahead instead of bursting steps (simulated time then
            // lags wall time by the skipped periods).
            stats.overruns += 1;
            deadline = now + period;
        }
    }
    Ok(())
}
