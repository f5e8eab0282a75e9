//! The one closed loop of lfd, with no IPC and no clock.
//!
//! lfdd drives it from iceoryx2 ports on CLOCK_MONOTONIC; `lfdctl sim track`, the paper's
//! experiments, `lfdctl replay` and the in-process tests drive the same code on a simulated
//! clock. Every rule of the loop lives here, once:
//!
//! * [`setpoints`]: the preallocated buffer of client setpoints keyed by the tick they are
//!   due, with the validation that rejects bad ones (counted, with a reason).
//! * [`hold`]: the reference used when not tracking — hold a position, or bring a moving
//!   reference to rest with bounded deceleration so no joint velocity steps.
//! * [`safety`]: the state machine WaitingForPlant → Holding ⇄ Tracking → SafeStop.
//! * [`core`]: one tick — reference, controller, safety, command.
//! * [`driver`]: the one tick driver — wait, inputs, core tick, publish, plant answer,
//!   bookkeeping — over the ports of lfdd, the probe or a simulated clock.
//! * [`input`]: every input of the core as one value, applied through
//!   [`LoopCore::apply`] — the one door lfdd and replay both use.
//! * [`config`]: the core's parameters from the configuration.
//! * [`replay`]: the binary log of those inputs and their answers, and its replay.
//! * [`codes`]: the state, fault and reason codes the loop reports (carried in messages as
//!   `u32`).
//!
//! Everything is generic over the arm's joint count `N` (fixed-size vectors, no limit here:
//! the wire contract's maximum lives in lfd-ipc). Nothing allocates after construction.

/// The codes are lfd-vocab's (every process reads them); `lfd_loop::codes` stays their path here.
pub use lfd_vocab::codes;
pub mod config;
pub mod core;
pub mod daemon_config;
pub mod driver;
pub mod hold;
pub mod input;
pub mod replay;
pub mod safety;
pub mod setpoints;

pub use codes::{
    CodeError, ControlCommand, ControlReplyReason, DaemonState, FaultReason, GoalReplyReason,
    MotionRequestKind, SetpointRejectReason,
};
pub use config::CoreSection;
pub use core::{CoreCounters, CoreParams, LoopCore, PlantSample, TickOutput};
pub use daemon_config::{DaemonConfig, DaemonSection};
pub use driver::{Door, Flow, Requests, TickCore, TickDriver, TickLog, TickPorts, TickReport};
pub use input::{LoopEffect, LoopInput, Recorded};

/// A joint-space vector of an `N`-joint arm.
pub type JointVector<const N: usize> = nalgebra::SVector<f64, N>;

/// One reference sample for the controller: q_d, q̇_d, q̈_d.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference<const N: usize> {
    /// Desired position (rad).
    pub q_rad: JointVector<N>,
    /// Desired velocity (rad/s).
    pub qdot_rad_s: JointVector<N>,
    /// Desired acceleration (rad/s²).
    pub qddot_rad_s2: JointVector<N>,
}

impl<const N: usize> Reference<N> {
    /// Standing still at `q`.
    pub fn at_rest(q: JointVector<N>) -> Self {
        Reference {
            q_rad: q,
            qdot_rad_s: JointVector::zeros(),
            qddot_rad_s2: JointVector::zeros(),
        }
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.q_rad.iter().all(|v| v.is_finite())
            && self.qdot_rad_s.iter().all(|v| v.is_finite())
            && self.qddot_rad_s2.iter().all(|v| v.is_finite())
    }
}
