//! Which arm of a URDF to model: the moving joints, the end frame, locked joint values, gravity.

use nalgebra::Vector3;

/// Selects a serial arm inside a URDF.
///
/// Every joint not listed in `joints` is locked: at its value in `locked_joints` if given,
/// at 0 otherwise (gripper fingers, head pan, the other arm, ...).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmSpec {
    /// Moving joints in order from the root to the end frame.
    pub joints: Vec<String>,
    /// Link whose pose [`crate::ArmModel::fk`] returns.
    pub end_frame: String,
    /// Joints locked at a non-zero value (rad or m); all other non-moving joints are at 0.
    pub locked_joints: Vec<(String, f64)>,
    /// Gravity acceleration in the URDF root frame, m/s².
    pub gravity_mps2: Vector3<f64>,
}

impl ArmSpec {
    /// Standard gravity pointing down the root frame's z axis (m/s²).
    pub const STANDARD_GRAVITY_MPS2: f64 = 9.81;
}
