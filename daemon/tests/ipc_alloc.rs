//! The loop's IPC calls after arming: what allocates, exactly.
//!
//! iceoryx2 0.10 allocates one reference-counted block per loaned sample
//! (`ChunkMutSharedState::new` in `loan_uninit`), with no public way around it. This test
//! pins that: a tick's IPC work (take the newest plant state, drain setpoints, publish the
//! command, notify an event-waiting plant and publish the arm state) allocates exactly once per published sample and nothing else,
//! so an iceoryx2 upgrade that removes the allocation (or adds one) shows up here.

use lfd_ipc::{
    ArmIdentity, ArmMessage, ArmState, IpcService, MESSAGE_VERSION, PlantState, ServiceNames,
    Setpoint, Topic, TorqueCommand,
};

use lfd_rt::alloc_count::CountingAllocator;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn a_ticks_ipc_allocates_only_inside_iceoryx2s_loan_once_per_sample() {
    let names = ServiceNames::new(&lfd_ipc::unique_prefix("ipcalloc")).unwrap();
    let node = lfd_ipc::create_node::<IpcService>("ipc-alloc-test").unwrap();
    let command = lfd_ipc::open_publisher::<IpcService, TorqueCommand>(&node, &names).unwrap();
    let arm = lfd_ipc::open_publisher::<IpcService, ArmState>(&node, &names).unwrap();
    let state = lfd_ipc::open_subscriber::<IpcService, PlantState>(&node, &names).unwrap();
    let setpoints = lfd_ipc::open_subscriber::<IpcService, Setpoint>(&node, &names).unwrap();
    let command_event =
        lfd_ipc::open_notifier::<IpcService>(&node, &names, Topic::CommandEvent).unwrap();
    // A plant waiting by event is connected, so the notify below really signals.
    let plant_node = lfd_ipc::create_node::<IpcService>("ipc-alloc-plant").unwrap();
    let listener =
        lfd_ipc::open_listener::<IpcService>(&plant_node, &names, Topic::CommandEvent).unwrap();
    let identity = ArmIdentity::new(&lfd_config::Config::default().robot.joints).unwrap();
    let mut cmd = TorqueCommand {
        version: MESSAGE_VERSION,
        seq: 1,
        tick: 1,
        ..TorqueCommand::default()
    };
    cmd.set_arm(&identity);
    let mut arm_state = ArmState {
        version: MESSAGE_VERSION,
        daemon_state: 1,
        seq: 1,
        tick: 1,
        ..ArmState::default()
    };
    arm_state.set_arm(&identity);
    let tick = || {
        let _ = state.receive_latest().unwrap();
        while setpoints.receive().unwrap().is_some() {}
        command.publish(&cmd).unwrap();
        assert_eq!(
            command_event.notify().unwrap(),
            1,
            "the listener is notified"
        );
        arm.publish(&arm_state).unwrap();
        assert!(listener.try_wait().unwrap() >= 1);
    };
    for _ in 0..100 {
        tick();
    }
    let before = CountingAllocator::this_thread();
    for _ in 0..1000 {
        tick();
    }
    let per_tick = (CountingAllocator::this_thread() - before) as f64 / 1000.0;
    assert_eq!(
        per_tick, 2.0,
        "allocations per tick (two published samples)"
    );
}
