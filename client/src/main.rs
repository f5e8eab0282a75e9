//! lfd-client: streams DMP-generated joint setpoints to lfdd and applies goal updates.
//!
//! Thin: load the configuration, the arm model and the learned motion model (a model file,
//! or FGMM(2) learned from the shipped demonstrations), then run a 1 kHz loop on an absolute
//! clock that moves messages between iceoryx2 and [`MotionClient`]: the daemon's arm state
//! in, goal requests (`lfdctl goal`, the request-response service `<prefix>/goal`) in and
//! each answered at once with its [`GoalReply`], the setpoints it streams
//! `lead_ticks` ahead of the daemon's tick out, and a log line for each goal and motion
//! event. Every decision about goals and due ticks lives in [`MotionClient`], where it is
//! tested without IPC or a clock.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::Parser;
use lfd_client::{
    ArmView, GoalCommand, JointVector, MotionClient, MotionClientParams, MotionEvent, Streamer,
    StreamerParams,
};
use lfd_config::Config;
use lfd_ik::{IkParams, IkSolver};
use lfd_ipc::{
    ActiveRequest, ArmState, DaemonState, GoalFlags, GoalReply, GoalReplyReason, GoalRequest,
    IpcService, MESSAGE_VERSION, ServiceNames, Setpoint, monotonic_now_ns,
};
use lfd_motion::CartesianDmp;
use lfd_motion::demo::Demo;
use lfd_motion::learning::{LearnOptions, LearnedModel, learn};
use lfd_rt::{WaitStrategy, wait_until};
use nalgebra::Vector3;

/// Command-line flags.
#[derive(Parser, Debug)]
#[command(name = "lfd-client", version, about = "Streams DMP setpoints to lfdd")]
struct Cli {
    /// TOML configuration file (embedded defaults when absent).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// iceoryx2 service-name prefix (default `lfd`, or $LFD_PREFIX).
    #[arg(long, value_name = "NAME")]
    prefix: Option<String>,
    /// Learned model file (overrides `client.model`).
    #[arg(long, value_name = "FILE")]
    model: Option<PathBuf>,
}

fn learned_model(path: Option<&std::path::Path>) -> anyhow::Result<LearnedModel> {
    if let Some(p) = path {
        return LearnedModel::load(p).with_context(|| format!("loading model {}", p.display()));
    }
    let demos = lfd_config::SHIPPED_DEMOS
        .iter()
        .map(|(name, text)| Demo::parse_csv(name, text))
        .collect::<Result<Vec<_>, _>>()
        .context("shipped demonstrations")?;
    Ok(learn(&demos, &LearnOptions::default())
        .context("learning FGMM(2) from the shipped demonstrations")?
        .model)
}

fn cartesian_dmp(m: &LearnedModel) -> anyhow::Result<CartesianDmp<3>> {
    if m.axes.len() != 3 {
        bail!(
            "the model has {} axes; lfd-client needs x, y, z",
            m.axes.len()
        );
    }
    let weights: [Vec<f64>; 3] = std::array::from_fn(|i| m.axes[i].weights.clone());
    Ok(CartesianDmp::new(m.dmp, &weights)?)
}

fn reply(request: ActiveRequest<IpcService, GoalRequest>, reason: GoalReplyReason) {
    let _ = request.respond(&GoalReply::new(reason, monotonic_now_ns()));
}

fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    let config = match Config::load(cli.config.as_deref()) {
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
    let model = match config.robot.load_model(&config.source) {
        Ok(m) => m,
        Err(e) => {
            eprintln!("lfd-client: {e}");
            return Ok(ExitCode::from(2));
        }
    };
    let learned = learned_model(cli.model.as_deref().or(config.client.model.as_deref()))?;
    let dmp = cartesian_dmp(&learned)?;
    let ik_goal = IkSolver::new(model.clone(), IkParams::cold_start())
        .map_err(|e| anyhow::anyhow!("IK parameters: {e}"))?;
    let ik = IkSolver::new(model.clone(), IkParams::streaming())
        .map_err(|e| anyhow::anyhow!("IK parameters: {e}"))?;
    let streamer = Streamer::new(
        dmp,
        model,
        ik_goal,
        ik,
        StreamerParams::from_config(&config),
    );
    let c = &config.client;
    let period_ns = config.timing.period_ns;

    lfd_rt::signals::install_stop_handler().context("signal handlers")?;
    let names = ServiceNames::new(&prefix)?;
    let node = lfd_ipc::create_node::<IpcService>(&format!("lfd-client-{}", std::process::id()))?;
    lfd_ipc::cleanup_dead_nodes(&node);
    let arm_sub = lfd_ipc::open_subscriber::<IpcService, ArmState>(&node, &names)?;
    let setpoint_pub = match lfd_ipc::open_publisher::<IpcService, Setpoint>(&node, &names) {
        Ok(p) => p,
        Err(lfd_ipc::IpcError::PublisherLimit { .. }) => {
            eprintln!("lfd-client: another client already streams setpoints on prefix '{prefix}'");
            return Ok(ExitCode::from(3));
        }
        Err(e) => return Err(e.into()),
    };
    let goals = lfd_ipc::open_server::<IpcService, GoalRequest>(&node, &names)?;
    eprintln!(
        "lfd-client: ready on prefix '{prefix}' ({:?} model, {} components, τ_s {} s)",
        learned.method, learned.components, c.tau_s
    );

    let mut client = MotionClient::new(
        streamer,
        MotionClientParams::with_lead_ticks(u64::from(c.lead_ticks)),
    );
    let mut seq: u64 = 0;
    let mut deadline = monotonic_now_ns();
    while lfd_rt::signals::stop_requested().is_none() {
        deadline += period_ns;
        wait_until(WaitStrategy::Sleep, deadline);
        // An arm state with a daemon state code this build does not know is ignored: the
        // client could not tell whether it may stream.
        if let Ok(Some(a)) = arm_sub.receive_latest()
            && let Ok(state) = DaemonState::try_from(a.daemon_state)
        {
            client.observe(ArmView {
                tick: a.tick,
                state,
                q_rad: JointVector::from(a.q_rad),
            });
        }
        while let Ok(Some(request)) = goals.receive() {
            let g = *request.request();
            let goal = GoalCommand {
                xyz_m: Vector3::from(g.xyz_m),
                tau_s: g.tau_s(),
                retarget: g.goal_flags().contains(GoalFlags::RETARGET),
            };
            match client.request_goal(&goal) {
                Ok(accepted) => {
                    eprintln!(
                        "lfd-client: goal {:.4} {:.4} {:.4} accepted (motion {})",
                        goal.xyz_m[0], goal.xyz_m[1], goal.xyz_m[2], accepted.motion_id
                    );
                    reply(request, GoalReplyReason::Accepted);
                }
                Err(reason) => {
                    eprintln!(
                        "lfd-client: goal {:?} refused: {}",
                        g.xyz_m,
                        reason.as_str()
                    );
                    reply(request, reason);
                }
            }
        }
        let event = client.tick(|s| {
            seq += 1;
            let _ = setpoint_pub.publish(&Setpoint {
                version: MESSAGE_VERSION,
                flags: s.flags.0,
                seq,
                tick: s.due_tick,
                client_stamp_ns: monotonic_now_ns(),
                motion_id: s.motion_id,
                q_d_rad: s.q_rad.into(),
                qdot_d_rad_s: s.qdot_rad_s.into(),
                qddot_d_rad_s2: s.qddot_rad_s2.into(),
            });
        });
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
            }) => {
                eprintln!(
                    "lfd-client: motion {motion_id} finished; end frame {:.2} mm from the goal",
                    distance_to_goal_m * 1000.0
                );
            }
        }
    }
    eprintln!("lfd-client: stopped");
    Ok(ExitCode::SUCCESS)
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
