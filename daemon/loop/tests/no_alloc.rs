//! The loop core allocates nothing after warm-up: its tick, its dry run (`warm`), its setpoint
//! intake, and the tick driver lfdd drives it with (every input through the door, recorded) —
//! on Baxter's 7 joints, the UR5's 6 and a synthetic 3-joint arm.

mod common;
mod door;

use common::{Arm, PERIOD_NS, ToyPlant, baxter, three_joint, ur5};
use door::{offer, tick};
use lfd_loop::{
    Door, Flow, LoopCore, LoopInput, PlantSample, Reference, Requests, TickDriver, TickLog,
    TickOutput, TickPorts, TickReport,
};

use lfd_rt::alloc_count::CountingAllocator;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// A setpoint near neutral, the moved joint a fraction of a milliradian off.
fn near_neutral<const N: usize>(arm: &Arm<N>, k: u64) -> Reference<N> {
    let mut r = Reference::at_rest(arm.neutral);
    r.q_rad[arm.moved] += 0.001 * ((k % 100) as f64 / 100.0);
    r
}

fn tick_and_setpoint_intake<const N: usize>(arm: &Arm<N>) {
    let mut core = arm.core();
    let mut plant = arm.plant();
    let mut k = 0u64;
    let run =
        |core: &mut LoopCore<N>, plant: &mut ToyPlant<N>, n: u64, stream: bool, k: &mut u64| {
            for _ in 0..n {
                *k += 1;
                if stream {
                    let _ = offer(core, *k + 3, near_neutral(arm, *k), false, *k);
                }
                let out = tick(core, *k, Some(&plant.sample()), false);
                plant.step(&out.tau_nm, out.brake);
                // The dry run of lfdd's warm tick, between two ticks.
                std::hint::black_box(core.warm(*k + 1));
            }
        };
    // Warm-up: every state path once.
    run(&mut core, &mut plant, 500, true, &mut k);
    run(&mut core, &mut plant, 100, false, &mut k);
    let before = CountingAllocator::this_thread();
    run(&mut core, &mut plant, 3000, true, &mut k);
    run(&mut core, &mut plant, 300, false, &mut k);
    for _ in 0..20 {
        k += 1;
        let _ = tick(&mut core, k, None, false);
    }
    let after = CountingAllocator::this_thread();
    assert_eq!(
        after - before,
        0,
        "{}: allocations on the loop path",
        arm.name
    );
}

#[test]
fn tick_and_setpoint_intake_do_not_allocate() {
    // The counter is live: a deliberate allocation is seen.
    let before = CountingAllocator::this_thread();
    let probe = std::hint::black_box(vec![1u8; 16]);
    assert!(CountingAllocator::this_thread() > before);
    drop(probe);
    tick_and_setpoint_intake(&baxter());
    tick_and_setpoint_intake(&ur5());
    tick_and_setpoint_intake(&three_joint());
}

/// In-process ports on a simulated clock around the toy plant: a reset and a timing-counter
/// reset every 500 ticks, a setpoint 3 ticks ahead each tick while streaming, a controlled
/// stop's hold while not; every replay entry drained in the bookkeeping phase.
struct ToyPorts<'a, const N: usize> {
    arm: &'a Arm<N>,
    plant: ToyPlant<N>,
    now_ns: u64,
    stream: bool,
    until_tick: u64,
    entries: u64,
}

impl<const N: usize> TickPorts<N, LoopCore<N>> for ToyPorts<'_, N> {
    fn now_ns(&self) -> u64 {
        self.now_ns
    }
    fn wait(&mut self, deadline_ns: u64, warm: &dyn Fn()) -> u64 {
        warm();
        self.now_ns = deadline_ns;
        deadline_ns
    }
    fn read_requests(&mut self, tick: u64, door: &mut Door<'_, N, LoopCore<N>>) -> Requests {
        if tick.is_multiple_of(500) {
            door.apply(LoopInput::Reset);
            door.apply(LoopInput::ResetTimingCounters);
        }
        if self.stream {
            Requests::Run
        } else {
            Requests::Stopping
        }
    }
    fn read_plant(&mut self) -> Option<PlantSample<N>> {
        Some(self.plant.sample())
    }
    fn read_setpoints(&mut self, tick: u64, door: &mut Door<'_, N, LoopCore<N>>) {
        door.apply(LoopInput::Setpoint {
            due_tick: tick + 3,
            reference: near_neutral(self.arm, tick),
            last_of_motion: false,
            now_tick: tick,
        });
    }
    fn publish(&mut self, out: &TickOutput<N>) -> Option<u64> {
        self.plant.step(&out.tau_nm, out.brake);
        out.publish.then_some(self.now_ns)
    }
    fn await_answer(&mut self, _sent_at_ns: u64, _published_ns: u64) -> Option<u64> {
        Some(0)
    }
    fn bookkeeping(
        &mut self,
        r: &TickReport<'_, N>,
        _core: &LoopCore<N>,
        log: &mut TickLog<N>,
    ) -> Flow {
        self.entries += log.drain().count() as u64 + log.take_dropped();
        if r.tick + 1 >= self.until_tick {
            Flow::Stop
        } else {
            Flow::Continue
        }
    }
    fn next_deadline(&mut self, _deadline_ns: u64, _skipped_periods: u64) -> Flow {
        Flow::Continue
    }
}

/// lfdd's path: the one tick driver, every input through its door (and so `LoopCore::apply`),
/// each answer turned into a replay entry in the log reserved before arming.
fn applying_and_recording<const N: usize>(arm: &Arm<N>) {
    let ports = ToyPorts {
        arm,
        plant: arm.plant(),
        now_ns: 0,
        stream: true,
        until_tick: 600,
        entries: 0,
    };
    let log = TickLog::with_capacity(16);
    let mut driver = TickDriver::new(arm.core(), ports, log, PERIOD_NS, 0);
    let run = |driver: &mut TickDriver<N, LoopCore<N>, ToyPorts<'_, N>>, to, stream| {
        driver.ports_mut().until_tick = to;
        driver.ports_mut().stream = stream;
        driver.run();
    };
    run(&mut driver, 600, true);
    run(&mut driver, 700, false);
    let before = CountingAllocator::this_thread();
    run(&mut driver, 3700, true);
    run(&mut driver, 4000, false);
    let after = CountingAllocator::this_thread();
    assert_eq!(
        after - before,
        0,
        "{}: allocations on lfdd's tick driver",
        arm.name
    );
    // Every tick, setpoint, hold and request went through the door into the log.
    let (core, ports) = driver.into_parts();
    assert_eq!(core.counters().ticks, 3999, "{}", arm.name);
    assert!(
        ports.entries > 2 * 3999,
        "{}: {} entries",
        arm.name,
        ports.entries
    );
}

#[test]
fn applying_and_recording_inputs_do_not_allocate() {
    applying_and_recording(&baxter());
    applying_and_recording(&ur5());
    applying_and_recording(&three_joint());
}
