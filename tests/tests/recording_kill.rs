//! `lfd-foxglove record` cut by SIGKILL: the file is still readable, by a linear reader, up
//! to its last chunk (ended once a second), and lfdd keeps running.

mod recording;

use std::time::Duration;

use lfd_e2e::{Stack, wait_for};

#[test]
fn a_recording_killed_with_sigkill_reads_up_to_its_last_chunk() {
    let mut stack = Stack::holding("rec_kill");
    let out = stack.dir().join("killed.mcap");
    let out_arg = out.to_str().unwrap().to_owned();
    stack.spawn("lfd-foxglove", &["record", "--out", &out_arg]);
    // Several 256 KiB chunks: at 200 Hz a second of Baxter's samples is ~1 MB.
    let grown = wait_for(Duration::from_secs(30), || {
        let len = std::fs::metadata(&out).map_or(0, |m| m.len());
        (len > 1_500_000).then_some(len)
    });
    assert!(
        grown.is_some(),
        "the recording did not grow:\n{}",
        stack.log("lfd-foxglove")
    );
    let killed = stack.kill("lfd-foxglove").expect("recorder running");
    assert_eq!(
        std::os::unix::process::ExitStatusExt::signal(&killed),
        Some(libc::SIGKILL)
    );
    let bytes = std::fs::read(&out).unwrap();
    assert!(
        mcap::Summary::read(&bytes).is_err() || mcap::Summary::read(&bytes).unwrap().is_none(),
        "a killed recording has no summary"
    );
    let rec = recording::read_truncated(&out);
    eprintln!(
        "killed at {} bytes: {} joint states read before the cut",
        bytes.len(),
        rec.joint_states.len()
    );
    assert!(
        rec.joint_states.len() >= 150,
        "{} joint states before the cut",
        rec.joint_states.len()
    );
    recording::check_transforms(&rec);
    stack.assert_still_holding();
}

#[test]
fn a_full_disk_ends_the_recording_with_the_error_and_the_loop_runs_on() {
    let mut stack = Stack::holding("rec_full");
    // A file whose every write fails with ENOSPC, as on a full disk.
    let out = stack.dir().join("full.mcap");
    std::os::unix::fs::symlink("/dev/full", &out).unwrap();
    let out_arg = out.to_str().unwrap().to_owned();
    stack.spawn("lfd-foxglove", &["record", "--out", &out_arg]);
    let status = stack
        .wait_exit("lfd-foxglove", Duration::from_secs(20))
        .expect("the recorder gives up on a full disk");
    assert!(!status.success(), "{status}");
    let log = stack.log("lfd-foxglove");
    assert!(
        log.contains("No space left on device") && log.contains("full.mcap"),
        "the error names the file and the cause:\n{log}"
    );
    stack.assert_still_holding();
}
