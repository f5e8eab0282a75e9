//! `lfdctl replay DIR_OR_FILE [--json]`: feeds a replay log through the loop core offline and
//! compares every answer — each tick's torque (bit for bit), brake, state and fault, and each
//! setpoint's and reset's answer — with what lfdd recorded.
//!
//! A directory is searched for the current run's `replay.lfdlog`: directly, in `state/*/` (a
//! `lfdctl demo` report folder), or one level down.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use lfd_loop::Recorded;
use lfd_loop::replay::{LOG_FILE_NAME, ReplayReport, parse_log, replay};
use serde_json::{Value, json};

/// `lfdctl replay`.
#[derive(clap::Args, Debug)]
pub struct ReplayArgs {
    /// A replay log (`replay.lfdlog`), a daemon state directory, or a `lfdctl demo` report.
    #[arg(value_name = "DIR_OR_FILE")]
    pub path: PathBuf,
    /// Print the result as JSON.
    #[arg(long)]
    pub json: bool,
}

/// The log `path` names: the file itself, or the newest `replay.lfdlog` in or below the
/// directory (`DIR/`, `DIR/state/*/`, `DIR/*/`).
pub fn find_log(path: &Path) -> anyhow::Result<PathBuf> {
    if path.is_file() {
        return Ok(path.to_owned());
    }
    if !path.is_dir() {
        bail!("{}: no such file or directory", path.display());
    }
    let mut candidates = vec![path.join(LOG_FILE_NAME)];
    for sub in [path.join("state"), path.to_owned()] {
        if let Ok(dir) = std::fs::read_dir(&sub) {
            for e in dir.flatten() {
                candidates.push(e.path().join(LOG_FILE_NAME));
            }
        }
    }
    candidates
        .into_iter()
        .filter(|p| p.is_file())
        .max_by_key(|p| p.metadata().and_then(|m| m.modified()).ok())
        .with_context(|| {
            format!(
                "{}: no {LOG_FILE_NAME} here, in state/*/ or one level down (lfdd writes it into \
                 its state directory unless [daemon] replay_log_max_mb = 0)",
                path.display()
            )
        })
}

fn recorded_json(r: &Recorded) -> Value {
    match r {
        Recorded::Tick {
            state,
            fault,
            publish,
            brake,
            tau_nm,
        } => json!({
            "state": state.as_str(), "fault": fault.as_str(), "publish": publish,
            "brake": brake, "tau_nm": tau_nm,
        }),
        Recorded::Setpoint(r) => json!({"setpoint": r.err().map_or("accepted", |e| e.as_str())}),
        Recorded::Reset(r) => json!({"reset": r.err().map_or("done", |e| e.as_str())}),
        Recorded::Done => json!(null),
    }
}

fn report_json(log: &Path, writer: &str, r: &ReplayReport) -> Value {
    json!({
        "log": log.display().to_string(),
        "writer": writer,
        "ticks": r.ticks,
        "entries": r.entries,
        "mismatches": r.mismatches,
        "first_mismatch_tick": r.first_mismatch.map(|m| m.tick),
        "first_mismatch": r.first_mismatch.map(|m| json!({
            "tick": m.tick,
            "entry": m.entry,
            "recorded": recorded_json(&m.recorded),
            "replayed": recorded_json(&m.replayed),
        })),
        "faults": r.faults.iter().map(|f| json!({"tick": f.tick, "reason": f.reason.as_str()})).collect::<Vec<_>>(),
    })
}

/// Reads the log at `path` and replays it with its own parameters; also returns its writer.
pub fn replay_file(path: &Path) -> anyhow::Result<(ReplayReport, String)> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let log = parse_log(&bytes).with_context(|| format!("{}", path.display()))?;
    let report = replay(&log, &log.header.params)
        .map_err(|e| anyhow::anyhow!("{}: the logged parameters: {e}", path.display()))?;
    Ok((report, log.header.writer))
}

/// Runs `lfdctl replay`; returns whether every answer matched.
pub fn run(args: &ReplayArgs) -> anyhow::Result<bool> {
    let path = find_log(&args.path)?;
    let (report, writer) = replay_file(&path)?;
    if args.json {
        println!("{}", report_json(&path, &writer, &report));
    } else {
        println!(
            "{}: {} ticks, {} inputs replayed through the loop core (written by {})",
            path.display(),
            report.ticks,
            report.entries,
            writer
        );
        match report.first_mismatch {
            None => println!("every tick reproduced bit for bit: 0 mismatches"),
            Some(m) => println!(
                "{} mismatches; the first at tick {} (entry {}):\n  recorded {:?}\n  replayed {:?}",
                report.mismatches, m.tick, m.entry, m.recorded, m.replayed
            ),
        }
        for f in &report.faults {
            println!("safe stop at tick {}: {}", f.tick, f.reason.as_str());
        }
    }
    Ok(report.mismatches == 0)
}
