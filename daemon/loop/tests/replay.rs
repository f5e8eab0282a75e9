//! Deterministic replay: a run recorded through `LoopCore::apply` replays bit for bit, a
//! changed gain is caught at the first tick it changes the torque, and damaged logs are refused
//! with the byte offset.

mod common;

use common::{PERIOD_NS, ToyPlant, core, neutral, params};
use lfd_loop::replay::{
    BlockEncoder, EntryCounter, FORMAT_VERSION, LogEntry, LogError, LogHeader, encode_header,
    parse_log, replay,
};
use lfd_loop::{LoopEffect, LoopInput, Reference};

const W0: usize = 4;

/// A recorded run and what the test learned while recording it.
struct Recording {
    entries: Vec<LogEntry>,
    /// The first tick whose torque on w0 depends on K_p2 (controller ran, e2 ≠ 0, unsaturated).
    first_k_p2_tick: Option<u64>,
}

fn setpoint(t_s: f64) -> Reference {
    let w = std::f64::consts::PI;
    let mut r = Reference::at_rest(neutral());
    r.q_rad[W0] = 0.2 * (w * t_s).sin();
    r.qdot_rad_s[W0] = 0.2 * w * (w * t_s).cos();
    r.qddot_rad_s2[W0] = -0.2 * w * w * (w * t_s).sin();
    r
}

/// 1.5 s: waiting, holding, tracking a stream 3 ticks ahead, a refused reset, a stats reset,
/// a lost plant for a few ticks, a controlled stop.
fn record() -> Recording {
    let mut core = core();
    let mut plant = ToyPlant::new(neutral());
    let mut counter = EntryCounter::default();
    let mut entries = Vec::new();
    let mut first_k_p2_tick = None;
    let mut apply = |core: &mut lfd_loop::LoopCore, input: LoopInput| {
        let effect = core.apply(&input);
        entries.push(counter.entry(input, core.recorded(&effect)));
        effect
    };
    for k in 0..1500u64 {
        if k == 300 {
            apply(&mut core, LoopInput::Reset);
        }
        if k == 400 {
            apply(&mut core, LoopInput::ResetTimingCounters);
        }
        if k >= 1400 {
            apply(&mut core, LoopInput::Hold);
        } else if k >= 100 {
            for due in k.max(101)..=k + 3 {
                if k == 100 || due == k + 3 {
                    let t = (due - 101) as f64 * 1e-3;
                    apply(
                        &mut core,
                        LoopInput::Setpoint {
                            due_tick: due,
                            reference: setpoint(t),
                            last_of_motion: false,
                            now_tick: k,
                        },
                    );
                }
            }
        }
        let answered = !(700..705).contains(&k);
        let input = LoopInput::Tick {
            tick: k,
            now_ns: k * PERIOD_NS,
            plant: answered.then(|| plant.sample()),
            overrun: false,
        };
        let LoopEffect::Tick(out) = apply(&mut core, input) else {
            unreachable!()
        };
        if let Some(c) = out.control
            && c.e2_rad_s[W0] != 0.0
            && !c.saturated[W0]
        {
            first_k_p2_tick.get_or_insert(k);
        }
        plant.step(&out.tau_nm, out.brake);
    }
    Recording {
        entries,
        first_k_p2_tick,
    }
}

/// The log's bytes, the entries split over blocks of `per_block` entries.
fn encode(entries: &[LogEntry], per_block: usize) -> Vec<u8> {
    let mut bytes = encode_header(&LogHeader {
        writer: "test".into(),
        params: params(),
    });
    let mut blocks = BlockEncoder::default();
    for chunk in entries.chunks(per_block) {
        for e in chunk {
            blocks.push(e);
        }
        bytes.extend(blocks.take_block());
    }
    bytes
}

#[test]
fn a_recorded_run_replays_bit_for_bit() {
    let rec = record();
    let bytes = encode(&rec.entries, 97);
    let log = parse_log(&bytes).unwrap();
    assert_eq!(log.header.params, params(), "parameters survive the header");
    assert_eq!(log.entries, rec.entries);
    let report = replay(&log, &log.header.params).unwrap();
    assert_eq!(report.ticks, 1500);
    assert_eq!(report.entries, rec.entries.len() as u64);
    assert_eq!(report.mismatches, 0, "{:?}", report.first_mismatch);
    // The five silent ticks are shorter than the plant timeout: no fault to report.
    assert!(report.faults.is_empty(), "{:?}", report.faults);
}

#[test]
fn a_changed_gain_is_a_mismatch_at_the_first_tick_it_changes_the_torque() {
    let rec = record();
    let expected = rec.first_k_p2_tick.expect("the controller ran with e2 ≠ 0");
    let log = parse_log(&encode(&rec.entries, 256)).unwrap();
    let mut changed = log.header.params;
    changed.controller.k_p2[W0] *= 1.5;
    let report = replay(&log, &changed).unwrap();
    let m = report.first_mismatch.expect("the change is detected");
    assert_eq!(m.tick, expected);
    assert!(report.mismatches > 100, "{} mismatches", report.mismatches);
    let (lfd_loop::Recorded::Tick { tau_nm: a, .. }, lfd_loop::Recorded::Tick { tau_nm: b, .. }) =
        (m.recorded, m.replayed)
    else {
        panic!("first mismatch is not a tick: {m:?}")
    };
    assert_ne!(a[W0], b[W0]);
    for j in (0..7).filter(|&j| j != W0) {
        assert_eq!(
            a[j].to_bits(),
            b[j].to_bits(),
            "joint {j} unchanged at that tick"
        );
    }
}

#[test]
fn a_truncated_log_names_the_offset_of_the_incomplete_block() {
    let rec = record();
    let bytes = encode(&rec.entries, 200);
    let header_len = encode_header(&LogHeader {
        writer: "test".into(),
        params: params(),
    })
    .len();
    // Block starts, from the framing.
    let mut starts = vec![];
    let mut at = header_len;
    while at < bytes.len() {
        starts.push(at);
        at += 8 + u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    }
    assert!(starts.len() > 5);
    for cut in (1..bytes.len()).step_by(bytes.len() / 300) {
        match parse_log(&bytes[..cut]) {
            Err(LogError::Truncated { offset, .. }) => {
                let offset = offset as usize;
                if cut < header_len {
                    assert_eq!(offset, 0, "cut {cut}");
                } else {
                    let block = *starts.iter().rfind(|&&s| s <= cut).unwrap();
                    assert_eq!(offset, block, "cut {cut}");
                }
            }
            Ok(log) => {
                // Cut exactly at a block boundary: a shorter, valid log.
                assert!(starts.contains(&cut), "cut {cut} parsed");
                assert!(log.entries.len() < rec.entries.len());
            }
            Err(e) => panic!("cut {cut}: {e}"),
        }
    }
    let e = parse_log(&bytes[..starts[3] + 20]).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!("truncated at byte offset {}: incomplete block", starts[3])
    );
}

#[test]
fn a_corrupted_byte_is_refused_with_its_block() {
    let rec = record();
    let mut bytes = encode(&rec.entries, 200);
    let header_len = bytes.len() - {
        let mut rest = BlockEncoder::default();
        rec.entries
            .chunks(200)
            .map(|c| {
                c.iter().for_each(|e| rest.push(e));
                rest.take_block().len()
            })
            .sum::<usize>()
    };
    let second = header_len
        + 8
        + u32::from_le_bytes(bytes[header_len..header_len + 4].try_into().unwrap()) as usize;
    bytes[second + 100] ^= 0x40;
    match parse_log(&bytes) {
        Err(LogError::Corrupt { offset, what }) => {
            assert_eq!(offset as usize, second);
            assert!(what.contains("checksum"), "{what}");
        }
        other => panic!("{other:?}"),
    }
    // The header has its own checksum.
    let mut bytes = encode(&rec.entries, 200);
    bytes[30] ^= 1;
    assert!(matches!(
        parse_log(&bytes),
        Err(LogError::Corrupt { offset: 0, .. })
    ));
}

#[test]
fn another_format_version_or_file_is_refused_by_name() {
    let rec = record();
    let mut bytes = encode(&rec.entries[..50], 50);
    bytes[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    let e = parse_log(&bytes).unwrap_err();
    assert_eq!(
        e,
        LogError::UnsupportedVersion {
            found: FORMAT_VERSION + 1
        }
    );
    assert!(
        e.to_string().contains(&format!(
            "format version {} is not supported",
            FORMAT_VERSION + 1
        )),
        "{e}"
    );
    assert_eq!(
        parse_log(b"t_s,tick,state\n0.0,1,holding\n").unwrap_err(),
        LogError::NotAReplayLog
    );
}

#[test]
fn a_dropped_input_is_a_gap_not_a_silent_skip() {
    let rec = record();
    let mut entries = rec.entries.clone();
    let i = entries
        .iter()
        .position(|e| matches!(e.input, LoopInput::Setpoint { now_tick: 500, .. }))
        .unwrap();
    entries.remove(i);
    match parse_log(&encode(&entries, 300)) {
        Err(LogError::Gap {
            tick,
            expected,
            found,
            ..
        }) => {
            assert_eq!(tick, 500);
            assert_eq!((expected, found), (1, 0));
        }
        other => panic!("{other:?}"),
    }
}
