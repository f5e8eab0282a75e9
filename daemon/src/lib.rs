//! The runtime around the CMAC-BLF controller in `lfdd`.
//!
//! Everything here except the IPC adapter is plain, allocation-free-after-construction code
//! that runs identically in the daemon and in tests on a simulated clock:
//!
//! * [`setpoints`]: the preallocated buffer of client setpoints keyed by the tick they are
//!   due, with the validation that rejects bad ones (counted, with a reason).
//! * [`hold`]: the reference used when not tracking — hold a position, or bring a moving
//!   reference to rest with bounded deceleration so no joint velocity steps.
//! * [`safety`]: the state machine WaitingForPlant → Holding ⇄ Tracking → SafeStop.
//! * [`core`]: one tick — reference, controller, safety, command — with no IPC.
//!
//! Around it, the runtime: [`rt_loop`] (the armed loop thread and its iceoryx2 ports),
//! [`supervisor`] (signals, systemd, status, `lfdctl` requests) and [`report`] (files).

pub mod core;
pub mod hold;
pub mod report;
pub mod rt_loop;
pub mod safety;
pub mod setpoints;
pub mod supervisor;
pub mod telemetry;

/// Joints of the arm this daemon controls.
pub const N: usize = 7;

/// A joint-space vector.
pub type JointVector = nalgebra::SVector<f64, N>;

/// One reference sample for the controller: q_d, q̇_d, q̈_d.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Reference {
    /// Desired position (rad).
    pub q_rad: JointVector,
    /// Desired velocity (rad/s).
    pub qdot_rad_s: JointVector,
    /// Desired acceleration (rad/s²).
    pub qddot_rad_s2: JointVector,
}

impl Reference {
    /// Standing still at `q`.
    pub fn at_rest(q: JointVector) -> Reference {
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
