//! The loop core allocates nothing after warm-up: its tick, its dry run (`warm`), its setpoint
//! intake, and the apply-and-record path lfdd drives it through — on Baxter's 7 joints, the
//! UR5's 6 and a synthetic 3-joint arm.

mod common;

use common::{Arm, PERIOD_NS, ToyPlant, baxter, three_joint, ur5};
use lfd_loop::replay::{EntryCounter, LogEntry};
use lfd_loop::{LoopCore, LoopEffect, LoopInput, Reference};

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
                    let _ = core.offer_setpoint(*k + 3, near_neutral(arm, *k), false, *k);
                }
                let out = core.tick(*k, Some(&plant.sample()), false);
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
        let _ = core.tick(k, None, false);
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

/// lfdd's path: every input through `LoopCore::apply`, each answer turned into a replay entry
/// in a buffer reserved before arming.
fn applying_and_recording<const N: usize>(arm: &Arm<N>) {
    let mut core = arm.core();
    let mut plant = arm.plant();
    let mut counter = EntryCounter::default();
    let mut entries: Vec<LogEntry<N>> = Vec::with_capacity(16);
    let mut run = |core: &mut LoopCore<N>, from: u64, to: u64, stream: bool| {
        for k in from..to {
            entries.clear();
            let mut apply = |core: &mut LoopCore<N>, input: LoopInput<N>| {
                let effect = core.apply(&input);
                entries.push(counter.entry(input, core.recorded(&effect)));
                effect
            };
            if k % 500 == 0 {
                apply(core, LoopInput::Reset);
                apply(core, LoopInput::ResetTimingCounters);
            }
            if stream {
                apply(
                    core,
                    LoopInput::Setpoint {
                        due_tick: k + 3,
                        reference: near_neutral(arm, k),
                        last_of_motion: false,
                        now_tick: k,
                    },
                );
            } else {
                apply(core, LoopInput::Hold);
            }
            let input = LoopInput::Tick {
                tick: k,
                now_ns: k * PERIOD_NS,
                plant: Some(plant.sample()),
                overrun: false,
            };
            if let LoopEffect::Tick(out) = apply(core, input) {
                plant.step(&out.tau_nm, out.brake);
            }
        }
    };
    run(&mut core, 1, 600, true);
    run(&mut core, 600, 700, false);
    let before = CountingAllocator::this_thread();
    run(&mut core, 700, 3700, true);
    run(&mut core, 3700, 4000, false);
    let after = CountingAllocator::this_thread();
    assert_eq!(
        after - before,
        0,
        "{}: allocations on lfdd's apply-and-record path",
        arm.name
    );
}

#[test]
fn applying_and_recording_inputs_do_not_allocate() {
    applying_and_recording(&baxter());
    applying_and_recording(&ur5());
    applying_and_recording(&three_joint());
}
