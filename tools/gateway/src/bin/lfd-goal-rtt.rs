//! lfd-goal-rtt: the remote goal round trip (query → gateway → lfd-client → answer), measured
//! N times on one Zenoh session; prints p50/p99/max in µs and the answers' reasons as JSON.
//!
//! `lfd-goal-rtt --remote tcp/127.0.0.1:7447 --user NAME --password-file FILE [--robot ID] [--count N]
//! [--restart]`: each goal alternates between two points 2 cm apart (a retarget of the running
//! motion, or with `--restart` a new motion each time).

use std::collections::BTreeMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use clap::Parser;
use lfd_gateway::remote::Remote;
use lfd_gateway::wire::{Command, WireGoalReply, WireGoalRequest};
use lfd_ipc::{GoalFlags, GoalReplyReason, GoalRequest, MESSAGE_VERSION};

#[derive(Parser)]
#[command(
    name = "lfd-goal-rtt",
    about = "Remote goal round trip through lfd-gateway"
)]
struct Cli {
    /// The gateway's Zenoh endpoint.
    #[arg(long, value_name = "ENDPOINT")]
    remote: String,
    /// The robot id (default: the only one reachable).
    #[arg(long)]
    robot: Option<String>,
    /// The Zenoh user (a command user of the gateway's dictionary).
    #[arg(long, value_name = "NAME")]
    user: String,
    /// The file holding its password.
    #[arg(long, value_name = "FILE")]
    password_file: PathBuf,
    /// Goals to send.
    #[arg(long, default_value_t = 200)]
    count: usize,
    /// Start a new motion with each goal instead of retargeting.
    #[arg(long)]
    restart: bool,
    /// Pause between goals, ms.
    #[arg(long, default_value_t = 20)]
    pause_ms: u64,
    /// Print `sent N` on stderr just before each goal is sent (the gateway e2e test kills the
    /// caller while goal N is in flight).
    #[arg(long)]
    progress: bool,
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    anyhow::ensure!(cli.count > 0, "--count must be at least 1");
    let credentials = lfd_gateway::net::Credentials {
        user: cli.user.clone(),
        password: lfd_config::credentials::read_password(&cli.password_file)
            .context("--password-file")?,
    };
    let remote = Remote::open(std::slice::from_ref(&cli.remote), Some(credentials))?;
    let robot = remote.pick_robot(cli.robot.as_deref())?;
    let mut rtt_us = Vec::with_capacity(cli.count);
    let mut reasons: BTreeMap<String, usize> = BTreeMap::new();
    for i in 0..cli.count {
        let mut flags = GoalFlags::EMPTY;
        flags.set(GoalFlags::RETARGET, !cli.restart);
        let request = GoalRequest {
            version: MESSAGE_VERSION,
            flags: flags.0,
            xyz_m: [0.72, 0.20 + 0.02 * (i % 2) as f64, 0.11],
            ..GoalRequest::default()
        };
        let payload = serde_json::to_string(&Command {
            request: Some(WireGoalRequest::from(&request)),
        })?;
        if cli.progress {
            eprintln!("sent {}", i + 1);
        }
        let t0 = Instant::now();
        let answer = remote.query(&robot, "goal", Some(payload))?;
        rtt_us.push(t0.elapsed().as_secs_f64() * 1e6);
        let reason = match answer {
            Ok(v) => {
                let r: WireGoalReply = serde_json::from_value(v).context("goal reply")?;
                let r = r.to_reply();
                if r.accepted == 1 {
                    "accepted".to_owned()
                } else {
                    r.reason()
                        .unwrap_or(GoalReplyReason::NotReady)
                        .as_str()
                        .to_owned()
                }
            }
            Err(refusal) => format!("gateway:{}", refusal.code),
        };
        *reasons.entry(reason).or_default() += 1;
        std::thread::sleep(Duration::from_millis(cli.pause_ms));
    }
    rtt_us.sort_by(f64::total_cmp);
    let pct = |p: f64| rtt_us[((rtt_us.len() - 1) as f64 * p).round() as usize];
    println!(
        "{}",
        serde_json::json!({
            "robot": robot, "count": rtt_us.len(),
            "p50_us": pct(0.5).round(), "p99_us": pct(0.99).round(),
            "max_us": rtt_us[rtt_us.len() - 1].round(), "answers": reasons,
        })
    );
    Ok(())
}
