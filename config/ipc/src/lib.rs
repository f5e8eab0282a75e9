//! The IPC contract between lfd processes: repr(C) zero-copy messages, their version, and the
//! iceoryx2 service names and settings.
//!
//! # Contents
//!
//! * [`messages`](crate::PlantState): `#[repr(C)]`, `ZeroCopySend`, fixed-size (`[f64;
//!   MAX_JOINTS]`, the first `joint_count` used, with the
//!   sender's [`ArmIdentity`]), only integers and `f64`. Each carries `version` ([`MESSAGE_VERSION`]), a
//!   sequence number and CLOCK_MONOTONIC stamps in ns ([`monotonic_now_ns`]). Codes are
//!   `u32` ([`DaemonState`], [`FaultReason`], …) decoded with `TryFrom<u32>`: an unknown code is
//!   a [`CodeError`], never undefined behaviour.
//! * [`ServiceNames`]: the topics `<prefix>/state`, `<prefix>/command`, `<prefix>/setpoint`,
//!   `<prefix>/arm_state`, `<prefix>/status`, `<prefix>/telemetry`, `<prefix>/scene`, the request-response services `<prefix>/goal` and
//!   `<prefix>/control`, and the event services `<prefix>/command_event`,
//!   `<prefix>/state_event`; prefix checked by [`validate_prefix`].
//! * [`open_publisher`] / [`open_subscriber`] / [`open_notifier`] / [`open_listener`]: typed
//!   ports whose service settings come from [`Message::QOS`], the one place they are defined.
//!   [`create_node`] and [`cleanup_dead_nodes`] set up a node and remove the stale resources of
//!   killed processes.
//! * [`open_server`] / [`open_client`]: typed iceoryx2 request-response ports for
//!   [`RequestMessage`]s ([`GoalRequest`] → [`GoalReply`], [`ControlRequest`] →
//!   [`ControlReply`]), settings from [`RequestMessage::QOS`]. Not used by lfdd's loop thread.
//! * [`local`]: the request client of a local `lfdctl` and of lfd-gateway on a remote
//!   caller's behalf (status, control and goal exchanges with timeouts).
//!
//! # Version and layout safety
//!
//! The iceoryx2 type name of each message contains the version (`"lfd::PlantState@v4"`).
//! iceoryx2 stores type name, size and alignment in the service and compares them when another
//! process opens it, so a process built with a different [`MESSAGE_VERSION`] or a different
//! layout gets [`IpcError::IncompatibleMessage`] ("the peer was built with a different message
//! version or layout") from `open_publisher`/`open_subscriber`/`open_server`/`open_client` and
//! never reads a sample. The `version` field is checked again on every receive, requests and
//! responses included ([`IpcError::VersionMismatch`]).
//!
//! # Topics
//!
//! | topic | message | publisher → subscribers | history |
//! |---|---|---|---|
//! | `state` | [`PlantState`] | lfd-plant → lfdd | 1 |
//! | `command` | [`TorqueCommand`] | lfdd (at most one) → lfd-plant | 0 |
//! | `setpoint` | [`Setpoint`] | lfd-client (one) → lfdd | 0 |
//! | `arm_state` | [`ArmState`] | lfdd → clients | 1 |
//! | `status` | [`DaemonStatus`] | lfdd → lfdctl (10 Hz) | 1 |
//! | `telemetry` | [`LoopTelemetry`] | lfdd's supervisor → lfd-foxglove, tests (every tick) | 0 |
//! | `scene` | [`MotionScene`] | lfd-client → lfd-foxglove (goal and obstacles, on change) | 1 |
//!
//! `command` allows a single publisher: a second daemon on the same prefix fails to open it with
//! [`IpcError::PublisherLimit`].
//!
//! # Request-response services
//!
//! | service | request → response | clients → server |
//! |---|---|---|
//! | `goal` | [`GoalRequest`] → [`GoalReply`] | lfdctl → lfd-client |
//! | `control` | [`ControlRequest`] → [`ControlReply`] | lfdctl → lfdd's supervisor |
//!
//! iceoryx2 routes each response to the request it answers, so the payloads carry no request
//! id and a client needs nothing opened before it asks. A request reaches only the servers
//! connected when it is sent (none are kept for a later server), so a client first waits for a
//! server ([`Client::server_count`]) and then sends once; the server answers each request once.
//! lfdd's supervisor keeps a control request until its loop thread has handled it (a tick
//! later) and answers then; the loop thread itself never touches these ports.
//!
//! # Lockstep protocol (plant ↔ daemon), the default coupling
//!
//! The plant owns the tick counter; the daemon follows it.
//!
//! 1. **Start.** The plant starts braked at tick 0 and publishes `PlantState { tick: 0,
//!    command_seq: NO_COMMAND, flags: BRAKING | WAITING_FOR_FIRST_COMMAND, .. }`, then
//!    republishes its current state (same `tick`, new `seq` and `stamp_ns`) every few ms
//!    while no command arrives, so a daemon started before or after it sees a state within a
//!    few ms (the `state` topic keeps a history of 1, which iceoryx2 0.10 hands to a new
//!    subscriber with the publisher's next send).
//! 2. **Tick k.** The daemon takes the newest state; its `tick` is k. It computes the torque
//!    and publishes `TorqueCommand { tick: k, seq, sent_at_ns: monotonic_now_ns(), tau_nm }`
//!    (with the `event` wait strategy it then calls `notify()` on `command_event`).
//! 3. **Plant step.** The plant accepts the command iff `command.tick == k` (its current
//!    tick), integrates exactly one period (default 1 ms) with that torque, and publishes
//!    `PlantState { tick: k + 1, command_seq: command.seq, command_tick: k,
//!    command_sent_at_ns: command.sent_at_ns, sim_time_ns: (k + 1) · period, .. }`. The
//!    daemon's plant round trip is `receive time − command_sent_at_ns` of that state.
//! 4. **Next tick.** At its next tick the daemon expects the newest state to have `tick ==
//!    k + 1`. If it is still k, the answer is late: count it (stale state; fault plant-lost
//!    after the configured staleness, e.g. 20 ms without a new tick).
//! 5. **Mismatch.** A command whose `tick` is not the plant's current tick (a late duplicate,
//!    a daemon that lost sync) is not applied: the plant counts it in `commands_rejected`,
//!    sets `TICK_MISMATCH` and republishes its current state at once, so the daemon resyncs by
//!    using that state's `tick` in its next command. Non-finite torques are rejected the same
//!    way (`COMMAND_INVALID`).
//! 6. **Timeout.** With no accepted command for the command timeout (default 20 ms) the plant
//!    engages its brakes: position held, velocity zero, motor torque off, flags `BRAKING |
//!    COMMAND_TIMEOUT`. In lockstep the tick does not advance while braked; the state is
//!    republished every few ms. The next command for the current tick releases the brakes
//!    and stepping resumes. A command with [`CommandFlags::BRAKE`] is accepted like any other
//!    (the tick advances) but keeps the brakes engaged.
//! 7. **Restart.** A restarted daemon reads the newest state (history 1) and continues from
//!    its tick; a restarted plant starts again at tick 0 and the daemon follows (the tick going
//!    backwards tells the daemon the plant restarted).
//!
//! Given the same commands, a lockstep run is bit-for-bit deterministic.
//!
//! In **free-running** mode (`FREE_RUNNING` flag) the plant steps every period on its own
//! absolute CLOCK_MONOTONIC clock with the newest command held (zero-order hold) and publishes
//! a state each step with its own `tick`; command ticks are not matched, `command_seq` tells
//! which command was applied. The timeout and brake rules are the same, except that ticks keep
//! advancing while braked.

pub mod local;
mod messages;
mod names;
mod ports;
mod request_response;

// The arm identity and the codes are lfd-vocab's, re-exported as part of the contract.
pub use arm::{ArmIdentity, ArmMismatch, JointCountError, from_wire, to_wire};
use lfd_vocab::arm;
pub use lfd_vocab::codes::{
    CodeError, ControlCommand, ControlReplyReason, DaemonState, FaultReason, GoalReplyReason,
    MotionRequestKind, SetpointRejectReason,
};
pub use messages::{
    ArmMessage, ArmState, CommandFlags, ControlReply, ControlRequest, DaemonStatus, GoalFlags,
    GoalReply, GoalRequest, HISTOGRAM_NAMES, JointArray, LatencySummary, LoopTelemetry, MAX_JOINTS,
    MAX_SCENE_OBSTACLES, MESSAGE_VERSION, Message, MotionScene, NO_COMMAND, PlantFlags, PlantState,
    RequestMessage, ResponseMessage, Setpoint, SetpointFlags, TorqueCommand,
};
pub use names::{
    DEFAULT_PREFIX, MAX_PREFIX_LEN, PrefixError, ServiceNames, Topic, resolve_prefix,
    unique_prefix, validate_prefix,
};
pub use ports::{
    CleanupReport, EVENT_MAX_PORTS, IpcError, IpcService, Listener, MAX_NODES, Notifier, Publisher,
    Qos, RequestResponseQos, Subscriber, cleanup_dead_nodes, create_node, open_listener,
    open_notifier, open_publisher, open_subscriber,
};
pub use request_response::{
    ActiveRequest, Client, PendingResponse, Server, open_client, open_server,
};

/// Re-export of the iceoryx2 version this contract is built on, for binaries that need
/// iceoryx2 types directly (e.g. `iceoryx2::node::Node`).
pub use iceoryx2;

/// CLOCK_MONOTONIC now, in nanoseconds: the time base of every `*_ns` stamp in the messages.
/// A vDSO call on Linux: no syscall, no allocation.
pub fn monotonic_now_ns() -> u64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `ts` is a valid, writable timespec; CLOCK_MONOTONIC is always available on Linux.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    debug_assert_eq!(rc, 0);
    (ts.tv_sec as u64) * 1_000_000_000 + ts.tv_nsec as u64
}

#[cfg(test)]
mod tests {
    #[test]
    fn monotonic_clock_advances() {
        let a = super::monotonic_now_ns();
        let b = super::monotonic_now_ns();
        assert!(a > 0);
        assert!(b >= a);
    }
}
