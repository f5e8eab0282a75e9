//! The arm model of a configured `[robot]`. lfd-config validates the section (every process
//! reads it, for the joint count it dispatches on); building the model from it is this
//! crate's: [`RobotSection`] on `lfd_config::RobotConfig`.

use lfd_config::{ConfigError, RobotConfig, UrdfSource};

use crate::{ArmModel, ArmSpec};

/// The model-building reads of a configured `[robot]`.
pub trait RobotSection {
    /// The arm description for the model library.
    fn arm_spec(&self) -> ArmSpec;

    /// Loads the URDF and builds the `N`-joint arm model, effort overrides applied. `N` must
    /// be the configured joint count (binaries dispatch on it); `file` names the
    /// configuration in errors.
    fn load_model<const N: usize>(&self, file: &str) -> Result<ArmModel<N>, ConfigError>;

    /// The neutral pose for `model`: `robot.neutral_rad` checked against the joint limits, or
    /// the middle of each joint's limits (0 for a joint without limits).
    fn neutral_for<const N: usize>(
        &self,
        model: &ArmModel<N>,
        file: &str,
    ) -> Result<[f64; N], ConfigError>;
}

impl RobotSection for RobotConfig {
    fn arm_spec(&self) -> ArmSpec {
        ArmSpec {
            joints: self.joints.clone(),
            end_frame: self.end_frame.clone(),
            locked_joints: self.locked_joints_rad.clone(),
            gravity_mps2: self.gravity_mps2.into(),
        }
    }

    fn load_model<const N: usize>(&self, file: &str) -> Result<ArmModel<N>, ConfigError> {
        if self.joints.len() != N {
            return Err(ConfigError::invalid(
                file,
                "robot.joints",
                format!("{} names", self.joints.len()),
                format!("{N} joint names for this {N}-joint build"),
            ));
        }
        let spec = self.arm_spec();
        let model_err = |source: crate::ModelError| ConfigError::Model {
            file: file.to_owned(),
            source: Box::new(source),
        };
        let mut model = match &self.urdf {
            UrdfSource::Builtin(name) => {
                let text = lfd_config::preset::builtin_urdf(name).ok_or_else(|| {
                    ConfigError::invalid(
                        file,
                        "robot.urdf",
                        format!("\"builtin:{name}\""),
                        "a built-in URDF (builtin:baxter, builtin:panda, builtin:ur5) or a path",
                    )
                })?;
                ArmModel::<N>::from_urdf_str(text, &spec, &format!("builtin:{name}"))
            }
            UrdfSource::File(p) => ArmModel::<N>::from_urdf_file(p, &spec),
        }
        .map_err(model_err)?;
        for (name, effort) in &self.effort_limit_overrides_nm {
            model.set_effort_limit(name, *effort).map_err(model_err)?;
        }
        Ok(model)
    }

    fn neutral_for<const N: usize>(
        &self,
        model: &ArmModel<N>,
        file: &str,
    ) -> Result<[f64; N], ConfigError> {
        let joints = model.joints();
        let Some(v) = &self.neutral_rad else {
            return Ok(std::array::from_fn(|j| {
                let (lo, hi) = (joints[j].lower_rad, joints[j].upper_rad);
                if lo.is_finite() && hi.is_finite() {
                    0.5 * (lo + hi)
                } else {
                    0.0
                }
            }));
        };
        let q: [f64; N] = v.as_slice().try_into().map_err(|_| {
            ConfigError::invalid(
                file,
                "robot.neutral_rad",
                format!("{} values", v.len()),
                format!("{N} values, one per joint of robot.joints"),
            )
        })?;
        for (j, (q, info)) in q.iter().zip(joints).enumerate() {
            if !(info.lower_rad..=info.upper_rad).contains(q) {
                return Err(ConfigError::invalid(
                    file,
                    format!("robot.neutral_rad[{j}]"),
                    q,
                    format!(
                        "inside {}'s limits [{}, {}] rad (URDF {})",
                        info.name, info.lower_rad, info.upper_rad, self.urdf
                    ),
                ));
            }
        }
        Ok(q)
    }
}
