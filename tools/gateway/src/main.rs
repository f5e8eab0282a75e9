//! lfd-gateway: publishes one robot's status, arm state and stats on Zenoh and answers
//! authenticated goal, obstacle, reset and stop queries through the local stack's iceoryx2
//! request-response services. Not real-time; lfdd never waits on it.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::Context;
use clap::Parser;
use lfd_config::{Config, valid_robot_id};
use lfd_gateway::config::{GatewaySection, valid_tcp_endpoint};
use lfd_gateway::gateway::{GatewayOptions, Security, run};
use lfd_gateway::net::Credentials;

#[derive(Parser)]
#[command(
    name = "lfd-gateway",
    version,
    about = "Zenoh gateway of one lfd robot"
)]
struct Cli {
    /// TOML configuration file (its `[gateway]` section; embedded defaults when absent).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// iceoryx2 service-name prefix of the local stack (default `lfd`, or $LFD_PREFIX).
    #[arg(long, value_name = "NAME")]
    prefix: Option<String>,
    /// The robot's id under `lfd/` (default `[gateway] robot_id`, else host name + prefix).
    #[arg(long, value_name = "ID")]
    robot_id: Option<String>,
    /// Zenoh endpoint to listen on, e.g. `tcp/127.0.0.1:7447` (repeatable; replaces the
    /// configured list).
    #[arg(long, value_name = "ENDPOINT")]
    listen: Vec<String>,
    /// Zenoh endpoint to connect to (repeatable; replaces the configured list).
    #[arg(long, value_name = "ENDPOINT")]
    connect: Vec<String>,
}

/// The host name, reduced to the characters a robot id may hold.
fn host_name() -> String {
    let mut buf = [0u8; 256];
    // SAFETY: the buffer is valid for its length; gethostname NUL-terminates within it or
    // truncates, and the last byte stays 0.
    let rc = unsafe { libc::gethostname(buf.as_mut_ptr().cast(), buf.len() - 1) };
    let end = buf.iter().position(|b| *b == 0).unwrap_or(0);
    let name = if rc == 0 {
        String::from_utf8_lossy(&buf[..end]).into_owned()
    } else {
        String::new()
    };
    let name: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '-'
            }
        })
        .take(40)
        .collect();
    if name.is_empty() {
        "host".to_owned()
    } else {
        name
    }
}

fn options(cli: Cli) -> anyhow::Result<GatewayOptions> {
    let config = Config::load(cli.config.as_deref())?;
    let g = config.gateway()?;
    let prefix = lfd_ipc::resolve_prefix(cli.prefix.as_deref()).context("--prefix")?;
    let robot_id = cli
        .robot_id
        .or(g.robot_id.clone())
        .unwrap_or_else(|| format!("{}-{prefix}", host_name()));
    anyhow::ensure!(
        valid_robot_id(&robot_id),
        "--robot-id {robot_id:?}: 1 to 64 characters of A-Z a-z 0-9 _ - . are allowed"
    );
    for (flag, list) in [("--listen", &cli.listen), ("--connect", &cli.connect)] {
        if let Some(bad) = list.iter().find(|e| !valid_tcp_endpoint(e)) {
            anyhow::bail!(
                "{flag} {bad:?}: a Zenoh TCP endpoint tcp/HOST:PORT is needed (the only transport built in)"
            );
        }
    }
    let own = match (&g.user, &g.password_file) {
        (Some(user), Some(path)) => Some(Credentials {
            user: user.clone(),
            password: lfd_config::credentials::read_password(path)
                .context("[gateway.security] password_file")?,
        }),
        _ => None,
    };
    let security = Security {
        users: g.users(&config.source)?,
        users_file: g.users_file.clone(),
        command_users: g.command_users.clone(),
        own,
    };
    Ok(GatewayOptions {
        robot_id,
        prefix,
        mode: g.mode,
        listen: if cli.listen.is_empty() {
            g.listen
        } else {
            cli.listen
        },
        connect: if cli.connect.is_empty() {
            g.connect
        } else {
            cli.connect
        },
        arm_state_hz: g.arm_state_hz,
        read_only: g.read_only,
        security,
    })
}

fn main() -> ExitCode {
    iceoryx2::prelude::set_log_level_from_env_or(iceoryx2::prelude::LogLevel::Error);
    let opts = match options(Cli::parse()) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("lfd-gateway: {e:#}");
            return ExitCode::from(2);
        }
    };
    if let Err(e) = lfd_rt::signals::install_stop_handler() {
        eprintln!("lfd-gateway: installing SIGTERM/SIGINT handlers: {e}");
        return ExitCode::FAILURE;
    }
    let sec = &opts.security;
    let commands = if sec.users_file.is_none() {
        "no authentication: commands refused (no [gateway.security] users_file)".to_owned()
    } else if opts.read_only {
        format!(
            "Zenoh user/password for [{}]; read-only",
            sec.users.join(", ")
        )
    } else {
        format!(
            "Zenoh user/password for [{}]; commands for [{}], read-only for [{}]",
            sec.users.join(", "),
            sec.command_users.join(", "),
            sec.readers().join(", ")
        )
    };
    eprintln!(
        "lfd-gateway: robot {} on prefix '{}', {} mode, listening on [{}], connecting to [{}]; {commands}",
        opts.robot_id,
        opts.prefix,
        opts.mode.as_str(),
        opts.listen.join(", "),
        opts.connect.join(", ")
    );
    match run(opts, || lfd_rt::signals::stop_requested().is_some()) {
        Ok(c) => {
            eprintln!(
                "lfd-gateway: stopped; {} status, {} arm_state published, {} commands forwarded, {} queries refused",
                c.status_published
                    .load(std::sync::atomic::Ordering::Relaxed),
                c.arm_state_published
                    .load(std::sync::atomic::Ordering::Relaxed),
                c.commands_forwarded
                    .load(std::sync::atomic::Ordering::Relaxed),
                c.queries_refused.load(std::sync::atomic::Ordering::Relaxed)
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("lfd-gateway: {e}");
            ExitCode::FAILURE
        }
    }
}
