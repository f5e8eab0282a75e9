//! The motion streamer of an `N`-joint arm: the learned pose DMP ([`PoseDmp`]: the position
//! DMP of eq. 1–3 with the obstacles' coupling, and the orientation DMP on the unit quaternion)
//! stepped at the loop rate, and inverse kinematics turning each pose into a joint setpoint
//! (q_d, q̇_d = J⁺[ẋ; ω], q̈_d = J⁺([ẍ; ω̇] − J̇q̇)). No IPC.
//!
//! Each motion starts at rest where the end frame is. Its goal orientation is the one the goal
//! asks for, else the model's learned goal orientation, or — for a model learned from positions
//! only — the task orientation of [`StreamerParams`] (the paper's gripper pointing down is rpy
//! [−π, 0, 0] on Baxter). Goal changes mid-motion retarget the running DMPs (Fig. 10): their
//! state is untouched, so the commanded motion stays continuous. Obstacles live as long as the
//! streamer, across motions; one that would enclose the goal or the end frame is refused, and a
//! sample whose end frame (at the IK solution) lies inside an obstacle is never returned. Which
//! goals are taken — the workspace box, the arrival tolerances — comes from [`StreamerParams`],
//! never from a particular robot.

use lfd_ik::{IkError, IkSolver};
use lfd_ipc::GoalReplyReason;
use lfd_model::ArmModel;
use lfd_motion::MotionError;
use lfd_motion::obstacle::Obstacle;
use lfd_motion::rollout::PoseDmp;
use nalgebra::{Isometry3, SVector, Translation3, UnitQuaternion, Vector3, Vector6};

/// One value per joint of an `N`-joint arm.
pub type JointVector<const N: usize> = SVector<f64, N>;

/// Shortest motion duration τ_s a goal may ask for, s (the lower end of the range lfd-config
/// accepts for the default `client.tau_s`, so a goal cannot ask for what the file could not).
pub const MIN_TAU_S: f64 = 0.05;
/// Longest motion duration τ_s a goal may ask for, s (the upper end of that range).
pub const MAX_TAU_S: f64 = 100.0;
/// Largest obstacle radius taken, m (bigger than any arm's reach: a typo, not an obstacle).
pub const MAX_OBSTACLE_RADIUS_M: f64 = 2.0;
/// Arrival also needs the DMP at rest: its speed below this, m/s.
const ARRIVAL_SPEED_M_S: f64 = 1e-3;
/// … and its angular speed below this, rad/s.
const ARRIVAL_OMEGA_RAD_S: f64 = 1e-2;

/// What the streamer needs besides the learned model and the arm: everything robot-specific
/// it checks is here.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StreamerParams {
    /// Step (the loop period).
    pub dt_s: f64,
    /// Task orientation of the end frame (roll, pitch, yaw in the base frame): the goal
    /// orientation of a model learned from positions only.
    pub orientation_rpy_rad: [f64; 3],
    /// Default motion duration τ_s: `client.tau_s` if set, else the learned model's (the
    /// demonstrations' mean duration).
    pub tau_s: f64,
    /// Arrival: end-frame distance to the goal.
    pub arrival_tolerance_m: f64,
    /// Arrival: end-frame angle to the goal orientation.
    pub arrival_tolerance_rad: f64,
    /// Goals must lie inside this box (base frame).
    pub workspace_min_m: [f64; 3],
    /// Goals must lie inside this box (base frame).
    pub workspace_max_m: [f64; 3],
}

impl StreamerParams {
    /// The streamer's parameters from `[client]` and the loop period of `config`, the default
    /// τ_s `client.tau_s` or else `model_tau_s` (the learned model's
    /// [`default_tau_s`](lfd_motion::learning::LearnedModel::default_tau_s)).
    pub fn from_config(
        config: &lfd_config::Config,
        model_tau_s: f64,
    ) -> Result<Self, lfd_config::ConfigError> {
        let c = crate::ClientSection::client(config)?;
        Ok(StreamerParams {
            dt_s: config.timing.period_ns as f64 * 1e-9,
            orientation_rpy_rad: c.orientation_rpy_rad,
            tau_s: c.tau_s.unwrap_or(model_tau_s),
            arrival_tolerance_m: c.arrival_tolerance_m,
            arrival_tolerance_rad: c.arrival_tolerance_rad,
            workspace_min_m: c.workspace_min_m,
            workspace_max_m: c.workspace_max_m,
        })
    }

    /// The task orientation as a quaternion.
    pub fn task_orientation(&self) -> UnitQuaternion<f64> {
        let [r, p, y] = self.orientation_rpy_rad;
        UnitQuaternion::from_euler_angles(r, p, y)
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
    /// The DMP position this sample tracks.
    pub x_m: Vector3<f64>,
    /// The DMP orientation this sample tracks.
    pub orientation: UnitQuaternion<f64>,
}

/// Why a step failed.
#[derive(Debug, Clone, PartialEq)]
pub enum StreamError {
    /// The DMP refused (non-finite state).
    Dmp(MotionError),
    /// IK found no solution for the sample (the motion leaves the reachable space).
    Ik(IkError),
    /// The end frame at the sample's IK solution lies inside an obstacle (overlapping obstacles
    /// enclosing the DMP, or IK missing the DMP's position): the sample is not streamed.
    InsideObstacle {
        /// The obstacle.
        id: u32,
        /// Signed distance from the end frame to its surface, m (negative).
        clearance_m: f64,
    },
}

impl std::fmt::Display for StreamError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StreamError::Dmp(e) => write!(f, "DMP: {e}"),
            StreamError::Ik(e) => write!(f, "inverse kinematics: {e}"),
            StreamError::InsideObstacle { id, clearance_m } => write!(
                f,
                "the end frame would be {:.1} mm inside obstacle {id}",
                -clearance_m * 1e3
            ),
        }
    }
}

impl std::error::Error for StreamError {}

/// A goal request as the streamer checks it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseGoal {
    /// End-frame goal position in the base frame, m.
    pub xyz_m: Vector3<f64>,
    /// Goal orientation; `None`: the default (see the module doc), or for a retarget the
    /// running motion's.
    pub orientation: Option<UnitQuaternion<f64>>,
    /// Motion duration τ_s; `None`: the configured default.
    pub tau_s: Option<f64>,
}

impl PoseGoal {
    /// A position goal with the default orientation and duration.
    pub fn position(xyz_m: Vector3<f64>) -> Self {
        Self {
            xyz_m,
            orientation: None,
            tau_s: None,
        }
    }
}

/// A change to the obstacle set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObstacleChange {
    /// Adds an obstacle under a new id.
    Add(Obstacle),
    /// Moves and/or resizes the obstacle with this id.
    Move(Obstacle),
    /// Removes the obstacle with this id.
    Remove(u32),
}

/// The streamer of an `N`-joint arm. Allocation-free after [`Streamer::new`].
#[derive(Debug)]
pub struct Streamer<const N: usize> {
    params: StreamerParams,
    pose: PoseDmp,
    model: ArmModel<N>,
    /// Goal checks: restarts, a time budget.
    ik_goal: IkSolver<N>,
    /// Per-tick solves from the previous solution, never restarting (a restart could land on
    /// another arm configuration and make the setpoint leap).
    ik: IkSolver<N>,
    q: JointVector<N>,
    t_s: f64,
    active: bool,
}

/// The refusal for a goal the pose DMP rejected after the goal check passed: an obstacle in the
/// way, or a value it cannot take.
fn goal_refusal(e: MotionError) -> GoalReplyReason {
    match e {
        MotionError::GoalInObstacle(_) => GoalReplyReason::GoalInObstacle,
        _ => GoalReplyReason::NonFinite,
    }
}

impl<const N: usize> Streamer<N> {
    /// A streamer for the learned `pose` generator on `model` (its obstacles are the initial
    /// set); `ik_goal` checks goals (cold start with restarts), `ik` solves every tick (warm,
    /// tight tolerance).
    pub fn new(
        pose: PoseDmp,
        model: ArmModel<N>,
        ik_goal: IkSolver<N>,
        ik: IkSolver<N>,
        params: StreamerParams,
    ) -> Self {
        Streamer {
            params,
            pose,
            model,
            ik_goal,
            ik,
            q: JointVector::zeros(),
            t_s: 0.0,
            active: false,
        }
    }

    /// Whether a motion is running.
    pub fn active(&self) -> bool {
        self.active
    }

    /// The current goal position.
    pub fn goal(&self) -> Vector3<f64> {
        Vector3::from(self.pose.goal_position_m())
    }

    /// The current goal orientation.
    pub fn goal_orientation(&self) -> UnitQuaternion<f64> {
        self.pose.goal_orientation()
    }

    /// The obstacles the motions avoid.
    pub fn obstacles(&self) -> &lfd_motion::obstacle::Obstacles {
        self.pose.obstacles()
    }

    /// The end-frame pose at `q`.
    pub fn pose_at(&self, q: &JointVector<N>) -> Isometry3<f64> {
        self.model.fk(q)
    }

    /// The end-frame position at `q`.
    pub fn position_at(&self, q: &JointVector<N>) -> Vector3<f64> {
        self.model.fk(q).translation.vector
    }

    /// The parameters in use.
    pub fn params(&self) -> &StreamerParams {
        &self.params
    }

    /// The pose generator (its obstacles, goals, τ_s).
    pub fn pose(&self) -> &PoseDmp {
        &self.pose
    }

    /// The goal orientation a goal without one gets: the running motion's for a retarget,
    /// else the model's default.
    fn goal_orientation_for(&self, goal: &PoseGoal, retarget: bool) -> UnitQuaternion<f64> {
        goal.orientation.unwrap_or(if retarget {
            self.pose.goal_orientation()
        } else {
            self.pose.default_goal_orientation()
        })
    }

    /// Checks a goal: finite, a unit orientation, a duration (if given) in [[`MIN_TAU_S`],
    /// [`MAX_TAU_S`]], inside the parameters' workspace box, clear of every obstacle, reachable
    /// by IK with its orientation.
    fn check_goal(
        &mut self,
        goal: &PoseGoal,
        orientation: &UnitQuaternion<f64>,
        seed: &JointVector<N>,
    ) -> Result<(), GoalReplyReason> {
        if goal
            .xyz_m
            .iter()
            .chain(orientation.coords.iter())
            .any(|v| !v.is_finite())
        {
            return Err(GoalReplyReason::NonFinite);
        }
        if let Some(t) = goal.tau_s
            && !(t.is_finite() && (MIN_TAU_S..=MAX_TAU_S).contains(&t))
        {
            return Err(GoalReplyReason::InvalidDuration);
        }
        for i in 0..3 {
            let v = goal.xyz_m[i];
            if v < self.params.workspace_min_m[i] || v > self.params.workspace_max_m[i] {
                return Err(GoalReplyReason::OutsideWorkspace);
            }
        }
        let margin = self.pose.avoidance().margin_m;
        if self
            .pose
            .obstacles()
            .goal_conflict(&goal.xyz_m.into(), margin)
            .is_some()
        {
            return Err(GoalReplyReason::GoalInObstacle);
        }
        let target = Isometry3::from_parts(Translation3::from(goal.xyz_m), *orientation);
        match self.ik_goal.solve(&target, seed) {
            Ok(_) => Ok(()),
            Err(_) => Err(GoalReplyReason::Unreachable),
        }
    }

    /// Starts a motion from the arm's current joint state toward `goal`.
    pub fn start(
        &mut self,
        q_now: &JointVector<N>,
        goal: &PoseGoal,
    ) -> Result<(), GoalReplyReason> {
        let orientation = self.goal_orientation_for(goal, false);
        self.check_goal(goal, &orientation, q_now)?;
        // A tracking loop holds the arm up to its tracking error past the joint limits it was
        // streamed; the motion starts from the nearest configuration within them (a step of that
        // error), since the per-tick IK only moves inside the limits.
        let q_start = self.ik.clamp_to_limits(q_now);
        let from = self.model.fk(&q_start);
        if let Some((_, c)) = self
            .pose
            .obstacles()
            .clearance_m(&from.translation.vector.into())
            && c < 0.0
        {
            return Err(GoalReplyReason::ArmInObstacle);
        }
        self.pose
            .set_tau_s(goal.tau_s.unwrap_or(self.params.tau_s))
            .map_err(|_| GoalReplyReason::InvalidDuration)?;
        self.pose
            .reset(
                from.translation.vector.into(),
                &from.rotation,
                goal.xyz_m.into(),
                &orientation,
            )
            .map_err(goal_refusal)?;
        self.q = q_start;
        self.t_s = 0.0;
        self.active = true;
        Ok(())
    }

    /// Moves the goal of the running motion (Fig. 10); the DMP state is kept, so the motion
    /// stays continuous. The duration of a retarget is the running motion's.
    pub fn retarget(&mut self, goal: &PoseGoal) -> Result<(), GoalReplyReason> {
        let orientation = self.goal_orientation_for(goal, true);
        let seed = self.q;
        let goal = PoseGoal {
            tau_s: None,
            ..*goal
        };
        self.check_goal(&goal, &orientation, &seed)?;
        self.pose
            .set_goal_position(goal.xyz_m.into())
            .and_then(|()| self.pose.set_goal_orientation(&orientation))
            .map_err(goal_refusal)?;
        self.active = true;
        Ok(())
    }

    /// Adds, moves or removes an obstacle. `end_frame_m` is where the end frame is now (the
    /// running motion's DMP position, or the measured one at rest). Refused when the obstacle
    /// (with the avoidance margin) would enclose the current goal of a running motion or the end
    /// frame, or is not a finite sphere of radius in (0, [`MAX_OBSTACLE_RADIUS_M`]].
    pub fn change_obstacle(
        &mut self,
        change: &ObstacleChange,
        end_frame_m: &Vector3<f64>,
    ) -> Result<(), GoalReplyReason> {
        let obstacles = self.pose.obstacles();
        let new = match change {
            ObstacleChange::Remove(id) => {
                return self
                    .pose
                    .obstacles_mut()
                    .remove(*id)
                    .map(|_| ())
                    .map_err(|_| GoalReplyReason::UnknownObstacle);
            }
            ObstacleChange::Add(o) | ObstacleChange::Move(o) => o,
        };
        if new
            .centre_m
            .iter()
            .chain([&new.radius_m])
            .any(|v| !v.is_finite())
        {
            return Err(GoalReplyReason::NonFinite);
        }
        if !(new.radius_m > 0.0 && new.radius_m <= MAX_OBSTACLE_RADIUS_M) {
            return Err(GoalReplyReason::InvalidObstacle);
        }
        let exists = obstacles.get(new.id).is_some();
        match change {
            ObstacleChange::Add(_) if exists => return Err(GoalReplyReason::ObstacleExists),
            ObstacleChange::Add(_) if obstacles.len() >= obstacles.capacity() => {
                return Err(GoalReplyReason::TooManyObstacles);
            }
            ObstacleChange::Move(_) if !exists => return Err(GoalReplyReason::UnknownObstacle),
            _ => {}
        }
        let safe_m = new.radius_m + self.pose.avoidance().margin_m;
        let centre = Vector3::from(new.centre_m);
        if self.active && (self.goal() - centre).norm() < safe_m {
            return Err(GoalReplyReason::GoalInObstacle);
        }
        if (end_frame_m - centre).norm() < safe_m {
            return Err(GoalReplyReason::ArmInObstacle);
        }
        let o = self.pose.obstacles_mut();
        match change {
            ObstacleChange::Add(_) => o.add(*new),
            _ => o.update(new.id, new.centre_m, new.radius_m),
        }
        .map_err(|_| GoalReplyReason::InvalidObstacle)
    }

    /// Ends the running motion without arrival (the daemon stopped the arm).
    pub fn abort(&mut self) {
        self.active = false;
    }

    /// Whether the motion has arrived: the DMPs are within tolerance of the goal pose and at
    /// rest.
    pub fn arrived(&self) -> bool {
        let s = self.pose.sample();
        let (distance_m, angle_rad) = self.pose.goal_errors();
        distance_m <= self.params.arrival_tolerance_m
            && angle_rad <= self.params.arrival_tolerance_rad
            && Vector3::from(s.velocity_m_s).norm() <= ARRIVAL_SPEED_M_S
            && Vector3::from(s.omega_rad_s).norm() <= ARRIVAL_OMEGA_RAD_S
            && self.t_s >= self.pose.tau_s()
    }

    /// One tick: step the pose DMP, solve IK, differentiate, check the end frame against the
    /// obstacles.
    pub fn step(&mut self) -> Result<JointSample<N>, StreamError> {
        let dt = self.params.dt_s;
        self.t_s += dt;
        let s = self.pose.step(dt).map_err(StreamError::Dmp)?;
        let target = Isometry3::from_parts(Translation3::from(s.position_m), s.orientation);
        let q = self
            .ik
            .solve_warm(&target, &self.q)
            .map_err(StreamError::Ik)?
            .q_rad;
        if !self.pose.obstacles().is_empty() {
            let end = self.model.fk(&q).translation.vector;
            if let Some((id, clearance_m)) = self.pose.obstacles().clearance_m(&end.into())
                && clearance_m < 0.0
            {
                return Err(StreamError::InsideObstacle { id, clearance_m });
            }
        }
        let [v, w] = [s.velocity_m_s, s.omega_rad_s];
        let xdot = Vector6::new(v[0], v[1], v[2], w[0], w[1], w[2]);
        let [a, wd] = [s.acceleration_m_s2, s.omega_dot_rad_s2];
        let xddot = Vector6::new(a[0], a[1], a[2], wd[0], wd[1], wd[2]);
        let qdot = self.ik.joint_velocity(&q, &xdot);
        let qddot = self.ik.joint_acceleration(&q, &qdot, &xddot);
        self.q = q;
        if self.arrived() {
            self.active = false;
        }
        Ok(JointSample {
            q_rad: q,
            qdot_rad_s: qdot,
            qddot_rad_s2: qddot,
            x_m: Vector3::from(s.position_m),
            orientation: s.orientation,
        })
    }
}
