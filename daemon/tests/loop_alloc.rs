//! lfdd's real loop thread (`rt_loop::run`, every phase, replay recording on; sleeping, and
//! with the hybrid wait's warm tick) allocates after arming only inside iceoryx2's sample
//! loan: one block per published sample, i.e. two per tick (the command and the arm state) —
//! nothing of ours.
//!
//! A lockstep plant runs on a thread of this test and a setpoint stream is published from the
//! test thread; both count their own allocations, which are subtracted from the process total.
//! The same generic run proves it for the default arm (Baxter, 7 joints) and for the UR5 (6):
//! the tests take turns, since the count is the whole process's.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use lfd_config::Config;
use lfd_daemon::rt_loop::{self, LoopChannels, LoopConfig, LoopShared};
use lfd_ipc::{
    ArmIdentity, ArmMessage, IpcService, MESSAGE_VERSION, PlantState, ServiceNames, Setpoint,
    TorqueCommand, to_wire,
};
use lfd_loop::CoreSection;
use lfd_model::RobotSection;
use lfd_rt::alloc_count::CountingAllocator;
use lfd_rt::{RealtimeSetup, WaitStrategy};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// One measurement at a time: the allocation count is the process's.
static MEASURING: Mutex<()> = Mutex::new(());

/// Answers every command with the next tick's state (the arm does not move): the lockstep
/// protocol without dynamics, for the arm `arm` standing at `neutral`.
fn plant(
    names: ServiceNames,
    arm: ArmIdentity,
    neutral: lfd_ipc::JointArray,
    stop: Arc<AtomicBool>,
    own_allocations: Arc<AtomicU64>,
    commands: Arc<AtomicU64>,
) {
    let node = lfd_ipc::create_node::<IpcService>("loop-alloc-plant").unwrap();
    let state = lfd_ipc::open_publisher::<IpcService, PlantState>(&node, &names).unwrap();
    let command = lfd_ipc::open_subscriber::<IpcService, TorqueCommand>(&node, &names).unwrap();
    let mut s = PlantState {
        seq: 1,
        q_rad: neutral,
        ..PlantState::default()
    };
    s.set_arm(&arm);
    let mut last_publish = Instant::now() - Duration::from_secs(1);
    while !stop.load(Ordering::Relaxed) {
        let mut answered = false;
        while let Ok(Some(c)) = command.receive() {
            commands.fetch_add(1, Ordering::SeqCst);
            if c.tick == s.tick {
                s.tick += 1;
                s.seq += 1;
                s.command_seq = c.seq;
                s.command_tick = c.tick;
                s.command_sent_at_ns = c.sent_at_ns;
                answered = true;
            }
        }
        if answered || last_publish.elapsed() > Duration::from_millis(5) {
            s.seq += 1;
            state.publish(&s).unwrap();
            last_publish = Instant::now();
        }
        own_allocations.store(CountingAllocator::this_thread(), Ordering::SeqCst);
        std::hint::spin_loop();
    }
}

/// The hybrid wait with the warm tick: the dry run between ticks.
const WARMING: (WaitStrategy, bool) = (
    WaitStrategy::Hybrid {
        spin_window_ns: 100_000,
    },
    true,
);

#[test]
fn the_armed_loop_allocates_only_inside_iceoryx2s_loan() {
    let _turn = MEASURING.lock().unwrap_or_else(|e| e.into_inner());
    armed_loop_allocates_only_inside_iceoryx2s_loan::<7>(
        Config::default(),
        (WaitStrategy::Sleep, false),
    );
}

#[test]
fn the_armed_loop_of_a_six_joint_ur5_allocates_only_inside_iceoryx2s_loan() {
    let _turn = MEASURING.lock().unwrap_or_else(|e| e.into_inner());
    let config = Config::load_for(None, Some("ur5")).unwrap();
    armed_loop_allocates_only_inside_iceoryx2s_loan::<6>(config, (WaitStrategy::Sleep, false));
}

#[test]
fn the_armed_loop_warming_in_its_spin_window_allocates_only_inside_iceoryx2s_loan() {
    let _turn = MEASURING.lock().unwrap_or_else(|e| e.into_inner());
    armed_loop_allocates_only_inside_iceoryx2s_loan::<7>(Config::default(), WARMING);
}

fn armed_loop_allocates_only_inside_iceoryx2s_loan<const N: usize>(
    config: Config,
    (wait, warm_tick): (WaitStrategy, bool),
) {
    assert_eq!(config.robot.joint_count(), N);
    let prefix = lfd_ipc::unique_prefix("loopalloc");
    let names = ServiceNames::new(&prefix).unwrap();
    let model = config.robot.load_model::<N>(&config.source).unwrap();
    let params = config.core_params(&model).unwrap();
    let neutral = config.robot.neutral_for(&model, &config.source).unwrap();
    let arm = ArmIdentity::new(&config.robot.joints).unwrap();
    let core = lfd_loop::LoopCore::new(params).unwrap();

    let stop_plant = Arc::new(AtomicBool::new(false));
    let plant_allocations = Arc::new(AtomicU64::new(0));
    let commands = Arc::new(AtomicU64::new(0));
    let plant_thread = {
        let (names, stop) = (names.clone(), stop_plant.clone());
        let (allocs, commands) = (plant_allocations.clone(), commands.clone());
        let q = to_wire(&neutral);
        std::thread::spawn(move || plant(names, arm, q, stop, allocs, commands))
    };

    let (records_tx, records_rx) = crossbeam_channel::bounded(64);
    let (_snap_req_tx, snap_req_rx) = crossbeam_channel::bounded(2);
    let (snap_tx, _snap_rx) = crossbeam_channel::bounded(2);
    let (_req_tx, req_rx) = crossbeam_channel::bounded(rt_loop::REQUESTS_PER_TICK_MAX);
    let (reply_tx, _reply_rx) = crossbeam_channel::bounded(rt_loop::REQUESTS_PER_TICK_MAX);
    let (replay_tx, replay_rx) = crossbeam_channel::bounded(1 << 16);
    let (armed_tx, armed_rx) = crossbeam_channel::bounded(1);
    let shared = Arc::new(LoopShared::default());
    let cfg = LoopConfig {
        names: names.clone(),
        node_name: "loop-alloc-lfdd".into(),
        arm,
        period_ns: params.period_ns,
        wait,
        warm_tick,
        plant_wait_ns: 500_000,
        realtime: RealtimeSetup::NONE,
        stall_after_ticks: None,
    };
    let loop_thread = {
        let shared = shared.clone();
        let ch = LoopChannels {
            records: records_tx,
            snapshot_requests: snap_req_rx,
            snapshots: snap_tx,
            requests: req_rx,
            replies: reply_tx,
            replay: Some(replay_tx),
        };
        std::thread::spawn(move || rt_loop::run(cfg, core, shared, ch, armed_tx))
    };
    armed_rx
        .recv_timeout(Duration::from_secs(10))
        .unwrap()
        .unwrap();

    // The client: setpoints 3 ticks ahead, a small motion of one wrist joint (Baxter's w1)
    // around the held pose.
    let moving = (N - 1).min(5);
    let node = lfd_ipc::create_node::<IpcService>("loop-alloc-client").unwrap();
    let setpoints = lfd_ipc::open_publisher::<IpcService, Setpoint>(&node, &names).unwrap();
    let mut next_due = 0u64;
    let mut seq = 0u64;
    let mut entries = 0u64;
    let mut stream = |tick: u64| {
        if next_due == 0 {
            next_due = tick + 3;
        }
        while next_due <= tick + 3 {
            seq += 1;
            let mut q = neutral;
            q[moving] += 0.002 * (1.0 - ((next_due % 400) as f64 / 200.0 - 1.0).abs());
            let mut sp = Setpoint {
                version: MESSAGE_VERSION,
                seq,
                tick: next_due,
                motion_id: 1,
                q_d_rad: to_wire(&q),
                ..Setpoint::default()
            };
            sp.set_arm(&arm);
            let _ = setpoints.publish(&sp);
            next_due += 1;
        }
    };
    let mut last_tick = 0;
    let mut measured = None;
    let deadline = Instant::now() + Duration::from_secs(60);
    let (mut ticks_at, mut total_at, mut plant_at, mut own_at, mut commands_at) = (0, 0, 0, 0, 0);
    while Instant::now() < deadline {
        let tick = shared.heartbeat.load(Ordering::SeqCst);
        while let Ok(r) = records_rx.try_recv() {
            last_tick = r.tick;
        }
        while replay_rx.try_recv().is_ok() {
            entries += 1;
        }
        if last_tick >= 200 {
            stream(tick);
        }
        // Warm-up: holding, then tracking for a while; then measure 2000 ticks.
        if tick >= 1000 && ticks_at == 0 {
            (ticks_at, total_at, plant_at, own_at, commands_at) = (
                tick,
                CountingAllocator::total(),
                plant_allocations.load(Ordering::SeqCst),
                CountingAllocator::this_thread(),
                commands.load(Ordering::SeqCst),
            );
        }
        if ticks_at > 0 && tick >= ticks_at + 2000 {
            let total = CountingAllocator::total() - total_at;
            let plant = plant_allocations.load(Ordering::SeqCst) - plant_at;
            let own = CountingAllocator::this_thread() - own_at;
            let sent = commands.load(Ordering::SeqCst) - commands_at;
            measured = Some((tick - ticks_at, sent, total - plant - own));
            break;
        }
        std::thread::sleep(Duration::from_micros(200));
    }
    shared.stop.store(true, Ordering::SeqCst);
    let stats = loop_thread.join().unwrap();
    stop_plant.store(true, Ordering::SeqCst);
    plant_thread.join().unwrap();

    let (ticks, sent, loop_allocations) = measured.expect("the loop ran 3000 ticks within 60 s");
    if warm_tick {
        // Most waits woke inside their spin window, where the dry run runs.
        let wake = stats.wake_error_ns.summary();
        assert!(wake.p50 < 50_000, "the hybrid wait woke late: {wake:?}");
    }
    assert!(entries > 3000, "replay entries were recorded: {entries}");
    assert!(
        stats.counters.setpoints_accepted > 1000,
        "{:?}",
        stats.counters
    );
    assert_eq!(
        stats.counters.plant_states_refused, 0,
        "{:?}",
        stats.counters
    );
    assert_eq!(
        stats.counters.setpoints_refused_arm, 0,
        "{:?}",
        stats.counters
    );
    // One loan per arm state (every tick) and per command (every answered tick); the window's
    // edges, read from another thread, are a few ticks soft.
    let expected = ticks + sent;
    assert!(
        (loop_allocations as i64 - expected as i64).abs() <= 6,
        "{loop_allocations} allocations on the loop thread in {ticks} ticks with {sent} \
         commands (expected {expected}: one per published sample)"
    );
}
