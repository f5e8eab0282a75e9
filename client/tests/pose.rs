//! The client streaming a learned orientation and keeping out of obstacles, against a daemon
//! that follows the setpoints exactly: the learned wrist turn and a commanded goal orientation
//! are reached, a goal orientation change mid-motion does not jump the joint velocities, no
//! streamed setpoint puts the end frame inside an obstacle, and obstacle requests are refused
//! with their reasons.

mod common;

use common::Arm;
use lfd_client::{
    ArmView, GoalCommand, MotionClient, MotionEvent, ObstacleChange, OutgoingSetpoint,
};
use lfd_ipc::{DaemonState, GoalReplyReason};
use lfd_motion::obstacle::Obstacle;
use nalgebra::{UnitQuaternion, Vector3};

on_arms!([baxter, ur5]:
    the_learned_wrist_turn_and_a_commanded_orientation_are_reached,
    an_orientation_retarget_mid_motion_does_not_jump_the_joint_velocities,
    no_setpoint_puts_the_end_frame_inside_an_obstacle_on_the_path,
    obstacle_requests_are_refused_with_their_reasons,
);

/// A daemon that reaches every setpoint at its due tick.
struct Daemon<const N: usize> {
    view: ArmView<N>,
}

impl<const N: usize> Daemon<N> {
    fn new(arm: &Arm<N>) -> Self {
        Daemon {
            view: ArmView {
                tick: 1_000,
                state: DaemonState::Holding,
                q_rad: arm.start_q_rad,
            },
        }
    }

    /// Runs periods until the motion ends; every setpoint sent, in order.
    fn run(
        &mut self,
        client: &mut MotionClient<N>,
        max_ticks: usize,
        mut between: impl FnMut(usize, &mut MotionClient<N>),
    ) -> (MotionEvent, Vec<OutgoingSetpoint<N>>) {
        let mut sent: Vec<OutgoingSetpoint<N>> = Vec::new();
        for k in 0..max_ticks {
            between(k, client);
            self.view.tick += 1;
            if let Some(s) = sent.iter().rev().find(|s| s.due_tick <= self.view.tick) {
                self.view.q_rad = s.q_rad;
                self.view.state = DaemonState::Tracking;
            }
            client.observe(self.view);
            if let Some(e) = client.tick(|s| sent.push(*s)) {
                return (e, sent);
            }
        }
        panic!("no motion event in {max_ticks} ticks");
    }
}

fn goal(xyz_m: [f64; 3], orientation: Option<UnitQuaternion<f64>>, retarget: bool) -> GoalCommand {
    GoalCommand {
        xyz_m: Vector3::from(xyz_m),
        orientation,
        tau_s: Some(2.0),
        retarget,
    }
}

/// The end frame's angle (rad) and distance (m) to the goal of a finished motion.
fn finished(event: &MotionEvent) -> (f64, f64) {
    match event {
        MotionEvent::Finished {
            distance_to_goal_m,
            angle_to_goal_rad,
            ..
        } => (*angle_to_goal_rad, *distance_to_goal_m),
        other => panic!("expected Finished, got {other:?}"),
    }
}

fn the_learned_wrist_turn_and_a_commanded_orientation_are_reached<const N: usize>(arm: &Arm<N>) {
    let mut client = common::client_with(arm, common::oriented_model(arm));
    let mut daemon = Daemon::new(arm);
    client.observe(daemon.view);
    let task = arm.params.task_orientation();
    client
        .request_goal(&goal(arm.goal_a_m, None, false))
        .unwrap();
    // Without an orientation the goal is the learned one: the task orientation turned ≈ 75°
    // about the vertical.
    let learned = client.streamer().goal_orientation();
    let turn = (learned * task.inverse()).scaled_axis();
    assert!((turn.norm() - 75f64.to_radians()).abs() < 0.05, "{turn}");
    assert!(turn.xy().norm() < 0.02, "{turn}");
    let (angle, distance) = finished(&daemon.run(&mut client, 10_000, |_, _| {}).0);
    let tol = arm.params.arrival_tolerance_rad;
    println!(
        "{}: learned goal orientation reached to {angle:.2e} rad, {distance:.2e} m",
        arm.name
    );
    assert!(angle <= tol && distance <= 2.0 * arm.params.arrival_tolerance_m);

    // A commanded orientation: the task orientation turned 1 rad about the vertical (short of
    // the learned 1.3 rad: Baxter's last wrist joint has no room for much more from where the
    // learned motion leaves it) and tilted 0.1 rad.
    let commanded = UnitQuaternion::from_scaled_axis(Vector3::new(0.1, 0.0, 1.0)) * task;
    client
        .request_goal(&goal(arm.goal_b_m, Some(commanded), false))
        .unwrap();
    assert_eq!(client.streamer().goal_orientation(), commanded);
    let (event, sent) = daemon.run(&mut client, 10_000, |_, _| {});
    let (angle, distance) = finished(&event);
    let end = client
        .streamer()
        .pose_at(&sent.last().unwrap().q_rad)
        .rotation;
    println!(
        "{}: commanded orientation reached to {angle:.2e} rad, {distance:.2e} m",
        arm.name
    );
    assert!(angle <= tol && end.angle_to(&commanded) <= tol);
    assert!(distance <= 2.0 * arm.params.arrival_tolerance_m);
}

/// The largest ratio, over consecutive setpoints and joints, of the step in q̇_d to what the
/// commanded accelerations allow in one tick, dt·max(|q̈_d|) at either end (plus 1e-4 rad/s
/// for rounding): ≤ 1 means q̇_d is continuous, its changes all accounted for by q̈_d.
fn velocity_step_over_acceleration<const N: usize>(sp: &[OutgoingSetpoint<N>], dt_s: f64) -> f64 {
    sp.windows(2)
        .flat_map(|w| {
            (0..N).map(move |j| {
                let step = (w[1].qdot_rad_s[j] - w[0].qdot_rad_s[j]).abs();
                let allowed =
                    dt_s * w[0].qddot_rad_s2[j].abs().max(w[1].qddot_rad_s2[j].abs()) + 1e-4;
                step / allowed
            })
        })
        .fold(0.0, f64::max)
}

fn an_orientation_retarget_mid_motion_does_not_jump_the_joint_velocities<const N: usize>(
    arm: &Arm<N>,
) {
    let mut client = common::client_with(arm, common::oriented_model(arm));
    let mut daemon = Daemon::new(arm);
    client.observe(daemon.view);
    let task = arm.params.task_orientation();
    client
        .request_goal(&goal(arm.goal_a_m, None, false))
        .unwrap();
    let new = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 0.6)) * task;
    let mut retargeted_at = None;
    let (event, sent) = daemon.run(&mut client, 10_000, |k, c| {
        if k == 700 {
            c.request_goal(&goal(arm.goal_b_m, Some(new), true))
                .expect("retarget accepted");
            retargeted_at = Some(k);
        }
    });
    assert!(retargeted_at.is_some());
    let (angle, _) = finished(&event);
    assert!(angle <= arm.params.arrival_tolerance_rad, "{angle}");
    // Around the retarget (±50 setpoints) every step of q̇_d is one the commanded q̈_d
    // accounts for: the DMPs' velocities are states, a new goal only changes accelerations.
    let i = sent.len().min(700);
    let ratio = velocity_step_over_acceleration(&sent[i - 50..i + 50], arm.params.dt_s);
    let peak = sent[i - 50..i + 50]
        .windows(2)
        .map(|w| (w[1].qdot_rad_s - w[0].qdot_rad_s).amax())
        .fold(0.0, f64::max);
    println!(
        "{}: around the retarget the largest q̇_d step is {peak:.2e} rad/s, {ratio:.2} of what \
         q̈_d allows",
        arm.name
    );
    // 1.5 leaves room for J⁺ differentiating q̇_d and q̈_d separately; a reset ω would step
    // q̇_d by the whole wrist velocity, tens of times that.
    assert!(ratio <= 1.5, "q̇_d stepped {ratio} times what q̈_d allows");
}

fn no_setpoint_puts_the_end_frame_inside_an_obstacle_on_the_path<const N: usize>(arm: &Arm<N>) {
    let model = common::oriented_model(arm);
    // The free path first, to put the obstacle where it is farthest from start and goal.
    let mut free = common::client_with(arm, model);
    let mut daemon = Daemon::new(arm);
    free.observe(daemon.view);
    free.request_goal(&goal(arm.goal_a_m, None, false)).unwrap();
    let (_, path) = daemon.run(&mut free, 10_000, |_, _| {});
    let start = free.streamer().position_at(&arm.start_q_rad);
    let end = Vector3::from(arm.goal_a_m);
    let centre = path
        .iter()
        .map(|s| s.x_m)
        .max_by(|a, b| {
            let d = |p: &Vector3<f64>| (p - start).norm().min((p - end).norm());
            d(a).total_cmp(&d(b))
        })
        .unwrap();
    let radius_m = 0.05;

    let mut client = common::client_with(arm, model);
    let mut daemon = Daemon::new(arm);
    client.observe(daemon.view);
    client
        .request_obstacle(&ObstacleChange::Add(Obstacle {
            id: 1,
            centre_m: centre.into(),
            radius_m,
        }))
        .expect("obstacle accepted");
    client
        .request_goal(&goal(arm.goal_a_m, None, false))
        .unwrap();
    let (event, sent) = daemon.run(&mut client, 20_000, |_, _| {});
    let (angle, distance) = finished(&event);
    let closest = sent
        .iter()
        .map(|s| (client.streamer().position_at(&s.q_rad) - centre).norm())
        .fold(f64::INFINITY, f64::min);
    println!(
        "{}: obstacle r = 5 cm on the path: end frame at least {closest:.4} m from its centre; \
         goal {distance:.2e} m, {angle:.2e} rad",
        arm.name
    );
    assert!(closest >= radius_m, "{closest}");
    assert!(distance <= 2.0 * arm.params.arrival_tolerance_m);
}

fn obstacle_requests_are_refused_with_their_reasons<const N: usize>(arm: &Arm<N>) {
    let mut client = common::client(arm);
    let at = |id, centre_m: [f64; 3], radius_m| Obstacle {
        id,
        centre_m,
        radius_m,
    };
    let far = [arm.goal_b_m[0], arm.goal_b_m[1], arm.goal_b_m[2] + 0.3];
    assert_eq!(
        client.request_obstacle(&ObstacleChange::Add(at(1, far, 0.05))),
        Err(GoalReplyReason::NotReady),
        "no arm state yet"
    );
    client.observe(ArmView {
        tick: 1_000,
        state: DaemonState::Holding,
        q_rad: arm.start_q_rad,
    });
    let add = |c: &mut MotionClient<N>, o| c.request_obstacle(&ObstacleChange::Add(o));
    assert_eq!(add(&mut client, at(1, far, 0.05)), Ok(()));
    assert_eq!(
        add(&mut client, at(1, far, 0.05)),
        Err(GoalReplyReason::ObstacleExists)
    );
    for r in [0.0, -0.1, 2.5] {
        assert_eq!(
            add(&mut client, at(2, far, r)),
            Err(GoalReplyReason::InvalidObstacle),
            "radius {r}"
        );
    }
    assert_eq!(
        add(&mut client, at(2, [f64::NAN, 0.0, 0.0], 0.05)),
        Err(GoalReplyReason::NonFinite)
    );
    let hand = client.streamer().position_at(&arm.start_q_rad);
    assert_eq!(
        add(&mut client, at(2, hand.into(), 0.05)),
        Err(GoalReplyReason::ArmInObstacle)
    );
    assert_eq!(
        client.request_obstacle(&ObstacleChange::Move(at(9, far, 0.05))),
        Err(GoalReplyReason::UnknownObstacle)
    );
    assert_eq!(
        client.request_obstacle(&ObstacleChange::Remove(9)),
        Err(GoalReplyReason::UnknownObstacle)
    );
    // A goal inside an obstacle (plus the margin) is refused; so is an obstacle moved onto the
    // running motion's goal.
    let mut inside = far;
    inside[2] -= 0.04;
    assert_eq!(
        client.request_goal(&goal(inside, None, false)),
        Err(GoalReplyReason::GoalInObstacle)
    );
    client
        .request_goal(&goal(arm.goal_a_m, None, false))
        .unwrap();
    assert_eq!(
        client.request_obstacle(&ObstacleChange::Move(at(1, arm.goal_a_m, 0.02))),
        Err(GoalReplyReason::GoalInObstacle)
    );
    assert_eq!(
        client
            .streamer()
            .pose()
            .obstacles()
            .get(1)
            .unwrap()
            .centre_m,
        far
    );
    // Fill the set: the one beyond the capacity is refused.
    for id in 2..=common::MAX_OBSTACLES as u32 {
        let c = [far[0], far[1] + 0.001 * f64::from(id), far[2]];
        assert_eq!(add(&mut client, at(id, c, 0.01)), Ok(()), "{id}");
    }
    assert_eq!(
        add(&mut client, at(100, far, 0.01)),
        Err(GoalReplyReason::TooManyObstacles)
    );
    assert_eq!(client.request_obstacle(&ObstacleChange::Remove(1)), Ok(()));
    assert_eq!(add(&mut client, at(100, far, 0.01)), Ok(()));
}
