//! Enumerations carried in messages as plain `u32` codes.
//!
//! Messages never contain Rust `enum`s or `bool`s: a peer built differently (or a corrupted
//! segment) could place a bit pattern there that is not a valid value, which is undefined
//! behaviour the moment it is read. Each enumeration is `#[repr(u32)]`, stored as its `u32`
//! code, and decoded with [`TryFrom<u32>`], which turns an unknown code into a [`CodeError`].

use core::fmt;

/// An unknown code for one of the enumerations of this module.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CodeError {
    /// Name of the enumeration that was decoded, e.g. `"DaemonState"`.
    pub enumeration: &'static str,
    /// The code that was received.
    pub code: u32,
    /// The largest valid code of that enumeration (valid codes are `0..=max_code`).
    pub max_code: u32,
}

impl fmt::Display for CodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "unknown {} code {} (valid codes are 0..={})",
            self.enumeration, self.code, self.max_code
        )
    }
}

impl std::error::Error for CodeError {}

/// Defines a `#[repr(u32)]` enum with contiguous codes from 0, its `TryFrom<u32>`, `code()`,
/// `as_str()` (the stable snake/kebab name used in JSON and logs) and `ALL`.
macro_rules! code_enum {
    (
        $(#[$meta:meta])*
        $name:ident {
            $( $(#[$vmeta:meta])* $variant:ident = $code:literal => $text:literal, )+
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
        #[repr(u32)]
        pub enum $name {
            $( $(#[$vmeta])* $variant = $code, )+
        }

        impl $name {
            /// Every variant, in code order.
            pub const ALL: &'static [$name] = &[$($name::$variant),+];

            /// The `u32` code carried in messages.
            pub const fn code(self) -> u32 {
                self as u32
            }

            /// The stable textual name (used in JSON output and logs).
            pub const fn as_str(self) -> &'static str {
                match self {
                    $($name::$variant => $text,)+
                }
            }
        }

        impl TryFrom<u32> for $name {
            type Error = CodeError;

            fn try_from(code: u32) -> Result<Self, CodeError> {
                match code {
                    $($code => Ok($name::$variant),)+
                    _ => Err(CodeError {
                        enumeration: stringify!($name),
                        code,
                        max_code: ($name::ALL.len() - 1) as u32,
                    }),
                }
            }
        }

        impl From<$name> for u32 {
            fn from(value: $name) -> u32 {
                value.code()
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.as_str())
            }
        }
    };
}

code_enum! {
    /// The daemon's safety state machine (lfd-loop's `safety`).
    DaemonState {
        /// Started, no plant state received yet.
        WaitingForPlant = 0 => "waiting_for_plant",
        /// Holding the current (or last commanded) position.
        Holding = 1 => "holding",
        /// Tracking client setpoints.
        Tracking = 2 => "tracking",
        /// A fault occurred; the arm is held (or braked) until `lfdctl reset`.
        SafeStop = 3 => "safe_stop",
    }
}

code_enum! {
    /// Why the daemon is in (or last entered) SafeStop, or why it holds.
    FaultReason {
        /// No fault.
        None = 0 => "none",
        /// The plant state is stale or missing (plant process lost).
        PlantLost = 1 => "plant-lost",
        /// The plant state contains NaN or infinity.
        PlantStateNonFinite = 2 => "plant-state-non-finite",
        /// A setpoint contains NaN or infinity.
        SetpointNonFinite = 3 => "setpoint-non-finite",
        /// The setpoint stream stopped (client lost, underrun).
        SetpointLost = 4 => "setpoint-lost",
        /// A tracking error |e1| reached the barrier-Lyapunov bound k_b.
        BlfBoundReached = 5 => "blf-bound-reached",
        /// The commanded torque stayed saturated at the effort limits too long.
        TorqueSaturated = 6 => "torque-saturated",
        /// Too many consecutive deadline overruns.
        DeadlineOverrunStreak = 7 => "deadline-overrun-streak",
        /// The plant answered with a tick that does not follow the command's tick.
        PlantTickMismatch = 8 => "plant-tick-mismatch",
        /// The plant reports it is braking (its command timeout fired).
        PlantBraking = 9 => "plant-braking",
        /// A stop was requested by `lfdctl` or a signal.
        StopRequested = 10 => "stop-requested",
    }
}

code_enum! {
    /// Why a setpoint was rejected by the daemon.
    SetpointRejectReason {
        /// Not rejected.
        None = 0 => "none",
        /// NaN or infinity in q_d, q̇_d or q̈_d.
        NonFinite = 1 => "non-finite",
        /// q_d jumps further from the current position than the BLF bound k_b allows.
        JumpBeyondBound = 2 => "jump-beyond-bound",
        /// q_d lies outside the joint position limits.
        OutsideJointLimits = 3 => "outside-joint-limits",
        /// Its due tick already passed.
        Stale = 4 => "stale",
        /// Its due tick lies further ahead than the buffer covers.
        Future = 5 => "future",
        /// The message version field does not match `lfd_ipc::MESSAGE_VERSION`.
        WrongVersion = 6 => "wrong-version",
        /// The daemon runs another arm (joint count or joint names) than the client.
        ArmMismatch = 7 => "arm-mismatch",
    }
}

code_enum! {
    /// The answer to a goal request (`lfd_ipc::GoalRequest`).
    GoalReplyReason {
        /// The goal was accepted; motion starts or is retargeted.
        Accepted = 0 => "accepted",
        /// NaN or infinity in the goal or its duration.
        NonFinite = 1 => "non-finite",
        /// Inverse kinematics found no joint solution within the limits.
        Unreachable = 2 => "unreachable",
        /// The goal lies outside the configured workspace box.
        OutsideWorkspace = 3 => "outside-workspace",
        /// The requested duration tau_s is not positive or too long.
        InvalidDuration = 4 => "invalid-duration",
        /// The client is not ready (no model loaded, daemon not tracking).
        NotReady = 5 => "not-ready",
        /// The message version field does not match `lfd_ipc::MESSAGE_VERSION`.
        WrongVersion = 6 => "wrong-version",
        /// The daemon runs another arm (joint count or joint names) than the client.
        ArmMismatch = 7 => "arm-mismatch",
        /// The goal lies inside an obstacle (plus the avoidance margin), or the obstacle asked
        /// for would enclose the running motion's goal.
        GoalInObstacle = 8 => "goal-in-obstacle",
        /// The end frame is inside an obstacle, or the obstacle asked for would enclose it.
        ArmInObstacle = 9 => "arm-in-obstacle",
        /// No obstacle has the id to move or remove.
        UnknownObstacle = 10 => "unknown-obstacle",
        /// An obstacle with the id to add exists already.
        ObstacleExists = 11 => "obstacle-exists",
        /// The obstacle set is full (`client.max_obstacles`).
        TooManyObstacles = 12 => "too-many-obstacles",
        /// The obstacle's radius is not in (0, 2] m.
        InvalidObstacle = 13 => "invalid-obstacle",
        /// The request kind code is not a `MotionRequestKind`.
        UnknownRequest = 14 => "unknown-request",
        /// The goal orientation is not a finite unit quaternion (norm within 1e-6 of 1).
        InvalidOrientation = 15 => "invalid-orientation",
    }
}

code_enum! {
    /// What a request on the goal service (`lfd_ipc::GoalRequest`) asks the client to do.
    MotionRequestKind {
        /// Start a motion to a goal pose, or retarget the running one.
        Goal = 0 => "goal",
        /// Add a spherical obstacle.
        ObstacleAdd = 1 => "obstacle-add",
        /// Move and/or resize an obstacle.
        ObstacleMove = 2 => "obstacle-move",
        /// Remove an obstacle.
        ObstacleRemove = 3 => "obstacle-remove",
    }
}

code_enum! {
    /// What a control request (`lfd_ipc::ControlRequest`) asks the daemon to do.
    ControlCommand {
        /// Leave SafeStop for Holding when the fault's cause is gone (`lfdctl reset`).
        Reset = 0 => "reset",
        /// Clear the latency histograms and counters (`lfdctl stats --reset`).
        StatsReset = 1 => "stats-reset",
        /// Controlled stop: hold, write final reports, exit.
        Stop = 2 => "stop",
    }
}

code_enum! {
    /// The answer to a control request (`lfd_ipc::ControlRequest`).
    ControlReplyReason {
        /// Done.
        Done = 0 => "done",
        /// Reset refused: the cause of the fault is still present.
        CauseStillPresent = 1 => "cause-still-present",
        /// Reset refused: the daemon is not in SafeStop.
        NotInSafeStop = 2 => "not-in-safe-stop",
        /// The request carried an unknown command code.
        UnknownCommand = 3 => "unknown-command",
        /// The message version field does not match `lfd_ipc::MESSAGE_VERSION`.
        WrongVersion = 4 => "wrong-version",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_all<T>(all: &[T])
    where
        T: Copy + PartialEq + fmt::Debug + TryFrom<u32, Error = CodeError> + Into<u32>,
    {
        for (index, value) in all.iter().enumerate() {
            let code: u32 = (*value).into();
            assert_eq!(code as usize, index, "codes must be contiguous from 0");
            assert_eq!(T::try_from(code).unwrap(), *value);
        }
        let unknown = all.len() as u32;
        let err = T::try_from(unknown).unwrap_err();
        assert_eq!(err.code, unknown);
        assert_eq!(err.max_code, unknown - 1);
        assert!(T::try_from(u32::MAX).is_err());
    }

    #[test]
    fn every_code_round_trips_and_unknown_codes_are_errors() {
        check_all(DaemonState::ALL);
        check_all(FaultReason::ALL);
        check_all(SetpointRejectReason::ALL);
        check_all(GoalReplyReason::ALL);
        check_all(MotionRequestKind::ALL);
        check_all(ControlCommand::ALL);
        check_all(ControlReplyReason::ALL);
    }

    #[test]
    fn names_match_the_status_json_contract() {
        // The status JSON contract: {"state":"waiting_for_plant|holding|tracking|safe_stop"}
        let names: Vec<_> = DaemonState::ALL.iter().map(|s| s.as_str()).collect();
        assert_eq!(
            names,
            ["waiting_for_plant", "holding", "tracking", "safe_stop"]
        );
        assert_eq!(FaultReason::PlantLost.as_str(), "plant-lost");
        assert_eq!(FaultReason::SetpointLost.as_str(), "setpoint-lost");
    }

    #[test]
    fn error_message_names_enum_code_and_range() {
        let err = DaemonState::try_from(9).unwrap_err();
        assert_eq!(
            err.to_string(),
            "unknown DaemonState code 9 (valid codes are 0..=3)"
        );
    }
}
