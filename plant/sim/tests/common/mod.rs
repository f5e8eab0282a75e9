//! Shared test helpers: the project's Baxter URDF and a deterministic PRNG.

#![allow(dead_code)]

use std::path::PathBuf;

use lfd_model::{ArmSpec, BaxterArm};
use lfd_sim::{JointVector, N_JOINTS};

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

/// splitmix64.
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [-1, 1).
    pub fn symmetric(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    /// A torque vector with components in ±`scale_nm`.
    pub fn torque(&mut self, scale_nm: f64) -> JointVector {
        JointVector::from_fn(|_, _| self.symmetric() * scale_nm)
    }
}

/// Per-joint array to vector.
pub fn v(a: [f64; N_JOINTS]) -> JointVector {
    JointVector::from(a)
}
