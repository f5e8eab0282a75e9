//! `[controller]`: overrides of the gains [`ControllerParams::design`] derives from the arm
//! model, read by this crate from its section of the configuration ([`ControllerSection`] on
//! `lfd_config::Config`).

use lfd_config::{Config, ConfigError, per_joint};
use lfd_model::{ArmModel, RobotSection};
use serde::Deserialize;

use crate::{ControllerParams, SwitchingTerm};

/// `[controller]` as written.
#[derive(Debug, Default, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawController {
    k_e: Option<Vec<f64>>,
    k_p1: Option<Vec<f64>>,
    k_p2: Option<Vec<f64>>,
    k_s: Option<Vec<f64>>,
    k_b_rad: Option<Vec<f64>>,
    gamma: Option<Vec<f64>>,
    kappa: Option<Vec<f64>>,
    dead_zone_rad_s: Option<Vec<f64>>,
    switching: Option<String>,
    boundary_layer_rad_s: Option<f64>,
    learning: Option<bool>,
    faults: Option<RawControllerFaults>,
    cmac: Option<RawCmac>,
}

/// `[controller.faults]`.
#[derive(Debug, Default, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawControllerFaults {
    error_fraction_of_bound: Option<f64>,
    max_saturation_s: Option<f64>,
}

/// `[controller.cmac]`.
#[derive(Debug, Default, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCmac {
    layers: Option<usize>,
    table_size: Option<usize>,
    position_cells: Option<u32>,
    velocity_cells: Option<u32>,
    acceleration_cells: Option<u32>,
    acceleration_range_rad_s2: Option<f64>,
    receptive_width: Option<f64>,
}

/// The controller parameters of a configuration.
pub trait ControllerSection {
    /// The controller's parameters for `model`: the design from the arm model at the neutral
    /// pose ([`ControllerParams::design`]), then `[controller]` overrides, then validation
    /// (errors name `controller.<key>[joint]`).
    fn controller_params<const N: usize>(
        &self,
        model: &ArmModel<N>,
    ) -> Result<ControllerParams<N>, ConfigError>;
}

impl ControllerSection for Config {
    fn controller_params<const N: usize>(
        &self,
        model: &ArmModel<N>,
    ) -> Result<ControllerParams<N>, ConfigError> {
        let neutral = self.robot.neutral_for(model, &self.source)?;
        let mut p = ControllerParams::design(model, &neutral).map_err(|e| {
            ConfigError::invalid(
                &self.source,
                "robot",
                format!("{} ({e})", self.robot.urdf),
                "an arm the controller can be designed for",
            )
        })?;
        let o: RawController = self.section("controller").read()?;
        let file = &self.source;
        macro_rules! set {
            ($($f:ident),*) => { $(
                if let Some(v) = &o.$f {
                    p.$f = per_joint(file, concat!("controller.", stringify!($f)), v)?;
                }
            )* };
        }
        set!(k_e, k_p1, k_p2, k_s, k_b_rad, gamma, kappa, dead_zone_rad_s);
        if let Some(l) = o.learning {
            p.learning = l;
        }
        p.switching = switching(&o, p.switching, file)?;
        if let Some(f) = &o.faults {
            if let Some(v) = f.error_fraction_of_bound {
                p.faults.error_fraction_of_bound = v;
            }
            if let Some(v) = f.max_saturation_s {
                p.faults.max_saturation_s = v;
            }
        }
        if let Some(c) = &o.cmac {
            apply_cmac(c, &mut p);
        }
        p.validate().map_err(|e| {
            let key = match e.joint {
                Some(j) => format!("controller.{}[{j}]", e.field),
                None => format!("controller.{}", e.field),
            };
            ConfigError::invalid(file, key, e.value, e.allowed)
        })?;
        Ok(p)
    }
}

/// `controller.switching` and `boundary_layer_rad_s` over the designed term `designed`.
fn switching(
    o: &RawController,
    designed: SwitchingTerm,
    file: &str,
) -> Result<SwitchingTerm, ConfigError> {
    let width = o.boundary_layer_rad_s;
    Ok(match o.switching.as_deref() {
        None => match (designed, width) {
            (SwitchingTerm::BoundaryLayer { .. }, Some(w)) => {
                SwitchingTerm::BoundaryLayer { width_rad_s: w }
            }
            (s, _) => s,
        },
        Some("sign") => SwitchingTerm::Sign,
        Some("boundary_layer") => SwitchingTerm::BoundaryLayer {
            width_rad_s: width.unwrap_or(crate::design::BOUNDARY_LAYER_RAD_S),
        },
        Some(other) => {
            return Err(ConfigError::invalid(
                file,
                "controller.switching",
                format!("{other:?}"),
                "\"sign\" or \"boundary_layer\"",
            ));
        }
    })
}

/// `[controller.cmac]`: the cell counts and the acceleration range apply to every joint.
fn apply_cmac<const N: usize>(c: &RawCmac, p: &mut ControllerParams<N>) {
    if let Some(v) = c.layers {
        p.cmac.layers = v;
    }
    if let Some(v) = c.table_size {
        p.cmac.table_size = v;
    }
    if let Some(v) = c.receptive_width {
        p.cmac.receptive_width = v;
    }
    for i in 0..N {
        if let Some(n) = c.position_cells {
            p.cmac.position_rad[i].cells = n;
        }
        if let Some(n) = c.velocity_cells {
            p.cmac.velocity_rad_s[i].cells = n;
        }
        if let Some(n) = c.acceleration_cells {
            p.cmac.acceleration_rad_s2[i].cells = n;
        }
        if let Some(a) = c.acceleration_range_rad_s2 {
            p.cmac.acceleration_rad_s2[i].low = -a;
            p.cmac.acceleration_rad_s2[i].high = a;
        }
    }
}
