//! The one tick driver: the phases of ARCHITECTURE.md's "The tick" over [`TickPorts`].
//!
//! lfdd runs it on iceoryx2 ports and CLOCK_MONOTONIC, lfd-echo-probe's `loop` role on the same
//! plant link without the controller, lfd-experiment on an in-process plant and a simulated
//! clock. Each tick:
//!
//! 1. **wait** for the deadline ([`TickPorts::wait`], given the core's dry run to warm with);
//! 2. **read inputs**: requests, the newest plant state, setpoints — every change to the core
//!    through the [`Door`] (and so through [`LoopCore::apply`], recorded for replay);
//! 3. **core tick**: a [`LoopInput::Tick`] through the same door;
//! 4. **publish** the command ([`TickPorts::publish`]);
//! 5. **plant answer** ([`TickPorts::await_answer`]);
//! 6. **bookkeeping** ([`TickPorts::bookkeeping`], with the tick's [`TickReport`]);
//!
//! then the next deadline ([`TickPorts::next_deadline`]), skipping whole lost periods rather
//! than bursting. The driver itself allocates nothing after [`TickDriver::new`].

use crate::core::{LoopCore, PlantSample, TickOutput};
use crate::input::{LoopEffect, LoopInput, Recorded};
use crate::replay::{EntryCounter, LogEntry};

/// What the core phase runs: the [`LoopCore`], or (the echo probe) a plain torque law in its
/// place, so that everything around the controller is the same code.
pub trait TickCore<const N: usize> {
    /// Applies one input.
    fn apply(&mut self, input: &LoopInput<N>) -> LoopEffect<N>;
    /// The part of `effect` a replay compares.
    fn recorded(&self, effect: &LoopEffect<N>) -> Recorded<N>;
    /// A dry run of tick `tick` that changes nothing (for a wait that spins).
    fn warm(&self, tick: u64);
}

impl<const N: usize> TickCore<N> for LoopCore<N> {
    fn apply(&mut self, input: &LoopInput<N>) -> LoopEffect<N> {
        LoopCore::apply(self, input)
    }
    fn recorded(&self, effect: &LoopEffect<N>) -> Recorded<N> {
        LoopCore::recorded(self, effect)
    }
    fn warm(&self, tick: u64) {
        std::hint::black_box(LoopCore::warm(self, tick));
    }
}

/// The tick's replay entries, kept until the bookkeeping phase hands them on (capacity fixed
/// at construction: a full log counts drops instead of growing).
#[derive(Debug)]
pub struct TickLog<const N: usize> {
    entries: Vec<LogEntry<N>>,
    counter: EntryCounter,
    recording: bool,
    dropped: u64,
}

impl<const N: usize> TickLog<N> {
    /// Records nothing.
    pub fn off() -> Self {
        TickLog {
            entries: Vec::new(),
            counter: EntryCounter::default(),
            recording: false,
            dropped: 0,
        }
    }

    /// Records up to `per_tick` entries a tick (allocates once, here).
    pub fn with_capacity(per_tick: usize) -> Self {
        TickLog {
            entries: Vec::with_capacity(per_tick),
            recording: true,
            ..Self::off()
        }
    }

    fn push(&mut self, input: LoopInput<N>, recorded: Recorded<N>) {
        let entry = self.counter.entry(input, recorded);
        if self.entries.len() < self.entries.capacity() {
            self.entries.push(entry);
        } else {
            self.dropped += 1;
        }
    }

    /// Whether inputs are recorded.
    pub fn recording(&self) -> bool {
        self.recording
    }

    /// The entries of the tick, emptying the log.
    pub fn drain(&mut self) -> std::vec::Drain<'_, LogEntry<N>> {
        self.entries.drain(..)
    }

    /// Entries that did not fit since the last call.
    pub fn take_dropped(&mut self) -> u64 {
        std::mem::take(&mut self.dropped)
    }
}

/// The only way the ports change the core: each input applied and recorded.
pub struct Door<'a, const N: usize, C> {
    core: &'a mut C,
    log: &'a mut TickLog<N>,
}

impl<const N: usize, C: TickCore<N>> Door<'_, N, C> {
    /// Applies `input` to the core and keeps it, with its answer, for the replay log.
    pub fn apply(&mut self, input: LoopInput<N>) -> LoopEffect<N> {
        let effect = self.core.apply(&input);
        if self.log.recording {
            let recorded = self.core.recorded(&effect);
            self.log.push(input, recorded);
        }
        effect
    }

    /// The core, to read.
    pub fn core(&self) -> &C {
        self.core
    }
}

/// What the requests phase decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Requests {
    /// Tick as usual.
    Run,
    /// A controlled stop: the core holds and takes no setpoints.
    Stopping,
    /// End the loop now, before the core's tick.
    End,
}

/// Whether the loop goes on after a tick.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Flow {
    /// Run the next tick.
    Continue,
    /// Stop.
    Stop,
}

/// One tick as the driver saw it, for the bookkeeping phase. Times are on the ports' clock.
#[derive(Debug, Clone, Copy)]
pub struct TickReport<'a, const N: usize> {
    /// The tick, from 1.
    pub tick: u64,
    /// The deadline it waited for, ns.
    pub deadline_ns: u64,
    /// When the wait returned (the tick's start), ns.
    pub start_ns: u64,
    /// When reading the plant state began (compute time starts here), ns.
    pub read_ns: u64,
    /// When the publish phase ended, ns.
    pub published_ns: u64,
    /// When the command went out, if one did, ns.
    pub sent_at_ns: Option<u64>,
    /// Command sent → its answer received, if it came in the window, ns.
    pub plant_rtt_ns: Option<u64>,
    /// The publish phase ended after the next tick's deadline.
    pub deadline_missed: bool,
    /// A controlled stop is under way.
    pub stopping: bool,
    /// The core's decision.
    pub output: &'a TickOutput<N>,
}

/// What a tick driver needs from the world: a clock, the plant, the client and the
/// supervisor. iceoryx2 in lfdd and the probe, in-process on a simulated clock elsewhere.
pub trait TickPorts<const N: usize, C> {
    /// The ports' clock, ns.
    fn now_ns(&self) -> u64;
    /// Phase 1: waits for `deadline_ns` and returns when the tick starts; `warm` is the core's
    /// dry run of the coming tick, for a wait that spins.
    fn wait(&mut self, deadline_ns: u64, warm: &dyn Fn()) -> u64;
    /// Phase 2a: requests (through `door`) and whether the loop is stopping. Without a
    /// supervisor: none.
    fn read_requests(&mut self, tick: u64, door: &mut Door<'_, N, C>) -> Requests {
        let _ = (tick, door);
        Requests::Run
    }
    /// Phase 2b: this tick's fresh plant state, if one arrived.
    fn read_plant(&mut self) -> Option<PlantSample<N>>;
    /// Phase 2c: setpoints, offered through `door` (not called while stopping). Without a
    /// client: none.
    fn read_setpoints(&mut self, tick: u64, door: &mut Door<'_, N, C>) {
        let _ = (tick, door);
    }
    /// Phase 4: the command of `output` to the plant; returns when it went out, if it did.
    fn publish(&mut self, output: &TickOutput<N>) -> Option<u64>;
    /// Phase 5: the plant's answer to the command sent at `sent_at_ns`, polled for from
    /// `published_ns` on; returns the round trip if it came.
    fn await_answer(&mut self, sent_at_ns: u64, published_ns: u64) -> Option<u64>;
    /// Phase 6: everything after the deadline-critical part; the tick's replay entries are in
    /// `log`. Returns whether the loop goes on.
    fn bookkeeping(&mut self, report: &TickReport<'_, N>, core: &C, log: &mut TickLog<N>) -> Flow;
    /// The next deadline, once set, and the whole periods skipped to reach it (the tick ended
    /// a period late or more: the loop skips ahead rather than burst). Returns whether the
    /// loop goes on.
    fn next_deadline(&mut self, deadline_ns: u64, skipped_periods: u64) -> Flow;
}

/// The loop: a core, its ports, and the absolute-deadline schedule.
#[derive(Debug)]
pub struct TickDriver<const N: usize, C, P> {
    core: C,
    ports: P,
    log: TickLog<N>,
    period_ns: u64,
    deadline_ns: u64,
    tick: u64,
    overrun_prev: bool,
}

impl<const N: usize, C: TickCore<N>, P: TickPorts<N, C>> TickDriver<N, C, P> {
    /// A driver whose first deadline is one `period_ns` after `start_ns`.
    pub fn new(core: C, ports: P, log: TickLog<N>, period_ns: u64, start_ns: u64) -> Self {
        TickDriver {
            core,
            ports,
            log,
            period_ns,
            deadline_ns: start_ns + period_ns,
            tick: 0,
            overrun_prev: false,
        }
    }

    /// The core.
    pub fn core(&self) -> &C {
        &self.core
    }

    /// The ports.
    pub fn ports(&self) -> &P {
        &self.ports
    }

    /// The ports, to change between runs.
    pub fn ports_mut(&mut self) -> &mut P {
        &mut self.ports
    }

    /// Core and ports back.
    pub fn into_parts(self) -> (C, P) {
        (self.core, self.ports)
    }

    /// Ticks until a phase says stop.
    pub fn run(&mut self) {
        while self.run_tick() == Flow::Continue {}
    }

    /// One tick, all phases.
    pub fn run_tick(&mut self) -> Flow {
        let next = self.tick + 1;
        let core = &self.core;
        let start_ns = self.ports.wait(self.deadline_ns, &|| core.warm(next));
        self.tick = next;
        let mut door = Door {
            core: &mut self.core,
            log: &mut self.log,
        };
        let requests = self.ports.read_requests(self.tick, &mut door);
        if requests == Requests::End {
            return Flow::Stop;
        }
        let stopping = requests == Requests::Stopping;
        if stopping {
            door.apply(LoopInput::Hold);
        }
        let read_ns = self.ports.now_ns();
        let plant = self.ports.read_plant();
        if !stopping {
            self.ports.read_setpoints(self.tick, &mut door);
        }
        let tick = LoopInput::Tick {
            tick: self.tick,
            now_ns: start_ns,
            plant,
            overrun: self.overrun_prev,
        };
        let LoopEffect::Tick(output) = door.apply(tick) else {
            unreachable!("a tick input yields a tick output")
        };
        let sent_at_ns = self.ports.publish(&output);
        let published_ns = self.ports.now_ns();
        let plant_rtt_ns = sent_at_ns.and_then(|at| self.ports.await_answer(at, published_ns));
        let report = TickReport {
            tick: self.tick,
            deadline_ns: self.deadline_ns,
            start_ns,
            read_ns,
            published_ns,
            sent_at_ns,
            plant_rtt_ns,
            deadline_missed: published_ns > self.deadline_ns + self.period_ns,
            stopping,
            output: &output,
        };
        if self.ports.bookkeeping(&report, &self.core, &mut self.log) == Flow::Stop {
            return Flow::Stop;
        }
        let skipped = self.advance_deadline();
        self.ports.next_deadline(self.deadline_ns, skipped)
    }

    /// The next deadline; if a whole period was lost, skip ahead rather than burst. Returns
    /// the periods skipped.
    fn advance_deadline(&mut self) -> u64 {
        let period = self.period_ns;
        self.deadline_ns += period;
        let now = self.ports.now_ns();
        self.overrun_prev = now > self.deadline_ns;
        if now <= self.deadline_ns + period {
            return 0;
        }
        let behind = (now - self.deadline_ns) / period;
        self.deadline_ns += behind * period;
        behind
    }
}
