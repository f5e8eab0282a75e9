//! The workspace's test fixtures, in one place and out of the library crates: the robot presets
//! as the configuration ships them (`config/robots/<name>.toml`: URDF, joints, end frame,
//! neutral pose, effort overrides), read as test arms ([`presets`]), and the small synthetic
//! URDFs whose dynamics the tests know in closed form ([`urdf`]).
//!
//! A dev-dependency of the tests and benches of lfd-model, lfd-sim, lfd-control, lfd-loop,
//! lfd-ik, lfd-plant and the end-to-end tests. It depends on lfd-model, so the crates under
//! config/ (which depend on nothing under plant/) do not use it.

pub mod presets;
pub mod urdf;

pub use presets::{PRESET_NAMES, Preset, preset, presets, repo_path};

/// Baxter's left arm as its URDF gives it (preset `baxter-left` without its effort overrides).
pub fn baxter_left() -> lfd_model::ArmModel<7> {
    preset("baxter-left").model()
}
