//! The motion streamer of an `N`-joint arm: the learned Cartesian DMP (eq. 1–3) stepped at
//! the loop rate, the end-frame orientation interpolated alongside, and inverse kinematics
//! turning each sample into a joint setpoint (q_d, q̇_d = J⁺[ẋ; ω], q̈_d = J⁺([ẍ; ω̇] − J̇q̇)).
//! No IPC.
//!
//! The DMP models position only, as in the paper; the orientation goes from where the end
//! frame is at the start to the task orientation of [`StreamerParams`] (the paper's gripper
//! pointing down is rpy [−π, 0, 0] on Baxter) along a minimum-jerk profile over τ_s, so
//! neither q̇_d nor q̈_d steps at the start. Goal changes mid-motion retarget the running DMP
//! (Fig. 10): its state is untouched, so the commanded motion stays continuous. Which goals
//! are taken — the workspace box, the arrival tolerance — comes from [`StreamerParams`],
//! never from a particular robot.

use lfd_ik::{IkError, IkSolver};
use lfd_ipc::GoalReplyReason;
use lfd_model::ArmModel;
use lfd_motion::{CartesianDmp, MotionError};
use nalgebra::{Isometry3, SVector, Translation3, UnitQuaternion, Vector3, Vector6};

/// One value per joint of an `N`-joint arm.
pub type JointVector<const N: usize> = SVector<f64, N>;

/// Shortest motion duration τ_s a goal may ask for, s (the lower end of the range lfd-config
/// accepts for the default `client.tau_s`, so a goal cannot ask for what the file could not).
pub const MIN_TAU_S: f64 = 0.05;
/// Longest motion duration τ_s a goal may ask for, s (the upper end of that range).
pub const MAX_TAU_S: f64 = 100.0;
/// Arrival also needs the DMP at rest: its speed below this, m/s.
const ARRIVAL_SPEED_M_S: f64 = 1e-3;

/// What the streamer needs besides the learned model and the arm: everything robot-specific
/// it checks is here.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamerParams {
    /// Step (the loop period).
    pub dt_s: f64,
    /// Task orientation of the end frame (roll, pitch, yaw in the base frame), held during
    /// the motion and required of every goal.
    pub orientation_rpy_rad: [f64; 3],
    /// Default motion duration τ_s.
    pub tau_s: f64,
    /// Arrival: end-frame distance to the goal.
    pub arrival_tolerance_m: f64,
    /// Goals must lie inside this box (base frame).
    pub workspace_min_m: [f64; 3],
    /// Goals must lie inside this box (base frame).
    pub workspace_max_m: [f64; 3],
}

impl StreamerParams {
    /// The streamer's parameters from `[client]` and the loop period of `config`.
    pub fn from_config(config: &lfd_config::Config) -> Self {
        let c = &config.client;
        StreamerParams {
            dt_s: config.timing.period_ns as f64 * 1e-9,
            orientation_rpy_rad: c.orientation_rpy_rad,
            tau_s: c.tau_s,
            arrival_tolerance_m: c.arrival_tolerance_m,
            workspace_min_m: c.workspace_min_m,
            workspace_max_m: c.workspace_max_m,
        }
    }
}

/// One joint-space sample for the daemon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointSample<const N: usize> {
    /// q_d.
    pub q_rad: JointVector<N>,
    /// q̇_d.
    pub qdot_rad_s: JointVector<N>,
    /// q̈_d.
    pub qddot_rad_s2: JointVector<N>,
    /// The Cartesian DMP position this sample tracks.
    pub x_m: Vector3<f64>,
}

/// Why a step failed.
#[derive(Debug, Clone, PartialEq)]
pub enum StreamError {
    /// The DMP refused (non-finite state).
    Dmp(MotionError),
    /// IK found no solution for the sample (the motion leaves the reachable space).
    Ik(IkError),
}

impl std::fmt::Display for StreamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StreamError::Dmp(e) => write!(f, "DMP: {e}"),
            StreamError::Ik(e) => write!(f, "inverse kinematics: {e}"),
        }
    }
}

impl std::error::Error for StreamError {}

/// The streamer of an `N`-joint arm. Allocation-free after [`Streamer::new`].
#[derive(Debug)]
pub struct Streamer<const N: usize> {
    params: StreamerParams,
    dmp: CartesianDmp<3>,
    model: ArmModel<N>,
    /// Goal checks: restarts, a time budget.
    ik_goal: IkSolver<N>,
    /// Per-tick solves from the previous solution, never restarting (a restart could land on
    /// another arm configuration and make the setpoint leap).
    ik: IkSolver<N>,
    task_orientation: UnitQuaternion<f64>,
    start_orientation: UnitQuaternion<f64>,
    /// Axis·angle from the start to the task orientation, in the start frame.
    rotation: Vector3<f64>,
    q: JointVector<N>,
    qdot: JointVector<N>,
    t_s: f64,
    tau_s: f64,
    active: bool,
    goal: Vector3<f64>,
}

/// Minimum-jerk blend σ(u) = 10u³ − 15u⁴ + 6u⁵ and its first two derivatives in u.
fn min_jerk(u: f64) -> (f64, f64, f64) {
    if u >= 1.0 {
        return (1.0, 0.0, 0.0);
    }
    let u = u.max(0.0);
    let (u2, u3) = (u * u, u * u * u);
    (
        10.0 * u3 - 15.0 * u3 * u + 6.0 * u3 * u2,
        30.0 * u2 - 60.0 * u3 + 30.0 * u3 * u,
        60.0 * u - 180.0 * u2 + 120.0 * u3,
    )
}

impl<const N: usize> Streamer<N> {
    /// A streamer for the learned `dmp` on `model`; `ik_goal` checks goals (cold start with
    /// restarts), `ik` solves every tick (warm, tight tolerance).
    pub fn new(
        dmp: CartesianDmp<3>,
        model: ArmModel<N>,
        ik_goal: IkSolver<N>,
        ik: IkSolver<N>,
        params: StreamerParams,
    ) -> Self {
        let [r, p, y] = params.orientation_rpy_rad;
        Streamer {
            task_orientation: UnitQuaternion::from_euler_angles(r, p, y),
            start_orientation: UnitQuaternion::identity(),
            rotation: Vector3::zeros(),
            params,
            dmp,
            model,
            ik_goal,
            ik,
            q: JointVector::zeros(),
            qdot: JointVector::zeros(),
            t_s: 0.0,
            tau_s: params.tau_s,
            active: false,
            goal: Vector3::zeros(),
        }
    }

    /// Whether a motion is running.
    pub fn active(&self) -> bool {
        self.active
    }

    /// The current goal.
    pub fn goal(&self) -> Vector3<f64> {
        self.goal
    }

    /// The end-frame position at `q`.
    pub fn position_at(&self, q: &JointVector<N>) -> Vector3<f64> {
        self.model.fk(q).translation.vector
    }

    /// The parameters in use.
    pub fn params(&self) -> &StreamerParams {
        &self.params
    }

    /// Checks a goal: finite, a duration (if given) in [[`MIN_TAU_S`], [`MAX_TAU_S`]], inside
    /// the parameters' workspace box, reachable with their task orientation.
    pub fn check_goal(
        &mut self,
        goal: &Vector3<f64>,
        tau_s: Option<f64>,
        seed: &JointVector<N>,
    ) -> Result<(), GoalReplyReason> {
        if goal.iter().any(|v| !v.is_finite()) {
            return Err(GoalReplyReason::NonFinite);
        }
        if let Some(t) = tau_s
            && !(t.is_finite() && (MIN_TAU_S..=MAX_TAU_S).contains(&t))
        {
            return Err(GoalReplyReason::InvalidDuration);
        }
        for i in 0..3 {
            if goal[i] < self.params.workspace_min_m[i] || goal[i] > self.params.workspace_max_m[i]
            {
                return Err(GoalReplyReason::OutsideWorkspace);
            }
        }
        let target = Isometry3::from_parts(Translation3::from(*goal), self.task_orientation);
        match self.ik_goal.solve(&target, seed) {
            Ok(_) => Ok(()),
            Err(_) => Err(GoalReplyReason::Unreachable),
        }
    }

    /// Starts a motion from the arm's current joint state toward `goal`.
    pub fn start(
        &mut self,
        q_now: &JointVector<N>,
        goal: &Vector3<f64>,
        tau_s: Option<f64>,
    ) -> Result<(), GoalReplyReason> {
        self.check_goal(goal, tau_s, q_now)?;
        let pose = self.model.fk(q_now);
        let x0 = pose.translation.vector;
        self.tau_s = tau_s.unwrap_or(self.params.tau_s);
        self.dmp
            .set_tau_s(self.tau_s)
            .map_err(|_| GoalReplyReason::InvalidDuration)?;
        self.dmp
            .reset(&x0, goal)
            .map_err(|_| GoalReplyReason::NonFinite)?;
        self.start_orientation = pose.rotation;
        self.rotation = (pose.rotation.inverse() * self.task_orientation).scaled_axis();
        self.q = *q_now;
        self.qdot = JointVector::zeros();
        self.t_s = 0.0;
        self.goal = *goal;
        self.active = true;
        Ok(())
    }

    /// Moves the goal of the running motion (Fig. 10); the DMP state is kept, so the motion
    /// stays continuous.
    pub fn retarget(&mut self, goal: &Vector3<f64>) -> Result<(), GoalReplyReason> {
        let seed = self.q;
        self.check_goal(goal, None, &seed)?;
        self.dmp
            .set_goal(goal)
            .map_err(|_| GoalReplyReason::NonFinite)?;
        self.goal = *goal;
        self.active = true;
        Ok(())
    }

    /// Ends the running motion without arrival (the daemon stopped the arm).
    pub fn abort(&mut self) {
        self.active = false;
    }

    /// Whether the motion has arrived: the DMP is within tolerance of the goal and at rest.
    pub fn arrived(&self) -> bool {
        let st = self.dmp.state();
        (st.position - self.goal).norm() <= self.params.arrival_tolerance_m
            && st.velocity.norm() <= ARRIVAL_SPEED_M_S
            && self.t_s >= self.tau_s
    }

    /// One tick: step the DMP and the orientation, solve IK, differentiate.
    pub fn step(&mut self) -> Result<JointSample<N>, StreamError> {
        let dt = self.params.dt_s;
        self.t_s += dt;
        let st = self.dmp.step(dt).map_err(StreamError::Dmp)?;
        let (sigma, dsigma, ddsigma) = min_jerk(self.t_s / self.tau_s);
        let orientation =
            self.start_orientation * UnitQuaternion::from_scaled_axis(self.rotation * sigma);
        let axis_world = self.start_orientation * self.rotation;
        let omega = axis_world * (dsigma / self.tau_s);
        let omega_dot = axis_world * (ddsigma / (self.tau_s * self.tau_s));
        let target = Isometry3::from_parts(Translation3::from(st.position), orientation);
        let q = self
            .ik
            .solve_warm(&target, &self.q)
            .map_err(StreamError::Ik)?
            .q_rad;
        let xdot = Vector6::new(
            st.velocity[0],
            st.velocity[1],
            st.velocity[2],
            omega[0],
            omega[1],
            omega[2],
        );
        let xddot = Vector6::new(
            st.acceleration[0],
            st.acceleration[1],
            st.acceleration[2],
            omega_dot[0],
            omega_dot[1],
            omega_dot[2],
        );
        let qdot = self.ik.joint_velocity(&q, &xdot);
        let qddot = self.ik.joint_acceleration(&q, &qdot, &xddot);
        self.q = q;
        self.qdot = qdot;
        if self.arrived() {
            self.active = false;
        }
        Ok(JointSample {
            q_rad: q,
            qdot_rad_s: qdot,
            qddot_rad_s2: qddot,
            x_m: st.position,
        })
    }
}
