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

/// Lowers this thread's priority to nice 19 so that lfd-foxglove gives way to every other
/// process of the stack on a busy host: at its default niceness the recorder measurably
/// raised lfdd's compute p99 (BENCHMARKS.md). Linux's nice value is per thread and inherited,
/// so this runs before any thread (the WebSocket server's runtime) is started.
fn give_way() {
    // SAFETY: setpriority on this process has no memory-safety preconditions.
    if unsafe { libc::setpriority(libc::PRIO_PROCESS, 0, 19) } != 0 {
        eprintln!(
            "lfd-foxglove: warning: cannot lower my priority (nice 19): {}",
            std::io::Error::last_os_error()
        );
    }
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
