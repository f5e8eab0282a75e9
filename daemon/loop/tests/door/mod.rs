//! The core's one door, [`LoopCore::apply`], as the tests call it: a tick, a setpoint, a
//! reset, each answered with its own effect.
#![allow(dead_code)] // each test binary uses a part

use lfd_loop::codes::{ControlReplyReason, SetpointRejectReason};
use lfd_loop::core::{LoopCore, PlantSample, TickOutput};
use lfd_loop::{LoopEffect, LoopInput, Reference};

/// Simulated time of a tick, ns (1 kHz; the core's rules count ticks and do not read it).
const TICK_NS: u64 = 1_000_000;

/// One tick.
pub fn tick<const N: usize>(
    core: &mut LoopCore<N>,
    tick: u64,
    plant: Option<&PlantSample<N>>,
    overrun: bool,
) -> TickOutput<N> {
    let input = LoopInput::Tick {
        tick,
        now_ns: tick * TICK_NS,
        plant: plant.copied(),
        overrun,
    };
    match core.apply(&input) {
        LoopEffect::Tick(out) => out,
        other => panic!("a tick answered {other:?}"),
    }
}

/// A setpoint due at `due_tick`, offered at `now_tick`.
pub fn offer<const N: usize>(
    core: &mut LoopCore<N>,
    due_tick: u64,
    reference: Reference<N>,
    last_of_motion: bool,
    now_tick: u64,
) -> Result<(), SetpointRejectReason> {
    let input = LoopInput::Setpoint {
        due_tick,
        reference,
        last_of_motion,
        now_tick,
    };
    match core.apply(&input) {
        LoopEffect::Setpoint(r) => r,
        other => panic!("a setpoint answered {other:?}"),
    }
}

/// `lfdctl reset`.
pub fn reset<const N: usize>(core: &mut LoopCore<N>) -> Result<(), ControlReplyReason> {
    match core.apply(&LoopInput::Reset) {
        LoopEffect::Reset(r) => r,
        other => panic!("a reset answered {other:?}"),
    }
}
