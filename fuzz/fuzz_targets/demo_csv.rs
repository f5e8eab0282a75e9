//! Fuzz target: the demonstration CSV reader and the normalization learning applies to it.
//!
//! Any text must give a `Demo` or a `MotionError`; a parsed demonstration must normalize to
//! `Ok` or an error, never panic (zero or negative durations, repeated timestamps, huge values).
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(demo) = lfd_motion::demo::Demo::parse_csv("fuzz.csv", text) {
        let _ = demo.duration_s();
        let _ = demo.normalize(0.01);
    }
});
