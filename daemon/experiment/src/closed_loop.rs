//! The closed loop on a simulated clock: setpoint → [`BarrierLyapunov`] tick → [`Plant`] step,
//! lockstep at the control period, as fast as the CPU allows; metrics and decimated series.

use std::fmt;

use lfd_control::{BarrierLyapunov, ControllerParams, Fault, ParamError};
use lfd_model::BaxterArm;
use lfd_sim::{Plant, PlantParams, SimError, StepError};

use crate::setpoint::{Experiment, NEUTRAL_POSE_RAD, SetpointGenerator};

/// Everything a tracking run needs. [`TrackingConfig::new`] gives the defaults.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackingConfig {
    /// The trajectory.
    pub experiment: Experiment,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// Control period, s (1 kHz).
    pub period_s: f64,
    /// Ramp from the initial pose onto the trajectory, s.
    pub ramp_s: f64,
    /// Plant: its unknown dynamics (payload, friction, mass errors, disturbance) are on by default.
    pub plant: PlantParams,
    /// Controller gains; `controller.learning` switches eq. 44 on or off.
    pub controller: ControllerParams<7>,
    /// Record one sample of the time series every this many ticks.
    pub record_every_ticks: usize,
    /// Window at the end of the run over which the max error is taken, s.
    pub final_window_s: f64,
}

impl TrackingConfig {
    /// The defaults: 40 s at 1 kHz, 2 s ramp, [`PlantParams::default`] (all unknown dynamics
    /// on), [`ControllerParams::baxter_left`] with `learning`, samples every 10 ms, last 10 s.
    pub fn new(experiment: Experiment, learning: bool) -> Self {
        let mut controller = ControllerParams::baxter_left();
        controller.learning = learning;
        let plant = PlantParams {
            initial_q_rad: NEUTRAL_POSE_RAD,
            ..PlantParams::default()
        };
        Self {
            experiment,
            duration_s: 40.0,
            period_s: 1e-3,
            ramp_s: 2.0,
            plant,
            controller,
            record_every_ticks: 10,
            final_window_s: 10.0,
        }
    }
}

/// Why a run could not be done.
#[derive(Debug, Clone, PartialEq)]
pub enum ExperimentError {
    /// A run setting out of range.
    Config {
        /// The field of [`TrackingConfig`].
        field: &'static str,
        /// Its value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// The controller parameters are invalid.
    Controller(ParamError),
    /// The plant could not be built.
    Plant(SimError),
    /// The plant refused a step.
    Step {
        /// Simulated time of the refused step, s.
        t_s: f64,
        /// The plant's reason.
        error: StepError,
    },
}

impl fmt::Display for ExperimentError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ExperimentError::Config {
                field,
                value,
                allowed,
            } => write!(
                f,
                "tracking.{field} = {value} is out of range: allowed {allowed}"
            ),
            ExperimentError::Controller(e) => write!(f, "{e}"),
            ExperimentError::Plant(e) => write!(f, "plant: {e}"),
            ExperimentError::Step { t_s, error } => write!(f, "plant step at t = {t_s} s: {error}"),
        }
    }
}

impl std::error::Error for ExperimentError {}

/// Tracking figures of one joint.
#[derive(Debug, Clone, PartialEq)]
pub struct JointReport {
    /// URDF joint name, e.g. `left_w0`.
    pub name: String,
    /// max |e1| over the final window (last 10 s by default), rad.
    pub max_abs_error_rad_last_10s: f64,
    /// RMS of e1 over the whole run (ramp included), rad.
    pub rms_error_rad: f64,
    /// RMS of e1 over the final window, rad.
    pub rms_error_rad_last_10s: f64,
    /// max |e1| over the whole run, rad.
    pub max_abs_error_rad: f64,
}

/// Decimated time series for plots (Fig. 11): one entry per recorded tick.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TimeSeries {
    /// Simulated time, s.
    pub t_s: Vec<f64>,
    /// Actual positions q, rad.
    pub q_rad: Vec<[f64; 7]>,
    /// Desired positions q_d, rad.
    pub q_d_rad: Vec<[f64; 7]>,
    /// Tracking errors e1 = q - q_d, rad.
    pub e1_rad: Vec<[f64; 7]>,
    /// CMAC compensation Ŵᵀ B, N·m (Fig. 11e).
    pub compensation_nm: Vec<[f64; 7]>,
    /// Commanded (saturated) torque, N·m.
    pub tau_nm: Vec<[f64; 7]>,
    /// Norm of each column of Ŵ (Fig. 11f).
    pub weight_column_norms: Vec<[f64; 7]>,
}

/// The result of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingReport {
    /// The experiment run.
    pub experiment: Experiment,
    /// Whether eq. 44 was on.
    pub learning: bool,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// Per-joint figures, s0 … w2.
    pub joints: Vec<JointReport>,
    /// Time after which every column norm of Ŵ stays within 5 % of its final value, s;
    /// `None` without learning.
    pub weights_converged_s: Option<f64>,
    /// The same per column of Ŵ (joint), s; `None` without learning.
    pub column_converged_s: Option<[f64; 7]>,
    /// Ticks at which some |e1_i| ≥ k_b,i (the BLF constraint broken).
    pub constraint_violations: u64,
    /// Ticks at which the controller reported a fault.
    pub faults: u64,
    /// The first fault and its time, s.
    pub first_fault: Option<(f64, Fault)>,
    /// Ticks at which some joint's torque was saturated.
    pub saturated_ticks: u64,
    /// Decimated series.
    pub series: TimeSeries,
}

/// Relative band of [`TrackingReport::weights_converged_s`].
pub const CONVERGENCE_BAND: f64 = 0.05;

/// Runs `config` on the plant built from the nominal `model`.
pub fn run_tracking(
    model: &BaxterArm,
    config: &TrackingConfig,
) -> Result<TrackingReport, ExperimentError> {
    let bad = |field, value, allowed| {
        Err(ExperimentError::Config {
            field,
            value,
            allowed,
        })
    };
    if !(config.period_s.is_finite() && config.period_s > 0.0 && config.period_s <= 0.01) {
        return bad("period_s", config.period_s, "(0, 0.01]");
    }
    if !(config.duration_s.is_finite() && config.duration_s >= config.period_s) {
        return bad("duration_s", config.duration_s, "finite and >= period_s");
    }
    if !(config.ramp_s.is_finite() && config.ramp_s >= 0.0) {
        return bad("ramp_s", config.ramp_s, "finite and >= 0");
    }
    if !(config.final_window_s.is_finite() && config.final_window_s > 0.0) {
        return bad("final_window_s", config.final_window_s, "finite and > 0");
    }
    if config.record_every_ticks == 0 {
        return bad("record_every_ticks", 0.0, ">= 1");
    }
    let mut controller =
        BarrierLyapunov::new(config.controller).map_err(ExperimentError::Controller)?;
    let mut plant = Plant::new(model, &config.plant).map_err(ExperimentError::Plant)?;
    let setpoints = SetpointGenerator::new(config.experiment, *plant.q(), config.ramp_s);
    let k_b = config.controller.k_b_rad;

    let ticks = (config.duration_s / config.period_s).round() as usize;
    let window_start =
        ticks.saturating_sub((config.final_window_s / config.period_s).round() as usize);
    let samples = ticks / config.record_every_ticks + 1;
    let mut series = TimeSeries {
        t_s: Vec::with_capacity(samples),
        q_rad: Vec::with_capacity(samples),
        q_d_rad: Vec::with_capacity(samples),
        e1_rad: Vec::with_capacity(samples),
        compensation_nm: Vec::with_capacity(samples),
        tau_nm: Vec::with_capacity(samples),
        weight_column_norms: Vec::with_capacity(samples),
    };
    let mut sq_sum = [0.0f64; 7];
    let mut sq_window = [0.0f64; 7];
    let mut max_all = [0.0f64; 7];
    let mut max_window = [0.0f64; 7];
    let (mut violations, mut faults, mut saturated_ticks) = (0u64, 0u64, 0u64);
    let mut first_fault = None;

    for k in 0..ticks {
        let t = k as f64 * config.period_s;
        let sp = setpoints.sample(t);
        let (q, qdot) = (*plant.q(), *plant.qdot());
        let out = controller.tick(
            &q,
            &qdot,
            &sp.q_rad,
            &sp.qdot_rad_s,
            &sp.qddot_rad_s2,
            config.period_s,
        );
        for j in 0..7 {
            let e = out.e1_rad[j].abs();
            sq_sum[j] += e * e;
            max_all[j] = max_all[j].max(e);
            if k >= window_start {
                sq_window[j] += e * e;
                max_window[j] = max_window[j].max(e);
            }
        }
        if (0..7).any(|j| out.e1_rad[j].abs() >= k_b[j]) {
            violations += 1;
        }
        if let Some(f) = out.fault {
            faults += 1;
            first_fault.get_or_insert((t, f));
        }
        if out.saturated.iter().any(|&s| s) {
            saturated_ticks += 1;
        }
        if k % config.record_every_ticks == 0 {
            series.t_s.push(t);
            series.q_rad.push(q.into());
            series.q_d_rad.push(sp.q_rad.into());
            series.e1_rad.push(out.e1_rad.into());
            series.compensation_nm.push(out.compensation_nm.into());
            series.tau_nm.push(out.tau_nm.into());
            series
                .weight_column_norms
                .push(controller.cmac().column_norms_tracked().into());
        }
        plant
            .step(&out.tau_nm, config.period_s)
            .map_err(|error| ExperimentError::Step { t_s: t, error })?;
    }

    let n_window = (ticks - window_start).max(1) as f64;
    let joints = (0..7)
        .map(|j| JointReport {
            name: model.joints()[j].name.clone(),
            max_abs_error_rad_last_10s: max_window[j],
            rms_error_rad: (sq_sum[j] / ticks.max(1) as f64).sqrt(),
            rms_error_rad_last_10s: (sq_window[j] / n_window).sqrt(),
            max_abs_error_rad: max_all[j],
        })
        .collect();
    let learning = config.controller.learning;
    let norms = &series.weight_column_norms;
    let weights_converged_s =
        learning.then(|| converged_time_s(&series.t_s, norms, 0..7, CONVERGENCE_BAND));
    let column_converged_s = learning.then(|| {
        std::array::from_fn(|j| converged_time_s(&series.t_s, norms, j..j + 1, CONVERGENCE_BAND))
    });
    Ok(TrackingReport {
        experiment: config.experiment,
        learning: config.controller.learning,
        duration_s: ticks as f64 * config.period_s,
        joints,
        weights_converged_s,
        column_converged_s,
        constraint_violations: violations,
        faults,
        first_fault,
        saturated_ticks,
        series,
    })
}

/// The time after which the `columns` of `norms` all stay within `band` (relative) of their
/// final values: the sample time following the last sample outside the band (the first
/// sample's time if none ever was).
pub fn converged_time_s(
    t_s: &[f64],
    norms: &[[f64; 7]],
    columns: std::ops::Range<usize>,
    band: f64,
) -> f64 {
    let Some(last) = norms.last() else {
        return 0.0;
    };
    let outside = |n: &[f64; 7]| {
        columns
            .clone()
            .any(|j| (n[j] - last[j]).abs() > band * last[j].abs())
    };
    match norms.iter().rposition(outside) {
        None => t_s.first().copied().unwrap_or(0.0),
        Some(i) => t_s.get(i + 1).copied().unwrap_or(t_s[i]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn converged_time_finds_the_last_excursion() {
        let t: Vec<f64> = (0..10).map(|k| k as f64).collect();
        let mut n = vec![[1.0; 7]; 10];
        assert_eq!(converged_time_s(&t, &n, 0..7, 0.05), 0.0);
        n[3][2] = 0.5; // outside at t = 3
        n[6][6] = 1.04; // inside the band
        assert_eq!(converged_time_s(&t, &n, 0..7, 0.05), 4.0);
        n[8][0] = 1.2;
        assert_eq!(converged_time_s(&t, &n, 0..7, 0.05), 9.0);
        assert_eq!(converged_time_s(&t, &n, 1..7, 0.05), 4.0);
        assert_eq!(converged_time_s(&t, &n, 3..4, 0.05), 0.0);
        assert_eq!(converged_time_s(&[], &[], 0..7, 0.05), 0.0);
    }
}
