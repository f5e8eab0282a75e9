//! lfdctl: the one command-line tool of lfd.
//!
//! The main job: `demo`. Offline: `model` (the arm's kinematics and dynamics), `learn`, `demos` and `rollout` (the
//! motion model), `sim` (the closed loop on a simulated clock), `replay` (a daemon's logged inputs
//! through the loop core again). Against a running stack on
//! `--prefix`: `goal`, `status`, `stats`, `reset`, `stop`, `record` (to MCAP, for Foxglove), `view` (live, for Foxglove). Every command runs any serial arm of
//! 1 to 7 joints: `--robot NAME` picks a preset, `--config FILE` anything else.

mod arm;
mod cli;
mod daemon_cmds;
mod demo;
mod demos;
mod goal;
mod learn;
mod model;
mod pick_and_place;
mod record;
mod remote;
mod replay;
mod rollout;
mod sim;
mod soak;
mod telemetry;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Parser;
// The plot writer by the name the commands use for it.
use lfd_ipc::ControlCommand;
use lfd_report::svg;

use crate::arm::UsageError;
pub use crate::cli::ConfigArgs;
use crate::cli::{Cli, Command, CommonArgs};

fn prefix(flag: Option<&str>) -> Result<String, ExitCode> {
    lfd_ipc::resolve_prefix(flag).map_err(|e| {
        eprintln!("lfdctl: --prefix: {e}");
        ExitCode::from(2)
    })
}

/// Runs a command through `--remote`, or `None` for one that only runs locally.
fn run_remote(command: &Command, common: &CommonArgs) -> Option<anyhow::Result<bool>> {
    if let Some(bad) = common
        .remote
        .iter()
        .find(|e| !lfd_gateway::config::valid_tcp_endpoint(e))
    {
        return Some(Err(UsageError(format!(
            "--remote {bad:?}: a Zenoh TCP endpoint tcp/HOST:PORT is needed"
        ))
        .into()));
    }
    let t = remote::RemoteTarget {
        endpoints: common.remote.clone(),
        robot: common.robot.clone(),
        user: common
            .user
            .clone()
            .or_else(|| std::env::var("LFD_USER").ok()),
        password_file: common
            .password_file
            .clone()
            .or_else(|| std::env::var_os("LFD_PASSWORD_FILE").map(PathBuf::from)),
    };
    Some(match command {
        Command::Goal(w) => remote::goal(&w.args, &t),
        Command::Obstacle(w) => remote::obstacle(&w.args, &t),
        Command::Status(w) => remote::status(&w.args, &t).map(|()| true),
        Command::Stats(w) => remote::stats(&w.args, &t).map(|()| true),
        Command::Reset(w) => remote::control(ControlCommand::Reset, w.args.json, &t),
        Command::Stop(w) => remote::control(ControlCommand::Stop, w.args.json, &t),
        Command::Fleet(w) => remote::fleet(&w.args, &t),
        _ => return None,
    })
}

/// Runs a command on this host; `Err` for a configuration or prefix that is not valid.
fn run_local(command: &Command, common: &CommonArgs) -> Result<anyhow::Result<bool>, ExitCode> {
    let flags = &common.config_args();
    let prefix = || prefix(common.prefix.as_deref());
    Ok(match command {
        Command::Demo(w) => demo::run(&w.args, flags, &flags.load()?),
        Command::Learn(w) => learn::run(&w.args, &flags.load()?).map(|()| true),
        Command::Demos(w) => demos::run(&w.args).map(|()| true),
        Command::Goal(w) => goal::run(&w.args, &prefix()?),
        Command::Obstacle(w) => goal::run_obstacle(&w.args, &prefix()?),
        Command::Model(w) => model::run(&w.args, &flags.load()?).map(|()| true),
        Command::Sim(w) => sim::run(&w.args, &flags.load()?).map(|()| true),
        Command::Soak(w) => soak::run(&w.args, flags, &flags.load()?),
        Command::Replay(w) => replay::run(&w.args),
        Command::Rollout(w) => rollout::run(&w.args, &flags.load()?).map(|()| true),
        Command::Record(w) => record::run(&w.args, flags, &prefix()?),
        Command::View(w) => record::run_view(&w.args, flags, &prefix()?),
        Command::Status(w) => daemon_cmds::status(&w.args, &prefix()?).map(|()| true),
        Command::Stats(w) => {
            let config = flags.load()?;
            let p = prefix()?;
            // `flags.load` has read `[daemon]` already.
            lfd_loop::DaemonSection::daemon(&config)
                .map_err(anyhow::Error::from)
                .and_then(|d| daemon_cmds::stats(&w.args, &p, &d.state_dir_for(&p)))
                .map(|()| true)
        }
        Command::Reset(w) => daemon_cmds::control(ControlCommand::Reset, w.args.json, &prefix()?),
        Command::Stop(w) => daemon_cmds::control(ControlCommand::Stop, w.args.json, &prefix()?),
        Command::Fleet(_) => Err(UsageError(
            "fleet needs --remote ENDPOINT (a gateway's or a router's)".into(),
        )
        .into()),
    })
}

fn run(cli: Cli) -> Result<ExitCode, ExitCode> {
    let common = cli.common();
    let result = if common.remote.is_empty() {
        run_local(&cli.command, &common)?
    } else if let Some(r) = run_remote(&cli.command, &common) {
        r
    } else {
        eprintln!(
            "lfdctl: --remote works with status, stats, goal, obstacle, reset, stop and fleet only"
        );
        return Err(ExitCode::from(2));
    };
    match result {
        Ok(true) => Ok(ExitCode::SUCCESS),
        Ok(false) => Ok(ExitCode::FAILURE),
        Err(e) => {
            eprintln!("lfdctl: {e:#}");
            // A mistake on the command line or in the configuration is not a failed run.
            let usage = e.downcast_ref::<UsageError>().is_some()
                || e.downcast_ref::<lfd_config::ConfigError>().is_some();
            Err(ExitCode::from(if usage { 2 } else { 1 }))
        }
    }
}

fn main() -> ExitCode {
    // iceoryx2 reports missing optional config files as warnings; only errors matter here.
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    run(Cli::parse()).unwrap_or_else(|code| code)
}
