//! The non-real-time side of `lfdd`: signals, systemd notification, status at 10 Hz, answers
//! to `lfdctl`, telemetry and snapshot files, and every tick record republished on
//! `<prefix>/telemetry` for recorders (`lfd-foxglove`) while one subscribes. It talks to the loop thread only through
//! atomics and bounded channels, polling with `try_recv` (it never blocks the loop).
//!
//! `lfdctl`'s control requests arrive on the iceoryx2 request-response service
//! `<prefix>/control`. The supervisor forwards each one to the loop as a [`LoopRequest`]
//! carrying a local id, keeps the iceoryx2 request until the loop's [`LoopReply`] with that id
//! comes back (a tick later) and answers it then; the loop thread never touches the
//! request-response ports.

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crossbeam_channel::{Receiver, Sender};
use lfd_ipc::{
    ActiveRequest, ArmIdentity, ArmMessage, ArmMismatch, ControlReply, ControlReplyReason,
    ControlRequest, DaemonState, DaemonStatus, FaultReason, IpcError, IpcService, LoopTelemetry,
    MESSAGE_VERSION, Server, ServiceNames,
};
use lfd_rt::notify::Notifier;
use lfd_rt::{LatencySummary, monotonic_ns};

use lfd_loop::replay::{LogEntry, LogHeader};

use crate::record::ReplayRecorder;
use crate::report::{TelemetryWriter, write_snapshot};
use crate::rt_loop::{self, LoopReply, LoopRequest, LoopShared};
use crate::telemetry::{LoopStats, TickRecord};

/// How the supervisor of an `N`-joint arm's loop runs.
#[derive(Debug, Clone)]
pub struct SupervisorConfig<const N: usize> {
    /// Service names under the prefix.
    pub names: ServiceNames,
    /// Node name for the supervisor's ports.
    pub node_name: String,
    /// lfdd's arm, stamped on every status.
    pub arm: ArmIdentity,
    /// Status publication rate.
    pub status_rate_hz: f64,
    /// Where snapshots, final statistics and telemetry go.
    pub state_dir: PathBuf,
    /// Telemetry decimation (0: off).
    pub telemetry_every_ticks: u32,
    /// The replay log's header, size bound (bytes) and earlier logs kept; `None`: no log.
    pub replay: Option<(LogHeader<N>, u64, u32)>,
}

/// The supervisor side of the channels.
#[derive(Debug)]
pub struct SupervisorChannels<const N: usize> {
    /// Per-tick records.
    pub records: Receiver<TickRecord<N>>,
    /// Empty buffers to the loop.
    pub snapshot_requests: Sender<Box<LoopStats>>,
    /// Filled snapshots from the loop.
    pub snapshots: Receiver<Box<LoopStats>>,
    /// Requests to the loop.
    pub requests: Sender<LoopRequest>,
    /// The loop's answers.
    pub replies: Receiver<LoopReply>,
    /// The inputs the core consumed, for the replay log.
    pub replay: Option<Receiver<LogEntry<N>>>,
}

/// What the daemon did, for the exit message.
#[derive(Debug)]
pub struct FinalReport {
    /// Final statistics.
    pub stats: Box<LoopStats>,
    /// Where they were written.
    pub state_dir: PathBuf,
    /// Problems writing files (reported, not fatal).
    pub write_errors: Vec<String>,
}

fn ipc_summary(s: &LatencySummary) -> lfd_ipc::LatencySummary {
    lfd_ipc::LatencySummary {
        count: s.count,
        p50_ns: s.p50,
        p90_ns: s.p90,
        p99_ns: s.p99,
        p999_ns: s.p999,
        p9999_ns: s.p9999,
        max_ns: s.max,
    }
}

/// The status `lfdctl status` shows: state and mismatches of the latest tick, counters and
/// histograms of the latest snapshot, stamped with lfdd's arm.
pub fn status_message<const N: usize>(
    seq: u64,
    arm: &ArmIdentity,
    stats: &LoopStats,
    last: &TickRecord<N>,
) -> DaemonStatus {
    let c = &stats.counters;
    let mut status = DaemonStatus {
        version: MESSAGE_VERSION,
        state: last.state,
        fault: last.fault,
        last_setpoint_reject: c.last_setpoint_reject,
        plant_mismatch: last.plant_mismatch,
        client_mismatch: last.client_mismatch,
        plant_states_refused: c.plant_states_refused,
        setpoints_refused_arm: c.setpoints_refused_arm,
        seq,
        stamp_ns: monotonic_ns(),
        ticks: c.ticks,
        uptime_ns: c.uptime_ns,
        deadline_misses: c.deadline_misses,
        overruns: c.overruns,
        setpoints_received: c.setpoints_accepted,
        setpoints_rejected: c.setpoints_rejected,
        faults: c.faults,
        wake_error: ipc_summary(&stats.wake_error_ns.summary()),
        compute: ipc_summary(&stats.compute_ns.summary()),
        plant_rtt: ipc_summary(&stats.plant_rtt_ns.summary()),
        period: ipc_summary(&stats.period_ns.summary()),
        setpoint_age: ipc_summary(&stats.setpoint_age_ns.summary()),
        ..DaemonStatus::default()
    };
    status.set_arm(arm);
    status
}

/// `r` as published on `<prefix>/telemetry`: the first `N` joints of each array, stamped with
/// lfdd's arm and the publication counter `seq`.
pub fn telemetry_message<const N: usize>(
    seq: u64,
    arm: &ArmIdentity,
    records_dropped: u64,
    r: &TickRecord<N>,
) -> LoopTelemetry {
    let wire = |a: &[f64; N]| {
        let mut out = [0.0; lfd_ipc::MAX_JOINTS];
        out[..N].copy_from_slice(a);
        out
    };
    let mut msg = LoopTelemetry {
        version: MESSAGE_VERSION,
        state: r.state,
        fault: r.fault,
        plant_mismatch: r.plant_mismatch,
        client_mismatch: r.client_mismatch,
        seq,
        tick: r.tick,
        woke_ns: r.woke_ns,
        wake_error_ns: r.wake_error_ns,
        compute_ns: r.compute_ns,
        plant_rtt_ns: r.plant_rtt_ns,
        plant_silent_ticks: r.plant_silent_ticks,
        records_dropped,
        q_rad: wire(&r.q_rad),
        qdot_rad_s: wire(&r.qdot_rad_s),
        q_d_rad: wire(&r.q_d_rad),
        qdot_d_rad_s: wire(&r.qdot_d_rad_s),
        e1_rad: wire(&r.e1_rad),
        tau_nm: wire(&r.tau_nm),
        compensation_nm: wire(&r.compensation_nm),
        weight_norms: wire(&r.weight_norms),
        ..LoopTelemetry::default()
    };
    msg.set_arm(arm);
    msg
}

fn state_name(code: u32) -> &'static str {
    DaemonState::try_from(code).map_or("unknown", |s| s.as_str())
}

fn mismatch_name(code: u32) -> &'static str {
    ArmMismatch::try_from(code).map_or("unknown", |m| m.as_str())
}

/// The arm mismatches last logged, so that each change is one line on stderr (the loop
/// thread never logs).
#[derive(Debug, Default)]
struct ArmWarnings {
    plant: u32,
    client: u32,
}

impl ArmWarnings {
    fn update<const N: usize>(&mut self, arm: &ArmIdentity, last: &TickRecord<N>) {
        let joints = arm.joint_count;
        log_change(
            &mut self.plant,
            last.plant_mismatch,
            "plant",
            "plant states",
            joints,
        );
        log_change(
            &mut self.client,
            last.client_mismatch,
            "client",
            "setpoints",
            joints,
        );
    }
}

/// One line when a peer's mismatch code changes from the one `logged`.
fn log_change(logged: &mut u32, now: u32, peer: &str, messages: &str, joints: u32) {
    if now == *logged {
        return;
    }
    *logged = now;
    if now == ArmMismatch::None.code() {
        eprintln!("lfdd: the {peer}'s arm matches again");
    } else {
        eprintln!(
            "lfdd: warning: refusing {messages} of another arm ({}; lfdd runs {joints} joints)",
            mismatch_name(now)
        );
    }
}

/// The files the supervisor writes while the loop runs: telemetry and the replay log. A write
/// error disables the file (reported); the loop is never affected.
struct Files<const N: usize> {
    telemetry: Option<TelemetryWriter<N>>,
    recorder: Option<ReplayRecorder<N>>,
    write_errors: Vec<String>,
}

impl<const N: usize> Files<N> {
    fn open(cfg: &SupervisorConfig<N>) -> Self {
        let mut write_errors = Vec::new();
        let telemetry = (cfg.telemetry_every_ticks > 0)
            .then(|| TelemetryWriter::create(&cfg.state_dir, cfg.telemetry_every_ticks))
            .and_then(|r| {
                r.map_err(|e| write_errors.push(format!("telemetry disabled: {e}")))
                    .ok()
            });
        let recorder = cfg.replay.as_ref().and_then(|(header, max_bytes, kept)| {
            ReplayRecorder::create(&cfg.state_dir, header, *max_bytes, *kept)
                .map_err(|e| write_errors.push(format!("replay log disabled: {e}")))
                .ok()
        });
        Files {
            telemetry,
            recorder,
            write_errors,
        }
    }

    fn record(&mut self, r: &TickRecord<N>, start_ns: u64) {
        if let Some(w) = self.telemetry.as_mut()
            && let Err(e) = w.record(r, start_ns)
        {
            self.write_errors
                .push(format!("telemetry write failed, disabled: {e}"));
            self.telemetry = None;
        }
    }

    /// Moves every waiting replay entry into the log file.
    fn drain_replay(&mut self, rx: &Option<Receiver<LogEntry<N>>>) {
        let Some(rx) = rx else { return };
        while let Ok(e) = rx.try_recv() {
            if let Some(r) = self.recorder.as_mut()
                && let Err(err) = r.push(&e)
            {
                self.write_errors
                    .push(format!("replay log write failed, disabled: {err}"));
                self.recorder = None;
            }
        }
    }

    /// Bounded loss even on SIGKILL: what has gathered reaches the kernel every second.
    fn flush(&mut self) {
        if let Some(w) = self.telemetry.as_mut()
            && let Err(e) = w.flush()
        {
            self.write_errors
                .push(format!("telemetry flush failed, disabled: {e}"));
            self.telemetry = None;
        }
        if let Some(r) = self.recorder.as_mut()
            && let Err(e) = r.flush()
        {
            self.write_errors
                .push(format!("replay log write failed, disabled: {e}"));
            self.recorder = None;
        }
    }

    /// On exit: the replay log's bound reported and both files synced to the disk.
    fn sync(&mut self, stats: &mut LoopStats) {
        if let Some(r) = self.recorder.as_mut() {
            stats.counters.replay_dropped += r.dropped_at_bound;
            if r.dropped_at_bound > 0 {
                self.write_errors.push(format!(
                    "replay log {} reached its size bound; {} later inputs not recorded",
                    r.path().display(),
                    r.dropped_at_bound
                ));
            }
            if let Err(e) = r.sync() {
                self.write_errors.push(format!("replay log flush: {e}"));
            }
        }
        if let Some(w) = self.telemetry.as_mut()
            && let Err(e) = w.sync()
        {
            self.write_errors.push(format!("telemetry flush: {e}"));
        }
    }
}

/// Control requests handed to the loop, by local id, until its reply comes back.
struct InLoop {
    requests: Vec<(u64, ActiveRequest<IpcService, ControlRequest>)>,
    next_id: u64,
}

impl InLoop {
    fn new() -> Self {
        InLoop {
            requests: Vec::with_capacity(rt_loop::REQUESTS_PER_TICK_MAX),
            next_id: 0,
        }
    }

    /// Control requests from lfdctl to the loop; an unknown command is answered at once.
    fn forward(
        &mut self,
        control: &Server<IpcService, ControlRequest>,
        to_loop: &Sender<LoopRequest>,
        state: u32,
        fault: u32,
    ) {
        while let Ok(Some(req)) = control.receive() {
            let Ok(command) = req.request().command() else {
                let _ = req.respond(&ControlReply::new(
                    ControlReplyReason::UnknownCommand,
                    DaemonState::try_from(state).unwrap_or(DaemonState::WaitingForPlant),
                    FaultReason::try_from(fault).unwrap_or(FaultReason::None),
                    monotonic_ns(),
                ));
                continue;
            };
            self.next_id += 1;
            let loop_request = LoopRequest {
                request_id: self.next_id,
                command,
            };
            // A full channel drops the request unanswered, as the loop would not see it this
            // tick either; lfdctl then reports that lfdd did not answer.
            if to_loop.try_send(loop_request).is_ok() {
                self.requests.push((self.next_id, req));
            }
        }
    }

    /// The loop's replies back to their requesters.
    fn answer(&mut self, replies: &Receiver<LoopReply>) {
        while let Ok(r) = replies.try_recv() {
            if let Some(i) = self.requests.iter().position(|(id, _)| *id == r.request_id) {
                let (_, req) = self.requests.swap_remove(i);
                let _ = req.respond(&ControlReply {
                    version: MESSAGE_VERSION,
                    reason: r.reason.code(),
                    state: r.state,
                    fault: r.fault,
                    stamp_ns: monotonic_ns(),
                });
            }
        }
        // A requester that gave up (lfdctl timed out or exited) needs no answer; a reply the
        // loop could not send must not keep its request forever.
        self.requests.retain(|(_, req)| req.is_connected());
    }
}

/// When the supervisor's periodic duties are next due.
struct Schedule {
    status_period: Duration,
    watchdog: Option<Duration>,
    next_status: Instant,
    next_snapshot: Instant,
    next_file: Instant,
    next_watchdog: Instant,
}

impl Schedule {
    fn new(status_rate_hz: f64) -> Self {
        let now = Instant::now();
        Schedule {
            status_period: Duration::from_secs_f64(1.0 / status_rate_hz),
            watchdog: Notifier::watchdog_interval().map(|d| d / 2),
            next_status: now,
            next_snapshot: now,
            next_file: now + Duration::from_secs(1),
            next_watchdog: now,
        }
    }

    /// Whether `next` has come (and moves it one `interval` on from `now`).
    fn due(now: Instant, next: &mut Instant, interval: Duration) -> bool {
        if now < *next {
            return false;
        }
        *next = now + interval;
        true
    }
}

/// The supervisor's state between its 2 ms rounds.
struct Supervisor<'a, const N: usize> {
    cfg: SupervisorConfig<N>,
    shared: Arc<LoopShared>,
    ch: SupervisorChannels<N>,
    notifier: &'a Notifier,
    status_pub: lfd_ipc::Publisher<IpcService, DaemonStatus>,
    telemetry_pub: lfd_ipc::Publisher<IpcService, LoopTelemetry>,
    telemetry_seq: u64,
    control: Server<IpcService, ControlRequest>,
    in_loop: InLoop,
    files: Files<N>,
    // Two snapshot buffers circulate; allocated here, never on the loop. Boxed because each
    // travels to the loop thread and back by pointer, not by copy.
    #[expect(
        clippy::vec_box,
        reason = "the boxes circulate through the snapshot channels"
    )]
    spare: Vec<Box<LoopStats>>,
    latest_stats: Box<LoopStats>,
    last: TickRecord<N>,
    arm_warnings: ArmWarnings,
    start_ns: u64,
    schedule: Schedule,
    last_heartbeat: u64,
    status_seq: u64,
    last_state_text: String,
}

impl<const N: usize> Supervisor<'_, N> {
    /// A stop signal asks the loop for a controlled stop, once.
    fn handle_signal(&self) {
        if let Some(sig) = lfd_rt::signals::stop_requested()
            && !self.shared.stop.load(Ordering::Relaxed)
        {
            self.shared.stop.store(true, Ordering::SeqCst);
            let _ = self.notifier.notify("STOPPING=1");
            eprintln!("lfdd: signal {sig}: stopping (holding the arm, writing reports)");
        }
    }

    /// Every waiting record: kept as the latest, written to telemetry, republished.
    fn drain_records(&mut self) {
        // Checked once a round: with no recorder connected the records cost nothing more.
        let publish = self.telemetry_pub.subscriber_count() > 0;
        while let Ok(r) = self.ch.records.try_recv() {
            self.files.record(&r, self.start_ns);
            if publish {
                self.publish_telemetry(&r);
            }
            self.last = r;
        }
    }

    /// Records; replay entries; snapshots.
    fn drain_loop_channels(&mut self) {
        self.drain_records();
        self.arm_warnings.update(&self.cfg.arm, &self.last);
        self.files.drain_replay(&self.ch.replay);
        while let Ok(s) = self.ch.snapshots.try_recv() {
            self.latest_stats.copy_from(&s);
            self.spare.push(s);
        }
    }

    /// One record on `<prefix>/telemetry`; a failed send is dropped like a lost sample (the
    /// `seq` gap tells the recorder).
    fn publish_telemetry(&mut self, r: &TickRecord<N>) {
        self.telemetry_seq += 1;
        let dropped = self.latest_stats.counters.records_dropped;
        let msg = telemetry_message(self.telemetry_seq, &self.cfg.arm, dropped, r);
        let _ = self.telemetry_pub.publish(&msg);
    }

    fn publish_status(&mut self, stats_final: Option<&LoopStats>) {
        self.status_seq += 1;
        let stats = stats_final.unwrap_or(&self.latest_stats);
        let status = status_message(self.status_seq, &self.cfg.arm, stats, &self.last);
        let _ = self.status_pub.publish(&status);
    }

    /// Status at its rate, with a histogram snapshot asked for once a second (the copy runs
    /// on the loop thread) and systemd told of state changes.
    fn status_round(&mut self, now: Instant) {
        let period = self.schedule.status_period;
        if !Schedule::due(now, &mut self.schedule.next_status, period) {
            return;
        }
        if now >= self.schedule.next_snapshot
            && let Some(buf) = self.spare.pop()
        {
            self.schedule.next_snapshot = now + Duration::from_secs(1);
            if let Err(crossbeam_channel::TrySendError::Full(b)) =
                self.ch.snapshot_requests.try_send(buf)
            {
                self.spare.push(b);
            }
        }
        self.publish_status(None);
        let text = format!(
            "STATUS={} fault={} ticks={} misses={}",
            state_name(self.last.state),
            FaultReason::try_from(self.last.fault).map_or("unknown", |f| f.as_str()),
            self.latest_stats.counters.ticks,
            self.latest_stats.counters.deadline_misses
        );
        if text != self.last_state_text {
            let _ = self.notifier.notify(&text);
            self.last_state_text = text;
        }
    }

    /// Only a loop that still ticks keeps systemd's watchdog fed.
    fn watchdog_round(&mut self, now: Instant) {
        let Some(interval) = self.schedule.watchdog else {
            return;
        };
        if Schedule::due(now, &mut self.schedule.next_watchdog, interval) {
            let hb = self.shared.heartbeat.load(Ordering::Relaxed);
            if hb != self.last_heartbeat {
                let _ = self.notifier.notify("WATCHDOG=1");
                self.last_heartbeat = hb;
            }
        }
    }

    /// Once a second: files flushed and the statistics snapshot rewritten.
    fn file_round(&mut self, now: Instant) {
        if !Schedule::due(now, &mut self.schedule.next_file, Duration::from_secs(1)) {
            return;
        }
        self.files.flush();
        let (state, fault) = (self.last.state, self.last.fault);
        if let Err(e) = write_snapshot(&self.cfg.state_dir, &self.latest_stats, state, fault, false)
            && self.files.write_errors.len() < 10
        {
            self.files.write_errors.push(format!("snapshot: {e}"));
        }
    }

    /// One round of every duty; returns whether the loop has finished.
    fn round(&mut self) -> bool {
        self.handle_signal();
        self.drain_loop_channels();
        let (state, fault) = (self.last.state, self.last.fault);
        self.in_loop
            .forward(&self.control, &self.ch.requests, state, fault);
        self.in_loop.answer(&self.ch.replies);
        let now = Instant::now();
        self.status_round(now);
        self.watchdog_round(now);
        self.file_round(now);
        self.shared.finished.load(Ordering::SeqCst)
    }

    /// After the loop has finished: everything left drained, final statistics written and
    /// published.
    fn finish(mut self, loop_thread: JoinHandle<Box<LoopStats>>) -> FinalReport {
        let mut stats = loop_thread.join().unwrap_or_else(|_| {
            self.files
                .write_errors
                .push("the loop thread panicked; last snapshot kept".to_owned());
            self.latest_stats.clone()
        });
        self.files.drain_replay(&self.ch.replay);
        self.drain_records();
        self.files.sync(&mut stats);
        let (state, fault) = (self.last.state, self.last.fault);
        if let Err(e) = write_snapshot(&self.cfg.state_dir, &stats, state, fault, true) {
            self.files
                .write_errors
                .push(format!("final statistics: {e}"));
        }
        self.publish_status(Some(&stats));
        FinalReport {
            stats,
            state_dir: self.cfg.state_dir,
            write_errors: self.files.write_errors,
        }
    }
}

/// Runs until the loop has finished (after a signal or `lfdctl` stop), then writes the final
/// statistics and flushes telemetry.
pub fn run<const N: usize>(
    cfg: SupervisorConfig<N>,
    shared: Arc<LoopShared>,
    ch: SupervisorChannels<N>,
    loop_thread: JoinHandle<Box<LoopStats>>,
    notifier: &Notifier,
) -> Result<FinalReport, IpcError> {
    let node = lfd_ipc::create_node::<IpcService>(&cfg.node_name)?;
    let status_pub = lfd_ipc::open_publisher::<IpcService, DaemonStatus>(&node, &cfg.names)?;
    let telemetry_pub = lfd_ipc::open_publisher::<IpcService, LoopTelemetry>(&node, &cfg.names)?;
    let control = lfd_ipc::open_server::<IpcService, ControlRequest>(&node, &cfg.names)?;
    let mut sup = Supervisor {
        files: Files::open(&cfg),
        schedule: Schedule::new(cfg.status_rate_hz),
        cfg,
        shared,
        ch,
        notifier,
        status_pub,
        telemetry_pub,
        telemetry_seq: 0,
        control,
        in_loop: InLoop::new(),
        spare: vec![Box::default(), Box::default()],
        latest_stats: Box::default(),
        last: TickRecord::default(),
        arm_warnings: ArmWarnings::default(),
        start_ns: monotonic_ns(),
        last_heartbeat: 0,
        status_seq: 0,
        last_state_text: String::new(),
    };
    while !sup.round() {
        std::thread::sleep(Duration::from_millis(2));
    }
    Ok(sup.finish(loop_thread))
}
