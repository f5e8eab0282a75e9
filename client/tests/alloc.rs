//! After construction the client's streaming never allocates: goal checks (IK with
//! restarts), a retarget, and every tick's DMP step, IK solve and derivatives — on every arm.

mod common;

use common::Arm;
use lfd_client::{ArmView, GoalCommand, JointVector, MotionEvent};
use lfd_ipc::DaemonState;
use lfd_rt::alloc_count::CountingAllocator;
use nalgebra::Vector3;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

on_arms!([baxter, ur5]: streaming_a_motion_is_allocation_free);

/// A τ_s = 1 s motion to goal A, retargeted to goal B after 300 ticks, streamed to its end
/// against a daemon that follows the setpoints; this thread's allocations are counted from
/// the first goal on.
fn streaming_a_motion_is_allocation_free<const N: usize>(arm: &Arm<N>) {
    let mut client = common::client(arm);
    let mut view = ArmView {
        tick: 1_000,
        state: DaemonState::Holding,
        q_rad: arm.start_q_rad,
    };
    client.observe(view);
    let goal = |xyz_m: [f64; 3], retarget: bool| GoalCommand {
        xyz_m: Vector3::from(xyz_m),
        tau_s: Some(1.0),
        retarget,
    };
    let mut sent = 0usize;
    let mut newest_q_rad = JointVector::<N>::zeros();
    let mut event = None;

    let before = CountingAllocator::this_thread();
    client.request_goal(&goal(arm.goal_a_m, false)).unwrap();
    for k in 0..10_000 {
        if k == 300 {
            client.request_goal(&goal(arm.goal_b_m, true)).unwrap();
        }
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
