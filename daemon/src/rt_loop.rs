//! The hard loop thread: lfdd's iceoryx2 ports around [`LoopCore`], on an absolute-deadline
//! clock, driven by the one tick driver [`TickDriver`].
//!
//! Set-up (allowed to allocate): node, ports, buffers, RT scheduling, memory lock. Then the
//! loop is armed and each tick runs in the driver's phases, these ports filling them in:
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
    ArmIdentity, ArmMessage, ArmMismatch, ArmState, ControlCommand, ControlReplyReason, IpcError,
    IpcService, MESSAGE_VERSION, ServiceNames, Setpoint, Subscriber, from_wire, to_wire,
};
use lfd_plant::PlantLink;
use lfd_rt::{RealtimeSetup, WaitStrategy, monotonic_ns, wait_until_warming};

use lfd_loop::replay::LogEntry;
use lfd_loop::{
    DaemonState, Flow, LoopCore, LoopEffect, LoopInput, PlantSample, Reference, Requests,
    TickDriver, TickLog, TickOutput, TickPorts, TickReport,
};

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

/// lfdd's iceoryx2 ports and what the loop keeps between ticks besides the core: the plant
/// link, the client's setpoints, the arm state for clients, the supervisor's channels and the
/// statistics, with every buffer allocated before arming.
struct DaemonPorts<const N: usize> {
    _node: iceoryx2::node::Node<IpcService>,
    plant: PlantLink,
    setpoints: Subscriber<IpcService, Setpoint>,
    arm_state: lfd_ipc::Publisher<IpcService, ArmState>,
    cfg: LoopConfig,
    shared: Arc<LoopShared>,
    ch: LoopChannels<N>,
    stats: Box<LoopStats>,
    stamps: StampRing,
    /// Setpoints taken from the subscriber per tick at most: the core's buffer holds no more.
    max_setpoints_per_tick: usize,
    start_ns: u64,
    arm_seq: u64,
    /// The torque last sent: what the plant holds while a tick sends nothing.
    last_tau: [f64; N],
    /// How the last setpoint received differed from lfdd's arm.
    client_mismatch: ArmMismatch,
    stop_ticks: u64,
    last_woke: u64,
    /// The tick's wake-up error, for its record.
    wake_error_ns: u64,
}

/// Opens the ports (the command publisher first: it is the single-daemon lock); returns the
/// node, the plant link, the setpoint subscriber, the arm-state publisher and the dead nodes
/// cleaned.
#[allow(clippy::type_complexity)]
fn open_ports(
    cfg: &LoopConfig,
) -> Result<
    (
        iceoryx2::node::Node<IpcService>,
        PlantLink,
        Subscriber<IpcService, Setpoint>,
        lfd_ipc::Publisher<IpcService, ArmState>,
        u64,
    ),
    LoopError,
> {
    let node = lfd_ipc::create_node::<IpcService>(&cfg.node_name)?;
    let cleaned = lfd_ipc::cleanup_dead_nodes(&node).cleaned;
    let plant = PlantLink::open(&node, &cfg.names, cfg.arm)?;
    let setpoints = lfd_ipc::open_subscriber::<IpcService, Setpoint>(&node, &cfg.names)?;
    let arm_state = lfd_ipc::open_publisher::<IpcService, ArmState>(&node, &cfg.names)?;
    Ok((node, plant, setpoints, arm_state, cleaned))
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

type Door<'a, const N: usize> = lfd_loop::Door<'a, N, LoopCore<N>>;

impl<const N: usize> DaemonPorts<N> {
    /// Answers one supervisor request (reset, stats reset, stop).
    fn answer_request(&mut self, req: LoopRequest, door: &mut Door<'_, N>) {
        let reason = match req.command {
            ControlCommand::Reset => match door.apply(LoopInput::Reset) {
                LoopEffect::Reset(Err(r)) => r,
                _ => ControlReplyReason::Done,
            },
            ControlCommand::StatsReset => {
                self.stats.reset();
                door.apply(LoopInput::ResetTimingCounters);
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
            state: door.core().state().code(),
            fault: door.core().safety().reason().code(),
        });
    }

    /// Offers one setpoint of lfdd's arm to the core; an accepted one's stamp is kept for the
    /// setpoint-age histogram.
    fn offer_setpoint(&mut self, sp: &Setpoint, tick: u64, door: &mut Door<'_, N>) {
        let input = LoopInput::Setpoint {
            due_tick: sp.tick,
            reference: Reference {
                q_rad: from_wire::<N>(&sp.q_d_rad).into(),
                qdot_rad_s: from_wire::<N>(&sp.qdot_d_rad_s).into(),
                qddot_rad_s2: from_wire::<N>(&sp.qddot_d_rad_s2).into(),
            },
            last_of_motion: sp.setpoint_flags().contains(lfd_ipc::SetpointFlags::FINAL),
            now_tick: tick,
        };
        if let LoopEffect::Setpoint(Ok(())) = door.apply(input) {
            self.stamps.put(sp.tick, sp.client_stamp_ns);
        }
    }

    /// What the warm tick touches besides the core's dry run: the buffers the read-inputs
    /// phase polls. Reads only, so the tick that follows is the same with or without it.
    fn warm_buffers(&self) {
        self.plant.warm();
        let _ = std::hint::black_box(self.setpoints.has_messages());
        std::hint::black_box(self.ch.requests.is_empty());
    }

    /// Fault injection (`stall_after_ticks`): the loop hangs, the thread stays alive, until
    /// stopped — the supervisor's watchdog must notice.
    fn stall(&self) {
        while !self.shared.stop.load(Ordering::Relaxed) {
            lfd_rt::clock::sleep_until_ns(monotonic_ns() + 1_000_000);
        }
    }

    /// The tick's timings into the histograms and counters.
    fn record_timing(&mut self, r: &TickReport<'_, N>) {
        self.stats.compute_ns.record(r.published_ns - r.read_ns);
        if let Some(rtt) = r.plant_rtt_ns {
            self.stats.plant_rtt_ns.record(rtt);
        }
        if r.deadline_missed {
            self.stats.counters.deadline_misses += 1;
        }
        if let Some(stamp) = self.stamps.get(r.tick)
            && r.output.state == DaemonState::Tracking
        {
            self.stats
                .setpoint_age_ns
                .record(r.start_ns.saturating_sub(stamp));
        }
    }

    /// The arm state for clients, once a plant has been seen.
    fn publish_arm_state(&mut self, core: &LoopCore<N>, state: DaemonState, tick: u64) {
        let Some(p) = core.last_plant() else {
            return;
        };
        self.arm_seq += 1;
        let mut arm_state = ArmState {
            version: MESSAGE_VERSION,
            daemon_state: state.code(),
            seq: self.arm_seq,
            tick,
            stamp_ns: monotonic_ns(),
            q_rad: to_wire::<N>(&p.q_rad.into()),
            qdot_rad_s: to_wire::<N>(&p.qdot_rad_s.into()),
            tau_nm: to_wire(&self.last_tau),
            ..ArmState::default()
        };
        arm_state.set_arm(&self.cfg.arm);
        let _ = self.arm_state.publish(&arm_state);
    }

    /// The core's counters into the loop's statistics.
    fn copy_core_counters(&mut self, core: &LoopCore<N>, tick: u64, start_ns: u64) {
        let c = *core.counters();
        let counters = &mut self.stats.counters;
        counters.ticks = tick;
        counters.setpoints_accepted = c.setpoints_accepted;
        counters.setpoints_rejected = c.setpoints_rejected.iter().sum();
        counters.last_setpoint_reject = c.last_reject.map_or(0, |r| r.code());
        counters.faults = core.safety().faults_total();
        counters.plant_late = c.plant_late;
        counters.setpoint_underruns = c.setpoint_underruns;
        counters.plant_states_refused = self.plant.refused();
        counters.uptime_ns = start_ns - self.start_ns;
    }

    /// The tick as the supervisor sees it.
    fn tick_record(&self, r: &TickReport<'_, N>, core: &LoopCore<N>) -> TickRecord<N> {
        let out = r.output;
        let plant = core.last_plant();
        TickRecord {
            tick: r.tick,
            woke_ns: r.start_ns,
            state: out.state.code(),
            fault: core.safety().reason().code(),
            q_rad: plant.map_or([0.0; N], |p| p.q_rad.into()),
            qdot_rad_s: plant.map_or([0.0; N], |p| p.qdot_rad_s.into()),
            q_d_rad: out.reference.q_rad.into(),
            qdot_d_rad_s: out.reference.qdot_rad_s.into(),
            e1_rad: out.control.map_or([0.0; N], |c| c.e1_rad.into()),
            tau_nm: self.last_tau,
            compensation_nm: out.control.map_or([0.0; N], |c| c.compensation_nm.into()),
            // O(N) running sums kept by the CMAC: cheap enough for every tick.
            weight_norms: core.controller().cmac().column_norms_tracked().into(),
            wake_error_ns: self.wake_error_ns,
            compute_ns: r.published_ns - r.read_ns,
            plant_rtt_ns: r.plant_rtt_ns.unwrap_or(0),
            plant_silent_ticks: core.plant_silent_ticks(),
            plant_mismatch: self.plant.mismatch().code(),
            client_mismatch: self.client_mismatch.code(),
        }
    }

    /// The tick's replay entries to the supervisor (drops counted).
    fn send_replay_entries(&mut self, log: &mut TickLog<N>) {
        self.stats.counters.replay_dropped += log.take_dropped();
        if let Some(tx) = &self.ch.replay {
            for e in log.drain() {
                if tx.try_send(e).is_err() {
                    self.stats.counters.replay_dropped += 1;
                }
            }
        }
    }

    /// A controlled stop ends once the hold reference has come to rest (at most
    /// [`STOP_SETTLE_MAX_S`]), with one last braking command so the plant holds without
    /// waiting for its timeout. Returns whether the loop is done.
    fn stop_settled(&mut self, r: &TickReport<'_, N>) -> bool {
        if !r.stopping {
            return false;
        }
        self.stop_ticks += 1;
        let at_rest = r.output.reference.qdot_rad_s.iter().all(|v| *v == 0.0);
        if !(at_rest || self.stop_ticks > self.cfg.stop_settle_ticks()) {
            return false;
        }
        // The newest state of lfdd's arm: a plant of another arm gets no command.
        if let Some(s) = self.plant.newest() {
            let _ = self.plant.send(s.tick, true, &[0.0; N]);
        }
        true
    }
}

impl<const N: usize> TickPorts<N, LoopCore<N>> for DaemonPorts<N> {
    fn now_ns(&self) -> u64 {
        monotonic_ns()
    }

    /// Waits (warming, if configured); records the sleep's wake-up error, the tick's start
    /// error and the period.
    fn wait(&mut self, deadline_ns: u64, warm: &dyn Fn()) -> u64 {
        let warm_tick = self.cfg.warm_tick;
        let woke = wait_until_warming(self.cfg.wait, deadline_ns, || {
            if warm_tick {
                warm();
                self.warm_buffers();
            }
        });
        if let Some(late) = woke.sleep_wake_error_ns {
            self.stats.sleep_wake_error_ns.record(late);
        }
        let start = woke.start_ns;
        self.wake_error_ns = start.saturating_sub(deadline_ns);
        self.stats.wake_error_ns.record(self.wake_error_ns);
        self.stats.period_ns.record(start - self.last_woke);
        self.last_woke = start;
        start
    }

    fn read_requests(&mut self, tick: u64, door: &mut Door<'_, N>) -> Requests {
        self.shared.heartbeat.store(tick, Ordering::Relaxed);
        if self.cfg.stall_after_ticks.is_some_and(|n| tick > n) {
            self.stall();
            return Requests::End;
        }
        while let Ok(req) = self.ch.requests.try_recv() {
            self.answer_request(req, door);
        }
        if self.shared.stop.load(Ordering::Relaxed) {
            Requests::Stopping
        } else {
            Requests::Run
        }
    }

    fn read_plant(&mut self) -> Option<PlantSample<N>> {
        let (q_rad, qdot_rad_s) = self.plant.read_joints::<N>()?;
        Some(lfd_loop::input::plant_sample(&q_rad, &qdot_rad_s))
    }

    /// Client setpoints, bounded per tick; those of another arm never reach the core.
    fn read_setpoints(&mut self, tick: u64, door: &mut Door<'_, N>) {
        for _ in 0..self.max_setpoints_per_tick {
            match self.setpoints.receive() {
                Ok(Some(sp)) => {
                    self.client_mismatch = self.plant.mismatch_of(&sp);
                    if self.client_mismatch == ArmMismatch::None {
                        self.offer_setpoint(&sp, tick, door);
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

    /// The command, answering this tick's plant state.
    fn publish(&mut self, out: &TickOutput<N>) -> Option<u64> {
        if !out.publish {
            return None;
        }
        let tau_nm: [f64; N] = out.tau_nm.into();
        let sent_at = self.plant.answer(out.brake, &tau_nm)?;
        self.last_tau = tau_nm;
        Some(sent_at)
    }

    fn await_answer(&mut self, sent_at_ns: u64, published_ns: u64) -> Option<u64> {
        self.plant
            .await_answer(sent_at_ns, published_ns + self.cfg.plant_wait_ns)
    }

    fn bookkeeping(
        &mut self,
        r: &TickReport<'_, N>,
        core: &LoopCore<N>,
        log: &mut TickLog<N>,
    ) -> Flow {
        self.record_timing(r);
        self.publish_arm_state(core, r.output.state, r.tick);
        self.copy_core_counters(core, r.tick, r.start_ns);
        let record = self.tick_record(r, core);
        if self.ch.records.try_send(record).is_err() {
            self.stats.counters.records_dropped += 1;
        }
        self.send_replay_entries(log);
        if let Ok(mut buf) = self.ch.snapshot_requests.try_recv() {
            buf.copy_from(&self.stats);
            let _ = self.ch.snapshots.try_send(buf);
        }
        if self.stop_settled(r) {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }

    fn next_deadline(&mut self, _deadline_ns: u64, skipped_periods: u64) -> Flow {
        self.stats.counters.overruns += skipped_periods;
        Flow::Continue
    }
}

/// Checks the configuration against the core and opens the ports.
fn prepare<const N: usize>(
    cfg: LoopConfig,
    shared: Arc<LoopShared>,
    ch: LoopChannels<N>,
    buffer: usize,
) -> Result<(DaemonPorts<N>, u64), LoopError> {
    if cfg.arm.joint_count as usize != N {
        return Err(LoopError::ArmJointCount {
            arm: cfg.arm.joint_count,
            core: N,
        });
    }
    let (node, plant, setpoints, arm_state, cleaned) = open_ports(&cfg)?;
    let ports = DaemonPorts {
        _node: node,
        plant,
        setpoints,
        arm_state,
        cfg,
        shared,
        ch,
        stats: Box::default(),
        stamps: StampRing::new(buffer),
        max_setpoints_per_tick: buffer,
        start_ns: 0,
        arm_seq: 0,
        last_tau: [0.0; N],
        client_mismatch: ArmMismatch::None,
        stop_ticks: 0,
        last_woke: 0,
        wake_error_ns: 0,
    };
    Ok((ports, cleaned))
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
    let buffer = core.params().setpoint_buffer;
    // A tick consumes at most: the requests, a hold, every setpoint it may take, the tick.
    let log = match ch.replay {
        Some(_) => TickLog::with_capacity(buffer + REQUESTS_PER_TICK_MAX + 2),
        None => TickLog::off(),
    };
    let (mut ports, cleaned) = match prepare::<N>(cfg, shared.clone(), ch, buffer) {
        Ok(p) => p,
        Err(e) => {
            let _ = armed_tx.send(Err(e));
            shared.finished.store(true, Ordering::SeqCst);
            return Box::default();
        }
    };
    let setup = ports.cfg.realtime.apply();
    let period_ns = ports.cfg.period_ns;
    let start_ns = monotonic_ns();
    (ports.start_ns, ports.last_woke) = (start_ns, start_ns);
    let mut driver = TickDriver::new(core, ports, log, period_ns, start_ns);
    let _ = armed_tx.send(Ok(Armed {
        setup,
        cleaned_dead_nodes: cleaned,
    }));
    shared.armed.store(true, Ordering::SeqCst);
    // ---- armed: nothing below allocates ----
    driver.run();
    shared.finished.store(true, Ordering::SeqCst);
    driver.into_parts().1.stats
}
