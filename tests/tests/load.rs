//! Load: stress-ng on both cores while the arm moves. The loop keeps running
//! on SCHED_FIFO, misses are counted and reported, the BLF bound is never crossed, and
//! tracking is back within the unloaded line once the load is gone.
//!
//! Length: `LFD_LOAD_TEST_S` seconds of load (default 60; CI shortens it).

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use lfd_e2e::{STRESS_NG, Stack};

fn state(s: &serde_json::Value) -> &str {
    s["state"].as_str().unwrap_or("")
}

/// Max |e1| over the telemetry rows with tick in `ticks`, while tracking.
fn max_error(stack: &Stack, ticks: std::ops::Range<u64>) -> f64 {
    let t = stack.telemetry();
    let (tick, st) = (t.column("tick").unwrap(), t.column("state").unwrap());
    let e1 = t.joint_columns("e1").unwrap();
    t.rows()
        .filter(|r| r.str(st) == "tracking" && r.u64(tick).is_ok_and(|t| ticks.contains(&t)))
        .flat_map(|r| r.joints(&e1).unwrap().into_iter().map(f64::abs))
        .fold(0.0, f64::max)
}

#[test]
fn the_loop_survives_stress_on_both_cores_and_tracking_recovers() {
    let seconds: u64 = std::env::var("LFD_LOAD_TEST_S")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(60);
    STRESS_NG.require();
    let mut stack = Stack::new_realtime("load", "[daemon]\ntelemetry_every_ticks = 1\n");
    stack.spawn("lfd-plant", &[]);
    stack.spawn("lfdd", &[]);
    stack.spawn("lfd-client", &[]);
    stack
        .wait_status(Duration::from_secs(15), |s| state(s) == "holding")
        .expect("holding");
    let goals = [[0.72, 0.20, 0.11], [0.68, 0.40, 0.14]];

    let mut load = Command::new(STRESS_NG.program)
        .args(["--cpu", "2", "--timeout"])
        .arg(format!("{seconds}s"))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("stress-ng");
    let start = Instant::now();
    let mut i = 0;
    let mut start_tick = None;
    let mut accepted = 0;
    while start.elapsed() < Duration::from_secs(seconds) {
        // lfdctl and the client run without real-time priority: under full load a goal may
        // not get through in time; the daemon, on SCHED_FIFO, must keep answering.
        if stack
            .goal(goals[i % 2], &["--restart", "--tau-s", "2"])
            .is_some_and(|r| r["accepted"] == true)
        {
            accepted += 1;
        }
        let s = stack.status().expect("the daemon answers under load");
        start_tick.get_or_insert(s["ticks"].as_u64().unwrap());
        assert!(
            state(&s) != "safe_stop" || s["fault"] == "plant-lost",
            "no controller fault under load: {s}"
        );
        i += 1;
        std::thread::sleep(Duration::from_millis(2500));
    }
    let _ = load.wait();
    assert!(accepted > 0, "no motion got through under load");
    let under_load = stack.status().expect("status");
    let load_end_tick = under_load["ticks"].as_u64().unwrap();
    eprintln!(
        "under {seconds} s of load: {accepted} of {} motions taken, deadline misses {}, overruns {}, wake p99 {} ns, max {} ns",
        i,
        under_load["deadline_misses"],
        under_load["overruns"],
        under_load["histograms"]["wake_error_ns"]["p99"],
        under_load["histograms"]["wake_error_ns"]["max"],
    );
    // A starved plant may be declared lost for a moment (it clears itself); the controller
    // itself must never fault: no BLF-bound, saturation or overrun-streak SafeStop.
    let t = stack.telemetry();
    let fault = t.column("fault").unwrap();
    let controller_faults: Vec<&str> = t
        .rows()
        .map(|r| r.str(fault))
        .filter(|f| !matches!(*f, "none" | "plant-lost" | "setpoint-lost"))
        .collect();
    assert!(
        controller_faults.is_empty(),
        "faults under load: {controller_faults:?}"
    );

    // Load gone: one more motion, tracked within the demo's target. (A plant declared lost
    // under load clears after 100 answered ticks and a motion under way must end first.)
    stack
        .wait_status(Duration::from_secs(20), |s| state(s) == "holding")
        .unwrap_or_else(|| panic!("not holding after the last motion: {:?}", stack.status()));
    let r = stack
        .goal(goals[i % 2], &["--restart", "--tau-s", "2"])
        .expect("client answers");
    assert_eq!(r["accepted"], true, "{r}");
    stack
        .wait_status(Duration::from_secs(8), |s| {
            state(s) == "holding" && s["ticks"].as_u64() > Some(load_end_tick + 2500)
        })
        .expect("the motion after the load ends");
    // Telemetry reaches the file every second.
    std::thread::sleep(Duration::from_millis(1200));
    let during = max_error(&stack, start_tick.unwrap()..load_end_tick);
    let after = max_error(&stack, load_end_tick..u64::MAX);
    eprintln!("max |e1| under load {during:.4} rad, after {after:.4} rad");
    assert!(
        during < 0.9 * 0.2,
        "the BLF bound k_b = 0.2 rad was approached: {during}"
    );
    // Recovered: back within the line the unloaded demo holds (tests/tests/demo.rs).
    assert!(after <= 0.02, "tracking did not recover: {after} rad");
}
