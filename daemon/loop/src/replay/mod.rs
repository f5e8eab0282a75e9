//! Deterministic replay: the inputs a [`LoopCore`] consumed, logged with what it answered, fed
//! again through a core built from the same parameters.
//!
//! The core is a pure function of its parameters and its inputs (no clock, no randomness, no
//! I/O), so a replay of a complete log reproduces every tick's torque bit for bit; a mismatch
//! means the code or the parameters differ from the run that wrote the log. [`format`] is the
//! file format, [`codec`] its byte encoding. A log records the joint count of the core that
//! wrote it: [`parse_header_info`] reads it, so a caller can pick the `N` to parse the log at.

pub mod codec;
pub mod format;

pub use format::{
    BlockEncoder, EntryCounter, FORMAT_VERSION, HeaderInfo, LogEntry, LogError, LogHeader, MAGIC,
    ReplayLog, encode_header, parse_header_info, parse_log,
};

use lfd_control::ParamError;

/// File name of a run's log in a daemon's state directory (lfdd writes it, `lfdctl replay`
/// looks for it).
pub const LOG_FILE_NAME: &str = "replay.lfdlog";

use crate::codes::FaultReason;
use crate::core::{CoreParams, LoopCore};
use crate::input::{LoopInput, Recorded};
use crate::safety::Transition;

/// The first entry whose replayed answer differs from the recorded one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mismatch<const N: usize> {
    /// The loop's tick (of the tick entry, or the tick a setpoint was offered at).
    pub tick: u64,
    /// Index of the entry in the log.
    pub entry: usize,
    /// What the log says the core answered.
    pub recorded: Recorded<N>,
    /// What the replayed core answered.
    pub replayed: Recorded<N>,
}

/// A SafeStop the replayed core entered.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SafeStopEvent {
    /// Its tick.
    pub tick: u64,
    /// Its reason.
    pub reason: FaultReason,
}

/// What a replay found.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayReport<const N: usize> {
    /// Tick entries replayed.
    pub ticks: u64,
    /// Entries replayed (ticks and the inputs between them).
    pub entries: u64,
    /// Entries whose answer differed.
    pub mismatches: u64,
    /// The first of them.
    pub first_mismatch: Option<Mismatch<N>>,
    /// Every SafeStop of the replayed core, in order.
    pub faults: Vec<SafeStopEvent>,
}

/// Replays `log` through a core built from `params` (normally `log.header.params`). Both are
/// for the same `N`: [`parse_log`] refuses a log recorded for another joint count.
pub fn replay<const N: usize>(
    log: &ReplayLog<N>,
    params: &CoreParams<N>,
) -> Result<ReplayReport<N>, ParamError> {
    let mut core = LoopCore::new(*params)?;
    let mut report = ReplayReport {
        ticks: 0,
        entries: 0,
        mismatches: 0,
        first_mismatch: None,
        faults: Vec::new(),
    };
    for (i, entry) in log.entries.iter().enumerate() {
        let effect = core.apply(&entry.input);
        let replayed = core.recorded(&effect);
        let tick = match entry.input {
            LoopInput::Tick { tick, .. } => {
                report.ticks += 1;
                tick
            }
            LoopInput::Setpoint { now_tick, .. } => now_tick,
            _ => core.counters().ticks,
        };
        if let Some(out) = effect.tick()
            && let Transition::SafeStop(reason) = out.transition
        {
            report.faults.push(SafeStopEvent { tick, reason });
        }
        report.entries += 1;
        if !replayed.bit_equal(&entry.recorded) {
            report.mismatches += 1;
            report.first_mismatch.get_or_insert(Mismatch {
                tick,
                entry: i,
                recorded: entry.recorded,
                replayed,
            });
        }
    }
    Ok(report)
}
