//! lfd-foxglove: a running stack seen in Foxglove. `record` writes its topics to an MCAP file
//! in Foxglove's well-known schemas (joint states, link transforms from lfd-model's forward
//! kinematics, the end-frame path, goals and obstacles, the loop's time series and log
//! messages), with the URDF inside and a layout beside it; `view` serves the same channels
//! live over the Foxglove WebSocket protocol.
//!
//! The only binary linking the Foxglove SDK (and, for `view`, tokio and a WebSocket server):
//! lfdd and lfd-plant stay free of it. It reads what lfdd's supervisor republishes on
//! `<prefix>/telemetry`, so the loop thread never waits for it. `lfdctl record` and
//! `lfdctl view` run it.

mod arm;
mod channels;
mod front;
mod layout;
mod record;
mod source;
mod view;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(
    name = "lfd-foxglove",
    version,
    about = "Record a running lfd stack for Foxglove, or serve it live"
)]
struct Cli {
    /// TOML configuration file (embedded defaults when absent): the stack's, for its arm.
    #[arg(long, global = true, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Robot preset (as given to the stack).
    #[arg(long, global = true, value_name = "NAME")]
    robot: Option<String>,
    /// iceoryx2 service-name prefix of the stack (default `lfd`, or $LFD_PREFIX).
    #[arg(long, global = true, value_name = "NAME")]
    prefix: Option<String>,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Record the stack to an MCAP file until SIGTERM/SIGINT or --seconds.
    Record(record::RecordArgs),
    /// Serve the stack live over the Foxglove WebSocket protocol until SIGTERM/SIGINT.
    View(view::ViewArgs),
}

fn main() -> ExitCode {
    lfd_ipc::iceoryx2::prelude::set_log_level_from_env_or(
        lfd_ipc::iceoryx2::prelude::LogLevel::Error,
    );
    let cli = Cli::parse();
    let config = match lfd_config::Config::load_for(cli.config.as_deref(), cli.robot.as_deref()) {
        Ok(c) => c,
        Err(e) => {
            eprintln!("lfd-foxglove: {e}");
            return ExitCode::from(2);
        }
    };
    let prefix = match lfd_ipc::resolve_prefix(cli.prefix.as_deref()) {
        Ok(p) => p,
        Err(e) => {
            eprintln!("lfd-foxglove: {e}");
            return ExitCode::from(2);
        }
    };
    let result = match &cli.command {
        Command::Record(args) => record::run(args, &config, &prefix),
        Command::View(args) => view::run(args, &config, &prefix),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("lfd-foxglove: {e:#}");
            ExitCode::FAILURE
        }
    }
}
