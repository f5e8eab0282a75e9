//! The words every lfd process shares, with no dependency of their own: the loop core
//! reports in them, the messages carry them, the client, lfdctl and the gateway read them.
//!
//! * [`codes`]: the state, fault and reason codes (carried in messages as `u32`).
//! * [`arm`]: [`MAX_JOINTS`], the arm identity a message carries, and joint arrays.

pub mod arm;
pub mod codes;

pub use arm::{ArmIdentity, ArmMismatch, JointArray, JointCountError, from_wire, to_wire};
pub use codes::{
    CodeError, ControlCommand, ControlReplyReason, DaemonState, FaultReason, GoalReplyReason,
    MotionRequestKind, SetpointRejectReason,
};

/// The most moving joints an arm lfd runs may have: the fixed size of every joint array
/// that crosses a process boundary, and the largest joint count the binaries are built for.
pub const MAX_JOINTS: usize = 7;
