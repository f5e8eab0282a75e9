//! Shared test helpers: the Baxter model and a deterministic PRNG (splitmix64).
#![allow(dead_code)]

use std::path::PathBuf;

use lfd_model::{ArmSpec, BaxterArm};
use nalgebra::SVector;

/// The project's Baxter URDF.
pub fn urdf_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../config/robots/baxter/baxter.urdf")
}

/// Baxter's left arm.
pub fn baxter_left() -> BaxterArm {
    BaxterArm::from_urdf_file(&urdf_path(), &ArmSpec::baxter_left()).expect("Baxter URDF loads")
}

/// splitmix64 (Steele, Lea, Flood 2014): small, deterministic, good enough for sampling.
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        lo + (hi - lo) * u
    }

    /// A vector with components uniform in [-scale, scale).
    pub fn vector<const N: usize>(&mut self, scale: f64) -> SVector<f64, N> {
        SVector::from_fn(|_, _| self.uniform(-scale, scale))
    }

    /// A configuration uniform within the joint limits.
    pub fn config(&mut self, model: &BaxterArm) -> SVector<f64, 7> {
        let j = model.joints();
        SVector::from_fn(|i, _| self.uniform(j[i].lower_rad, j[i].upper_rad))
    }
}
