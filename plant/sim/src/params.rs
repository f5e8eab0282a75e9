//! [`PlantParams`]: everything the plant simulates beyond the URDF's rigid bodies, with
//! realistic defaults and validation that names the offending field.

use core::fmt;

use crate::N_JOINTS;

/// The bounded disturbance torque τ_d of eq. 22: per joint a sum of
/// [`DISTURBANCE_COMPONENTS`] sinusoids whose amplitudes add up to `amplitude_nm[i]`, so
/// `|τ_d,i(t)| ≤ amplitude_nm[i]` for all t (the paper's `‖τ_d‖ ≤ τ̄_d`). Frequencies and
/// phases are drawn deterministically from `seed`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DisturbanceParams {
    /// Bound of |τ_d,i| per joint, N·m. 0 disables the joint's disturbance.
    pub amplitude_nm: [f64; N_JOINTS],
    /// Lowest sinusoid frequency, Hz.
    pub min_frequency_hz: f64,
    /// Highest sinusoid frequency, Hz.
    pub max_frequency_hz: f64,
    /// Seed of the frequencies, phases and amplitude split.
    pub seed: u64,
}

/// Sinusoids summed per joint in the disturbance.
pub const DISTURBANCE_COMPONENTS: usize = 3;

impl Default for DisturbanceParams {
    /// 0.5 N·m on the shoulder and elbow, 0.2 N·m on the wrist, 0.1–2 Hz: a few percent of
    /// the joints' gravity and effort scale, slow like cable drag or a hand brushing the arm,
    /// small enough that the controller's robust term can dominate it.
    fn default() -> Self {
        Self {
            amplitude_nm: [0.5, 0.5, 0.5, 0.5, 0.2, 0.2, 0.2],
            min_frequency_hz: 0.1,
            max_frequency_hz: 2.0,
            seed: 0x00C0_FFEE,
        }
    }
}

/// What the plant simulates beyond the URDF rigid-body model, i.e. what the controller is
/// not told: joint damping and friction, payload, mass errors and a disturbance.
///
/// The true plant is the URDF model with the payload added to the end frame, each body's
/// mass scaled by `mass_scale[i]` and its centre of mass moved by `com_offset_m[i]`; on top
/// of eq. 22 it has the URDF joint damping, extra viscous friction, smooth Coulomb
/// friction, stiff position-limit stops and torque saturation at the effort limits.
///
/// Field names match the `[plant]` keys of the lfd config.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantParams {
    /// Apply the URDF `<dynamics damping>` of each joint (Baxter: 0.7 N·m·s/rad on all
    /// seven joints) as viscous damping.
    pub use_urdf_damping: bool,
    /// Viscous friction on top of the URDF damping, N·m·s/rad. Default 0.1 (shoulder,
    /// elbow) and 0.05 (wrist): an engineering estimate for the gearboxes, not identified
    /// on a real Baxter.
    pub viscous_friction_nms_per_rad: [f64; N_JOINTS],
    /// Coulomb friction F_c, N·m (the URDF gives 0). Default 1.0 on s0–e1 and 0.3 on
    /// w0–w2: the order of magnitude of the static friction felt when back-driving Baxter's
    /// series-elastic joints in zero-g mode (a rough figure, not an identified one).
    pub coulomb_friction_nm: [f64; N_JOINTS],
    /// Velocity scale ε of the smooth Coulomb model `F_c·tanh(q̇/ε)`, rad/s. Default 0.01:
    /// below 1 % of the joints' velocity limits, so friction is nearly a sign function
    /// while staying differentiable (the integrator treats its slope `F_c/ε` implicitly).
    pub coulomb_velocity_scale_rad_s: f64,
    /// Payload rigidly held at the end frame, kg. Default 0.5 kg: a small tool or object
    /// in the gripper (Baxter's rated payload is 2.2 kg).
    pub payload_mass_kg: f64,
    /// Payload centre of mass in the end frame, m. Default 5 cm along the gripper's z.
    pub payload_com_m: [f64; 3],
    /// Payload principal inertia about its centre of mass (end-frame axes), kg·m². Default
    /// a 0.5 kg solid sphere of 4 cm radius: 2/5·m·r² = 3.2e-4 each.
    pub payload_inertia_kgm2: [f64; 3],
    /// Mass (and rotational inertia) scale of each moving body: the error between the URDF
    /// and the real arm. Default ±4–10 %, alternating signs.
    pub mass_scale: [f64; N_JOINTS],
    /// Centre-of-mass error of each moving body, in its own frame, m. Default 3–8 mm.
    pub com_offset_m: [[f64; 3]; N_JOINTS],
    /// Disturbance torque τ_d.
    pub disturbance: DisturbanceParams,
    /// Effort limit overrides by joint index, N·m; `None` keeps the URDF's. Default:
    /// s1 at 100 N·m (URDF says 50, gravity alone needs ~57 there; Rethink's own
    /// description uses 100).
    pub effort_limit_nm: [Option<f64>; N_JOINTS],
    /// Stiffness of the position-limit stops, N·m/rad. Default 5000: at s1's 100 N·m the
    /// stop gives 1.1° and at the wrist's 15 N·m it gives 0.17°.
    pub stop_stiffness_nm_per_rad: f64,
    /// Damping ratio of the stops, relative to critical damping `2·sqrt(k·M_ii(q))`.
    /// Default 1.0 (no bounce).
    pub stop_damping_ratio: f64,
    /// Sub-steps per [`crate::Plant::step`]. Default 2 (500 µs at 1 kHz): stability does not
    /// depend on it (see the crate docs); accuracy does, to first order — after 1 s of motion
    /// 1, 2, 4 sub-steps differ from a 64-sub-step solution by 1.8, 0.9, 0.4 mrad
    /// (`sub_steps_converge_to_the_fine_solution`), far below the model errors, while the
    /// step stays short enough for a few-µs lockstep round trip.
    pub substeps: u32,
    /// Initial joint positions, rad. Default a relaxed pose in front of the robot, inside all
    /// limits (s1 −0.55, e1 0.75, w1 1.26 rad).
    pub initial_q_rad: [f64; N_JOINTS],
}

impl Default for PlantParams {
    fn default() -> Self {
        Self {
            use_urdf_damping: true,
            viscous_friction_nms_per_rad: [0.1, 0.1, 0.1, 0.1, 0.05, 0.05, 0.05],
            coulomb_friction_nm: [1.0, 1.0, 1.0, 1.0, 0.3, 0.3, 0.3],
            coulomb_velocity_scale_rad_s: 0.01,
            payload_mass_kg: 0.5,
            payload_com_m: [0.0, 0.0, 0.05],
            payload_inertia_kgm2: [3.2e-4, 3.2e-4, 3.2e-4],
            mass_scale: [1.05, 0.94, 1.08, 0.93, 1.06, 0.96, 1.10],
            com_offset_m: [
                [0.005, 0.0, 0.0],
                [0.0, 0.005, 0.0],
                [0.0, 0.0, 0.008],
                [-0.004, 0.0, 0.0],
                [0.0, -0.003, 0.0],
                [0.0, 0.0, 0.004],
                [0.003, 0.003, 0.0],
            ],
            disturbance: DisturbanceParams::default(),
            effort_limit_nm: [None, Some(100.0), None, None, None, None, None],
            stop_stiffness_nm_per_rad: 5000.0,
            stop_damping_ratio: 1.0,
            substeps: 2,
            initial_q_rad: [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0],
        }
    }
}

impl PlantParams {
    /// The ideal plant: the URDF rigid bodies only — no damping, friction, payload,
    /// model errors or disturbance (stops and saturation stay). For tests and comparisons.
    pub fn ideal() -> Self {
        Self {
            use_urdf_damping: false,
            viscous_friction_nms_per_rad: [0.0; N_JOINTS],
            coulomb_friction_nm: [0.0; N_JOINTS],
            payload_mass_kg: 0.0,
            payload_com_m: [0.0; 3],
            payload_inertia_kgm2: [0.0; 3],
            mass_scale: [1.0; N_JOINTS],
            com_offset_m: [[0.0; 3]; N_JOINTS],
            disturbance: DisturbanceParams {
                amplitude_nm: [0.0; N_JOINTS],
                ..DisturbanceParams::default()
            },
            ..Self::default()
        }
    }

    /// Checks every field; the error names the field (as its `[plant]` key), the value and
    /// the allowed range.
    pub fn validate(&self) -> Result<(), ParamError> {
        for i in 0..N_JOINTS {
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
            if let Some(e) = self.effort_limit_nm[i] {
                check_open_low(
                    indexed("effort_limit_nm", i),
                    e,
                    0.0,
                    1.0e4,
                    "finite, > 0 and <= 10000 N·m",
                )?;
            }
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

    #[test]
    fn defaults_and_ideal_are_valid() {
        PlantParams::default().validate().unwrap();
        PlantParams::ideal().validate().unwrap();
    }

    #[test]
    fn errors_name_the_field() {
        let mut p = PlantParams::default();
        p.coulomb_friction_nm[3] = -1.0;
        let e = p.validate().unwrap_err();
        assert_eq!(e.field, "plant.coulomb_friction_nm[3]");
        assert!(e.to_string().contains("-1"), "{e}");

        let mut p = PlantParams::default();
        p.mass_scale[0] = f64::NAN;
        assert_eq!(p.validate().unwrap_err().field, "plant.mass_scale[0]");

        let p = PlantParams {
            substeps: 0,
            ..PlantParams::default()
        };
        assert_eq!(p.validate().unwrap_err().field, "plant.substeps");

        let mut p = PlantParams::default();
        p.effort_limit_nm[1] = Some(0.0);
        assert_eq!(p.validate().unwrap_err().field, "plant.effort_limit_nm[1]");

        let mut p = PlantParams::default();
        p.disturbance.max_frequency_hz = 0.05;
        assert_eq!(
            p.validate().unwrap_err().field,
            "plant.disturbance.max_frequency_hz"
        );

        let p = PlantParams {
            payload_inertia_kgm2: [1.0, 0.1, 0.1],
            ..PlantParams::default()
        };
        assert_eq!(
            p.validate().unwrap_err().field,
            "plant.payload_inertia_kgm2"
        );

        let p = PlantParams {
            coulomb_velocity_scale_rad_s: 0.0,
            ..PlantParams::default()
        };
        assert_eq!(
            p.validate().unwrap_err().field,
            "plant.coulomb_velocity_scale_rad_s"
        );
    }
}
