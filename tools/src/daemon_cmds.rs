//! `lfdctl status`, `stats`, `reset`, `stop`: talking to a running lfdd.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::bail;
use lfd_gateway::status::{stats_json, status_json, status_text};
use lfd_ipc::local::Connection;
use lfd_ipc::{
    ControlCommand, ControlReply, ControlReplyReason, DaemonState, DaemonStatus, FaultReason,
};

/// `lfdctl status`.
#[derive(clap::Args, Debug)]
pub struct StatusArgs {
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Keep printing, once a second, until interrupted.
    #[arg(long)]
    pub watch: bool,
}

/// `lfdctl stats`.
#[derive(clap::Args, Debug)]
pub struct StatsArgs {
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
    /// Copy the daemon's `.hgrm` percentile distributions into DIR.
    #[arg(long, value_name = "DIR")]
    pub hgrm: Option<PathBuf>,
    /// Write an SVG plot of the latency distributions.
    #[arg(long, value_name = "FILE.svg")]
    pub plot: Option<PathBuf>,
    /// Clear the daemon's histograms and timing counters (after printing them).
    #[arg(long)]
    pub reset: bool,
}

fn print_status(s: &DaemonStatus) {
    print!("{}", status_text(&status_json(s)));
}

/// Runs `lfdctl status`.
pub fn status(args: &StatusArgs, prefix: &str) -> anyhow::Result<()> {
    let conn = Connection::open(prefix, "status")?;
    loop {
        let s = conn.status()?;
        if args.json {
            println!("{}", status_json(&s));
        } else {
            print_status(&s);
        }
        if !args.watch {
            return Ok(());
        }
        std::thread::sleep(Duration::from_secs(1));
    }
}

/// Runs `lfdctl stats`.
pub fn stats(args: &StatsArgs, prefix: &str, state_dir: &Path) -> anyhow::Result<()> {
    let conn = Connection::open(prefix, "stats")?;
    let s = conn.status()?;
    if args.json {
        println!("{}", stats_json(&status_json(&s)));
    } else {
        print_status(&s);
    }
    if let Some(dir) = &args.hgrm {
        let n = lfd_stack::scenario::copy_hgrm(state_dir, dir)?;
        if !args.json {
            println!("{n} .hgrm files written to {}", dir.display());
        }
    }
    if let Some(out) = &args.plot {
        lfd_report::plot_hgrm_dir(
            state_dir,
            out,
            &format!("lfdd latency on prefix '{prefix}'"),
        )?;
        if !args.json {
            println!("plot written to {}", out.display());
        }
    }
    if args.reset {
        let r = conn.control(ControlCommand::StatsReset)?;
        if r.reason() != Ok(ControlReplyReason::Done) {
            bail!(
                "stats reset refused: {}",
                crate::goal::reason_words(r.reason())
            );
        }
    }
    Ok(())
}

/// Runs `lfdctl reset` or `lfdctl stop`.
pub fn control(command: ControlCommand, json: bool, prefix: &str) -> anyhow::Result<bool> {
    let conn = Connection::open(prefix, command.as_str())?;
    let r = conn.control(command)?;
    Ok(control_report(command, &r, json))
}

/// Prints the daemon's answer to `command` (text or `--json`); returns whether it was done.
pub(crate) fn control_report(command: ControlCommand, r: &ControlReply, json: bool) -> bool {
    let reason = r.reason().map_or("unknown", |x| x.as_str());
    let state = r.state().map_or("unknown", |x: DaemonState| x.as_str());
    let fault = r
        .fault()
        .ok()
        .filter(|f| *f != FaultReason::None)
        .map(|f| f.as_str());
    let done = r.reason() == Ok(ControlReplyReason::Done);
    if json {
        println!(
            "{}",
            serde_json::json!({"done": done, "reason": reason, "state": state, "fault": fault})
        );
    } else if done {
        println!("{}: done (state {state})", command.as_str());
    } else {
        println!(
            "{}: refused: {reason} (state {state}, fault {})",
            command.as_str(),
            fault.unwrap_or("none")
        );
    }
    done
}
