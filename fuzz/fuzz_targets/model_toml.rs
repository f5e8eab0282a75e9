//! Fuzz target: the learned-model file reader and the DMPs built from a parsed model.
//!
//! Any text must give a `LearnedModel` or a `MotionError`. A parsed model is what lfd-client
//! streams from, so its DMPs are built and stepped too: validation must have rejected every
//! model whose integration could panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(model) = lfd_motion::learning::LearnedModel::from_toml("fuzz.toml", text) else {
        return;
    };
    for i in 0..model.axes.len().min(3) {
        let Ok(mut dmp) = model.axis_dmp(i) else {
            continue;
        };
        // A few 1 ms steps, a goal move mid-motion (the client's retarget) and more steps.
        for _ in 0..20 {
            if dmp.step(1e-3).is_err() {
                break;
            }
        }
        let goal = dmp.goal();
        let _ = dmp.set_goal(goal + 0.05);
        for _ in 0..20 {
            if dmp.step(1e-3).is_err() {
                break;
            }
        }
    }
});
