//! The non-real-time side of `lfdd`: signals, systemd notification, status at 10 Hz, answers
//! to `lfdctl`, telemetry and snapshot files. It talks to the loop thread only through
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
    ActiveRequest, ControlReply, ControlReplyReason, ControlRequest, DaemonState, DaemonStatus,
    FaultReason, IpcError, IpcService, MESSAGE_VERSION, ServiceNames,
};
use lfd_rt::notify::Notifier;
use lfd_rt::{LatencySummary, monotonic_ns};

use lfd_loop::replay::{LogEntry, LogHeader};

use crate::record::ReplayRecorder;
use crate::report::{TelemetryWriter, write_snapshot};
use crate::rt_loop::{self, LoopReply, LoopRequest, LoopShared};
use crate::telemetry::{LoopStats, TickRecord};

/// How the supervisor runs.
#[derive(Debug, Clone)]
pub struct SupervisorConfig {
    /// Service names under the prefix.
    pub names: ServiceNames,
    /// Node name for the supervisor's ports.
    pub node_name: String,
    /// Status publication rate.
    pub status_rate_hz: f64,
    /// Where snapshots, final statistics and telemetry go.
    pub state_dir: PathBuf,
    /// Telemetry decimation (0: off).
    pub telemetry_every_ticks: u32,
    /// The replay log's header, size bound (bytes) and earlier logs kept; `None`: no log.
    pub replay: Option<(LogHeader, u64, u32)>,
}

/// The supervisor side of the channels.
#[derive(Debug)]
pub struct SupervisorChannels {
    /// Per-tick records.
    pub records: Receiver<TickRecord>,
    /// Empty buffers to the loop.
    pub snapshot_requests: Sender<Box<LoopStats>>,
    /// Filled snapshots from the loop.
    pub snapshots: Receiver<Box<LoopStats>>,
    /// Requests to the loop.
    pub requests: Sender<LoopRequest>,
    /// The loop's answers.
    pub replies: Receiver<LoopReply>,
    /// The inputs the core consumed, for the replay log.
    pub replay: Option<Receiver<LogEntry>>,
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

fn status_message(seq: u64, stats: &LoopStats, last: &TickRecord) -> DaemonStatus {
    let c = &stats.counters;
    DaemonStatus {
        version: MESSAGE_VERSION,
        state: last.state,
        fault: last.fault,
        last_setpoint_reject: c.last_setpoint_reject,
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
    }
}

fn state_name(code: u32) -> &'static str {
    DaemonState::try_from(code).map_or("unknown", |s| s.as_str())
}

/// Moves every waiting replay entry into the log file; a write error disables the log
/// (reported), the loop is never affected.
fn drain_replay(
    rx: &Option<Receiver<LogEntry>>,
    recorder: &mut Option<ReplayRecorder>,
    write_errors: &mut Vec<String>,
) {
    let Some(rx) = rx else { return };
    while let Ok(e) = rx.try_recv() {
        if let Some(r) = recorder.as_mut()
            && let Err(err) = r.push(&e)
        {
            write_errors.push(format!("replay log write failed, disabled: {err}"));
            *recorder = None;
        }
    }
}

/// Runs until the loop has finished (after a signal or `lfdctl` stop), then writes the final
/// statistics and flushes telemetry.
pub fn run(
    cfg: SupervisorConfig,
    shared: Arc<LoopShared>,
    ch: SupervisorChannels,
    loop_thread: JoinHandle<Box<LoopStats>>,
    notifier: &Notifier,
) -> Result<FinalReport, IpcError> {
    let node = lfd_ipc::create_node::<IpcService>(&cfg.node_name)?;
    let status_pub = lfd_ipc::open_publisher::<IpcService, DaemonStatus>(&node, &cfg.names)?;
    let control = lfd_ipc::open_server::<IpcService, ControlRequest>(&node, &cfg.names)?;
    // Requests handed to the loop, by local id, until its reply comes back.
    let mut in_loop: Vec<(u64, ActiveRequest<IpcService, ControlRequest>)> =
        Vec::with_capacity(rt_loop::REQUESTS_PER_TICK_MAX);
    let mut next_request_id: u64 = 0;

    let mut write_errors = Vec::new();
    let mut telemetry = if cfg.telemetry_every_ticks > 0 {
        match TelemetryWriter::create(&cfg.state_dir, cfg.telemetry_every_ticks) {
            Ok(w) => Some(w),
            Err(e) => {
                write_errors.push(format!("telemetry disabled: {e}"));
                None
            }
        }
    } else {
        None
    };
    let mut recorder = match &cfg.replay {
        Some((header, max_bytes, kept)) => {
            match ReplayRecorder::create(&cfg.state_dir, header, *max_bytes, *kept) {
                Ok(r) => Some(r),
                Err(e) => {
                    write_errors.push(format!("replay log disabled: {e}"));
                    None
                }
            }
        }
        None => None,
    };
    // Two snapshot buffers circulate; allocated here, never on the loop.
    let mut spare: Vec<Box<LoopStats>> = vec![Box::default(), Box::default()];
    let mut latest_stats: Box<LoopStats> = Box::default();
    let mut last = TickRecord::default();
    let start_ns = monotonic_ns();
    let status_period = Duration::from_secs_f64(1.0 / cfg.status_rate_hz);
    let watchdog = Notifier::watchdog_interval().map(|d| d / 2);
    let mut next_status = Instant::now();
    let mut next_snapshot = Instant::now();
    let mut next_file = Instant::now() + Duration::from_secs(1);
    let mut next_watchdog = Instant::now();
    let mut last_heartbeat = 0;
    let mut status_seq = 0;
    let mut last_state_text = String::new();

    loop {
        if let Some(sig) = lfd_rt::signals::stop_requested()
            && !shared.stop.load(Ordering::Relaxed)
        {
            shared.stop.store(true, Ordering::SeqCst);
            let _ = notifier.notify("STOPPING=1");
            eprintln!("lfdd: signal {sig}: stopping (holding the arm, writing reports)");
        }
        // Records: keep the latest, write telemetry.
        while let Ok(r) = ch.records.try_recv() {
            if let Some(w) = telemetry.as_mut()
                && let Err(e) = w.record(&r, start_ns)
            {
                write_errors.push(format!("telemetry write failed, disabled: {e}"));
                telemetry = None;
            }
            last = r;
        }
        drain_replay(&ch.replay, &mut recorder, &mut write_errors);
        // Snapshots.
        while let Ok(s) = ch.snapshots.try_recv() {
            latest_stats.copy_from(&s);
            spare.push(s);
        }
        // Control requests from lfdctl → loop; answers back.
        while let Ok(Some(req)) = control.receive() {
            match req.request().command() {
                Ok(command) => {
                    next_request_id += 1;
                    let loop_request = LoopRequest {
                        request_id: next_request_id,
                        command,
                    };
                    // A full channel drops the request unanswered, as the loop would not see it
                    // this tick either; lfdctl then reports that lfdd did not answer.
                    if ch.requests.try_send(loop_request).is_ok() {
                        in_loop.push((next_request_id, req));
                    }
                }
                Err(_) => {
                    let _ = req.respond(&ControlReply::new(
                        ControlReplyReason::UnknownCommand,
                        DaemonState::try_from(last.state).unwrap_or(DaemonState::WaitingForPlant),
                        FaultReason::try_from(last.fault).unwrap_or(FaultReason::None),
                        monotonic_ns(),
                    ));
                }
            }
        }
        while let Ok(r) = ch.replies.try_recv() {
            if let Some(i) = in_loop.iter().position(|(id, _)| *id == r.request_id) {
                let (_, req) = in_loop.swap_remove(i);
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
        in_loop.retain(|(_, req)| req.is_connected());
        let now = Instant::now();
        if now >= next_status {
            next_status = now + status_period;
            // Histogram snapshots once a second (the copy runs on the loop thread).
            if now >= next_snapshot
                && let Some(buf) = spare.pop()
            {
                next_snapshot = now + Duration::from_secs(1);
                if let Err(crossbeam_channel::TrySendError::Full(b)) =
                    ch.snapshot_requests.try_send(buf)
                {
                    spare.push(b);
                }
            }
            status_seq += 1;
            let _ = status_pub.publish(&status_message(status_seq, &latest_stats, &last));
            let text = format!(
                "STATUS={} fault={} ticks={} misses={}",
                state_name(last.state),
                FaultReason::try_from(last.fault).map_or("unknown", |f| f.as_str()),
                latest_stats.counters.ticks,
                latest_stats.counters.deadline_misses
            );
            if text != last_state_text {
                let _ = notifier.notify(&text);
                last_state_text = text;
            }
        }
        if let Some(interval) = watchdog
            && now >= next_watchdog
        {
            next_watchdog = now + interval;
            let hb = shared.heartbeat.load(Ordering::Relaxed);
            // Only a loop that still ticks keeps systemd's watchdog fed.
            if hb != last_heartbeat {
                let _ = notifier.notify("WATCHDOG=1");
                last_heartbeat = hb;
            }
        }
        if now >= next_file {
            next_file = now + Duration::from_secs(1);
            // Bounded loss even on SIGKILL: telemetry reaches the disk every second.
            if let Some(w) = telemetry.as_mut()
                && let Err(e) = w.flush()
            {
                write_errors.push(format!("telemetry flush failed, disabled: {e}"));
                telemetry = None;
            }
            if let Some(r) = recorder.as_mut()
                && let Err(e) = r.flush()
            {
                write_errors.push(format!("replay log write failed, disabled: {e}"));
                recorder = None;
            }
            if let Err(e) =
                write_snapshot(&cfg.state_dir, &latest_stats, last.state, last.fault, false)
                && write_errors.len() < 10
            {
                write_errors.push(format!("snapshot: {e}"));
            }
        }
        if shared.finished.load(Ordering::SeqCst) {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }

    let mut stats = loop_thread.join().unwrap_or_else(|_| {
        write_errors.push("the loop thread panicked; last snapshot kept".to_owned());
        latest_stats.clone()
    });
    drain_replay(&ch.replay, &mut recorder, &mut write_errors);
    if let Some(r) = recorder.as_mut() {
        stats.counters.replay_dropped += r.dropped_at_bound;
        if r.dropped_at_bound > 0 {
            write_errors.push(format!(
                "replay log {} reached its size bound; {} later inputs not recorded",
                r.path().display(),
                r.dropped_at_bound
            ));
        }
        if let Err(e) = r.sync() {
            write_errors.push(format!("replay log flush: {e}"));
        }
    }
    while let Ok(r) = ch.records.try_recv() {
        if let Some(w) = telemetry.as_mut() {
            let _ = w.record(&r, start_ns);
        }
        last = r;
    }
    if let Some(w) = telemetry.as_mut()
        && let Err(e) = w.sync()
    {
        write_errors.push(format!("telemetry flush: {e}"));
    }
    if let Err(e) = write_snapshot(&cfg.state_dir, &stats, last.state, last.fault, true) {
        write_errors.push(format!("final statistics: {e}"));
    }
    status_seq += 1;
    let _ = status_pub.publish(&status_message(status_seq, &stats, &last));
    Ok(FinalReport {
        stats,
        state_dir: cfg.state_dir,
        write_errors,
    })
}
