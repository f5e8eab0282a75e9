//! `lfdctl replay DIR_OR_FILE [--json]`: feeds a replay log through the loop core offline and
//! compares every answer — each tick's torque (bit for bit), brake, state and fault, and each
//! setpoint's and reset's answer — with what lfdd recorded.
//!
//! A directory is searched for the current run's `replay.lfdlog`: directly, in `state/*/` (a
//! `lfdctl demo` report folder), or one level down. The log's header says the arm's joint
//! count; the core is built for that count, whatever the configured robot.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use lfd_loop::Recorded;
use lfd_loop::replay::{LOG_FILE_NAME, ReplayReport, parse_header_info, parse_log, replay};
use serde_json::{Value, json};

use crate::arm::unsupported_joint_count;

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

fn recorded_json<const N: usize>(r: &Recorded<N>) -> Value {
    match r {
        Recorded::Tick {
            state,
            fault,
            publish,
            brake,
            tau_nm,
        } => json!({
            "state": state.as_str(), "fault": fault.as_str(), "publish": publish,
            "brake": brake, "tau_nm": tau_nm.as_slice(),
        }),
        Recorded::Setpoint(r) => json!({"setpoint": r.err().map_or("accepted", |e| e.as_str())}),
        Recorded::Reset(r) => json!({"reset": r.err().map_or("done", |e| e.as_str())}),
        Recorded::Done => json!(null),
    }
}

/// The first answer that differed.
#[derive(Debug, Clone)]
pub struct MismatchSummary {
    /// Its tick.
    pub tick: u64,
    /// Its entry index in the log.
    pub entry: usize,
    /// What lfdd recorded, as JSON and as text.
    pub recorded: (Value, String),
    /// What the replay answered.
    pub replayed: (Value, String),
}

/// A replay's outcome for a log of any joint count.
#[derive(Debug, Clone)]
pub struct ReplaySummary {
    /// The log's writer (lfdd's name and version).
    pub writer: String,
    /// The arm's joint count, from the log's header.
    pub joints: usize,
    /// Ticks replayed.
    pub ticks: u64,
    /// Inputs replayed.
    pub entries: u64,
    /// Answers that differed.
    pub mismatches: u64,
    /// The first of them.
    pub first_mismatch: Option<MismatchSummary>,
    /// Every SafeStop of the replayed core: tick and reason.
    pub faults: Vec<(u64, &'static str)>,
}

impl ReplaySummary {
    fn new<const N: usize>(writer: String, r: &ReplayReport<N>) -> Self {
        ReplaySummary {
            writer,
            joints: N,
            ticks: r.ticks,
            entries: r.entries,
            mismatches: r.mismatches,
            first_mismatch: r.first_mismatch.as_ref().map(|m| MismatchSummary {
                tick: m.tick,
                entry: m.entry,
                recorded: (recorded_json(&m.recorded), format!("{:?}", m.recorded)),
                replayed: (recorded_json(&m.replayed), format!("{:?}", m.replayed)),
            }),
            faults: r
                .faults
                .iter()
                .map(|f| (f.tick, f.reason.as_str()))
                .collect(),
        }
    }

    fn json(&self, log: &Path) -> Value {
        json!({
            "log": log.display().to_string(),
            "writer": self.writer,
            "joint_count": self.joints,
            "ticks": self.ticks,
            "entries": self.entries,
            "mismatches": self.mismatches,
            "first_mismatch_tick": self.first_mismatch.as_ref().map(|m| m.tick),
            "first_mismatch": self.first_mismatch.as_ref().map(|m| json!({
                "tick": m.tick,
                "entry": m.entry,
                "recorded": m.recorded.0,
                "replayed": m.replayed.0,
            })),
            "faults": self.faults.iter().map(|(tick, reason)| json!({"tick": tick, "reason": reason})).collect::<Vec<_>>(),
        })
    }
}

/// Parses and replays a log of `N` joints with its own parameters.
fn replay_n<const N: usize>(path: &Path, bytes: &[u8]) -> anyhow::Result<ReplaySummary> {
    let log = parse_log::<N>(bytes).with_context(|| format!("{}", path.display()))?;
    let report = replay(&log, &log.header.params)
        .map_err(|e| anyhow::anyhow!("{}: the logged parameters: {e}", path.display()))?;
    Ok(ReplaySummary::new(log.header.writer, &report))
}

/// Reads the log at `path` and replays it with its own parameters, for the joint count its
/// header names.
pub fn replay_file(path: &Path) -> anyhow::Result<ReplaySummary> {
    let bytes = std::fs::read(path).with_context(|| format!("reading {}", path.display()))?;
    let joints = parse_header_info(&bytes)
        .with_context(|| format!("{}", path.display()))?
        .joints;
    lfd_config::for_joint_count!(
        joints,
        replay_n(path, &bytes),
        unsupported_joint_count(joints).context(format!("{}: header", path.display()))
    )
}

/// Runs `lfdctl replay`; returns whether every answer matched.
pub fn run(args: &ReplayArgs) -> anyhow::Result<bool> {
    let path = find_log(&args.path)?;
    let report = replay_file(&path)?;
    if args.json {
        println!("{}", report.json(&path));
    } else {
        println!(
            "{}: {} ticks, {} inputs of a {}-joint arm replayed through the loop core (written by {})",
            path.display(),
            report.ticks,
            report.entries,
            report.joints,
            report.writer
        );
        match &report.first_mismatch {
            None => println!("every tick reproduced bit for bit: 0 mismatches"),
            Some(m) => println!(
                "{} mismatches; the first at tick {} (entry {}):\n  recorded {}\n  replayed {}",
                report.mismatches, m.tick, m.entry, m.recorded.1, m.replayed.1
            ),
        }
        for (tick, reason) in &report.faults {
            println!("safe stop at tick {tick}: {reason}");
        }
    }
    Ok(report.mismatches == 0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use lfd_config::{Config, for_joint_count};
    use lfd_loop::CoreSection;
    use lfd_loop::replay::{BlockEncoder, EntryCounter, LogHeader, encode_header};
    use lfd_loop::{JointVector, LoopCore, LoopInput, PlantSample};
    use lfd_model::RobotSection;

    /// A log of `ticks` ticks of the core of `config`'s `N`-joint arm holding at the neutral
    /// pose, as lfdd writes it.
    fn log<const N: usize>(config: &Config, ticks: u64) -> Result<Vec<u8>, String> {
        let model = config.robot.load_model::<N>(&config.source).unwrap();
        let params = config.core_params(&model).unwrap();
        let neutral = config.robot.neutral_for(&model, &config.source).unwrap();
        let mut core = LoopCore::new(params).unwrap();
        let (mut counter, mut blocks) = (EntryCounter::default(), BlockEncoder::default());
        let plant = PlantSample {
            q_rad: JointVector::from(neutral),
            qdot_rad_s: JointVector::zeros(),
        };
        for tick in 0..ticks {
            let input = LoopInput::Tick {
                tick,
                now_ns: tick * params.period_ns,
                plant: Some(plant),
                overrun: false,
            };
            let effect = core.apply(&input);
            blocks.push(&counter.entry(input, core.recorded(&effect)));
        }
        let header = LogHeader {
            writer: format!("test {N}"),
            params,
        };
        Ok([encode_header(&header), blocks.take_block()].concat())
    }

    #[test]
    fn replays_logs_of_any_joint_count() {
        let dir = std::env::temp_dir().join(format!("lfdctl-replay-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        for preset in ["ur5", "panda"] {
            let config = Config::load_for(None, Some(preset)).unwrap();
            let n = config.robot.joint_count();
            let bytes = for_joint_count!(n, log(&config, 300), format!("{n}")).unwrap();
            let path = dir.join(format!("{preset}.lfdlog"));
            std::fs::write(&path, bytes).unwrap();
            let r = replay_file(&path).unwrap();
            assert_eq!((r.joints, r.ticks, r.mismatches), (n, 300, 0), "{preset}");
            assert_eq!(r.writer, format!("test {n}"));
            assert_eq!(r.json(&path)["joint_count"], n);
        }
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
