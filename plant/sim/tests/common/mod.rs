//! Shared test helpers: the project's Baxter URDF and sampling over lfd's PRNG.

#![allow(dead_code)]

use std::path::PathBuf;

use lfd_model::{ArmSpec, BaxterArm};
use lfd_sim::{JointVector, N_JOINTS};

pub use lfd_prng::SplitMix64;

/// The Baxter URDF shipped with the project.
pub fn urdf_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../config/robots/baxter/baxter.urdf")
}

/// Baxter's left arm as the URDF describes it.
pub fn baxter_left() -> BaxterArm {
    BaxterArm::from_urdf_file(&urdf_path(), &ArmSpec::baxter_left()).expect("Baxter URDF loads")
}

/// Baxter's left arm with gravity switched off.
pub fn baxter_left_no_gravity() -> BaxterArm {
    let spec = ArmSpec {
        gravity_mps2: nalgebra::Vector3::zeros(),
        ..ArmSpec::baxter_left()
    };
    BaxterArm::from_urdf_file(&urdf_path(), &spec).expect("Baxter URDF loads")
}

/// Sampling helpers over lfd's PRNG.
pub trait Sample {
    /// Uniform in [-1, 1).
    fn symmetric(&mut self) -> f64;
    /// A torque vector with components in ±`scale_nm`.
    fn torque(&mut self, scale_nm: f64) -> JointVector;
}

impl Sample for SplitMix64 {
    fn symmetric(&mut self) -> f64 {
        self.uniform(-1.0, 1.0)
    }

    fn torque(&mut self, scale_nm: f64) -> JointVector {
        JointVector::from_fn(|_, _| self.symmetric() * scale_nm)
    }
}

/// Per-joint array to vector.
pub fn v(a: [f64; N_JOINTS]) -> JointVector {
    JointVector::from(a)
}
