//! The arms the tests and benches drive the controller for, from the project's URDFs.
//! Baxter's s1 effort is Rethink's 100 N·m (the URDF's 50 N·m is below s1's gravity load; the
//! config applies the same override).
#![allow(dead_code)] // each test binary uses a part

use lfd_control::ControllerParams;
use lfd_model::{ArmModel, ArmSpec};
use nalgebra::Vector3;

/// Baxter's neutral pose, rad (s0, s1, e0, e1, w0, w1, w2).
pub const BAXTER_NEUTRAL_RAD: [f64; 7] = [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0];
/// The Panda's neutral pose ("ready"), rad.
pub const PANDA_NEUTRAL_RAD: [f64; 7] = [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785];
/// The UR5's neutral pose (tool0 down), rad.
pub const UR5_NEUTRAL_RAD: [f64; 6] = [0.0, -1.571, 1.571, -1.571, -1.571, 0.0];

/// The arm `joints` → `end_frame` of `config/robots/<file>`, gravity -z.
pub fn arm<const N: usize>(file: &str, joints: &[&str], end_frame: &str) -> ArmModel<N> {
    let path = format!("{}/../../config/robots/{file}", env!("CARGO_MANIFEST_DIR"));
    let spec = ArmSpec {
        joints: joints.iter().map(|j| j.to_string()).collect(),
        end_frame: end_frame.into(),
        locked_joints: Vec::new(),
        gravity_mps2: Vector3::new(0.0, 0.0, -ArmSpec::STANDARD_GRAVITY_MPS2),
    };
    ArmModel::from_urdf_file(path.as_ref(), &spec).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// Baxter's left arm, s1 overridden to 100 N·m.
pub fn baxter_left_model() -> ArmModel<7> {
    let spec = ArmSpec::baxter_left();
    let joints: Vec<&str> = spec.joints.iter().map(String::as_str).collect();
    let mut model = arm("baxter/baxter.urdf", &joints, &spec.end_frame);
    model
        .set_effort_limit("left_s1", 100.0)
        .expect("left_s1 is a moving joint");
    model
}

/// The Franka Panda with its hand.
pub fn panda_model() -> ArmModel<7> {
    let joints = [1, 2, 3, 4, 5, 6, 7].map(|i| format!("panda_joint{i}"));
    arm(
        "panda/panda.urdf",
        &joints.each_ref().map(String::as_str),
        "panda_hand_tcp",
    )
}

/// The UR5.
pub fn ur5_model() -> ArmModel<6> {
    let joints = [
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ];
    arm("ur5/ur5.urdf", &joints, "tool0")
}

/// The designed controller parameters for [`baxter_left_model`].
pub fn baxter_left_params() -> ControllerParams<7> {
    ControllerParams::design(&baxter_left_model(), &BAXTER_NEUTRAL_RAD)
        .expect("Baxter's design succeeds")
}
