//! Shared test helpers: the Baxter model, the robot presets and sampling over lfd's PRNG.
#![allow(dead_code)]

pub mod presets;

use std::path::PathBuf;

use lfd_model::{ArmModel, ArmSpec, BaxterArm};
use nalgebra::SVector;

pub use lfd_prng::SplitMix64;

/// The project's Baxter URDF.
pub fn urdf_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../config/robots/baxter/baxter.urdf")
}

/// Baxter's left arm.
pub fn baxter_left() -> BaxterArm {
    BaxterArm::from_urdf_file(&urdf_path(), &ArmSpec::baxter_left()).expect("Baxter URDF loads")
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
