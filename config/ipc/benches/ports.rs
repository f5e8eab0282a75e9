//! Cost of the typed ports on one thread: publish a `PlantState` and receive it again.

use criterion::{Criterion, criterion_group, criterion_main};
use lfd_ipc::{IpcService, PlantState, ServiceNames, TorqueCommand, unique_prefix};

fn bench_ports(c: &mut Criterion) {
    let names = ServiceNames::new(&unique_prefix("ipc_bench")).unwrap();
    let node = lfd_ipc::create_node::<IpcService>("ipc_bench").unwrap();
    let state_sub = lfd_ipc::open_subscriber::<IpcService, PlantState>(&node, &names).unwrap();
    let state_pub = lfd_ipc::open_publisher::<IpcService, PlantState>(&node, &names).unwrap();
    let cmd_sub = lfd_ipc::open_subscriber::<IpcService, TorqueCommand>(&node, &names).unwrap();
    let cmd_pub = lfd_ipc::open_publisher::<IpcService, TorqueCommand>(&node, &names).unwrap();
    let state = PlantState::default();
    let cmd = TorqueCommand::default();
    c.bench_function("publish_plant_state", |b| {
        b.iter(|| {
            state_pub.publish(std::hint::black_box(&state)).unwrap();
            // Keep the buffer from filling (overflow would add work).
            state_sub.receive().unwrap()
        })
    });
    c.bench_function("receive_empty", |b| b.iter(|| state_sub.receive().unwrap()));
    c.bench_function("has_messages_empty", |b| {
        b.iter(|| cmd_sub.has_messages().unwrap())
    });
    c.bench_function("publish_receive_command", |b| {
        b.iter(|| {
            cmd_pub.publish(std::hint::black_box(&cmd)).unwrap();
            cmd_sub.receive().unwrap()
        })
    });
}

criterion_group!(benches, bench_ports);
criterion_main!(benches);
