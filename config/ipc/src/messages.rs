//! The messages: `#[repr(C)]`, fixed size, only integers and `f64` (no `bool`, no Rust enums,
//! no pointers), so any bit pattern is a valid value and a peer can never make us read UB.
//!
//! Each struct is laid out with its `u32` fields in pairs and `u64`/`f64` after them, so there
//! is no implicit padding. Its iceoryx2 type name carries [`MESSAGE_VERSION`]
//! (`"lfd::PlantState@v2"`): iceoryx2 compares type name, size and alignment when a service is
//! opened, so a peer built with another version or layout is refused at open time.

use core::fmt;

use iceoryx2::prelude::ZeroCopySend;

use crate::names::Topic;
use crate::ports::{Qos, RequestResponseQos};
use lfd_vocab::codes::{
    CodeError, ControlCommand, ControlReplyReason, DaemonState, FaultReason, GoalReplyReason,
    MotionRequestKind, SetpointRejectReason,
};

/// Version of the message layouts. Bump it with any change to any message; it is also part of
/// every iceoryx2 type name (`@v<MESSAGE_VERSION>`), checked by a unit test.
pub const MESSAGE_VERSION: u32 = 4;

/// "No command applied yet" in [`PlantState::command_seq`] / [`PlantState::command_tick`].
pub const NO_COMMAND: u64 = u64::MAX;

use crate::arm::ArmIdentity;
pub use crate::arm::{JointArray, MAX_JOINTS};

/// Defines a `u32` bit-set newtype with named bits.
macro_rules! flag_set {
    (
        $(#[$meta:meta])*
        $name:ident {
            $( $(#[$bmeta:meta])* $bit:ident = $value:expr, )+
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Hash)]
        pub struct $name(pub u32);

        impl $name {
            $( $(#[$bmeta])* pub const $bit: $name = $name($value); )+

            /// No bit set.
            pub const EMPTY: $name = $name(0);

            /// All bits this version defines.
            pub const KNOWN: $name = $name(0 $(| $value)+);

            /// Whether every bit of `other` is set.
            pub const fn contains(self, other: $name) -> bool {
                self.0 & other.0 == other.0
            }

            /// Sets or clears the bits of `other`.
            pub fn set(&mut self, other: $name, on: bool) {
                if on {
                    self.0 |= other.0;
                } else {
                    self.0 &= !other.0;
                }
            }

            /// Bits set that this version does not define.
            pub const fn unknown_bits(self) -> u32 {
                self.0 & !Self::KNOWN.0
            }
        }

        impl core::ops::BitOr for $name {
            type Output = $name;
            fn bitor(self, rhs: $name) -> $name {
                $name(self.0 | rhs.0)
            }
        }
    };
}

flag_set! {
    /// [`PlantState::flags`].
    PlantFlags {
        /// The joint brakes are engaged: position held, motor torque off.
        BRAKING = 1 << 0,
        /// At least one joint is inside its position-limit stop.
        AT_POSITION_LIMIT = 1 << 1,
        /// No command arrived within the plant's command timeout (default 20 ms).
        COMMAND_TIMEOUT = 1 << 2,
        /// The plant runs on its own clock (zero-order hold), not in lockstep.
        FREE_RUNNING = 1 << 3,
        /// At least one joint torque of the last command was clipped at its effort limit.
        TORQUE_SATURATED = 1 << 4,
        /// The last command carried a tick other than [`PlantState::tick`] and was ignored.
        TICK_MISMATCH = 1 << 5,
        /// No command has been applied since the plant started.
        WAITING_FOR_FIRST_COMMAND = 1 << 6,
        /// The last command was rejected: non-finite torque, wrong version or another arm.
        COMMAND_INVALID = 1 << 7,
        /// The last command came from a daemon of another arm (joint count or names).
        ARM_MISMATCH = 1 << 8,
    }
}

flag_set! {
    /// [`TorqueCommand::flags`].
    CommandFlags {
        /// Engage the brakes (hold position, torque ignored) while set, e.g. in SafeStop.
        BRAKE = 1 << 0,
    }
}

flag_set! {
    /// [`Setpoint::flags`].
    SetpointFlags {
        /// The last setpoint of a motion: hold it afterwards.
        FINAL = 1 << 0,
        /// The first setpoint of a new motion (or a retarget).
        START = 1 << 1,
    }
}

flag_set! {
    /// [`GoalRequest::flags`].
    GoalFlags {
        /// [`GoalRequest::tau_s`] is set; otherwise the learned duration is used.
        HAS_TAU = 1 << 0,
        /// Retarget the running motion instead of starting a new one (paper Fig. 10).
        RETARGET = 1 << 1,
        /// [`GoalRequest::orientation_wxyz`] is set; otherwise the model's goal orientation.
        HAS_ORIENTATION = 1 << 2,
    }
}

/// Implemented by every publish-subscribe message: its topic, service QoS and version field.
pub trait Message: fmt::Debug + Copy + ZeroCopySend + 'static {
    /// The service it is exchanged on.
    const TOPIC: Topic;
    /// The service settings every process must agree on.
    const QOS: Qos;
    /// The `version` field as received.
    fn version(&self) -> u32;
}

/// Implemented by the request of a request-response service ([`GoalRequest`],
/// [`ControlRequest`]): its service, settings, answer type and version field.
pub trait RequestMessage: fmt::Debug + Copy + ZeroCopySend + 'static {
    /// The answer a server sends back ([`GoalReply`], [`ControlReply`]).
    type Response: ResponseMessage;
    /// The request-response service it is exchanged on.
    const SERVICE: Topic;
    /// The service settings every process must agree on.
    const QOS: RequestResponseQos;
    /// The `version` field as received.
    fn version(&self) -> u32;
}

/// Implemented by the answer of a request-response service.
pub trait ResponseMessage: fmt::Debug + Copy + ZeroCopySend + 'static {
    /// The `version` field as received.
    fn version(&self) -> u32;
}

/// Percentile summary of one latency histogram, in nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, ZeroCopySend)]
#[repr(C)]
#[type_name("lfd::LatencySummary@v4")]
pub struct LatencySummary {
    /// Number of recorded values.
    pub count: u64,
    /// 50th percentile.
    pub p50_ns: u64,
    /// 90th percentile.
    pub p90_ns: u64,
    /// 99th percentile.
    pub p99_ns: u64,
    /// 99.9th percentile.
    pub p999_ns: u64,
    /// 99.99th percentile.
    pub p9999_ns: u64,
    /// Maximum.
    pub max_ns: u64,
}

/// Plant → daemon: the arm state at the start of tick [`tick`](Self::tick).
///
/// In lockstep, the state with `tick = k + 1` is the answer to the command with `tick = k`
/// (see the crate docs for the protocol).
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("lfd::PlantState@v4")]
pub struct PlantState {
    /// [`MESSAGE_VERSION`].
    pub version: u32,
    /// [`PlantFlags`] bits.
    pub flags: u32,
    /// The plant arm's [`ArmIdentity::joint_count`]: the arrays' used length.
    pub joint_count: u32,
    /// Zero.
    pub reserved: u32,
    /// The plant arm's [`ArmIdentity::names_hash`].
    pub arm_names_hash: u64,
    /// The plant's publication counter, from 1, +1 per published state (heartbeats too).
    pub seq: u64,
    /// The tick this state belongs to: the daemon's command for it must carry this tick.
    pub tick: u64,
    /// `seq` of the command applied in the last step, [`NO_COMMAND`] before the first.
    pub command_seq: u64,
    /// `tick` of that command, [`NO_COMMAND`] before the first.
    pub command_tick: u64,
    /// `sent_at_ns` of that command, echoed so the daemon measures its round trip.
    pub command_sent_at_ns: u64,
    /// Simulated time since plant start (tick × period in lockstep).
    pub sim_time_ns: u64,
    /// CLOCK_MONOTONIC when this state was published.
    pub stamp_ns: u64,
    /// Commands ignored so far (tick mismatch, non-finite, wrong version).
    pub commands_rejected: u64,
    /// Joint positions.
    pub q_rad: JointArray,
    /// Joint velocities.
    pub qdot_rad_s: JointArray,
    /// Torque the motors actually applied during the last step (after saturation; 0 braked).
    pub tau_nm: JointArray,
}

/// Daemon → plant: the torque for one tick.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("lfd::TorqueCommand@v4")]
pub struct TorqueCommand {
    /// [`MESSAGE_VERSION`].
    pub version: u32,
    /// [`CommandFlags`] bits.
    pub flags: u32,
    /// The daemon arm's [`ArmIdentity::joint_count`].
    pub joint_count: u32,
    /// Zero.
    pub reserved: u32,
    /// The daemon arm's [`ArmIdentity::names_hash`].
    pub arm_names_hash: u64,
    /// The daemon's command counter, from 1.
    pub seq: u64,
    /// The tick this command is for: equals the `tick` of the state it was computed from.
    pub tick: u64,
    /// CLOCK_MONOTONIC just before publishing.
    pub sent_at_ns: u64,
    /// Joint torques to apply for one period (the plant saturates at its effort limits).
    pub tau_nm: JointArray,
}

/// Client → daemon: the desired joint trajectory point for one tick.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("lfd::Setpoint@v4")]
pub struct Setpoint {
    /// [`MESSAGE_VERSION`].
    pub version: u32,
    /// [`SetpointFlags`] bits.
    pub flags: u32,
    /// The client arm's [`ArmIdentity::joint_count`].
    pub joint_count: u32,
    /// Zero.
    pub reserved: u32,
    /// The client arm's [`ArmIdentity::names_hash`].
    pub arm_names_hash: u64,
    /// The client's setpoint counter, from 1.
    pub seq: u64,
    /// The daemon tick at which this setpoint is due.
    pub tick: u64,
    /// CLOCK_MONOTONIC when the client generated it.
    pub client_stamp_ns: u64,
    /// The motion this setpoint belongs to (increments per goal).
    pub motion_id: u64,
    /// q_d.
    pub q_d_rad: JointArray,
    /// q̇_d.
    pub qdot_d_rad_s: JointArray,
    /// q̈_d.
    pub qddot_d_rad_s2: JointArray,
}

/// lfdctl → client: move the end frame to a goal pose ([`MotionRequestKind::Goal`]), or add,
/// move or remove a spherical obstacle — one request-reply path, one set of refusal reasons.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("lfd::GoalRequest@v4")]
pub struct GoalRequest {
    /// [`MESSAGE_VERSION`].
    pub version: u32,
    /// [`GoalFlags`] bits.
    pub flags: u32,
    /// CLOCK_MONOTONIC when sent.
    pub stamp_ns: u64,
    /// Goal position of the end frame in the URDF root frame; an obstacle's centre.
    pub xyz_m: [f64; 3],
    /// Motion duration (DMP τ) when [`GoalFlags::HAS_TAU`] is set.
    pub tau_s: f64,
    /// Goal orientation of the end frame (unit quaternion w, x, y, z in the URDF root frame)
    /// when [`GoalFlags::HAS_ORIENTATION`] is set.
    pub orientation_wxyz: [f64; 4],
    /// A [`MotionRequestKind`] code.
    pub kind: u32,
    /// The obstacle's id (obstacle requests).
    pub obstacle_id: u32,
    /// The obstacle's radius, m (add and move).
    pub radius_m: f64,
}

/// Client → lfdctl: the answer to a [`GoalRequest`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("lfd::GoalReply@v4")]
pub struct GoalReply {
    /// [`MESSAGE_VERSION`].
    pub version: u32,
    /// 1 when accepted, 0 otherwise.
    pub accepted: u32,
    /// A [`GoalReplyReason`] code.
    pub reason: u32,
    /// Zero.
    pub reserved: u32,
    /// CLOCK_MONOTONIC when sent.
    pub stamp_ns: u64,
}

/// Daemon → clients: the arm state republished each tick.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("lfd::ArmState@v4")]
pub struct ArmState {
    /// [`MESSAGE_VERSION`].
    pub version: u32,
    /// A [`DaemonState`] code.
    pub daemon_state: u32,
    /// The daemon arm's [`ArmIdentity::joint_count`].
    pub joint_count: u32,
    /// Zero.
    pub reserved: u32,
    /// The daemon arm's [`ArmIdentity::names_hash`].
    pub arm_names_hash: u64,
    /// The daemon's publication counter, from 1.
    pub seq: u64,
    /// The daemon tick of this state.
    pub tick: u64,
    /// CLOCK_MONOTONIC when published.
    pub stamp_ns: u64,
    /// Joint positions.
    pub q_rad: JointArray,
    /// Joint velocities.
    pub qdot_rad_s: JointArray,
    /// Torque commanded in this tick.
    pub tau_nm: JointArray,
}

/// Daemon → lfdctl: state, counters and latency percentiles (10 Hz).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("lfd::DaemonStatus@v4")]
pub struct DaemonStatus {
    /// [`MESSAGE_VERSION`].
    pub version: u32,
    /// A [`DaemonState`] code.
    pub state: u32,
    /// A [`FaultReason`] code: the current (or last) fault.
    pub fault: u32,
    /// A [`SetpointRejectReason`] code: why the last rejected setpoint was rejected.
    pub last_setpoint_reject: u32,
    /// An [`ArmMismatch`](crate::ArmMismatch) code: how the last refused plant's arm differed
    /// from the daemon's (none once a matching plant answers).
    pub plant_mismatch: u32,
    /// An [`ArmMismatch`](crate::ArmMismatch) code: how the last refused client's arm differed
    /// (none once a matching client's setpoint arrives).
    pub client_mismatch: u32,
    /// The daemon arm's [`ArmIdentity::joint_count`].
    pub joint_count: u32,
    /// Zero.
    pub reserved: u32,
    /// The daemon arm's [`ArmIdentity::names_hash`].
    pub arm_names_hash: u64,
    /// Plant states refused because their arm differs.
    pub plant_states_refused: u64,
    /// Setpoints refused because their arm differs.
    pub setpoints_refused_arm: u64,
    /// Publication counter, from 1.
    pub seq: u64,
    /// CLOCK_MONOTONIC when published.
    pub stamp_ns: u64,
    /// Ticks run since start.
    pub ticks: u64,
    /// Time since the daemon started.
    pub uptime_ns: u64,
    /// Ticks whose compute finished after their deadline.
    pub deadline_misses: u64,
    /// Ticks that started a full period late or later.
    pub overruns: u64,
    /// Setpoints accepted.
    pub setpoints_received: u64,
    /// Setpoints rejected.
    pub setpoints_rejected: u64,
    /// Faults raised since start.
    pub faults: u64,
    /// Tick wake-up error (actual − scheduled).
    pub wake_error: LatencySummary,
    /// Controller compute time per tick.
    pub compute: LatencySummary,
    /// Command sent → state of that tick received.
    pub plant_rtt: LatencySummary,
    /// Tick period.
    pub period: LatencySummary,
    /// Age of the setpoint used (now − client stamp).
    pub setpoint_age: LatencySummary,
}

/// Daemon → recorders and viewers: one loop tick as the loop thread recorded it, republished
/// by lfdd's supervisor (never the loop thread) for every tick while someone subscribes.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("lfd::LoopTelemetry@v4")]
pub struct LoopTelemetry {
    /// [`MESSAGE_VERSION`].
    pub version: u32,
    /// A [`DaemonState`] code after the tick.
    pub state: u32,
    /// A [`FaultReason`] code: the current SafeStop reason, or none.
    pub fault: u32,
    /// The daemon arm's [`ArmIdentity::joint_count`].
    pub joint_count: u32,
    /// An [`ArmMismatch`](crate::ArmMismatch) code of the last plant state received.
    pub plant_mismatch: u32,
    /// An [`ArmMismatch`](crate::ArmMismatch) code of the last setpoint received.
    pub client_mismatch: u32,
    /// The daemon arm's [`ArmIdentity::names_hash`].
    pub arm_names_hash: u64,
    /// Publication counter, from 1, +1 per tick published: a gap is a tick a subscriber lost.
    pub seq: u64,
    /// The daemon tick.
    pub tick: u64,
    /// CLOCK_MONOTONIC at the tick's wake-up.
    pub woke_ns: u64,
    /// Wake-up error (actual − scheduled).
    pub wake_error_ns: u64,
    /// Compute time (plant read → command published).
    pub compute_ns: u64,
    /// Plant round trip, 0 when the answer did not arrive in the window.
    pub plant_rtt_ns: u64,
    /// Ticks since the plant's last fresh state.
    pub plant_silent_ticks: u64,
    /// Tick records the supervisor never received (the loop's channel was full), so never
    /// published: as of the last statistics snapshot.
    pub records_dropped: u64,
    /// Measured joint positions q.
    pub q_rad: JointArray,
    /// Measured joint velocities q̇.
    pub qdot_rad_s: JointArray,
    /// Reference positions q_d.
    pub q_d_rad: JointArray,
    /// Reference velocities q̇_d.
    pub qdot_d_rad_s: JointArray,
    /// Tracking error e1 = q − q_d.
    pub e1_rad: JointArray,
    /// Torque commanded.
    pub tau_nm: JointArray,
    /// CMAC compensation ŴᵀB.
    pub compensation_nm: JointArray,
    /// Column norms of the CMAC weights Ŵ.
    pub weight_norms: JointArray,
}

/// Obstacles a [`MotionScene`] carries at most (a client with more reports the first ones and
/// the total).
pub const MAX_SCENE_OBSTACLES: usize = 16;

/// Client → recorders and viewers: the goal and obstacles the client plans with, published
/// at start and after every accepted goal or obstacle request.
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[repr(C)]
#[type_name("lfd::MotionScene@v4")]
pub struct MotionScene {
    /// [`MESSAGE_VERSION`].
    pub version: u32,
    /// 1 once a goal was accepted ([`goal_xyz_m`](Self::goal_xyz_m) is set), 0 before.
    pub has_goal: u32,
    /// Obstacles in [`obstacles_xyzr_m`](Self::obstacles_xyzr_m) (at most
    /// [`MAX_SCENE_OBSTACLES`]).
    pub obstacle_count: u32,
    /// Obstacles the client has, also those past [`MAX_SCENE_OBSTACLES`].
    pub obstacles_total: u32,
    /// Publication counter, from 1.
    pub seq: u64,
    /// CLOCK_MONOTONIC when published.
    pub stamp_ns: u64,
    /// The motion the goal belongs to (0 before the first).
    pub motion_id: u64,
    /// The current goal position of the end frame in the URDF root frame.
    pub goal_xyz_m: [f64; 3],
    /// The current goal orientation (unit quaternion w, x, y, z).
    pub goal_orientation_wxyz: [f64; 4],
    /// The obstacles' ids.
    pub obstacle_ids: [u32; MAX_SCENE_OBSTACLES],
    /// The obstacles: centre x, y, z and radius, m.
    pub obstacles_xyzr_m: [[f64; 4]; MAX_SCENE_OBSTACLES],
}

impl Default for MotionScene {
    fn default() -> Self {
        Self {
            version: MESSAGE_VERSION,
            has_goal: 0,
            obstacle_count: 0,
            obstacles_total: 0,
            seq: 0,
            stamp_ns: 0,
            motion_id: 0,
            goal_xyz_m: [0.0; 3],
            goal_orientation_wxyz: [1.0, 0.0, 0.0, 0.0],
            obstacle_ids: [0; MAX_SCENE_OBSTACLES],
            obstacles_xyzr_m: [[0.0; 4]; MAX_SCENE_OBSTACLES],
        }
    }
}

/// lfdctl → daemon: reset, stats reset, stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("lfd::ControlRequest@v4")]
pub struct ControlRequest {
    /// [`MESSAGE_VERSION`].
    pub version: u32,
    /// A [`ControlCommand`] code.
    pub command: u32,
    /// CLOCK_MONOTONIC when sent.
    pub stamp_ns: u64,
}

/// Daemon → lfdctl: the answer to a [`ControlRequest`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, ZeroCopySend)]
#[repr(C)]
#[type_name("lfd::ControlReply@v4")]
pub struct ControlReply {
    /// [`MESSAGE_VERSION`].
    pub version: u32,
    /// A [`ControlReplyReason`] code.
    pub reason: u32,
    /// The daemon state after handling the request ([`DaemonState`] code).
    pub state: u32,
    /// The fault after handling the request ([`FaultReason`] code).
    pub fault: u32,
    /// CLOCK_MONOTONIC when sent.
    pub stamp_ns: u64,
}

const ZERO_JOINTS: JointArray = [0.0; MAX_JOINTS];

impl Default for PlantState {
    fn default() -> Self {
        Self {
            version: MESSAGE_VERSION,
            flags: 0,
            joint_count: 0,
            reserved: 0,
            arm_names_hash: 0,
            seq: 0,
            tick: 0,
            command_seq: NO_COMMAND,
            command_tick: NO_COMMAND,
            command_sent_at_ns: 0,
            sim_time_ns: 0,
            stamp_ns: 0,
            commands_rejected: 0,
            q_rad: ZERO_JOINTS,
            qdot_rad_s: ZERO_JOINTS,
            tau_nm: ZERO_JOINTS,
        }
    }
}

/// Implemented by the messages that carry joint arrays: the arm they describe.
pub trait ArmMessage {
    /// The sender's arm as the message carries it.
    fn arm(&self) -> (u32, u64);
    /// Stamps `arm` into the message.
    fn set_arm(&mut self, arm: &ArmIdentity);
}

macro_rules! impl_arm_message {
    ($($ty:ty),*) => {$(
        impl ArmMessage for $ty {
            fn arm(&self) -> (u32, u64) {
                (self.joint_count, self.arm_names_hash)
            }
            fn set_arm(&mut self, arm: &ArmIdentity) {
                self.joint_count = arm.joint_count;
                self.arm_names_hash = arm.names_hash;
            }
        }
    )*};
}

impl_arm_message!(
    PlantState,
    TorqueCommand,
    Setpoint,
    ArmState,
    DaemonStatus,
    LoopTelemetry
);

impl PlantState {
    /// The flags as a [`PlantFlags`].
    pub fn plant_flags(&self) -> PlantFlags {
        PlantFlags(self.flags)
    }
}

impl Default for TorqueCommand {
    fn default() -> Self {
        Self {
            version: MESSAGE_VERSION,
            flags: 0,
            joint_count: 0,
            reserved: 0,
            arm_names_hash: 0,
            seq: 0,
            tick: 0,
            sent_at_ns: 0,
            tau_nm: ZERO_JOINTS,
        }
    }
}

impl TorqueCommand {
    /// The flags as a [`CommandFlags`].
    pub fn command_flags(&self) -> CommandFlags {
        CommandFlags(self.flags)
    }
}

impl Default for Setpoint {
    fn default() -> Self {
        Self {
            version: MESSAGE_VERSION,
            flags: 0,
            joint_count: 0,
            reserved: 0,
            arm_names_hash: 0,
            seq: 0,
            tick: 0,
            client_stamp_ns: 0,
            motion_id: 0,
            q_d_rad: ZERO_JOINTS,
            qdot_d_rad_s: ZERO_JOINTS,
            qddot_d_rad_s2: ZERO_JOINTS,
        }
    }
}

impl Setpoint {
    /// The flags as a [`SetpointFlags`].
    pub fn setpoint_flags(&self) -> SetpointFlags {
        SetpointFlags(self.flags)
    }
}

impl Default for GoalRequest {
    fn default() -> Self {
        Self {
            version: MESSAGE_VERSION,
            flags: 0,
            stamp_ns: 0,
            xyz_m: [0.0; 3],
            tau_s: 0.0,
            orientation_wxyz: [1.0, 0.0, 0.0, 0.0],
            kind: MotionRequestKind::Goal.code(),
            obstacle_id: 0,
            radius_m: 0.0,
        }
    }
}

impl GoalRequest {
    /// The flags as a [`GoalFlags`].
    pub fn goal_flags(&self) -> GoalFlags {
        GoalFlags(self.flags)
    }

    /// The requested duration, if [`GoalFlags::HAS_TAU`] is set.
    pub fn tau_s(&self) -> Option<f64> {
        self.goal_flags()
            .contains(GoalFlags::HAS_TAU)
            .then_some(self.tau_s)
    }

    /// The requested goal orientation (w, x, y, z), if [`GoalFlags::HAS_ORIENTATION`] is set.
    pub fn orientation_wxyz(&self) -> Option<[f64; 4]> {
        self.goal_flags()
            .contains(GoalFlags::HAS_ORIENTATION)
            .then_some(self.orientation_wxyz)
    }

    /// The decoded request kind.
    pub fn kind(&self) -> Result<MotionRequestKind, CodeError> {
        MotionRequestKind::try_from(self.kind)
    }
}

impl GoalReply {
    /// A reply; `accepted` follows from `reason`.
    pub fn new(reason: GoalReplyReason, stamp_ns: u64) -> Self {
        Self {
            version: MESSAGE_VERSION,
            accepted: u32::from(reason == GoalReplyReason::Accepted),
            reason: reason.code(),
            reserved: 0,
            stamp_ns,
        }
    }

    /// The decoded reason.
    pub fn reason(&self) -> Result<GoalReplyReason, CodeError> {
        GoalReplyReason::try_from(self.reason)
    }
}

impl Default for ArmState {
    fn default() -> Self {
        Self {
            version: MESSAGE_VERSION,
            daemon_state: DaemonState::WaitingForPlant.code(),
            joint_count: 0,
            reserved: 0,
            arm_names_hash: 0,
            seq: 0,
            tick: 0,
            stamp_ns: 0,
            q_rad: ZERO_JOINTS,
            qdot_rad_s: ZERO_JOINTS,
            tau_nm: ZERO_JOINTS,
        }
    }
}

impl ArmState {
    /// The decoded daemon state.
    pub fn daemon_state(&self) -> Result<DaemonState, CodeError> {
        DaemonState::try_from(self.daemon_state)
    }
}

impl Default for DaemonStatus {
    fn default() -> Self {
        Self {
            version: MESSAGE_VERSION,
            state: DaemonState::WaitingForPlant.code(),
            fault: FaultReason::None.code(),
            last_setpoint_reject: SetpointRejectReason::None.code(),
            plant_mismatch: 0,
            client_mismatch: 0,
            joint_count: 0,
            reserved: 0,
            arm_names_hash: 0,
            plant_states_refused: 0,
            setpoints_refused_arm: 0,
            seq: 0,
            stamp_ns: 0,
            ticks: 0,
            uptime_ns: 0,
            deadline_misses: 0,
            overruns: 0,
            setpoints_received: 0,
            setpoints_rejected: 0,
            faults: 0,
            wake_error: LatencySummary::default(),
            compute: LatencySummary::default(),
            plant_rtt: LatencySummary::default(),
            period: LatencySummary::default(),
            setpoint_age: LatencySummary::default(),
        }
    }
}

impl Default for LoopTelemetry {
    fn default() -> Self {
        Self {
            version: MESSAGE_VERSION,
            state: DaemonState::WaitingForPlant.code(),
            fault: FaultReason::None.code(),
            joint_count: 0,
            plant_mismatch: 0,
            client_mismatch: 0,
            arm_names_hash: 0,
            seq: 0,
            tick: 0,
            woke_ns: 0,
            wake_error_ns: 0,
            compute_ns: 0,
            plant_rtt_ns: 0,
            plant_silent_ticks: 0,
            records_dropped: 0,
            q_rad: ZERO_JOINTS,
            qdot_rad_s: ZERO_JOINTS,
            q_d_rad: ZERO_JOINTS,
            qdot_d_rad_s: ZERO_JOINTS,
            e1_rad: ZERO_JOINTS,
            tau_nm: ZERO_JOINTS,
            compensation_nm: ZERO_JOINTS,
            weight_norms: ZERO_JOINTS,
        }
    }
}

impl LoopTelemetry {
    /// The decoded daemon state.
    pub fn state(&self) -> Result<DaemonState, CodeError> {
        DaemonState::try_from(self.state)
    }

    /// The decoded fault reason.
    pub fn fault(&self) -> Result<FaultReason, CodeError> {
        FaultReason::try_from(self.fault)
    }
}

/// The daemon's latency histograms by report name (the `.hgrm` file stems and the JSON keys
/// of `lfdctl stats`), in report order.
pub const HISTOGRAM_NAMES: [&str; 5] = [
    "wake_error_ns",
    "compute_ns",
    "plant_rtt_ns",
    "period_ns",
    "setpoint_age_ns",
];

impl DaemonStatus {
    /// The histogram summaries with their names ([`HISTOGRAM_NAMES`] order).
    pub fn histograms(&self) -> [(&'static str, &LatencySummary); 5] {
        let h = [
            &self.wake_error,
            &self.compute,
            &self.plant_rtt,
            &self.period,
            &self.setpoint_age,
        ];
        std::array::from_fn(|i| (HISTOGRAM_NAMES[i], h[i]))
    }

    /// The decoded state.
    pub fn state(&self) -> Result<DaemonState, CodeError> {
        DaemonState::try_from(self.state)
    }

    /// The decoded fault reason.
    pub fn fault(&self) -> Result<FaultReason, CodeError> {
        FaultReason::try_from(self.fault)
    }

    /// The decoded reason of the last setpoint rejection.
    pub fn last_setpoint_reject(&self) -> Result<SetpointRejectReason, CodeError> {
        SetpointRejectReason::try_from(self.last_setpoint_reject)
    }
}

impl ControlRequest {
    /// A request carrying `command`.
    pub fn new(command: ControlCommand, stamp_ns: u64) -> Self {
        Self {
            version: MESSAGE_VERSION,
            command: command.code(),
            stamp_ns,
        }
    }

    /// The decoded command.
    pub fn command(&self) -> Result<ControlCommand, CodeError> {
        ControlCommand::try_from(self.command)
    }
}

impl ControlReply {
    /// A reply.
    pub fn new(
        reason: ControlReplyReason,
        state: DaemonState,
        fault: FaultReason,
        stamp_ns: u64,
    ) -> Self {
        Self {
            version: MESSAGE_VERSION,
            reason: reason.code(),
            state: state.code(),
            fault: fault.code(),
            stamp_ns,
        }
    }

    /// The decoded reason.
    pub fn reason(&self) -> Result<ControlReplyReason, CodeError> {
        ControlReplyReason::try_from(self.reason)
    }

    /// The decoded daemon state.
    pub fn state(&self) -> Result<DaemonState, CodeError> {
        DaemonState::try_from(self.state)
    }

    /// The decoded fault.
    pub fn fault(&self) -> Result<FaultReason, CodeError> {
        FaultReason::try_from(self.fault)
    }
}

macro_rules! impl_message {
    ($ty:ty, $topic:expr, $qos:expr) => {
        impl Message for $ty {
            const TOPIC: Topic = $topic;
            const QOS: Qos = $qos;
            fn version(&self) -> u32 {
                self.version
            }
        }
    };
}

// The service settings of every topic, in ONE place. "Latest value" topics keep a history of
// one so a (re)started subscriber gets the current value with the publisher's next send
// (iceoryx2 0.10 delivers history when the publisher updates its connections, which it does on
// send); request topics keep none so a restarted process never acts on a stale request.
impl_message!(
    PlantState,
    Topic::State,
    Qos {
        history_size: 1,
        buffer_size: 4,
        max_publishers: 1,
        max_subscribers: 8,
    }
);
impl_message!(
    TorqueCommand,
    Topic::Command,
    // One publisher: a second daemon on the same prefix is refused.
    Qos {
        history_size: 0,
        buffer_size: 4,
        max_publishers: 1,
        max_subscribers: 4,
    }
);
impl_message!(
    Setpoint,
    Topic::Setpoint,
    // Setpoints arrive a few ms ahead: the daemon drains up to 64 per tick.
    Qos {
        history_size: 0,
        buffer_size: 64,
        max_publishers: 1,
        max_subscribers: 4,
    }
);
impl_message!(
    ArmState,
    Topic::ArmState,
    Qos {
        history_size: 1,
        buffer_size: 4,
        max_publishers: 1,
        max_subscribers: 8,
    }
);
impl_message!(
    DaemonStatus,
    Topic::Status,
    Qos {
        history_size: 1,
        buffer_size: 4,
        max_publishers: 1,
        max_subscribers: 8,
    }
);

impl_message!(
    LoopTelemetry,
    Topic::Telemetry,
    // Every tick (1 kHz): 256 buffered samples let a recorder that polls every few ms (or
    // stalls a quarter second writing) lose none; a lost one shows as a gap in `seq`.
    Qos {
        history_size: 0,
        buffer_size: 256,
        max_publishers: 1,
        max_subscribers: 4,
    }
);

impl_message!(
    MotionScene,
    Topic::Scene,
    Qos {
        history_size: 1,
        buffer_size: 8,
        max_publishers: 1,
        max_subscribers: 8,
    }
);

macro_rules! impl_request {
    ($req:ty => $resp:ty, $service:expr, $qos:expr) => {
        impl RequestMessage for $req {
            type Response = $resp;
            const SERVICE: Topic = $service;
            const QOS: RequestResponseQos = $qos;
            fn version(&self) -> u32 {
                self.version
            }
        }
        impl ResponseMessage for $resp {
            fn version(&self) -> u32 {
                self.version
            }
        }
    };
}

// The request-response services, settings in ONE place. A request reaches only the servers
// connected when it is sent (nothing is kept for a later server), and each is answered once.
impl_request!(
    GoalRequest => GoalReply,
    Topic::Goal,
    // One lfd-client answers (two allowed, so a restarted client's stale port never blocks
    // its successor before the dead node is cleaned); a few lfdctl at once.
    RequestResponseQos {
        max_servers: 2,
        max_clients: 8,
        max_active_requests_per_client: 2,
        max_response_buffer_size: 2,
    }
);
impl_request!(
    ControlRequest => ControlReply,
    Topic::Control,
    // lfdd's supervisor answers, holding each request until the loop has handled it.
    RequestResponseQos {
        max_servers: 2,
        max_clients: 8,
        max_active_requests_per_client: 2,
        max_response_buffer_size: 2,
    }
);

#[cfg(test)]
mod tests {
    use super::*;

    fn type_name<T: ZeroCopySend>() -> &'static str {
        // SAFETY: reading the type name has no preconditions; the unsafe marks the layout promise.
        unsafe { <T as ZeroCopySend>::type_name() }
    }

    #[test]
    fn every_type_name_carries_the_message_version() {
        let suffix = format!("@v{MESSAGE_VERSION}");
        let names = [
            type_name::<LatencySummary>(),
            type_name::<PlantState>(),
            type_name::<TorqueCommand>(),
            type_name::<Setpoint>(),
            type_name::<GoalRequest>(),
            type_name::<GoalReply>(),
            type_name::<ArmState>(),
            type_name::<DaemonStatus>(),
            type_name::<ControlRequest>(),
            type_name::<ControlReply>(),
            type_name::<LoopTelemetry>(),
            type_name::<MotionScene>(),
        ];
        let mut seen = std::collections::HashSet::new();
        for name in names {
            assert!(name.starts_with("lfd::"), "{name}");
            assert!(name.ends_with(&suffix), "{name} lacks {suffix}");
            assert!(seen.insert(name), "duplicate type name {name}");
        }
    }

    #[test]
    fn layouts_have_no_implicit_padding() {
        use core::mem::size_of;
        let j = size_of::<JointArray>();
        assert_eq!(size_of::<PlantState>(), 16 + 9 * 8 + 3 * j);
        assert_eq!(size_of::<TorqueCommand>(), 16 + 4 * 8 + j);
        assert_eq!(size_of::<Setpoint>(), 16 + 5 * 8 + 3 * j);
        assert_eq!(size_of::<GoalRequest>(), 8 + 8 + 4 * 8 + 4 * 8 + 8 + 8);
        assert_eq!(size_of::<GoalReply>(), 16 + 8);
        assert_eq!(size_of::<ArmState>(), 16 + 4 * 8 + 3 * j);
        assert_eq!(size_of::<LatencySummary>(), 7 * 8);
        assert_eq!(size_of::<DaemonStatus>(), 32 + 12 * 8 + 5 * 7 * 8);
        assert_eq!(size_of::<ControlRequest>(), 8 + 8);
        assert_eq!(size_of::<ControlReply>(), 16 + 8);
        assert_eq!(size_of::<LoopTelemetry>(), 24 + 9 * 8 + 8 * j);
        assert_eq!(
            size_of::<MotionScene>(),
            16 + 3 * 8 + 7 * 8 + MAX_SCENE_OBSTACLES * (4 + 32)
        );
    }

    #[test]
    fn defaults_carry_the_version() {
        assert_eq!(PlantState::default().version(), MESSAGE_VERSION);
        assert_eq!(TorqueCommand::default().version(), MESSAGE_VERSION);
        assert_eq!(Setpoint::default().version(), MESSAGE_VERSION);
        assert_eq!(
            RequestMessage::version(&GoalRequest::default()),
            MESSAGE_VERSION
        );
        assert_eq!(ArmState::default().version(), MESSAGE_VERSION);
        assert_eq!(DaemonStatus::default().version(), MESSAGE_VERSION);
        assert_eq!(LoopTelemetry::default().version(), MESSAGE_VERSION);
        assert_eq!(MotionScene::default().version(), MESSAGE_VERSION);
        assert_eq!(
            RequestMessage::version(&ControlRequest::new(ControlCommand::Reset, 0)),
            MESSAGE_VERSION
        );
    }

    #[test]
    fn flag_sets() {
        let mut f = PlantFlags::BRAKING | PlantFlags::COMMAND_TIMEOUT;
        assert!(f.contains(PlantFlags::BRAKING));
        assert!(!f.contains(PlantFlags::FREE_RUNNING));
        f.set(PlantFlags::BRAKING, false);
        assert_eq!(f, PlantFlags::COMMAND_TIMEOUT);
        assert_eq!(f.unknown_bits(), 0);
        assert_eq!(PlantFlags(1 << 31).unknown_bits(), 1 << 31);
        let goal = GoalRequest {
            flags: GoalFlags::HAS_TAU.0,
            tau_s: 2.5,
            ..Default::default()
        };
        assert_eq!(goal.tau_s(), Some(2.5));
        assert_eq!(GoalRequest::default().tau_s(), None);
    }

    #[test]
    fn decoding_rejects_unknown_codes() {
        let status = DaemonStatus {
            state: 77,
            ..Default::default()
        };
        assert!(status.state().is_err());
        assert_eq!(
            DaemonStatus::default().state().unwrap(),
            DaemonState::WaitingForPlant
        );
        let reply = GoalReply::new(GoalReplyReason::Unreachable, 0);
        assert_eq!(reply.accepted, 0);
        assert_eq!(reply.reason().unwrap(), GoalReplyReason::Unreachable);
        assert_eq!(GoalReply::new(GoalReplyReason::Accepted, 0).accepted, 1);
    }
}
