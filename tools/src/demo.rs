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
//! `summary.json`, and `index.html` showing it all (lfd-report). The goals default to the
//! robot's `[demo]` ones.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use lfd_client::{ClientConfig, ClientSection};
use lfd_config::{Config, ConfigError};
use lfd_ipc::{DaemonState, JointArray, MotionRequestKind};
use lfd_motion::learning::Learning;
use lfd_stack::scenario::{Answer, POLL, STOP_ORDER, create_report_dir};
use lfd_stack::{JointTrace, StackOptions, try_wait_for};
use nalgebra::{UnitQuaternion, Vector3};

use crate::ConfigArgs;
use crate::arm::{Arm, UsageError, parse_n};
use crate::pick_and_place::{Running, learn_model};
use crate::svg::{Figure, Panel};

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
    /// duration the model keeps).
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

/// `[demo]` as written: the two goals `lfdctl demo` sends on this robot when none are given.
#[derive(Debug, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDemo {
    goal_m: Option<[f64; 3]>,
    goal2_m: Option<[f64; 3]>,
}

/// `[demo]`, validated: the goal sent at the start and the one the motion is moved to halfway,
/// m in the URDF root frame (each finite within ±5 m), where the robot's preset has them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DemoGoals {
    goal_m: Option<[f64; 3]>,
    goal2_m: Option<[f64; 3]>,
}

/// `[demo]` of `config`; errors name `demo.<key>` and the layer that set it.
pub(crate) fn demo_goals(config: &Config) -> Result<DemoGoals, ConfigError> {
    let s = config.section("demo");
    let d: RawDemo = s.read()?;
    let goal = |key: &str, v: Option<[f64; 3]>| v.map(|v| s.xyz(key, v, 5.0)).transpose();
    Ok(DemoGoals {
        goal_m: goal("demo.goal_m", d.goal_m)?,
        goal2_m: goal("demo.goal2_m", d.goal2_m)?,
    })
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
    let d = demo_goals(config)?;
    Ok((
        pick(args.goal, d.goal_m, "goal", "goal_m")?,
        pick(args.goal2, d.goal2_m, "goal2", "goal2_m")?,
    ))
}

/// What the demo is asked to do, resolved from the flags and the configuration.
struct Plan<'a> {
    args: &'a DemoArgs,
    config: &'a Config,
    client: ClientConfig,
    arm: Arm,
    goal: [f64; 3],
    goal2_m: [f64; 3],
    tau_s: f64,
    report: PathBuf,
}

/// The arm's states the demo saw (seconds since the first goal, joints, daemon tick) and
/// what happened during the motion.
#[derive(Default)]
struct Motion {
    arm_log: Vec<(f64, JointArray, u64)>,
    /// The last tick before the goal was moved halfway.
    retarget_tick: Option<u64>,
    reached: bool,
    goals_resent: u32,
}

/// Runs `lfdctl demo` on the robot of `config` (loaded from `flags`); returns whether the goal
/// was reached with every process healthy.
pub fn run(args: &DemoArgs, flags: &ConfigArgs, config: &Config) -> anyhow::Result<bool> {
    let (goal, goal2_m) = goals(args, config)?;
    let report = create_report_dir(args.report_dir.as_deref(), "lfd-demo")?;
    // 1. Learn the default model from the shipped demonstrations with orientation (Fig. 9).
    let client = config.client()?;
    let learning = learn_oriented(&client, &report, args.json)?;
    let plan = Plan {
        args,
        config,
        arm: Arm::load(config)?,
        goal,
        goal2_m,
        tau_s: args
            .tau_s
            .or(client.tau_s)
            .unwrap_or_else(|| learning.model.default_tau_s()),
        client,
        report,
    };
    // 2. The stack, and the recorder once lfdd holds.
    let mut run = start_stack(&plan, flags)?;
    // 3. The obstacle, then the goal at the start, moved halfway (Fig. 10).
    let obstacle = place_obstacle(&plan, &run)?;
    send_first_goal(&plan, &run)?;
    let motion = drive(&plan, &mut run)?;
    // 4. Stop everything gracefully; lfdd writes its final statistics on SIGTERM.
    let healthy = run.stack.shutdown(&STOP_ORDER);
    // 5. The report.
    let summary = write_report(&plan, &run, &learning, &motion, obstacle, healthy)?;
    let index = lfd_report::write_index(&plan.report, "lfdctl demo", &summary)?;
    print_summary(&plan, &summary, &index);
    Ok(motion.reached && healthy)
}

/// The default model learned from the demonstrations with their orientation, saved and
/// plotted in the report (Fig. 9).
fn learn_oriented(client: &ClientConfig, report: &Path, json: bool) -> anyhow::Result<Learning> {
    let mut client = client.clone();
    client.demonstrations.oriented = true;
    let (learning, demos) = learn_model(&client, report)?;
    crate::learn::plot(&[&learning], &report.join("fig9_reproduction.svg"))?;
    let mse = learning.mse()?;
    if !json {
        println!(
            "learned {} from {} demonstrations: MSE x {:.3e}, y {:.3e}, z {:.3e}",
            learning.model.method, demos, mse[0], mse[1], mse[2]
        );
    }
    Ok(learning)
}

/// Plant, daemon and client on a unique prefix with a config of the user's (or the embedded
/// defaults) logging telemetry every tick, so the report sees each setpoint; then the
/// recorder, once lfdd runs (it records the arm lfdd reports). The motion starts only when
/// the recorder is receiving, so the recording holds the whole run.
fn start_stack(plan: &Plan, flags: &ConfigArgs) -> anyhow::Result<Running> {
    let report = &plan.report;
    let stack_config = report.join("lfd.toml");
    let base = match flags.config.as_deref() {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            let dir = std::path::absolute(p)?
                .parent()
                .map(Path::to_path_buf)
                .unwrap_or_default();
            stack_config_text(&text, &dir).with_context(|| p.display().to_string())?
        }
        None => stack_config_text("", Path::new("/"))?,
    };
    std::fs::write(&stack_config, base)?;
    let state_base = report.join("state");
    let options = StackOptions {
        prefix: lfd_ipc::unique_prefix("demo"),
        bin_dir: lfd_stack::current_exe_dir()?,
        log_dir: report.clone(),
        config: Some(stack_config),
        state_base: state_base.clone(),
        state_directory_env: Some(state_base),
    };
    let model = report.join("model.toml");
    let (mut run, _) = Running::start(options, &model, flags.robot.as_deref(), "demo")?;
    let recording = report.join("demo.mcap");
    let recording_arg = recording.to_str().context("recording path")?.to_owned();
    run.spawn("lfd-foxglove", &["record", "--out", &recording_arg])?;
    run.stack.await_up(
        Duration::from_secs(20),
        "lfd-foxglove did not start recording within 20 s",
        "lfd-foxglove",
        |stack| {
            let log = stack.log("lfd-foxglove")?;
            Ok::<_, anyhow::Error>(log.contains("lfd-foxglove: recording").then_some(()))
        },
    )?;
    Ok(run)
}

/// The obstacle of the flags (or the default one) placed over the request path `lfdctl
/// obstacle` uses; `None` without one.
fn place_obstacle(plan: &Plan, run: &Running) -> anyhow::Result<Option<[f64; 4]>> {
    let start_m = try_wait_for::<_, anyhow::Error>(Duration::from_secs(5), POLL, || {
        Ok(run
            .arm
            .receive_latest()?
            .map(|a| plan.arm.position_m(&a.q_rad)))
    })?
    .context("no arm state from lfdd")?;
    let obstacle = match (plan.args.no_obstacle, plan.args.obstacle) {
        (true, _) => None,
        (false, Some(o)) => Some(o),
        (false, None) => default_obstacle(start_m, plan.goal.into(), plan.goal2_m.into()),
    };
    let Some([x, y, z, r]) = obstacle else {
        return Ok(None);
    };
    let request = crate::goal::obstacle_request(MotionRequestKind::ObstacleAdd, 1, [x, y, z], r);
    match run.request(Duration::from_secs(20), &request) {
        Answer::Accepted => Ok(obstacle),
        Answer::Refused(reply) => bail!(
            "the obstacle {x},{y},{z},{r} was refused: {}",
            crate::goal::reason_words(reply.reason())
        ),
        Answer::Unanswered(_) => bail!(
            "lfd-client did not take the obstacle; see {}",
            run.stack.log_path("lfd-client").display()
        ),
    }
}

/// The goal at the start, as `lfdctl goal` sends it.
fn send_first_goal(plan: &Plan, run: &Running) -> anyhow::Result<()> {
    let request = crate::goal::goal_request(plan.goal, None, plan.args.tau_s, false);
    match run.request(Duration::from_secs(20), &request) {
        Answer::Accepted => Ok(()),
        Answer::Refused(reply) => bail!(
            "the first goal was refused: {}",
            crate::goal::reason_words(reply.reason())
        ),
        Answer::Unanswered(_) => bail!(
            "lfd-client did not take the goal; see {}",
            run.stack.log_path("lfd-client").display()
        ),
    }
}

/// Watches the motion until the end frame has stayed within the arrival tolerance of the
/// second goal for 300 ms, or the deadline: moves the goal halfway through, and sends it again
/// after a fault the daemon recovers from by itself (plant-lost aborts the client's motion; an
/// operator would send the goal again, and so does the demo, each counted in the summary).
fn drive(plan: &Plan, run: &mut Running) -> anyhow::Result<Motion> {
    let (args, arm) = (plan.args, &plan.arm);
    let t0 = Instant::now();
    let goal2 = Vector3::from(plan.goal2_m);
    let motion_time = Duration::from_secs_f64(plan.tau_s + args.timeout_s);
    let mut m = Motion::default();
    let (mut deadline, mut last_progress) = (motion_time, Instant::now());
    let mut settled_since: Option<Instant> = None;
    let mut saw_safe_stop = false;
    while t0.elapsed() < deadline {
        while let Some(a) = run.arm.receive()? {
            arm.check_peer("lfdd's arm state", a.joint_count, a.arm_names_hash)?;
            m.arm_log
                .push((t0.elapsed().as_secs_f64(), a.q_rad, a.tick));
        }
        if resend_after_recovery(plan, run, &mut m, &mut saw_safe_stop)? {
            deadline = t0.elapsed() + motion_time;
        }
        if m.retarget_tick.is_none() && t0.elapsed().as_secs_f64() >= 0.5 * plan.tau_s {
            let r = crate::goal::send_goal(&run.conn, plan.goal2_m, None, true)?;
            if r.accepted != 1 {
                bail!(
                    "the halfway goal was refused: {}",
                    crate::goal::reason_words(r.reason())
                );
            }
            m.retarget_tick = Some(m.arm_log.last().map_or(0, |a| a.2));
        }
        if let Some((name, s)) = run.stack.first_exited() {
            bail!("{name} exited during the motion ({s})");
        }
        if let Some((_, q, _)) = m.arm_log.last() {
            let err = (arm.position_m(q) - goal2).norm();
            if m.retarget_tick.is_some() && err <= plan.client.arrival_tolerance_m {
                let since = *settled_since.get_or_insert_with(Instant::now);
                if since.elapsed() >= Duration::from_millis(300) {
                    m.reached = true;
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
    Ok(m)
}

/// Sends the second goal again (at most three times) when the daemon is back to holding after
/// a SafeStop during the motion; whether it was sent and accepted.
fn resend_after_recovery(
    plan: &Plan,
    run: &Running,
    m: &mut Motion,
    saw_safe_stop: &mut bool,
) -> anyhow::Result<bool> {
    let Some(st) = run.status.receive_latest()? else {
        return Ok(false);
    };
    match st.state() {
        Ok(DaemonState::SafeStop) => *saw_safe_stop = true,
        Ok(DaemonState::Holding) if *saw_safe_stop && m.retarget_tick.is_some() => {
            *saw_safe_stop = false;
            if m.goals_resent < 3
                && crate::goal::send_goal(&run.conn, plan.goal2_m, plan.args.tau_s, false)
                    .is_ok_and(|r| r.accepted == 1)
            {
                m.goals_resent += 1;
                return Ok(true);
            }
        }
        _ => {}
    }
    Ok(false)
}

/// The largest |e1| while tracking, the largest setpoint step between consecutive tracking
/// ticks away from the goal change, and the largest in the window around it (5 ticks before
/// to 50 after `retarget_tick`), all in rad.
fn setpoint_steps(t: &JointTrace, joints: usize, retarget_tick: Option<u64>) -> [f64; 3] {
    let (mut max_err, mut max_step, mut step_at_change) = (0.0f64, 0.0f64, 0.0f64);
    for k in 1..t.t_s.len() {
        if !t.tracking[k] {
            continue;
        }
        max_err = max_err.max(t.e1[k].iter().fold(0.0, |m, v| m.max(v.abs())));
        if t.tracking[k - 1] && t.tick[k] == t.tick[k - 1] + 1 {
            let step = (0..joints)
                .map(|j| (t.q_d[k][j] - t.q_d[k - 1][j]).abs())
                .fold(0.0, f64::max);
            let near_change =
                retarget_tick.is_some_and(|rt| t.tick[k] + 5 >= rt && t.tick[k] <= rt + 50);
            if near_change {
                step_at_change = step_at_change.max(step);
            } else {
                max_step = max_step.max(step);
            }
        }
    }
    [max_err, max_step, step_at_change]
}

/// The run's inputs, replayed through the loop core at once: the report says whether this
/// very run is reproducible (`lfdctl replay <report_dir>` repeats it any time).
fn replay_summary(replay_log: Option<&Path>) -> anyhow::Result<serde_json::Value> {
    let Some(log) = replay_log else {
        return Ok(serde_json::Value::Null);
    };
    let r = crate::replay::replay_file(log)?;
    Ok(serde_json::json!({
        "ticks": r.ticks,
        "mismatches": r.mismatches,
        "first_mismatch_tick": r.first_mismatch.map(|m| m.tick),
    }))
}

/// The goal orientation the motion ends at: no orientation was commanded, so the learned
/// goal orientation (else the configured one).
fn goal_orientation(plan: &Plan, learning: &Learning) -> anyhow::Result<UnitQuaternion<f64>> {
    Ok(match &learning.model.orientation {
        Some(o) => o.goal()?,
        None => {
            let [r, p, y] = plan.client.orientation_rpy_rad;
            UnitQuaternion::from_euler_angles(r, p, y)
        }
    })
}

/// The plots, the daemon's files and `summary.json` in the report folder; the summary.
fn write_report(
    plan: &Plan,
    run: &Running,
    learning: &Learning,
    motion: &Motion,
    obstacle: Option<[f64; 4]>,
    healthy: bool,
) -> anyhow::Result<serde_json::Value> {
    let (arm, report) = (&plan.arm, &plan.report);
    let telemetry = crate::telemetry::joint_trace(&run.stack.read_telemetry()?, arm.joint_count())?;
    let [max_err, max_step, step_at_change] =
        setpoint_steps(&telemetry, arm.joint_count(), motion.retarget_tick);
    let stats = run.stack.read_stats()?;
    let goal_orientation = goal_orientation(plan, learning)?;
    plot_all(plan, motion, &telemetry, &goal_orientation, obstacle)?;
    let [_, replay_log] = run
        .stack
        .collect_run(report, ["telemetry.csv", lfd_loop::replay::LOG_FILE_NAME])?;
    lfd_report::plot_hgrm_dir(report, &report.join("latency.svg"), "lfdd latency (demo)")?;
    let final_q = motion
        .arm_log
        .last()
        .map_or([0.0; lfd_ipc::MAX_JOINTS], |a| a.1);
    let min_obstacle_clearance_m = obstacle.map(|[x, y, z, r]| {
        let c = Vector3::new(x, y, z);
        motion
            .arm_log
            .iter()
            .map(|(_, q, _)| (arm.position_m(q) - c).norm() - r)
            .fold(f64::INFINITY, f64::min)
    });
    let summary = serde_json::json!({
        "robot": plan.config.robot.preset,
        "joint_count": arm.joint_count(),
        "goal_m": plan.goal,
        "goal2_m": plan.goal2_m,
        "goal_reached": motion.reached,
        "final_error_m": (arm.position_m(&final_q) - Vector3::from(plan.goal2_m)).norm(),
        "final_orientation_error_rad": arm.pose(&final_q).rotation.angle_to(&goal_orientation),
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
        "goals_resent_after_faults": motion.goals_resent,
        "processes_exited_cleanly": healthy,
        "replay": replay_summary(replay_log.as_deref())?,
        "recording": report.join("demo.mcap").display().to_string(),
        "report_dir": report.display().to_string(),
    });
    std::fs::write(
        report.join("summary.json"),
        serde_json::to_vec_pretty(&summary)?,
    )?;
    Ok(summary)
}

/// Fig. 10 and 11-style plots, the orientation and the path around the obstacle.
fn plot_all(
    plan: &Plan,
    motion: &Motion,
    telemetry: &JointTrace,
    goal_orientation: &UnitQuaternion<f64>,
    obstacle: Option<[f64; 4]>,
) -> anyhow::Result<()> {
    let (arm, report, log) = (&plan.arm, &plan.report, &motion.arm_log);
    let goals = [plan.goal, plan.goal2_m];
    let fig10 = report.join("fig10_generalization.svg");
    plot_generalization(&fig10, log, arm, goals, plan.tau_s)?;
    plot_orientation(&report.join("orientation.svg"), log, arm, goal_orientation)?;
    plot_path(&report.join("path_obstacle.svg"), log, arm, goals, obstacle)?;
    let fig11 = report.join("fig11_joint_tracking.svg");
    plot_tracking(&fig11, telemetry, &arm.joint_names)
}

/// The one-paragraph result (or the summary as JSON with `--json`).
fn print_summary(plan: &Plan, summary: &serde_json::Value, index: &Path) {
    if plan.args.json {
        println!("{summary}");
        return;
    }
    let f = |key: &str| summary[key].as_f64().unwrap_or(f64::NAN);
    println!(
        "goal {} (final error {:.3} mm, {:.2} mrad); obstacle clearance {}; max tracking error {:.4} rad; deadline misses {}; wake-up p99 {} ns",
        if summary["goal_reached"] == true {
            "reached"
        } else {
            "NOT reached"
        },
        f("final_error_m") * 1000.0,
        f("final_orientation_error_rad") * 1000.0,
        summary["min_obstacle_clearance_m"]
            .as_f64()
            .map_or("none".into(), |c| format!("{:.1} mm", c * 1000.0)),
        f("max_tracking_error_rad"),
        summary["deadline_misses"],
        summary["wake_error_p99_ns"],
    );
    let replay = &summary["replay"];
    if !replay.is_null() {
        println!(
            "replay of the run's {} ticks through the loop core: {} mismatches",
            replay["ticks"], replay["mismatches"]
        );
    }
    println!("report: {}", index.display());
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
    Ok(fig.save(path)?)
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
    Ok(fig.save(path)?)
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
    Ok(fig.save(path)?)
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
    Ok(fig.save(path)?)
}

/// The user's configuration (from the folder `from_dir`) as the stack's copy in the report
/// folder: its relative paths made absolute, so they name the same files from there, and
/// `[daemon] telemetry_every_ticks = 1` set (the report plots every setpoint), whatever else
/// its `[daemon]` table holds.
fn stack_config_text(user_toml: &str, from_dir: &Path) -> anyhow::Result<String> {
    let mut table: toml::Table = user_toml.parse().context("not valid TOML")?;
    lfd_config::rebase_paths(&mut table, from_dir);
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
    use super::stack_config_text;
    use lfd_client::ClientSection;
    use lfd_config::Config;
    use std::path::Path;

    #[test]
    fn the_demo_config_keeps_the_users_daemon_section_and_logs_every_tick() {
        let user = "[daemon]\nplant_timeout_ms = 250\ntelemetry_every_ticks = 10\n\n[client]\ntau_s = 3.0\n";
        let out: toml::Table = stack_config_text(user, Path::new("/u"))
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(out["daemon"]["telemetry_every_ticks"].as_integer(), Some(1));
        assert_eq!(out["daemon"]["plant_timeout_ms"].as_integer(), Some(250));
        assert_eq!(out["client"]["tau_s"].as_float(), Some(3.0));
        let empty: toml::Table = stack_config_text("", Path::new("/u"))
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(
            empty["daemon"]["telemetry_every_ticks"].as_integer(),
            Some(1)
        );
        assert!(stack_config_text("daemon = 3", Path::new("/u")).is_err());
        assert!(stack_config_text("[daemon", Path::new("/u")).is_err());
    }

    /// The copy in the report folder names the user's files, not files beside the copy.
    #[test]
    fn the_demo_config_copy_keeps_relative_paths_pointing_at_the_users_files() {
        let user = "[robot]\nurdf = \"arms/my_arm.urdf\"\n[client]\nmodel = \"/abs/m.toml\"\n\
                    [gateway.security]\nusers_file = \"users\"\n";
        let out: toml::Table = stack_config_text(user, Path::new("/home/u/cfg"))
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(
            out["robot"]["urdf"].as_str(),
            Some("/home/u/cfg/arms/my_arm.urdf")
        );
        assert_eq!(out["client"]["model"].as_str(), Some("/abs/m.toml"));
        assert_eq!(
            out["gateway"]["security"]["users_file"].as_str(),
            Some("/home/u/cfg/users")
        );
        let builtin = "[robot]\nurdf = \"builtin:panda\"\n";
        let out: toml::Table = stack_config_text(builtin, Path::new("/x"))
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(out["robot"]["urdf"].as_str(), Some("builtin:panda"));
    }

    #[test]
    fn every_preset_has_demo_goals_inside_its_workspace() {
        for p in lfd_config::PRESETS.iter() {
            let c = Config::load_for(None, Some(p.name)).unwrap();
            let d = super::demo_goals(&c).unwrap();
            let client = c.client().unwrap();
            for g in [d.goal_m, d.goal2_m] {
                let g = g.expect("every preset has two demo goals");
                for i in 0..3 {
                    assert!(
                        (client.workspace_min_m[i]..=client.workspace_max_m[i]).contains(&g[i]),
                        "{}: demo goal {g:?} outside the workspace",
                        p.name
                    );
                }
            }
        }
        let e = super::demo_goals(
            &Config::from_toml_str("[demo]\ngoal_m = [0.5, 9.0, 0.1]\n", "t.toml", "/".as_ref())
                .unwrap(),
        )
        .unwrap_err();
        assert_eq!(e.key(), Some("demo.goal_m[1]"), "{e}");
    }
}
