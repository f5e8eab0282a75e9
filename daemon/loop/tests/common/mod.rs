//! Loop cores for the test arms, built from their URDFs through the controller's design, and a
//! toy plant for driving them: Baxter's left arm (7 joints), the UR5 (6) and a synthetic
//! 3-joint arm whose base yaw is continuous (no position limits).
#![allow(dead_code)] // each test binary uses a part

use lfd_control::{ControllerParams, effective_inertia};
use lfd_loop::core::{CoreParams, LoopCore, PlantSample};
use lfd_loop::safety::SafetyLimits;
use lfd_loop::setpoints::SetpointLimits;
use lfd_loop::{JointVector, Reference};
use lfd_model::ArmModel;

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

/// Baxter's left arm from its preset (s1's effort at Rethink's 100 N·m, as the configuration
/// sets it), at its neutral pose; w0 moves.
pub fn baxter() -> Arm<7> {
    let preset = lfd_testkit::preset("baxter-left");
    Arm::new("baxter", &preset.configured_model(), preset.neutral(), 4)
}

/// The UR5 from its preset, at its neutral pose (tool0 down); wrist 1 moves.
pub fn ur5() -> Arm<6> {
    let preset = lfd_testkit::preset("ur5");
    Arm::new("ur5", &preset.configured_model(), preset.neutral(), 3)
}

/// lfd-testkit's yaw-pitch-pitch arm (a continuous base yaw, then shoulder and elbow pitch);
/// the base yaw moves.
pub fn three_joint() -> Arm<3> {
    let m = ArmModel::from_urdf_str(
        lfd_testkit::urdf::YAW_PITCH_PITCH,
        &lfd_testkit::urdf::yaw_pitch_pitch_spec(),
        "yaw_pitch_pitch.urdf",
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
