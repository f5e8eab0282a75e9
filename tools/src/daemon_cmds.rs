//! `lfdctl status`, `stats`, `reset`, `stop`: talking to a running lfdd.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, bail};
use lfd_gateway::local::Connection;
use lfd_gateway::status::{stats_json, status_json, status_text};
use lfd_ipc::{
    ControlCommand, ControlReply, ControlReplyReason, DaemonState, DaemonStatus, FaultReason,
};

use crate::svg::{Figure, Panel};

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

/// Copies the daemon's `.hgrm` files from its state directory into `out`; returns how many
/// there were.
pub(crate) fn copy_hgrm(state_dir: &Path, out: &Path) -> anyhow::Result<usize> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let mut n = 0;
    for name in lfd_ipc::HISTOGRAM_NAMES {
        let src = state_dir.join(format!("{name}.hgrm"));
        if src.exists() {
            std::fs::copy(&src, out.join(format!("{name}.hgrm")))
                .with_context(|| format!("copying {}", src.display()))?;
            n += 1;
        }
    }
    if n == 0 {
        bail!(
            "no .hgrm files in the daemon's state directory {} (the daemon writes them every second)",
            state_dir.display()
        );
    }
    Ok(n)
}

/// Plots each histogram's percentile distribution (latency against 1/(1 − percentile), the
/// HdrHistogram plotter's layout) from `.hgrm` files in `dir`.
pub fn plot_hgrm_dir(dir: &Path, out: &Path, title: &str) -> anyhow::Result<()> {
    let mut fig = Figure::new(title, 2);
    for (i, name) in ["wake_error_ns", "compute_ns", "plant_rtt_ns", "period_ns"]
        .iter()
        .enumerate()
    {
        let path = dir.join(format!("{name}.hgrm"));
        let Ok(text) = std::fs::read_to_string(&path) else {
            continue;
        };
        let rows = lfd_rt::latency::parse_hgrm(&text)
            .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
        let pts: Vec<(f64, f64)> = rows
            .iter()
            .filter(|(_, p, _)| *p < 1.0)
            .map(|(v_ms, p, _)| ((1.0 / (1.0 - p)).log10(), v_ms * 1000.0))
            .collect();
        let mut panel = Panel::new(
            name,
            "percentile: log10(1/(1-p))  (2 = p99, 3 = p99.9)",
            "µs",
        );
        panel.line(name, pts, i);
        fig.panels.push(panel);
    }
    if fig.panels.is_empty() {
        bail!("no .hgrm files to plot in {}", dir.display());
    }
    fig.save(out)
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
        let n = copy_hgrm(state_dir, dir)?;
        if !args.json {
            println!("{n} .hgrm files written to {}", dir.display());
        }
    }
    if let Some(out) = &args.plot {
        plot_hgrm_dir(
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
            bail!("stats reset refused: {:?}", r.reason());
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
