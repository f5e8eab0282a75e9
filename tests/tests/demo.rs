//! `lfdctl demo` end to end, shortened: three real processes, an obstacle on the path, the
//! learned wrist turn, the goal moved halfway; the run's recording read back by two readers.

mod recording;

use std::ffi::OsStr;
use std::path::Path;
use std::process::Command;
use std::time::Duration;

use lfd_e2e::{bin, headless_chromium};

/// `lfdctl --config CONFIG demo` shortened, its report in `report`, run from the temporary
/// directory (nothing may resolve against the working directory); its JSON summary, after
/// checking that it reached the goal with every process exiting cleanly.
fn shortened_demo(config: &Path, report: &Path, robot: Option<&str>) -> serde_json::Value {
    let out = Command::new(bin("lfdctl"))
        .current_dir(std::env::temp_dir())
        .arg("--config")
        .arg(config)
        .args(robot.map(|r| ["--robot", r]).into_iter().flatten())
        .args([
            "demo",
            "--tau-s",
            "2.5",
            "--timeout-s",
            "8",
            "--json",
            "--report-dir",
        ])
        .arg(report)
        .output()
        .expect("running lfdctl demo");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "demo failed:\n{stdout}\n{stderr}");
    let s: serde_json::Value = serde_json::from_str(stdout.trim()).expect("JSON summary");
    assert_eq!(s["goal_reached"], true, "{s}");
    assert_eq!(s["processes_exited_cleanly"], true, "{s}");
    s
}

/// The demos of this file one at a time: each is three real-time processes on two cores.
static ONE_DEMO: std::sync::Mutex<()> = std::sync::Mutex::new(());

#[test]
fn shortened_demo_reaches_the_moved_goal_within_targets() {
    let _one = ONE_DEMO.lock().unwrap_or_else(|p| p.into_inner());
    let dir = std::env::temp_dir().join(format!("lfd-e2e-demo-{}", std::process::id()));
    // The subject here is tracking and arrival, not plant-loss detection (the reliability
    // tests' subject): a throttled CI host sometimes leaves the plant unscheduled for 15 ms
    // and more (seen: two plant-lost SafeStops with 958 overruns in 17 s), and the default
    // timeout then rightly stops the arm mid-motion.
    let config = dir.with_extension("toml");
    // (With a [daemon] section of its own the demo leaves the per-tick telemetry to it.)
    let toml = "[daemon]\nplant_timeout_ms = 250.0\ntelemetry_every_ticks = 1\n";
    std::fs::write(&config, toml).expect("config");
    let s = shortened_demo(&config, &dir, None);
    let final_error = s["final_error_m"].as_f64().unwrap();
    assert!(final_error <= 1e-3, "final end-frame error {final_error} m");
    // The demonstrations carry a wrist turn: the client streams the learned orientation and
    // the arm ends at the learned goal orientation.
    assert_eq!(s["orientation_learned"], true, "{s}");
    let angle = s["final_orientation_error_rad"].as_f64().unwrap();
    assert!(angle <= 0.01, "final orientation error {angle} rad");
    // The obstacle placed on the straight path at the start: the end frame, as the daemon
    // measured it, never entered it.
    let radius = s["obstacle"]["radius_m"].as_f64().unwrap();
    assert!(radius >= 0.01, "{s}");
    let clearance = s["min_obstacle_clearance_m"].as_f64().unwrap();
    assert!(
        clearance >= 0.0,
        "the end frame came {clearance} m inside the obstacle"
    );
    // Timing is the machine's: the zero-miss target is measured in BENCHMARKS.md, not here.
    // A shared VM stalls a 1 kHz loop now and then; a tenth of the ticks missed would be the
    // loop's fault.
    let misses = s["deadline_misses"].as_u64().unwrap();
    let ticks = s["ticks"].as_u64().unwrap();
    assert!(ticks > 2500, "the motion ran: {s}");
    assert!(
        misses * 10 <= ticks,
        "{misses} deadline misses in {ticks} ticks: {s}"
    );
    // The BLF keeps |e1| < k_b = 0.2 rad whatever happens (eq. 29). Tighter than that, this
    // shortened motion (τ_s = 2.5 s, the CMAC starting from zero weights) tracks to ≤ 0.01 rad
    // when no tick and no setpoint was late (measured in BENCHMARKS.md); late ticks and
    // late setpoints (the client is not real-time) let the error grow, so a run that had
    // either is held to twice that.
    let underruns = s["setpoint_underruns"].as_u64().unwrap();
    let tracking = s["max_tracking_error_rad"].as_f64().unwrap();
    let bound = if misses == 0 && underruns == 0 {
        0.01
    } else {
        0.02
    };
    assert!(
        tracking <= bound,
        "max joint tracking error {tracking} rad ({misses} misses, {underruns} setpoint \
         underruns): {s}"
    );
    // Moving the goal must not step the setpoints beyond the DMP's own per-tick step.
    let at_change = s["setpoint_step_at_goal_change_rad"].as_f64().unwrap();
    let max_step = s["max_setpoint_step_elsewhere_rad"].as_f64().unwrap();
    assert!(
        at_change > 0.0,
        "the setpoints moved around the goal change"
    );
    assert!(at_change <= max_step, "{at_change} > {max_step}");
    // The run replays bit for bit through the loop core: in the summary, and again from the
    // report folder with `lfdctl replay` as a user would.
    assert_eq!(s["replay"]["mismatches"], 0, "{s}");
    let out = Command::new(bin("lfdctl"))
        .args(["replay", "--json"])
        .arg(&dir)
        .output()
        .expect("running lfdctl replay");
    assert!(
        out.status.success(),
        "replay failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).expect("replay JSON");
    assert_eq!(r["mismatches"], 0, "{r}");
    assert_eq!(r["first_mismatch_tick"], serde_json::Value::Null, "{r}");
    assert_eq!(
        r["ticks"], s["ticks"],
        "every tick of the run is in the log: {r}"
    );
    assert!(r["faults"].as_array().is_some(), "{r}");
    for f in [
        "summary.json",
        "replay.lfdlog",
        "fig9_reproduction.svg",
        "fig10_generalization.svg",
        "fig11_joint_tracking.svg",
        "orientation.svg",
        "path_obstacle.svg",
        "latency.svg",
        "wake_error_ns.hgrm",
        "telemetry.csv",
        "model.toml",
        "demo.mcap",
        "demo.layout.json",
        "index.html",
    ] {
        assert!(dir.join(f).exists(), "report lacks {f}");
    }
    // The recording: finalized, every schema and message decodes, joint states at >= 100 Hz
    // equal to telemetry.csv's, a transform for every URDF link per sample; the same checked
    // by an independent (Python) reader.
    let mcap = dir.join("demo.mcap");
    assert_eq!(s["recording"], mcap.display().to_string(), "{s}");
    let rec = recording::read_finalized(&mcap);
    let telemetry = lfd_stack::Telemetry::read(&dir.join("telemetry.csv")).expect("telemetry");
    recording::check_against_telemetry(&rec, &telemetry);
    assert!(
        rec.per_topic.len() >= 10,
        "every channel has messages: {:?}",
        rec.per_topic
    );
    assert!(
        rec.log.iter().any(|l| l.contains("holding → tracking")),
        "the log shows the motion starting: {:?}",
        rec.log
    );
    recording::check_with_python(&mcap, &dir.join("telemetry.csv"));
    index_html_renders_every_plot(&dir);
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_file(&config);
}

/// Opens the report's index.html in headless Chromium: the page's script counts the images
/// decoded with a non-zero width after the load event, and every SVG plot of the folder must
/// be one of them; then a screenshot goes into the report.
fn index_html_renders_every_plot(dir: &Path) {
    let index = dir.join("index.html");
    assert!(index.exists(), "report lacks index.html");
    let url = format!("file://{}", index.display());
    let dom = dir.join("index.dom.html");
    // Virtual time runs the page to its load event and past it before the DOM is dumped.
    headless_chromium(
        &[
            OsStr::new("--virtual-time-budget=10000"),
            OsStr::new("--dump-dom"),
            OsStr::new(&url),
        ],
        &dom,
        Duration::from_secs(120),
    );
    let dom = std::fs::read_to_string(&dom).expect("dumped DOM");
    let attr = |name: &str| -> usize {
        let key = format!("{name}=\"");
        let start = dom.find(&key).unwrap_or_else(|| {
            panic!(
                "the page's script did not run: no {name} in the DOM:\n{:.2000}",
                dom
            )
        }) + key.len();
        let len = dom[start..].find('"').expect("attribute end");
        dom[start..start + len].parse().expect("a count")
    };
    let svgs = std::fs::read_dir(dir)
        .expect("report dir")
        .filter(|e| {
            e.as_ref()
                .is_ok_and(|e| e.path().extension().is_some_and(|x| x == "svg"))
        })
        .count();
    assert!(svgs >= 6, "{svgs} plots in the report");
    assert_eq!(attr("data-images-total"), svgs, "every plot is in the page");
    assert_eq!(attr("data-images-loaded"), svgs, "every plot loaded");
    let screenshot = dir.join("index.png");
    headless_chromium(
        &[
            OsStr::new(&format!("--screenshot={}", screenshot.display())),
            OsStr::new("--window-size=1280,2400"),
            OsStr::new("--hide-scrollbars"),
            OsStr::new(&url),
        ],
        &dir.join("screenshot.out"),
        Duration::from_secs(120),
    );
    let png = std::fs::read(&screenshot).expect("screenshot");
    assert!(
        png.starts_with(b"\x89PNG") && png.len() > 10_000,
        "{} bytes",
        png.len()
    );
}

/// An arm configured by a user's file outside the repository whose URDF sits beside it,
/// named relative to the file: every process of the demo (which runs on a copy of the file in
/// its report folder) finds the URDF the file names. The file is the UR5 preset's content with
/// its own URDF instead of the built-in one, so nothing but the paths is new.
#[test]
fn a_user_file_and_its_relative_urdf_outside_the_repository_run_the_demo() {
    let _one = ONE_DEMO.lock().unwrap_or_else(|p| p.into_inner());
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let home = std::env::temp_dir().join(format!("lfd-e2e-user-arm-{}", std::process::id()));
    let arms = home.join("arms");
    std::fs::create_dir_all(&arms).expect("user folder");
    std::fs::copy(
        root.join("config/robots/ur5/ur5.urdf"),
        arms.join("my_arm.urdf"),
    )
    .expect("URDF copy");
    let preset = std::fs::read_to_string(root.join("config/robots/ur5.toml")).expect("preset");
    assert!(
        preset.contains("urdf = \"builtin:ur5\""),
        "the preset's URDF line"
    );
    let user = preset.replace("urdf = \"builtin:ur5\"", "urdf = \"arms/my_arm.urdf\"")
        + "\n[daemon]\nplant_timeout_ms = 250.0\n";
    let config = home.join("my_arm.toml");
    std::fs::write(&config, user).expect("user config");
    let report = home.join("report");
    let s = shortened_demo(&config, &report, None);
    assert!(s["final_error_m"].as_f64().unwrap() <= 1e-3, "{s}");
    let copy = std::fs::read_to_string(report.join("lfd.toml")).expect("the report's copy");
    let urdf = arms.join("my_arm.urdf");
    assert!(copy.contains(&*urdf.to_string_lossy()), "{copy}");
    std::fs::remove_dir_all(&home).ok();
}

/// The other presets run the same demo (baxter-left is the test above): each reaches its moved
/// goal in position and in the learned orientation, every process exiting cleanly.
#[test]
fn every_other_preset_runs_the_shortened_demo() {
    let _one = ONE_DEMO.lock().unwrap_or_else(|p| p.into_inner());
    let dir = std::env::temp_dir().join(format!("lfd-e2e-presets-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("folder");
    let config = dir.join("lfd.toml");
    std::fs::write(&config, "[daemon]\nplant_timeout_ms = 250.0\n").expect("config");
    for robot in ["baxter-right", "panda", "ur5"] {
        let s = shortened_demo(&config, &dir.join(robot), Some(robot));
        let error = s["final_error_m"].as_f64().unwrap();
        assert!(error <= 1e-3, "{robot}: final end-frame error {error} m");
        let angle = s["final_orientation_error_rad"].as_f64().unwrap();
        assert!(
            angle <= 0.01,
            "{robot}: final orientation error {angle} rad"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
