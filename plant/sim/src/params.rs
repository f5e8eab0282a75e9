//! [`PlantParams`]: everything the plant simulates beyond the URDF's rigid bodies, with
//! defaults derived from the arm model and validation that names the offending field.

use core::fmt;

use lfd_model::{ArmModel, JointInfo};

/// Default Coulomb friction per N·m of effort limit ([`PlantParams::coulomb_friction_nm`]).
const COULOMB_FRICTION_PER_EFFORT: f64 = 0.02;
/// Default extra viscous friction per N·m of effort limit, N·m·s/rad per N·m = s/rad
/// ([`PlantParams::viscous_friction_nms_per_rad`]).
const VISCOUS_FRICTION_PER_EFFORT_S_PER_RAD: f64 = 0.002;
/// Default disturbance bound per N·m of effort limit ([`DisturbanceParams::amplitude_nm`]).
const DISTURBANCE_PER_EFFORT: f64 = 0.01;
/// Default magnitude of each body's mass error ([`PlantParams::mass_scale`]).
const MASS_ERROR_FRACTION: f64 = 0.07;
/// Default magnitude of each body's centre-of-mass error, m ([`PlantParams::com_offset_m`]).
const COM_ERROR_M: f64 = 0.005;

/// The joint's effort limit if it is usable (finite, > 0), else 0: a derived default is never
/// NaN, and the plant refuses the unusable limit itself ([`crate::SimError::EffortLimit`]).
fn usable_effort_nm(joint: &JointInfo) -> f64 {
    if joint.effort_nm.is_finite() && joint.effort_nm > 0.0 {
        joint.effort_nm
    } else {
        0.0
    }
}

/// The bounded disturbance torque τ_d of eq. 22: per joint a sum of
/// [`DISTURBANCE_COMPONENTS`] sinusoids whose amplitudes add up to `amplitude_nm[i]`, so
/// `|τ_d,i(t)| ≤ amplitude_nm[i]` for all t (the paper's `‖τ_d‖ ≤ τ̄_d`). Frequencies and
/// phases are drawn deterministically from `seed`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisturbanceParams<const N: usize> {
    /// Bound of |τ_d,i| per joint, N·m; 0 disables the joint's disturbance. Default 1 % of
    /// the joint's effort limit (0.5 N·m at 50 N·m).
    pub amplitude_nm: [f64; N],
    /// Lowest sinusoid frequency, Hz.
    pub min_frequency_hz: f64,
    /// Highest sinusoid frequency, Hz.
    pub max_frequency_hz: f64,
    /// Seed of the frequencies, phases and amplitude split.
    pub seed: u64,
}

/// Sinusoids summed per joint in the disturbance.
pub const DISTURBANCE_COMPONENTS: usize = 3;

impl<const N: usize> DisturbanceParams<N> {
    /// The default disturbance of `nominal`'s joints: bounds derived from the effort limits
    /// (see `amplitude_nm`), 0.1–2 Hz — slow like cable drag or a hand brushing the arm, and
    /// small enough that the controller's robust term can dominate it.
    pub fn for_arm(nominal: &ArmModel<N>) -> Self {
        let joints = nominal.joints();
        Self {
            amplitude_nm: core::array::from_fn(|i| {
                DISTURBANCE_PER_EFFORT * usable_effort_nm(&joints[i])
            }),
            ..Self::none()
        }
    }

    /// No disturbance (all bounds 0), with the default frequency band and seed.
    pub fn none() -> Self {
        Self {
            amplitude_nm: [0.0; N],
            min_frequency_hz: 0.1,
            max_frequency_hz: 2.0,
            seed: 0x00C0_FFEE,
        }
    }
}

/// What the plant simulates beyond the URDF rigid-body model, i.e. what the controller is
/// not told: joint damping and friction, payload, mass errors and a disturbance.
///
/// The true plant is the URDF model with the payload added to the end frame (merged into the
/// last moving body), each body's mass scaled by `mass_scale[i]` and its centre of mass moved
/// by `com_offset_m[i]`; on top of eq. 22 it has the URDF joint damping, extra viscous
/// friction, smooth Coulomb friction, stiff position-limit stops and torque saturation at the
/// model's effort limits (override those on the model, by joint name:
/// [`ArmModel::set_effort_limit`]).
///
/// Per-joint arrays are in the model's chain order ([`ArmModel::joints`]). Field names match
/// the `[plant]` keys of the lfd config. [`PlantParams::for_arm`] derives every per-joint
/// default from the model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantParams<const N: usize> {
    /// Apply the URDF `<dynamics damping>` of each joint as viscous damping.
    pub use_urdf_damping: bool,
    /// Viscous friction on top of the URDF damping, N·m·s/rad. Default 0.002 s/rad × the
    /// joint's effort limit (0.1 N·m·s/rad at 50 N·m), as a gearbox's viscous loss grows with
    /// the torque it is built for.
    pub viscous_friction_nms_per_rad: [f64; N],
    /// Coulomb friction F_c, N·m. Default the URDF's `<dynamics friction>` where it gives
    /// one, else 2 % of the joint's effort limit (1.0 N·m at 50 N·m), the order of the static
    /// friction felt when back-driving a geared joint.
    pub coulomb_friction_nm: [f64; N],
    /// Velocity scale ε of the smooth Coulomb model `F_c·tanh(q̇/ε)`, rad/s. Default 0.01:
    /// below 1 % of a typical joint velocity limit, so friction is nearly a sign function
    /// while staying differentiable (the integrator treats its slope `F_c/ε` implicitly).
    pub coulomb_velocity_scale_rad_s: f64,
    /// Payload rigidly held at the end frame, kg. Default 0.5 kg: a small tool or a held
    /// object.
    pub payload_mass_kg: f64,
    /// Payload centre of mass in the end frame, m. Default 5 cm along the end frame's z.
    pub payload_com_m: [f64; 3],
    /// Payload principal inertia about its centre of mass (end-frame axes), kg·m². Default
    /// a 0.5 kg solid sphere of 4 cm radius: 2/5·m·r² = 3.2e-4 each.
    pub payload_inertia_kgm2: [f64; 3],
    /// Mass (and rotational inertia) scale of each moving body: the error between the URDF
    /// and the real arm. Default 1 + 7 % on the first body, 1 − 7 % on the second and so on
    /// alternating along the chain, so the gravity error is not merely a multiple of G(q).
    pub mass_scale: [f64; N],
    /// Centre-of-mass error of each moving body, in its own frame, m. Default 5 mm along
    /// axis x, y, z of bodies 0, 1, 2, then −5 mm along x, y, z of bodies 3, 4, 5, and so on:
    /// a CAD-versus-real error of a few millimetres in every direction.
    pub com_offset_m: [[f64; 3]; N],
    /// Disturbance torque τ_d.
    pub disturbance: DisturbanceParams<N>,
    /// Stiffness of the position-limit stops, N·m/rad. Default 5000: a 100 N·m joint sinks
    /// 1.1° into its stop, a 15 N·m one 0.17°.
    pub stop_stiffness_nm_per_rad: f64,
    /// Damping ratio of the stops, relative to critical damping `2·sqrt(k·M_ii(q))`.
    /// Default 1.0 (no bounce).
    pub stop_damping_ratio: f64,
    /// Sub-steps per [`crate::Plant::step`]. Default 2 (500 µs at 1 kHz): stability does not
    /// depend on it (see the crate docs); accuracy does, to first order — after 1 s of motion
    /// of Baxter's arm 1, 2, 4 sub-steps differ from a 64-sub-step solution by 1.4, 0.7,
    /// 0.3 mrad (`sub_steps_converge_to_the_fine_solution`), far below the model errors,
    /// while the step stays short enough for a few-µs lockstep round trip.
    pub substeps: u32,
    /// Initial joint positions, rad (m for prismatic joints). Default the middle of each
    /// joint's limits (0 without finite limits), inside them whatever the arm; callers with a
    /// neutral pose of their robot give it here.
    pub initial_q_rad: [f64; N],
}

impl<const N: usize> PlantParams<N> {
    /// The defaults for `nominal`: every per-joint value derived from its joints as each
    /// field says (the disturbance by [`DisturbanceParams::for_arm`]), the scalars as there.
    ///
    /// The effort limits used are those of `nominal`: derive from the URDF model before
    /// [`ArmModel::set_effort_limit`] when an override corrects the URDF rather than
    /// describing a stronger motor.
    pub fn for_arm(nominal: &ArmModel<N>) -> Self {
        let joints = nominal.joints();
        Self {
            use_urdf_damping: true,
            viscous_friction_nms_per_rad: core::array::from_fn(|i| {
                VISCOUS_FRICTION_PER_EFFORT_S_PER_RAD * usable_effort_nm(&joints[i])
            }),
            coulomb_friction_nm: core::array::from_fn(|i| {
                let urdf = joints[i].friction_nm;
                if urdf.is_finite() && urdf > 0.0 {
                    urdf
                } else {
                    COULOMB_FRICTION_PER_EFFORT * usable_effort_nm(&joints[i])
                }
            }),
            coulomb_velocity_scale_rad_s: 0.01,
            payload_mass_kg: 0.5,
            payload_com_m: [0.0, 0.0, 0.05],
            payload_inertia_kgm2: [3.2e-4, 3.2e-4, 3.2e-4],
            mass_scale: core::array::from_fn(|i| {
                let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                1.0 + sign * MASS_ERROR_FRACTION
            }),
            com_offset_m: core::array::from_fn(|i| {
                let mut offset = [0.0; 3];
                offset[i % 3] = if (i / 3) % 2 == 0 {
                    COM_ERROR_M
                } else {
                    -COM_ERROR_M
                };
                offset
            }),
            disturbance: DisturbanceParams::for_arm(nominal),
            stop_stiffness_nm_per_rad: 5000.0,
            stop_damping_ratio: 1.0,
            substeps: 2,
            initial_q_rad: core::array::from_fn(|i| {
                let (lo, hi) = (joints[i].lower_rad, joints[i].upper_rad);
                if lo.is_finite() && hi.is_finite() {
                    0.5 * (lo + hi)
                } else {
                    0.0
                }
            }),
        }
    }

    /// The ideal plant of `nominal`: the URDF rigid bodies only — no damping, friction,
    /// payload, model errors or disturbance (stops and saturation stay), at the
    /// [`PlantParams::for_arm`] initial pose. For tests and comparisons.
    pub fn ideal(nominal: &ArmModel<N>) -> Self {
        Self {
            use_urdf_damping: false,
            viscous_friction_nms_per_rad: [0.0; N],
            coulomb_friction_nm: [0.0; N],
            payload_mass_kg: 0.0,
            payload_com_m: [0.0; 3],
            payload_inertia_kgm2: [0.0; 3],
            mass_scale: [1.0; N],
            com_offset_m: [[0.0; 3]; N],
            disturbance: DisturbanceParams::none(),
            ..Self::for_arm(nominal)
        }
    }

    /// Checks every field; the error names the field (as its `[plant]` key), the value and
    /// the allowed range.
    pub fn validate(&self) -> Result<(), ParamError> {
        for i in 0..N {
            check(
                indexed("viscous_friction_nms_per_rad", i),
                self.viscous_friction_nms_per_rad[i],
                0.0,
                1.0e3,
                "finite, 0..=1000",
            )?;
            check(
                indexed("coulomb_friction_nm", i),
                self.coulomb_friction_nm[i],
                0.0,
                1.0e3,
                "finite, 0..=1000",
            )?;
            check(
                indexed("mass_scale", i),
                self.mass_scale[i],
                0.5,
                2.0,
                "finite, 0.5..=2.0",
            )?;
            for (axis, v) in self.com_offset_m[i].iter().enumerate() {
                check(
                    format!("plant.com_offset_m[{i}][{axis}]"),
                    *v,
                    -0.1,
                    0.1,
                    "finite, -0.1..=0.1 m",
                )?;
            }
            check(
                indexed("disturbance.amplitude_nm", i),
                self.disturbance.amplitude_nm[i],
                0.0,
                1.0e3,
                "finite, 0..=1000",
            )?;
            check(
                indexed("initial_q_rad", i),
                self.initial_q_rad[i],
                -10.0,
                10.0,
                "finite, -10..=10 rad",
            )?;
        }
        check_open_low(
            "plant.coulomb_velocity_scale_rad_s".into(),
            self.coulomb_velocity_scale_rad_s,
            0.0,
            10.0,
            "finite, > 0 and <= 10",
        )?;
        check(
            "plant.payload_mass_kg".into(),
            self.payload_mass_kg,
            0.0,
            50.0,
            "finite, 0..=50 kg",
        )?;
        for (axis, v) in self.payload_com_m.iter().enumerate() {
            check(
                format!("plant.payload_com_m[{axis}]"),
                *v,
                -1.0,
                1.0,
                "finite, -1..=1 m",
            )?;
        }
        for (axis, v) in self.payload_inertia_kgm2.iter().enumerate() {
            check(
                format!("plant.payload_inertia_kgm2[{axis}]"),
                *v,
                0.0,
                10.0,
                "finite, 0..=10",
            )?;
        }
        let [a, b, c] = self.payload_inertia_kgm2;
        if a + b < c || b + c < a || a + c < b {
            return Err(ParamError {
                field: "plant.payload_inertia_kgm2".into(),
                value: format!("{:?}", self.payload_inertia_kgm2),
                allowed: "principal moments obeying the triangle inequality",
            });
        }
        let d = &self.disturbance;
        check_open_low(
            "plant.disturbance.min_frequency_hz".into(),
            d.min_frequency_hz,
            0.0,
            500.0,
            "finite, > 0 and <= 500 Hz",
        )?;
        check_open_low(
            "plant.disturbance.max_frequency_hz".into(),
            d.max_frequency_hz,
            0.0,
            500.0,
            "finite, > 0 and <= 500 Hz",
        )?;
        if d.max_frequency_hz < d.min_frequency_hz {
            return Err(ParamError {
                field: "plant.disturbance.max_frequency_hz".into(),
                value: d.max_frequency_hz.to_string(),
                allowed: ">= plant.disturbance.min_frequency_hz",
            });
        }
        check_open_low(
            "plant.stop_stiffness_nm_per_rad".into(),
            self.stop_stiffness_nm_per_rad,
            0.0,
            1.0e7,
            "finite, > 0 and <= 1e7 N·m/rad",
        )?;
        check(
            "plant.stop_damping_ratio".into(),
            self.stop_damping_ratio,
            0.0,
            10.0,
            "finite, 0..=10",
        )?;
        if !(1..=1000).contains(&self.substeps) {
            return Err(ParamError {
                field: "plant.substeps".into(),
                value: self.substeps.to_string(),
                allowed: "1..=1000",
            });
        }
        Ok(())
    }
}

fn indexed(name: &str, i: usize) -> String {
    format!("plant.{name}[{i}]")
}

/// `value` must be finite and in `[lo, hi]`.
fn check(
    field: String,
    value: f64,
    lo: f64,
    hi: f64,
    allowed: &'static str,
) -> Result<(), ParamError> {
    if value.is_finite() && (lo..=hi).contains(&value) {
        return Ok(());
    }
    Err(ParamError {
        field,
        value: value.to_string(),
        allowed,
    })
}

/// `value` must be finite and in `(lo, hi]`.
fn check_open_low(
    field: String,
    value: f64,
    lo: f64,
    hi: f64,
    allowed: &'static str,
) -> Result<(), ParamError> {
    if value.is_finite() && value > lo && value <= hi {
        return Ok(());
    }
    Err(ParamError {
        field,
        value: value.to_string(),
        allowed,
    })
}

/// A [`PlantParams`] field outside its allowed range.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParamError {
    /// The field as its config key, e.g. `plant.coulomb_friction_nm[3]`.
    pub field: String,
    /// The refused value.
    pub value: String,
    /// What is allowed.
    pub allowed: &'static str,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} = {} is out of range: allowed {}",
            self.field, self.value, self.allowed
        )
    }
}

impl std::error::Error for ParamError {}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_arm::three_joint_arm;

    #[test]
    fn derived_defaults_and_ideal_are_valid() {
        let arm = three_joint_arm();
        PlantParams::for_arm(&arm).validate().unwrap();
        PlantParams::ideal(&arm).validate().unwrap();
    }

    #[test]
    fn defaults_follow_the_effort_limits_and_the_urdf_friction() {
        // The synthetic arm: efforts 40, 20, 10 N·m; joint 2 declares 0.25 N·m of friction.
        let arm = three_joint_arm();
        let p = PlantParams::for_arm(&arm);
        let close = |a: &[f64], b: &[f64]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-12);
        assert!(close(&p.coulomb_friction_nm, &[0.8, 0.4, 0.25]), "{p:?}");
        assert!(
            close(&p.viscous_friction_nms_per_rad, &[0.08, 0.04, 0.02]),
            "{p:?}"
        );
        assert!(
            close(&p.disturbance.amplitude_nm, &[0.4, 0.2, 0.1]),
            "{p:?}"
        );
        assert!(close(&p.mass_scale, &[1.07, 0.93, 1.07]), "{p:?}");
        assert_eq!(
            p.com_offset_m,
            [[0.005, 0.0, 0.0], [0.0, 0.005, 0.0], [0.0, 0.0, 0.005]]
        );
        // Limits [-1, 2], [-2, 2], continuous.
        assert_eq!(p.initial_q_rad, [0.5, 0.0, 0.0]);
    }

    #[test]
    fn errors_name_the_field() {
        let arm = three_joint_arm();
        let mut p = PlantParams::for_arm(&arm);
        p.coulomb_friction_nm[2] = -1.0;
        let e = p.validate().unwrap_err();
        assert_eq!(e.field, "plant.coulomb_friction_nm[2]");
        assert!(e.to_string().contains("-1"), "{e}");

        let mut p = PlantParams::for_arm(&arm);
        p.mass_scale[0] = f64::NAN;
        assert_eq!(p.validate().unwrap_err().field, "plant.mass_scale[0]");

        let p = PlantParams {
            substeps: 0,
            ..PlantParams::for_arm(&arm)
        };
        assert_eq!(p.validate().unwrap_err().field, "plant.substeps");

        let mut p = PlantParams::for_arm(&arm);
        p.disturbance.max_frequency_hz = 0.05;
        assert_eq!(
            p.validate().unwrap_err().field,
            "plant.disturbance.max_frequency_hz"
        );

        let p = PlantParams {
            payload_inertia_kgm2: [1.0, 0.1, 0.1],
            ..PlantParams::for_arm(&arm)
        };
        assert_eq!(
            p.validate().unwrap_err().field,
            "plant.payload_inertia_kgm2"
        );

        let p = PlantParams {
            coulomb_velocity_scale_rad_s: 0.0,
            ..PlantParams::for_arm(&arm)
        };
        assert_eq!(
            p.validate().unwrap_err().field,
            "plant.coulomb_velocity_scale_rad_s"
        );
    }
}
