//! The paper's experiments driven through the one loop core on a simulated clock, by lfdd's
//! own tick driver ([`TickDriver`]) over in-process ports: each tick the [`Plant`]'s state and
//! the setpoints the experiment's generator offers `lead_ticks` ahead (as lfd-client streams
//! them) go through [`LoopCore::apply`], and the core's torque — or its brake — goes back into
//! the plant. Safety, hold, the setpoint buffer and every fault path run exactly as in lfdd;
//! only the ports differ. As fast as the CPU allows.

use std::fmt;

use lfd_control::{Fault, ParamError};
use lfd_loop::safety::Transition;
use lfd_loop::{
    CoreCounters, CoreParams, DaemonState, Door, FaultReason, Flow, LoopCore, LoopInput,
    PlantSample, Reference, Requests, TickDriver, TickLog, TickOutput, TickPorts, TickReport,
};
use lfd_model::ArmModel;
use lfd_sim::{Plant, PlantParams, SimError, StepError};

use crate::setpoint::{Experiment, SetpointGenerator, TrajectoryError};

/// Everything a tracking run of an `N`-joint arm needs. [`TrackingConfig::new`] gives the
/// defaults.
#[derive(Debug, Clone, Copy)]
pub struct TrackingConfig<const N: usize> {
    /// The trajectory.
    pub experiment: Experiment,
    /// The pose the trajectory is built around (joints that do not move hold it), rad.
    pub neutral_rad: [f64; N],
    /// Simulated duration of the trajectory (from its first setpoint), s.
    pub duration_s: f64,
    /// Ramp from the initial pose onto the trajectory, s.
    pub ramp_s: f64,
    /// Plant: its unknown dynamics (payload, friction, mass errors, disturbance).
    pub plant: PlantParams<N>,
    /// The loop core: period, controller (`core.controller.learning` switches eq. 44 on or
    /// off), safety thresholds, setpoint rules.
    pub core: CoreParams<N>,
    /// Setpoints are offered this many ticks before they are due (lfd-client's lead).
    pub lead_ticks: u64,
    /// Record one sample of the time series every this many ticks.
    pub record_every_ticks: usize,
    /// Window at the end of the run over which the max error is taken, s.
    pub final_window_s: f64,
}

impl<const N: usize> TrackingConfig<N> {
    /// The defaults around `core` and `plant` (e.g. `lfd_config::Config::plant_params`, with
    /// the unknown dynamics on): 40 s, 2 s ramp, the trajectory around the plant's initial
    /// pose (the neutral pose there), setpoints 5 ticks ahead, samples every 10 ticks, max
    /// error over the last 10 s.
    pub fn new(experiment: Experiment, core: CoreParams<N>, plant: PlantParams<N>) -> Self {
        Self {
            experiment,
            neutral_rad: plant.initial_q_rad,
            duration_s: 40.0,
            ramp_s: 2.0,
            plant,
            core,
            lead_ticks: 5,
            record_every_ticks: 10,
            final_window_s: 10.0,
        }
    }

    /// The control period, s.
    pub fn period_s(&self) -> f64 {
        self.core.period_ns as f64 * 1e-9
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
    /// The experiment has no trajectory on this arm.
    Trajectory(TrajectoryError),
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
            ExperimentError::Trajectory(e) => write!(f, "{e}"),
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
pub struct TimeSeries<const N: usize> {
    /// Simulated time, s.
    pub t_s: Vec<f64>,
    /// Actual positions q, rad.
    pub q_rad: Vec<[f64; N]>,
    /// Desired positions q_d, rad.
    pub q_d_rad: Vec<[f64; N]>,
    /// Tracking errors e1 = q - q_d, rad.
    pub e1_rad: Vec<[f64; N]>,
    /// CMAC compensation Ŵᵀ B, N·m (Fig. 11e).
    pub compensation_nm: Vec<[f64; N]>,
    /// Commanded (saturated) torque, N·m.
    pub tau_nm: Vec<[f64; N]>,
    /// Norm of each column of Ŵ (Fig. 11f).
    pub weight_column_norms: Vec<[f64; N]>,
}

/// The result of one run.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingReport<const N: usize> {
    /// The experiment run.
    pub experiment: Experiment,
    /// Whether eq. 44 was on.
    pub learning: bool,
    /// Simulated duration of the trajectory, s.
    pub duration_s: f64,
    /// Per-joint figures, in chain order.
    pub joints: Vec<JointReport>,
    /// Time after which every column norm of Ŵ stays within 5 % of its final value, s;
    /// `None` without learning.
    pub weights_converged_s: Option<f64>,
    /// The same per column of Ŵ (joint), s; `None` without learning.
    pub column_converged_s: Option<[f64; N]>,
    /// Ticks at which some |e1_i| ≥ k_b,i (the BLF constraint broken).
    pub constraint_violations: u64,
    /// Ticks at which the controller reported a fault.
    pub faults: u64,
    /// The first controller fault and its time, s.
    pub first_fault: Option<(f64, Fault)>,
    /// Ticks at which some joint's torque was saturated.
    pub saturated_ticks: u64,
    /// Times the core entered SafeStop (a controller fault, a non-finite plant state, …).
    pub safe_stops: u64,
    /// The first SafeStop's reason and time, s.
    pub first_safe_stop: Option<(f64, FaultReason)>,
    /// The loop core's own counters (setpoints accepted and rejected, underruns, hold entries).
    pub core: CoreCounters,
    /// State of the core at the end of the run.
    pub final_state: DaemonState,
    /// Decimated series.
    pub series: TimeSeries<N>,
}

impl<const N: usize> TrackingReport<N> {
    /// The largest [`JointReport::max_abs_error_rad_last_10s`] and its joint.
    pub fn worst_joint(&self) -> Option<&JointReport> {
        self.joints.iter().max_by(|a, b| {
            a.max_abs_error_rad_last_10s
                .total_cmp(&b.max_abs_error_rad_last_10s)
        })
    }
}

/// Relative band of [`TrackingReport::weights_converged_s`].
pub const CONVERGENCE_BAND: f64 = 0.05;

fn check<const N: usize>(config: &TrackingConfig<N>) -> Result<(), ExperimentError> {
    let bad = |field, value, allowed| {
        Err(ExperimentError::Config {
            field,
            value,
            allowed,
        })
    };
    let period_s = config.period_s();
    if !(period_s > 0.0 && period_s <= 0.01) {
        return bad("core.period_ns", config.core.period_ns as f64, "(0, 1e7]");
    }
    if !(config.duration_s.is_finite() && config.duration_s >= period_s) {
        return bad("duration_s", config.duration_s, "finite and >= the period");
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
    let buffer = config.core.setpoint_buffer as u64;
    if config.lead_ticks >= buffer {
        return bad(
            "lead_ticks",
            config.lead_ticks as f64,
            "below core.setpoint_buffer",
        );
    }
    Ok(())
}

/// Per-joint error sums over the run and over its final window.
struct ErrorStats<const N: usize> {
    sq_sum: [f64; N],
    sq_window: [f64; N],
    max_all: [f64; N],
    max_window: [f64; N],
}

impl<const N: usize> ErrorStats<N> {
    fn new() -> Self {
        Self {
            sq_sum: [0.0; N],
            sq_window: [0.0; N],
            max_all: [0.0; N],
            max_window: [0.0; N],
        }
    }

    fn add(&mut self, e1: &[f64; N], in_window: bool) {
        for j in 0..N {
            let e = e1[j].abs();
            self.sq_sum[j] += e * e;
            self.max_all[j] = self.max_all[j].max(e);
            if in_window {
                self.sq_window[j] += e * e;
                self.max_window[j] = self.max_window[j].max(e);
            }
        }
    }

    fn joint_reports(
        &self,
        model: &ArmModel<N>,
        ticks: u64,
        window_ticks: u64,
    ) -> Vec<JointReport> {
        let (n_all, n_window) = (ticks.max(1) as f64, window_ticks.max(1) as f64);
        (0..N)
            .map(|j| JointReport {
                name: model.joints()[j].name.clone(),
                max_abs_error_rad_last_10s: self.max_window[j],
                rms_error_rad: (self.sq_sum[j] / n_all).sqrt(),
                rms_error_rad_last_10s: (self.sq_window[j] / n_window).sqrt(),
                max_abs_error_rad: self.max_all[j],
            })
            .collect()
    }
}

/// What a run accumulates tick by tick besides the errors.
struct Tally<const N: usize> {
    errors: ErrorStats<N>,
    series: TimeSeries<N>,
    violations: u64,
    faults: u64,
    saturated_ticks: u64,
    first_fault: Option<(f64, Fault)>,
    first_safe_stop: Option<(f64, FaultReason)>,
}

impl<const N: usize> Tally<N> {
    fn new(samples: usize) -> Self {
        Self {
            errors: ErrorStats::new(),
            series: TimeSeries::with_capacity(samples),
            violations: 0,
            faults: 0,
            saturated_ticks: 0,
            first_fault: None,
            first_safe_stop: None,
        }
    }

    /// One trajectory tick at `t_s`: errors (into the final window if `in_window`), the BLF
    /// bound, faults and saturation.
    fn add(
        &mut self,
        t_s: f64,
        sample: &PlantSample<N>,
        out: &TickOutput<N>,
        k_b_rad: &[f64; N],
        in_window: bool,
    ) -> [f64; N] {
        let e1: [f64; N] = match out.control {
            Some(c) => c.e1_rad.into(),
            None => (sample.q_rad - out.reference.q_rad).into(),
        };
        self.errors.add(&e1, in_window);
        if (0..N).any(|j| e1[j].abs() >= k_b_rad[j]) {
            self.violations += 1;
        }
        if let Some(f) = out.control.and_then(|c| c.fault) {
            self.faults += 1;
            self.first_fault.get_or_insert((t_s, f));
        }
        if out.control.is_some_and(|c| c.saturated.iter().any(|&s| s)) {
            self.saturated_ticks += 1;
        }
        e1
    }
}

/// The trajectory's first setpoint is due at tick 2 (tick 1 shows the core the plant, which
/// it starts holding, braked); setpoint i is due at tick 2 + i.
const FIRST_DUE: u64 = 2;

/// The experiment's side of the tick driver: the simulated plant, the setpoint generator
/// streaming `lead_ticks` ahead as lfd-client does, and the tally, on a simulated clock (a
/// tick starts at its deadline and takes no time).
struct SimPorts<'a, const N: usize> {
    config: &'a TrackingConfig<N>,
    plant: Plant<N>,
    setpoints: SetpointGenerator<N>,
    tally: Tally<N>,
    /// This tick's plant state (before the step).
    sample: PlantSample<N>,
    now_ns: u64,
    tick: u64,
    next_offer: u64,
    last_due: u64,
    window_start: u64,
    step_error: Option<ExperimentError>,
}

impl<const N: usize> SimPorts<'_, N> {
    /// Simulated time of driver tick `tick` (the first at 0), s.
    fn time_s(&self, tick: u64) -> f64 {
        (tick - 1) as f64 * self.config.period_s()
    }
}

impl<const N: usize> TickPorts<N, LoopCore<N>> for SimPorts<'_, N> {
    fn now_ns(&self) -> u64 {
        self.now_ns
    }

    fn wait(&mut self, deadline_ns: u64, _warm: &dyn Fn()) -> u64 {
        self.now_ns = deadline_ns;
        deadline_ns
    }

    fn read_requests(&mut self, tick: u64, _door: &mut Door<'_, N, LoopCore<N>>) -> Requests {
        self.tick = tick;
        Requests::Run
    }

    fn read_plant(&mut self) -> Option<PlantSample<N>> {
        self.sample = PlantSample {
            q_rad: *self.plant.q(),
            qdot_rad_s: *self.plant.qdot(),
        };
        Some(self.sample)
    }

    /// Setpoints are offered once the core has seen the plant, as a client streams them once
    /// the daemon holds; the last one marks the end of the motion.
    fn read_setpoints(&mut self, tick: u64, door: &mut Door<'_, N, LoopCore<N>>) {
        if tick < FIRST_DUE {
            return;
        }
        let period_s = self.config.period_s();
        while self.next_offer <= (tick + self.config.lead_ticks).min(self.last_due) {
            let sp = self
                .setpoints
                .sample((self.next_offer - FIRST_DUE) as f64 * period_s);
            let input = LoopInput::Setpoint {
                due_tick: self.next_offer,
                reference: Reference {
                    q_rad: sp.q_rad,
                    qdot_rad_s: sp.qdot_rad_s,
                    qddot_rad_s2: sp.qddot_rad_s2,
                },
                last_of_motion: self.next_offer == self.last_due,
                now_tick: tick,
            };
            // A rejection is counted by the core and reported; the run goes on.
            door.apply(input);
            self.next_offer += 1;
        }
    }

    /// The command (torque or brake) steps the plant by one period.
    fn publish(&mut self, out: &TickOutput<N>) -> Option<u64> {
        self.plant.set_brake(out.brake);
        if let Err(error) = self.plant.step(&out.tau_nm, self.config.period_s()) {
            let t_s = self.time_s(self.tick);
            self.step_error = Some(ExperimentError::Step { t_s, error });
        }
        out.publish.then_some(self.now_ns)
    }

    /// In process the plant has answered by the time `publish` returns.
    fn await_answer(&mut self, _sent_at_ns: u64, _published_ns: u64) -> Option<u64> {
        Some(0)
    }

    fn bookkeeping(
        &mut self,
        r: &TickReport<'_, N>,
        core: &LoopCore<N>,
        _log: &mut TickLog<N>,
    ) -> Flow {
        let out = r.output;
        if let Transition::SafeStop(reason) = out.transition {
            let t_s = self.time_s(r.tick);
            self.tally.first_safe_stop.get_or_insert((t_s, reason));
        }
        if r.tick >= FIRST_DUE {
            let i = r.tick - FIRST_DUE;
            let t = i as f64 * self.config.period_s();
            let k_b = self.config.core.controller.k_b_rad;
            let e1 = self
                .tally
                .add(t, &self.sample, out, &k_b, i >= self.window_start);
            if i.is_multiple_of(self.config.record_every_ticks as u64) {
                self.tally.series.push(t, &self.sample, &e1, out, core);
            }
        }
        if self.step_error.is_some() || r.tick == self.last_due {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }

    /// A simulated tick takes no time: nothing is ever skipped.
    fn next_deadline(&mut self, _deadline_ns: u64, _skipped_periods: u64) -> Flow {
        Flow::Continue
    }
}

/// Runs `config` on the plant built from the nominal `model`, through a [`LoopCore`] driven by
/// the one tick driver ([`TickDriver`]) on a simulated clock.
///
/// Tick 1 shows the core the plant (it starts holding, braked); from tick 2 the trajectory's
/// setpoints are due, one per tick, each offered `lead_ticks` ahead, the last one marked as the
/// end of the motion. Metrics are taken over the trajectory's ticks.
pub fn run_tracking<const N: usize>(
    model: &ArmModel<N>,
    config: &TrackingConfig<N>,
) -> Result<TrackingReport<N>, ExperimentError> {
    check(config)?;
    let trajectory = config
        .experiment
        .trajectory(model, &config.neutral_rad)
        .map_err(ExperimentError::Trajectory)?;
    let period_s = config.period_s();
    let core = LoopCore::new(config.core).map_err(ExperimentError::Controller)?;
    let plant = Plant::new(model, &config.plant).map_err(ExperimentError::Plant)?;
    let setpoints = SetpointGenerator::new(trajectory, *plant.q(), config.ramp_s);
    let ticks = (config.duration_s / period_s).round() as u64;
    let window_start = ticks.saturating_sub((config.final_window_s / period_s).round() as u64);
    let sample = PlantSample {
        q_rad: *plant.q(),
        qdot_rad_s: *plant.qdot(),
    };
    let ports = SimPorts {
        config,
        plant,
        setpoints,
        tally: Tally::new(ticks as usize / config.record_every_ticks + 1),
        sample,
        now_ns: 0,
        tick: 0,
        next_offer: FIRST_DUE,
        last_due: FIRST_DUE + ticks - 1,
        window_start,
        step_error: None,
    };
    let mut driver = TickDriver::new(core, ports, TickLog::off(), config.core.period_ns, 0);
    driver.run();
    let (core, ports) = driver.into_parts();
    if let Some(e) = ports.step_error {
        return Err(e);
    }
    let joints = ports
        .tally
        .errors
        .joint_reports(model, ticks, ticks - window_start);
    Ok(report(
        config,
        &core,
        ports.tally,
        joints,
        ticks as f64 * period_s,
    ))
}

fn report<const N: usize>(
    config: &TrackingConfig<N>,
    core: &LoopCore<N>,
    tally: Tally<N>,
    joints: Vec<JointReport>,
    duration_s: f64,
) -> TrackingReport<N> {
    let learning = config.core.controller.learning;
    let series = tally.series;
    let norms = &series.weight_column_norms;
    let weights_converged_s =
        learning.then(|| converged_time_s(&series.t_s, norms, 0..N, CONVERGENCE_BAND));
    let column_converged_s = learning.then(|| {
        std::array::from_fn(|j| converged_time_s(&series.t_s, norms, j..j + 1, CONVERGENCE_BAND))
    });
    TrackingReport {
        experiment: config.experiment,
        learning,
        duration_s,
        joints,
        weights_converged_s,
        column_converged_s,
        constraint_violations: tally.violations,
        faults: tally.faults,
        first_fault: tally.first_fault,
        saturated_ticks: tally.saturated_ticks,
        safe_stops: core.safety().faults_total(),
        first_safe_stop: tally.first_safe_stop,
        core: *core.counters(),
        final_state: core.state(),
        series,
    }
}

impl<const N: usize> TimeSeries<N> {
    fn with_capacity(n: usize) -> Self {
        TimeSeries {
            t_s: Vec::with_capacity(n),
            q_rad: Vec::with_capacity(n),
            q_d_rad: Vec::with_capacity(n),
            e1_rad: Vec::with_capacity(n),
            compensation_nm: Vec::with_capacity(n),
            tau_nm: Vec::with_capacity(n),
            weight_column_norms: Vec::with_capacity(n),
        }
    }

    fn push(
        &mut self,
        t_s: f64,
        sample: &PlantSample<N>,
        e1: &[f64; N],
        out: &TickOutput<N>,
        core: &LoopCore<N>,
    ) {
        self.t_s.push(t_s);
        self.q_rad.push(sample.q_rad.into());
        self.q_d_rad.push(out.reference.q_rad.into());
        self.e1_rad.push(*e1);
        self.compensation_nm
            .push(out.control.map_or([0.0; N], |c| c.compensation_nm.into()));
        self.tau_nm.push(out.tau_nm.into());
        self.weight_column_norms
            .push(core.controller().cmac().column_norms_tracked().into());
    }
}

/// The time after which the `columns` of `norms` all stay within `band` (relative) of their
/// final values: the sample time following the last sample outside the band (the first
/// sample's time if none ever was).
pub fn converged_time_s<const N: usize>(
    t_s: &[f64],
    norms: &[[f64; N]],
    columns: std::ops::Range<usize>,
    band: f64,
) -> f64 {
    let Some(last) = norms.last() else {
        return 0.0;
    };
    let outside = |n: &[f64; N]| {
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
        assert_eq!(converged_time_s::<7>(&[], &[], 0..7, 0.05), 0.0);
    }
}
