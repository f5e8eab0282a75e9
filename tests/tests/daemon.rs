//! lfdd end to end: real lfd-plant and lfdd processes on a unique prefix.

use std::os::unix::net::UnixDatagram;
use std::time::{Duration, Instant};

use lfd_e2e::{Stack, wait_for};

fn state(s: &serde_json::Value) -> &str {
    s["state"].as_str().unwrap_or("")
}

/// Waits up to 30 s for the daemon to hold with `also` true; panics with both logs if not.
fn held(stack: &Stack, also: impl Fn(&serde_json::Value) -> bool) -> serde_json::Value {
    stack
        .wait_status(Duration::from_secs(30), |s| {
            state(s) == "holding" && also(s)
        })
        .unwrap_or_else(|| {
            panic!(
                "never held: {:?}\nlfdd:\n{}\nlfd-plant:\n{}",
                stack.status(),
                stack.log("lfdd"),
                stack.log("lfd-plant")
            )
        })
}

#[test]
fn holds_against_the_plant_and_stops_cleanly_on_sigterm_with_reports_on_disk() {
    let mut stack = Stack::new("hold", "");
    stack.spawn("lfd-plant", &[]);
    stack.spawn("lfdd", &[]);
    let s = held(&stack, |s| s["ticks"].as_u64() > Some(1500));
    // Functional, not timing, assertions: test machines are shared and unprivileged here.
    assert!(
        s["histograms"]["plant_rtt_ns"]["count"].as_u64() > Some(100),
        "the plant answers commands: {s}"
    );

    stack.signal("lfdd", libc::SIGTERM);
    let status = stack
        .wait_exit("lfdd", Duration::from_secs(10))
        .expect("lfdd exits after SIGTERM");
    assert!(
        status.success(),
        "exit {status}; log:\n{}",
        stack.log("lfdd")
    );

    let dir = stack.state_dir();
    let stats: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("stats.json")).unwrap()).unwrap();
    assert!(stats["ticks"].as_u64() > Some(1500), "{stats}");
    // The default `hybrid` wait sleeps before it spins: its sleep's wake-up error is kept
    // apart from the tick's start error.
    for name in [
        "wake_error_ns",
        "sleep_wake_error_ns",
        "compute_ns",
        "plant_rtt_ns",
        "period_ns",
    ] {
        let text = std::fs::read_to_string(dir.join(format!("{name}.hgrm"))).unwrap();
        assert!(text.trim_start().starts_with("Value"), "{name}.hgrm header");
        assert!(text.contains("#[Max"), "{name}.hgrm footer");
        assert!(
            stats["histograms"][name]["count"].as_u64() > Some(0),
            "{name}"
        );
    }
    let csv = std::fs::read_to_string(dir.join("telemetry.csv")).unwrap();
    let mut lines = csv.lines();
    let header = lines.next().unwrap();
    assert!(header.starts_with("t_s,tick,state,fault,q_0"));
    let rows: Vec<&str> = lines.collect();
    assert!(rows.len() > 100, "telemetry rows: {}", rows.len());
    let cols = header.split(',').count();
    assert!(
        rows.iter().all(|r| r.split(',').count() == cols),
        "complete rows"
    );
}

#[test]
fn a_plant_waiting_by_event_is_woken_by_each_command() {
    // Without lfdd's notify on `command_event` such a plant sleeps to its command timeout and
    // the daemon never holds.
    let mut stack = Stack::new("event", "");
    stack.spawn("lfd-plant", &["--wait", "event"]);
    stack.spawn("lfdd", &[]);
    let s = held(&stack, |s| {
        s["histograms"]["plant_rtt_ns"]["count"].as_u64() > Some(1000)
    });
    let rtt_p50 = s["histograms"]["plant_rtt_ns"]["p50"].as_u64().unwrap();
    assert!(rtt_p50 < 1_000_000, "answers within the tick: {s}");
    stack.signal("lfd-plant", libc::SIGTERM);
    stack
        .wait_exit("lfd-plant", Duration::from_secs(10))
        .expect("lfd-plant exits after SIGTERM");
    let log = stack.log("lfd-plant");
    assert!(log.contains("wait event"), "{log}");
    assert!(log.contains(" 0 timeouts"), "{log}");
}

#[test]
fn a_second_daemon_on_the_same_prefix_refuses_and_another_prefix_runs() {
    let mut stack = Stack::new("dup", "");
    stack.spawn("lfdd", &[]);
    stack
        .wait_status(Duration::from_secs(10), |s| state(s) == "waiting_for_plant")
        .expect("first daemon up");
    stack.spawn("lfdd", &[]);
    // The first daemon is the first child named lfdd; wait for the second one's exit.
    let out = wait_for(Duration::from_secs(10), || {
        let log = stack.log("lfdd");
        log.contains("another lfdd already commands the plant")
            .then_some(log)
    });
    assert!(
        out.is_some(),
        "second daemon did not refuse:\n{}",
        stack.log("lfdd")
    );
    assert!(stack.status().is_some(), "the first daemon still runs");

    let mut other = Stack::new_unserialized("dup2", "");
    other.spawn("lfdd", &[]);
    other
        .wait_status(Duration::from_secs(10), |s| state(s) == "waiting_for_plant")
        .expect("a daemon on another prefix runs side by side");
}

#[test]
fn bad_configuration_exits_2_naming_the_key() {
    let mut stack = Stack::new("badcfg", "[timing]\nrate_hz = 5\n");
    stack.spawn("lfdd", &[]);
    let status = stack
        .wait_exit("lfdd", Duration::from_secs(10))
        .expect("exits");
    assert_eq!(status.code(), Some(2));
    let log = stack.log("lfdd");
    assert!(log.contains("timing.rate_hz"), "{log}");
}

#[test]
fn systemd_ready_then_watchdog_which_stops_when_the_loop_stalls() {
    let mut stack = Stack::new("notify", "");
    let sock_path = stack.dir().join("notify.sock");
    let sock = UnixDatagram::bind(&sock_path).unwrap();
    sock.set_read_timeout(Some(Duration::from_millis(100)))
        .unwrap();
    let sock_str = sock_path.to_str().unwrap().to_owned();
    stack.spawn_env(
        "lfdd",
        &[],
        &[
            ("NOTIFY_SOCKET", &sock_str),
            ("WATCHDOG_USEC", "200000"),
            // Fault injection: the loop stops ticking after 3 s.
            ("LFDD_FAULT_STALL_AFTER_TICKS", "3000"),
        ],
    );
    let mut buf = [0u8; 512];
    let mut messages: Vec<(Instant, String)> = Vec::new();
    let start = Instant::now();
    while start.elapsed() < Duration::from_secs(6) {
        if let Ok(n) = sock.recv(&mut buf) {
            messages.push((
                Instant::now(),
                String::from_utf8_lossy(&buf[..n]).into_owned(),
            ));
        }
    }
    let ready = messages
        .iter()
        .position(|(_, m)| m.contains("READY=1"))
        .expect("READY=1 sent");
    let pings: Vec<Instant> = messages
        .iter()
        .filter(|(_, m)| m.contains("WATCHDOG=1"))
        .map(|(t, _)| *t)
        .collect();
    assert!(
        pings.len() >= 5,
        "watchdog pings while the loop runs: {messages:?}"
    );
    assert!(
        messages
            .iter()
            .position(|(_, m)| m.contains("WATCHDOG=1"))
            .unwrap()
            > ready,
        "READY=1 before the first WATCHDOG=1"
    );
    // After the stall (3 s after arming) no ping may arrive: the last one is before ~3.2 s.
    let last = *pings.last().unwrap();
    assert!(
        last.duration_since(start) < Duration::from_millis(4000),
        "pings continued after the loop stalled"
    );
    assert!(
        start.elapsed() - last.duration_since(start) > Duration::from_millis(1500),
        "no ping for the last 1.5 s"
    );
}
