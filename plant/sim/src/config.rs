//! `[plant]`: what the simulated arm has that the controller is not told, read by this crate
//! from its section of the configuration ([`PlantSection`] on `lfd_config::Config`).

use lfd_config::{Config, ConfigError, per_joint};
use lfd_model::{ArmModel, RobotSection};
use serde::Deserialize;

use crate::PlantParams;

/// `[plant]` as written: overrides of the defaults [`PlantParams::for_arm`] derives from the
/// arm model.
#[derive(Debug, Default, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlant {
    use_urdf_damping: Option<bool>,
    viscous_friction_nms_per_rad: Option<Vec<f64>>,
    coulomb_friction_nm: Option<Vec<f64>>,
    coulomb_velocity_scale_rad_s: Option<f64>,
    payload_mass_kg: Option<f64>,
    payload_com_m: Option<[f64; 3]>,
    payload_inertia_kgm2: Option<[f64; 3]>,
    mass_scale: Option<Vec<f64>>,
    com_offset_m: Option<Vec<[f64; 3]>>,
    stop_stiffness_nm_per_rad: Option<f64>,
    stop_damping_ratio: Option<f64>,
    substeps: Option<u32>,
    initial_q_rad: Option<Vec<f64>>,
    disturbance: Option<RawDisturbance>,
}

/// `[plant.disturbance]`.
#[derive(Debug, Default, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawDisturbance {
    amplitude_nm: Option<Vec<f64>>,
    min_frequency_hz: Option<f64>,
    max_frequency_hz: Option<f64>,
    seed: Option<u64>,
}

/// The plant parameters of a configuration.
pub trait PlantSection {
    /// The simulated arm's parameters for `model`: [`PlantParams::for_arm`] (every per-joint
    /// value derived from the model, the start at the neutral pose), then `[plant]`
    /// overrides, then validation (errors name `plant.<key>` and the layer that set it).
    fn plant_params<const N: usize>(
        &self,
        model: &ArmModel<N>,
    ) -> Result<PlantParams<N>, ConfigError>;
}

impl PlantSection for Config {
    fn plant_params<const N: usize>(
        &self,
        model: &ArmModel<N>,
    ) -> Result<PlantParams<N>, ConfigError> {
        let section = self.section("plant");
        let r: RawPlant = section.read()?;
        let mut p = PlantParams::for_arm(model);
        p.initial_q_rad = self
            .robot
            .neutral_for(model, self.origin_of("robot.neutral_rad"))?;
        let joints = |key: &str, v: &Option<Vec<f64>>| -> Result<Option<[f64; N]>, ConfigError> {
            v.as_deref()
                .map(|v| per_joint(section.origin(key), key, v))
                .transpose()
        };
        macro_rules! set {
            ($($f:ident),*) => { $( if let Some(v) = r.$f { p.$f = v; } )* };
        }
        macro_rules! set_joints {
            ($($f:ident),*) => { $(
                if let Some(v) = joints(concat!("plant.", stringify!($f)), &r.$f)? {
                    p.$f = v;
                }
            )* };
        }
        set!(
            use_urdf_damping,
            coulomb_velocity_scale_rad_s,
            payload_mass_kg,
            payload_com_m,
            payload_inertia_kgm2,
            stop_stiffness_nm_per_rad,
            stop_damping_ratio,
            substeps
        );
        set_joints!(
            viscous_friction_nms_per_rad,
            coulomb_friction_nm,
            mass_scale,
            initial_q_rad
        );
        if let Some(v) = &r.com_offset_m {
            let key = "plant.com_offset_m";
            p.com_offset_m = v.as_slice().try_into().map_err(|_| {
                section.invalid(
                    key,
                    format!("{} offsets", v.len()),
                    format!("{N} [x, y, z] offsets, one per joint of robot.joints"),
                )
            })?;
        }
        if let Some(d) = &r.disturbance {
            if let Some(v) = joints("plant.disturbance.amplitude_nm", &d.amplitude_nm)? {
                p.disturbance.amplitude_nm = v;
            }
            if let Some(v) = d.min_frequency_hz {
                p.disturbance.min_frequency_hz = v;
            }
            if let Some(v) = d.max_frequency_hz {
                p.disturbance.max_frequency_hz = v;
            }
            if let Some(v) = d.seed {
                p.disturbance.seed = v;
            }
        }
        p.validate().map_err(|e| {
            let key = if e.field.starts_with("plant.") {
                e.field.clone()
            } else {
                format!("plant.{}", e.field)
            };
            section.invalid(&key, &e.value, e.allowed)
        })?;
        Ok(p)
    }
}
