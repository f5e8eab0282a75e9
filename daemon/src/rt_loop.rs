//! The hard loop thread: iceoryx2 ports around [`LoopCore`], on an absolute-deadline clock.
//!
//! Set-up (allowed to allocate): node, ports, buffers, RT scheduling, memory lock. Then the
//! loop is armed and each tick runs in phases:
//!
//! 1. **wait** for the absolute deadline (with `warm_tick`, a dry run of the tick in the
//!    hybrid wait's spin window);
//! 2. **read inputs**: supervisor requests, the newest plant state, client setpoints — each
//!    applied to the core as a [`LoopInput`] through [`LoopCore::apply`];
//! 3. **core tick**;
//! 4. **publish** the command (and notify an event-waiting plant) — the deadline-critical part
//!    ends here;
//! 5. **plant answer**: poll for it within a bounded window (lockstep round trip);
//! 6. **bookkeeping**: arm state, histograms, counters, the [`TickRecord`] and the tick's replay
//!    entries to the supervisor, snapshots.
//!
//! Every joint-carrying message has a fixed [`lfd_ipc::MAX_JOINTS`]-wide array and the sender's
//! [`ArmIdentity`]: the loop stamps lfdd's on what it publishes and refuses plant states and
//! setpoints of another arm before they reach the core (counted, and reported as an
//! [`ArmMismatch`] code in each [`TickRecord`]) — two integer compares per message.
//!
//! No allocation, lock, I/O or logging after arming.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use crossbeam_channel::{Receiver, Sender};
use lfd_ipc::{
    ArmIdentity, ArmMessage, ArmMismatch, ArmState, CommandFlags, ControlCommand,
    ControlReplyReason, IpcError, IpcService, MESSAGE_VERSION, PlantState, ServiceNames, Setpoint,
    Subscriber, Topic, TorqueCommand, from_wire, to_wire,
};
use lfd_rt::{RealtimeSetup, WaitStrategy, monotonic_ns, wait_until, wait_until_warming};

use lfd_loop::replay::{EntryCounter, LogEntry};
use lfd_loop::{DaemonState, LoopCore, LoopEffect, LoopInput, Reference, TickOutput};

use crate::telemetry::{LoopStats, TickRecord};

/// How the loop thread is run.
#[derive(Debug, Clone)]
pub struct LoopConfig {
    /// Service names under the prefix.
    pub names: ServiceNames,
    /// Node name for the loop's ports.
    pub node_name: String,
    /// lfdd's arm: stamped on every message published, required of every plant state and
    /// setpoint taken.
    pub arm: ArmIdentity,
    /// Loop period.
    pub period_ns: u64,
    /// How the tick waits for its deadline.
    pub wait: WaitStrategy,
    /// With the hybrid wait: a dry run of the tick (controller on the last plant state, the
    /// ports' buffers) when the wait wakes into its spin window, instead of spinning cold.
    pub warm_tick: bool,
    /// How long after publishing a command the tick polls for the plant's answer.
    pub plant_wait_ns: u64,
    /// Scheduling set-up before arming.
    pub realtime: RealtimeSetup,
    /// Fault injection for the watchdog test: stop ticking (the thread stays alive) after this
    /// many ticks.
    pub stall_after_ticks: Option<u64>,
}

/// Requests the supervisor's channel holds at most (its capacity), so at most this many reach
/// the core in one tick.
pub const REQUESTS_PER_TICK_MAX: usize = 16;

/// Longest a controlled stop waits for the hold reference to come to rest before the last
/// braking command, s.
pub const STOP_SETTLE_MAX_S: f64 = 2.0;

impl LoopConfig {
    /// [`STOP_SETTLE_MAX_S`] in ticks of this loop's period.
    pub fn stop_settle_ticks(&self) -> u64 {
        (STOP_SETTLE_MAX_S * 1e9 / self.period_ns as f64).ceil() as u64
    }
}

/// A request from the supervisor, answered through [`LoopChannels::replies`].
#[derive(Debug, Clone, Copy)]
pub struct LoopRequest {
    /// The requester's id, echoed.
    pub request_id: u64,
    /// What to do.
    pub command: ControlCommand,
}

/// The loop's answer to a [`LoopRequest`].
#[derive(Debug, Clone, Copy)]
pub struct LoopReply {
    /// The request's id.
    pub request_id: u64,
    /// Outcome.
    pub reason: ControlReplyReason,
    /// DaemonState code after handling.
    pub state: u32,
    /// FaultReason code after handling.
    pub fault: u32,
}

/// The loop side of the channels to the supervisor, for an `N`-joint arm.
#[derive(Debug)]
pub struct LoopChannels<const N: usize> {
    /// Per-tick records (lossy when the supervisor falls behind; drops are counted).
    pub records: Sender<TickRecord<N>>,
    /// Empty snapshot buffers from the supervisor.
    pub snapshot_requests: Receiver<Box<LoopStats>>,
    /// Filled snapshots back to the supervisor.
    pub snapshots: Sender<Box<LoopStats>>,
    /// Control requests.
    pub requests: Receiver<LoopRequest>,
    /// Their answers.
    pub replies: Sender<LoopReply>,
    /// Every input the core consumed, with its answer, for the replay log (`None`: not
    /// recorded). Lossy like `records`, but a drop is visible in the log (the next tick entry
    /// counts the inputs before it) and in `replay_dropped`.
    pub replay: Option<Sender<LogEntry<N>>>,
}

/// State shared with the supervisor through atomics.
#[derive(Debug, Default)]
pub struct LoopShared {
    /// Incremented every tick: the watchdog's evidence that the loop runs.
    pub heartbeat: AtomicU64,
    /// Set by the loop once armed (ports open, set-up done).
    pub armed: AtomicBool,
    /// Set by the supervisor to ask for a controlled stop.
    pub stop: AtomicBool,
    /// Set by the loop when it has stopped.
    pub finished: AtomicBool,
}

/// Why the loop could not be armed.
#[derive(Debug)]
pub enum LoopError {
    /// An iceoryx2 node or port could not be created.
    Ipc(IpcError),
    /// [`LoopConfig::arm`] names another joint count than the core's `N` (a caller's defect).
    ArmJointCount {
        /// The identity's joint count.
        arm: u32,
        /// The core's.
        core: usize,
    },
}

impl std::fmt::Display for LoopError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LoopError::Ipc(IpcError::PublisherLimit { service, .. }) => write!(
                f,
                "another lfdd already commands the plant on this prefix (service '{service}' \
                 allows one publisher); use a different --prefix or stop the other daemon"
            ),
            LoopError::Ipc(e) => write!(f, "{e}"),
            LoopError::ArmJointCount { arm, core } => write!(
                f,
                "the arm identity has {arm} joints but the loop core {core}"
            ),
        }
    }
}

impl std::error::Error for LoopError {}

impl From<IpcError> for LoopError {
    fn from(e: IpcError) -> Self {
        LoopError::Ipc(e)
    }
}

/// What set-up reported once armed.
#[derive(Debug, Clone)]
pub struct Armed {
    /// RT set-up outcome (warnings to log).
    pub setup: lfd_rt::SetupReport,
    /// Stale resources of dead nodes removed before opening ports.
    pub cleaned_dead_nodes: u64,
}

struct Ports {
    _node: iceoryx2::node::Node<IpcService>,
    state: Subscriber<IpcService, PlantState>,
    command: lfd_ipc::Publisher<IpcService, TorqueCommand>,
    setpoints: Subscriber<IpcService, Setpoint>,
    arm_state: lfd_ipc::Publisher<IpcService, ArmState>,
    /// Wakes a plant that waits for commands by event (`[plant_process.wait] strategy =
    /// "sleep"`); with no listener connected a notify touches no kernel object.
    command_event: lfd_ipc::Notifier<IpcService>,
}

fn open_ports(cfg: &LoopConfig) -> Result<(Ports, u64), LoopError> {
    let node = lfd_ipc::create_node::<IpcService>(&cfg.node_name)?;
    let cleaned = lfd_ipc::cleanup_dead_nodes(&node).cleaned;
    // The command publisher first: it is the single-daemon lock.
    let command = lfd_ipc::open_publisher::<IpcService, TorqueCommand>(&node, &cfg.names)?;
    let state = lfd_ipc::open_subscriber::<IpcService, PlantState>(&node, &cfg.names)?;
    let setpoints = lfd_ipc::open_subscriber::<IpcService, Setpoint>(&node, &cfg.names)?;
    let arm_state = lfd_ipc::open_publisher::<IpcService, ArmState>(&node, &cfg.names)?;
    let command_event =
        lfd_ipc::open_notifier::<IpcService>(&node, &cfg.names, Topic::CommandEvent)?;
    Ok((
        Ports {
            _node: node,
            state,
            command,
            setpoints,
            arm_state,
            command_event,
        },
        cleaned,
    ))
}

/// Setpoint client stamps by due tick, for the setpoint-age histogram.
struct StampRing {
    ticks: Box<[u64]>,
    stamps: Box<[u64]>,
}

impl StampRing {
    fn new(n: usize) -> Self {
        StampRing {
            ticks: vec![u64::MAX; n.max(1)].into_boxed_slice(),
            stamps: vec![0; n.max(1)].into_boxed_slice(),
        }
    }
    fn put(&mut self, tick: u64, stamp: u64) {
        let i = (tick % self.ticks.len() as u64) as usize;
        self.ticks[i] = tick;
        self.stamps[i] = stamp;
    }
    fn get(&self, tick: u64) -> Option<u64> {
        let i = (tick % self.ticks.len() as u64) as usize;
        (self.ticks[i] == tick).then_some(self.stamps[i])
    }
}

/// The armed loop's state between ticks: ports, the core, statistics, sequence numbers, and
/// the buffers allocated before arming.
struct ArmedLoop<const N: usize> {
    cfg: LoopConfig,
    ports: Ports,
    core: LoopCore<N>,
    shared: Arc<LoopShared>,
    ch: LoopChannels<N>,
    stats: Box<LoopStats>,
    stamps: StampRing,
    /// The tick's replay entries, sent in the bookkeeping phase (capacity fixed at arming).
    entries: Vec<LogEntry<N>>,
    counter: EntryCounter,
    /// Setpoints taken from the subscriber per tick at most: the core's buffer holds no more.
    max_setpoints_per_tick: usize,
    start_ns: u64,
    tick: u64,
    command_seq: u64,
    arm_seq: u64,
    last_plant_seq: u64,
    /// A plant state received while polling for the answer, kept for the next tick.
    pending: Option<PlantState>,
    /// The torque last sent: what the plant holds while a tick sends nothing.
    last_tau: [f64; N],
    /// How the last plant state received differed from lfdd's arm.
    plant_mismatch: ArmMismatch,
    /// How the last setpoint received differed from lfdd's arm.
    client_mismatch: ArmMismatch,
    overrun_prev: bool,
    stop_ticks: u64,
    deadline: u64,
    last_woke: u64,
}

/// What the read-inputs phase found.
struct Inputs {
    woke_ns: u64,
    /// When reading began (compute time starts here).
    t0_ns: u64,
    /// This tick's new plant state, if one of lfdd's arm arrived.
    fresh: Option<PlantState>,
    stopping: bool,
}

/// The tick's timings, for its record.
struct RecordTiming {
    woke_ns: u64,
    wake_error_ns: u64,
    compute_ns: u64,
    plant_rtt_ns: u64,
}

/// What the publish phase did.
struct Published {
    sent: bool,
    sent_at_ns: u64,
    done_ns: u64,
}

impl<const N: usize> ArmedLoop<N> {
    /// Applies one input to the core and keeps it for the replay log.
    fn apply(&mut self, input: LoopInput<N>) -> LoopEffect<N> {
        let effect = self.core.apply(&input);
        if self.ch.replay.is_some() {
            let entry = self.counter.entry(input, self.core.recorded(&effect));
            if self.entries.len() < self.entries.capacity() {
                self.entries.push(entry);
            } else {
                self.stats.counters.replay_dropped += 1;
            }
        }
        effect
    }

    /// Phase 2a: requests from the supervisor (reset, stats reset, stop).
    fn read_requests(&mut self) {
        while let Ok(req) = self.ch.requests.try_recv() {
            let reason = match req.command {
                ControlCommand::Reset => match self.apply(LoopInput::Reset) {
                    LoopEffect::Reset(Err(r)) => r,
                    _ => ControlReplyReason::Done,
                },
                ControlCommand::StatsReset => {
                    self.stats.reset();
                    self.apply(LoopInput::ResetTimingCounters);
                    ControlReplyReason::Done
                }
                ControlCommand::Stop => {
                    self.shared.stop.store(true, Ordering::SeqCst);
                    ControlReplyReason::Done
                }
            };
            let _ = self.ch.replies.try_send(LoopReply {
                request_id: req.request_id,
                reason,
                state: self.core.state().code(),
                fault: self.core.safety().reason().code(),
            });
        }
    }

    /// How `message`'s arm differs from lfdd's.
    fn mismatch_of(&self, message: &impl ArmMessage) -> ArmMismatch {
        let (joint_count, names_hash) = message.arm();
        self.cfg.arm.compare(joint_count, names_hash)
    }

    /// Phase 2b: the newest plant state since the last tick, if it is new and of lfdd's arm.
    fn read_plant(&mut self) -> Option<PlantState> {
        if let Ok(Some(s)) = self.ports.state.receive_latest() {
            self.pending = Some(s);
        }
        let s = self.pending.take()?;
        // A plant restarted (its seq starts again) is a new plant.
        if s.seq == self.last_plant_seq {
            return None;
        }
        self.last_plant_seq = s.seq;
        // Each new state of another arm is counted once; to the core it is a tick without one.
        self.plant_mismatch = self.mismatch_of(&s);
        if self.plant_mismatch != ArmMismatch::None {
            self.stats.counters.plant_states_refused += 1;
            return None;
        }
        Some(s)
    }

    /// Phase 2c: client setpoints (bounded per tick; none taken while stopping).
    fn read_setpoints(&mut self) {
        for _ in 0..self.max_setpoints_per_tick {
            match self.ports.setpoints.receive() {
                Ok(Some(sp)) => {
                    self.client_mismatch = self.mismatch_of(&sp);
                    if self.client_mismatch == ArmMismatch::None {
                        self.offer_setpoint(&sp);
                    } else {
                        // Its arrays would map onto other joints: never offered to the core.
                        self.stats.counters.setpoints_refused_arm += 1;
                    }
                }
                Ok(None) => break,
                // A sample of another message version never reaches the core.
                Err(_) => continue,
            }
        }
    }

    /// Offers one setpoint of lfdd's arm to the core; an accepted one's stamp is kept for the
    /// setpoint-age histogram.
    fn offer_setpoint(&mut self, sp: &Setpoint) {
        let input = LoopInput::Setpoint {
            due_tick: sp.tick,
            reference: Reference {
                q_rad: from_wire::<N>(&sp.q_d_rad).into(),
                qdot_rad_s: from_wire::<N>(&sp.qdot_d_rad_s).into(),
                qddot_rad_s2: from_wire::<N>(&sp.qddot_d_rad_s2).into(),
            },
            last_of_motion: sp.setpoint_flags().contains(lfd_ipc::SetpointFlags::FINAL),
            now_tick: self.tick,
        };
        if let LoopEffect::Setpoint(Ok(())) = self.apply(input) {
            self.stamps.put(sp.tick, sp.client_stamp_ns);
        }
    }

    /// Phase 2: everything the core consumes this tick.
    fn read_inputs(&mut self, woke_ns: u64) -> Inputs {
        self.read_requests();
        let stopping = self.shared.stop.load(Ordering::Relaxed);
        if stopping {
            self.apply(LoopInput::Hold);
        }
        let t0_ns = monotonic_ns();
        let fresh = self.read_plant();
        if !stopping {
            self.read_setpoints();
        }
        Inputs {
            woke_ns,
            t0_ns,
            fresh,
            stopping,
        }
    }

    /// Phase 3: the core's tick.
    fn tick_core(&mut self, inputs: &Inputs) -> TickOutput<N> {
        let plant = inputs.fresh.map(|s| {
            lfd_loop::input::plant_sample::<N>(&from_wire(&s.q_rad), &from_wire(&s.qdot_rad_s))
        });
        let input = LoopInput::Tick {
            tick: self.tick,
            now_ns: inputs.woke_ns,
            plant,
            overrun: self.overrun_prev,
        };
        match self.apply(input) {
            LoopEffect::Tick(out) => out,
            _ => unreachable!("a tick input yields a tick output"),
        }
    }

    fn send_command(&mut self, plant_tick: u64, brake: bool, tau_nm: [f64; N]) -> Option<u64> {
        self.command_seq += 1;
        let mut flags = CommandFlags::EMPTY;
        flags.set(CommandFlags::BRAKE, brake);
        let sent_at = monotonic_ns();
        let mut cmd = TorqueCommand {
            version: MESSAGE_VERSION,
            flags: flags.0,
            seq: self.command_seq,
            tick: plant_tick,
            sent_at_ns: sent_at,
            tau_nm: to_wire(&tau_nm),
            ..TorqueCommand::default()
        };
        cmd.set_arm(&self.cfg.arm);
        self.ports.command.publish(&cmd).ok().map(|_| sent_at)
    }

    /// Phase 4: the command, answering the plant state of this tick.
    fn publish(&mut self, inputs: &Inputs, out: &TickOutput<N>) -> Published {
        let mut sent_at_ns = 0;
        let mut sent = false;
        if out.publish
            && let Some(s) = inputs.fresh
            && let Some(at) = self.send_command(s.tick, out.brake, out.tau_nm.into())
        {
            let _ = self.ports.command_event.notify();
            self.last_tau = out.tau_nm.into();
            sent = true;
            sent_at_ns = at;
        }
        Published {
            sent,
            sent_at_ns,
            done_ns: monotonic_ns(),
        }
    }

    /// Phase 5: poll for the plant's answer within the window (lockstep: it comes in µs);
    /// returns the round trip, 0 when it did not come.
    fn await_plant(&mut self, published: &Published) -> u64 {
        if !published.sent {
            return 0;
        }
        let window_end = published.done_ns + self.cfg.plant_wait_ns;
        loop {
            if let Ok(Some(s)) = self.ports.state.receive_latest() {
                let rtt = if s.command_seq == self.command_seq {
                    let rtt = monotonic_ns().saturating_sub(published.sent_at_ns);
                    self.stats.plant_rtt_ns.record(rtt);
                    rtt
                } else {
                    0
                };
                self.pending = Some(s);
                return rtt;
            }
            if monotonic_ns() >= window_end {
                return 0;
            }
            std::hint::spin_loop();
        }
    }

    /// Phase 6: everything after the deadline-critical part.
    fn bookkeeping(
        &mut self,
        inputs: &Inputs,
        out: &TickOutput<N>,
        published: &Published,
        rtt_ns: u64,
        wake_error_ns: u64,
    ) {
        let compute_ns = published.done_ns - inputs.t0_ns;
        self.stats.compute_ns.record(compute_ns);
        if let Some(stamp) = self.stamps.get(self.tick)
            && out.state == DaemonState::Tracking
        {
            self.stats
                .setpoint_age_ns
                .record(inputs.woke_ns.saturating_sub(stamp));
        }
        self.publish_arm_state(out.state);
        self.copy_core_counters(inputs.woke_ns);
        let timing = RecordTiming {
            woke_ns: inputs.woke_ns,
            wake_error_ns,
            compute_ns,
            plant_rtt_ns: rtt_ns,
        };
        let record = self.tick_record(out, &timing);
        if self.ch.records.try_send(record).is_err() {
            self.stats.counters.records_dropped += 1;
        }
        self.send_replay_entries();
        if let Ok(mut buf) = self.ch.snapshot_requests.try_recv() {
            buf.copy_from(&self.stats);
            let _ = self.ch.snapshots.try_send(buf);
        }
    }

    /// The arm state for clients, once a plant has been seen.
    fn publish_arm_state(&mut self, state: DaemonState) {
        let Some(p) = self.core.last_plant() else {
            return;
        };
        self.arm_seq += 1;
        let mut arm_state = ArmState {
            version: MESSAGE_VERSION,
            daemon_state: state.code(),
            seq: self.arm_seq,
            tick: self.tick,
            stamp_ns: monotonic_ns(),
            q_rad: to_wire::<N>(&p.q_rad.into()),
            qdot_rad_s: to_wire::<N>(&p.qdot_rad_s.into()),
            tau_nm: to_wire(&self.last_tau),
            ..ArmState::default()
        };
        arm_state.set_arm(&self.cfg.arm);
        let _ = self.ports.arm_state.publish(&arm_state);
    }

    /// The core's counters into the loop's statistics.
    fn copy_core_counters(&mut self, woke_ns: u64) {
        let c = *self.core.counters();
        let counters = &mut self.stats.counters;
        counters.ticks = self.tick;
        counters.setpoints_accepted = c.setpoints_accepted;
        counters.setpoints_rejected = c.setpoints_rejected.iter().sum();
        counters.last_setpoint_reject = c.last_reject.map_or(0, |r| r.code());
        counters.faults = self.core.safety().faults_total();
        counters.plant_late = c.plant_late;
        counters.setpoint_underruns = c.setpoint_underruns;
        counters.uptime_ns = woke_ns - self.start_ns;
    }

    /// The tick as the supervisor sees it.
    fn tick_record(&self, out: &TickOutput<N>, timing: &RecordTiming) -> TickRecord<N> {
        let plant = self.core.last_plant();
        TickRecord {
            tick: self.tick,
            woke_ns: timing.woke_ns,
            state: out.state.code(),
            fault: self.core.safety().reason().code(),
            q_rad: plant.map_or([0.0; N], |p| p.q_rad.into()),
            qdot_rad_s: plant.map_or([0.0; N], |p| p.qdot_rad_s.into()),
            q_d_rad: out.reference.q_rad.into(),
            qdot_d_rad_s: out.reference.qdot_rad_s.into(),
            e1_rad: out.control.map_or([0.0; N], |c| c.e1_rad.into()),
            tau_nm: self.last_tau,
            compensation_nm: out.control.map_or([0.0; N], |c| c.compensation_nm.into()),
            // O(N) running sums kept by the CMAC: cheap enough for every tick.
            weight_norms: self.core.controller().cmac().column_norms_tracked().into(),
            wake_error_ns: timing.wake_error_ns,
            compute_ns: timing.compute_ns,
            plant_rtt_ns: timing.plant_rtt_ns,
            plant_silent_ticks: self.core.plant_silent_ticks(),
            plant_mismatch: self.plant_mismatch.code(),
            client_mismatch: self.client_mismatch.code(),
        }
    }

    /// The tick's replay entries to the supervisor (drops counted).
    fn send_replay_entries(&mut self) {
        if let Some(tx) = &self.ch.replay {
            for e in self.entries.drain(..) {
                if tx.try_send(e).is_err() {
                    self.stats.counters.replay_dropped += 1;
                }
            }
        }
    }

    /// What the warm tick touches while the hybrid wait spins: the controller's dry run for
    /// the coming tick and the buffers the read-inputs phase polls. Reads only (the dry run is
    /// `&self` all the way down), so the tick that follows is the same with or without it.
    fn warm(&self) {
        std::hint::black_box(self.core.warm(self.tick + 1));
        let _ = std::hint::black_box(self.ports.state.has_messages());
        let _ = std::hint::black_box(self.ports.setpoints.has_messages());
        std::hint::black_box(self.ch.requests.is_empty());
    }

    /// Phase 1: wait for the deadline (warming, if configured); records wake-up error and
    /// period.
    fn wait(&mut self) -> (u64, u64) {
        let woke = if self.cfg.warm_tick {
            wait_until_warming(self.cfg.wait, self.deadline, || self.warm())
        } else {
            wait_until(self.cfg.wait, self.deadline)
        };
        let wake_error = woke.saturating_sub(self.deadline);
        self.stats.wake_error_ns.record(wake_error);
        self.stats.period_ns.record(woke - self.last_woke);
        self.last_woke = woke;
        (woke, wake_error)
    }

    /// Fault injection (`stall_after_ticks`): the loop hangs, the thread stays alive, until
    /// stopped — the supervisor's watchdog must notice.
    fn stall(&self) {
        while !self.shared.stop.load(Ordering::Relaxed) {
            lfd_rt::clock::sleep_until_ns(monotonic_ns() + 1_000_000);
        }
    }

    /// A controlled stop ends once the hold reference has come to rest (at most
    /// [`STOP_SETTLE_MAX_S`]), with one last braking command so the plant holds without
    /// waiting for its timeout. Returns whether the loop is done.
    fn stop_settled(&mut self, inputs: &Inputs, out: &TickOutput<N>) -> bool {
        if !inputs.stopping {
            return false;
        }
        self.stop_ticks += 1;
        let at_rest = out.reference.qdot_rad_s.iter().all(|v| *v == 0.0);
        if !(at_rest || self.stop_ticks > self.cfg.stop_settle_ticks()) {
            return false;
        }
        // The newest state of lfdd's arm: a plant of another arm gets no command.
        let newest = self
            .pending
            .filter(|s| self.mismatch_of(s) == ArmMismatch::None)
            .or(inputs.fresh);
        if let Some(s) = newest {
            let _ = self.send_command(s.tick, true, [0.0; N]);
        }
        true
    }

    /// The next deadline; if a whole period was lost, skip ahead (counted) rather than burst.
    fn advance_deadline(&mut self) {
        let period = self.cfg.period_ns;
        self.deadline += period;
        let now = monotonic_ns();
        self.overrun_prev = now > self.deadline;
        if now > self.deadline + period {
            let behind = (now - self.deadline) / period;
            self.stats.counters.overruns += behind;
            self.deadline += behind * period;
        }
    }

    /// One tick, all phases; returns whether the loop is done.
    fn run_tick(&mut self) -> bool {
        let (woke, wake_error_ns) = self.wait();
        self.tick += 1;
        self.shared.heartbeat.store(self.tick, Ordering::Relaxed);
        if self.cfg.stall_after_ticks.is_some_and(|n| self.tick > n) {
            self.stall();
            return true;
        }
        let inputs = self.read_inputs(woke);
        let out = self.tick_core(&inputs);
        let published = self.publish(&inputs, &out);
        if published.done_ns > self.deadline + self.cfg.period_ns {
            self.stats.counters.deadline_misses += 1;
        }
        let rtt_ns = self.await_plant(&published);
        self.bookkeeping(&inputs, &out, &published, rtt_ns, wake_error_ns);
        if self.stop_settled(&inputs, &out) {
            return true;
        }
        self.advance_deadline();
        false
    }
}

impl<const N: usize> ArmedLoop<N> {
    /// The loop state around open ports, with every buffer allocated (the last allocation
    /// of the loop thread outside iceoryx2).
    fn new(
        cfg: LoopConfig,
        ports: Ports,
        core: LoopCore<N>,
        shared: Arc<LoopShared>,
        ch: LoopChannels<N>,
    ) -> Self {
        let buffer = core.params().setpoint_buffer;
        // A tick consumes at most: the requests, a hold, every setpoint it may take, the tick.
        let entries_per_tick = buffer + REQUESTS_PER_TICK_MAX + 2;
        let start_ns = monotonic_ns();
        ArmedLoop {
            deadline: start_ns + cfg.period_ns,
            last_woke: start_ns,
            cfg,
            ports,
            core,
            shared,
            ch,
            stats: Box::default(),
            stamps: StampRing::new(buffer),
            entries: Vec::with_capacity(entries_per_tick),
            counter: EntryCounter::default(),
            max_setpoints_per_tick: buffer,
            start_ns,
            tick: 0,
            command_seq: 0,
            arm_seq: 0,
            last_plant_seq: 0,
            pending: None,
            last_tau: [0.0; N],
            plant_mismatch: ArmMismatch::None,
            client_mismatch: ArmMismatch::None,
            overrun_prev: false,
            stop_ticks: 0,
        }
    }
}

/// Checks the configuration against the core and opens the ports.
fn prepare<const N: usize>(cfg: &LoopConfig) -> Result<(Ports, u64), LoopError> {
    if cfg.arm.joint_count as usize != N {
        return Err(LoopError::ArmJointCount {
            arm: cfg.arm.joint_count,
            core: N,
        });
    }
    open_ports(cfg)
}

/// Runs the loop of an `N`-joint arm on the calling thread until `shared.stop` is set and the
/// arm is held, then returns the final statistics. `armed_tx` receives the set-up outcome (or
/// the error) once.
pub fn run<const N: usize>(
    cfg: LoopConfig,
    core: LoopCore<N>,
    shared: Arc<LoopShared>,
    ch: LoopChannels<N>,
    armed_tx: Sender<Result<Armed, LoopError>>,
) -> Box<LoopStats> {
    let (ports, cleaned) = match prepare::<N>(&cfg) {
        Ok(p) => p,
        Err(e) => {
            let _ = armed_tx.send(Err(e));
            shared.finished.store(true, Ordering::SeqCst);
            return Box::default();
        }
    };
    let setup = cfg.realtime.apply();
    let mut l = ArmedLoop::new(cfg, ports, core, shared, ch);
    let _ = armed_tx.send(Ok(Armed {
        setup,
        cleaned_dead_nodes: cleaned,
    }));
    l.shared.armed.store(true, Ordering::SeqCst);
    // ---- armed: nothing below allocates ----
    while !l.run_tick() {}
    l.shared.finished.store(true, Ordering::SeqCst);
    l.stats
}
