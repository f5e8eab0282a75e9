//! The hard loop thread: iceoryx2 ports around [`LoopCore`], on an absolute-deadline clock.
//!
//! Set-up (allowed to allocate): node, ports, RT scheduling, memory lock. Then the loop is
//! armed and each tick does only: wait for the deadline, read the newest plant state, take
//! client setpoints, run the core, publish the command, poll for the plant's answer within a
//! bounded window, publish the arm state, record histograms, and hand a [`TickRecord`] to the
//! supervisor. No allocation, lock, I/O or logging after arming.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use crossbeam_channel::{Receiver, Sender};
use lfd_ipc::{
    ArmState, CommandFlags, ControlCommand, ControlReplyReason, IpcError, IpcService,
    MESSAGE_VERSION, PlantState, ServiceNames, Setpoint, Subscriber, Topic, TorqueCommand,
};
use lfd_rt::{RealtimeSetup, WaitStrategy, monotonic_ns, wait_until};

use crate::core::{LoopCore, PlantSample};
use crate::telemetry::{LoopStats, TickRecord};
use crate::{JointVector, N, Reference};

/// How the loop thread is run.
#[derive(Debug, Clone)]
pub struct LoopConfig {
    /// Service names under the prefix.
    pub names: ServiceNames,
    /// Node name for the loop's ports.
    pub node_name: String,
    /// Loop period.
    pub period_ns: u64,
    /// How the tick waits for its deadline.
    pub wait: WaitStrategy,
    /// How long after publishing a command the tick polls for the plant's answer.
    pub plant_wait_ns: u64,
    /// Scheduling set-up before arming.
    pub realtime: RealtimeSetup,
    /// Fault injection for the watchdog test: stop ticking (the thread stays alive) after this
    /// many ticks.
    pub stall_after_ticks: Option<u64>,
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

/// The loop side of the channels to the supervisor.
#[derive(Debug)]
pub struct LoopChannels {
    /// Per-tick records (lossy when the supervisor falls behind; drops are counted).
    pub records: Sender<TickRecord>,
    /// Empty snapshot buffers from the supervisor.
    pub snapshot_requests: Receiver<Box<LoopStats>>,
    /// Filled snapshots back to the supervisor.
    pub snapshots: Sender<Box<LoopStats>>,
    /// Control requests.
    pub requests: Receiver<LoopRequest>,
    /// Their answers.
    pub replies: Sender<LoopReply>,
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

fn to_vector(a: &[f64; N]) -> JointVector {
    JointVector::from_column_slice(a)
}

/// Setpoint client stamps by due tick, for the setpoint-age histogram.
struct StampRing {
    ticks: Box<[u64]>,
    stamps: Box<[u64]>,
}

impl StampRing {
    fn new(n: usize) -> Self {
        StampRing {
            ticks: vec![u64::MAX; n].into_boxed_slice(),
            stamps: vec![0; n].into_boxed_slice(),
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

/// Runs the loop on the calling thread until `shared.stop` is set and the arm is held, then
/// returns the final statistics. `armed_tx` receives the set-up outcome (or the error) once.
pub fn run(
    cfg: LoopConfig,
    mut core: LoopCore,
    shared: Arc<LoopShared>,
    ch: LoopChannels,
    armed_tx: Sender<Result<Armed, LoopError>>,
) -> Box<LoopStats> {
    let mut stats = Box::<LoopStats>::default();
    let (ports, cleaned) = match open_ports(&cfg) {
        Ok(p) => p,
        Err(e) => {
            let _ = armed_tx.send(Err(e));
            shared.finished.store(true, Ordering::SeqCst);
            return stats;
        }
    };
    let setup = cfg.realtime.apply();
    let mut stamps = StampRing::new(256);
    let _ = armed_tx.send(Ok(Armed {
        setup,
        cleaned_dead_nodes: cleaned,
    }));
    shared.armed.store(true, Ordering::SeqCst);

    // ---- armed: nothing below allocates ----
    let period = cfg.period_ns;
    let start_ns = monotonic_ns();
    let mut deadline = start_ns + period;
    let mut last_woke = start_ns;
    let mut tick: u64 = 0;
    let mut command_seq: u64 = 0;
    let mut arm_seq: u64 = 0;
    let mut last_plant_seq: u64 = 0;
    let mut pending: Option<PlantState> = None;
    let mut last_command_seq_sent: u64 = 0;
    let mut last_sent_ns: u64 = 0;
    let mut overrun_prev = false;
    let mut stop_ticks: u32 = 0;
    // The torque last sent: what the plant holds while a tick sends nothing.
    let mut last_tau = [0.0; N];

    loop {
        let woke = wait_until(cfg.wait, deadline);
        tick += 1;
        shared.heartbeat.store(tick, Ordering::Relaxed);
        if let Some(n) = cfg.stall_after_ticks
            && tick > n
        {
            // Fault injection: the loop hangs (the supervisor must notice).
            while !shared.stop.load(Ordering::Relaxed) {
                std::hint::spin_loop();
                lfd_rt::clock::sleep_until_ns(monotonic_ns() + 1_000_000);
            }
            break;
        }
        let wake_error = woke.saturating_sub(deadline);
        stats.wake_error_ns.record(wake_error);
        stats.period_ns.record(woke - last_woke);
        last_woke = woke;

        // Requests from the supervisor (reset, stats reset, stop).
        while let Ok(req) = ch.requests.try_recv() {
            let reason = match req.command {
                ControlCommand::Reset => match core.request_reset() {
                    Ok(()) => ControlReplyReason::Done,
                    Err(r) => r,
                },
                ControlCommand::StatsReset => {
                    stats.reset();
                    core.reset_timing_counters();
                    ControlReplyReason::Done
                }
                ControlCommand::Stop => {
                    shared.stop.store(true, Ordering::SeqCst);
                    ControlReplyReason::Done
                }
            };
            let _ = ch.replies.try_send(LoopReply {
                request_id: req.request_id,
                reason,
                state: core.state().code(),
                fault: core.safety().reason().code(),
            });
        }
        let stopping = shared.stop.load(Ordering::Relaxed);
        if stopping {
            core.request_hold();
        }

        // The newest plant state since the last tick.
        let t0 = monotonic_ns();
        if let Ok(Some(s)) = ports.state.receive_latest() {
            pending = Some(s);
        }
        let fresh = match pending.take() {
            Some(s) if s.seq != last_plant_seq => {
                last_plant_seq = s.seq;
                Some(s)
            }
            _ => None,
        };
        // A plant restarted (its seq starts again) is a new plant.
        let sample = fresh.map(|s| PlantSample {
            q_rad: to_vector(&s.q_rad),
            qdot_rad_s: to_vector(&s.qdot_rad_s),
        });

        // Client setpoints (bounded per tick; none taken while stopping).
        for _ in 0..if stopping { 0 } else { 64 } {
            match ports.setpoints.receive() {
                Ok(Some(sp)) => {
                    let r = Reference {
                        q_rad: to_vector(&sp.q_d_rad),
                        qdot_rad_s: to_vector(&sp.qdot_d_rad_s),
                        qddot_rad_s2: to_vector(&sp.qddot_d_rad_s2),
                    };
                    let last = sp.setpoint_flags().contains(lfd_ipc::SetpointFlags::FINAL);
                    if core.offer_setpoint(sp.tick, r, last, tick).is_ok() {
                        stamps.put(sp.tick, sp.client_stamp_ns);
                    }
                }
                Ok(None) => break,
                Err(_) => {
                    // Wrong version: counted as a rejection by the core's view of the stream.
                    continue;
                }
            }
        }

        let out = core.tick(tick, woke, sample.as_ref(), overrun_prev);
        if let Some(stamp) = stamps.get(tick)
            && out.state == lfd_ipc::DaemonState::Tracking
        {
            stats.setpoint_age_ns.record(woke.saturating_sub(stamp));
        }
        let mut sent = false;
        if out.publish
            && let Some(s) = fresh
        {
            command_seq += 1;
            let mut flags = CommandFlags::EMPTY;
            flags.set(CommandFlags::BRAKE, out.brake);
            let sent_at = monotonic_ns();
            let cmd = TorqueCommand {
                version: MESSAGE_VERSION,
                flags: flags.0,
                seq: command_seq,
                tick: s.tick,
                sent_at_ns: sent_at,
                tau_nm: out.tau_nm.into(),
            };
            sent = ports.command.publish(&cmd).is_ok();
            if sent {
                let _ = ports.command_event.notify();
                last_tau = cmd.tau_nm;
            }
            last_command_seq_sent = command_seq;
            last_sent_ns = sent_at;
        }
        let t_done = monotonic_ns();
        stats.compute_ns.record(t_done - t0);
        let next_deadline = deadline + period;
        if t_done > next_deadline {
            stats.counters.deadline_misses += 1;
        }

        // Poll for the plant's answer within the window (lockstep: it comes in µs).
        let mut rtt = 0;
        if sent {
            let window_end = t_done + cfg.plant_wait_ns;
            loop {
                if let Ok(Some(s)) = ports.state.receive_latest() {
                    let now = monotonic_ns();
                    if s.command_seq == last_command_seq_sent {
                        rtt = now.saturating_sub(last_sent_ns);
                        stats.plant_rtt_ns.record(rtt);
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

        // Republish the arm state for clients.
        if let Some(p) = core.last_plant() {
            arm_seq += 1;
            let _ = ports.arm_state.publish(&ArmState {
                version: MESSAGE_VERSION,
                daemon_state: out.state.code(),
                seq: arm_seq,
                tick,
                stamp_ns: monotonic_ns(),
                q_rad: p.q_rad.into(),
                qdot_rad_s: p.qdot_rad_s.into(),
                tau_nm: last_tau,
            });
        }

        // Counters and the record for the supervisor.
        let c = core.counters();
        stats.counters.ticks = tick;
        stats.counters.setpoints_accepted = c.setpoints_accepted;
        stats.counters.setpoints_rejected = c.setpoints_rejected.iter().sum();
        stats.counters.last_setpoint_reject = c.last_reject.map_or(0, |r| r.code());
        stats.counters.faults = core.safety().faults_total();
        stats.counters.plant_late = c.plant_late;
        stats.counters.setpoint_underruns = c.setpoint_underruns;
        stats.counters.uptime_ns = woke - start_ns;
        // O(N) running sums kept by the CMAC: cheap enough for every tick.
        let weight_norms: [f64; N] = core.controller().cmac().column_norms_tracked().into();
        let q = core.last_plant().map_or([0.0; N], |p| p.q_rad.into());
        let record = TickRecord {
            tick,
            woke_ns: woke,
            state: out.state.code(),
            fault: core.safety().reason().code(),
            q_rad: q,
            q_d_rad: out.reference.q_rad.into(),
            e1_rad: out.control.map_or([0.0; N], |c| c.e1_rad.into()),
            tau_nm: last_tau,
            compensation_nm: out.control.map_or([0.0; N], |c| c.compensation_nm.into()),
            weight_norms,
            wake_error_ns: wake_error,
            compute_ns: t_done - t0,
            plant_rtt_ns: rtt,
        };
        if ch.records.try_send(record).is_err() {
            stats.counters.records_dropped += 1;
        }
        if let Ok(mut buf) = ch.snapshot_requests.try_recv() {
            buf.copy_from(&stats);
            let _ = ch.snapshots.try_send(buf);
        }

        // A controlled stop ends once the hold reference has come to rest (at most 2 s), with
        // one last braking command so the plant holds without waiting for its timeout.
        if stopping {
            stop_ticks += 1;
            let at_rest = out.reference.qdot_rad_s.iter().all(|v| *v == 0.0);
            if at_rest || stop_ticks > 2000 {
                if let Some(s) = pending.or(fresh) {
                    command_seq += 1;
                    let _ = ports.command.publish(&TorqueCommand {
                        version: MESSAGE_VERSION,
                        flags: CommandFlags::BRAKE.0,
                        seq: command_seq,
                        tick: s.tick,
                        sent_at_ns: monotonic_ns(),
                        tau_nm: [0.0; N],
                    });
                }
                break;
            }
        }

        // Next deadline; if a whole period was lost, skip ahead (counted) rather than burst.
        deadline = next_deadline;
        let now = monotonic_ns();
        overrun_prev = now > deadline;
        if now > deadline + period {
            let behind = (now - deadline) / period;
            stats.counters.overruns += behind;
            deadline += behind * period;
        }
    }
    shared.finished.store(true, Ordering::SeqCst);
    stats
}
