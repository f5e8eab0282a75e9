//! The robot presets every per-robot test and bench runs on, read from the presets the
//! configuration ships (`config/robots/<name>.toml`: URDF, joints, end frame, neutral pose,
//! effort overrides), so tests and configuration share one copy of each robot's data; and
//! [`for_each_preset!`](crate::for_each_preset), which instantiates generic code once per
//! preset with its compile-time joint count.
//!
//! A new robot is added to the configuration once and to [`PRESET_NAMES`] and the macro here.
//! Every joint not listed is locked at 0; gravity is (0, 0, −9.81) in the URDF root frame, as
//! in the Pinocchio references (`plant/model/tests/data/<name>_reference.json`).

use std::path::PathBuf;

use lfd_model::nalgebra::Vector3;
use lfd_model::{ArmModel, ArmSpec};

/// Every shipped preset. Keep in step with [`for_each_preset!`] (the model constructor rejects
/// a joint count that differs from the macro's `N`).
pub const PRESET_NAMES: [&str; 4] = ["baxter-left", "baxter-right", "panda", "ur5"];

/// One serial arm of a URDF, as its preset file describes it.
#[derive(Debug, Clone)]
pub struct Preset {
    /// Preset name, as in `plant/model/tests/data/<name>_reference.json`.
    pub name: String,
    /// URDF path relative to the repository root.
    pub urdf: String,
    /// Moving joints from the root to the end frame.
    pub joints: Vec<String>,
    /// Link whose pose is the end-frame pose.
    pub end_frame: String,
    /// The preset's neutral pose (rad).
    pub neutral_rad: Vec<f64>,
    /// Effort limits the preset sets instead of the URDF's (joint, N·m).
    pub effort_overrides_nm: Vec<(String, f64)>,
}

/// Calls `$m!(ident, N, "name")` for every preset: a test-name identifier, the number of
/// moving joints (a const generic, so it cannot come from the files at run time) and the
/// preset's name in [`PRESET_NAMES`].
#[macro_export]
macro_rules! for_each_preset {
    ($m:ident) => {
        $m!(baxter_left, 7, "baxter-left");
        $m!(baxter_right, 7, "baxter-right");
        $m!(panda, 7, "panda");
        $m!(ur5, 6, "ur5");
    };
}
pub use crate::for_each_preset;

/// A path relative to the repository root.
pub fn repo_path(relative: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(relative)
}

/// The preset called `name`, read from `config/robots/<name>.toml`; panics (naming the file
/// and key) on an unknown name or a file without the keys.
pub fn preset(name: &str) -> Preset {
    let file = repo_path(&format!("config/robots/{name}.toml"));
    let shown = file.display();
    let text = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{shown}: {e}"));
    let doc: toml::Table = text.parse().unwrap_or_else(|e| panic!("{shown}: {e}"));
    let robot = doc
        .get("robot")
        .and_then(toml::Value::as_table)
        .unwrap_or_else(|| panic!("{shown}: no [robot] table"));
    let key = |k: &str| {
        robot
            .get(k)
            .unwrap_or_else(|| panic!("{shown}: no robot.{k}"))
    };
    let urdf = key("urdf").as_str().expect("robot.urdf is a string");
    // `builtin:<robot>` is config/robots/<robot>/<robot>.urdf (lfd-config embeds those files).
    let builtin = urdf
        .strip_prefix("builtin:")
        .unwrap_or_else(|| panic!("{shown}: robot.urdf = {urdf:?} is not a builtin URDF"));
    let strings = |v: &toml::Value| -> Vec<String> {
        v.as_array()
            .expect("an array")
            .iter()
            .map(|s| s.as_str().expect("a string").to_string())
            .collect()
    };
    let number = |v: &toml::Value| v.as_float().or(v.as_integer().map(|i| i as f64));
    Preset {
        name: name.to_string(),
        urdf: format!("config/robots/{builtin}/{builtin}.urdf"),
        joints: strings(key("joints")),
        end_frame: key("end_frame").as_str().expect("a string").to_string(),
        neutral_rad: key("neutral_rad")
            .as_array()
            .expect("robot.neutral_rad is an array")
            .iter()
            .map(|v| number(v).expect("a number"))
            .collect(),
        effort_overrides_nm: robot
            .get("effort_limit_overrides_nm")
            .and_then(toml::Value::as_table)
            .map(|t| {
                t.iter()
                    .map(|(j, v)| (j.clone(), number(v).expect("a number")))
                    .collect()
            })
            .unwrap_or_default(),
    }
}

/// Every preset of [`PRESET_NAMES`].
pub fn presets() -> Vec<Preset> {
    PRESET_NAMES.iter().map(|n| preset(n)).collect()
}

impl Preset {
    /// The arm's spec: its joints and end frame, nothing else locked off zero, standard gravity.
    pub fn spec(&self) -> ArmSpec {
        ArmSpec {
            joints: self.joints.clone(),
            end_frame: self.end_frame.clone(),
            locked_joints: Vec::new(),
            gravity_mps2: Vector3::new(0.0, 0.0, -ArmSpec::STANDARD_GRAVITY_MPS2),
        }
    }

    /// The model of this arm as its URDF gives it; panics if the URDF does not load or has
    /// other than `N` joints.
    pub fn model<const N: usize>(&self) -> ArmModel<N> {
        ArmModel::from_urdf_file(&repo_path(&self.urdf), &self.spec())
            .unwrap_or_else(|e| panic!("preset {}: {e}", self.name))
    }

    /// [`Preset::model`] with the preset's effort overrides applied (what the configuration
    /// gives the controller and the plant).
    pub fn configured_model<const N: usize>(&self) -> ArmModel<N> {
        let mut model = self.model::<N>();
        for (joint, effort_nm) in &self.effort_overrides_nm {
            model
                .set_effort_limit(joint, *effort_nm)
                .unwrap_or_else(|e| panic!("preset {}: {e}", self.name));
        }
        model
    }

    /// The neutral pose as an `N`-array; panics on another length.
    pub fn neutral<const N: usize>(&self) -> [f64; N] {
        self.neutral_rad.as_slice().try_into().unwrap_or_else(|_| {
            panic!(
                "preset {}: neutral_rad has {} values",
                self.name,
                self.neutral_rad.len()
            )
        })
    }
}
