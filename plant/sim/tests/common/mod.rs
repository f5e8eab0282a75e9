//! Shared test helpers: the arms the plant is tested on (Baxter's left arm, the UR5, the
//! Panda, a synthetic three-joint arm), a macro that runs a generic test on each of them, and
//! sampling over lfd's PRNG.

#![allow(dead_code)]

use lfd_model::{ArmModel, ArmSpec};
use lfd_sim::{JointVector, PlantParams};
use nalgebra::Vector3;

pub use lfd_prng::SplitMix64;

pub use lfd_testkit::presets;
pub use lfd_testkit::urdf::{THREE_JOINT as THREE_JOINT_URDF, three_joint_spec};

/// An arm as the tests use it.
#[derive(Debug, Clone)]
pub struct Arm<const N: usize> {
    /// Which arm, for messages.
    pub name: &'static str,
    /// The nominal model (what the controller is told), effort overrides applied.
    pub nominal: ArmModel<N>,
    /// The same arm with gravity off.
    pub nominal_no_gravity: ArmModel<N>,
    /// The plant's default parameters: [`PlantParams::for_arm`] of the URDF model, with the
    /// arm's start pose.
    pub params: PlantParams<N>,
}

impl<const N: usize> Arm<N> {
    /// The default parameters without the disturbance.
    pub fn no_disturbance(&self) -> PlantParams<N> {
        let mut p = self.params;
        p.disturbance.amplitude_nm = [0.0; N];
        p
    }

    /// [`PlantParams::ideal`] at the arm's start pose.
    pub fn ideal(&self) -> PlantParams<N> {
        PlantParams {
            initial_q_rad: self.params.initial_q_rad,
            ..PlantParams::ideal(&self.nominal)
        }
    }

    /// The nominal effort limits, N·m.
    pub fn effort_nm(&self) -> JointVector<N> {
        JointVector::from_fn(|i, _| self.nominal.joints()[i].effort_nm)
    }

    /// Joints with finite position limits, in chain order.
    pub fn limited_joints(&self) -> Vec<usize> {
        (0..N)
            .filter(|&i| {
                let j = &self.nominal.joints()[i];
                j.lower_rad.is_finite() && j.upper_rad.is_finite()
            })
            .collect()
    }

    /// A velocity of `scale_rad_s` on every joint, alternating in sign and growing toward
    /// the end (distal joints move faster, as in a swing).
    pub fn swing_rad_s(&self, scale_rad_s: f64) -> JointVector<N> {
        JointVector::from_fn(|i, _| {
            let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
            sign * scale_rad_s * (0.5 + i as f64 / N as f64)
        })
    }
}

fn without_gravity(spec: &ArmSpec) -> ArmSpec {
    ArmSpec {
        gravity_mps2: Vector3::zeros(),
        ..spec.clone()
    }
}

/// The arm of robot preset `name` (`config/robots/<name>.toml`): the nominal models with the
/// preset's effort overrides, as lfd's configuration applies them, and the plant's parameters
/// derived from the URDF model.
fn arm<const N: usize>(name: &'static str) -> Arm<N> {
    let preset = presets::preset(name);
    let load = |spec: &ArmSpec| {
        let mut model = ArmModel::<N>::from_urdf_file(&presets::repo_path(&preset.urdf), spec)
            .unwrap_or_else(|e| panic!("{name} URDF loads: {e}"));
        for (joint, effort_nm) in &preset.effort_overrides_nm {
            model.set_effort_limit(joint, *effort_nm).unwrap();
        }
        model
    };
    let spec = preset.spec();
    Arm {
        name,
        params: PlantParams::for_arm(&preset.model::<N>()),
        nominal: load(&spec),
        nominal_no_gravity: load(&without_gravity(&spec)),
    }
}

/// Baxter's left arm (s1's effort at its preset's 100 N·m: the URDF's 50 N·m is below what
/// gravity needs there), starting at its preset's neutral pose, the start pose of the paper's
/// experiments.
pub fn baxter() -> Arm<7> {
    let mut a = arm("baxter-left");
    a.params.initial_q_rad = presets::preset("baxter-left").neutral();
    a
}

/// The UR5, end frame tool0, at the middle of its limits (the arm stretched out level).
pub fn ur5() -> Arm<6> {
    arm("ur5")
}

/// The Franka Panda, end frame panda_hand_tcp, at the middle of its limits.
pub fn panda() -> Arm<7> {
    arm("panda")
}

/// The synthetic three-joint arm, at the middle of its limits (upper arm level).
pub fn three_joint() -> Arm<3> {
    let spec = three_joint_spec();
    let load = |spec: &ArmSpec| {
        ArmModel::<3>::from_urdf_str(THREE_JOINT_URDF, spec, "three_joint.urdf").unwrap()
    };
    let nominal = load(&spec);
    Arm {
        name: "three_joint",
        params: PlantParams::for_arm(&nominal),
        nominal_no_gravity: load(&without_gravity(&spec)),
        nominal,
    }
}

/// Defines, for each generic test function `f(&Arm<N>)` named, a module `f` with one
/// `#[test]` per arm (`f::baxter`, `f::ur5`, `f::panda`, `f::three_joint`).
#[macro_export]
macro_rules! on_every_arm {
    ($($test:ident),* $(,)?) => {$(
        mod $test {
            #[test]
            fn baxter() {
                super::$test(&$crate::common::baxter());
            }
            #[test]
            fn ur5() {
                super::$test(&$crate::common::ur5());
            }
            #[test]
            fn panda() {
                super::$test(&$crate::common::panda());
            }
            #[test]
            fn three_joint() {
                super::$test(&$crate::common::three_joint());
            }
        }
    )*};
}

/// Sampling helpers over lfd's PRNG.
pub trait Sample {
    /// Uniform in [-1, 1).
    fn symmetric(&mut self) -> f64;
    /// A torque vector with component i in ±`fraction`·`scale_nm[i]`.
    fn torque<const N: usize>(
        &mut self,
        scale_nm: &JointVector<N>,
        fraction: f64,
    ) -> JointVector<N>;
}

impl Sample for SplitMix64 {
    fn symmetric(&mut self) -> f64 {
        self.uniform(-1.0, 1.0)
    }

    fn torque<const N: usize>(
        &mut self,
        scale_nm: &JointVector<N>,
        fraction: f64,
    ) -> JointVector<N> {
        JointVector::from_fn(|i, _| self.symmetric() * fraction * scale_nm[i])
    }
}
