//! What the system does when things go wrong: real processes, unique prefixes,
//! deadlines on every wait.

use std::time::{Duration, Instant};

use lfd_e2e::{Stack, Telemetry, wait_for};
use lfd_ipc::{
    ArmState, IpcService, MESSAGE_VERSION, PlantFlags, PlantState, ServiceNames, Setpoint,
};

/// Telemetry on every tick so the tests can see individual ticks.
const EVERY_TICK: &str = "[daemon]\ntelemetry_every_ticks = 1\n";

/// A goal inside the shipped demonstrations' workspace.
const GOAL: [f64; 3] = [0.72, 0.20, 0.11];

fn state(s: &serde_json::Value) -> &str {
    s["state"].as_str().unwrap_or("")
}

/// Telemetry on every tick, and a plant-loss timeout far above any host stall, for the tests
/// whose subject is not the plant-loss rule: on a throttled CI host one process of the stack
/// is sometimes not scheduled for 40 ms (seen: lfdd wake-up max 39.6 ms), and the default
/// 15 ms timeout then rightly reports plant-lost, which is not what those tests examine.
const EVERY_TICK_STALL_TOLERANT: &str =
    "[daemon]\ntelemetry_every_ticks = 1\nplant_timeout_ms = 250\n";

/// A plant, daemon and client with the defaults' real-time scheduling (SCHED_FIFO where
/// permitted) and the given extra configuration.
fn full_stack_with(tag: &str, toml: &str) -> Stack {
    start_full_stack(Stack::new_realtime(tag, toml))
}

/// [`full_stack_with`] for tests that are not about the plant-loss rule.
fn full_stack(tag: &str) -> Stack {
    full_stack_with(tag, EVERY_TICK_STALL_TOLERANT)
}

fn start_full_stack(mut stack: Stack) -> Stack {
    stack.spawn("lfd-plant", &[]);
    stack.spawn("lfdd", &[]);
    stack.spawn("lfd-client", &[]);
    stack
        .wait_status(Duration::from_secs(30), |s| state(s) == "holding")
        .unwrap_or_else(|| panic!("stack never held:\n{}", stack.log("lfdd")));
    stack
}

fn start_motion(stack: &Stack) {
    let r = stack
        .goal(GOAL, &["--restart", "--tau-s", "4"])
        .expect("client answers");
    assert_eq!(r["accepted"], true, "{r}");
    if stack
        .wait_status(Duration::from_secs(5), |s| state(s) == "tracking")
        .is_none()
    {
        panic!(
            "never tracking: {:?}\nclient:\n{}\nlfdd:\n{}",
            stack.status(),
            stack.log("lfd-client"),
            stack.log("lfdd")
        );
    }
}

#[test]
fn plant_killed_mid_motion_is_plant_lost_within_20_ms_and_a_restarted_plant_is_picked_up() {
    let mut stack = full_stack_with("plantkill", EVERY_TICK);
    start_motion(&stack);
    std::thread::sleep(Duration::from_millis(300)); // well into the motion
    stack.kill("lfd-plant").expect("plant killed");
    let s = stack
        .wait_status(Duration::from_secs(5), |s| state(s) == "safe_stop")
        .expect("safe stop after the plant died");
    assert_eq!(s["fault"], "plant-lost", "{s}");

    // From the daemon's own per-tick record (flushed every second): the SafeStop comes on the
    // tick the plant's silence reaches the default 15 ms timeout, 15 ticks at 1 kHz. (Ticks
    // whose answer came after the wait window still carry a fresh state into the next tick,
    // so the round-trip column is not the measure of silence.)
    let t = wait_for(Duration::from_secs(3), || {
        let t = stack.try_telemetry().ok()?;
        let st = t.column("state").ok()?;
        let stopped = t.rows().any(|r| r.str(st) == "safe_stop");
        stopped.then_some(t)
    })
    .expect("the SafeStop reaches the telemetry file");
    let (st, silent) = (
        t.column("state").unwrap(),
        t.column("plant_silent_ticks").unwrap(),
    );
    let stop = t.rows().position(|r| r.str(st) == "safe_stop").unwrap();
    let silent_at_stop = t.row(stop).u64(silent).unwrap();
    assert_eq!(
        silent_at_stop, 15,
        "plant-lost after {silent_at_stop} silent ticks"
    );
    assert_eq!(
        t.row(stop - 1).u64(silent).unwrap(),
        14,
        "the tick before the SafeStop was still within the timeout"
    );

    // The daemon keeps running; a new plant process is picked up without manual cleanup.
    // (Plant-lost clears after 100 consecutive answered ticks: a polite, non-real-time plant
    // on a busy host can take a while to give those.)
    stack.spawn("lfd-plant", &[]);
    stack
        .wait_status(Duration::from_secs(30), |s| state(s) == "holding")
        .unwrap_or_else(|| {
            panic!(
                "not back to holding:\n{}\n{}",
                stack.log("lfdd"),
                stack.log("lfd-plant")
            )
        });
}

#[test]
fn daemon_killed_the_plant_brakes_and_a_restarted_daemon_works_with_the_same_client() {
    let mut stack = full_stack("lfddkill");
    start_motion(&stack);
    let names = ServiceNames::new(stack.prefix()).unwrap();
    let node = lfd_ipc::create_node::<IpcService>("e2e-observer").unwrap();
    let states = lfd_ipc::open_subscriber::<IpcService, PlantState>(&node, &names).unwrap();
    std::thread::sleep(Duration::from_millis(300));
    stack.kill("lfdd").expect("lfdd killed");
    let killed = Instant::now();
    let braked = wait_for(Duration::from_secs(2), || {
        while let Ok(Some(s)) = states.receive() {
            let f = s.plant_flags();
            if f.contains(PlantFlags::BRAKING) && f.contains(PlantFlags::COMMAND_TIMEOUT) {
                return Some(killed.elapsed());
            }
        }
        None
    })
    .expect("the plant brakes without commands");
    // Its command timeout is 20 ms; allow for observing it from another process.
    assert!(
        braked < Duration::from_millis(200),
        "braked after {braked:?}"
    );

    stack.spawn("lfdd", &[]);
    stack
        .wait_status(Duration::from_secs(30), |s| state(s) == "holding")
        .unwrap_or_else(|| panic!("restarted lfdd never held:\n{}", stack.log("lfdd")));
    // The same client process reconnects: a new goal is taken and tracked.
    let r = stack.goal(GOAL, &["--restart"]).expect("client answers");
    assert_eq!(r["accepted"], true, "{r}");
    stack
        .wait_status(Duration::from_secs(5), |s| state(s) == "tracking")
        .expect("tracking with the old client");
}

#[test]
fn client_killed_mid_motion_holds_with_setpoint_lost_and_a_new_client_takes_over() {
    let mut stack = full_stack("clientkill");
    start_motion(&stack);
    std::thread::sleep(Duration::from_millis(300));
    stack.kill("lfd-client").expect("client killed");
    let s = stack
        .wait_status(Duration::from_secs(5), |s| state(s) == "holding")
        .expect("holding after the stream stopped");
    assert_eq!(s["fault"], "setpoint-lost", "{s}");

    // No joint-velocity step in the reference when the stream stopped: q_d's per-tick change
    // varies by at most the hold deceleration (4 rad/s² · 1 ms · 1 ms) plus the motion's own.
    let t = stack.telemetry();
    let st = t.column("state").unwrap();
    let qd = t.joint_columns("q_d").unwrap();
    let hold = t
        .rows()
        .rposition(|r| r.str(st) == "tracking")
        .expect("tracked")
        + 1;
    let v = |k: usize, j: usize| -> f64 {
        t.row(k).f64(qd[j]).unwrap() - t.row(k - 1).f64(qd[j]).unwrap()
    };
    for k in hold.saturating_sub(30)..(hold + 30).min(t.len()) {
        for j in 0..7 {
            let dv = (v(k, j) - v(k - 1, j)).abs();
            assert!(
                dv < 2e-5,
                "q_d velocity stepped by {} rad/s at row {k}",
                dv * 1e3
            );
        }
    }

    stack.spawn("lfd-client", &[]);
    let r = stack
        .goal(GOAL, &["--restart"])
        .expect("new client answers");
    assert_eq!(r["accepted"], true, "{r}");
    stack
        .wait_status(Duration::from_secs(5), |s| state(s) == "tracking")
        .expect("the new client drives the arm");
}

#[test]
fn bad_setpoints_and_goals_are_refused_with_reasons_and_no_torque_spike() {
    let mut stack = Stack::new_realtime("badinput", EVERY_TICK_STALL_TOLERANT);
    stack.spawn("lfd-plant", &[]);
    stack.spawn("lfdd", &[]);
    // Settled: the hold has learned the gravity load (the first second is the transient of
    // releasing the brakes with Ŵ = 0).
    stack
        .wait_status(Duration::from_secs(30), |s| {
            state(s) == "holding" && s["ticks"].as_u64() > Some(2500)
        })
        .expect("holding");
    // This test is the client: it publishes setpoints itself.
    let names = ServiceNames::new(stack.prefix()).unwrap();
    let node = lfd_ipc::create_node::<IpcService>("e2e-bad-client").unwrap();
    let arm = lfd_ipc::open_subscriber::<IpcService, ArmState>(&node, &names).unwrap();
    let setpoints = lfd_ipc::open_publisher::<IpcService, Setpoint>(&node, &names).unwrap();
    let a = wait_for(Duration::from_secs(2), || {
        arm.receive_latest().ok().flatten()
    })
    .expect("arm state");
    let mut base = Setpoint {
        version: MESSAGE_VERSION,
        flags: 0,
        seq: 1,
        tick: a.tick + 5,
        client_stamp_ns: lfd_ipc::monotonic_now_ns(),
        motion_id: 1,
        q_d_rad: a.q_rad,
        ..Setpoint::default()
    };
    // The daemon's own arm, as its arm state carries it: this test client is of that arm.
    base.joint_count = a.joint_count;
    base.arm_names_hash = a.arm_names_hash;
    let first_bad_tick = a.tick;
    let mut cases = Vec::new();
    let mut nan = base;
    nan.q_d_rad[2] = f64::NAN;
    cases.push((nan, "non-finite"));
    let mut jump = base;
    jump.q_d_rad[1] += 0.5;
    cases.push((jump, "jump-beyond-bound"));
    let mut outside = base;
    outside.q_d_rad[3] = 3.0;
    cases.push((outside, "outside-joint-limits"));
    let mut stale = base;
    stale.tick = a.tick.saturating_sub(50);
    cases.push((stale, "stale"));
    let mut future = base;
    future.tick = a.tick + 100_000;
    cases.push((future, "future"));
    for (i, (sp, reason)) in cases.iter().enumerate() {
        // Due a little ahead of the daemon's current tick (stale/future cases keep their
        // offsets relative to it).
        let now = wait_for(Duration::from_secs(2), || {
            arm.receive_latest().ok().flatten()
        })
        .map_or(a.tick, |x| x.tick);
        let mut sp = *sp;
        sp.tick = match *reason {
            "stale" => now.saturating_sub(50),
            "future" => now + 100_000,
            _ => now + 20,
        };
        setpoints.publish(&sp).unwrap();
        let s = stack
            .wait_status(Duration::from_secs(3), |s| {
                s["setpoints_rejected"].as_u64() == Some(i as u64 + 1)
            })
            .unwrap_or_else(|| panic!("{reason} not counted"));
        assert_eq!(s["last_setpoint_reject"], *reason, "{s}");
        assert_eq!(state(&s), "holding", "{s}");
    }
    // No torque spike: the commanded torque while the bad setpoints arrived stays at the
    // holding torque (gravity), far from the effort limits.
    let t = stack.telemetry();
    let tau = t.joint_columns("tau").unwrap();
    let tick = t.column("tick").unwrap();
    let tail: Vec<Vec<f64>> = t
        .rows()
        .filter(|r| r.u64(tick).is_ok_and(|t| t >= first_bad_tick))
        .map(|r| r.joints(&tau).unwrap())
        .collect();
    assert!(tail.len() > 100, "telemetry covers the bad setpoints");
    let spread = |j: usize| {
        let v = || tail.iter().map(|r| r[j]);
        v().fold(f64::MIN, f64::max) - v().fold(f64::MAX, f64::min)
    };
    for j in 0..7 {
        assert!(
            spread(j) < 5.0,
            "joint {j} torque varied by {} N·m",
            spread(j)
        );
    }
    drop(setpoints);

    stack.spawn("lfd-client", &[]);
    for (goal, reason) in [
        ([f64::NAN, 0.2, 0.1], "non-finite"),
        ([3.0, 0.2, 0.1], "outside-workspace"),
        ([1.15, 1.15, 0.75], "unreachable"),
    ] {
        let r = stack.goal(goal, &["--restart"]).expect("client answers");
        assert_eq!(r["accepted"], false, "{r}");
        assert_eq!(r["reason"], reason, "{r}");
    }
    // Obstacles over the same request path, with their reasons.
    let json = |args: &[&str]| -> serde_json::Value {
        let mut a = args.to_vec();
        a.push("--json");
        let out = stack.lfdctl(&a);
        serde_json::from_slice(&out.stdout)
            .unwrap_or_else(|_| panic!("lfdctl {args:?}: {}", String::from_utf8_lossy(&out.stderr)))
    };
    let [x, y, z] = GOAL.map(|v| v.to_string());
    let above = (GOAL[2] + 0.3).to_string();
    for (args, reason) in [
        (vec!["obstacle", "add", "1", &x, &y, &above, "0.05"], None),
        (
            vec!["obstacle", "add", "1", &x, &y, &above, "0.05"],
            Some("obstacle-exists"),
        ),
        (
            vec!["obstacle", "add", "2", &x, &y, &above, "3"],
            Some("invalid-obstacle"),
        ),
        (
            vec!["obstacle", "move", "7", &x, &y, &above, "0.05"],
            Some("unknown-obstacle"),
        ),
        (vec!["obstacle", "add", "2", &x, &y, &z, "0.05"], None),
        (
            vec!["goal", &x, &y, &z, "--restart"],
            Some("goal-in-obstacle"),
        ),
        (vec!["obstacle", "remove", "2"], None),
        (vec!["obstacle", "remove", "2"], Some("unknown-obstacle")),
    ] {
        let r = json(&args);
        assert_eq!(r["accepted"], reason.is_none(), "{args:?}: {r}");
        assert_eq!(
            r["reason"],
            reason.map_or(serde_json::Value::Null, Into::into),
            "{args:?}: {r}"
        );
    }
    // A quaternion that is not a unit one is the caller's mistake: lfdctl refuses it (exit 2)
    // before anything is sent.
    let out = stack.lfdctl(&["goal", &x, &y, &z, "--quat", "2,0,0,0"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("--quat"));
    let s = stack.status().unwrap();
    assert_eq!(state(&s), "holding", "refused goals move nothing: {s}");
}

#[test]
fn bad_configuration_exits_2_naming_key_or_file_for_every_binary() {
    let dir = std::env::temp_dir().join(format!("lfd-e2e-badcfg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    // lfd-testkit's one-joint arm (j1 from base to l1) and two joints off one base.
    let other_urdf = lfd_testkit::urdf::file("one_joint.urdf");
    let split_urdf = lfd_testkit::urdf::file("split_chain.urdf");
    let own = |urdf: &std::path::Path, rest: &str| {
        format!("[robot]\nurdf = \"{}\"\n{rest}", urdf.display())
    };
    let eight =
        "joints = [\"a\", \"b\", \"c\", \"d\", \"e\", \"f\", \"g\", \"h\"]\nend_frame = \"l1\"\n";
    // Every section belongs to the process that reads it: a bad `[daemon]` key stops lfdd, a
    // bad `[client]` one lfd-client, and lfdctl, which reads every section before it starts
    // anything, refuses both; the shared `[robot]` and `[timing]` stop every binary.
    const ALL: &[&str] = &["lfdd", "lfd-plant", "lfd-client", "lfdctl"];
    let per_section = [
        (
            "[daemon]\nno_such_key = 1\n",
            "no_such_key",
            &["lfdd", "lfdctl"],
        ),
        (
            "[client]\ntau_s = -1.0\n",
            "client.tau_s",
            &["lfd-client", "lfdctl"],
        ),
        (
            "[plant_process]\ncommand_timeout_ms = 0.0\n",
            "plant_process.command_timeout_ms",
            &["lfd-plant", "lfdctl"],
        ),
    ];
    let cases = [
        (
            "[timing]\nrate_hz = \"fast\"\n".to_owned(),
            "timing.rate_hz",
        ),
        (
            "[robot]\npreset = \"baxter-left\"\nurdf = \"/nonexistent/baxter.urdf\"\n".to_owned(),
            "/nonexistent/baxter.urdf",
        ),
        // A joint the URDF does not have.
        (
            own(&other_urdf, "joints = [\"left_s0\"]\nend_frame = \"l1\"\n"),
            "left_s0",
        ),
        // A user URDF without its joints.
        (own(&other_urdf, ""), "robot.joints"),
        // More joints than lfd runs.
        (own(&other_urdf, eight), "1 to 7"),
        // Joints that do not form one chain to the end frame.
        (
            own(
                &split_urdf,
                "joints = [\"j1\", \"j2\"]\nend_frame = \"l2\"\n",
            ),
            "serial chain",
        ),
        (
            "[robot]\nend_frame = \"no_such_frame\"\n".to_owned(),
            "no_such_frame",
        ),
        ("[robot]\npreset = \"kuka\"\n".to_owned(), "robot.preset"),
    ];
    let cases = cases
        .iter()
        .map(|(toml, needle)| (toml.as_str(), *needle, ALL))
        .chain(per_section.iter().map(|(t, n, b)| (*t, *n, &b[..])));
    for (toml, needle, bins) in cases {
        let path = dir.join("bad.toml");
        std::fs::write(&path, toml).unwrap();
        for &bin in bins {
            let mut command = std::process::Command::new(lfd_e2e::bin(bin));
            command.arg("--config").arg(&path);
            if bin == "lfdctl" {
                command.args(["model", "info"]);
            } else {
                command.args(["--prefix", "badcfg"]);
            }
            let out = command.output().unwrap();
            let err = String::from_utf8_lossy(&out.stderr);
            assert_eq!(out.status.code(), Some(2), "{bin} with {toml:?}: {err}");
            assert!(
                err.contains(needle),
                "{bin} with {toml:?} should name {needle}: {err}"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_differently_built_message_is_refused_never_read() {
    let mut stack = Stack::new("layout", "");
    stack.spawn("lfdd", &[]);
    stack
        .wait_status(Duration::from_secs(10), |s| state(s) == "waiting_for_plant")
        .expect("daemon up");
    // A "client" built with another Setpoint layout, under the same type name, opens the
    // daemon's setpoint service. The name below must be this build's (a version bump
    // changes it, and then this test would only show that another name is refused).
    assert_eq!(
        format!("lfd::Setpoint@v{}", lfd_ipc::MESSAGE_VERSION),
        "lfd::Setpoint@v4"
    );
    use iceoryx2::prelude::ZeroCopySend;
    #[derive(Debug, Clone, Copy, ZeroCopySend)]
    #[repr(C)]
    #[type_name("lfd::Setpoint@v4")]
    struct OldSetpoint {
        version: u32,
        tick: u64,
        q: [f64; 6],
    }
    let node = lfd_ipc::create_node::<IpcService>("e2e-old-client").unwrap();
    let name =
        iceoryx2::prelude::ServiceName::new(&format!("{}/setpoint", stack.prefix())).unwrap();
    let r = node
        .service_builder(&name)
        .publish_subscribe::<OldSetpoint>()
        .open();
    assert!(r.is_err(), "a different layout must not open the service");
    assert!(
        format!("{:?}", r.unwrap_err()).contains("IncompatibleTypes"),
        "refused as incompatible"
    );
    let s = stack.status().expect("the daemon is unaffected");
    assert_eq!(s["setpoints_received"], 0);
}

#[test]
fn sigint_during_motion_stops_gracefully_with_complete_files() {
    let mut stack = full_stack("sigint");
    start_motion(&stack);
    std::thread::sleep(Duration::from_millis(500));
    stack.signal("lfdd", libc::SIGINT);
    let status = stack
        .wait_exit("lfdd", Duration::from_secs(10))
        .expect("exits");
    assert!(status.success(), "{status}: {}", stack.log("lfdd"));
    let dir = stack.state_dir();
    let stats: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("stats.json")).unwrap()).unwrap();
    assert!(stats["ticks"].as_u64() > Some(500));
    for name in lfd_ipc::HISTOGRAM_NAMES {
        let text = std::fs::read_to_string(dir.join(format!("{name}.hgrm"))).unwrap();
        let rows = text
            .lines()
            .filter(|l| {
                !l.trim().is_empty() && !l.starts_with('#') && !l.trim_start().starts_with("Value")
            })
            .count();
        assert!(text.contains("#[Buckets"), "{name}.hgrm complete");
        assert!(
            rows > 0 || name == "setpoint_age_ns",
            "{name}.hgrm has rows"
        );
    }
    // Complete: the last row ends its line, and every row has the header's fields (the
    // parser checks).
    let path = dir.join("telemetry.csv");
    let raw = std::fs::read_to_string(&path).unwrap();
    assert!(raw.ends_with('\n'), "no truncated last row");
    let t = Telemetry::parse(path, raw).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        t.len() as u64 + 5 >= stats["ticks"].as_u64().unwrap(),
        "every tick recorded"
    );
    let st = t.column("state").unwrap();
    assert!(
        t.rows().any(|r| r.str(st) == "tracking"),
        "the motion was recorded"
    );
    // The plant is still there; the arm was brought to rest and braked.
    assert!(
        stack
            .wait_exit("lfd-plant", Duration::from_millis(10))
            .is_none()
    );
}

#[test]
fn processes_of_another_arm_are_refused_with_reasons() {
    let mut stack = Stack::new("armmismatch", EVERY_TICK_STALL_TOLERANT);
    // A UR5 plant (6 joints) under Baxter's daemon (7): its states never reach the core.
    stack.spawn("lfd-plant", &["--robot", "ur5"]);
    stack.spawn("lfdd", &[]);
    let s = stack
        .wait_status(Duration::from_secs(30), |s| {
            s["plant_mismatch"] == "joint-count" && s["plant_states_refused"].as_u64() > Some(0)
        })
        .unwrap_or_else(|| panic!("no refusal: {:?}\n{}", stack.status(), stack.log("lfdd")));
    assert_eq!(state(&s), "waiting_for_plant", "{s}");
    stack.kill("lfd-plant").expect("plant killed");

    // The right plant is taken; a Panda client (7 joints, other names) is not streamed to.
    stack.spawn("lfd-plant", &[]);
    stack
        .wait_status(Duration::from_secs(30), |s| {
            state(s) == "holding" && s["plant_mismatch"] == "none"
        })
        .unwrap_or_else(|| panic!("not holding: {:?}\n{}", stack.status(), stack.log("lfdd")));
    stack.spawn("lfd-client", &["--robot", "panda"]);
    let r = stack
        .goal(GOAL, &["--restart"])
        .expect("the client answers");
    assert_eq!(r["accepted"], false, "{r}");
    assert_eq!(r["reason"], "arm-mismatch", "{r}");
    let s = stack.status().unwrap();
    assert_eq!(state(&s), "holding", "{s}");
    assert_eq!(s["setpoints_refused_arm"], 0, "nothing was streamed: {s}");
}

/// R = Rz(yaw)·Ry(pitch)·Rx(roll), row-major, as `lfdctl goal --rpy` reads it.
fn rpy_matrix([r, p, y]: [f64; 3]) -> [[f64; 3]; 3] {
    let (sr, cr, sp, cp, sy, cy) = (r.sin(), r.cos(), p.sin(), p.cos(), y.sin(), y.cos());
    [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
}

/// The angle of the rotation from `a` to `b`, rad: acos((tr(aᵀ b) − 1) / 2).
fn angle_between(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> f64 {
    let trace: f64 = (0..3)
        .map(|i| (0..3).map(|k| a[k][i] * b[k][i]).sum::<f64>())
        .sum();
    ((trace - 1.0) / 2.0).clamp(-1.0, 1.0).acos()
}

/// A goal with an orientation (`lfdctl goal … --rpy`), sent to the running stack, is reached
/// in orientation: the end frame's rotation at the last tick, from lfdctl's forward
/// kinematics of the daemon's logged joints, is within 10 mrad of the goal's and 0.4 rad away
/// from the task orientation the client would otherwise hold.
#[test]
fn a_goal_orientation_sent_to_the_running_stack_is_reached() {
    let stack = full_stack("orient");
    // Baxter-left's task orientation (gripper down, yaw π), turned 0.4 rad about the vertical.
    let task = [-std::f64::consts::PI, 0.0, std::f64::consts::PI];
    let goal_rpy = [task[0], task[1], task[2] - 0.4];
    let rpy = goal_rpy.map(|v| v.to_string()).join(",");
    let r = stack
        .goal(GOAL, &["--restart", "--tau-s", "3", "--rpy", &rpy])
        .expect("the client answers");
    assert_eq!(r["accepted"], true, "{r}");
    stack
        .wait_status(Duration::from_secs(5), |s| state(s) == "tracking")
        .expect("the motion starts");
    stack
        .wait_status(Duration::from_secs(20), |s| state(s) == "holding")
        .unwrap_or_else(|| panic!("the motion never ended:\n{}", stack.log("lfd-client")));
    let telemetry = stack.telemetry();
    let q_cols = telemetry.joint_columns("q").expect("q columns");
    let last = telemetry.row(telemetry.len() - 1);
    let q: Vec<String> = q_cols
        .iter()
        .map(|&c| last.f64(c).expect("q").to_string())
        .collect();
    let out = stack.lfdctl(&["model", "dynamics", "--q", &q.join(","), "--json"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let fk: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON");
    let end: [[f64; 3]; 3] =
        std::array::from_fn(|i| std::array::from_fn(|k| fk["fk"][i][k].as_f64().unwrap()));
    let off_goal = angle_between(&rpy_matrix(goal_rpy), &end);
    let off_task = angle_between(&rpy_matrix(task), &end);
    assert!(
        off_goal <= 0.01,
        "end frame {off_goal} rad from the goal orientation"
    );
    assert!(
        (off_task - 0.4).abs() <= 0.02,
        "end frame {off_task} rad from the task orientation (the goal is 0.4 rad from it)"
    );
}
