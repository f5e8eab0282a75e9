//! The loop core's parameters from a configuration ([`CoreSection`] on `lfd_config::Config`):
//! the controller's section (lfd-control), the loop rate of `[timing]` and the safety
//! thresholds and setpoint rules of `[daemon]`, and the joint limits of the arm model. The
//! daemon, `lfdctl sim` and `lfdctl replay` all build their core from this.

use lfd_config::{Config, ConfigError};
use lfd_control::ControllerSection;
use lfd_model::ArmModel;
use nalgebra::SVector;

use crate::CoreParams;
use crate::daemon_config::DaemonSection;
use crate::safety::SafetyLimits;
use crate::setpoints::SetpointLimits;

/// The loop-core parameters of a configuration.
pub trait CoreSection {
    /// The loop core's parameters for `model`.
    fn core_params<const N: usize>(
        &self,
        model: &ArmModel<N>,
    ) -> Result<CoreParams<N>, ConfigError>;
}

impl CoreSection for Config {
    fn core_params<const N: usize>(
        &self,
        model: &ArmModel<N>,
    ) -> Result<CoreParams<N>, ConfigError> {
        let controller = self.controller_params(model)?;
        let joints = model.joints();
        let d = self.daemon()?;
        Ok(CoreParams {
            period_ns: self.timing.period_ns,
            controller,
            safety: SafetyLimits {
                // The thresholds are counted in the loop's own ticks (a host stall that freezes
                // the loop too is not a lost peer): the configured time at the configured rate.
                plant_timeout_ticks: d.plant_timeout_ns.div_ceil(self.timing.period_ns),
                setpoint_timeout_ticks: d.setpoint_timeout_ns.div_ceil(self.timing.period_ns),
                overrun_fault_streak: d.overrun_fault_streak,
                auto_reset: d.auto_reset,
            },
            setpoint_limits: SetpointLimits {
                lower_rad: SVector::from_fn(|i, _| joints[i].lower_rad),
                upper_rad: SVector::from_fn(|i, _| joints[i].upper_rad),
                max_jump_rad: SVector::from_fn(|i, _| controller.k_b_rad[i]),
            },
            setpoint_buffer: d.setpoint_buffer,
            hold_decel_rad_s2: d.hold_decel_rad_s2,
        })
    }
}
