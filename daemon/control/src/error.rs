//! The crate's error types: a bad parameter, named by field, joint and allowed range
//! ([`ParamError`]), and an arm the gain design refuses, named by joint ([`DesignError`]).

use std::fmt;

/// A controller or CMAC parameter outside its allowed range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParamError {
    /// The field's path as the `[controller]` config spells it, e.g. `k_b_rad` or `cmac.layers`.
    pub field: &'static str,
    /// The joint (or input axis) index for per-joint arrays, `None` for scalars.
    pub joint: Option<usize>,
    /// The offending value (integers are converted exactly up to 2^53).
    pub value: f64,
    /// The allowed range, in words, e.g. `"finite and > 0"`.
    pub allowed: &'static str,
}

impl fmt::Display for ParamError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.joint {
            Some(j) => write!(
                f,
                "controller.{}[{}] = {} is out of range: allowed {}",
                self.field, j, self.value, self.allowed
            ),
            None => write!(
                f,
                "controller.{} = {} is out of range: allowed {}",
                self.field, self.value, self.allowed
            ),
        }
    }
}

impl std::error::Error for ParamError {}

/// Why [`ControllerParams::design`](crate::ControllerParams::design) refuses an arm model.
#[derive(Debug, Clone, PartialEq)]
pub enum DesignError {
    /// A joint the design has no rule for: its constants (k_b, the CMAC's ranges, the
    /// gravity envelope's half turn) are rotations.
    UnsupportedJoint {
        /// URDF joint name.
        joint: String,
        /// Its kind, e.g. `prismatic`.
        kind: &'static str,
    },
    /// A joint limit from the model is outside its allowed range.
    JointLimit {
        /// URDF joint name.
        joint: String,
        /// Which limit, e.g. `effort limit`.
        field: &'static str,
        /// The model's value.
        value: f64,
        /// The allowed range, in words.
        allowed: &'static str,
    },
    /// The neutral pose is not finite or lies outside a joint's position limits.
    NeutralPose {
        /// URDF joint name.
        joint: String,
        /// The neutral position given, rad.
        value_rad: f64,
        /// The joint's lower limit, rad.
        lower_rad: f64,
        /// The joint's upper limit, rad.
        upper_rad: f64,
    },
    /// The mass matrix at the neutral pose cannot be inverted (a moving body without mass or
    /// inertia about its joint).
    SingularMassMatrix,
    /// A joint's effective inertia 1/(M⁻¹)_jj at the neutral pose is not finite and positive.
    EffectiveInertia {
        /// URDF joint name.
        joint: String,
        /// The value, kg·m².
        value_kgm2: f64,
    },
    /// Gravity alone needs more torque than the joint's effort limit somewhere inside the
    /// joint limits: the arm could not hold itself there.
    GravityExceedsEffort {
        /// URDF joint name.
        joint: String,
        /// The largest gravity load found, N·m.
        gravity_nm: f64,
        /// The joint's effort limit, N·m.
        effort_nm: f64,
        /// The pose of that load, rad, one value per joint.
        pose_rad: Vec<f64>,
    },
}

impl fmt::Display for DesignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            DesignError::UnsupportedJoint { joint, kind } => write!(
                f,
                "joint {joint:?} is {kind}: the controller design allows revolute and \
                 continuous joints"
            ),
            DesignError::JointLimit {
                joint,
                field,
                value,
                allowed,
            } => write!(
                f,
                "joint {joint:?}: {field} = {value} is out of range: allowed {allowed}"
            ),
            DesignError::NeutralPose {
                joint,
                value_rad,
                lower_rad,
                upper_rad,
            } => write!(
                f,
                "joint {joint:?}: neutral position {value_rad} rad is outside its limits \
                 [{lower_rad}, {upper_rad}] rad"
            ),
            DesignError::SingularMassMatrix => write!(
                f,
                "the mass matrix at the neutral pose is singular: allowed a URDF whose moving \
                 bodies have mass and inertia"
            ),
            DesignError::EffectiveInertia { joint, value_kgm2 } => write!(
                f,
                "joint {joint:?}: effective inertia 1/(M⁻¹)_jj = {value_kgm2} kg·m² at the \
                 neutral pose is out of range: allowed finite and > 0"
            ),
            DesignError::GravityExceedsEffort {
                joint,
                gravity_nm,
                effort_nm,
                pose_rad,
            } => write!(
                f,
                "joint {joint:?}: gravity load {gravity_nm:.2} N·m at q = {pose_rad:.3?} rad \
                 exceeds its effort limit {effort_nm} N·m (allowed: gravity load <= effort \
                 limit): the arm could not hold itself"
            ),
        }
    }
}

impl std::error::Error for DesignError {}

/// Checks `value` against `ok`, returning a [`ParamError`] describing `allowed` if it fails.
pub(crate) fn check(
    field: &'static str,
    joint: Option<usize>,
    value: f64,
    allowed: &'static str,
    ok: impl Fn(f64) -> bool,
) -> Result<(), ParamError> {
    if ok(value) {
        Ok(())
    } else {
        Err(ParamError {
            field,
            joint,
            value,
            allowed,
        })
    }
}

/// `value` is finite and strictly positive.
pub(crate) fn positive(v: f64) -> bool {
    v.is_finite() && v > 0.0
}

/// `value` is finite and not negative.
pub(crate) fn non_negative(v: f64) -> bool {
    v.is_finite() && v >= 0.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_names_field_joint_and_range() {
        let e = check("k_b_rad", Some(4), -1.0, "finite and > 0", positive).unwrap_err();
        assert_eq!(
            e.to_string(),
            "controller.k_b_rad[4] = -1 is out of range: allowed finite and > 0"
        );
        let e = check("cmac.layers", None, 0.0, "1..=256", |v| v >= 1.0).unwrap_err();
        assert_eq!(
            e.to_string(),
            "controller.cmac.layers = 0 is out of range: allowed 1..=256"
        );
    }
}
