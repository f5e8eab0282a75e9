//! One tick of the daemon without any IPC: plant sample and setpoints in, torque out.
//!
//! `LoopCore::tick`, reached only through [`LoopCore::apply`] (the mutators are private to
//! this crate), is the whole per-tick decision: choose the reference (client setpoint due this
//! tick, or the hold reference), run the CMAC-BLF controller (eq. 31, 38, 44), feed the safety
//! state machine, and produce the command. lfdd's loop thread, the simulated experiments,
//! `lfdctl replay` and the in-process tests drive this same code; nothing here allocates after
//! construction.

use crate::codes::{DaemonState, FaultReason, SetpointRejectReason};
use lfd_control::{BarrierLyapunov, ControllerOutput, ControllerParams, Fault, ParamError};

use crate::hold::HoldReference;
use crate::safety::{Safety, SafetyLimits, TickObservation, Transition};
use crate::setpoints::{SetpointBuffer, SetpointLimits};
use crate::{JointVector, Reference};

/// Parameters of the core for an `N`-joint arm, reduced from the configuration before arming.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoreParams<const N: usize> {
    /// Loop period.
    pub period_ns: u64,
    /// The controller's gains and limits.
    pub controller: ControllerParams<N>,
    /// Safety thresholds.
    pub safety: SafetyLimits,
    /// Setpoint validation.
    pub setpoint_limits: SetpointLimits<N>,
    /// Ticks of setpoints buffered ahead.
    pub setpoint_buffer: usize,
    /// Deceleration of the hold reference.
    pub hold_decel_rad_s2: f64,
}

/// The plant's state as the loop uses it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlantSample<const N: usize> {
    /// Joint positions.
    pub q_rad: JointVector<N>,
    /// Joint velocities.
    pub qdot_rad_s: JointVector<N>,
}

impl<const N: usize> PlantSample<N> {
    fn is_finite(&self) -> bool {
        self.q_rad
            .iter()
            .chain(self.qdot_rad_s.iter())
            .all(|v| v.is_finite())
    }
}

/// What one tick decided.
#[derive(Debug, Clone, Copy)]
pub struct TickOutput<const N: usize> {
    /// Whether to publish a command at all (not before the plant has been seen).
    pub publish: bool,
    /// Ask the plant to hold its brakes instead of applying torque (SafeStop).
    pub brake: bool,
    /// Torque to command, N·m (zero when braking).
    pub tau_nm: JointVector<N>,
    /// The reference tracked this tick.
    pub reference: Reference<N>,
    /// The controller's output, when it ran.
    pub control: Option<ControllerOutput<N>>,
    /// State after this tick.
    pub state: DaemonState,
    /// What changed.
    pub transition: Transition,
}

/// Counters kept by the core (read by the supervisor through the loop's snapshots).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct CoreCounters {
    /// Ticks run.
    pub ticks: u64,
    /// Setpoints accepted.
    pub setpoints_accepted: u64,
    /// Setpoints rejected, by [`SetpointRejectReason`] code.
    pub setpoints_rejected: [u64; 8],
    /// The last rejection's reason.
    pub last_reject: Option<SetpointRejectReason>,
    /// Ticks the plant did not answer in time.
    pub plant_late: u64,
    /// Ticks in Tracking with no setpoint due (underruns).
    pub setpoint_underruns: u64,
    /// Ticks whose torque was saturated on some joint.
    pub saturated_ticks: u64,
    /// Times the core entered Holding (from waiting, a motion's end, a lost stream, a reset).
    pub hold_entries: u64,
}

/// The daemon's per-tick logic for an `N`-joint arm.
#[derive(Debug)]
pub struct LoopCore<const N: usize> {
    params: CoreParams<N>,
    dt_s: f64,
    controller: BarrierLyapunov<N>,
    safety: Safety,
    setpoints: SetpointBuffer<N>,
    hold: HoldReference<N>,
    last_plant: Option<PlantSample<N>>,
    /// Consecutive ticks without a plant state.
    plant_silent_ticks: u64,
    /// Ticks since a setpoint was last taken.
    setpoint_silent_ticks: u64,
    counters: CoreCounters,
}

fn fault_reason(f: Fault) -> FaultReason {
    match f {
        Fault::NonFiniteInput => FaultReason::PlantStateNonFinite,
        Fault::ErrorBound { .. } => FaultReason::BlfBoundReached,
        Fault::SustainedSaturation { .. } => FaultReason::TorqueSaturated,
    }
}

impl<const N: usize> LoopCore<N> {
    /// Builds the core; validates the controller parameters.
    pub fn new(params: CoreParams<N>) -> Result<Self, ParamError> {
        let controller = BarrierLyapunov::new(params.controller)?;
        Ok(LoopCore {
            dt_s: params.period_ns as f64 * 1e-9,
            controller,
            safety: Safety::new(params.safety),
            setpoints: SetpointBuffer::new(params.setpoint_buffer, params.setpoint_limits),
            hold: HoldReference::at(JointVector::zeros(), params.hold_decel_rad_s2),
            last_plant: None,
            plant_silent_ticks: 0,
            setpoint_silent_ticks: 0,
            counters: CoreCounters::default(),
            params,
        })
    }

    /// The parameters the core was built from.
    pub fn params(&self) -> &CoreParams<N> {
        &self.params
    }

    /// The state machine's state.
    pub fn state(&self) -> DaemonState {
        self.safety.state()
    }

    /// The safety state machine (fault reason, hold reason, fault count).
    pub fn safety(&self) -> &Safety {
        &self.safety
    }

    /// The controller (weights for reports).
    pub fn controller(&self) -> &BarrierLyapunov<N> {
        &self.controller
    }

    /// Counters so far.
    pub fn counters(&self) -> &CoreCounters {
        &self.counters
    }

    /// Zeroes the timing counters the core keeps (`plant_late`, `setpoint_underruns`), for
    /// `lfdctl stats --reset`; the loop's own timing counters are reset with its histograms.
    pub(crate) fn reset_timing_counters(&mut self) {
        self.counters.plant_late = 0;
        self.counters.setpoint_underruns = 0;
    }

    /// Ticks since the plant's last fresh state (0 on a tick that had one): the count the
    /// plant-loss rule compares with `plant_timeout_ticks`.
    pub fn plant_silent_ticks(&self) -> u64 {
        self.plant_silent_ticks
    }

    /// The last plant sample seen.
    pub fn last_plant(&self) -> Option<&PlantSample<N>> {
        self.last_plant.as_ref()
    }

    /// Offers a client setpoint due at `due_tick` while the loop is at `now_tick`;
    /// `last_of_motion` marks the final setpoint of a motion.
    pub(crate) fn offer_setpoint(
        &mut self,
        due_tick: u64,
        reference: Reference<N>,
        last_of_motion: bool,
        now_tick: u64,
    ) -> Result<(), SetpointRejectReason> {
        let q_now = self.last_plant.map_or(JointVector::zeros(), |p| p.q_rad);
        let result = if self.last_plant.is_none() || self.state() == DaemonState::SafeStop {
            // Nothing to track against yet, or stopped: a setpoint cannot be honoured.
            Err(SetpointRejectReason::Stale)
        } else {
            // Tracking may only start where the arm is held: a stream resuming after a
            // SafeStop (or any far first point) would otherwise step the reference.
            let hold = self.hold.current().q_rad;
            let start_from = (self.state() == DaemonState::Holding).then_some(&hold);
            self.setpoints.offer(
                due_tick,
                reference,
                last_of_motion,
                now_tick,
                &q_now,
                start_from,
            )
        };
        match result {
            Ok(()) => self.counters.setpoints_accepted += 1,
            Err(reason) => {
                self.counters.setpoints_rejected[(reason.code() as usize).min(7)] += 1;
                self.counters.last_reject = Some(reason);
            }
        }
        result
    }

    /// `lfdctl reset`.
    pub(crate) fn request_reset(&mut self) -> Result<(), crate::codes::ControlReplyReason> {
        let t = self.safety.request_reset()?;
        self.apply_transition(t);
        Ok(())
    }

    /// A controlled stop: fall back to hold.
    pub(crate) fn request_hold(&mut self) {
        let t = self.safety.request_hold();
        self.apply_transition(t);
    }

    fn apply_transition(&mut self, t: Transition) {
        if matches!(t, Transition::HoldAtMeasured | Transition::HoldFromMotion) {
            self.counters.hold_entries += 1;
        }
        match t {
            Transition::HoldAtMeasured => {
                let q = self.last_plant.map_or(JointVector::zeros(), |p| p.q_rad);
                self.hold = HoldReference::at(q, self.params.hold_decel_rad_s2);
                self.setpoints.clear();
                self.controller.reset_faults();
            }
            Transition::HoldFromMotion => {
                // `hold` already continues from the last setpoint (see `tick`).
                self.setpoints.clear();
            }
            Transition::SafeStop(_) => self.setpoints.clear(),
            Transition::StartTracking | Transition::None => {}
        }
    }

    /// The torque the controller would give the last plant state against the reference of
    /// tick `tick` (the setpoint due then if it has arrived, else the hold reference), computed
    /// without changing anything ([`BarrierLyapunov::torque_dry`]). A loop that waits by
    /// spinning runs it instead, so the tick's data and code are in the caches when the tick
    /// comes. Zero before the first plant state. Allocation-free.
    pub fn warm(&self, tick: u64) -> JointVector<N> {
        let Some(p) = &self.last_plant else {
            return JointVector::zeros();
        };
        let r = self
            .setpoints
            .peek(tick)
            .unwrap_or_else(|| self.hold.current());
        self.controller.torque_dry(
            &p.q_rad,
            &p.qdot_rad_s,
            &r.q_rad,
            &r.qdot_rad_s,
            &r.qddot_rad_s2,
        )
    }

    /// One tick at daemon tick `tick`. `plant` is this tick's fresh state, if it arrived;
    /// `overrun` tells whether the previous tick finished after its deadline. The rules count
    /// ticks, not time, so the core needs no clock.
    pub(crate) fn tick(
        &mut self,
        tick: u64,
        plant: Option<&PlantSample<N>>,
        overrun: bool,
    ) -> TickOutput<N> {
        self.counters.ticks += 1;
        self.setpoint_silent_ticks = self.setpoint_silent_ticks.saturating_add(1);
        let mut plant_finite = true;
        if let Some(p) = plant {
            plant_finite = p.is_finite();
            if plant_finite {
                self.last_plant = Some(*p);
            }
            self.plant_silent_ticks = 0;
        } else {
            self.plant_silent_ticks = self.plant_silent_ticks.saturating_add(1);
            self.counters.plant_late += 1;
        }
        let before = self.safety.state();
        let tracking_or_holding = matches!(before, DaemonState::Holding | DaemonState::Tracking);

        // The reference: the setpoint due now, else the hold reference (which, after a
        // setpoint, continues that motion and brings it to rest).
        let mut setpoint_taken = false;
        let mut final_setpoint = false;
        let reference = if tracking_or_holding {
            match self.setpoints.take_due(tick) {
                Some((sp, last)) => {
                    setpoint_taken = true;
                    final_setpoint = last;
                    self.setpoint_silent_ticks = 0;
                    self.hold = HoldReference::from_motion(sp, self.params.hold_decel_rad_s2);
                    sp
                }
                None => {
                    if before == DaemonState::Tracking {
                        self.counters.setpoint_underruns += 1;
                    }
                    self.hold.step(self.dt_s)
                }
            }
        } else {
            *self.hold.current()
        };

        let mut control = None;
        if tracking_or_holding
            && plant_finite
            && let Some(p) = plant
        {
            let out = self.controller.tick(
                &p.q_rad,
                &p.qdot_rad_s,
                &reference.q_rad,
                &reference.qdot_rad_s,
                &reference.qddot_rad_s2,
                self.dt_s,
            );
            if out.saturated.iter().any(|s| *s) {
                self.counters.saturated_ticks += 1;
            }
            control = Some(out);
        }

        let observation = TickObservation {
            plant_answered: plant.is_some(),
            plant_silent_ticks: self.plant_silent_ticks,
            plant_finite,
            setpoint_taken,
            final_setpoint,
            setpoint_silent_ticks: self.setpoint_silent_ticks,
            controller_fault: control.and_then(|c| c.fault).map(fault_reason),
            overrun,
        };
        let transition = self.safety.step(&observation);
        self.apply_transition(transition);
        let state = self.safety.state();

        let (publish, brake, tau_nm) = match (state, control) {
            (DaemonState::Holding | DaemonState::Tracking, Some(c)) => (true, false, c.tau_nm),
            // Entered Holding this tick (from waiting or SafeStop): brake until the next
            // tick runs the controller against the hold reference.
            (DaemonState::Holding, None) => (plant.is_some(), true, JointVector::zeros()),
            (DaemonState::SafeStop, _) => (plant.is_some(), true, JointVector::zeros()),
            _ => (false, true, JointVector::zeros()),
        };
        TickOutput {
            publish,
            brake,
            tau_nm,
            reference,
            control,
            state,
            transition,
        }
    }
}
