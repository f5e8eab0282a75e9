//! A loop core on Baxter's default parameters and a toy plant for driving it.

use lfd_control::{BAXTER_LEFT_LIMITS, ControllerParams};
use lfd_loop::core::{CoreParams, LoopCore, PlantSample};
use lfd_loop::safety::SafetyLimits;
use lfd_loop::setpoints::SetpointLimits;
use lfd_loop::{JointVector, N};

pub const PERIOD_NS: u64 = 1_000_000;

pub fn params() -> CoreParams {
    let controller = ControllerParams::baxter_left();
    CoreParams {
        period_ns: PERIOD_NS,
        controller,
        safety: SafetyLimits {
            plant_timeout_ticks: 10,
            setpoint_timeout_ticks: 20,
            overrun_fault_streak: 20,
            auto_reset: false,
        },
        setpoint_limits: SetpointLimits {
            lower_rad: JointVector::from_fn(|i, _| BAXTER_LEFT_LIMITS[i].lower_rad),
            upper_rad: JointVector::from_fn(|i, _| BAXTER_LEFT_LIMITS[i].upper_rad),
            max_jump_rad: JointVector::from_fn(|i, _| controller.k_b_rad[i]),
        },
        setpoint_buffer: 64,
        hold_decel_rad_s2: 4.0,
    }
}

pub fn core() -> LoopCore {
    LoopCore::new(params()).expect("default parameters are valid")
}

/// Decoupled joints with Baxter-like inertias and viscous damping, integrated exactly enough
/// at 1 kHz: a stand-in plant so these tests need no dynamics library.
pub struct ToyPlant {
    pub q: JointVector,
    pub v: JointVector,
    pub inertia: [f64; N],
}

impl ToyPlant {
    pub fn new(q: JointVector) -> Self {
        ToyPlant {
            q,
            v: JointVector::zeros(),
            inertia: lfd_control::BAXTER_LEFT_NOMINAL_INERTIA_KGM2,
        }
    }

    pub fn sample(&self) -> PlantSample {
        PlantSample {
            q_rad: self.q,
            qdot_rad_s: self.v,
        }
    }

    pub fn step(&mut self, tau: &JointVector, brake: bool) {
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

pub fn neutral() -> JointVector {
    JointVector::from_column_slice(&[0.0, -0.55, 0.0, 0.75, 0.0, 1.26, 0.0])
}
