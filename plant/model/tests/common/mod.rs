//! Shared test helpers: the Baxter model, the robot presets (from lfd-testkit) and sampling
//! over lfd's PRNG.
#![allow(dead_code)]

use std::path::PathBuf;

use lfd_model::ArmModel;
use nalgebra::SVector;

pub use lfd_prng::SplitMix64;
pub use lfd_testkit::presets;

/// The project's Baxter URDF (the baxter-left and baxter-right presets').
pub fn urdf_path() -> PathBuf {
    presets::repo_path(&presets::preset("baxter-left").urdf)
}

/// Baxter's left arm.
pub fn baxter_left() -> ArmModel<7> {
    lfd_testkit::baxter_left()
}

/// Sampling helpers over lfd's PRNG.
pub trait Sample {
    /// A vector with components uniform in [-scale, scale).
    fn vector<const N: usize>(&mut self, scale: f64) -> SVector<f64, N>;
    /// A configuration uniform within the joint limits.
    fn config<const N: usize>(&mut self, model: &ArmModel<N>) -> SVector<f64, N>;
}

impl Sample for SplitMix64 {
    fn vector<const N: usize>(&mut self, scale: f64) -> SVector<f64, N> {
        SVector::from_fn(|_, _| self.uniform(-scale, scale))
    }

    fn config<const N: usize>(&mut self, model: &ArmModel<N>) -> SVector<f64, N> {
        let j = model.joints();
        SVector::from_fn(|i, _| self.uniform(j[i].lower_rad, j[i].upper_rad))
    }
}
