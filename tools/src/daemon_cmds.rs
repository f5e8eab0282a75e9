//! `lfdctl status`, `stats`, `reset`, `stop`: talking to a running lfdd.

use std::path::{Path, PathBuf};
use std::time::Duration;

use anyhow::{Context, bail};
use lfd_ipc::{
    ArmMismatch, ControlCommand, ControlReplyReason, DaemonState, DaemonStatus, FaultReason,
    LatencySummary, SetpointRejectReason,
};

use crate::ipc_client::Connection;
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

fn summary_json(s: &LatencySummary) -> serde_json::Value {
    serde_json::json!({
        "count": s.count, "p50": s.p50_ns, "p90": s.p90_ns, "p99": s.p99_ns,
        "p999": s.p999_ns, "p9999": s.p9999_ns, "max": s.max_ns,
    })
}

/// An [`ArmMismatch`] code as its name (`none`, `joint-count`, `joint-names`, or `unknown`).
fn mismatch_str(code: u32) -> &'static str {
    ArmMismatch::try_from(code).map_or("unknown", |m| m.as_str())
}

/// The arm fields of a status: the daemon's joint count, how the last refused plant and
/// client differed from its arm, and how many of their messages it refused.
fn arm_json(s: &DaemonStatus) -> serde_json::Value {
    serde_json::json!({
        "joint_count": s.joint_count,
        "plant_mismatch": mismatch_str(s.plant_mismatch),
        "client_mismatch": mismatch_str(s.client_mismatch),
        "plant_states_refused": s.plant_states_refused,
        "setpoints_refused_arm": s.setpoints_refused_arm,
    })
}

fn status_json(s: &DaemonStatus) -> serde_json::Value {
    let state = s.state().map_or("unknown", |x| x.as_str());
    let fault = s
        .fault()
        .ok()
        .filter(|f| *f != FaultReason::None)
        .map(|f| f.as_str());
    let reject = s
        .last_setpoint_reject()
        .ok()
        .filter(|r| *r != SetpointRejectReason::None)
        .map(|r| r.as_str());
    let mut hist = serde_json::Map::new();
    for (name, h) in s.histograms() {
        hist.insert(name.to_owned(), summary_json(h));
    }
    let mut v = serde_json::json!({
        "state": state,
        "fault": fault,
        "ticks": s.ticks,
        "uptime_s": s.uptime_ns as f64 * 1e-9,
        "deadline_misses": s.deadline_misses,
        "overruns": s.overruns,
        "setpoints_received": s.setpoints_received,
        "setpoints_rejected": s.setpoints_rejected,
        "last_setpoint_reject": reject,
        "faults": s.faults,
        "histograms": hist,
    });
    merge(&mut v, arm_json(s));
    v
}

/// Adds `extra`'s keys to the object `v`.
fn merge(v: &mut serde_json::Value, extra: serde_json::Value) {
    if let (Some(v), serde_json::Value::Object(extra)) = (v.as_object_mut(), extra) {
        v.extend(extra);
    }
}

fn us(ns: u64) -> String {
    format!("{:.1} µs", ns as f64 / 1000.0)
}

fn print_status(s: &DaemonStatus) {
    let state = s.state().map_or("unknown", |x| x.as_str());
    let fault = s.fault().map_or("unknown", |f| f.as_str());
    println!(
        "state {state}  fault {fault}  ticks {}  uptime {:.1} s  deadline misses {}  overruns {}",
        s.ticks,
        s.uptime_ns as f64 * 1e-9,
        s.deadline_misses,
        s.overruns
    );
    println!(
        "setpoints received {}  rejected {}  faults {}",
        s.setpoints_received, s.setpoints_rejected, s.faults
    );
    println!(
        "arm {} joints  plant mismatch {} ({} states refused)  client mismatch {} ({} setpoints refused)",
        s.joint_count,
        mismatch_str(s.plant_mismatch),
        s.plant_states_refused,
        mismatch_str(s.client_mismatch),
        s.setpoints_refused_arm
    );
    for (name, h) in s.histograms() {
        println!(
            "  {name:<16} p50 {:>10}  p99 {:>10}  p99.9 {:>10}  max {:>10}  (n = {})",
            us(h.p50_ns),
            us(h.p99_ns),
            us(h.p999_ns),
            us(h.max_ns),
            h.count
        );
    }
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
        let v = status_json(&s);
        let mut out = serde_json::json!({
            "ticks": v["ticks"], "deadline_misses": v["deadline_misses"],
            "overruns": v["overruns"], "histograms": v["histograms"],
        });
        merge(&mut out, arm_json(&s));
        println!("{out}");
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
    Ok(done)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_json_names_the_arm_fields() {
        let s = DaemonStatus {
            joint_count: 6,
            plant_mismatch: ArmMismatch::JointCount.code(),
            client_mismatch: ArmMismatch::JointNames.code(),
            plant_states_refused: 12,
            setpoints_refused_arm: 3,
            ..DaemonStatus::default()
        };
        let v = status_json(&s);
        assert_eq!(v["joint_count"], 6);
        assert_eq!(v["plant_mismatch"], "joint-count");
        assert_eq!(v["client_mismatch"], "joint-names");
        assert_eq!(v["plant_states_refused"], 12);
        assert_eq!(v["setpoints_refused_arm"], 3);
        assert_eq!(v["state"], "waiting_for_plant");
        assert_eq!(mismatch_str(9), "unknown");
    }
}
