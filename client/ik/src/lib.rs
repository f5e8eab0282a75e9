//! Inverse kinematics of the 7-joint arm (damped least squares within joint limits); no IPC.
//!
//! [`IkSolver::solve`] finds joint angles whose end-frame pose (position and orientation;
//! the paper keeps the gripper at rpy [−π, 0, 0]) matches a target: Levenberg–Marquardt
//! damped least squares on the 6-D pose error (position + rotation vector of the log map),
//! solving the 6×6 system `J Jᵀ + λ² I` by Cholesky, with error-adaptive damping, projected
//! steps at the joint limits, a null-space bias toward a comfortable posture, a warm start
//! from the seed and seeded random restarts for cold starts. [`IkSolver::solve_warm`] is
//! the streaming variant without restarts.
//!
//! For streaming setpoints, [`IkSolver::joint_velocity`] gives `q̇_d = J⁺[ẋ; ω]` and
//! [`IkSolver::joint_acceleration`] gives `q̈_d = J⁺([ẍ; ω̇] − J̇q̇)`, both with the same
//! null-space posture term as the solver, so `q_d`, `q̇_d`, `q̈_d` are mutually consistent.
//!
//! Everything after [`IkSolver::new`] is allocation-free (fixed-size nalgebra types).

mod error;
mod linalg;
mod params;
mod rng;
mod solver;

pub use error::{IkError, IkParamsError, StopReason};
pub use params::IkParams;
pub use rng::SplitMix64;
pub use solver::{IkSolution, IkSolver};
