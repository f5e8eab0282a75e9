//! Motion model: DMPs (eq. 1-6) learned from several demonstrations by GMM/GMR (eq. 7-12) and FGMM with its regression (eq. 13-21), and inverse kinematics; no IPC.
//!
//! * [`dmp`]: the DMP of eq. 1–6 ([`Dmp`], [`CartesianDmp`]) with online stepping.

pub mod demo;
pub mod dmp;
pub mod error;
pub mod fgmm;
pub mod gmm;
pub mod learning;
pub mod mixture;
pub mod model_file;
pub mod synth;

pub use dmp::{AxisState, CartesianDmp, CartesianState, CentreSpacing, Dmp, DmpParams};
pub use error::MotionError;
