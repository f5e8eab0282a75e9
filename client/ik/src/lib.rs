//! Inverse kinematics of an N-joint serial arm (damped least squares within joint limits); no IPC.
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
//!
//! Use [`IkParams::cold_start`] (restarts, 5 ms budget, 1e-5 m/rad) for goal checks and
//! the first solve of a motion, and [`IkParams::streaming`] with [`IkSolver::solve_warm`]
//! (no restarts, 1e-9 m/rad) for the per-tick solve, so a hard tick fails loudly instead
//! of jumping to another arm configuration.
//!
//! ```no_run
//! use lfd_ik::{IkParams, IkSolver};
//! use lfd_model::{ArmModel, ArmSpec};
//! use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3, Vector6};
//!
//! // Baxter's left arm (the baxter-left preset's joints and end frame).
//! let spec = ArmSpec {
//!     joints: ["s0", "s1", "e0", "e1", "w0", "w1", "w2"].map(|j| format!("left_{j}")).to_vec(),
//!     end_frame: "left_gripper".into(),
//!     locked_joints: Vec::new(),
//!     gravity_mps2: Vector3::new(0.0, 0.0, -ArmSpec::STANDARD_GRAVITY_MPS2),
//! };
//! let model = ArmModel::<7>::from_urdf_file(
//!     std::path::Path::new("config/robots/baxter/baxter.urdf"),
//!     &spec,
//! )?;
//! let mut goal_check = IkSolver::new(model.clone(), IkParams::cold_start())?;
//! let mut stream = IkSolver::new(model, IkParams::streaming())?;
//! // Gripper pointing down (rpy [−π, 0, 0]), as in the paper.
//! let down = UnitQuaternion::from_euler_angles(-std::f64::consts::PI, 0.0, 0.0);
//! let target = Isometry3::from_parts(Translation3::new(0.7, 0.3, 0.1), down);
//! let q = goal_check.solve(&target, &goal_check.mid_range_rad())?.q_rad;
//! // Per tick: warm start from the previous solution, then the derivatives.
//! let q = stream.solve_warm(&target, &q)?.q_rad;
//! let xdot = Vector6::new(0.05, 0.0, 0.0, 0.0, 0.0, 0.0);
//! let qdot = stream.joint_velocity(&q, &xdot);
//! let qddot = stream.joint_acceleration(&q, &qdot, &Vector6::zeros());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! Benchmarks: `cargo run --release -p lfd-ik --example trac_ik_protocol` prints TRAC-IK's
//! success-rate table; `cargo bench -p lfd-ik --bench ik` times the solves.

mod error;
mod linalg;
mod params;
mod rng;
mod solver;

pub use error::{IkError, IkParamsError, StopReason};
pub use lfd_prng::SplitMix64;
pub use params::IkParams;
pub use rng::unit_vector;
pub use solver::{IkSolution, IkSolver};
