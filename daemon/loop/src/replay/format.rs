//! The replay log's file format.
//!
//! ```text
//! header   magic "lfdlog\0\0" (8 bytes) · format version u32 · body length u32 · body · CRC-32 of body u32
//!          body: joint count N u16 · writer (u16 length + UTF-8) · the core's parameters
//!                (codec::encode_params, N values per per-joint field)
//! blocks   payload length u32 · CRC-32 of payload u32 · payload: entries, back to back
//! entry    tag u8 · the input's fields · what the core answered
//! ```
//!
//! Everything is little-endian, `f64` by bit pattern. A block is written whole or, when a
//! process dies mid-write, is the last thing in the file: a reader names the byte offset of the
//! first block that is short or whose checksum fails. Each tick entry counts the inputs
//! recorded since the previous tick, so an entry the recorder dropped is detected, not skipped.
//! Joint vectors carry N values; a reader parses a log at the N its header names (found by
//! [`parse_header_info`]) and refuses it at any other.

use crate::Reference;
use crate::codes::{ControlReplyReason, SetpointRejectReason};
use crate::core::CoreParams;
use crate::input::{LoopInput, Recorded};
use crate::replay::codec::{DecodeError, Decoder, Encoder, decode_params, encode_params};

/// The first eight bytes of every replay log.
pub const MAGIC: [u8; 8] = *b"lfdlog\0\0";
/// The format version this build writes and reads.
pub const FORMAT_VERSION: u32 = 3;
/// Largest block payload a reader accepts (writers flush far below this).
pub const MAX_BLOCK_BYTES: u32 = 64 << 20;

const TAG_SETPOINT: u8 = 1;
const TAG_RESET: u8 = 2;
const TAG_HOLD: u8 = 3;
const TAG_RESET_COUNTERS: u8 = 4;
const TAG_TICK: u8 = 5;

const TICK_OVERRUN: u8 = 1;
const TICK_PLANT: u8 = 2;
const TICK_PUBLISH: u8 = 4;
const TICK_BRAKE: u8 = 8;

/// One recorded input with the core's answer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogEntry<const N: usize> {
    /// What the core consumed.
    pub input: LoopInput<N>,
    /// What it answered (for a tick: what lfdd published).
    pub recorded: Recorded<N>,
    /// For ticks: inputs recorded since the previous tick (the recorder's own check).
    pub inputs_before: u16,
}

/// What the header says (its joint count is `N`).
#[derive(Debug, Clone, PartialEq)]
pub struct LogHeader<const N: usize> {
    /// Who wrote the log, e.g. `lfdd 0.1.0 prefix lfd`.
    pub writer: String,
    /// The parameters the core was built from.
    pub params: CoreParams<N>,
}

/// The part of a header that does not depend on the joint count: what a caller reads to pick
/// the `N` to [`parse_log`] at.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HeaderInfo {
    /// The joint count of the core that wrote the log.
    pub joints: usize,
    /// Who wrote the log.
    pub writer: String,
}

/// Why a log could not be read.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum LogError {
    /// The file does not start with [`MAGIC`].
    NotAReplayLog,
    /// Written by another format version.
    UnsupportedVersion {
        /// The file's version.
        found: u32,
    },
    /// The file ends inside the header or a block.
    Truncated {
        /// Byte offset where the incomplete part starts.
        offset: u64,
        /// What was being read.
        what: &'static str,
    },
    /// A checksum failed or a value is invalid.
    Corrupt {
        /// Byte offset of the block (or header) concerned, or of the bad value.
        offset: u64,
        /// What is wrong.
        what: String,
    },
    /// The log was recorded by a core for another number of joints than it is read at.
    JointCount {
        /// The joint count in the log's header.
        logged: usize,
        /// The joint count it was read at.
        expected: usize,
    },
    /// Inputs are missing before a tick (the recorder fell behind and dropped some).
    Gap {
        /// Byte offset of the tick entry.
        offset: u64,
        /// Its tick.
        tick: u64,
        /// Inputs the loop recorded before it.
        expected: u16,
        /// Inputs found in the log.
        found: u16,
    },
}

impl std::fmt::Display for LogError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LogError::NotAReplayLog => write!(
                f,
                "not an lfd replay log (the file does not start with \"lfdlog\")"
            ),
            LogError::UnsupportedVersion { found } => write!(
                f,
                "replay log format version {found} is not supported (this build reads version \
                 {FORMAT_VERSION})"
            ),
            LogError::JointCount { logged, expected } => write!(
                f,
                "the replay log was recorded for a {logged}-joint arm, not the {expected}-joint \
                 arm it is read for"
            ),
            LogError::Truncated { offset, what } => {
                write!(f, "truncated at byte offset {offset}: incomplete {what}")
            }
            LogError::Corrupt { offset, what } => {
                write!(f, "corrupt at byte offset {offset}: {what}")
            }
            LogError::Gap {
                offset,
                tick,
                expected,
                found,
            } => write!(
                f,
                "gap at byte offset {offset}: tick {tick} followed {expected} input(s), the log \
                 holds {found} (the recorder dropped entries)"
            ),
        }
    }
}

impl std::error::Error for LogError {}

/// The header's bytes.
pub fn encode_header<const N: usize>(header: &LogHeader<N>) -> Vec<u8> {
    let mut body = Encoder::default();
    // Every N a core is built for is far below 2^16 joints (lfd-ipc's messages carry at most
    // a handful).
    body.u16(u16::try_from(N).expect("joint count below 2^16"));
    let writer = header.writer.as_bytes();
    let len = writer.len().min(usize::from(u16::MAX));
    body.u16(len as u16);
    body.bytes.extend_from_slice(&writer[..len]);
    encode_params(&mut body, &header.params);
    let mut out = Encoder::default();
    out.bytes.extend_from_slice(&MAGIC);
    out.u32(FORMAT_VERSION);
    out.u32(body.bytes.len() as u32);
    let crc = crc32fast::hash(&body.bytes);
    out.bytes.extend_from_slice(&body.bytes);
    out.u32(crc);
    out.bytes
}

fn encode_reference<const N: usize>(e: &mut Encoder, r: &Reference<N>) {
    e.joints(&r.q_rad);
    e.joints(&r.qdot_rad_s);
    e.joints(&r.qddot_rad_s2);
}

/// Appends `entry` to a block payload.
pub fn encode_entry<const N: usize>(e: &mut Encoder, entry: &LogEntry<N>) {
    match (&entry.input, &entry.recorded) {
        (
            LoopInput::Setpoint {
                due_tick,
                reference,
                last_of_motion,
                now_tick,
            },
            Recorded::Setpoint(r),
        ) => {
            e.u8(TAG_SETPOINT);
            e.u64(*due_tick);
            e.u64(*now_tick);
            e.bool(*last_of_motion);
            encode_reference(e, reference);
            e.answer(*r);
        }
        (LoopInput::Reset, Recorded::Reset(r)) => {
            e.u8(TAG_RESET);
            e.answer(*r);
        }
        (LoopInput::Hold, _) => e.u8(TAG_HOLD),
        (LoopInput::ResetTimingCounters, _) => e.u8(TAG_RESET_COUNTERS),
        (
            LoopInput::Tick {
                tick,
                now_ns,
                plant,
                overrun,
            },
            Recorded::Tick {
                state,
                fault,
                publish,
                brake,
                tau_nm,
            },
        ) => {
            e.u8(TAG_TICK);
            e.u64(*tick);
            e.u64(*now_ns);
            let mut flags = 0;
            for (set, bit) in [
                (*overrun, TICK_OVERRUN),
                (plant.is_some(), TICK_PLANT),
                (*publish, TICK_PUBLISH),
                (*brake, TICK_BRAKE),
            ] {
                if set {
                    flags |= bit;
                }
            }
            e.u8(flags);
            e.u16(entry.inputs_before);
            if let Some(p) = plant {
                e.joints(&p.q_rad);
                e.joints(&p.qdot_rad_s);
            }
            e.u32(state.code());
            e.u32(fault.code());
            e.f64s(tau_nm);
        }
        // An input paired with another input's answer is a recorder bug: tag 0 makes every
        // reader refuse the log at this entry rather than replay a wrong pairing.
        (LoopInput::Setpoint { .. }, _) | (LoopInput::Reset, _) | (LoopInput::Tick { .. }, _) => {
            e.u8(0)
        }
    }
}

fn decode_reference<const N: usize>(d: &mut Decoder<'_>) -> Result<Reference<N>, DecodeError> {
    Ok(Reference {
        q_rad: d.joints()?,
        qdot_rad_s: d.joints()?,
        qddot_rad_s2: d.joints()?,
    })
}

fn decode_entry<const N: usize>(d: &mut Decoder<'_>) -> Result<LogEntry<N>, DecodeError> {
    let at = d.position();
    let tag = d.u8()?;
    let plain = |input, recorded| LogEntry {
        input,
        recorded,
        inputs_before: 0,
    };
    Ok(match tag {
        TAG_SETPOINT => {
            let due_tick = d.u64()?;
            let now_tick = d.u64()?;
            let last_of_motion = d.bool()?;
            let reference = decode_reference(d)?;
            let r = d.answer("a setpoint answer code", SetpointRejectReason::try_from)?;
            plain(
                LoopInput::Setpoint {
                    due_tick,
                    reference,
                    last_of_motion,
                    now_tick,
                },
                Recorded::Setpoint(r),
            )
        }
        TAG_RESET => {
            let r = d.answer("a reset answer code", ControlReplyReason::try_from)?;
            plain(LoopInput::Reset, Recorded::Reset(r))
        }
        TAG_HOLD => plain(LoopInput::Hold, Recorded::Done),
        TAG_RESET_COUNTERS => plain(LoopInput::ResetTimingCounters, Recorded::Done),
        TAG_TICK => {
            let tick = d.u64()?;
            let now_ns = d.u64()?;
            let flags_at = d.position();
            let flags = d.u8()?;
            if flags & !(TICK_OVERRUN | TICK_PLANT | TICK_PUBLISH | TICK_BRAKE) != 0 {
                return Err(DecodeError::Invalid {
                    at: flags_at,
                    what: "tick flags",
                    value: u64::from(flags),
                });
            }
            let inputs_before = d.u16()?;
            let plant = if flags & TICK_PLANT != 0 {
                Some(crate::core::PlantSample {
                    q_rad: d.joints()?,
                    qdot_rad_s: d.joints()?,
                })
            } else {
                None
            };
            let state = d.state()?;
            let fault = d.fault()?;
            let tau_nm = d.f64s::<N>()?;
            LogEntry {
                input: LoopInput::Tick {
                    tick,
                    now_ns,
                    plant,
                    overrun: flags & TICK_OVERRUN != 0,
                },
                recorded: Recorded::Tick {
                    state,
                    fault,
                    publish: flags & TICK_PUBLISH != 0,
                    brake: flags & TICK_BRAKE != 0,
                    tau_nm,
                },
                inputs_before,
            }
        }
        v => {
            return Err(DecodeError::Invalid {
                at,
                what: "an entry tag (1–5)",
                value: u64::from(v),
            });
        }
    })
}

/// A whole log, read and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayLog<const N: usize> {
    /// The header.
    pub header: LogHeader<N>,
    /// Every entry, in the order the core consumed them.
    pub entries: Vec<LogEntry<N>>,
}

fn corrupt(offset: u64, base: usize, e: DecodeError, within: &str) -> LogError {
    match e {
        DecodeError::Truncated { at, .. } => LogError::Corrupt {
            offset: offset + (base + at) as u64,
            what: format!("{within} ends inside a value"),
        },
        DecodeError::Invalid { at, what, value } => LogError::Corrupt {
            offset: offset + (base + at) as u64,
            what: format!("{within}: {value} is not {what}"),
        },
    }
}

fn truncated(offset: usize, what: &'static str) -> LogError {
    LogError::Truncated {
        offset: offset as u64,
        what,
    }
}

/// The header's checked body and the offset of the first block.
fn header_body(bytes: &[u8]) -> Result<(&[u8], usize), LogError> {
    if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
        if bytes.len() < MAGIC.len() && MAGIC.starts_with(bytes) {
            return Err(truncated(0, "header"));
        }
        return Err(LogError::NotAReplayLog);
    }
    let mut d = Decoder::new(bytes);
    d.u64().expect("magic checked");
    let version = d.u32().map_err(|_| truncated(8, "header"))?;
    if version != FORMAT_VERSION {
        return Err(LogError::UnsupportedVersion { found: version });
    }
    let body_len = d.u32().map_err(|_| truncated(8, "header"))? as usize;
    let body_start = HEADER_BODY_START;
    let body_end = body_start + body_len;
    if bytes.len() < body_end + 4 {
        return Err(truncated(0, "header"));
    }
    let body = &bytes[body_start..body_end];
    let crc = u32::from_le_bytes(bytes[body_end..body_end + 4].try_into().expect("4 bytes"));
    if crc32fast::hash(body) != crc {
        return Err(LogError::Corrupt {
            offset: 0,
            what: "the header's checksum does not match".to_owned(),
        });
    }
    Ok((body, body_end + 4))
}

/// Offset of the header's body: magic, version, body length.
const HEADER_BODY_START: usize = 16;

/// The joint count and writer at the start of the header's body.
fn decode_header_info(h: &mut Decoder<'_>) -> Result<HeaderInfo, DecodeError> {
    let joints = usize::from(h.u16()?);
    let len = usize::from(h.u16()?);
    let mut writer = Vec::with_capacity(len);
    for _ in 0..len {
        writer.push(h.u8()?);
    }
    Ok(HeaderInfo {
        joints,
        writer: String::from_utf8_lossy(&writer).into_owned(),
    })
}

/// Reads and checks a log's header only (magic, version, checksum) and returns its joint count
/// and writer, so a caller can choose the `N` to [`parse_log`] the log at.
pub fn parse_header_info(bytes: &[u8]) -> Result<HeaderInfo, LogError> {
    let (body, _) = header_body(bytes)?;
    decode_header_info(&mut Decoder::new(body))
        .map_err(|e| corrupt(0, HEADER_BODY_START, e, "header"))
}

/// Reads and checks a log from its bytes, for a core of `N` joints: a log whose header names
/// another joint count is refused with [`LogError::JointCount`].
pub fn parse_log<const N: usize>(bytes: &[u8]) -> Result<ReplayLog<N>, LogError> {
    let (body, blocks_start) = header_body(bytes)?;
    let mut h = Decoder::new(body);
    let info =
        decode_header_info(&mut h).map_err(|e| corrupt(0, HEADER_BODY_START, e, "header"))?;
    if info.joints != N {
        return Err(LogError::JointCount {
            logged: info.joints,
            expected: N,
        });
    }
    let params = decode_params(&mut h).map_err(|e| corrupt(0, HEADER_BODY_START, e, "header"))?;
    let header = LogHeader {
        writer: info.writer,
        params,
    };

    let mut entries = Vec::new();
    let mut at = blocks_start;
    let mut inputs_since_tick: u16 = 0;
    while at < bytes.len() {
        if bytes.len() < at + 8 {
            return Err(truncated(at, "block header"));
        }
        let len = u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"));
        let crc = u32::from_le_bytes(bytes[at + 4..at + 8].try_into().expect("4 bytes"));
        if len > MAX_BLOCK_BYTES {
            return Err(LogError::Corrupt {
                offset: at as u64,
                what: format!("block length {len} exceeds {MAX_BLOCK_BYTES}"),
            });
        }
        let start = at + 8;
        let end = start + len as usize;
        if bytes.len() < end {
            return Err(truncated(at, "block"));
        }
        let payload = &bytes[start..end];
        if crc32fast::hash(payload) != crc {
            return Err(LogError::Corrupt {
                offset: at as u64,
                what: "the block's checksum does not match".to_owned(),
            });
        }
        let mut d = Decoder::new(payload);
        while !d.is_empty() {
            let entry_at = d.position();
            let entry = decode_entry(&mut d).map_err(|e| corrupt(at as u64, 8, e, "entry"))?;
            if let LoopInput::Tick { tick, .. } = entry.input {
                if entry.inputs_before != inputs_since_tick {
                    return Err(LogError::Gap {
                        offset: (start + entry_at) as u64,
                        tick,
                        expected: entry.inputs_before,
                        found: inputs_since_tick,
                    });
                }
                inputs_since_tick = 0;
            } else {
                inputs_since_tick = inputs_since_tick.saturating_add(1);
            }
            entries.push(entry);
        }
        at = end;
    }
    Ok(ReplayLog { header, entries })
}

/// Numbers the inputs between ticks as the loop applies them, so each tick entry says how many
/// came before it — whether or not the recorder received them all.
#[derive(Debug, Clone, Copy, Default)]
pub struct EntryCounter {
    inputs_since_tick: u16,
}

impl EntryCounter {
    /// The log entry for `input`, which the core answered with `recorded`.
    pub fn entry<const N: usize>(
        &mut self,
        input: LoopInput<N>,
        recorded: Recorded<N>,
    ) -> LogEntry<N> {
        let inputs_before = if matches!(input, LoopInput::Tick { .. }) {
            std::mem::take(&mut self.inputs_since_tick)
        } else {
            self.inputs_since_tick = self.inputs_since_tick.saturating_add(1);
            0
        };
        LogEntry {
            input,
            recorded,
            inputs_before,
        }
    }
}

/// Collects entries into checksummed blocks; owns no file, so the format is testable alone.
#[derive(Debug, Default)]
pub struct BlockEncoder {
    payload: Encoder,
}

impl BlockEncoder {
    /// Adds one entry.
    pub fn push<const N: usize>(&mut self, entry: &LogEntry<N>) {
        encode_entry(&mut self.payload, entry);
    }

    /// Bytes waiting in the current block.
    pub fn pending_bytes(&self) -> usize {
        self.payload.bytes.len()
    }

    /// The framed block (length, checksum, payload) of everything pushed since the last call;
    /// empty when nothing was pushed.
    pub fn take_block(&mut self) -> Vec<u8> {
        if self.payload.bytes.is_empty() {
            return Vec::new();
        }
        let payload = std::mem::take(&mut self.payload.bytes);
        let mut out = Vec::with_capacity(payload.len() + 8);
        out.extend_from_slice(&(payload.len() as u32).to_le_bytes());
        out.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
        out.extend_from_slice(&payload);
        out
    }
}
