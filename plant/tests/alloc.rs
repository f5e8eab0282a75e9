//! The plant's serving loop allocates nothing of its own once its ports are open: the loop
//! runs on its own thread under a counting allocator that counts that thread only, while this
//! thread drives it through lockstep exchanges, a tick mismatch, a timeout with heartbeats and
//! the resume.
//!
//! iceoryx2 0.10 itself makes exactly one small heap allocation per published sample:
//! `Publisher::loan_uninit` wraps each loaned chunk's bookkeeping in an `Rc`
//! (`ChunkMutSharedState::new` → `SingleThreaded::new` → `Rc::new`), freed again by `send`.
//! There is no public API around it, so the test pins the count to exactly one allocation per
//! published state: stepping, receiving, waiting and everything else add none.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use lfd_ipc::{
    ArmIdentity, ArmMessage, IpcService, PlantFlags, PlantState, ServiceNames, TorqueCommand,
    from_wire, to_wire, unique_prefix,
};
use lfd_model::ArmModel;
use lfd_plant::{CommandWait, Coupling, PlantCore, RunStats, ServeOptions};
use lfd_rt::clock::monotonic_ns;
use lfd_sim::{Plant, PlantParams};

type JointVector = lfd_sim::JointVector<7>;

use lfd_rt::alloc_count::CountingAllocator;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Baxter's left arm as its URDF gives it (preset baxter-left, from lfd-testkit).
fn nominal() -> ArmModel<7> {
    lfd_testkit::baxter_left()
}

fn arm() -> ArmIdentity {
    ArmIdentity::new(&lfd_testkit::preset("baxter-left").joints).unwrap()
}

fn serve_counting(wait: CommandWait) {
    let prefix = unique_prefix("plant_alloc");
    let stop = Arc::new(AtomicBool::new(false));
    let stop_plant = stop.clone();
    let names = ServiceNames::new(&prefix).unwrap();
    let plant_names = names.clone();
    let node = lfd_ipc::create_node::<IpcService>("plant_alloc_driver").unwrap();
    let command = lfd_ipc::open_publisher::<IpcService, TorqueCommand>(&node, &names).unwrap();
    let state = lfd_ipc::open_subscriber::<IpcService, PlantState>(&node, &names).unwrap();
    let notifier = (wait == CommandWait::Event).then(|| {
        lfd_ipc::open_notifier::<IpcService>(&node, &names, lfd_ipc::Topic::CommandEvent).unwrap()
    });
    let server = std::thread::spawn(move || {
        let node = lfd_ipc::create_node::<IpcService>("plant_alloc").unwrap();
        let ports = lfd_plant::open_ports(&node, &plant_names, wait).unwrap();
        let plant = Plant::new(&nominal(), &PlantParams::for_arm(&nominal())).unwrap();
        let mut core = PlantCore::new(
            plant,
            arm(),
            Coupling::Lockstep,
            1_000_000,
            20_000_000,
            monotonic_ns(),
        );
        let mut stats = RunStats::default();
        let opts = ServeOptions {
            wait,
            heartbeat_ns: 2_000_000,
        };
        let should_stop = || stop_plant.load(Ordering::Relaxed);
        // Connect to the (already open) driver subscriber outside the counted region: the
        // first send after a subscriber appears builds the connection (allocates). The
        // driver ignores this seq-0 message.
        ports.state.publish(&PlantState::default()).unwrap();
        let before = CountingAllocator::this_thread();
        lfd_plant::serve(&mut core, &ports, &opts, &should_stop, &mut stats).unwrap();
        let allocations = CountingAllocator::this_thread() - before;
        (allocations, stats.published, stats.heartbeats)
    });

    let model = nominal();
    let wait_state = |pred: &dyn Fn(&PlantState) -> bool| -> PlantState {
        let start = Instant::now();
        loop {
            while let Some(s) = state.receive().unwrap() {
                if s.seq > 0 && pred(&s) {
                    return s;
                }
            }
            assert!(start.elapsed() < Duration::from_secs(10), "no state");
            std::hint::spin_loop();
        }
    };
    let mut s = wait_state(&|s| s.tick == 0);
    let mut seq = 0;
    let mut send = |tick: u64, tau: JointVector| {
        seq += 1;
        let mut cmd = TorqueCommand {
            seq,
            tick,
            sent_at_ns: monotonic_ns(),
            tau_nm: to_wire::<7>(&tau.into()),
            ..TorqueCommand::default()
        };
        cmd.set_arm(&arm());
        command.publish(&cmd).unwrap();
        if let Some(n) = &notifier {
            n.notify().unwrap();
        }
        seq
    };
    for round in 0..2 {
        for _ in 0..500 {
            let g = model.gravity(&JointVector::from(from_wire::<7>(&s.q_rad)));
            let sent = send(s.tick, g);
            let tick = s.tick;
            s = wait_state(&|r| r.command_seq == sent && r.tick == tick + 1);
        }
        send(0, JointVector::zeros()); // a stale tick
        s = wait_state(&|r| r.plant_flags().contains(PlantFlags::TICK_MISMATCH));
        if round == 0 {
            // Silence until the timeout brakes, a few heartbeats, then resume.
            s = wait_state(&|r| r.plant_flags().contains(PlantFlags::COMMAND_TIMEOUT));
            let braked_seq = s.seq;
            s = wait_state(&|r| r.seq >= braked_seq + 3);
        }
    }
    stop.store(true, Ordering::Relaxed);
    let (allocations, published, heartbeats) = server.join().unwrap();
    assert!(
        published > 1000 && heartbeats >= 3,
        "{published} {heartbeats}"
    );
    assert_eq!(
        allocations,
        published,
        "allocations in the serving loop ({}) beyond iceoryx2's one per loaned sample",
        wait.name()
    );
}

#[test]
fn serving_allocates_nothing_of_its_own_spin() {
    serve_counting(CommandWait::Spin);
}

#[test]
fn serving_allocates_nothing_of_its_own_hybrid() {
    serve_counting(CommandWait::Hybrid {
        spin_window_ns: 100_000,
    });
}

#[test]
fn serving_allocates_nothing_of_its_own_event() {
    serve_counting(CommandWait::Event);
}
