//! The arms the tests and benches drive the controller for, from the shipped robot presets
//! (`config/robots/<name>.toml`, read by lfd-testkit's `presets`), effort overrides applied
//! as the configuration applies them (Baxter's s1 at Rethink's 100 N·m: the URDF's 50 N·m is
//! below s1's gravity load).
#![allow(dead_code)] // each test binary uses a part

use lfd_control::ControllerParams;
use lfd_model::ArmModel;

pub use lfd_testkit::presets;

/// Baxter's neutral pose, rad (s0, s1, e0, e1, w0, w1, w2), from its preset.
pub fn baxter_neutral_rad() -> [f64; 7] {
    presets::preset("baxter-left").neutral()
}
/// The Panda's neutral pose ("ready"), rad, from its preset.
pub fn panda_neutral_rad() -> [f64; 7] {
    presets::preset("panda").neutral()
}
/// The UR5's neutral pose (tool0 down), rad, from its preset.
pub fn ur5_neutral_rad() -> [f64; 6] {
    presets::preset("ur5").neutral()
}

/// Baxter's left arm with its preset's effort overrides (s1 at 100 N·m).
pub fn baxter_left_model() -> ArmModel<7> {
    presets::preset("baxter-left").configured_model()
}

/// The Franka Panda with its hand.
pub fn panda_model() -> ArmModel<7> {
    presets::preset("panda").configured_model()
}

/// The UR5.
pub fn ur5_model() -> ArmModel<6> {
    presets::preset("ur5").configured_model()
}

/// The designed controller parameters for [`baxter_left_model`].
pub fn baxter_left_params() -> ControllerParams<7> {
    ControllerParams::design(&baxter_left_model(), &baxter_neutral_rad())
        .expect("Baxter's design succeeds")
}
