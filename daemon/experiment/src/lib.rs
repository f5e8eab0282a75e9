//! The paper's controller experiment (section IV-C, Fig. 11) in one process on a simulated
//! clock, for any serial arm of `N` joints: the setpoint generators (their motion placed
//! inside the joint limits of the arm model), the plant simulation with its unknown dynamics
//! (`lfd-sim`) and the one loop core of lfdd (`lfd-loop`: safety, hold, setpoint buffer,
//! CMAC-BLF), lockstep at the control period and much faster than real time.
//!
//! [`run_tracking`] runs one [`TrackingConfig`] and returns a [`TrackingReport`]: per-joint
//! max |e1| over the last 10 s and RMS error, when Ŵ's column norms converged, constraint
//! violations, faults, the core's counters, and decimated time series for plots.

mod closed_loop;
mod setpoint;

pub use closed_loop::{
    CONVERGENCE_BAND, ExperimentError, JointReport, TimeSeries, TrackingConfig, TrackingReport,
    converged_time_s, run_tracking,
};
pub use setpoint::{
    ALL_JOINTS_AMPLITUDE_RAD, ALL_JOINTS_PERIOD_S, ALL_JOINTS_PHASE_RAD, ALL_JOINTS_RANGE_FRACTION,
    ALL_JOINTS_VELOCITY_FRACTION, Experiment, Joints, LIMIT_MARGIN_RAD, PAPER_JOINTS, Setpoint,
    SetpointGenerator, Sinusoid, Trajectory, TrajectoryError,
};
