//! Motion model: DMPs (eq. 1-6) learned from several demonstrations by GMM/GMR (eq. 7-12) and FGMM with its regression (eq. 13-21), and inverse kinematics; no IPC.
//!
//! * [`dmp`]: the DMP of eq. 1–6 ([`Dmp`], [`CartesianDmp`]) with online stepping.
//! * [`quaternion`]: unit-quaternion log/exp maps (half-angle convention), sign unwrapping, angular distance, mean, slerp resampling.
//! * [`orientation`]: the orientation DMP on the unit quaternion (Ude et al. 2014) and its per-component forcing targets.
//! * [`rollout`]: the pose generator ([`rollout::PoseDmp`]: position DMP with obstacle avoidance and orientation DMP, stepped in ≤ 1 ms sub-steps) and the offline rollout of a learned model to a settled end.
//! * [`heldout`]: held-out generalization ([`heldout::heldout`]): each demonstration reproduced from its own start, goal and duration by the model learned from the others; RMS position (m) and angle (rad), the headline figure of `lfdctl learn --compare` (`heldout_rms_m`, `heldout_rot_rms_rad`).
//! * [`obstacle`]: spherical obstacles, their coupling on the position DMP (acceleration modulation, Hoffmann et al. 2009 steering, braking, a last-resort projection) and the goal check.

pub mod demo;
pub mod dmp;
pub mod error;
pub mod fgmm;
pub mod gmm;
pub mod heldout;
pub mod learning;
pub mod mixture;
pub mod model_file;
pub mod obstacle;
pub mod orientation;
pub mod quaternion;
pub mod rollout;
pub mod synth;

pub use dmp::{
    AxisState, CartesianDmp, CartesianState, CentreSpacing, Dmp, DmpParams, Formulation,
};
pub use error::MotionError;
