//! After construction the client's streaming never allocates: goal checks (IK with
//! restarts), a retarget, obstacle changes, and every tick's pose DMP step (position,
//! orientation, obstacle coupling), IK solve, derivatives and end-frame check — on every arm.

mod common;

use common::Arm;
use lfd_client::{ArmView, GoalCommand, JointVector, MotionClient, MotionEvent, ObstacleChange};
use lfd_ipc::DaemonState;
use lfd_motion::obstacle::Obstacle;
use lfd_rt::alloc_count::CountingAllocator;
use nalgebra::UnitQuaternion;
use nalgebra::Vector3;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

on_arms!([baxter, ur5]:
    streaming_a_motion_is_allocation_free,
    streaming_an_oriented_motion_around_obstacles_is_allocation_free,
);

/// Streams the motion `first` starts to its end against a daemon that follows the setpoints,
/// calling `at(k, client)` before each period; asserts it finishes with many setpoints and that
/// this thread allocated nothing from `first` on.
fn stream_without_allocating<const N: usize>(
    arm: &Arm<N>,
    client: &mut MotionClient<N>,
    first: impl FnOnce(&mut MotionClient<N>),
    mut at: impl FnMut(usize, &mut MotionClient<N>),
) {
    let mut view = ArmView {
        tick: 1_000,
        state: DaemonState::Holding,
        q_rad: arm.start_q_rad,
    };
    client.observe(view);
    let mut sent = 0usize;
    let mut newest_q_rad = JointVector::<N>::zeros();
    let mut event = None;

    let before = CountingAllocator::this_thread();
    first(client);
    for k in 0..10_000 {
        at(k, client);
        view.tick += 1;
        if sent > 0 {
            view.state = DaemonState::Tracking;
            view.q_rad = newest_q_rad;
        }
        client.observe(view);
        event = client.tick(|s| {
            sent += 1;
            newest_q_rad = s.q_rad;
        });
        if event.is_some() {
            break;
        }
    }
    let after = CountingAllocator::this_thread();

    assert!(
        matches!(event, Some(MotionEvent::Finished { motion_id: 1, .. })),
        "{}: {event:?}",
        arm.name
    );
    assert!(sent > 1000, "{}: {sent} setpoints", arm.name);
    assert_eq!(
        after - before,
        0,
        "{}: allocations while streaming",
        arm.name
    );
}

fn goal(xyz_m: [f64; 3], orientation: Option<UnitQuaternion<f64>>, retarget: bool) -> GoalCommand {
    GoalCommand {
        xyz_m: Vector3::from(xyz_m),
        orientation,
        tau_s: Some(1.0),
        retarget,
    }
}

/// A τ_s = 1 s motion to goal A, retargeted to goal B after 300 ticks.
fn streaming_a_motion_is_allocation_free<const N: usize>(arm: &Arm<N>) {
    let mut client = common::client(arm);
    stream_without_allocating(
        arm,
        &mut client,
        |c| {
            c.request_goal(&goal(arm.goal_a_m, None, false)).unwrap();
        },
        |k, c| {
            if k == 300 {
                c.request_goal(&goal(arm.goal_b_m, None, true)).unwrap();
            }
        },
    );
}

/// The same with the learned orientation, a commanded goal orientation on the retarget, and
/// obstacles added, moved and removed mid-motion.
fn streaming_an_oriented_motion_around_obstacles_is_allocation_free<const N: usize>(arm: &Arm<N>) {
    let mut client = common::client_with(arm, common::oriented_model(arm));
    let turned = UnitQuaternion::from_scaled_axis(Vector3::new(0.0, 0.0, 1.0))
        * arm.params.task_orientation();
    let obstacle = |id, dz_m: f64| Obstacle {
        id,
        centre_m: [arm.goal_b_m[0], arm.goal_b_m[1], arm.goal_b_m[2] + dz_m],
        radius_m: 0.03,
    };
    let change = |c: &mut MotionClient<N>, ch| c.request_obstacle(&ch).unwrap();
    stream_without_allocating(
        arm,
        &mut client,
        |c| {
            change(c, ObstacleChange::Add(obstacle(1, 0.25)));
            c.request_goal(&goal(arm.goal_a_m, None, false)).unwrap();
        },
        |k, c| match k {
            200 => change(c, ObstacleChange::Add(obstacle(2, 0.35))),
            300 => {
                c.request_goal(&goal(arm.goal_b_m, Some(turned), true))
                    .unwrap();
            }
            400 => change(c, ObstacleChange::Move(obstacle(1, 0.2))),
            500 => change(c, ObstacleChange::Remove(2)),
            _ => {}
        },
    );
    assert_eq!(client.streamer().pose().obstacles().len(), 1);
}
