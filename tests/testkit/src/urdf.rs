//! Synthetic URDFs with known answers: each arm's text (the fixed ones are files in
//! `tests/testkit/urdf/`, the ones a test varies are built here from their parameters) and the
//! [`ArmSpec`] that selects its moving joints.

use std::path::PathBuf;

use lfd_model::ArmSpec;
use lfd_model::nalgebra::Vector3;

/// Standard gravity, m/s², as every fixture here uses it.
pub const G_MPS2: f64 = ArmSpec::STANDARD_GRAVITY_MPS2;

/// The path of fixture file `name` in `tests/testkit/urdf/` (for tests that hand a URDF to a
/// process by path).
pub fn file(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("urdf")
        .join(name)
}

fn spec(joints: &[&str], end_frame: &str, gravity_mps2: Vector3<f64>) -> ArmSpec {
    ArmSpec {
        joints: joints.iter().map(|j| j.to_string()).collect(),
        end_frame: end_frame.into(),
        locked_joints: Vec::new(),
        gravity_mps2,
    }
}

fn down() -> Vector3<f64> {
    Vector3::new(0.0, 0.0, -G_MPS2)
}

/// A vertical column turning about z, an upper arm and a forearm pitching about y, a tool
/// frame at the forearm's end; the elbow is continuous and declares Coulomb friction; efforts
/// 40, 20 and 10 N·m (`three_joint.urdf`).
pub const THREE_JOINT: &str = include_str!("../urdf/three_joint.urdf");

/// [`THREE_JOINT`]'s joints turn, shoulder, elbow; end frame tool; gravity −z.
pub fn three_joint_spec() -> ArmSpec {
    spec(&["turn", "shoulder", "elbow"], "tool", down())
}

/// A continuous base yaw (no position limits), then shoulder and elbow pitch, a tip frame;
/// efforts 30, 40 and 15 N·m (`yaw_pitch_pitch.urdf`).
pub const YAW_PITCH_PITCH: &str = include_str!("../urdf/yaw_pitch_pitch.urdf");

/// [`YAW_PITCH_PITCH`]'s joints yaw, shoulder, elbow; end frame tip; gravity −z.
pub fn yaw_pitch_pitch_spec() -> ArmSpec {
    spec(&["yaw", "shoulder", "elbow"], "tip", down())
}

/// A 1 kg point-like bob (0.01 kg·m² about its centre) 0.5 m below a y-axis pivot
/// (`pendulum.urdf`).
pub const PENDULUM: &str = include_str!("../urdf/pendulum.urdf");

/// [`PENDULUM`]'s joint pivot; end frame bob; gravity −z.
pub fn pendulum_spec() -> ArmSpec {
    spec(&["pivot"], "bob", down())
}

/// A planar two-link arm in the x–y plane, joints about z, gravity along −y, for the model's
/// closed-form check: body 2's mass sits in a separate link fixed to it (rotated, so the
/// isotropic inertia must survive the merge); the end frame hangs behind a locked revolute
/// joint; the base has a heavy pedestal before the first joint that must not matter.
pub mod planar_two_link {
    use super::*;

    /// Link 1's length, m.
    pub const L1: f64 = 0.7;
    /// Link 2's length (to the locked wrist), m.
    pub const L2: f64 = 0.5;
    /// Link 1's centre of mass from joint 1, m.
    pub const LC1: f64 = 0.3;
    /// Link 2's centre of mass from joint 2, m.
    pub const LC2: f64 = 0.2;
    /// Link 1's mass, kg.
    pub const M1: f64 = 2.0;
    /// Link 2's mass in [`urdf_default`], kg.
    pub const M2: f64 = 1.5;
    /// Link 1's inertia about its centre (y and z), kg·m².
    pub const I1: f64 = 0.04;
    /// Link 2's isotropic inertia about its centre, kg·m².
    pub const I2: f64 = 0.02;
    /// Gravity along −y, m/s².
    pub const G: f64 = G_MPS2;
    /// The tool's offset behind the locked wrist, m.
    pub const TOOL: f64 = 0.1;
    /// The wrist's locked angle, rad.
    pub const LOCK_RAD: f64 = std::f64::consts::FRAC_PI_2;

    /// The arm with link 2's mass written as `m2` (a test may write an invalid one).
    pub fn urdf(m2: &str) -> String {
        format!(
            r#"<robot name="two_link">
  <link name="world"/>
  <link name="pedestal"><inertial><mass value="50"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>
  <link name="link1"><inertial><origin xyz="{LC1} 0 0"/><mass value="{M1}"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="{I1}" iyz="0" izz="{I1}"/></inertial></link>
  <link name="link2"/>
  <link name="link2_mass"><inertial><origin xyz="0 0 0" rpy="0.4 -0.3 1.1"/><mass value="{m2}"/>
    <inertia ixx="{I2}" ixy="0" ixz="0" iyy="{I2}" iyz="0" izz="{I2}"/></inertial></link>
  <link name="wrist"/>
  <link name="tool"/>
  <joint name="mount" type="fixed"><parent link="world"/><child link="pedestal"/><origin xyz="0.1 0.2 0.3"/></joint>
  <joint name="j1" type="revolute"><parent link="pedestal"/><child link="link1"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="2"/><dynamics damping="0.5" friction="0.1"/></joint>
  <joint name="j2" type="continuous"><parent link="link1"/><child link="link2"/><origin xyz="{L1} 0 0"/>
    <axis xyz="0 0 2"/></joint>
  <joint name="mass_fix" type="fixed"><parent link="link2"/><child link="link2_mass"/><origin xyz="{LC2} 0 0" rpy="0.2 0.1 -0.7"/></joint>
  <joint name="wrist_lock" type="revolute"><parent link="link2"/><child link="wrist"/><origin xyz="{L2} 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="tool_fix" type="fixed"><parent link="wrist"/><child link="tool"/><origin xyz="{TOOL} 0 0"/></joint>
</robot>"#
        )
    }

    /// The arm with link 2's mass [`M2`].
    pub fn urdf_default() -> String {
        urdf(&M2.to_string())
    }

    /// Joints j1, j2; end frame tool behind wrist_lock locked at [`LOCK_RAD`]; gravity −y.
    pub fn spec() -> ArmSpec {
        ArmSpec {
            joints: vec!["j1".into(), "j2".into()],
            end_frame: "tool".into(),
            locked_joints: vec![("wrist_lock".into(), LOCK_RAD)],
            gravity_mps2: Vector3::new(0.0, -G, 0.0),
        }
    }
}

/// A two-link arm pitching about y under gravity −z, for the controller's gain design: link i
/// is a rod along its local z with its centre of mass at half its length — the upper arm 4 kg
/// over 0.5 m, the forearm 2 kg over 0.4 m to the tip — standing straight up at q = 0.
pub mod pitch_two_link {
    use super::*;

    /// The upper arm's mass, kg.
    pub const UPPER_KG: f64 = 4.0;
    /// The upper arm's length (shoulder to elbow), m.
    pub const UPPER_M: f64 = 0.5;
    /// The forearm's mass, kg.
    pub const FORE_KG: f64 = 2.0;
    /// The forearm's length (elbow to tip), m.
    pub const FORE_M: f64 = 0.4;

    /// The arm with the shoulder's effort limit and position limits given, and `joint2` as the
    /// second joint's element (type, limits), for the variants.
    pub fn urdf(effort1_nm: f64, lower1: f64, upper1: f64, joint2: &str) -> String {
        format!(
            r#"<robot name="two_link">
  <link name="base"/>
  <link name="upper">
    <inertial><origin xyz="0 0 {upper_com}"/><mass value="{UPPER_KG}"/>
      <inertia ixx="0.09" iyy="0.09" izz="0.004" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="fore">
    <inertial><origin xyz="0 0 {fore_com}"/><mass value="{FORE_KG}"/>
      <inertia ixx="0.03" iyy="0.03" izz="0.002" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="tip"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/><axis xyz="0 1 0"/>
    <limit lower="{lower1}" upper="{upper1}" effort="{effort1_nm}" velocity="2.0"/>
  </joint>
  {joint2}
  <joint name="tip_fixed" type="fixed">
    <parent link="fore"/><child link="tip"/><origin xyz="0 0 {FORE_M}"/>
  </joint>
</robot>"#,
            upper_com = UPPER_M / 2.0,
            fore_com = FORE_M / 2.0,
        )
    }

    /// The usual second joint: a revolute elbow at the upper arm's end ([`UPPER_M`] up),
    /// ±2.5 rad, 20 N·m.
    pub const ELBOW: &str = r#"<joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/><origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="20.0" velocity="3.0"/>
  </joint>"#;

    /// [`ELBOW`] continuous (no position limits, still 20 N·m).
    pub const CONTINUOUS_ELBOW: &str = r#"<joint name="elbow" type="continuous">
    <parent link="upper"/><child link="fore"/><origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>
    <limit effort="20.0" velocity="3.0"/>
  </joint>"#;

    /// A continuous elbow without `<limit>`: neither an effort nor a velocity limit.
    pub const BARE_CONTINUOUS_ELBOW: &str = r#"<joint name="elbow" type="continuous">
    <parent link="upper"/><child link="fore"/><origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>
  </joint>"#;

    /// A prismatic elbow sliding 0–0.2 m along z.
    pub const PRISMATIC_ELBOW: &str = r#"<joint name="elbow" type="prismatic">
    <parent link="upper"/><child link="fore"/><origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="0.2" effort="20.0" velocity="0.5"/>
  </joint>"#;

    /// Joints shoulder, elbow; end frame tip; gravity −z.
    pub fn spec() -> ArmSpec {
        super::spec(&["shoulder", "elbow"], "tip", down())
    }
}
