//! Every way the outside world changes a [`LoopCore`], as one value: [`LoopInput`].
//!
//! lfdd's loop thread hands each input to [`LoopCore::apply`] and records the pair (input,
//! [`Recorded`] outcome) for replay; `lfdctl replay` applies the same inputs in the same order
//! to a core built from the same parameters and compares the outcomes. Because there is no
//! other way in, a replayed core sees exactly what the live one saw.

use crate::codes::{ControlReplyReason, DaemonState, FaultReason, SetpointRejectReason};
use crate::core::{LoopCore, PlantSample, TickOutput};
use crate::{JointVector, Reference};

/// One input the core of an `N`-joint arm consumed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LoopInput<const N: usize> {
    /// A client setpoint due at `due_tick`, offered while the loop is at `now_tick`.
    Setpoint {
        /// The tick it is due.
        due_tick: u64,
        /// q_d, q̇_d, q̈_d.
        reference: Reference<N>,
        /// The client marked it the last of its motion.
        last_of_motion: bool,
        /// The loop's tick when it was offered.
        now_tick: u64,
    },
    /// `lfdctl reset`.
    Reset,
    /// A controlled stop: fall back to hold.
    Hold,
    /// `lfdctl stats --reset`: zero the core's timing counters.
    ResetTimingCounters,
    /// One tick.
    Tick {
        /// The loop's tick.
        tick: u64,
        /// The tick's wake-up time, ns (CLOCK_MONOTONIC in lfdd, simulated elsewhere): kept in
        /// the log to place each tick in time; the core's rules count ticks and do not read it.
        now_ns: u64,
        /// This tick's fresh plant state, if one arrived.
        plant: Option<PlantSample<N>>,
        /// The previous tick finished after its deadline.
        overrun: bool,
    },
}

/// What one input did.
// Returned by value on the loop path every tick: boxing the large variant would allocate.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy)]
pub enum LoopEffect<const N: usize> {
    /// The tick's decision.
    Tick(TickOutput<N>),
    /// Whether the setpoint was accepted.
    Setpoint(Result<(), SetpointRejectReason>),
    /// Whether the reset was done.
    Reset(Result<(), ControlReplyReason>),
    /// Inputs with no answer.
    Done,
}

impl<const N: usize> LoopEffect<N> {
    /// The tick's output, for inputs that were ticks.
    pub fn tick(&self) -> Option<&TickOutput<N>> {
        match self {
            LoopEffect::Tick(out) => Some(out),
            _ => None,
        }
    }
}

/// The part of an effect that lfdd publishes and `lfdctl replay` compares: the command (torque
/// bits, brake, publish), state and fault of a tick, and the answers to setpoints and resets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Recorded<const N: usize> {
    /// A tick's published outcome.
    Tick {
        /// State after the tick.
        state: DaemonState,
        /// The reason reported with the state (SafeStop fault or hold reason).
        fault: FaultReason,
        /// A command was due to the plant.
        publish: bool,
        /// The command asked the plant to brake.
        brake: bool,
        /// The commanded torque, N·m.
        tau_nm: [f64; N],
    },
    /// The setpoint's answer.
    Setpoint(Result<(), SetpointRejectReason>),
    /// The reset's answer.
    Reset(Result<(), ControlReplyReason>),
    /// Nothing to compare.
    Done,
}

impl<const N: usize> Recorded<N> {
    /// Exact equality, torques compared bit for bit (so -0.0 ≠ 0.0 and NaN = NaN of the same
    /// payload): replay must reproduce the arithmetic, not approximate it.
    pub fn bit_equal(&self, other: &Self) -> bool {
        match (self, other) {
            (
                Recorded::Tick {
                    state: s1,
                    fault: f1,
                    publish: p1,
                    brake: b1,
                    tau_nm: t1,
                },
                Recorded::Tick {
                    state: s2,
                    fault: f2,
                    publish: p2,
                    brake: b2,
                    tau_nm: t2,
                },
            ) => {
                s1 == s2
                    && f1 == f2
                    && p1 == p2
                    && b1 == b2
                    && t1.iter().zip(t2).all(|(a, b)| a.to_bits() == b.to_bits())
            }
            (a, b) => a == b,
        }
    }
}

impl<const N: usize> LoopCore<N> {
    /// Applies one input; the only door through which lfdd and replay change the core.
    pub fn apply(&mut self, input: &LoopInput<N>) -> LoopEffect<N> {
        match *input {
            LoopInput::Setpoint {
                due_tick,
                reference,
                last_of_motion,
                now_tick,
            } => LoopEffect::Setpoint(self.offer_setpoint(
                due_tick,
                reference,
                last_of_motion,
                now_tick,
            )),
            LoopInput::Reset => LoopEffect::Reset(self.request_reset()),
            LoopInput::Hold => {
                self.request_hold();
                LoopEffect::Done
            }
            LoopInput::ResetTimingCounters => {
                self.reset_timing_counters();
                LoopEffect::Done
            }
            LoopInput::Tick {
                tick,
                now_ns: _,
                plant,
                overrun,
            } => LoopEffect::Tick(self.tick(tick, plant.as_ref(), overrun)),
        }
    }

    /// What lfdd publishes of `effect`, which `apply` just returned.
    pub fn recorded(&self, effect: &LoopEffect<N>) -> Recorded<N> {
        match effect {
            LoopEffect::Tick(out) => Recorded::Tick {
                state: out.state,
                fault: self.safety().reason(),
                publish: out.publish,
                brake: out.brake,
                tau_nm: out.tau_nm.into(),
            },
            LoopEffect::Setpoint(r) => Recorded::Setpoint(*r),
            LoopEffect::Reset(r) => Recorded::Reset(*r),
            LoopEffect::Done => Recorded::Done,
        }
    }
}

/// A plant sample from plain arrays (as messages carry them).
pub fn plant_sample<const N: usize>(q_rad: &[f64; N], qdot_rad_s: &[f64; N]) -> PlantSample<N> {
    PlantSample {
        q_rad: JointVector::from_column_slice(q_rad),
        qdot_rad_s: JointVector::from_column_slice(qdot_rad_s),
    }
}
