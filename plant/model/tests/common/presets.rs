//! The robot presets every per-robot test and bench runs on: one table of (name, URDF, moving
//! joints, end frame) and [`for_each_preset!`], which instantiates generic code once per
//! preset with its compile-time joint count.
//!
//! Shared by lfd-model's tests and benches and by lfd-ik's (through `#[path]`), so a new
//! robot is added here once. Every joint not listed is locked at 0; gravity is (0, 0, −9.81)
//! in the URDF root frame, as in the Pinocchio references (`tests/data/<name>_reference.json`).
#![allow(dead_code)]

use std::path::PathBuf;

use lfd_model::nalgebra::Vector3;
use lfd_model::{ArmModel, ArmSpec};

/// One serial arm of a URDF.
#[derive(Debug)]
pub struct Preset {
    /// Preset name, as in `tests/data/<name>_reference.json`.
    pub name: &'static str,
    /// URDF path relative to the repository root.
    pub urdf: &'static str,
    /// Moving joints from the root to the end frame.
    pub joints: &'static [&'static str],
    /// Link whose pose is the end-frame pose.
    pub end_frame: &'static str,
}

/// Every preset. Keep in step with [`for_each_preset!`] (the model constructor rejects a
/// joint count that differs from the macro's `N`).
pub const PRESETS: [Preset; 4] = [
    Preset {
        name: "baxter-left",
        urdf: "config/robots/baxter/baxter.urdf",
        joints: &[
            "left_s0", "left_s1", "left_e0", "left_e1", "left_w0", "left_w1", "left_w2",
        ],
        end_frame: "left_gripper",
    },
    Preset {
        name: "baxter-right",
        urdf: "config/robots/baxter/baxter.urdf",
        joints: &[
            "right_s0", "right_s1", "right_e0", "right_e1", "right_w0", "right_w1", "right_w2",
        ],
        end_frame: "right_gripper",
    },
    Preset {
        name: "panda",
        urdf: "config/robots/panda/panda.urdf",
        joints: &[
            "panda_joint1",
            "panda_joint2",
            "panda_joint3",
            "panda_joint4",
            "panda_joint5",
            "panda_joint6",
            "panda_joint7",
        ],
        end_frame: "panda_hand_tcp",
    },
    Preset {
        name: "ur5",
        urdf: "config/robots/ur5/ur5.urdf",
        joints: &[
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint",
        ],
        end_frame: "tool0",
    },
];

/// Calls `$m!(ident, N, "name")` for every preset: a test-name identifier, the number of
/// moving joints (a const generic, so it cannot come from the table at run time) and the
/// preset's name in [`PRESETS`].
#[allow(unused_macros)] // test binaries that use only the table
macro_rules! for_each_preset {
    ($m:ident) => {
        $m!(baxter_left, 7, "baxter-left");
        $m!(baxter_right, 7, "baxter-right");
        $m!(panda, 7, "panda");
        $m!(ur5, 6, "ur5");
    };
}
#[allow(unused_imports)] // likewise
pub(crate) use for_each_preset;

/// A path relative to the repository root (both crates using this file sit two levels down).
pub fn repo_path(relative: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(relative)
}

/// The preset called `name`; panics on an unknown name.
pub fn preset(name: &str) -> &'static Preset {
    PRESETS
        .iter()
        .find(|p| p.name == name)
        .unwrap_or_else(|| panic!("no robot preset {name:?}"))
}

impl Preset {
    /// The arm's spec: its joints and end frame, nothing else locked off zero, standard gravity.
    pub fn spec(&self) -> ArmSpec {
        ArmSpec {
            joints: self.joints.iter().map(|j| j.to_string()).collect(),
            end_frame: self.end_frame.to_string(),
            locked_joints: Vec::new(),
            gravity_mps2: Vector3::new(0.0, 0.0, -ArmSpec::STANDARD_GRAVITY_MPS2),
        }
    }

    /// The model of this arm; panics if the URDF does not load or has other than `N` joints.
    pub fn model<const N: usize>(&self) -> ArmModel<N> {
        ArmModel::from_urdf_file(&repo_path(self.urdf), &self.spec())
            .unwrap_or_else(|e| panic!("preset {}: {e}", self.name))
    }
}
