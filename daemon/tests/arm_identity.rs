//! lfdd runs one arm and refuses peers of another: a plant state or a setpoint whose
//! `(joint_count, arm_names_hash)` is not lfdd's never reaches the core, is counted, and is
//! reported as an `ArmMismatch` code until a matching one arrives; everything lfdd publishes
//! carries its own identity.
//!
//! Two seams: the loop thread itself (`rt_loop::run`, its records and replay entries show
//! what reached the core), and the real `lfdd` binary (its status on the wire, its stderr).
//! Every test uses its own iceoryx2 prefix; every wait is a bounded poll.

use std::io::Read;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use crossbeam_channel::Receiver;
use lfd_config::Config;
use lfd_daemon::rt_loop::{self, LoopChannels, LoopConfig, LoopShared};
use lfd_daemon::telemetry::{LoopStats, TickRecord};
use lfd_ipc::{
    ArmIdentity, ArmMessage, ArmMismatch, ArmState, DaemonState, DaemonStatus, IpcService,
    JointArray, PlantState, ServiceNames, Setpoint, TorqueCommand, to_wire,
};
use lfd_loop::CoreSection;
use lfd_loop::LoopInput;
use lfd_loop::replay::LogEntry;
use lfd_model::RobotSection;
use lfd_rt::{RealtimeSetup, WaitStrategy, monotonic_ns};

const LFDD: &str = env!("CARGO_BIN_EXE_lfdd");
/// Generous: the CI machine has two cores shared with builds.
const PATIENCE: Duration = Duration::from_secs(20);

fn identity_of(robot: &str) -> ArmIdentity {
    let config = Config::load_for(None, Some(robot)).unwrap();
    ArmIdentity::new(&config.robot.joints).unwrap()
}

/// Polls `step` until it returns `Some`, failing after [`PATIENCE`].
fn wait_for<T>(what: &str, mut step: impl FnMut() -> Option<T>) -> T {
    let start = Instant::now();
    loop {
        if let Some(v) = step() {
            return v;
        }
        assert!(start.elapsed() < PATIENCE, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_micros(200));
    }
}

/// What the test plant saw of lfdd.
#[derive(Default)]
struct PlantLog {
    commands: AtomicU64,
    /// The arm of the last command received.
    command_arm: Mutex<Option<(u32, u64)>>,
}

/// A lockstep plant that does not move, stamping whichever identity `arm` holds now: it
/// answers each command with the next tick's state and republishes every 2 ms meanwhile.
fn plant(
    names: ServiceNames,
    arm: Arc<Mutex<ArmIdentity>>,
    neutral: JointArray,
    stop: Arc<AtomicBool>,
    log: Arc<PlantLog>,
) {
    let node = lfd_ipc::create_node::<IpcService>("arm-identity-plant").unwrap();
    let state = lfd_ipc::open_publisher::<IpcService, PlantState>(&node, &names).unwrap();
    let command = lfd_ipc::open_subscriber::<IpcService, TorqueCommand>(&node, &names).unwrap();
    let mut s = PlantState {
        q_rad: neutral,
        ..PlantState::default()
    };
    let mut last_publish = Instant::now() - Duration::from_secs(1);
    while !stop.load(Ordering::Relaxed) {
        let mut answered = false;
        while let Ok(Some(c)) = command.receive() {
            log.commands.fetch_add(1, Ordering::SeqCst);
            *log.command_arm.lock().unwrap() = Some(c.arm());
            if c.tick == s.tick {
                s.tick += 1;
                s.command_seq = c.seq;
                s.command_tick = c.tick;
                s.command_sent_at_ns = c.sent_at_ns;
                answered = true;
            }
        }
        if answered || last_publish.elapsed() > Duration::from_millis(2) {
            s.seq += 1;
            s.stamp_ns = monotonic_ns();
            s.set_arm(&arm.lock().unwrap());
            state.publish(&s).unwrap();
            last_publish = Instant::now();
        }
        std::thread::sleep(Duration::from_micros(50));
    }
}

/// The test's view of the loop thread: its latest record and what reached its core.
struct LoopView {
    shared: Arc<LoopShared>,
    records: Receiver<TickRecord<7>>,
    replay: Receiver<LogEntry<7>>,
    last: TickRecord<7>,
    setpoints_offered: u64,
    plant_ticks: u64,
}

impl LoopView {
    fn drain(&mut self) {
        while let Ok(r) = self.records.try_recv() {
            self.last = r;
        }
        while let Ok(e) = self.replay.try_recv() {
            match e.input {
                LoopInput::Setpoint { .. } => self.setpoints_offered += 1,
                LoopInput::Tick { plant: Some(_), .. } => self.plant_ticks += 1,
                _ => {}
            }
        }
    }

    /// Drains until the latest record satisfies `pred`; `stream` runs each poll with the
    /// loop's current tick.
    fn wait(
        &mut self,
        what: &str,
        mut stream: impl FnMut(u64),
        pred: impl Fn(&TickRecord<7>) -> bool,
    ) -> TickRecord<7> {
        wait_for(what, || {
            self.drain();
            stream(self.shared.heartbeat.load(Ordering::SeqCst));
            pred(&self.last).then_some(self.last)
        })
    }
}

/// Setpoints at the held pose, a few ticks ahead, stamped with `arm`.
struct SetpointStream {
    port: lfd_ipc::Publisher<IpcService, Setpoint>,
    neutral: JointArray,
    next_due: u64,
    seq: u64,
}

impl SetpointStream {
    fn stream(&mut self, arm: &ArmIdentity, tick: u64) {
        self.next_due = self.next_due.max(tick + 1);
        while self.next_due <= tick + 5 {
            self.seq += 1;
            let mut sp = Setpoint {
                seq: self.seq,
                tick: self.next_due,
                client_stamp_ns: monotonic_ns(),
                motion_id: 1,
                q_d_rad: self.neutral,
                ..Setpoint::default()
            };
            sp.set_arm(arm);
            self.port.publish(&sp).unwrap();
            self.next_due += 1;
        }
    }
}

fn loop_config(names: &ServiceNames, arm: ArmIdentity, period_ns: u64) -> LoopConfig {
    LoopConfig {
        names: names.clone(),
        node_name: "arm-identity-lfdd".into(),
        arm,
        period_ns,
        wait: WaitStrategy::Sleep,
        warm_tick: false,
        plant_wait_ns: 500_000,
        realtime: RealtimeSetup::NONE,
        stall_after_ticks: None,
    }
}

/// The loop thread of a Baxter-left lfdd, with its replay on (the entries show what reached
/// the core).
fn start_loop(
    names: &ServiceNames,
    config: &Config,
    arm: ArmIdentity,
    shared: &Arc<LoopShared>,
) -> (LoopView, std::thread::JoinHandle<Box<LoopStats>>) {
    let model = config.robot.load_model::<7>(&config.source).unwrap();
    let params = config.core_params(&model).unwrap();
    let core = lfd_loop::LoopCore::new(params).unwrap();
    let (records_tx, records_rx) = crossbeam_channel::bounded(1 << 14);
    let (_snap_req_tx, snap_req_rx) = crossbeam_channel::bounded(2);
    let (snap_tx, _snap_rx) = crossbeam_channel::bounded(2);
    let (_req_tx, req_rx) = crossbeam_channel::bounded(rt_loop::REQUESTS_PER_TICK_MAX);
    let (reply_tx, _reply_rx) = crossbeam_channel::bounded(rt_loop::REQUESTS_PER_TICK_MAX);
    let (replay_tx, replay_rx) = crossbeam_channel::bounded(1 << 16);
    let (armed_tx, armed_rx) = crossbeam_channel::bounded(1);
    let cfg = loop_config(names, arm, params.period_ns);
    let ch = LoopChannels {
        records: records_tx,
        snapshot_requests: snap_req_rx,
        snapshots: snap_tx,
        requests: req_rx,
        replies: reply_tx,
        replay: Some(replay_tx),
    };
    let handle = {
        let shared = shared.clone();
        std::thread::spawn(move || rt_loop::run(cfg, core, shared, ch, armed_tx))
    };
    armed_rx.recv_timeout(PATIENCE).unwrap().unwrap();
    let view = LoopView {
        shared: shared.clone(),
        records: records_rx,
        replay: replay_rx,
        last: TickRecord::default(),
        setpoints_offered: 0,
        plant_ticks: 0,
    };
    (view, handle)
}

#[test]
fn plant_states_and_setpoints_of_another_arm_never_reach_the_core_and_are_reported() {
    let names = ServiceNames::new(&lfd_ipc::unique_prefix("armid")).unwrap();
    let config = Config::default();
    let ours = ArmIdentity::new(&config.robot.joints).unwrap();
    let (ur5, baxter_right) = (identity_of("ur5"), identity_of("baxter-right"));
    assert_eq!(ours.joint_count, 7);
    let model = config.robot.load_model::<7>(&config.source).unwrap();
    let neutral = to_wire(&config.robot.neutral_for(&model, &config.source).unwrap());

    let plant_arm = Arc::new(Mutex::new(ur5));
    let stop_plant = Arc::new(AtomicBool::new(false));
    let plant_log = Arc::new(PlantLog::default());
    let plant_thread = {
        let (names, arm) = (names.clone(), plant_arm.clone());
        let (stop, log) = (stop_plant.clone(), Arc::clone(&plant_log));
        std::thread::spawn(move || plant(names, arm, neutral, stop, log))
    };
    let shared = Arc::new(LoopShared::default());
    let (mut view, loop_thread) = start_loop(&names, &config, ours, &shared);
    let node = lfd_ipc::create_node::<IpcService>("arm-identity-client").unwrap();
    let arm_states = lfd_ipc::open_subscriber::<IpcService, ArmState>(&node, &names).unwrap();
    let mut setpoints = SetpointStream {
        port: lfd_ipc::open_publisher(&node, &names).unwrap(),
        neutral,
        next_due: 0,
        seq: 0,
    };
    let idle = |_| {};

    // A six-joint plant: refused for its joint count; to the core no plant has spoken.
    view.wait("a 6-joint plant refused", idle, |r| {
        r.plant_mismatch == ArmMismatch::JointCount.code() && r.tick > 100
    });
    // Seven joints of the other Baxter arm: refused for their names.
    *plant_arm.lock().unwrap() = baxter_right;
    let r = view.wait("a plant of other joint names refused", idle, |r| {
        r.plant_mismatch == ArmMismatch::JointNames.code()
    });
    assert_eq!(r.state, DaemonState::WaitingForPlant.code());
    view.drain();
    assert_eq!(view.plant_ticks, 0, "no refused state reached the core");
    assert_eq!(
        plant_log.commands.load(Ordering::SeqCst),
        0,
        "no command to it"
    );

    // lfdd's own arm: taken, answered with commands carrying lfdd's identity.
    *plant_arm.lock().unwrap() = ours;
    view.wait("the matching plant taken", idle, |r| {
        r.plant_mismatch == ArmMismatch::None.code() && r.state == DaemonState::Holding.code()
    });
    assert!(view.plant_ticks > 0);
    let command_arm = wait_for("a command", || *plant_log.command_arm.lock().unwrap());
    assert_eq!(command_arm, (ours.joint_count, ours.names_hash));
    let arm_state = wait_for("an arm state", || arm_states.receive_latest().unwrap());
    assert_eq!(arm_state.arm(), (ours.joint_count, ours.names_hash));

    // Setpoints of the other arm: refused, the core keeps holding and is offered none.
    let r = view.wait(
        "setpoints of another arm refused",
        |tick| setpoints.stream(&baxter_right, tick),
        |r| r.client_mismatch == ArmMismatch::JointNames.code(),
    );
    let refused_from_tick = r.tick;
    let r = view.wait(
        "300 ticks of refused setpoints",
        |tick| setpoints.stream(&baxter_right, tick),
        |r| r.tick > refused_from_tick + 300,
    );
    assert_eq!(r.state, DaemonState::Holding.code(), "never tracked them");
    assert_eq!(r.client_mismatch, ArmMismatch::JointNames.code());
    view.drain();
    assert_eq!(
        view.setpoints_offered, 0,
        "no refused setpoint reached the core"
    );

    // lfdd's own arm: offered, tracked, and the mismatch clears.
    view.wait(
        "matching setpoints tracked",
        |tick| setpoints.stream(&ours, tick),
        |r| {
            r.client_mismatch == ArmMismatch::None.code() && r.state == DaemonState::Tracking.code()
        },
    );
    assert!(view.setpoints_offered > 0);

    shared.stop.store(true, Ordering::SeqCst);
    let stats = loop_thread.join().unwrap();
    stop_plant.store(true, Ordering::SeqCst);
    plant_thread.join().unwrap();
    let c = &stats.counters;
    assert!(c.plant_states_refused > 0, "{c:?}");
    assert!(c.setpoints_refused_arm >= 300, "{c:?}");
    assert!(c.setpoints_accepted > 0, "{c:?}");
}

/// A running `lfdd` child, killed if the test fails before stopping it.
struct Lfdd {
    child: Child,
}

impl Lfdd {
    fn start(prefix: &str, config: &std::path::Path, robot: &str) -> Self {
        let child = Command::new(LFDD)
            .arg("--prefix")
            .arg(prefix)
            .arg("--config")
            .arg(config)
            .args(["--robot", robot])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("lfdd starts");
        Lfdd { child }
    }

    /// SIGTERM, then its exit status and stderr.
    fn terminate(mut self) -> (std::process::ExitStatus, String) {
        // SAFETY: kill(2) on our own child's pid.
        unsafe { libc::kill(self.child.id() as libc::pid_t, libc::SIGTERM) };
        let status = wait_for("lfdd to exit", || self.child.try_wait().unwrap());
        let mut err = String::new();
        if let Some(mut e) = self.child.stderr.take() {
            let _ = e.read_to_string(&mut err);
        }
        (status, err)
    }
}

impl Drop for Lfdd {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A configuration that keeps the test light: no RT scheduling, no files but the snapshot in
/// a directory of its own.
fn light_config(dir: &std::path::Path) -> std::path::PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let path = dir.join("lfdd.toml");
    let text = format!(
        "[daemon]\nstate_dir = {:?}\ntelemetry_every_ticks = 0\nreplay_log_max_mb = 0\n\n\
         [daemon.wait]\nstrategy = \"sleep\"\n\n\
         [daemon.realtime]\ncpu = -1\npriority = 0\nlock_memory = false\n",
        dir.join("state").display().to_string()
    );
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn lfdd_for_the_ur5_reports_a_refused_plant_and_client_in_its_status() {
    let prefix = lfd_ipc::unique_prefix("armidbin");
    let names = ServiceNames::new(&prefix).unwrap();
    let dir = std::env::temp_dir().join(&prefix);
    let lfdd = Lfdd::start(&prefix, &light_config(&dir), "ur5");
    let ours = identity_of("ur5");
    // A 7-joint plant (Baxter) and a 6-joint client of other joint names.
    let baxter = identity_of("baxter-left");
    let renamed = ArmIdentity::new(&["a", "b", "c", "d", "e", "f"]).unwrap();

    let node = lfd_ipc::create_node::<IpcService>("arm-identity-peers").unwrap();
    let state = lfd_ipc::open_publisher::<IpcService, PlantState>(&node, &names).unwrap();
    let setpoint = lfd_ipc::open_publisher::<IpcService, Setpoint>(&node, &names).unwrap();
    let status = lfd_ipc::open_subscriber::<IpcService, DaemonStatus>(&node, &names).unwrap();
    let mut seq = 0;
    let last = wait_for("a status reporting both refusals", || {
        seq += 1;
        let mut s = PlantState {
            seq,
            ..PlantState::default()
        };
        s.set_arm(&baxter);
        state.publish(&s).unwrap();
        let mut sp = Setpoint {
            seq,
            tick: seq,
            ..Setpoint::default()
        };
        sp.set_arm(&renamed);
        setpoint.publish(&sp).unwrap();
        std::thread::sleep(Duration::from_millis(1));
        status.receive_latest().unwrap().filter(|st| {
            st.plant_mismatch == ArmMismatch::JointCount.code()
                && st.client_mismatch == ArmMismatch::JointNames.code()
                && st.plant_states_refused > 0
                && st.setpoints_refused_arm > 0
        })
    });
    assert_eq!(last.arm(), (6, ours.names_hash), "stamped with lfdd's arm");
    assert_eq!(last.state, DaemonState::WaitingForPlant.code());
    assert_eq!(last.setpoints_received + last.setpoints_rejected, 0);

    let (exit, stderr) = lfdd.terminate();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(exit.success(), "{exit:?}: {stderr}");
    assert!(stderr.contains("(6 joints)"), "{stderr}");
    assert!(
        stderr.contains("refusing plant states of another arm (joint-count"),
        "{stderr}"
    );
    assert!(
        stderr.contains("refusing setpoints of another arm (joint-names"),
        "{stderr}"
    );
}
