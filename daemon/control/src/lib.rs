//! The adaptive CMAC neural network (eq. 24-25) inside the barrier-Lyapunov control law
//! (eq. 26-48) of the paper's section III, and its gain design from an arm model; no IPC.
//!
//! * [`Cmac`]: Albus CMAC over q_r = [q_d, q̇_d, q̈_d] with Gaussian receptive fields (eq. 25),
//!   hashed into a preallocated table, trained by eq. 44 with lazily applied σ-modification.
//! * [`BarrierLyapunov`]: γ (eq. 31, finite at e1 = 0), torque (eq. 38) with saturation and
//!   [`Fault`] values, one allocation-free [`tick`](BarrierLyapunov::tick) per period.
//! * [`ControllerParams`]: per-joint gains, validated with errors naming field, joint and range;
//!   [`ControllerParams::design`] derives them from an [`lfd_model::ArmModel`] ([`design`]).

mod blf;
mod cmac;
pub mod config;
pub mod design;
mod error;

pub use blf::{
    BarrierLyapunov, ControllerOutput, ControllerParams, Fault, FaultThresholds, SwitchingTerm,
    blf_barrier_torque, blf_gamma_term, lyapunov_v1, sinc,
};
pub use cmac::{ActiveCell, Cmac, CmacAxis, CmacParams, MAX_LAYERS, MAX_TABLE_SIZE};
pub use config::ControllerSection;
pub use design::{GravityEnvelope, JointLimits, effective_inertia, gravity_envelope};
pub use error::{DesignError, ParamError};
