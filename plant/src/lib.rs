//! lfd-plant: the arm simulator process, serving state and taking torque commands over
//! iceoryx2. The arm is whichever its configuration names (a preset or a URDF with its joints),
//! simulated by lfd-sim.
//!
//! The binary is thin; this library holds its two parts so they can be tested:
//!
//! * [`protocol`]: the protocol logic without IPC — [`PlantCore`] applies a command only for the
//!   current tick (lockstep) or holds the newest (free-running), engages the brakes after the
//!   command timeout, and builds the [`lfd_ipc::PlantState`] messages.
//! * [`server`]: the loops over iceoryx2 with the configurable command wait
//!   ([`CommandWait`]: spin, hybrid, event), the lockstep one generic over its
//!   [`LockstepCore`] (the echo probe serves through it without a plant step). Once the
//!   ports are open the loops allocate nothing of their own; iceoryx2 0.10 makes one small
//!   allocation per published state (see `lfd_ipc`'s port docs; counted in `tests/alloc.rs`).
//!
//! * [`config`]: the process's own section, `[plant_process]` ([`PlantProcessSection`]).
//! * [`link`]: the daemon's end of the lockstep protocol ([`PlantLink`]), which lfdd and
//!   lfd-echo-probe drive a plant through.
//!
//! The protocol itself (who publishes first, how ticks and sequence numbers match) is
//! documented in `lfd_ipc`'s crate docs.

pub mod config;
pub mod link;
pub mod protocol;
pub mod server;

pub use crate::config::{PlantProcessConfig, PlantProcessSection};
pub use crate::link::PlantLink;
pub use crate::protocol::{CommandOutcome, CoreCounters, Coupling, PlantCore};
pub use crate::server::{
    CommandWait, LockstepCore, PlantPorts, RunStats, ServeOptions, open_ports, serve,
    serve_lockstep,
};
