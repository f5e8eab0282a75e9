//! lfd-client: streams DMP-generated joint setpoints to lfdd and applies goal updates.
//!
//! Thin: load the configuration, the arm model and the learned motion model (a model file,
//! or the default learning from the shipped demonstrations), then run a 1 kHz loop on an absolute
//! clock that moves messages between iceoryx2 and [`MotionClient`]: the daemon's arm state
//! in, goal and obstacle requests (`lfdctl goal`, `lfdctl obstacle`: the request-response
//! service `<prefix>/goal`) in and each answered at once with its [`GoalReply`], the setpoints
//! it streams
//! `lead_ticks` ahead of the daemon's tick out, and a log line for each goal and motion
//! event. Every decision about goals and due ticks lives in [`MotionClient`], where it is
//! tested without IPC or a clock.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::Parser;
use lfd_client::{
    ArmView, ClientConfig, ClientSection, GoalCommand, JointVector, MotionClient,
    MotionClientParams, MotionEvent, ObstacleChange, Streamer, StreamerParams,
};
use lfd_config::Config;
use lfd_ik::{IkParams, IkSolver};
use lfd_ipc::{
    ActiveRequest, ArmIdentity, ArmMessage, ArmMismatch, ArmState, DaemonState, GoalFlags,
    GoalReply, GoalReplyReason, GoalRequest, IpcService, MAX_SCENE_OBSTACLES, MESSAGE_VERSION,
    MotionRequestKind, MotionScene, ServiceNames, Setpoint, from_wire, monotonic_now_ns, to_wire,
};
use lfd_model::RobotSection;
use lfd_motion::learning::{LearnOptions, LearnedModel, learn};
use lfd_motion::obstacle::{AvoidanceParams, Obstacle, Obstacles};
use lfd_motion::quaternion::quaternion_from_wxyz;
use lfd_motion::rollout::{PoseDmp, PoseTarget};
use lfd_rt::{WaitStrategy, wait_until};
use nalgebra::Vector3;

/// Command-line flags.
#[derive(Parser, Debug)]
#[command(name = "lfd-client", version, about = "Streams DMP setpoints to lfdd")]
struct Cli {
    /// TOML configuration file (embedded defaults when absent).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Robot preset: baxter-left, baxter-right, panda, ur5 (overrides the file's
    /// `[robot] preset`).
    #[arg(long, value_name = "NAME")]
    robot: Option<String>,
    /// iceoryx2 service-name prefix (default `lfd`, or $LFD_PREFIX).
    #[arg(long, value_name = "NAME")]
    prefix: Option<String>,
    /// Learned model file (overrides `client.model`).
    #[arg(long, value_name = "FILE")]
    model: Option<PathBuf>,
}

fn learned_model(
    client: &ClientConfig,
    path: Option<&std::path::Path>,
) -> anyhow::Result<LearnedModel> {
    if let Some(p) = path {
        return LearnedModel::load(p).with_context(|| format!("loading model {}", p.display()));
    }
    let demos = lfd_client::shipped_demonstrations(client).context("shipped demonstrations")?;
    Ok(learn(&demos, &LearnOptions::default())
        .context("learning (the default: LSM) from the shipped demonstrations")?
        .model)
}

/// The pose generator of the learned model with the configured obstacles (`[[client.obstacles]]`,
/// room for `client.max_obstacles`).
fn pose_dmp(
    m: &LearnedModel,
    c: &ClientConfig,
    params: &StreamerParams,
) -> anyhow::Result<PoseDmp> {
    if m.axes.len() != 3 {
        bail!(
            "the model has {} axes; lfd-client needs x, y, z",
            m.axes.len()
        );
    }
    let mut obstacles = Obstacles::with_capacity(c.max_obstacles)?;
    for o in &c.obstacles {
        obstacles.add(Obstacle {
            id: o.id,
            centre_m: o.centre_m,
            radius_m: o.radius_m,
        })?;
    }
    let target = PoseTarget {
        goal_m: None,
        goal_orientation: None,
        start_m: None,
        start_orientation: None,
        tau_s: Some(params.tau_s),
        task_orientation: params.task_orientation(),
    };
    PoseDmp::new(m, &target, obstacles, AvoidanceParams::default())
        .context("the configured obstacles and the learned model")
}

fn reply(request: ActiveRequest<IpcService, GoalRequest>, reason: GoalReplyReason) {
    let _ = request.respond(&GoalReply::new(reason, monotonic_now_ns()));
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    let config = match Config::load_for(cli.config.as_deref(), cli.robot.as_deref()) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("lfd-client: {e}");
            return Ok(ExitCode::from(2));
        }
    };
    let prefix = match lfd_ipc::resolve_prefix(cli.prefix.as_deref()) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("lfd-client: --prefix: {e}");
            return Ok(ExitCode::from(2));
        }
    };
    let client = match config.client() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("lfd-client: {e}");
            return Ok(ExitCode::from(2));
        }
    };
    let n = config.robot.joint_count();
    lfd_config::for_joint_count!(
        n,
        run_arm(&cli, &config, &client, &prefix),
        anyhow::anyhow!("{n} joints")
    )
}

/// Builds the streamer for the `N`-joint arm and runs the client's 1 kHz loop.
fn run_arm<const N: usize>(
    cli: &Cli,
    config: &Config,
    c: &ClientConfig,
    prefix: &str,
) -> anyhow::Result<ExitCode> {
    let model = match config.robot.load_model::<N>(&config.source) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("lfd-client: {e}");
            return Ok(ExitCode::from(2));
        }
    };
    let arm = ArmIdentity::new(&config.robot.joints)?;
    let learned = learned_model(c, cli.model.as_deref().or(c.model.as_deref()))?;
    let params = StreamerParams::from_config(config, learned.default_tau_s())?;
    let pose = pose_dmp(&learned, c, &params)?;
    // The null-space posture bias pulls toward the arm's neutral pose: the middle of the
    // limits can be a singular alignment (the Panda's joints 1 and 3 at joint 2 = 0).
    let neutral = config.robot.neutral_for(&model, &config.source)?;
    let with_rest = |p: IkParams<N>| IkParams {
        q_rest_rad: Some(neutral.into()),
        ..p
    };
    let ik_goal = IkSolver::new(model.clone(), with_rest(IkParams::cold_start()))
        .map_err(|e| anyhow::anyhow!("IK parameters: {e}"))?;
    let ik = IkSolver::new(model.clone(), with_rest(IkParams::streaming()))
        .map_err(|e| anyhow::anyhow!("IK parameters: {e}"))?;
    let streamer = Streamer::new(pose, model, ik_goal, ik, params);

    lfd_rt::signals::install_stop_handler().context("signal handlers")?;
    let names = ServiceNames::new(prefix)?;
    let node = lfd_ipc::create_node::<IpcService>(&format!("lfd-client-{}", std::process::id()))?;
    lfd_ipc::cleanup_dead_nodes(&node);
    let ports = match ClientPorts::open(&node, &names) {
        Ok(p) => p,
        Err(lfd_ipc::IpcError::PublisherLimit { .. }) => {
            eprintln!("lfd-client: another client already streams setpoints on prefix '{prefix}'");
            return Ok(ExitCode::from(3));
        }
        Err(e) => return Err(e.into()),
    };
    eprintln!(
        "lfd-client: ready on prefix '{prefix}' ({N} joints; {} model, {} components, τ_s {} s \
         ({}), {}, {} obstacles)",
        learned.method.name(),
        learned.components,
        params.tau_s,
        match (c.tau_s, learned.timing) {
            (Some(_), _) => "client.tau_s",
            (None, Some(_)) => "the demonstrations' mean duration",
            (None, None) => "the model file has no [timing]: the DMP's own",
        },
        if learned.orientation.is_some() {
            "learned orientation"
        } else {
            "task orientation"
        },
        c.obstacles.len()
    );
    let client = MotionClient::new(
        streamer,
        MotionClientParams::with_lead_ticks(u64::from(c.lead_ticks)),
    );
    serve(client, &ports, arm, config.timing.period_ns);
    eprintln!("lfd-client: stopped");
    Ok(ExitCode::SUCCESS)
}

/// The client's iceoryx2 ports.
struct ClientPorts {
    arm: lfd_ipc::Subscriber<IpcService, ArmState>,
    setpoints: lfd_ipc::Publisher<IpcService, Setpoint>,
    goals: lfd_ipc::Server<IpcService, GoalRequest>,
    scene: lfd_ipc::Publisher<IpcService, MotionScene>,
}

impl ClientPorts {
    fn open(
        node: &iceoryx2::node::Node<IpcService>,
        names: &ServiceNames,
    ) -> Result<Self, lfd_ipc::IpcError> {
        Ok(Self {
            arm: lfd_ipc::open_subscriber(node, names)?,
            setpoints: lfd_ipc::open_publisher(node, names)?,
            goals: lfd_ipc::open_server(node, names)?,
            scene: lfd_ipc::open_publisher(node, names)?,
        })
    }
}

/// The 1 kHz loop until SIGTERM/SIGINT: arm state in, goals answered, setpoints out.
fn serve<const N: usize>(
    mut client: MotionClient<N>,
    ports: &ClientPorts,
    arm: ArmIdentity,
    period_ns: u64,
) {
    let mut seq: u64 = 0;
    // How the daemon's arm differs from ours, once it has published one (None: it matches).
    let mut daemon_mismatch = ArmMismatch::None;
    let mut deadline = monotonic_now_ns();
    let mut scene_seq = 0;
    publish_scene(&client, ports, &mut scene_seq);
    while lfd_rt::signals::stop_requested().is_none() {
        deadline += period_ns;
        wait_until(WaitStrategy::Sleep, deadline);
        if let Ok(Some(a)) = ports.arm.receive_latest() {
            let (joints, names) = a.arm();
            let mismatch = arm.compare(joints, names);
            if mismatch != daemon_mismatch {
                if mismatch != ArmMismatch::None {
                    eprintln!(
                        "lfd-client: the daemon runs another arm ({mismatch}: {joints} joints); \
                         not streaming to it"
                    );
                }
                daemon_mismatch = mismatch;
            }
            observe(&mut client, &a, mismatch);
        }
        if answer_goals(&mut client, ports, daemon_mismatch) {
            publish_scene(&client, ports, &mut scene_seq);
        }
        let event = client.tick(|s| {
            seq += 1;
            let mut sp = Setpoint {
                version: MESSAGE_VERSION,
                flags: s.flags.0,
                seq,
                tick: s.due_tick,
                client_stamp_ns: monotonic_now_ns(),
                motion_id: s.motion_id,
                q_d_rad: to_wire(&s.q_rad.into()),
                qdot_d_rad_s: to_wire(&s.qdot_rad_s.into()),
                qddot_d_rad_s2: to_wire(&s.qddot_rad_s2.into()),
                ..Setpoint::default()
            };
            sp.set_arm(&arm);
            let _ = ports.setpoints.publish(&sp);
        });
        log_event(event);
    }
}

/// Hands the daemon's arm state to the client, if it is of our arm and its state code known
/// (the client could not tell otherwise whether it may stream).
fn observe<const N: usize>(client: &mut MotionClient<N>, a: &ArmState, mismatch: ArmMismatch) {
    if mismatch != ArmMismatch::None {
        return;
    }
    if let Ok(state) = DaemonState::try_from(a.daemon_state) {
        client.observe(ArmView {
            tick: a.tick,
            state,
            q_rad: JointVector::from(from_wire::<N>(&a.q_rad)),
        });
    }
}

/// The goal and obstacles the client plans with, for recorders and viewers (history 1: a
/// recorder started later gets the current scene).
fn publish_scene<const N: usize>(client: &MotionClient<N>, ports: &ClientPorts, seq: &mut u64) {
    *seq += 1;
    let streamer = client.streamer();
    let goal = streamer.goal();
    let q = streamer.goal_orientation();
    let mut scene = MotionScene {
        has_goal: u32::from(client.motion_id() > 0),
        obstacles_total: u32::try_from(streamer.obstacles().len()).unwrap_or(u32::MAX),
        seq: *seq,
        stamp_ns: monotonic_now_ns(),
        motion_id: client.motion_id(),
        goal_xyz_m: goal.into(),
        goal_orientation_wxyz: [q.w, q.i, q.j, q.k],
        ..MotionScene::default()
    };
    for (k, o) in streamer
        .obstacles()
        .iter()
        .take(MAX_SCENE_OBSTACLES)
        .enumerate()
    {
        let [x, y, z] = o.centre_m;
        scene.obstacle_ids[k] = o.id;
        scene.obstacles_xyzr_m[k] = [x, y, z, o.radius_m];
        scene.obstacle_count += 1;
    }
    let _ = ports.scene.publish(&scene);
}

/// Answers every pending goal and obstacle request at once; whether one was accepted.
fn answer_goals<const N: usize>(
    client: &mut MotionClient<N>,
    ports: &ClientPorts,
    daemon_mismatch: ArmMismatch,
) -> bool {
    let mut changed = false;
    while let Ok(Some(request)) = ports.goals.receive() {
        let g = *request.request();
        let result = if daemon_mismatch != ArmMismatch::None {
            Err(GoalReplyReason::ArmMismatch)
        } else {
            answer(client, &g)
        };
        match &result {
            Ok(what) => eprintln!("lfd-client: {what}"),
            Err(reason) => eprintln!(
                "lfd-client: {} request {:?} refused: {}",
                g.kind().map_or("unknown", |k| k.as_str()),
                g.xyz_m,
                reason.as_str()
            ),
        }
        changed |= result.is_ok();
        reply(request, result.err().unwrap_or(GoalReplyReason::Accepted));
    }
    changed
}

/// Carries out one request; the log line on success.
fn answer<const N: usize>(
    client: &mut MotionClient<N>,
    g: &GoalRequest,
) -> Result<String, GoalReplyReason> {
    let kind = g.kind().map_err(|_| GoalReplyReason::UnknownRequest)?;
    let [x, y, z] = g.xyz_m;
    let obstacle = Obstacle {
        id: g.obstacle_id,
        centre_m: g.xyz_m,
        radius_m: g.radius_m,
    };
    let change = match kind {
        MotionRequestKind::Goal => {
            let orientation = match g.orientation_wxyz() {
                // Refused, not normalized: a silent fix would turn a typo into a motion.
                Some(q) => {
                    Some(quaternion_from_wxyz(q).map_err(|_| GoalReplyReason::InvalidOrientation)?)
                }
                None => None,
            };
            let goal = GoalCommand {
                xyz_m: Vector3::from(g.xyz_m),
                orientation,
                tau_s: g.tau_s(),
                retarget: g.goal_flags().contains(GoalFlags::RETARGET),
            };
            let accepted = client.request_goal(&goal)?;
            return Ok(format!(
                "goal {x:.4} {y:.4} {z:.4} accepted (motion {})",
                accepted.motion_id
            ));
        }
        MotionRequestKind::ObstacleAdd => ObstacleChange::Add(obstacle),
        MotionRequestKind::ObstacleMove => ObstacleChange::Move(obstacle),
        MotionRequestKind::ObstacleRemove => ObstacleChange::Remove(g.obstacle_id),
    };
    client.request_obstacle(&change)?;
    Ok(format!(
        "{} {} at {x:.4} {y:.4} {z:.4} r {:.4} done",
        kind.as_str(),
        g.obstacle_id,
        g.radius_m
    ))
}

fn log_event(event: Option<MotionEvent>) {
    match event {
        None => {}
        Some(MotionEvent::AbortedBySafeStop { motion_id }) => {
            eprintln!("lfd-client: daemon in safe_stop; motion {motion_id} aborted");
        }
        Some(MotionEvent::AbortedByStreamError { error, .. }) => {
            eprintln!("lfd-client: motion aborted: {error}");
        }
        Some(MotionEvent::Finished {
            motion_id,
            distance_to_goal_m,
            angle_to_goal_rad,
        }) => {
            eprintln!(
                "lfd-client: motion {motion_id} finished; end frame {:.2} mm and {:.2} mrad from \
                 the goal",
                distance_to_goal_m * 1000.0,
                angle_to_goal_rad * 1000.0
            );
        }
    }
}

fn main() -> ExitCode {
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("lfd-client: {e:#}");
            ExitCode::FAILURE
        }
    }
}
