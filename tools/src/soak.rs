//! `lfdctl soak --minutes N`: repeated pick-and-place moves against the real three-process
//! stack, reporting arrivals, final and tracking errors, deadline misses, faults and wake-up
//! latency.
//!
//! Starts `lfd-plant`, `lfdd` and `lfd-client` on a unique prefix (like `lfdctl demo`), then
//! alternates a "place" goal drawn uniformly from a conservative box around the shipped
//! demonstrations' goals with a "home" goal near their start — both placed for the robot like
//! the demonstrations themselves (`[client.demonstrations]`). Each move is one cycle: the goal
//! starts a new motion from where the arm is; the cycle arrives when the end frame first comes
//! within the arrival tolerance, is watched for `--hold-s` after that (the largest distance in
//! that window shows whether the arm stays there), and gives up at the timeout. The goal
//! sequence is a function of `--seed` only. A daemon in SafeStop is counted and reset, so one fault does not
//! end the soak. At the end every process is stopped with SIGTERM; the daemon's `stats.json`
//! gives the latency percentiles and its `telemetry.csv` the tracking errors `e1` per cycle.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use lfd_client::pick_and_place::{CycleKind, GoalSequence};
use lfd_config::Config;
use lfd_ipc::{
    ArmState, ControlCommand, ControlReplyReason, DaemonState, DaemonStatus, GoalReplyReason,
    IpcService,
};
use lfd_motion::learning::{LearnOptions, learn};
use nalgebra::Vector3;

use lfd_stack::{Stack, StackOptions, try_wait_for};

use crate::ConfigArgs;
use crate::arm::Arm;
use crate::demo::{POLL, stopped_cleanly};
use lfd_gateway::local::Connection;

/// `lfdctl soak`.
#[derive(clap::Args, Debug)]
pub struct SoakArgs {
    /// How long to run, minutes (cycles in progress at the end are finished).
    #[arg(long, default_value_t = 10.0)]
    pub minutes: f64,
    /// Seed of the goal sequence (the same seed gives the same goals).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Stop after this many cycles even if time remains.
    #[arg(long, value_name = "N")]
    pub max_cycles: Option<usize>,
    /// Motion duration τ_s (default: the client's configured one).
    #[arg(long, value_name = "S")]
    pub tau_s: Option<f64>,
    /// A cycle gives up this long past the motion's duration, s (the DMP's phase takes about
    /// 1.4 τ_s to bring the arm within a millimetre).
    #[arg(long, default_value_t = 5.0)]
    pub timeout_s: f64,
    /// After arrival, keep watching the end frame this long, s.
    #[arg(long, default_value_t = 1.0)]
    pub hold_s: f64,
    /// Report folder: logs, the daemon's state files, latency .hgrm files and plot,
    /// telemetry.csv, cycles.json, summary.json, index.html
    /// (default: ./lfd-soak-<unix seconds>).
    #[arg(long, value_name = "DIR")]
    pub report_dir: Option<PathBuf>,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// One move of the soak.
#[derive(Debug, Clone)]
struct Cycle {
    index: usize,
    kind: CycleKind,
    goal_m: [f64; 3],
    /// `None` if accepted, else the client's reason or the error.
    refused: Option<String>,
    arrived: bool,
    /// End-frame distance to the goal when the cycle ended (arrival or timeout).
    final_error_m: f64,
    /// The smallest distance seen during the cycle.
    min_error_m: f64,
    /// The distance at the first arm state after the motion ended (daemon back to holding).
    error_at_motion_end_m: Option<f64>,
    /// The largest distance in the `--hold-s` window after arrival.
    max_error_after_arrival_m: Option<f64>,
    /// Times the motion's tracking fell back to holding and resumed (e.g. a late setpoint).
    tracking_interruptions: u32,
    /// The fault, if the cycle ended with the daemon in SafeStop.
    safe_stop: Option<String>,
    duration_s: f64,
    start_tick: u64,
    end_tick: u64,
    deadline_misses: u64,
    faults: u64,
    /// Filled from the telemetry after the run (None: no telemetry row while tracking).
    max_tracking_error_rad: Option<f64>,
}

impl Cycle {
    fn json(&self) -> serde_json::Value {
        serde_json::json!({
            "index": self.index,
            "kind": self.kind.as_str(),
            "goal_m": self.goal_m,
            "refused": self.refused,
            "arrived": self.arrived,
            "final_error_m": self.final_error_m,
            "min_error_m": self.min_error_m,
            "error_at_motion_end_m": self.error_at_motion_end_m,
            "max_error_after_arrival_m": self.max_error_after_arrival_m,
            "tracking_interruptions": self.tracking_interruptions,
            "safe_stop": self.safe_stop,
            "duration_s": self.duration_s,
            "start_tick": self.start_tick,
            "end_tick": self.end_tick,
            "deadline_misses": self.deadline_misses,
            "faults": self.faults,
            "max_tracking_error_rad": self.max_tracking_error_rad,
        })
    }
}

/// The telemetry rows the soak needs: tick, whether tracking, and max |e1| over the `joints`.
fn read_tracking_errors(path: &Path, joints: usize) -> anyhow::Result<Vec<(u64, bool, f64)>> {
    let t = crate::telemetry::read_joint_trace(path, joints)?;
    Ok((0..t.tick.len())
        .map(|k| {
            let e1 = t.e1[k].iter().fold(0.0, |m: f64, v| m.max(v.abs()));
            (t.tick[k], t.tracking[k], e1)
        })
        .collect())
}

/// Runs `lfdctl soak`; returns whether every accepted cycle arrived with no fault, no deadline
/// miss and every process exiting cleanly.
pub fn run(args: &SoakArgs, flags: &ConfigArgs, config: &Config) -> anyhow::Result<bool> {
    if !(args.minutes.is_finite() && args.minutes > 0.0) {
        bail!("--minutes {}: expected a positive number", args.minutes);
    }
    if !(args.hold_s.is_finite() && args.hold_s >= 0.0) {
        bail!("--hold-s {}: expected a non-negative number", args.hold_s);
    }
    let arm = Arm::load(config)?;
    let bin_dir = lfd_stack::current_exe_dir()?;
    let report = crate::demo::create_report_dir(args.report_dir.as_ref(), "lfd-soak")?;
    let prefix = lfd_ipc::unique_prefix("soak");
    let state_base = report.join("state");
    // The daemon appends the prefix to its base: the configured one, else $STATE_DIRECTORY.
    let state_dir_base = config
        .daemon
        .state_dir
        .clone()
        .unwrap_or_else(|| state_base.clone());

    // The client streams a model learned here, so the soak does not depend on a file.
    let demos = crate::learn::load_demos(None, &config.client)?;
    let learning = learn(&demos, &LearnOptions::default()).context("learning the default model")?;
    let model_path = report.join("model.toml");
    learning.model.save(&model_path)?;

    let model_arg = model_path.to_str().context("model path")?.to_owned();
    let mut stack = Stack::new(StackOptions {
        prefix: prefix.clone(),
        bin_dir,
        log_dir: report.clone(),
        config: flags.config.clone(),
        state_base: state_dir_base,
        state_directory_env: Some(state_base),
    })?;
    let state_dir = stack.state_dir();
    crate::demo::spawn_pick_and_place(&mut stack, &model_arg, flags.robot.as_deref())?;

    let conn = Connection::open(&prefix, "soak")?;
    let status_sub = lfd_ipc::open_subscriber::<IpcService, DaemonStatus>(&conn.node, &conn.names)?;
    let arm_sub = lfd_ipc::open_subscriber::<IpcService, ArmState>(&conn.node, &conn.names)?;
    let mut arm_state: Option<ArmState> = None;
    let holding = try_wait_for::<_, anyhow::Error>(Duration::from_secs(20), POLL, || {
        if let Some((name, s)) = stack.first_exited() {
            bail!(
                "{name} exited early ({s}); see {}",
                stack.log_path(&name).display()
            );
        }
        Ok(status_sub
            .receive_latest()?
            .filter(|s| s.state() == Ok(DaemonState::Holding)))
    })?;
    let Some(holding) = holding else {
        bail!(
            "lfdd did not reach holding within 20 s; see {}",
            stack.log_path("lfdd").display()
        );
    };
    let mut status: Option<DaemonStatus> = Some(holding);
    let tau_s = args
        .tau_s
        .or(config.client.tau_s)
        .unwrap_or_else(|| learning.model.default_tau_s());
    let tolerance_m = config.client.arrival_tolerance_m;
    let hold = Duration::from_secs_f64(args.hold_s);
    let cycle_timeout = Duration::from_secs_f64(tau_s + args.timeout_s);
    let soak_end = Instant::now() + Duration::from_secs_f64(args.minutes * 60.0);
    let soak_t0 = Instant::now();
    let mut cycles: Vec<Cycle> = Vec::new();
    let mut resets = 0u64;
    let mut fault_reasons: Vec<String> = Vec::new();
    let mut process_lost: Option<String> = None;
    let mut unrecovered: Option<String> = None;
    for (index, (kind, goal_m)) in
        GoalSequence::new(args.seed, config.client.demonstrations).enumerate()
    {
        if Instant::now() >= soak_end || args.max_cycles.is_some_and(|m| index >= m) {
            break;
        }
        // A daemon in SafeStop is a finding; reset it so the soak goes on.
        if let Some(s) = status_sub.receive_latest()? {
            status = Some(s);
        }
        if let Some(s) = status.filter(|s| s.state() == Ok(DaemonState::SafeStop)) {
            let reason = s.fault().map_or("unknown", |f| f.as_str()).to_owned();
            if cycles.last().is_none_or(|c| c.safe_stop.is_none()) {
                fault_reasons.push(format!("between cycles, before {index}: {reason}"));
            }
            // `reset` is refused while the fault's cause persists (the arm still moving, a
            // torque still saturated): retry for a while, then end the soak with the finding.
            let mut last_answer = String::new();
            let back = try_wait_for::<_, anyhow::Error>(Duration::from_secs(10), POLL, || {
                let r = conn.control(ControlCommand::Reset)?;
                last_answer = ControlReplyReason::try_from(r.reason)
                    .map_or("unknown", |r| r.as_str())
                    .to_owned();
                std::thread::sleep(Duration::from_millis(400));
                Ok(status_sub
                    .receive_latest()?
                    .filter(|s| s.state() == Ok(DaemonState::Holding)))
            })?;
            resets += 1;
            match back {
                Some(s) => status = Some(s),
                None => {
                    unrecovered = Some(format!(
                        "SafeStop ({reason}) before cycle {index}: reset answered {last_answer} for 10 s"
                    ));
                    break;
                }
            }
        }
        let before = status.context("no daemon status")?;
        if let Some(a) = arm_sub.receive_latest()? {
            arm_state = Some(a);
        }
        let start_tick = arm_state.map_or(0, |a| a.tick);
        let mut cycle = Cycle {
            index,
            kind,
            goal_m,
            refused: None,
            arrived: false,
            final_error_m: f64::NAN,
            min_error_m: f64::INFINITY,
            error_at_motion_end_m: None,
            max_error_after_arrival_m: None,
            tracking_interruptions: 0,
            safe_stop: None,
            duration_s: 0.0,
            start_tick,
            end_tick: start_tick,
            deadline_misses: 0,
            faults: 0,
            max_tracking_error_rad: None,
        };
        // The client answers not-ready (or not at all) while it starts and right after a
        // reset: retry those for a while; any other refusal is the cycle's result.
        let patience = Duration::from_secs(if index == 0 { 20 } else { 5 });
        let mut last_refusal = String::new();
        let answer = try_wait_for::<_, anyhow::Error>(patience, POLL, || {
            match crate::goal::send_goal(&conn, goal_m, args.tau_s, false) {
                Ok(r) if r.accepted == 1 => Ok(Some(None)),
                Ok(r) if r.reason() == Ok(GoalReplyReason::NotReady) => {
                    last_refusal = "not-ready".to_owned();
                    Ok(None)
                }
                Ok(r) => Ok(Some(Some(
                    r.reason()
                        .map_or("unknown reason", |r| r.as_str())
                        .to_owned(),
                ))),
                Err(e) => {
                    last_refusal = format!("{e:#}");
                    Ok(None)
                }
            }
        })?;
        cycle.refused = answer.unwrap_or(Some(last_refusal));
        let t0 = Instant::now();
        let goal = Vector3::from(goal_m);
        let mut arrived_at: Option<Instant> = None;
        let mut seen_tracking = false;
        let mut last_state = None;
        while cycle.refused.is_none()
            && arrived_at.map_or(t0.elapsed() < cycle_timeout, |t| t.elapsed() < hold)
        {
            if let Some(a) = arm_sub.receive_latest()? {
                arm_state = Some(a);
            }
            if let Some(s) = status_sub.receive_latest()? {
                status = Some(s);
            }
            if let Some((name, s)) = stack.first_exited() {
                process_lost = Some(format!("{name} exited during cycle {index} ({s})"));
            }
            if let Some(s) = status.filter(|s| s.state() == Ok(DaemonState::SafeStop)) {
                let reason = s.fault().map_or("unknown", |f| f.as_str());
                fault_reasons.push(format!("cycle {index}: {reason}"));
                cycle.safe_stop = Some(reason.to_owned());
                break;
            }
            if process_lost.is_some() {
                break;
            }
            if let Some(a) = arm_state {
                arm.check_peer("lfdd's arm state", a.joint_count, a.arm_names_hash)?;
                let err = (arm.position_m(&a.q_rad) - goal).norm();
                cycle.final_error_m = err;
                cycle.min_error_m = cycle.min_error_m.min(err);
                cycle.end_tick = a.tick;
                let state = DaemonState::try_from(a.daemon_state).ok();
                match state {
                    Some(DaemonState::Tracking) => {
                        if seen_tracking && last_state == Some(DaemonState::Holding) {
                            cycle.tracking_interruptions += 1;
                        }
                        seen_tracking = true;
                    }
                    Some(DaemonState::Holding) if seen_tracking => {
                        cycle.error_at_motion_end_m.get_or_insert(err);
                    }
                    _ => {}
                }
                last_state = state;
                if arrived_at.is_some() {
                    let m = cycle.max_error_after_arrival_m.get_or_insert(err);
                    *m = m.max(err);
                } else if err <= tolerance_m {
                    cycle.arrived = true;
                    arrived_at = Some(Instant::now());
                }
            }
            std::thread::sleep(Duration::from_millis(2));
        }
        cycle.duration_s = t0.elapsed().as_secs_f64();
        if let Some(after) = status {
            cycle.deadline_misses = after.deadline_misses.saturating_sub(before.deadline_misses);
            cycle.faults = after.faults.saturating_sub(before.faults);
        }
        if !args.json {
            let outcome = match (&cycle.refused, cycle.arrived) {
                (Some(r), _) => format!("refused: {r}"),
                (None, true) => "arrived".to_owned(),
                (None, false) => "NOT arrived".to_owned(),
            };
            println!(
                "[soak {:6.1} s] cycle {:4} {:5} goal ({:.3}, {:.3}, {:.3}) {outcome}: final error {:.3} mm (at motion end {}, min {:.3}, max after arrival {}) in {:.2} s, misses {}, faults {}, interruptions {}",
                soak_t0.elapsed().as_secs_f64(),
                index,
                kind.as_str(),
                goal_m[0],
                goal_m[1],
                goal_m[2],
                cycle.final_error_m * 1000.0,
                cycle
                    .error_at_motion_end_m
                    .map_or("-".to_owned(), |e| format!("{:.3}", e * 1000.0)),
                cycle.min_error_m * 1000.0,
                cycle
                    .max_error_after_arrival_m
                    .map_or("-".to_owned(), |e| format!("{:.3}", e * 1000.0)),
                cycle.duration_s,
                cycle.deadline_misses,
                cycle.faults,
                cycle.tracking_interruptions,
            );
        }
        cycles.push(cycle);
        if process_lost.is_some() {
            break;
        }
    }
    let final_status = status_sub.receive_latest()?.or(status);
    if let Some(s) = final_status.filter(|s| s.state() == Ok(DaemonState::SafeStop)) {
        fault_reasons.push(format!(
            "at the end: {}",
            s.fault().map_or("unknown", |f| f.as_str())
        ));
    }

    // Stop everything gracefully; lfdd writes stats.json and flushes telemetry on SIGTERM.
    let client_exit = stopped_cleanly(stack.stop("lfd-client", Duration::from_secs(5)));
    let daemon_exit = stopped_cleanly(stack.stop("lfdd", Duration::from_secs(10)));
    let plant_exit = stopped_cleanly(stack.stop("lfd-plant", Duration::from_secs(5)));
    let healthy = process_lost.is_none() && client_exit && daemon_exit && plant_exit;

    // Tracking errors per cycle: telemetry rows while tracking within the cycle's ticks.
    let telemetry_path = state_dir.join("telemetry.csv");
    let telemetry = if telemetry_path.exists() {
        read_tracking_errors(&telemetry_path, arm.joint_count())?
    } else {
        Vec::new()
    };
    for c in &mut cycles {
        c.max_tracking_error_rad = telemetry
            .iter()
            .filter(|(tick, tracking, _)| *tracking && *tick >= c.start_tick && *tick <= c.end_tick)
            .map(|r| r.2)
            .reduce(f64::max);
    }
    let stats: serde_json::Value = serde_json::from_slice(
        &std::fs::read(state_dir.join("stats.json")).context("the daemon's stats.json")?,
    )?;
    let accepted: Vec<&Cycle> = cycles.iter().filter(|c| c.refused.is_none()).collect();
    let arrivals = accepted.iter().filter(|c| c.arrived).count();
    let max_final_error_m = accepted.iter().map(|c| c.final_error_m).fold(0.0, f64::max);
    let max_tracking_error_in_cycles_rad = accepted
        .iter()
        .filter_map(|c| c.max_tracking_error_rad)
        .fold(0.0, f64::max);
    let max_error_after_arrival_m = accepted
        .iter()
        .filter_map(|c| c.max_error_after_arrival_m)
        .fold(0.0, f64::max);
    let tracking_interruptions: u32 = accepted.iter().map(|c| c.tracking_interruptions).sum();
    let max_error_at_motion_end_m = accepted
        .iter()
        .filter_map(|c| c.error_at_motion_end_m)
        .fold(0.0, f64::max);
    let max_tracking_error_rad = telemetry
        .iter()
        .filter(|r| r.1)
        .map(|r| r.2)
        .fold(0.0, f64::max);
    let faults = final_status.map_or(0, |s| s.faults);
    let summary = serde_json::json!({
        "seed": args.seed,
        "minutes": soak_t0.elapsed().as_secs_f64() / 60.0,
        "tau_s": tau_s,
        "cycles": cycles.len(),
        "accepted": accepted.len(),
        "refused": cycles.len() - accepted.len(),
        "arrivals": arrivals,
        "arrival_tolerance_m": tolerance_m,
        "max_final_error_m": max_final_error_m,
        "max_error_at_motion_end_m": max_error_at_motion_end_m,
        "hold_s": args.hold_s,
        "max_error_after_arrival_m": max_error_after_arrival_m,
        "tracking_interruptions": tracking_interruptions,
        "max_tracking_error_rad": max_tracking_error_rad,
        "max_tracking_error_in_cycles_rad": max_tracking_error_in_cycles_rad,
        "telemetry_every_ticks": config.daemon.telemetry_every_ticks,
        "ticks": stats["ticks"],
        "deadline_misses": stats["deadline_misses"],
        "overruns": stats["overruns"],
        "plant_late": stats["plant_late"],
        "setpoints_rejected": stats["setpoints_rejected"],
        "faults": faults,
        "fault_reasons": fault_reasons,
        "resets": resets,
        "wake_error_p99_ns": stats["histograms"]["wake_error_ns"]["p99"],
        "wake_error_max_ns": stats["histograms"]["wake_error_ns"]["max"],
        "compute_p99_ns": stats["histograms"]["compute_ns"]["p99"],
        "plant_rtt_p99_ns": stats["histograms"]["plant_rtt_ns"]["p99"],
        "process_lost": process_lost,
        "unrecovered_fault": unrecovered,
        "processes_exited_cleanly": healthy,
        "report_dir": report.display().to_string(),
    });
    std::fs::write(
        report.join("summary.json"),
        serde_json::to_vec_pretty(&summary)?,
    )?;
    std::fs::write(
        report.join("cycles.json"),
        serde_json::to_vec_pretty(&cycles.iter().map(Cycle::json).collect::<Vec<_>>())?,
    )?;
    // The page shows the latency percentiles and plot from the report folder itself.
    crate::daemon_cmds::copy_hgrm(&state_dir, &report)?;
    crate::daemon_cmds::plot_hgrm_dir(
        &state_dir,
        &report.join("latency.svg"),
        "lfdd latency (soak)",
    )?;
    if telemetry_path.exists() {
        std::fs::copy(&telemetry_path, report.join("telemetry.csv"))?;
    }
    let index = crate::report_html::write_index(&report, "lfdctl soak", &summary)?;
    if args.json {
        println!("{summary}");
    } else {
        println!(
            "{} cycles ({} refused), {} arrived within {:.1} mm; max error in the {} s after arrival {:.3} mm; max final error {:.3} mm; max tracking error {:.4} rad; tracking interruptions {tracking_interruptions}; deadline misses {}; faults {faults}; wake-up p99 {} ns",
            cycles.len(),
            cycles.len() - accepted.len(),
            arrivals,
            tolerance_m * 1000.0,
            args.hold_s,
            max_error_after_arrival_m * 1000.0,
            max_final_error_m * 1000.0,
            max_tracking_error_rad,
            stats["deadline_misses"],
            stats["histograms"]["wake_error_ns"]["p99"],
        );
        println!("report: {}", index.display());
    }
    let misses = stats["deadline_misses"].as_u64().unwrap_or(u64::MAX);
    Ok(
        healthy
            && unrecovered.is_none()
            && arrivals == accepted.len()
            && faults == 0
            && misses == 0,
    )
}
