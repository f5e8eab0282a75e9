//! The pose generator of a learned model and its offline rollout.
//!
//! [`PoseDmp`] is the one place where a [`LearnedModel`] is stepped: the position DMP
//! ([`CartesianDmp<3>`], through [`step_avoiding`] when there are obstacles) and the orientation
//! DMP ([`OrientationDmp`], Ude et al. 2014) advance together in sub-steps of at most
//! [`MAX_SUBSTEP_S`] (1 ms, the client's tick), so a rollout sampled every 10 ms integrates
//! exactly the same steps as the client running at 1 kHz. A model without orientation (position
//! demonstrations only) keeps the caller's constant task orientation, e.g. the gripper pointing
//! down: it is run as an orientation DMP with zero weights whose start and goal are that
//! orientation, which then stays put bit for bit — and turns to a new goal orientation, if one
//! is given, as the plain critically damped spring of the same DMP.
//!
//! [`rollout`] integrates a model offline from its start to a settled end and reports the final
//! errors and the closest approach to any obstacle. **Stopping rule**: the run ends once
//! t ≥ [`SETTLE_AFTER_TAU`]·τ_s (the phase has decayed to s = e^{−1.5 α_s} ≈ 4e-6 with the
//! default α_s, so the forcing term is spent) and both the speed is below [`SETTLE_SPEED_M_S`]
//! and the angular speed below [`SETTLE_OMEGA_RAD_S`], continuously for [`SETTLE_HOLD_TAU`]·τ_s
//! (a turning point of an overshoot is not mistaken for rest); or at
//! `max_duration_s` (default [`MAX_DURATION_TAU`]·τ_s), then reported as not settled. With the
//! default critically damped gains (ω_n = 12.5/τ_s) the speed threshold leaves at most about
//! 0.1 mm/s ÷ ω_n ≈ 10 µm of position error per second of τ_s.
//!
//! A goal inside an obstacle (plus the avoidance margin) is refused ([`Obstacles::goal_conflict`])
//! rather than approached forever.

use nalgebra::{UnitQuaternion, Vector3};

use crate::dmp::{CartesianDmp, positive};
use crate::error::MotionError;
use crate::learning::LearnedModel;
use crate::obstacle::{AvoidanceParams, Obstacles, step_avoiding};
use crate::orientation::OrientationDmp;
use crate::quaternion::angular_distance_rad;

/// Longest integration sub-step (s): the client's 1 kHz tick.
pub const MAX_SUBSTEP_S: f64 = 1e-3;
/// The rollout may stop from t = 1.5 τ_s on (the phase has decayed).
pub const SETTLE_AFTER_TAU: f64 = 1.5;
/// Speed below which the position counts as at rest (m/s).
pub const SETTLE_SPEED_M_S: f64 = 1e-4;
/// Angular speed below which the orientation counts as at rest (rad/s).
pub const SETTLE_OMEGA_RAD_S: f64 = 1e-3;
/// How long (in τ_s) both must stay at rest before the rollout stops.
pub const SETTLE_HOLD_TAU: f64 = 0.1;
/// Default cap of a rollout's duration, in τ_s.
pub const MAX_DURATION_TAU: f64 = 6.0;
/// Most samples a rollout may return (guards against a tiny dt over a long τ_s).
pub const MAX_SAMPLES: usize = 10_000_000;

/// Where from, where to and how fast the motion goes; `None` keeps the model's own value.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseTarget {
    /// Start position (m); default the model's mean start.
    pub start_m: Option<[f64; 3]>,
    /// Start orientation; default the model's mean start orientation, or `task_orientation`.
    pub start_orientation: Option<UnitQuaternion<f64>>,
    /// Goal position (m); default the model's mean goal.
    pub goal_m: Option<[f64; 3]>,
    /// Goal orientation; default the model's mean goal orientation, or `task_orientation`.
    pub goal_orientation: Option<UnitQuaternion<f64>>,
    /// Duration factor τ_s (s); default the demonstrated one ([`LearnedModel::default_tau_s`]).
    pub tau_s: Option<f64>,
    /// The constant orientation of a model without orientation (e.g. gripper down).
    pub task_orientation: UnitQuaternion<f64>,
}

/// One generated pose (after a step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseSample {
    /// Time since the start (s).
    pub t_s: f64,
    /// Position (m).
    pub position_m: [f64; 3],
    /// Velocity (m/s).
    pub velocity_m_s: [f64; 3],
    /// Acceleration (m/s², the obstacles' coupling included).
    pub acceleration_m_s2: [f64; 3],
    /// Orientation.
    pub orientation: UnitQuaternion<f64>,
    /// Spatial angular velocity (rad/s).
    pub omega_rad_s: [f64; 3],
    /// Spatial angular acceleration (rad/s²).
    pub omega_dot_rad_s2: [f64; 3],
    /// Canonical phase s.
    pub phase: f64,
    /// Smallest clearance to an obstacle's surface over the step's sub-steps (m); `None`
    /// without obstacles.
    pub clearance_m: Option<f64>,
    /// Whether the last-resort projection of [`step_avoiding`] acted during the step.
    pub projected: bool,
}

/// A learned model's position and orientation DMPs with obstacles, stepped together.
#[derive(Debug, Clone)]
pub struct PoseDmp {
    position: CartesianDmp<3>,
    orientation: OrientationDmp,
    obstacles: Obstacles,
    avoidance: AvoidanceParams,
    /// The goal orientation when none is asked for: the model's mean, or the task orientation.
    default_goal_orientation: UnitQuaternion<f64>,
    last: PoseSample,
}

/// The sample at rest at a pose, phase 1.
fn at_rest(
    position_m: [f64; 3],
    orientation: UnitQuaternion<f64>,
    obstacles: &Obstacles,
) -> PoseSample {
    PoseSample {
        t_s: 0.0,
        position_m,
        velocity_m_s: [0.0; 3],
        acceleration_m_s2: [0.0; 3],
        orientation,
        omega_rad_s: [0.0; 3],
        omega_dot_rad_s2: [0.0; 3],
        phase: 1.0,
        clearance_m: obstacles.clearance_m(&position_m).map(|(_, c)| c),
        projected: false,
    }
}

impl PoseDmp {
    /// The model's motion at rest at `target`'s start (or the model's mean start), towards
    /// `target`'s goal (or the model's), at `target`'s τ_s (or the demonstrated one),
    /// with `obstacles` avoided by `avoidance`. Errors for a model without exactly 3 axes and a
    /// goal inside an obstacle.
    pub fn new(
        model: &LearnedModel,
        target: &PoseTarget,
        obstacles: Obstacles,
        avoidance: AvoidanceParams,
    ) -> Result<Self, MotionError> {
        avoidance.validate()?;
        let [x, y, z] = model.axes.as_slice() else {
            return Err(MotionError::InvalidParam {
                field: "model axes",
                value: model.axes.len() as f64,
                allowed: "exactly 3 (x, y, z)",
            });
        };
        let mut params = model.dmp;
        params.tau_s = target.tau_s.unwrap_or_else(|| model.default_tau_s());
        positive("tau_s", params.tau_s)?;
        let weights = [x.weights.clone(), y.weights.clone(), z.weights.clone()];
        let mut position = CartesianDmp::new(params, &weights)?;
        let start = Vector3::from(target.start_m.unwrap_or([x.start, y.start, z.start]));
        let goal = target.goal_m.unwrap_or([x.goal, y.goal, z.goal]);
        if let Some(c) = obstacles.goal_conflict(&goal, avoidance.margin_m) {
            return Err(MotionError::GoalInObstacle(c));
        }
        position.reset(&start, &Vector3::from(goal))?;
        let (mut orientation, q0, g) = match &model.orientation {
            Some(o) => (
                OrientationDmp::new(params, &o.weights)?,
                o.start()?,
                o.goal()?,
            ),
            None => {
                let zeros = std::array::from_fn(|_| vec![0.0; params.n_basis]);
                let q = target.task_orientation;
                (OrientationDmp::new(params, &zeros)?, q, q)
            }
        };
        let q0 = target.start_orientation.unwrap_or(q0);
        orientation.reset(&q0, &target.goal_orientation.unwrap_or(g))?;
        Ok(Self {
            position,
            orientation,
            last: at_rest(start.into(), q0, &obstacles),
            obstacles,
            avoidance,
            default_goal_orientation: g,
        })
    }

    /// Restarts at rest at the pose (`start_m`, `start`) towards (`goal_m`, `goal`), phase 1,
    /// keeping τ_s and the obstacles: the client starts each motion where the arm is. Refused
    /// for a goal inside an obstacle (plus the margin).
    pub fn reset(
        &mut self,
        start_m: [f64; 3],
        start: &UnitQuaternion<f64>,
        goal_m: [f64; 3],
        goal: &UnitQuaternion<f64>,
    ) -> Result<(), MotionError> {
        if let Some(c) = self
            .obstacles
            .goal_conflict(&goal_m, self.avoidance.margin_m)
        {
            return Err(MotionError::GoalInObstacle(c));
        }
        self.position
            .reset(&Vector3::from(start_m), &Vector3::from(goal_m))?;
        self.orientation.reset(start, goal)?;
        self.last = at_rest(start_m, *start, &self.obstacles);
        Ok(())
    }

    /// The goal orientation used when none is asked for: the learned mean goal orientation, or
    /// the task orientation of a model without orientation.
    pub fn default_goal_orientation(&self) -> UnitQuaternion<f64> {
        self.default_goal_orientation
    }

    /// The avoidance parameters (the margin a goal must keep from every obstacle).
    pub fn avoidance(&self) -> &AvoidanceParams {
        &self.avoidance
    }

    /// The obstacles, to add, move or remove one mid-motion (allocation-free within the
    /// capacity). The caller checks what a change means for the goal and the current pose.
    pub fn obstacles_mut(&mut self) -> &mut Obstacles {
        &mut self.obstacles
    }

    /// Moves the position goal mid-motion (continuous state); refused inside an obstacle.
    pub fn set_goal_position(&mut self, goal_m: [f64; 3]) -> Result<(), MotionError> {
        if let Some(c) = self
            .obstacles
            .goal_conflict(&goal_m, self.avoidance.margin_m)
        {
            return Err(MotionError::GoalInObstacle(c));
        }
        self.position.set_goal(&Vector3::from(goal_m))
    }

    /// Moves the orientation goal mid-motion (continuous state).
    pub fn set_goal_orientation(&mut self, goal: &UnitQuaternion<f64>) -> Result<(), MotionError> {
        self.orientation.set_goal(goal)
    }

    /// Changes τ_s of both DMPs mid-motion (continuous position and velocities).
    pub fn set_tau_s(&mut self, tau_s: f64) -> Result<(), MotionError> {
        positive("tau_s", tau_s)?;
        self.position.set_tau_s(tau_s)?;
        self.orientation.set_tau_s(tau_s)
    }

    /// The current duration factor τ_s (s).
    pub fn tau_s(&self) -> f64 {
        self.orientation.params().tau_s
    }

    /// The position goal (m).
    pub fn goal_position_m(&self) -> [f64; 3] {
        self.position.goal().into()
    }

    /// The orientation goal.
    pub fn goal_orientation(&self) -> UnitQuaternion<f64> {
        self.orientation.goal()
    }

    /// The obstacles avoided.
    pub fn obstacles(&self) -> &Obstacles {
        &self.obstacles
    }

    /// The latest pose (the start before the first step).
    pub fn sample(&self) -> PoseSample {
        self.last
    }

    /// Distance (m) and angle (rad) from the latest pose to the goal.
    pub fn goal_errors(&self) -> (f64, f64) {
        let p = Vector3::from(self.last.position_m) - self.position.goal();
        let a = angular_distance_rad(&self.last.orientation, &self.orientation.goal());
        (p.norm(), a)
    }

    /// Advances both DMPs by `dt_s` in equal sub-steps of at most [`MAX_SUBSTEP_S`]
    /// (allocation-free).
    pub fn step(&mut self, dt_s: f64) -> Result<PoseSample, MotionError> {
        positive("dt_s", dt_s)?;
        // The tiny shrink keeps dt = k ms at exactly k sub-steps despite rounding in the ratio.
        let n = ((dt_s / MAX_SUBSTEP_S) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
        let h = dt_s / n as f64;
        let mut clearance = f64::INFINITY;
        let mut projected = false;
        let mut pos = self.position.state();
        for _ in 0..n {
            if self.obstacles.is_empty() {
                pos = self.position.step(h)?;
            } else {
                let s = step_avoiding(&mut self.position, &self.obstacles, &self.avoidance, h)?;
                clearance = clearance.min(s.clearance_m);
                projected |= s.projected;
                pos = s.state;
            }
            self.orientation.step(h)?;
        }
        let o = self.orientation.state();
        self.last = PoseSample {
            t_s: self.last.t_s + dt_s,
            position_m: pos.position.into(),
            velocity_m_s: pos.velocity.into(),
            acceleration_m_s2: pos.acceleration.into(),
            orientation: o.q,
            omega_rad_s: o.omega_rad_s.into(),
            omega_dot_rad_s2: o.omega_dot_rad_s2.into(),
            phase: o.phase,
            clearance_m: (!self.obstacles.is_empty()).then_some(clearance),
            projected,
        };
        Ok(self.last)
    }
}

/// Options of [`rollout`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RolloutOptions {
    /// Goal, orientation and τ_s.
    pub target: PoseTarget,
    /// Spacing of the returned samples (s), in [1e-4, 1]; integration uses ≤ 1 ms sub-steps.
    pub dt_s: f64,
    /// The obstacle coupling's parameters.
    pub avoidance: AvoidanceParams,
    /// Cap on the duration (s); default [`MAX_DURATION_TAU`]·τ_s.
    pub max_duration_s: Option<f64>,
}

/// Summary figures of a [`rollout`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RolloutSummary {
    /// Distance from the final position to the goal (m).
    pub final_position_error_m: f64,
    /// Angle from the final orientation to the goal orientation (rad).
    pub final_orientation_error_rad: f64,
    /// Smallest clearance to any obstacle's surface over every sub-step (m; ≥ the avoidance
    /// margin unless obstacles overlap); `None` without obstacles.
    pub min_obstacle_clearance_m: Option<f64>,
    /// Output steps (of `dt_s`) during which the last-resort projection of [`step_avoiding`]
    /// acted (normally 0: the coupling keeps the motion off the margin).
    pub projected_steps: usize,
    /// Whether the stopping rule was met (else the duration cap ended the run).
    pub settled: bool,
    /// Time of the last sample (s).
    pub duration_s: f64,
    /// τ_s used (s).
    pub tau_s: f64,
    /// Start position used (m).
    pub start_m: [f64; 3],
    /// Start orientation used.
    pub start_orientation: UnitQuaternion<f64>,
    /// Goal position used (m).
    pub goal_m: [f64; 3],
    /// Goal orientation used.
    pub goal_orientation: UnitQuaternion<f64>,
}

/// A rollout: the samples (t = 0 first) and the summary.
#[derive(Debug, Clone, PartialEq)]
pub struct Rollout {
    /// Poses every `dt_s` from the start to the end.
    pub samples: Vec<PoseSample>,
    /// Summary figures.
    pub summary: RolloutSummary,
}

/// Integrates `model` from its start until it has settled (see the module doc's stopping
/// rule), avoiding `obstacles`.
pub fn rollout(
    model: &LearnedModel,
    obstacles: Obstacles,
    opts: &RolloutOptions,
) -> Result<Rollout, MotionError> {
    if !(opts.dt_s.is_finite() && (1e-4..=1.0).contains(&opts.dt_s)) {
        return Err(MotionError::InvalidParam {
            field: "dt_s",
            value: opts.dt_s,
            allowed: "in [1e-4, 1] s",
        });
    }
    let mut pose = PoseDmp::new(model, &opts.target, obstacles, opts.avoidance)?;
    let tau = pose.tau_s();
    let max_s = opts.max_duration_s.unwrap_or(MAX_DURATION_TAU * tau);
    positive("max_duration_s", max_s)?;
    let max_steps = (max_s / opts.dt_s).ceil();
    if max_steps >= MAX_SAMPLES as f64 {
        return Err(MotionError::InvalidParam {
            field: "max_duration_s / dt_s",
            value: max_steps,
            allowed: "below 1e7 samples",
        });
    }
    let mut samples = Vec::with_capacity(max_steps as usize + 1);
    samples.push(pose.sample());
    let first = pose.sample();
    let (mut min_clearance, mut projected_steps) = (pose.sample().clearance_m, 0);
    let (mut at_rest_s, mut settled) = (0.0, false);
    for k in 1..=max_steps as usize {
        let mut s = pose.step(opts.dt_s)?;
        // k·dt rather than the running sum, so the times print as the grid they are.
        s.t_s = k as f64 * opts.dt_s;
        samples.push(s);
        if let Some(c) = s.clearance_m {
            min_clearance = Some(min_clearance.map_or(c, |m: f64| m.min(c)));
        }
        projected_steps += usize::from(s.projected);
        let resting = Vector3::from(s.velocity_m_s).norm() < SETTLE_SPEED_M_S
            && Vector3::from(s.omega_rad_s).norm() < SETTLE_OMEGA_RAD_S;
        at_rest_s = if resting { at_rest_s + opts.dt_s } else { 0.0 };
        if s.t_s >= SETTLE_AFTER_TAU * tau && at_rest_s >= SETTLE_HOLD_TAU * tau {
            settled = true;
            break;
        }
    }
    let (pos_err, ang_err) = pose.goal_errors();
    Ok(Rollout {
        summary: RolloutSummary {
            final_position_error_m: pos_err,
            final_orientation_error_rad: ang_err,
            min_obstacle_clearance_m: min_clearance,
            projected_steps,
            settled,
            duration_s: samples.last().map_or(0.0, |s| s.t_s),
            tau_s: tau,
            start_m: first.position_m,
            start_orientation: first.orientation,
            goal_m: pose.goal_position_m(),
            goal_orientation: pose.goal_orientation(),
        },
        samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::learning::{LearnOptions, Method, learn};
    use crate::obstacle::Obstacle;
    use crate::quaternion::from_rotation_vector;
    use crate::synth::{gripper_down, synth_demos, synth_oriented_demos};
    use std::sync::OnceLock;

    /// The model of the shipped oriented set (seed 1, 5 demonstrations), learned once.
    fn oriented_model() -> &'static LearnedModel {
        static M: OnceLock<LearnedModel> = OnceLock::new();
        M.get_or_init(|| {
            learn(&synth_oriented_demos(1, 5), &LearnOptions::default())
                .unwrap()
                .model
        })
    }

    fn options(target: PoseTarget) -> RolloutOptions {
        RolloutOptions {
            target,
            dt_s: 0.01,
            avoidance: AvoidanceParams::default(),
            max_duration_s: None,
        }
    }

    fn learned_target() -> PoseTarget {
        PoseTarget {
            start_m: None,
            start_orientation: None,
            goal_m: None,
            goal_orientation: None,
            tau_s: None,
            task_orientation: gripper_down(),
        }
    }

    fn obstacles(list: &[([f64; 3], f64)]) -> Obstacles {
        let mut o = Obstacles::with_capacity(list.len()).unwrap();
        for (i, (c, r)) in list.iter().enumerate() {
            o.add(Obstacle {
                id: i as u32,
                centre_m: *c,
                radius_m: *r,
            })
            .unwrap();
        }
        o
    }

    #[test]
    fn new_goal_and_doubled_tau_are_reached() {
        let m = oriented_model();
        let learned = rollout(m, obstacles(&[]), &options(learned_target())).unwrap();
        let goal = m.orientation.as_ref().unwrap().goal().unwrap();
        let new_goal_m = [
            m.axes[0].goal + 0.05,
            m.axes[1].goal - 0.04,
            m.axes[2].goal + 0.03,
        ];
        let new_q = from_rotation_vector(&Vector3::new(0.2, -0.3, 0.4)) * goal;
        let target = PoseTarget {
            goal_m: Some(new_goal_m),
            goal_orientation: Some(new_q),
            tau_s: Some(2.0 * m.default_tau_s()),
            ..learned_target()
        };
        let r = rollout(m, obstacles(&[]), &options(target)).unwrap();
        let (a, b) = (&learned.summary, &r.summary);
        println!(
            "learned goal, tau {:.1} s: {:.2e} m, {:.2e} rad, settled at {:.2} s; new goal \
             (+5, -4, +3 cm, 31 deg), tau {:.1} s: {:.2e} m, {:.2e} rad, settled at {:.2} s",
            a.tau_s,
            a.final_position_error_m,
            a.final_orientation_error_rad,
            a.duration_s,
            b.tau_s,
            b.final_position_error_m,
            b.final_orientation_error_rad,
            b.duration_s
        );
        for s in [a, b] {
            assert!(s.settled && s.min_obstacle_clearance_m.is_none());
            assert!(s.final_position_error_m <= 1e-3 && s.final_orientation_error_rad <= 1e-3);
        }
        assert_eq!(b.goal_m, new_goal_m);
        // Twice τ_s is twice as slow: it settles later, no earlier than 1.5 τ_s.
        assert!(b.duration_s >= 3.0 && b.duration_s > 1.5 * a.duration_s);
        assert_eq!(r.samples.len(), (b.duration_s / 0.01).round() as usize + 1);
        // It starts at rest at the model's start and follows the learned wrist turn.
        let first = &r.samples[0];
        assert_eq!(first.t_s, 0.0);
        assert_eq!(first.position_m[0], m.axes[0].start);
        let start_q = m.orientation.as_ref().unwrap().start().unwrap();
        assert!(angular_distance_rad(&first.orientation, &start_q) < 1e-12);
    }

    #[test]
    fn an_obstacle_on_the_path_is_avoided_and_the_goal_still_reached() {
        let m = oriented_model();
        let free = rollout(m, obstacles(&[]), &options(learned_target())).unwrap();
        let (start, goal) = (
            Vector3::from(free.samples[0].position_m),
            Vector3::from(free.summary.goal_m),
        );
        // Centre the obstacle on the reproduced path where it is farthest from start and goal.
        let centre = free
            .samples
            .iter()
            .map(|s| Vector3::from(s.position_m))
            .max_by(|a, b| {
                let d = |p: &Vector3<f64>| (p - start).norm().min((p - goal).norm());
                d(a).total_cmp(&d(b))
            })
            .unwrap();
        let radius = 0.05;
        let r = rollout(
            m,
            obstacles(&[(centre.into(), radius)]),
            &options(learned_target()),
        )
        .unwrap();
        let s = &r.summary;
        let closest = r
            .samples
            .iter()
            .map(|p| (Vector3::from(p.position_m) - centre).norm())
            .fold(f64::INFINITY, f64::min);
        println!(
            "obstacle r = 5 cm at ({:.3}, {:.3}, {:.3}): closest sample {:.4} m from the centre, \
             min clearance {:.4} m over all sub-steps, {} projected steps, goal error {:.2e} m, \
             orientation {:.2e} rad, settled at {:.2} s",
            centre.x,
            centre.y,
            centre.z,
            closest,
            s.min_obstacle_clearance_m.unwrap(),
            s.projected_steps,
            s.final_position_error_m,
            s.final_orientation_error_rad,
            s.duration_s
        );
        assert!(closest >= radius, "{closest}");
        assert!(s.min_obstacle_clearance_m.unwrap() >= 0.0);
        assert!(s.settled && s.final_position_error_m <= 1e-3);
        assert!(s.final_orientation_error_rad <= 1e-3);
    }

    #[test]
    fn bad_requests_are_refused_with_their_reason() {
        let m = oriented_model();
        let goal = [m.axes[0].goal, m.axes[1].goal, m.axes[2].goal];
        let e = rollout(m, obstacles(&[(goal, 0.03)]), &options(learned_target())).unwrap_err();
        assert!(matches!(e, MotionError::GoalInObstacle(_)));
        assert!(e.to_string().contains("unreachable"), "{e}");
        for dt in [0.0, 2.0, f64::NAN] {
            let o = RolloutOptions {
                dt_s: dt,
                ..options(learned_target())
            };
            assert!(
                rollout(m, obstacles(&[]), &o)
                    .unwrap_err()
                    .to_string()
                    .contains("dt_s")
            );
        }
        let o = options(PoseTarget {
            tau_s: Some(-1.0),
            ..learned_target()
        });
        assert!(
            rollout(m, obstacles(&[]), &o)
                .unwrap_err()
                .to_string()
                .contains("tau_s")
        );
        let mut two = m.clone();
        two.axes.pop();
        assert!(rollout(&two, obstacles(&[]), &options(learned_target())).is_err());
        let mut pose =
            PoseDmp::new(m, &learned_target(), obstacles(&[]), Default::default()).unwrap();
        assert!(pose.step(0.0).is_err());
        let mut pose = PoseDmp::new(
            m,
            &learned_target(),
            obstacles(&[([1.0, 1.0, 1.0], 0.1)]),
            Default::default(),
        )
        .unwrap();
        assert!(pose.set_goal_position([1.0, 1.0, 1.05]).is_err());
        assert!(pose.set_goal_position(goal).is_ok());
    }

    #[test]
    fn a_model_without_orientation_keeps_the_task_orientation() {
        let m = learn(
            &synth_demos(1, 3),
            &LearnOptions {
                method: Method::Lsm,
                ..Default::default()
            },
        )
        .unwrap()
        .model;
        assert!(m.orientation.is_none());
        let r = rollout(&m, obstacles(&[]), &options(learned_target())).unwrap();
        assert!(r.samples.iter().all(|s| s.orientation == gripper_down()));
        assert!(r.summary.settled && r.summary.final_position_error_m <= 1e-3);
        // Asked to turn, it turns as the plain spring of the DMP and arrives.
        let turned = from_rotation_vector(&Vector3::new(0.0, 0.0, 1.0)) * gripper_down();
        let r = rollout(
            &m,
            obstacles(&[]),
            &options(PoseTarget {
                goal_orientation: Some(turned),
                ..learned_target()
            }),
        )
        .unwrap();
        println!(
            "position-only model turned by 1 rad: {:.2e} rad at {:.2} s",
            r.summary.final_orientation_error_rad, r.summary.duration_s
        );
        assert!(r.summary.final_orientation_error_rad <= 1e-3);
    }

    #[test]
    fn the_demonstrated_pace_and_a_new_start() {
        let m = oriented_model();
        let demos = synth_oriented_demos(1, 5);
        let mean_s = demos.iter().map(|d| d.duration_s()).sum::<f64>() / 5.0;
        let r = rollout(m, obstacles(&[]), &options(learned_target())).unwrap();
        assert_eq!(r.summary.tau_s, mean_s);
        // A file without timing runs at the DMP's 1 s.
        let untimed = LearnedModel {
            timing: None,
            ..m.clone()
        };
        let r1 = rollout(&untimed, obstacles(&[]), &options(learned_target())).unwrap();
        assert_eq!(r1.summary.tau_s, 1.0);
        // From another start pose the motion starts there, at rest, and still arrives.
        let start_m = [
            m.axes[0].start - 0.04,
            m.axes[1].start + 0.03,
            m.axes[2].start + 0.02,
        ];
        let start_q = from_rotation_vector(&Vector3::new(0.0, 0.3, -0.2))
            * m.orientation.as_ref().unwrap().start().unwrap();
        let target = PoseTarget {
            start_m: Some(start_m),
            start_orientation: Some(start_q),
            ..learned_target()
        };
        let r = rollout(m, obstacles(&[]), &options(target)).unwrap();
        let first = &r.samples[0];
        assert_eq!(first.position_m, start_m);
        assert_eq!(r.summary.start_m, start_m);
        assert!(angular_distance_rad(&first.orientation, &start_q) < 1e-12);
        assert!(angular_distance_rad(&r.summary.start_orientation, &start_q) < 1e-12);
        assert!(r.summary.settled && r.summary.final_position_error_m <= 1e-3);
        assert!(r.summary.final_orientation_error_rad <= 1e-3);
    }

    #[test]
    fn sampling_does_not_change_the_integration() {
        // 10 ms samples are ten 1 ms client ticks: the same poses at the same times.
        let m = oriented_model();
        let mut a = PoseDmp::new(m, &learned_target(), obstacles(&[]), Default::default()).unwrap();
        let mut b = a.clone();
        for _ in 0..50 {
            let sa = a.step(0.01).unwrap();
            let mut sb = b.sample();
            for _ in 0..10 {
                sb = b.step(0.001).unwrap();
            }
            let dp = (Vector3::from(sa.position_m) - Vector3::from(sb.position_m)).norm();
            assert!(dp < 1e-12, "{dp}");
            assert!(angular_distance_rad(&sa.orientation, &sb.orientation) < 1e-9);
        }
    }
}
