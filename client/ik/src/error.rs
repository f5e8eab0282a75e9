//! Errors of the IK solver: bad parameters at construction, bad inputs and unreachable
//! targets at solve time. All are `Copy`, so a real-time caller can pass them on freely.

use std::fmt;

/// Why [`crate::IkSolver::solve`] stopped before reaching the tolerance.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StopReason {
    /// Every attempt (the seeded one and each restart) used its `max_iterations` or stalled.
    AttemptsExhausted,
    /// The wall-clock `time_budget_s` ran out.
    TimeBudget,
}

impl fmt::Display for StopReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            StopReason::AttemptsExhausted => f.write_str("all attempts exhausted"),
            StopReason::TimeBudget => f.write_str("time budget exhausted"),
        }
    }
}

/// A failed solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IkError {
    /// The target pose has a NaN or infinite component (or a rotation that is not a unit
    /// quaternion to 1e-6).
    NonFiniteTarget {
        /// `"translation"` or `"rotation"`.
        part: &'static str,
    },
    /// A seed joint value is NaN or infinite.
    NonFiniteSeed {
        /// Joint index in chain order.
        joint: usize,
        /// The offending value.
        value: f64,
    },
    /// No configuration within the joint limits reached the tolerance; the residual is that
    /// of the best configuration found.
    Unreachable {
        /// Residual end-frame position error of the best configuration, m.
        position_error_m: f64,
        /// Residual orientation error (rotation angle) of the best configuration, rad.
        orientation_error_rad: f64,
        /// Position tolerance that was asked for, m.
        tolerance_m: f64,
        /// Orientation tolerance that was asked for, rad (ignored in position-only mode).
        tolerance_rad: f64,
        /// Iterations spent over all attempts.
        iterations: usize,
        /// Random restarts used.
        restarts: usize,
        /// What ended the search.
        stopped_by: StopReason,
    },
}

impl fmt::Display for IkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            IkError::NonFiniteTarget { part } => {
                write!(f, "IK target {part} is not finite (or not a unit rotation)")
            }
            IkError::NonFiniteSeed { joint, value } => {
                write!(
                    f,
                    "IK seed joint {joint} is {value}, expected a finite angle"
                )
            }
            IkError::Unreachable {
                position_error_m,
                orientation_error_rad,
                tolerance_m,
                tolerance_rad,
                iterations,
                restarts,
                stopped_by,
            } => write!(
                f,
                "IK target unreachable within the joint limits: best residual {position_error_m:.3e} m \
                 (tolerance {tolerance_m:.1e} m), {orientation_error_rad:.3e} rad (tolerance \
                 {tolerance_rad:.1e} rad) after {iterations} iterations and {restarts} restarts ({stopped_by})"
            ),
        }
    }
}

impl std::error::Error for IkError {}

/// An [`crate::IkParams`] field outside its allowed range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkParamsError {
    /// Field name, e.g. `"tolerance_m"` or `"q_rest_rad[3]"`.
    pub field: &'static str,
    /// Joint index for per-joint fields.
    pub joint: Option<usize>,
    /// The rejected value.
    pub value: f64,
    /// The allowed range, in words.
    pub allowed: &'static str,
}

impl fmt::Display for IkParamsError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.joint {
            Some(j) => write!(
                f,
                "IK parameter {}[{j}] = {} is invalid: allowed {}",
                self.field, self.value, self.allowed
            ),
            None => write!(
                f,
                "IK parameter {} = {} is invalid: allowed {}",
                self.field, self.value, self.allowed
            ),
        }
    }
}

impl std::error::Error for IkParamsError {}
