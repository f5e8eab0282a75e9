//! `lfd-echo-probe pair` on the real binary: both roles as child processes on a fresh prefix,
//! every command of the measured window accounted for on both sides; a bad configuration is
//! refused naming its key.

use std::process::Command;

use serde_json::Value;

fn probe() -> Command {
    Command::new(env!("CARGO_BIN_EXE_lfd-echo-probe"))
}

#[test]
fn a_one_second_pair_accounts_for_every_command_on_both_sides() {
    let out = probe()
        .args(["pair", "--seconds", "1", "--warmup-s", "0.2"])
        .output()
        .expect("running lfd-echo-probe");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "lfd-echo-probe failed:\n{stderr}");
    let r: Value = serde_json::from_slice(&out.stdout).expect("JSON report");
    let (lp, echo) = (&r["loop"], &r["echo"]);
    // Every period of the measured second at the default 1 kHz is a tick or an overrun (a
    // period the loop slept through); every tick commands, unless the state was stale.
    let u = |v: &Value, k: &str| v[k].as_u64().unwrap_or_else(|| panic!("{k} in {v}"));
    let ticks = u(lp, "ticks");
    assert_eq!(ticks + u(lp, "overruns"), 1000, "{lp}");
    let commands = u(lp, "commands");
    assert_eq!(commands + u(lp, "stale_ticks"), ticks, "{lp}");
    let h = &lp["histograms"];
    assert_eq!(h["wake_error_ns"]["count"].as_u64(), Some(ticks), "{h}");
    assert_eq!(h["compute_ns"]["count"].as_u64(), Some(commands), "{h}");
    // Every command is answered in its window or counted missing, never both or neither.
    let missing = lp["answers_missing"].as_u64().expect("answers_missing");
    let answered = h["plant_rtt_ns"]["count"]
        .as_u64()
        .expect("plant_rtt count");
    assert_eq!(answered + missing, commands, "{lp}");
    // The echo answered at least every command the loop saw answered (the warm-up's too), and
    // rejected none: the two roles agree on the message layout and the tick protocol.
    assert!(echo["answered"].as_u64().unwrap() >= answered, "{echo}");
    assert_eq!(echo["rejected"].as_u64(), Some(0), "{echo}");
    assert_eq!(echo["prefix"], r["prefix"], "{r}");
    // Round trips are physical: positive and below the answer window.
    let rtt_max = h["plant_rtt_ns"]["max"].as_u64().unwrap();
    let window = lp["answer_wait_ns"].as_u64().unwrap();
    assert!(rtt_max > 0, "{h}");
    assert!(
        rtt_max <= window + 1_000_000,
        "round trip {rtt_max} ns, window {window} ns"
    );
}

#[test]
fn a_bad_configuration_is_refused_naming_the_key() {
    let dir = std::env::temp_dir().join(format!("lfd-probe-cfg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad.toml");
    std::fs::write(&file, "[daemon]\nplant_wait_us = -3\n").unwrap();
    let out = probe()
        .arg("--config")
        .arg(&file)
        .args(["pair", "--seconds", "1"])
        .output()
        .expect("running lfd-echo-probe");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "accepted a bad file:\n{stderr}");
    assert!(stderr.contains("plant_wait_us"), "{stderr}");
    let _ = std::fs::remove_dir_all(&dir);
}
