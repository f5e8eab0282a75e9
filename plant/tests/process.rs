//! The lfd-plant process driven over iceoryx2 the way lfdd drives it: lockstep handshake and
//! determinism, command timeout and resume, SIGTERM exit, a second plant refused, bad input.
//! Every test uses its own prefix; waits are bounded polls, never fixed sleeps.

use std::io::Read;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use lfd_ipc::{
    ArmIdentity, ArmMessage, IpcService, PlantFlags, PlantState, Publisher, ServiceNames,
    Subscriber, TorqueCommand, from_wire, monotonic_now_ns as monotonic_ns, to_wire, unique_prefix,
};
use lfd_model::ArmModel;
use lfd_model::RobotSection;
use lfd_plant::{Coupling, PlantCore};
use lfd_sim::Plant;
use lfd_sim::PlantSection;

/// The embedded defaults' arm: Baxter's left, 7 joints.
type JointVector = lfd_sim::JointVector<7>;

fn q_of(s: &PlantState) -> JointVector {
    JointVector::from(from_wire::<7>(&s.q_rad))
}

const PLANT: &str = env!("CARGO_BIN_EXE_lfd-plant");
/// Generous: the CI machine has two cores shared with builds.
const PATIENCE: Duration = Duration::from_secs(10);

struct PlantProcess {
    child: Child,
}

impl PlantProcess {
    fn start(prefix: &str, extra: &[&str]) -> Self {
        let child = Command::new(PLANT)
            .args(["--prefix", prefix, "--no-realtime", "--wait", "hybrid"])
            .args(extra)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("lfd-plant starts");
        Self { child }
    }

    fn terminate(mut self) -> (std::process::ExitStatus, String) {
        // SAFETY: kill(2) on our own child's pid.
        unsafe { libc::kill(self.child.id() as libc::pid_t, libc::SIGTERM) };
        let status = wait_exit(&mut self.child);
        let mut err = String::new();
        if let Some(mut e) = self.child.stderr.take() {
            let _ = e.read_to_string(&mut err);
        }
        (status, err)
    }
}

impl Drop for PlantProcess {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn wait_exit(child: &mut Child) -> std::process::ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        assert!(start.elapsed() < PATIENCE, "process did not exit");
        std::thread::sleep(Duration::from_millis(5));
    }
}

struct Driver {
    // Ports before the node: they must drop first.
    command: Publisher<IpcService, TorqueCommand>,
    state: Subscriber<IpcService, PlantState>,
    _node: iceoryx2::node::Node<IpcService>,
    seq: u64,
    arm: ArmIdentity,
}

impl Driver {
    fn new(prefix: &str) -> Self {
        Self::for_arm(prefix, &lfd_testkit::preset("baxter-left").joints)
    }

    /// A driver that stamps the identity of the arm with `joints` on its commands.
    fn for_arm(prefix: &str, joints: &[String]) -> Self {
        let names = ServiceNames::new(prefix).unwrap();
        let node = lfd_ipc::create_node::<IpcService>("plant_test_driver").unwrap();
        let command = lfd_ipc::open_publisher(&node, &names).unwrap();
        let state = lfd_ipc::open_subscriber(&node, &names).unwrap();
        Self {
            command,
            state,
            _node: node,
            seq: 0,
            arm: ArmIdentity::new(joints).unwrap(),
        }
    }

    /// Polls until a state satisfying `pred` arrives.
    fn wait_state(&self, what: &str, pred: impl Fn(&PlantState) -> bool) -> PlantState {
        let start = Instant::now();
        loop {
            while let Some(s) = self.state.receive().unwrap() {
                if pred(&s) {
                    return s;
                }
            }
            assert!(start.elapsed() < PATIENCE, "no state: {what}");
            std::thread::sleep(Duration::from_micros(200));
        }
    }

    fn send(&mut self, tick: u64, tau: &JointVector, flags: u32) -> u64 {
        self.send_wire(tick, to_wire::<7>(&(*tau).into()), flags)
    }

    fn send_wire(&mut self, tick: u64, tau_nm: lfd_ipc::JointArray, flags: u32) -> u64 {
        self.seq += 1;
        let mut cmd = TorqueCommand {
            flags,
            seq: self.seq,
            tick,
            sent_at_ns: monotonic_ns(),
            tau_nm,
            ..TorqueCommand::default()
        };
        cmd.set_arm(&self.arm);
        self.command.publish(&cmd).unwrap();
        self.seq
    }

    /// One lockstep exchange: command for `state.tick`, wait for its answer.
    fn exchange(&mut self, state: &PlantState, tau: &JointVector) -> PlantState {
        let seq = self.send(state.tick, tau, 0);
        let tick = state.tick;
        self.wait_state("the answer", |s| s.command_seq == seq && s.tick == tick + 1)
    }
}

/// Baxter's left arm as its URDF gives it (preset baxter-left, from lfd-testkit).
fn nominal() -> ArmModel<7> {
    lfd_testkit::baxter_left()
}

/// The torque sequence both determinism runs send: gravity of the nominal model plus a
/// deterministic excitation (a function of the state only, so equal states → equal commands).
fn torque(model: &ArmModel<7>, s: &PlantState, k: u64) -> JointVector {
    let q = q_of(s);
    let mut tau = model.gravity(&q);
    tau[(k % 7) as usize] += ((k % 11) as f64 - 5.0) * 0.8;
    tau
}

fn long_timeout_config() -> tempfile_path::TempConfig {
    tempfile_path::TempConfig::new("[plant_process]\ncommand_timeout_ms = 1000.0\n")
}

mod tempfile_path {
    /// A config file in the system temp dir, removed on drop.
    pub struct TempConfig(pub std::path::PathBuf);

    impl TempConfig {
        pub fn new(text: &str) -> Self {
            let path = std::env::temp_dir().join(format!(
                "{}.toml",
                lfd_ipc::unique_prefix("lfd_plant_test_cfg")
            ));
            std::fs::write(&path, text).unwrap();
            Self(path)
        }

        pub fn arg(&self) -> &str {
            self.0.to_str().unwrap()
        }
    }

    impl Drop for TempConfig {
        fn drop(&mut self) {
            let _ = std::fs::remove_file(&self.0);
        }
    }
}

fn lockstep_run(steps: u64) -> Vec<PlantState> {
    let prefix = unique_prefix("plant_det");
    let cfg = long_timeout_config();
    let plant = PlantProcess::start(&prefix, &["--config", cfg.arg()]);
    let mut driver = Driver::new(&prefix);
    let model = nominal();
    let first = driver.wait_state("the initial state", |s| s.tick == 0);
    let flags = first.plant_flags();
    assert!(flags.contains(PlantFlags::BRAKING | PlantFlags::WAITING_FOR_FIRST_COMMAND));
    let mut states = vec![first];
    let mut s = first;
    for k in 0..steps {
        s = driver.exchange(&s, &torque(&model, &s, k));
        assert_eq!(s.sim_time_ns, (k + 1) * 1_000_000);
        states.push(s);
    }
    let (status, err) = plant.terminate();
    assert!(status.success(), "{status:?}: {err}");
    states
}

#[test]
fn lockstep_runs_are_deterministic_and_match_the_library() {
    let steps = 300;
    let a = lockstep_run(steps);
    let b = lockstep_run(steps);
    let bits = |v: &[PlantState]| -> Vec<u64> {
        v.iter()
            .flat_map(|s| s.q_rad.iter().chain(&s.qdot_rad_s).chain(&s.tau_nm))
            .map(|x| x.to_bits())
            .collect()
    };
    assert_eq!(
        bits(&a),
        bits(&b),
        "two processes, same commands, same states"
    );

    // The same commands applied in-process give the same bits: IPC transports exactly. The
    // process runs the embedded defaults: Baxter's left arm and its preset's plant.
    let config = lfd_config::Config::default();
    let model = config.robot.load_model::<7>(&config.source).unwrap();
    let params = config.plant_params(&model).unwrap();
    let plant = Plant::new(&model, &params).unwrap();
    let arm = ArmIdentity::new(&config.robot.joints).unwrap();
    let mut core = PlantCore::new(plant, arm, Coupling::Lockstep, 1_000_000, u64::MAX / 4, 0);
    let mut s = core.state_message(0);
    let reference = nominal();
    let mut local = vec![s];
    for k in 0..steps {
        let mut cmd = TorqueCommand {
            tick: s.tick,
            seq: k + 1,
            tau_nm: to_wire::<7>(&torque(&reference, &s, k).into()),
            ..TorqueCommand::default()
        };
        cmd.set_arm(&arm);
        core.on_command(&cmd, 0);
        s = core.state_message(0);
        local.push(s);
    }
    assert_eq!(bits(&a), bits(&local));
    assert!(
        a.last().unwrap().q_rad != a[0].q_rad,
        "the arm actually moved"
    );
}

#[test]
fn timeout_brakes_then_commands_resume() {
    let prefix = unique_prefix("plant_timeout");
    let plant = PlantProcess::start(&prefix, &[]);
    let mut driver = Driver::new(&prefix);
    let model = nominal();
    let mut s = driver.wait_state("the initial state", |s| s.tick == 0);
    for k in 0..20 {
        s = driver.exchange(&s, &torque(&model, &s, k));
    }
    assert!(!s.plant_flags().contains(PlantFlags::BRAKING));
    // No more commands: within the 20 ms timeout (+ scheduling) the brakes come on.
    let t0 = Instant::now();
    let braked = driver.wait_state("braking after the timeout", |s| {
        s.plant_flags()
            .contains(PlantFlags::BRAKING | PlantFlags::COMMAND_TIMEOUT)
    });
    assert!(
        t0.elapsed() >= Duration::from_millis(15),
        "braked too early"
    );
    assert_eq!(braked.tick, s.tick, "lockstep: no tick while braked");
    assert_eq!(braked.qdot_rad_s, [0.0; 7]);
    assert_eq!(braked.tau_nm, [0.0; 7]);
    // Heartbeats keep coming while braked, with the same tick.
    let hb = driver.wait_state("a heartbeat", |h| h.seq > braked.seq);
    assert_eq!(hb.tick, braked.tick);
    assert_eq!(hb.q_rad, braked.q_rad, "position held");
    // Commands return: brakes off, stepping resumes.
    let resumed = driver.exchange(&hb, &torque(&model, &hb, 0));
    assert!(!resumed.plant_flags().contains(PlantFlags::BRAKING));
    assert!(!resumed.plant_flags().contains(PlantFlags::COMMAND_TIMEOUT));
    let (status, _) = plant.terminate();
    assert!(status.success());
}

#[test]
fn a_stale_tick_is_refused_and_the_state_republished() {
    let prefix = unique_prefix("plant_mismatch");
    let plant = PlantProcess::start(&prefix, &[]);
    let mut driver = Driver::new(&prefix);
    let s0 = driver.wait_state("the initial state", |s| s.tick == 0);
    let s1 = driver.exchange(&s0, &nominal().gravity(&q_of(&s0)));
    driver.send(0, &JointVector::zeros(), 0); // tick 0 again: stale
    let r = driver.wait_state("the republished state", |s| {
        s.plant_flags().contains(PlantFlags::TICK_MISMATCH)
    });
    assert_eq!(r.tick, 1);
    assert_eq!(r.commands_rejected, 1);
    assert_eq!(r.q_rad, s1.q_rad, "nothing applied");
    let (status, _) = plant.terminate();
    assert!(status.success());
}

#[test]
fn sigterm_exits_cleanly_and_releases_the_prefix() {
    let prefix = unique_prefix("plant_term");
    let plant = PlantProcess::start(&prefix, &[]);
    {
        let driver = Driver::new(&prefix);
        driver.wait_state("the initial state", |_| true);
    }
    let (status, err) = plant.terminate();
    assert!(status.success(), "{status:?}: {err}");
    assert!(err.contains("stopped at tick"), "{err}");
    // Its state publisher is gone: another publisher (at most one allowed) can open it.
    let names = ServiceNames::new(&prefix).unwrap();
    let node = lfd_ipc::create_node::<IpcService>("plant_test_after").unwrap();
    lfd_ipc::open_publisher::<IpcService, PlantState>(&node, &names)
        .expect("state publisher slot released");
}

#[test]
fn a_second_plant_on_the_same_prefix_is_refused() {
    let prefix = unique_prefix("plant_twice");
    let first = PlantProcess::start(&prefix, &[]);
    let driver = Driver::new(&prefix);
    driver.wait_state("the first plant's state", |_| true);
    let mut second = PlantProcess::start(&prefix, &[]);
    let status = wait_exit(&mut second.child);
    let mut err = String::new();
    second
        .child
        .stderr
        .take()
        .unwrap()
        .read_to_string(&mut err)
        .unwrap();
    assert_eq!(status.code(), Some(1), "{err}");
    assert!(err.contains("second instance"), "{err}");
    let (status, _) = first.terminate();
    assert!(status.success());
}

#[test]
fn bad_arguments_and_config_exit_2() {
    for args in [
        vec!["--config", "/nonexistent/lfd.toml"],
        vec!["--prefix", "bad prefix"],
        vec!["--wait", "sometimes"],
    ] {
        let out = Command::new(PLANT).args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        assert!(!out.stderr.is_empty());
    }
    let cfg = tempfile_path::TempConfig::new("[plant_process]\ncommand_timeout_ms = -3\n");
    let out = Command::new(PLANT)
        .args(["--config", cfg.arg()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("command_timeout_ms"), "{err}");
}

#[test]
fn free_running_steps_on_its_own_clock_with_zero_order_hold() {
    let prefix = unique_prefix("plant_free");
    let plant = PlantProcess::start(&prefix, &["--free-running"]);
    let mut driver = Driver::new(&prefix);
    // Ticks advance without any command, braked and flagged.
    let early = driver.wait_state("a free-running state", |s| s.tick >= 5);
    let f = early.plant_flags();
    assert!(f.contains(PlantFlags::FREE_RUNNING | PlantFlags::BRAKING));
    assert!(f.contains(PlantFlags::WAITING_FOR_FIRST_COMMAND));
    let t0 = Instant::now();
    let later = driver.wait_state("100 ticks later", |s| s.tick >= early.tick + 100);
    // Its own 1 kHz clock: 100 ticks take about 100 ms (generous bounds for a loaded box).
    let elapsed = t0.elapsed();
    assert!(elapsed >= Duration::from_millis(80), "{elapsed:?}");
    assert_eq!(later.sim_time_ns, later.tick * 1_000_000);

    // One command, any tick: held for the following steps.
    let g = nominal().gravity(&q_of(&later));
    let seq = driver.send(u64::MAX, &g, 0);
    let applied = driver.wait_state("the command applied", |s| s.command_seq == seq);
    let held = driver.wait_state("still held 5 ticks later", |s| s.tick >= applied.tick + 5);
    assert!(!held.plant_flags().contains(PlantFlags::BRAKING));
    assert_eq!(held.command_seq, seq);
    assert_eq!(held.tau_nm, applied.tau_nm, "zero-order hold");
    // No further command: the timeout brakes, ticks keep advancing.
    let braked = driver.wait_state("braked after the timeout", |s| {
        s.plant_flags()
            .contains(PlantFlags::COMMAND_TIMEOUT | PlantFlags::BRAKING)
    });
    let after = driver.wait_state("ticks advance while braked", |s| s.tick > braked.tick + 3);
    assert_eq!(after.qdot_rad_s, [0.0; 7]);
    let (status, err) = plant.terminate();
    assert!(status.success(), "{err}");
}

#[test]
fn a_ur5_plant_answers_its_own_arm_and_refuses_another() {
    let prefix = unique_prefix("plant_ur5");
    let plant = PlantProcess::start(&prefix, &["--robot", "ur5"]);
    let config = lfd_config::Config::load_for(None, Some("ur5")).unwrap();
    let mut driver = Driver::for_arm(&prefix, &config.robot.joints);
    let s0 = driver.wait_state("the initial state", |s| s.tick == 0);
    assert_eq!(s0.joint_count, 6);
    assert_eq!(s0.arm(), (6, driver.arm.names_hash));
    let model = config.robot.load_model::<6>(&config.source).unwrap();
    let neutral = config.robot.neutral_for(&model, &config.source).unwrap();
    assert_eq!(
        from_wire::<6>(&s0.q_rad),
        neutral,
        "starts at the preset's neutral pose"
    );
    assert_eq!(s0.q_rad[6], 0.0, "the unused tail is zero");
    let g = model.gravity(&from_wire::<6>(&s0.q_rad).into());
    let seq = driver.send_wire(0, to_wire::<6>(&g.into()), 0);
    let s1 = driver.wait_state("the answer", |s| s.command_seq == seq && s.tick == 1);
    assert!(!s1.plant_flags().contains(PlantFlags::ARM_MISMATCH));

    // A daemon of Baxter's arm in its place (one command publisher per prefix): refused,
    // flagged, nothing applied.
    drop(driver);
    let mut baxter = Driver::new(&prefix);
    baxter.seq = 100;
    let bad = baxter.send(1, &JointVector::zeros(), 0);
    let r = baxter.wait_state("the refusal", |s| {
        s.plant_flags().contains(PlantFlags::ARM_MISMATCH)
    });
    assert_eq!(r.tick, 1, "not stepped");
    assert_ne!(r.command_seq, bad);
    assert_eq!(r.q_rad, s1.q_rad);
    let (status, err) = plant.terminate();
    assert!(status.success(), "{err}");
}
