//! lfdctl: the one command-line tool of lfd.
//!
//! The main job: `demo`. Offline: `model` (the arm's kinematics and dynamics), `learn`, `demos` and `rollout` (the
//! motion model), `sim` (the closed loop on a simulated clock), `replay` (a daemon's logged inputs
//! through the loop core again). Against a running stack on
//! `--prefix`: `goal`, `status`, `stats`, `reset`, `stop`, `record` (to MCAP, for Foxglove), `view` (live, for Foxglove). Every command runs any serial arm of
//! 1 to 7 joints: `--robot NAME` picks a preset, `--config FILE` anything else.

mod arm;
mod daemon_cmds;
mod demo;
mod demos;
mod goal;
mod learn;
mod model;
mod record;
mod remote;
mod replay;
mod report_html;
mod rollout;
mod sim;
mod soak;
mod svg;
mod telemetry;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use lfd_config::Config;
use lfd_ipc::ControlCommand;

use crate::arm::UsageError;

/// Where the configuration comes from: shared by every command that loads it (global flags,
/// given before or after the subcommand).
#[derive(clap::Args, Debug, Clone, Default)]
pub struct ConfigArgs {
    /// TOML configuration file (embedded defaults when absent).
    #[arg(long, global = true, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Robot preset: baxter-left, baxter-right, panda, ur5 (overrides the file's
    /// `[robot] preset`; default baxter-left unless the file names its own URDF). With
    /// `--remote`: the id of the robot to talk to (default: the only one reachable).
    #[arg(long, global = true, value_name = "NAME")]
    pub robot: Option<String>,
}

impl ConfigArgs {
    /// The configuration, or exit status 2 with the reason (file, key, value, allowed).
    pub fn load(&self) -> Result<Config, ExitCode> {
        Config::load_for(self.config.as_deref(), self.robot.as_deref()).map_err(|e| {
            eprintln!("lfdctl: {e}");
            ExitCode::from(2)
        })
    }
}

#[derive(Parser)]
#[command(
    name = "lfdctl",
    version,
    about = "Learning from demonstration on a hard real-time loop"
)]
struct Cli {
    #[command(flatten)]
    config: ConfigArgs,
    /// iceoryx2 service-name prefix of the stack (default `lfd`, or $LFD_PREFIX).
    #[arg(long, global = true, value_name = "NAME")]
    prefix: Option<String>,
    /// Talk to robots through their lfd-gateway at this Zenoh endpoint (e.g.
    /// `tcp/10.0.0.5:7447`; repeatable) instead of the local stack: status, stats, goal,
    /// obstacle, reset, stop, fleet.
    #[arg(long, global = true, value_name = "ENDPOINT")]
    remote: Vec<String>,
    /// Zenoh user to authenticate as with `--remote` (a user of the gateway's dictionary;
    /// default $LFD_USER).
    #[arg(long, global = true, value_name = "NAME")]
    user: Option<String>,
    /// File holding that user's password (default $LFD_PASSWORD_FILE); never the password
    /// itself on the command line, where other users see it in `ps`.
    #[arg(long, global = true, value_name = "FILE")]
    password_file: Option<PathBuf>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The main job: learn, start plant, daemon and client, run the pick-and-place with goal
    /// changes, stop gracefully, write a report.
    Demo(demo::DemoArgs),
    /// Learn a motion model from demonstrations (GMM/GMR, FGMM, LSM) and report Table II.
    Learn(learn::LearnArgs),
    /// Demonstration files: synthesize human-like pick-and-place demonstrations, or import
    /// them from a pose stream in an MCAP robot log.
    Demos(demos::DemosArgs),
    /// Send a goal pose to the running motion (or start one) through lfd-client.
    Goal(goal::GoalArgs),
    /// Add, move or remove a spherical obstacle the running client keeps out of.
    Obstacle(goal::ObstacleArgs),
    /// The arm model: joints, limits, masses; rigid-body dynamics at a configuration.
    Model(model::ModelArgs),
    /// The controller on a simulated clock: the paper's Fig. 11 experiment and more.
    Sim(sim::SimArgs),
    /// Integrate a learned model offline as the client would: new goal, orientation, τ_s,
    /// obstacles; CSV of poses, JSON summary, SVG plot.
    Rollout(rollout::RolloutArgs),
    /// Replay a daemon's logged inputs through the loop core and compare every tick.
    Replay(replay::ReplayArgs),
    /// Repeated pick-and-place cycles to random reachable goals against a real stack.
    Soak(soak::SoakArgs),
    /// Record a running stack to an MCAP file for Foxglove (runs lfd-foxglove record).
    Record(record::RecordArgs),
    /// Serve a running stack live to Foxglove over its WebSocket protocol (runs lfd-foxglove
    /// view); connect Foxglove to ws://HOST:PORT.
    View(record::ViewArgs),
    /// The daemon's state, counters and latency percentiles.
    Status(daemon_cmds::StatusArgs),
    /// Latency histograms of the running daemon (JSON, .hgrm files, SVG plot).
    Stats(daemon_cmds::StatsArgs),
    /// Leave SafeStop once the fault's cause is gone.
    Reset {
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Every robot reachable through `--remote`: id, state, fault, uptime, deadline misses,
    /// how long ago its status arrived (`stale` after 1 s).
    Fleet(remote::FleetArgs),
    /// Ask the daemon for a controlled stop (hold, write reports, exit).
    Stop {
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

fn prefix(flag: Option<&str>) -> Result<String, ExitCode> {
    lfd_ipc::resolve_prefix(flag).map_err(|e| {
        eprintln!("lfdctl: --prefix: {e}");
        ExitCode::from(2)
    })
}

/// Runs a command through `--remote`, or `None` for one that only runs locally.
fn run_remote(cli: &Cli) -> Option<anyhow::Result<bool>> {
    if let Some(bad) = cli
        .remote
        .iter()
        .find(|e| !lfd_config::valid_tcp_endpoint(e))
    {
        return Some(Err(UsageError(format!(
            "--remote {bad:?}: a Zenoh TCP endpoint tcp/HOST:PORT is needed"
        ))
        .into()));
    }
    let t = remote::RemoteTarget {
        endpoints: cli.remote.clone(),
        robot: cli.config.robot.clone(),
        user: cli.user.clone().or_else(|| std::env::var("LFD_USER").ok()),
        password_file: cli
            .password_file
            .clone()
            .or_else(|| std::env::var_os("LFD_PASSWORD_FILE").map(PathBuf::from)),
    };
    Some(match &cli.command {
        Command::Goal(a) => remote::goal(a, &t),
        Command::Obstacle(a) => remote::obstacle(a, &t),
        Command::Status(a) => remote::status(a, &t).map(|()| true),
        Command::Stats(a) => remote::stats(a, &t).map(|()| true),
        Command::Reset { json } => remote::control(ControlCommand::Reset, *json, &t),
        Command::Stop { json } => remote::control(ControlCommand::Stop, *json, &t),
        Command::Fleet(a) => remote::fleet(a, &t),
        _ => return None,
    })
}

fn run(cli: Cli) -> Result<ExitCode, ExitCode> {
    let flags = &cli.config;
    let prefix_flag = cli.prefix.as_deref();
    let remote = if cli.remote.is_empty() {
        None
    } else {
        match run_remote(&cli) {
            Some(r) => Some(r),
            None => {
                eprintln!(
                    "lfdctl: --remote works with status, stats, goal, obstacle, reset, stop and fleet only"
                );
                return Err(ExitCode::from(2));
            }
        }
    };
    let result = if let Some(r) = remote {
        r
    } else {
        match &cli.command {
            Command::Demo(a) => demo::run(a, flags, &flags.load()?),
            Command::Learn(a) => learn::run(a, &flags.load()?).map(|()| true),
            Command::Demos(a) => demos::run(a).map(|()| true),
            Command::Goal(a) => goal::run(a, &prefix(prefix_flag)?),
            Command::Obstacle(a) => goal::run_obstacle(a, &prefix(prefix_flag)?),
            Command::Model(a) => model::run(a, &flags.load()?).map(|()| true),
            Command::Sim(a) => sim::run(a, &flags.load()?).map(|()| true),
            Command::Soak(a) => soak::run(a, flags, &flags.load()?),
            Command::Replay(a) => replay::run(a),
            Command::Rollout(a) => rollout::run(a, &flags.load()?).map(|()| true),
            Command::Record(a) => record::run(a, flags, &prefix(prefix_flag)?),
            Command::View(a) => record::run_view(a, flags, &prefix(prefix_flag)?),
            Command::Status(a) => daemon_cmds::status(a, &prefix(prefix_flag)?).map(|()| true),
            Command::Stats(a) => {
                let config = flags.load()?;
                let p = prefix(prefix_flag)?;
                daemon_cmds::stats(a, &p, &config.daemon.state_dir_for(&p)).map(|()| true)
            }
            Command::Reset { json } => {
                daemon_cmds::control(ControlCommand::Reset, *json, &prefix(prefix_flag)?)
            }
            Command::Stop { json } => {
                daemon_cmds::control(ControlCommand::Stop, *json, &prefix(prefix_flag)?)
            }
            Command::Fleet(_) => Err(UsageError(
                "fleet needs --remote ENDPOINT (a gateway's or a router's)".into(),
            )
            .into()),
        }
    };
    match result {
        Ok(true) => Ok(ExitCode::SUCCESS),
        Ok(false) => Ok(ExitCode::FAILURE),
        Err(e) => {
            eprintln!("lfdctl: {e:#}");
            // A mistake on the command line is not a failed run.
            let usage = e.downcast_ref::<UsageError>().is_some();
            Err(ExitCode::from(if usage { 2 } else { 1 }))
        }
    }
}

fn main() -> ExitCode {
    // iceoryx2 reports missing optional config files as warnings; only errors matter here.
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    run(Cli::parse()).unwrap_or_else(|code| code)
}
