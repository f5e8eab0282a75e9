//! The loop's safety state machine.
//!
//! ```text
//! WaitingForPlant ──first valid state──► Holding ──setpoint due──► Tracking
//!                                          ▲   ◄──stream lost (hold, decelerate)──┘
//!                    reset / plant back ───┘
//!        any fault ──────────────────────────────► SafeStop(reason)
//! ```
//!
//! Inputs are what the loop observed this tick; the machine only counts and decides, so it
//! runs unchanged on a simulated clock. Leaving SafeStop needs `lfdctl reset` once the cause
//! is gone, except for `plant-lost`, which clears by itself once the plant has answered every
//! tick for [`PLANT_BACK_TICKS`] ticks (a restarted plant is picked up without manual
//! cleanup), and except when `auto_reset` is configured, which applies the same rule to every
//! fault whose cause is gone.

use crate::codes::{ControlReplyReason, DaemonState, FaultReason};

/// Consecutive good plant ticks after which `plant-lost` clears by itself.
pub const PLANT_BACK_TICKS: u32 = 100;

/// What the loop saw this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TickObservation {
    /// A plant state for this tick arrived.
    pub plant_answered: bool,
    /// Consecutive ticks without a plant state, this one included (0 when it answered).
    pub plant_silent_ticks: u64,
    /// The plant state is finite (meaningful only if one ever arrived).
    pub plant_finite: bool,
    /// A client setpoint was due and taken this tick.
    pub setpoint_taken: bool,
    /// The setpoint taken is the last of its motion (the client marked it FINAL).
    pub final_setpoint: bool,
    /// Ticks since the last setpoint was taken (0 when one was taken this tick).
    pub setpoint_silent_ticks: u64,
    /// The controller's fault this tick, already mapped to a reason.
    pub controller_fault: Option<FaultReason>,
    /// This tick's compute finished after its deadline.
    pub overrun: bool,
}

/// Thresholds, from `[daemon]`. Silences are counted in the loop's own ticks, not in wall-clock
/// time: a stall of the whole host that freezes the loop too is an overrun (counted), not a
/// lost peer, while a peer that really stops answering is caught after the same number of
/// ticks at any load.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetyLimits {
    /// This many consecutive ticks without a plant state → `plant-lost`.
    pub plant_timeout_ticks: u64,
    /// This many ticks without a setpoint while tracking → back to Holding (`setpoint-lost`).
    pub setpoint_timeout_ticks: u64,
    /// Consecutive overruns → `deadline-overrun-streak`.
    pub overrun_fault_streak: u32,
    /// Leave SafeStop automatically once the cause is gone.
    pub auto_reset: bool,
}

/// What changed this tick, for the loop to act on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Transition {
    /// Same state as before.
    None,
    /// Entered Holding from WaitingForPlant or SafeStop: hold at the measured position.
    HoldAtMeasured,
    /// Entered Holding from Tracking: bring the last reference to rest.
    HoldFromMotion,
    /// Entered Tracking.
    StartTracking,
    /// Entered SafeStop with this reason.
    SafeStop(FaultReason),
}

/// The state machine.
#[derive(Debug, Clone)]
pub struct Safety {
    limits: SafetyLimits,
    state: DaemonState,
    fault: FaultReason,
    last_hold_reason: FaultReason,
    overrun_streak: u32,
    good_plant_ticks: u32,
    faults_total: u64,
}

impl Safety {
    /// Starts in WaitingForPlant.
    pub fn new(limits: SafetyLimits) -> Self {
        Safety {
            limits,
            state: DaemonState::WaitingForPlant,
            fault: FaultReason::None,
            last_hold_reason: FaultReason::None,
            overrun_streak: 0,
            good_plant_ticks: 0,
            faults_total: 0,
        }
    }

    /// The current state.
    pub fn state(&self) -> DaemonState {
        self.state
    }

    /// Why the daemon is in SafeStop (`None` otherwise).
    pub fn fault(&self) -> FaultReason {
        self.fault
    }

    /// Why the daemon last fell back from Tracking to Holding (`None` after a motion that
    /// ended with its final setpoint).
    pub fn last_hold_reason(&self) -> FaultReason {
        self.last_hold_reason
    }

    /// The reason to report with the state: the SafeStop fault, or why the daemon holds.
    pub fn reason(&self) -> FaultReason {
        match self.state {
            DaemonState::SafeStop => self.fault,
            DaemonState::Holding => self.last_hold_reason,
            _ => FaultReason::None,
        }
    }

    /// Faults entered since start.
    pub fn faults_total(&self) -> u64 {
        self.faults_total
    }

    fn enter_safe_stop(&mut self, reason: FaultReason) -> Transition {
        self.state = DaemonState::SafeStop;
        self.fault = reason;
        self.faults_total += 1;
        self.good_plant_ticks = 0;
        Transition::SafeStop(reason)
    }

    fn plant_ok(&self, o: &TickObservation) -> bool {
        o.plant_answered && o.plant_finite
    }

    /// Advances the machine by one tick.
    pub fn step(&mut self, o: &TickObservation) -> Transition {
        self.overrun_streak = if o.overrun {
            self.overrun_streak + 1
        } else {
            0
        };
        self.good_plant_ticks = if self.plant_ok(o) {
            self.good_plant_ticks.saturating_add(1)
        } else {
            0
        };
        match self.state {
            DaemonState::WaitingForPlant => {
                if self.plant_ok(o) {
                    self.state = DaemonState::Holding;
                    return Transition::HoldAtMeasured;
                }
                Transition::None
            }
            DaemonState::SafeStop => {
                let cause_gone = self.cause_gone();
                let auto = self.fault == FaultReason::PlantLost || self.limits.auto_reset;
                if auto && cause_gone {
                    self.leave_safe_stop();
                    return Transition::HoldAtMeasured;
                }
                Transition::None
            }
            DaemonState::Holding | DaemonState::Tracking => {
                if let Some(reason) = self.fault_of(o) {
                    return self.enter_safe_stop(reason);
                }
                match self.state {
                    DaemonState::Holding if o.setpoint_taken && !o.final_setpoint => {
                        self.state = DaemonState::Tracking;
                        self.last_hold_reason = FaultReason::None;
                        Transition::StartTracking
                    }
                    DaemonState::Tracking if o.setpoint_taken && o.final_setpoint => {
                        // A motion that ends as planned: hold its last point, no fault.
                        self.state = DaemonState::Holding;
                        self.last_hold_reason = FaultReason::None;
                        Transition::HoldFromMotion
                    }
                    DaemonState::Tracking
                        if !o.setpoint_taken
                            && o.setpoint_silent_ticks >= self.limits.setpoint_timeout_ticks =>
                    {
                        self.state = DaemonState::Holding;
                        self.last_hold_reason = FaultReason::SetpointLost;
                        Transition::HoldFromMotion
                    }
                    _ => Transition::None,
                }
            }
        }
    }

    fn fault_of(&self, o: &TickObservation) -> Option<FaultReason> {
        if !o.plant_answered && o.plant_silent_ticks >= self.limits.plant_timeout_ticks {
            return Some(FaultReason::PlantLost);
        }
        if o.plant_answered && !o.plant_finite {
            return Some(FaultReason::PlantStateNonFinite);
        }
        if let Some(f) = o.controller_fault {
            return Some(f);
        }
        if self.overrun_streak >= self.limits.overrun_fault_streak {
            return Some(FaultReason::DeadlineOverrunStreak);
        }
        None
    }

    /// Whether the fault's cause is no longer present. Every fault needs the plant back
    /// (answering every tick, finite); the others' causes are gone once holding at the
    /// measured position, which is what leaving SafeStop does.
    fn cause_gone(&self) -> bool {
        self.good_plant_ticks >= PLANT_BACK_TICKS
    }

    fn leave_safe_stop(&mut self) {
        self.state = DaemonState::Holding;
        self.fault = FaultReason::None;
        self.overrun_streak = 0;
    }

    /// `lfdctl reset`: SafeStop → Holding when the cause is gone.
    pub fn request_reset(&mut self) -> Result<Transition, ControlReplyReason> {
        if self.state != DaemonState::SafeStop {
            return Err(ControlReplyReason::NotInSafeStop);
        }
        if !self.cause_gone() {
            return Err(ControlReplyReason::CauseStillPresent);
        }
        self.leave_safe_stop();
        Ok(Transition::HoldAtMeasured)
    }

    /// A stop asked for by a signal or `lfdctl`: hold where the arm is (not a fault).
    pub fn request_hold(&mut self) -> Transition {
        match self.state {
            DaemonState::Tracking => {
                self.state = DaemonState::Holding;
                self.last_hold_reason = FaultReason::StopRequested;
                Transition::HoldFromMotion
            }
            _ => Transition::None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LIMITS: SafetyLimits = SafetyLimits {
        plant_timeout_ticks: 10,
        setpoint_timeout_ticks: 20,
        overrun_fault_streak: 3,
        auto_reset: false,
    };

    fn good() -> TickObservation {
        TickObservation {
            plant_answered: true,
            plant_silent_ticks: 0,
            plant_finite: true,
            setpoint_taken: false,
            final_setpoint: false,
            setpoint_silent_ticks: u64::MAX,
            controller_fault: None,
            overrun: false,
        }
    }

    fn tracking() -> Safety {
        let mut s = Safety::new(LIMITS);
        assert_eq!(s.step(&good()), Transition::HoldAtMeasured);
        let o = TickObservation {
            setpoint_taken: true,
            setpoint_silent_ticks: 0,
            ..good()
        };
        assert_eq!(s.step(&o), Transition::StartTracking);
        assert_eq!(s.state(), DaemonState::Tracking);
        s
    }

    #[test]
    fn waits_for_plant_then_holds_then_tracks() {
        let mut s = Safety::new(LIMITS);
        let none = TickObservation {
            plant_answered: false,
            plant_silent_ticks: u64::MAX,
            ..good()
        };
        for _ in 0..50 {
            assert_eq!(s.step(&none), Transition::None);
        }
        assert_eq!(s.state(), DaemonState::WaitingForPlant);
        let _ = tracking();
    }

    #[test]
    fn lost_stream_falls_back_to_hold_not_safe_stop() {
        let mut s = tracking();
        let late = TickObservation {
            setpoint_silent_ticks: 19,
            ..good()
        };
        assert_eq!(s.step(&late), Transition::None);
        let lost = TickObservation {
            setpoint_silent_ticks: 20,
            ..good()
        };
        assert_eq!(s.step(&lost), Transition::HoldFromMotion);
        assert_eq!(s.state(), DaemonState::Holding);
        assert_eq!(s.last_hold_reason(), FaultReason::SetpointLost);
        assert_eq!(s.fault(), FaultReason::None);
    }

    #[test]
    fn plant_lost_faults_and_clears_itself_when_the_plant_is_back() {
        let mut s = tracking();
        let silent = TickObservation {
            plant_answered: false,
            plant_silent_ticks: 10,
            ..good()
        };
        assert_eq!(
            s.step(&silent),
            Transition::SafeStop(FaultReason::PlantLost)
        );
        assert_eq!(
            s.request_reset(),
            Err(ControlReplyReason::CauseStillPresent)
        );
        for _ in 0..PLANT_BACK_TICKS - 1 {
            assert_eq!(s.step(&good()), Transition::None);
        }
        assert_eq!(s.step(&good()), Transition::HoldAtMeasured);
        assert_eq!(s.state(), DaemonState::Holding);
    }

    #[test]
    fn final_setpoint_ends_tracking_without_a_reason() {
        let mut s = tracking();
        let last = TickObservation {
            setpoint_taken: true,
            final_setpoint: true,
            setpoint_silent_ticks: 0,
            ..good()
        };
        assert_eq!(s.step(&last), Transition::HoldFromMotion);
        assert_eq!(s.state(), DaemonState::Holding);
        assert_eq!(s.reason(), FaultReason::None);
    }

    #[test]
    fn controller_fault_needs_a_reset() {
        let mut s = tracking();
        let bad = TickObservation {
            controller_fault: Some(FaultReason::BlfBoundReached),
            ..good()
        };
        assert_eq!(
            s.step(&bad),
            Transition::SafeStop(FaultReason::BlfBoundReached)
        );
        for _ in 0..2 * PLANT_BACK_TICKS {
            assert_eq!(s.step(&good()), Transition::None);
        }
        assert_eq!(s.state(), DaemonState::SafeStop);
        assert_eq!(s.request_reset(), Ok(Transition::HoldAtMeasured));
        assert_eq!(s.request_reset(), Err(ControlReplyReason::NotInSafeStop));
        assert_eq!(s.faults_total(), 1);
    }

    #[test]
    fn overrun_streak_and_non_finite_state_fault() {
        let mut s = tracking();
        let over = TickObservation {
            overrun: true,
            setpoint_taken: true,
            setpoint_silent_ticks: 0,
            ..good()
        };
        assert_eq!(s.step(&over), Transition::None);
        assert_eq!(s.step(&over), Transition::None);
        assert_eq!(
            s.step(&over),
            Transition::SafeStop(FaultReason::DeadlineOverrunStreak)
        );
        let mut s = tracking();
        let nan = TickObservation {
            plant_finite: false,
            ..good()
        };
        assert_eq!(
            s.step(&nan),
            Transition::SafeStop(FaultReason::PlantStateNonFinite)
        );
    }
}
