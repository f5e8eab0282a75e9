//! `lfdctl demo`: the paper's pick-and-place (section IV-B) end to end across three processes.
//!
//! Learns the default model — position and orientation — from the shipped demonstrations with the
//! gripper's orientation (a wrist turn during the carry; placed for the robot), starts
//! `lfd-plant`, `lfdd` and `lfd-client` on a unique prefix — all three on the same
//! configuration and `--robot` — places a spherical obstacle on the straight path (over the
//! same request path `lfdctl obstacle` uses), sends the goal at the start and moves it halfway
//! through the motion as `lfdctl goal` does (Fig. 10), waits for arrival, stops every process
//! with SIGTERM, and writes a report folder: Fig. 9, 10 and 11-style plots, the orientation
//! and the path around the obstacle, the daemon's `.hgrm` latency files and telemetry, the
//! run recorded for Foxglove (`demo.mcap` by `lfd-foxglove record`, its layout beside it),
//! `summary.json`, and `index.html` showing it all (`report_html`). The goals default to the
//! robot's `[demo]` ones.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use lfd_config::Config;
use lfd_ipc::{
    ArmState, DaemonState, DaemonStatus, GoalReplyReason, IpcService, JointArray, MotionRequestKind,
};
use lfd_motion::learning::{LearnOptions, learn};
use lfd_stack::{JointTrace, Stack, StackOptions, Stopped, try_wait_for};
use nalgebra::{UnitQuaternion, Vector3};

use crate::ConfigArgs;
use crate::arm::{Arm, UsageError, parse_n};
use crate::svg::{Figure, Panel};
use lfd_gateway::local::Connection;

/// `lfdctl demo`.
#[derive(clap::Args, Debug)]
pub struct DemoArgs {
    /// Goal sent at the start (the canister's new place), m in the URDF root frame: X,Y,Z
    /// (default: the robot's `[demo] goal_m`).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = parse_n::<3>)]
    pub goal: Option<[f64; 3]>,
    /// Goal the motion is moved to halfway through, X,Y,Z (default: `[demo] goal2_m`).
    #[arg(long, value_name = "X,Y,Z", allow_hyphen_values = true, value_parser = parse_n::<3>)]
    pub goal2: Option<[f64; 3]>,
    /// Spherical obstacle X,Y,Z,R (m) placed before the motion (default: halfway along the
    /// straight line from the end frame to the first goal, radius 5 cm, smaller where the start
    /// or a goal would be within 2 cm of it).
    #[arg(long, value_name = "X,Y,Z,R", allow_hyphen_values = true, value_parser = parse_n::<4>,
          conflicts_with = "no_obstacle")]
    pub obstacle: Option<[f64; 4]>,
    /// Run without an obstacle.
    #[arg(long)]
    pub no_obstacle: bool,
    /// Motion duration τ_s (default: `client.tau_s` if set, else the demonstrations' mean
    /// duration, as the client runs the learned model).
    #[arg(long, value_name = "S")]
    pub tau_s: Option<f64>,
    /// Report folder (default: ./lfd-demo-<unix seconds>).
    #[arg(long, value_name = "DIR")]
    pub report_dir: Option<PathBuf>,
    /// Give up waiting for arrival after this long past the motion's duration, s.
    #[arg(long, default_value_t = 10.0)]
    pub timeout_s: f64,
    /// Print the summary as JSON.
    #[arg(long)]
    pub json: bool,
}

/// How often the demo and the soak poll while they wait for a state.
pub(crate) const POLL: Duration = Duration::from_millis(10);

/// Starts `name` in `stack` (`--config`, `--prefix` and `args`); a binary missing next to
/// lfdctl is reported with how to build it. Shared with `lfdctl soak`.
pub(crate) fn spawn(stack: &mut Stack, name: &str, args: &[&str]) -> anyhow::Result<()> {
    match stack.spawn(name, args) {
        Ok(_) => Ok(()),
        Err(lfd_stack::Error::MissingBinary { path, .. }) => bail!(
            "{} not found next to lfdctl; build everything with `cargo build --release --workspace --bins`",
            path.display()
        ),
        Err(e) => Err(e.into()),
    }
}

/// Starts the pick-and-place stack in dependency order: plant, daemon, client on `model`,
/// each given `--robot robot` if set (they all load the stack's configuration, so the same
/// robot flag makes them run the same arm).
pub(crate) fn spawn_pick_and_place(
    stack: &mut Stack,
    model: &str,
    robot: Option<&str>,
) -> anyhow::Result<()> {
    stack.set_robot(robot);
    spawn(stack, "lfd-plant", &[])?;
    spawn(stack, "lfdd", &[])?;
    spawn(stack, "lfd-client", &["--model", model])
}

/// The demo's two goals: the flags, else the robot's `[demo]` goals.
fn goals(args: &DemoArgs, config: &Config) -> anyhow::Result<([f64; 3], [f64; 3])> {
    let robot = config
        .robot
        .preset
        .as_deref()
        .unwrap_or("the configured robot");
    let pick = |flag: Option<[f64; 3]>, key: Option<[f64; 3]>, name: &str, toml: &str| {
        flag.or(key).ok_or_else(|| {
            anyhow::Error::new(UsageError(format!(
                "no {name}: give --{name} X,Y,Z, or set [demo] {toml} in the configuration \
                 ({}: {robot} has none)",
                config.source
            )))
        })
    };
    Ok((
        pick(args.goal, config.demo.goal_m, "goal", "goal_m")?,
        pick(args.goal2, config.demo.goal2_m, "goal2", "goal2_m")?,
    ))
}

/// Whether a stop left the process exited by itself with status 0.
pub(crate) fn stopped_cleanly(r: lfd_stack::Result<Stopped>) -> bool {
    r.is_ok_and(|s| s.clean())
}

/// `dir`, or `./<stem>-<unix seconds>` without it: created, returned absolute.
pub(crate) fn create_report_dir(dir: Option<&PathBuf>, stem: &str) -> anyhow::Result<PathBuf> {
    let report = match dir {
        Some(d) => d.clone(),
        None => PathBuf::from(format!(
            "{stem}-{}",
            std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs())
        )),
    };
    std::fs::create_dir_all(&report).with_context(|| format!("creating {}", report.display()))?;
    Ok(report.canonicalize()?)
}

/// Runs `lfdctl demo` on the robot of `config` (loaded from `flags`); returns whether the goal
/// was reached with every process healthy.
pub fn run(args: &DemoArgs, flags: &ConfigArgs, config: &Config) -> anyhow::Result<bool> {
    let (goal, goal2_m) = goals(args, config)?;
    let config_path = flags.config.as_deref();
    let arm = Arm::load(config)?;
    let bin_dir = lfd_stack::current_exe_dir()?;
    let report = create_report_dir(args.report_dir.as_ref(), "lfd-demo")?;
    let prefix = lfd_ipc::unique_prefix("demo");
    let state_base = report.join("state");

    // 1. Learn the default model from the shipped demonstrations with orientation (Fig. 9).
    let mut client = config.client.clone();
    client.demonstrations.oriented = true;
    let demos = crate::learn::load_demos(None, &client)?;
    let learning = learn(&demos, &LearnOptions::default()).context("learning the default model")?;
    let model_path = report.join("model.toml");
    learning.model.save(&model_path)?;
    crate::learn::plot(&[&learning], &report.join("fig9_reproduction.svg"))?;
    let mse = learning.mse()?;
    if !args.json {
        println!(
            "learned {} from {} demonstrations: MSE x {:.3e}, y {:.3e}, z {:.3e}",
            learning.model.method,
            demos.len(),
            mse[0],
            mse[1],
            mse[2]
        );
    }

    // 2. The stack: a config of the user's (or the embedded defaults) with telemetry every
    // tick, so the report sees each setpoint.
    let stack_config = report.join("lfd.toml");
    let base = match config_path {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            with_telemetry_every_tick(&text).with_context(|| p.display().to_string())?
        }
        None => with_telemetry_every_tick("")?,
    };
    std::fs::write(&stack_config, base)?;
    let model_arg = model_path.to_str().context("model path")?.to_owned();
    let mut stack = Stack::new(StackOptions {
        prefix: prefix.clone(),
        bin_dir,
        log_dir: report.clone(),
        config: Some(stack_config),
        state_base: state_base.clone(),
        state_directory_env: Some(state_base),
    })?;
    let state_dir = stack.state_dir();
    spawn_pick_and_place(&mut stack, &model_arg, flags.robot.as_deref())?;

    let conn = Connection::open(&prefix, "demo")?;
    let status_sub = lfd_ipc::open_subscriber::<IpcService, DaemonStatus>(&conn.node, &conn.names)?;
    let arm_sub = lfd_ipc::open_subscriber::<IpcService, ArmState>(&conn.node, &conn.names)?;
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
    if holding.is_none() {
        bail!(
            "lfdd did not reach holding within 20 s; see {}",
            stack.log_path("lfdd").display()
        );
    }
    // The recorder, once lfdd runs (it records the arm lfdd reports); the motion starts only
    // when it is receiving, so the recording holds the whole run.
    let recording = report.join("demo.mcap");
    let recording_arg = recording.to_str().context("recording path")?.to_owned();
    spawn(
        &mut stack,
        "lfd-foxglove",
        &["record", "--out", &recording_arg],
    )?;
    let recorder_up = try_wait_for::<_, anyhow::Error>(Duration::from_secs(20), POLL, || {
        if let Some((name, s)) = stack.first_exited() {
            bail!(
                "{name} exited early ({s}); see {}",
                stack.log_path(&name).display()
            );
        }
        Ok(stack
            .log("lfd-foxglove")?
            .contains("lfd-foxglove: recording")
            .then_some(()))
    })?;
    if recorder_up.is_none() {
        bail!(
            "lfd-foxglove did not start recording within 20 s; see {}",
            stack.log_path("lfd-foxglove").display()
        );
    }

    // 3. The obstacle, then the goal at the start, moved halfway (Fig. 10).
    let start_m = try_wait_for::<_, anyhow::Error>(Duration::from_secs(5), POLL, || {
        Ok(arm_sub.receive_latest()?.map(|a| arm.position_m(&a.q_rad)))
    })?
    .context("no arm state from lfdd")?;
    let obstacle = match (args.no_obstacle, args.obstacle) {
        (true, _) => None,
        (false, Some(o)) => Some(o),
        (false, None) => default_obstacle(start_m, goal.into(), goal2_m.into()),
    };
    if let Some([x, y, z, r]) = obstacle {
        let request =
            crate::goal::obstacle_request(MotionRequestKind::ObstacleAdd, 1, [x, y, z], r);
        let placed = try_wait_for::<_, anyhow::Error>(Duration::from_secs(20), POLL, || {
            match crate::goal::send(&conn, &request) {
                Ok(r) if r.accepted == 1 => Ok(Some(())),
                Ok(r) if r.reason() == Ok(GoalReplyReason::NotReady) => Ok(None),
                Ok(r) => bail!(
                    "the obstacle {x},{y},{z},{r:?} was refused: {:?}",
                    r.reason()
                ),
                Err(_) => Ok(None), // the client is still starting
            }
        })?;
        if placed.is_none() {
            bail!(
                "lfd-client did not take the obstacle; see {}",
                stack.log_path("lfd-client").display()
            );
        }
    }
    // The client runs the model it is given at its demonstrated duration unless told otherwise.
    let tau_s = args
        .tau_s
        .or(config.client.tau_s)
        .unwrap_or_else(|| learning.model.default_tau_s());
    let accepted = try_wait_for::<_, anyhow::Error>(Duration::from_secs(20), POLL, || {
        match crate::goal::send_goal(&conn, goal, args.tau_s, false) {
            Ok(r) if r.accepted == 1 => Ok(Some(())),
            Ok(r) => bail!("the first goal was refused: {:?}", r.reason()),
            Err(_) => Ok(None), // the client is still starting
        }
    })?;
    if accepted.is_none() {
        bail!(
            "lfd-client did not take the goal; see {}",
            stack.log_path("lfd-client").display()
        );
    }
    let t0 = Instant::now();
    let mut arm_log: Vec<(f64, JointArray, u64)> = Vec::new();
    let mut retarget_tick = None;
    let goal2 = Vector3::from(goal2_m);
    let mut last_progress = Instant::now();
    let mut reached = false;
    let deadline = Duration::from_secs_f64(tau_s + args.timeout_s);
    let mut settled_since: Option<Instant> = None;
    // A fault the daemon recovers from by itself (plant-lost) aborts the client's motion; an
    // operator would send the goal again, and so does the demo (each counted in the summary).
    let mut saw_safe_stop = false;
    let mut goals_resent = 0u32;
    let mut deadline = deadline;
    while t0.elapsed() < deadline {
        while let Some(a) = arm_sub.receive()? {
            arm.check_peer("lfdd's arm state", a.joint_count, a.arm_names_hash)?;
            arm_log.push((t0.elapsed().as_secs_f64(), a.q_rad, a.tick));
        }
        if let Some(st) = status_sub.receive_latest()? {
            match st.state() {
                Ok(DaemonState::SafeStop) => saw_safe_stop = true,
                Ok(DaemonState::Holding) if saw_safe_stop && retarget_tick.is_some() => {
                    saw_safe_stop = false;
                    if goals_resent < 3
                        && crate::goal::send_goal(&conn, goal2_m, args.tau_s, false)
                            .is_ok_and(|r| r.accepted == 1)
                    {
                        goals_resent += 1;
                        deadline = t0.elapsed() + Duration::from_secs_f64(tau_s + args.timeout_s);
                    }
                }
                _ => {}
            }
        }
        if retarget_tick.is_none() && t0.elapsed().as_secs_f64() >= 0.5 * tau_s {
            let r = crate::goal::send_goal(&conn, goal2_m, None, true)?;
            if r.accepted != 1 {
                bail!("the halfway goal was refused: {:?}", r.reason());
            }
            retarget_tick = Some(arm_log.last().map_or(0, |a| a.2));
        }
        if let Some((name, s)) = stack.first_exited() {
            bail!("{name} exited during the motion ({s})");
        }
        if let Some((_, q, _)) = arm_log.last() {
            let err = (arm.position_m(q) - goal2).norm();
            if retarget_tick.is_some() && err <= config.client.arrival_tolerance_m {
                let since = *settled_since.get_or_insert_with(Instant::now);
                if since.elapsed() >= Duration::from_millis(300) {
                    reached = true;
                    break;
                }
            } else {
                settled_since = None;
            }
            if !args.json && last_progress.elapsed() >= Duration::from_millis(200) {
                last_progress = Instant::now();
                eprint!(
                    "\r[demo] t {:5.2} s  distance to goal {:7.2} mm   ",
                    t0.elapsed().as_secs_f64(),
                    err * 1000.0
                );
            }
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    if !args.json {
        eprintln!();
    }

    // 4. Stop everything gracefully; lfdd writes its final statistics on SIGTERM.
    let client_exit = stopped_cleanly(stack.stop("lfd-client", Duration::from_secs(5)));
    let daemon_exit = stopped_cleanly(stack.stop("lfdd", Duration::from_secs(10)));
    let plant_exit = stopped_cleanly(stack.stop("lfd-plant", Duration::from_secs(5)));
    // Last: it finalizes the file with every tick lfdd published.
    let recorder_exit = stopped_cleanly(stack.stop("lfd-foxglove", Duration::from_secs(10)));
    let healthy = client_exit && daemon_exit && plant_exit && recorder_exit;

    // 5. The report.
    let final_q = arm_log.last().map_or([0.0; lfd_ipc::MAX_JOINTS], |a| a.1);
    let final_error_m = (arm.position_m(&final_q) - goal2).norm();
    // No orientation was commanded: the motion ends at the learned goal orientation.
    let goal_orientation = match &learning.model.orientation {
        Some(o) => o.goal()?,
        None => {
            let [r, p, y] = config.client.orientation_rpy_rad;
            UnitQuaternion::from_euler_angles(r, p, y)
        }
    };
    let final_orientation_error_rad = arm.pose(&final_q).rotation.angle_to(&goal_orientation);
    let min_obstacle_clearance_m = obstacle.map(|[x, y, z, r]| {
        let c = Vector3::new(x, y, z);
        arm_log
            .iter()
            .map(|(_, q, _)| (arm.position_m(q) - c).norm() - r)
            .fold(f64::INFINITY, f64::min)
    });
    let telemetry = crate::telemetry::joint_trace(&stack.read_telemetry()?, arm.joint_count())?;
    let mut max_err: f64 = 0.0;
    let mut max_step: f64 = 0.0;
    let mut step_at_change: f64 = 0.0;
    for k in 1..telemetry.t_s.len() {
        if telemetry.tracking[k] {
            max_err = max_err.max(telemetry.e1[k].iter().fold(0.0, |m, v| m.max(v.abs())));
        }
        if telemetry.tracking[k]
            && telemetry.tracking[k - 1]
            && telemetry.tick[k] == telemetry.tick[k - 1] + 1
        {
            let step = (0..arm.joint_count())
                .map(|j| (telemetry.q_d[k][j] - telemetry.q_d[k - 1][j]).abs())
                .fold(0.0, f64::max);
            // The window around the goal change vs. every other tick of the motion.
            let near_change = retarget_tick
                .is_some_and(|rt| telemetry.tick[k] + 5 >= rt && telemetry.tick[k] <= rt + 50);
            if near_change {
                step_at_change = step_at_change.max(step);
            } else {
                max_step = max_step.max(step);
            }
        }
    }
    let stats: serde_json::Value = serde_json::from_slice(
        &std::fs::read(state_dir.join("stats.json")).context("the daemon's stats.json")?,
    )?;
    plot_generalization(
        &report.join("fig10_generalization.svg"),
        &arm_log,
        &arm,
        [goal, goal2_m],
        tau_s,
    )?;
    plot_orientation(
        &report.join("orientation.svg"),
        &arm_log,
        &arm,
        &goal_orientation,
    )?;
    plot_path(
        &report.join("path_obstacle.svg"),
        &arm_log,
        &arm,
        [goal, goal2_m],
        obstacle,
    )?;
    plot_tracking(
        &report.join("fig11_joint_tracking.svg"),
        &telemetry,
        &arm.joint_names,
    )?;
    crate::daemon_cmds::plot_hgrm_dir(
        &state_dir,
        &report.join("latency.svg"),
        "lfdd latency (demo)",
    )?;
    crate::daemon_cmds::copy_hgrm(&state_dir, &report)?;
    std::fs::copy(
        state_dir.join("telemetry.csv"),
        report.join("telemetry.csv"),
    )?;
    // The run's inputs, replayed through the loop core at once: the report says whether
    // this very run is reproducible (`lfdctl replay <report_dir>` repeats it any time).
    let replay_log = state_dir.join(lfd_loop::replay::LOG_FILE_NAME);
    let replay = if replay_log.is_file() {
        std::fs::copy(&replay_log, report.join(lfd_loop::replay::LOG_FILE_NAME))?;
        let r = crate::replay::replay_file(&replay_log)?;
        serde_json::json!({
            "ticks": r.ticks,
            "mismatches": r.mismatches,
            "first_mismatch_tick": r.first_mismatch.map(|m| m.tick),
        })
    } else {
        serde_json::Value::Null
    };
    let summary = serde_json::json!({
        "robot": config.robot.preset,
        "joint_count": arm.joint_count(),
        "goal_m": goal,
        "goal2_m": goal2_m,
        "goal_reached": reached,
        "final_error_m": final_error_m,
        "final_orientation_error_rad": final_orientation_error_rad,
        "orientation_learned": learning.model.orientation.is_some(),
        "obstacle": obstacle.map(|[x, y, z, r]| serde_json::json!({
            "centre_m": [x, y, z],
            "radius_m": r,
        })),
        "min_obstacle_clearance_m": min_obstacle_clearance_m,
        "max_tracking_error_rad": max_err,
        "max_setpoint_step_elsewhere_rad": max_step,
        "setpoint_step_at_goal_change_rad": step_at_change,
        "ticks": stats["ticks"],
        "deadline_misses": stats["deadline_misses"],
        "setpoint_underruns": stats["setpoint_underruns"],
        "wake_error_p99_ns": stats["histograms"]["wake_error_ns"]["p99"],
        "plant_rtt_p99_ns": stats["histograms"]["plant_rtt_ns"]["p99"],
        "compute_p99_ns": stats["histograms"]["compute_ns"]["p99"],
        // The daemon's final count (a status sample read here could be older than the stop).
        "faults": stats["faults"],
        "goals_resent_after_faults": goals_resent,
        "processes_exited_cleanly": healthy,
        "replay": replay,
        "recording": recording.display().to_string(),
        "report_dir": report.display().to_string(),
    });
    std::fs::write(
        report.join("summary.json"),
        serde_json::to_vec_pretty(&summary)?,
    )?;
    let index = crate::report_html::write_index(&report, "lfdctl demo", &summary)?;
    if args.json {
        println!("{summary}");
    } else {
        println!(
            "goal {} (final error {:.3} mm, {:.2} mrad); obstacle clearance {}; max tracking error {:.4} rad; deadline misses {}; wake-up p99 {} ns",
            if reached { "reached" } else { "NOT reached" },
            final_error_m * 1000.0,
            final_orientation_error_rad * 1000.0,
            min_obstacle_clearance_m.map_or("none".into(), |c| format!("{:.1} mm", c * 1000.0)),
            max_err,
            stats["deadline_misses"],
            stats["histograms"]["wake_error_ns"]["p99"],
        );
        if !replay.is_null() {
            println!(
                "replay of the run's {} ticks through the loop core: {} mismatches",
                replay["ticks"], replay["mismatches"]
            );
        }
        println!("report: {}", index.display());
    }
    Ok(reached && healthy)
}

/// The default obstacle: halfway along the straight line from the end frame at the start to
/// the first goal, radius 5 cm, shrunk so that the start and both goals stay 2 cm outside it;
/// `None` when that leaves less than 1 cm.
fn default_obstacle(
    start: Vector3<f64>,
    goal: Vector3<f64>,
    goal2: Vector3<f64>,
) -> Option<[f64; 4]> {
    let c = 0.5 * (start + goal);
    let room_m = [start, goal, goal2]
        .iter()
        .map(|p| (p - c).norm() - 0.02)
        .fold(f64::INFINITY, f64::min);
    let r = 0.05f64.min(room_m);
    (r >= 0.01).then_some([c.x, c.y, c.z, r])
}

/// The end frame's orientation: its angle to the goal orientation, and its rotation away from
/// the goal orientation as a rotation vector (the wrist turn shows in its vertical component).
fn plot_orientation(
    path: &Path,
    arm_log: &[(f64, JointArray, u64)],
    arm: &Arm,
    goal: &UnitQuaternion<f64>,
) -> anyhow::Result<()> {
    let rv: Vec<(f64, Vector3<f64>)> = arm_log
        .iter()
        .map(|(t, q, _)| (*t, (arm.pose(q).rotation * goal.inverse()).scaled_axis()))
        .collect();
    let mut fig = Figure::new("End-frame orientation (learned wrist turn)", 2);
    let mut p = Panel::new("angle to the goal orientation", "t (s)", "rad");
    p.line("angle", rv.iter().map(|(t, v)| (*t, v.norm())).collect(), 0);
    fig.panels.push(p);
    let mut p = Panel::new("rotation from the goal orientation", "t (s)", "rad");
    for (i, axis) in ["about x", "about y", "about z"].iter().enumerate() {
        p.line(axis, rv.iter().map(|(t, v)| (*t, v[i])).collect(), i);
    }
    fig.panels.push(p);
    fig.save(path)
}

/// The end frame's path seen from above and from the side, with the goals and the obstacle.
fn plot_path(
    path: &Path,
    arm_log: &[(f64, JointArray, u64)],
    arm: &Arm,
    [goal, goal2]: [[f64; 3]; 2],
    obstacle: Option<[f64; 4]>,
) -> anyhow::Result<()> {
    let xs: Vec<Vector3<f64>> = arm_log.iter().map(|(_, q, _)| arm.position_m(q)).collect();
    let mut fig = Figure::new("End-frame path around the obstacle", 2);
    for (title, (a, b), labels) in [
        ("top view", (0, 1), ("x (m)", "y (m)")),
        ("side view", (0, 2), ("x (m)", "z (m)")),
    ] {
        let mut p = Panel::new(title, labels.0, labels.1);
        p.line("end frame", xs.iter().map(|x| (x[a], x[b])).collect(), 0);
        p.scatter("goal 1", vec![(goal[a], goal[b])], 1);
        p.scatter("goal 2", vec![(goal2[a], goal2[b])], 2);
        if let Some(o) = obstacle {
            // The sphere's outline in this view.
            let circle = (0..=72)
                .map(|k| {
                    let phi = f64::from(k) * std::f64::consts::TAU / 72.0;
                    (o[a] + o[3] * phi.cos(), o[b] + o[3] * phi.sin())
                })
                .collect();
            p.line("obstacle", circle, 3);
        }
        fig.panels.push(p);
    }
    fig.save(path)
}

/// Fig. 10: the end frame's path against the two goals.
fn plot_generalization(
    path: &Path,
    arm_log: &[(f64, JointArray, u64)],
    arm: &Arm,
    [goal, goal2]: [[f64; 3]; 2],
    tau_s: f64,
) -> anyhow::Result<()> {
    let xs: Vec<Vector3<f64>> = arm_log.iter().map(|(_, q, _)| arm.position_m(q)).collect();
    let mut fig = Figure::new(
        "Generalization: goal moved at the start and halfway (Fig. 10)",
        2,
    );
    for (i, axis) in ["x", "y", "z"].iter().enumerate() {
        let mut p = Panel::new(&format!("{axis} axis"), "t (s)", &format!("{axis} (m)"));
        p.line(
            "end frame",
            arm_log
                .iter()
                .zip(&xs)
                .map(|((t, _, _), x)| (*t, x[i]))
                .collect(),
            0,
        );
        p.dashed("goal 1", vec![(0.0, goal[i]), (0.5 * tau_s, goal[i])], 1);
        let end = arm_log.last().map_or(tau_s, |a| a.0);
        p.dashed(
            "goal 2 (halfway)",
            vec![(0.5 * tau_s, goal2[i]), (end, goal2[i])],
            2,
        );
        fig.panels.push(p);
    }
    let mut p = Panel::new("path, top view", "x (m)", "y (m)");
    p.line("end frame", xs.iter().map(|x| (x[0], x[1])).collect(), 0);
    p.scatter("goal 1", vec![(goal[0], goal[1])], 1);
    p.scatter("goal 2", vec![(goal2[0], goal2[1])], 2);
    fig.panels.push(p);
    fig.save(path)
}

/// Fig. 11 style: each joint's q and q_d while tracking, then every joint's e1; `names` are
/// the telemetry's joints in column order.
fn plot_tracking(path: &Path, t: &JointTrace, names: &[String]) -> anyhow::Result<()> {
    let mut fig = Figure::new("Joint tracking during the demo (Fig. 11 style)", 2);
    let rows: Vec<usize> = (0..t.t_s.len()).filter(|&k| t.tracking[k]).collect();
    for (j, name) in names.iter().enumerate() {
        let mut p = Panel::new(name, "t (s)", "rad");
        p.line(
            "q_d",
            rows.iter().map(|&k| (t.t_s[k], t.q_d[k][j])).collect(),
            1,
        );
        p.dashed(
            "q",
            rows.iter().map(|&k| (t.t_s[k], t.q[k][j])).collect(),
            0,
        );
        fig.panels.push(p);
    }
    let mut p = Panel::new("tracking errors e1", "t (s)", "rad");
    for (j, name) in names.iter().enumerate() {
        p.line(
            name,
            rows.iter().map(|&k| (t.t_s[k], t.e1[k][j])).collect(),
            j,
        );
    }
    fig.panels.push(p);
    fig.save(path)
}

/// The user's configuration with `[daemon] telemetry_every_ticks = 1` set (the report plots
/// every setpoint), whatever else its `[daemon]` table holds.
fn with_telemetry_every_tick(user_toml: &str) -> anyhow::Result<String> {
    let mut table: toml::Table = user_toml.parse().context("not valid TOML")?;
    let daemon = table
        .entry("daemon")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let Some(daemon) = daemon.as_table_mut() else {
        bail!("`daemon` must be a table");
    };
    daemon.insert("telemetry_every_ticks".into(), toml::Value::Integer(1));
    Ok(toml::to_string(&table)?)
}

#[cfg(test)]
mod tests {
    use super::with_telemetry_every_tick;

    #[test]
    fn the_demo_config_keeps_the_users_daemon_section_and_logs_every_tick() {
        let user = "[daemon]\nplant_timeout_ms = 250\ntelemetry_every_ticks = 10\n\n[client]\ntau_s = 3.0\n";
        let out: toml::Table = with_telemetry_every_tick(user).unwrap().parse().unwrap();
        assert_eq!(out["daemon"]["telemetry_every_ticks"].as_integer(), Some(1));
        assert_eq!(out["daemon"]["plant_timeout_ms"].as_integer(), Some(250));
        assert_eq!(out["client"]["tau_s"].as_float(), Some(3.0));
        let empty: toml::Table = with_telemetry_every_tick("").unwrap().parse().unwrap();
        assert_eq!(
            empty["daemon"]["telemetry_every_ticks"].as_integer(),
            Some(1)
        );
        assert!(with_telemetry_every_tick("daemon = 3").is_err());
        assert!(with_telemetry_every_tick("[daemon").is_err());
    }
}
