//! Loop cores for the test arms, built from their URDFs through the controller's design, and a
//! toy plant for driving them: Baxter's left arm (7 joints), the UR5 (6) and a synthetic
//! 3-joint arm whose base yaw is continuous (no position limits).
#![allow(dead_code)] // each test binary uses a part

use lfd_control::{ControllerParams, effective_inertia};
use lfd_loop::core::{CoreParams, LoopCore, PlantSample};
use lfd_loop::safety::SafetyLimits;
use lfd_loop::setpoints::SetpointLimits;
use lfd_loop::{JointVector, Reference};
use lfd_model::{ArmModel, ArmSpec};
use nalgebra::Vector3;

pub const PERIOD_NS: u64 = 1_000_000;

/// One test arm: the core's parameters and what the tests need to move it.
pub struct Arm<const N: usize> {
    /// For messages.
    pub name: &'static str,
    pub params: CoreParams<N>,
    /// Where the arm starts and is held, rad.
    pub neutral: JointVector<N>,
    /// Effective inertias 1/(M⁻¹)_jj at the neutral pose, kg·m²: the toy plant's.
    pub inertia: [f64; N],
    /// The joint the tests' setpoints move (Baxter's w0).
    pub moved: usize,
}

/// The arm `joints` → `end_frame` of `config/robots/<file>`, gravity -z.
fn model<const N: usize>(file: &str, joints: &[&str], end_frame: &str) -> ArmModel<N> {
    let path = format!("{}/../../config/robots/{file}", env!("CARGO_MANIFEST_DIR"));
    ArmModel::from_urdf_file(path.as_ref(), &spec(joints, end_frame))
        .unwrap_or_else(|e| panic!("{e}"))
}

fn spec(joints: &[&str], end_frame: &str) -> ArmSpec {
    ArmSpec {
        joints: joints.iter().map(|j| j.to_string()).collect(),
        end_frame: end_frame.into(),
        locked_joints: Vec::new(),
        gravity_mps2: Vector3::new(0.0, 0.0, -ArmSpec::STANDARD_GRAVITY_MPS2),
    }
}

impl<const N: usize> Arm<N> {
    /// The core parameters lfdd would build for `model` at `neutral` (the controller's design,
    /// setpoint limits from the joints and k_b), with test thresholds.
    fn new(name: &'static str, model: &ArmModel<N>, neutral: [f64; N], moved: usize) -> Self {
        let controller =
            ControllerParams::design(model, &neutral).unwrap_or_else(|e| panic!("{name}: {e}"));
        let joints = model.joints();
        let params = CoreParams {
            period_ns: PERIOD_NS,
            controller,
            safety: SafetyLimits {
                plant_timeout_ticks: 10,
                setpoint_timeout_ticks: 20,
                overrun_fault_streak: 20,
                auto_reset: false,
            },
            setpoint_limits: SetpointLimits {
                lower_rad: JointVector::from_fn(|i, _| joints[i].lower_rad),
                upper_rad: JointVector::from_fn(|i, _| joints[i].upper_rad),
                max_jump_rad: JointVector::from(controller.k_b_rad),
            },
            setpoint_buffer: 64,
            hold_decel_rad_s2: 4.0,
        };
        let inertia = effective_inertia(&model.mass_matrix(&neutral.into())).expect(name);
        Arm {
            name,
            params,
            neutral: neutral.into(),
            inertia,
            moved,
        }
    }

    pub fn core(&self) -> LoopCore<N> {
        LoopCore::new(self.params).expect("designed parameters are valid")
    }

    /// A toy plant at rest at the neutral pose.
    pub fn plant(&self) -> ToyPlant<N> {
        ToyPlant {
            q: self.neutral,
            v: JointVector::zeros(),
            inertia: self.inertia,
        }
    }

    /// The tests' motion: the moved joint swings 0.2·sin(πt) rad about neutral, the others
    /// stand at neutral.
    pub fn setpoint(&self, t_s: f64) -> Reference<N> {
        let w = std::f64::consts::PI;
        let j = self.moved;
        let mut r = Reference::at_rest(self.neutral);
        r.q_rad[j] += 0.2 * (w * t_s).sin();
        r.qdot_rad_s[j] = 0.2 * w * (w * t_s).cos();
        r.qddot_rad_s2[j] = -0.2 * w * w * (w * t_s).sin();
        r
    }
}

/// Baxter's left arm, s1's effort at Rethink's 100 N·m as the config sets it; w0 moves.
pub fn baxter() -> Arm<7> {
    let spec = ArmSpec::baxter_left();
    let joints: Vec<&str> = spec.joints.iter().map(String::as_str).collect();
    let mut m = model("baxter/baxter.urdf", &joints, &spec.end_frame);
    m.set_effort_limit("left_s1", 100.0).unwrap();
    Arm::new("baxter", &m, [0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0], 4)
}

/// The UR5 at its tool-down pose; wrist 1 moves.
pub fn ur5() -> Arm<6> {
    let joints = [
        "shoulder_pan_joint",
        "shoulder_lift_joint",
        "elbow_joint",
        "wrist_1_joint",
        "wrist_2_joint",
        "wrist_3_joint",
    ];
    let m = model("ur5/ur5.urdf", &joints, "tool0");
    Arm::new("ur5", &m, [0.0, -1.571, 1.571, -1.571, -1.571, 0.0], 3)
}

/// A continuous base yaw, then shoulder and elbow pitch; the base yaw moves.
const THREE_JOINT_URDF: &str = r#"<robot name="three_joint">
  <link name="base"/>
  <link name="turret">
    <inertial><origin xyz="0 0 0.05"/><mass value="2.0"/>
      <inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="upper">
    <inertial><origin xyz="0 0 0.2"/><mass value="3.0"/>
      <inertia ixx="0.04" iyy="0.04" izz="0.003" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="fore">
    <inertial><origin xyz="0 0 0.15"/><mass value="1.5"/>
      <inertia ixx="0.012" iyy="0.012" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <link name="tip"/>
  <joint name="yaw" type="continuous">
    <parent link="base"/><child link="turret"/><axis xyz="0 0 1"/>
    <limit effort="30.0" velocity="2.0"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="turret"/><child link="upper"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/>
    <limit lower="-2.0" upper="2.0" effort="40.0" velocity="2.0"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/><origin xyz="0 0 0.4"/><axis xyz="0 1 0"/>
    <limit lower="-2.5" upper="2.5" effort="15.0" velocity="3.0"/>
  </joint>
  <joint name="tip_fixed" type="fixed">
    <parent link="fore"/><child link="tip"/><origin xyz="0 0 0.3"/>
  </joint>
</robot>"#;

pub fn three_joint() -> Arm<3> {
    let m = ArmModel::from_urdf_str(
        THREE_JOINT_URDF,
        &spec(&["yaw", "shoulder", "elbow"], "tip"),
        "three_joint",
    )
    .unwrap();
    Arm::new("three_joint", &m, [0.0, 0.4, 0.8], 0)
}

/// Decoupled joints with the arm's effective inertias and viscous damping, integrated finely
/// enough at 1 kHz: a stand-in plant so these tests need no dynamics of their own.
pub struct ToyPlant<const N: usize> {
    pub q: JointVector<N>,
    pub v: JointVector<N>,
    pub inertia: [f64; N],
}

impl<const N: usize> ToyPlant<N> {
    pub fn sample(&self) -> PlantSample<N> {
        PlantSample {
            q_rad: self.q,
            qdot_rad_s: self.v,
        }
    }

    pub fn step(&mut self, tau: &JointVector<N>, brake: bool) {
        let dt = PERIOD_NS as f64 * 1e-9;
        if brake {
            self.v = JointVector::zeros();
            return;
        }
        for _ in 0..10 {
            for i in 0..N {
                let a = (tau[i] - 0.5 * self.v[i]) / self.inertia[i];
                self.v[i] += a * dt / 10.0;
                self.q[i] += self.v[i] * dt / 10.0;
            }
        }
    }
}
