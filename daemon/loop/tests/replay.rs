//! Deterministic replay: a run recorded through `LoopCore::apply` replays bit for bit, a
//! changed gain is caught at the first tick it changes the torque, damaged logs are refused
//! with the byte offset, and a log is read only at the joint count it was recorded for — on
//! Baxter's 7 joints, the UR5's 6 and a synthetic 3-joint arm.

mod common;

use common::{Arm, PERIOD_NS, baxter, three_joint, ur5};
use lfd_loop::replay::{
    BlockEncoder, EntryCounter, FORMAT_VERSION, HeaderInfo, LogEntry, LogError, LogHeader,
    ReplayReport, encode_header, parse_header_info, parse_log, replay,
};
use lfd_loop::{LoopCore, LoopEffect, LoopInput, Recorded};

/// A recorded run and what the test learned while recording it.
struct Recording<const N: usize> {
    entries: Vec<LogEntry<N>>,
    /// The first tick whose torque on the moved joint depends on K_p2 (controller ran, e2 ≠ 0,
    /// unsaturated).
    first_k_p2_tick: Option<u64>,
}

/// 1.5 s: waiting, holding, tracking a stream 3 ticks ahead, a refused reset, a stats reset,
/// a lost plant for a few ticks, a controlled stop.
fn record<const N: usize>(arm: &Arm<N>) -> Recording<N> {
    let mut core = arm.core();
    let mut plant = arm.plant();
    let mut counter = EntryCounter::default();
    let mut entries = Vec::new();
    let mut first_k_p2_tick = None;
    let mut apply = |core: &mut LoopCore<N>, input: LoopInput<N>| {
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
                            reference: arm.setpoint(t),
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
            && c.e2_rad_s[arm.moved] != 0.0
            && !c.saturated[arm.moved]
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

fn header<const N: usize>(arm: &Arm<N>) -> Vec<u8> {
    encode_header(&LogHeader {
        writer: "test".into(),
        params: arm.params,
    })
}

/// The log's bytes, the entries split over blocks of `per_block` entries.
fn encode<const N: usize>(arm: &Arm<N>, entries: &[LogEntry<N>], per_block: usize) -> Vec<u8> {
    let mut bytes = header(arm);
    let mut blocks = BlockEncoder::default();
    for chunk in entries.chunks(per_block) {
        for e in chunk {
            blocks.push(e);
        }
        bytes.extend(blocks.take_block());
    }
    bytes
}

/// Runs `check` on every test arm.
macro_rules! on_every_arm {
    ($check:ident) => {
        $check(&baxter());
        $check(&ur5());
        $check(&three_joint());
    };
}

fn replays_bit_for_bit<const N: usize>(arm: &Arm<N>) {
    let name = arm.name;
    let rec = record(arm);
    let bytes = encode(arm, &rec.entries, 97);
    assert_eq!(
        parse_header_info(&bytes).unwrap(),
        HeaderInfo {
            joints: N,
            writer: "test".into()
        }
    );
    let log = parse_log::<N>(&bytes).unwrap();
    assert_eq!(
        log.header.params, arm.params,
        "{name}: parameters survive the header"
    );
    assert_eq!(log.entries, rec.entries);
    let report = replay(&log, &log.header.params).unwrap();
    assert_eq!(report.ticks, 1500);
    assert_eq!(report.entries, rec.entries.len() as u64);
    assert_eq!(report.mismatches, 0, "{name}: {:?}", report.first_mismatch);
    // The five silent ticks are shorter than the plant timeout: no fault to report.
    assert!(report.faults.is_empty(), "{name}: {:?}", report.faults);
}

#[test]
fn a_recorded_run_replays_bit_for_bit() {
    on_every_arm!(replays_bit_for_bit);
}

fn changed_gain_is_a_mismatch<const N: usize>(arm: &Arm<N>) {
    let name = arm.name;
    let j = arm.moved;
    let rec = record(arm);
    let expected = rec.first_k_p2_tick.expect("the controller ran with e2 ≠ 0");
    let log = parse_log::<N>(&encode(arm, &rec.entries, 256)).unwrap();
    let mut changed = log.header.params;
    changed.controller.k_p2[j] *= 1.5;
    let report = replay(&log, &changed).unwrap();
    let m = report.first_mismatch.expect("the change is detected");
    assert_eq!(m.tick, expected, "{name}");
    assert!(
        report.mismatches > 100,
        "{name}: {} mismatches",
        report.mismatches
    );
    let (Recorded::Tick { tau_nm: a, .. }, Recorded::Tick { tau_nm: b, .. }) =
        (m.recorded, m.replayed)
    else {
        panic!("{name}: first mismatch is not a tick: {m:?}")
    };
    assert_ne!(a[j], b[j]);
    for i in (0..N).filter(|&i| i != j) {
        assert_eq!(
            a[i].to_bits(),
            b[i].to_bits(),
            "{name}: joint {i} unchanged at that tick"
        );
    }
}

#[test]
fn a_changed_gain_is_a_mismatch_at_the_first_tick_it_changes_the_torque() {
    on_every_arm!(changed_gain_is_a_mismatch);
}

/// A log is parsed at the joint count its header names and refused at any other, before any
/// of its parameters are decoded; a caller dispatches on [`parse_header_info`].
#[test]
fn a_log_is_read_only_at_its_own_joint_count() {
    let arm7 = baxter();
    let arm6 = ur5();
    let arm3 = three_joint();
    let rec7 = record(&arm7);
    let rec6 = record(&arm6);
    let rec3 = record(&arm3);
    let logs = [
        encode(&arm7, &rec7.entries, 300),
        encode(&arm6, &rec6.entries, 300),
        encode(&arm3, &rec3.entries, 300),
    ];
    assert_eq!(
        parse_log::<6>(&logs[0]).unwrap_err(),
        LogError::JointCount {
            logged: 7,
            expected: 6
        }
    );
    let e = parse_log::<7>(&logs[2]).unwrap_err();
    assert_eq!(
        e.to_string(),
        "the replay log was recorded for a 3-joint arm, not the 7-joint arm it is read for"
    );
    /// What `lfdctl replay` does with a log of unknown arm: read the joint count, then parse
    /// and replay at it.
    fn replay_any(bytes: &[u8]) -> (usize, u64) {
        fn at<const N: usize>(bytes: &[u8]) -> ReplayReport<N> {
            let log = parse_log::<N>(bytes).unwrap();
            replay(&log, &log.header.params).unwrap()
        }
        let joints = parse_header_info(bytes).unwrap().joints;
        let mismatches = match joints {
            7 => at::<7>(bytes).mismatches,
            6 => at::<6>(bytes).mismatches,
            3 => at::<3>(bytes).mismatches,
            n => panic!("no test arm has {n} joints"),
        };
        (joints, mismatches)
    }
    assert_eq!(
        logs.each_ref().map(|b| replay_any(b)),
        [(7, 0), (6, 0), (3, 0)]
    );
    // The joint count is covered by the header's checksum: changed, it is corruption.
    let mut bytes = logs[1].clone();
    bytes[16] = 7;
    assert!(matches!(
        parse_header_info(&bytes),
        Err(LogError::Corrupt { offset: 0, .. })
    ));
}

#[test]
fn a_truncated_log_names_the_offset_of_the_incomplete_block() {
    let arm = baxter();
    let rec = record(&arm);
    let bytes = encode(&arm, &rec.entries, 200);
    let header_len = header(&arm).len();
    // Block starts, from the framing.
    let mut starts = vec![];
    let mut at = header_len;
    while at < bytes.len() {
        starts.push(at);
        at += 8 + u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
    }
    assert!(starts.len() > 5);
    for cut in (1..bytes.len()).step_by(bytes.len() / 300) {
        match parse_log::<7>(&bytes[..cut]) {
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
    let e = parse_log::<7>(&bytes[..starts[3] + 20]).unwrap_err();
    assert_eq!(
        e.to_string(),
        format!("truncated at byte offset {}: incomplete block", starts[3])
    );
}

#[test]
fn a_corrupted_byte_is_refused_with_its_block() {
    let arm = baxter();
    let rec = record(&arm);
    let mut bytes = encode(&arm, &rec.entries, 200);
    let header_len = header(&arm).len();
    let second = header_len
        + 8
        + u32::from_le_bytes(bytes[header_len..header_len + 4].try_into().unwrap()) as usize;
    bytes[second + 100] ^= 0x40;
    match parse_log::<7>(&bytes) {
        Err(LogError::Corrupt { offset, what }) => {
            assert_eq!(offset as usize, second);
            assert!(what.contains("checksum"), "{what}");
        }
        other => panic!("{other:?}"),
    }
    // The header has its own checksum.
    let mut bytes = encode(&arm, &rec.entries, 200);
    bytes[30] ^= 1;
    assert!(matches!(
        parse_log::<7>(&bytes),
        Err(LogError::Corrupt { offset: 0, .. })
    ));
}

#[test]
fn another_format_version_or_file_is_refused_by_name() {
    let arm = baxter();
    let rec = record(&arm);
    let mut bytes = encode(&arm, &rec.entries[..50], 50);
    bytes[8..12].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    let e = parse_log::<7>(&bytes).unwrap_err();
    assert_eq!(
        e,
        LogError::UnsupportedVersion {
            found: FORMAT_VERSION + 1
        }
    );
    assert_eq!(parse_header_info(&bytes).unwrap_err(), e);
    assert!(
        e.to_string().contains(&format!(
            "format version {} is not supported",
            FORMAT_VERSION + 1
        )),
        "{e}"
    );
    assert_eq!(
        parse_log::<7>(b"t_s,tick,state\n0.0,1,holding\n").unwrap_err(),
        LogError::NotAReplayLog
    );
}

#[test]
fn a_dropped_input_is_a_gap_not_a_silent_skip() {
    let arm = three_joint();
    let rec = record(&arm);
    let mut entries = rec.entries.clone();
    let i = entries
        .iter()
        .position(|e| matches!(e.input, LoopInput::Setpoint { now_tick: 500, .. }))
        .unwrap();
    entries.remove(i);
    match parse_log::<3>(&encode(&arm, &entries, 300)) {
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
