//! lfd-client: streams DMP-generated joint setpoints to lfdd and applies goal updates.
//!
//! Thin: load the configuration, the arm model and the learned motion model (a model file,
//! or FGMM(2) learned from the shipped demonstrations), then run a 1 kHz loop on an absolute
//! clock that answers goal requests (`lfdctl goal`), reads the daemon's arm state, and keeps
//! setpoints streamed `lead_ticks` ahead of the daemon's tick.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::Parser;
use lfd_client::{Streamer, StreamerParams};
use lfd_config::Config;
use lfd_ik::{IkParams, IkSolver};
use lfd_ipc::{
    ArmState, DaemonState, GoalFlags, GoalReply, GoalReplyReason, GoalRequest, IpcService,
    MESSAGE_VERSION, ServiceNames, Setpoint, SetpointFlags, monotonic_now_ns,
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

fn reply(publisher: &lfd_ipc::Publisher<IpcService, GoalReply>, id: u64, reason: GoalReplyReason) {
    let _ = publisher.publish(&GoalReply::new(id, reason, monotonic_now_ns()));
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
    let c = &config.client;
    let period_ns = config.timing.period_ns;
    let mut streamer = Streamer::new(
        dmp,
        model,
        ik_goal,
        ik,
        StreamerParams {
            dt_s: period_ns as f64 * 1e-9,
            orientation_rpy_rad: c.orientation_rpy_rad,
            tau_s: c.tau_s,
            arrival_tolerance_m: c.arrival_tolerance_m,
            workspace_min_m: c.workspace_min_m,
            workspace_max_m: c.workspace_max_m,
        },
    );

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
    let goal_sub = lfd_ipc::open_subscriber::<IpcService, GoalRequest>(&node, &names)?;
    let goal_pub = lfd_ipc::open_publisher::<IpcService, GoalReply>(&node, &names)?;
    eprintln!(
        "lfd-client: ready on prefix '{prefix}' ({:?} model, {} components, τ_s {} s)",
        learned.method, learned.components, c.tau_s
    );

    let lead = u64::from(c.lead_ticks);
    let mut arm: Option<ArmState> = None;
    let mut next_tick: u64 = 0;
    let mut seq: u64 = 0;
    let mut motion_id: u64 = 0;
    let mut first_of_motion = false;
    let mut reported_arrival = true;
    let mut deadline = monotonic_now_ns();
    while lfd_rt::signals::stop_requested().is_none() {
        deadline += period_ns;
        wait_until(WaitStrategy::Sleep, deadline);
        if let Ok(Some(a)) = arm_sub.receive_latest() {
            arm = Some(a);
        }
        // Goals.
        while let Ok(Some(g)) = goal_sub.receive() {
            let goal = Vector3::from(g.xyz_m);
            let flags = g.goal_flags();
            let ready = arm.is_some_and(|a| {
                matches!(
                    DaemonState::try_from(a.daemon_state),
                    Ok(DaemonState::Holding | DaemonState::Tracking)
                )
            });
            let result = match arm {
                _ if !ready => Err(GoalReplyReason::NotReady),
                Some(_) if flags.contains(GoalFlags::RETARGET) && streamer.active() => {
                    streamer.retarget(&goal)
                }
                Some(a) => {
                    let q = nalgebra::SVector::<f64, 7>::from_column_slice(&a.q_rad);
                    streamer.start(&q, &goal, g.tau_s()).map(|()| {
                        motion_id += 1;
                        first_of_motion = true;
                        // Two ticks of margin: the daemon may tick before this is sent.
                        next_tick = a.tick + 2;
                    })
                }
                None => Err(GoalReplyReason::NotReady),
            };
            match result {
                Ok(()) => {
                    reported_arrival = false;
                    eprintln!(
                        "lfd-client: goal {:.4} {:.4} {:.4} accepted (motion {motion_id})",
                        goal[0], goal[1], goal[2]
                    );
                    reply(&goal_pub, g.request_id, GoalReplyReason::Accepted);
                }
                Err(reason) => {
                    eprintln!(
                        "lfd-client: goal {:?} refused: {}",
                        g.xyz_m,
                        reason.as_str()
                    );
                    reply(&goal_pub, g.request_id, reason);
                }
            }
        }
        let Some(a) = arm else { continue };
        if streamer.active() && a.daemon_state == DaemonState::SafeStop.code() {
            // The daemon stopped the arm: this motion is over; a new goal starts afresh.
            streamer.abort();
            eprintln!("lfd-client: daemon in safe_stop; motion {motion_id} aborted");
        }
        if streamer.active() {
            // Late (the daemon already passed next_tick): keep the DMP's time base by stepping
            // through the missed ticks without sending them.
            while next_tick <= a.tick && streamer.active() {
                if let Err(e) = streamer.step() {
                    eprintln!("lfd-client: motion aborted: {e}");
                    break;
                }
                next_tick += 1;
            }
            while next_tick <= a.tick + lead && streamer.active() {
                match streamer.step() {
                    Ok(s) => {
                        seq += 1;
                        let mut flags = SetpointFlags::EMPTY;
                        flags.set(SetpointFlags::START, first_of_motion);
                        flags.set(SetpointFlags::FINAL, !streamer.active());
                        first_of_motion = false;
                        let _ = setpoint_pub.publish(&Setpoint {
                            version: MESSAGE_VERSION,
                            flags: flags.0,
                            seq,
                            tick: next_tick,
                            client_stamp_ns: monotonic_now_ns(),
                            motion_id,
                            q_d_rad: s.q_rad.into(),
                            qdot_d_rad_s: s.qdot_rad_s.into(),
                            qddot_d_rad_s2: s.qddot_rad_s2.into(),
                        });
                        next_tick += 1;
                    }
                    Err(e) => {
                        eprintln!("lfd-client: motion aborted: {e}");
                        break;
                    }
                }
            }
        } else if !reported_arrival {
            let q = nalgebra::SVector::<f64, 7>::from_column_slice(&a.q_rad);
            let err = (streamer.position_at(&q) - streamer.goal()).norm();
            eprintln!(
                "lfd-client: motion {motion_id} finished; end frame {:.2} mm from the goal",
                err * 1000.0
            );
            reported_arrival = true;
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
