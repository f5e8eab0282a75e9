//! Fuzz target: the configuration parser and the controller parameters derived from it.
//!
//! Any text must give `Ok` or a `ConfigError`, never a panic. A parsed config's
//! `controller_params` is exercised against the built-in Baxter arm, loaded once: loading the
//! model per input (`robot.load_model`) would cost milliseconds and starve the fuzzer.
#![no_main]

use std::path::Path;
use std::sync::OnceLock;

use lfd_control::ControllerSection;
use lfd_model::RobotSection;
use libfuzzer_sys::fuzz_target;

fn baxter() -> &'static lfd_model::ArmModel<7> {
    static MODEL: OnceLock<lfd_model::ArmModel<7>> = OnceLock::new();
    MODEL.get_or_init(|| {
        let config = lfd_config::Config::from_toml_str("", "defaults", Path::new("/"))
            .expect("the embedded defaults parse");
        lfd_model::ArmModel::<7>::from_urdf_str(
            lfd_config::preset::builtin_urdf("baxter").expect("shipped"),
            &config.robot.arm_spec(),
            "builtin:baxter",
        )
        .expect("the built-in Baxter URDF loads")
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(config) = lfd_config::Config::from_toml_str(text, "fuzz.toml", Path::new("/")) {
        // Errors are fine (an override out of range for this arm); panics are not.
        let _ = config.controller_params(baxter());
    }
});
