//! One tick of the loop core as lfdd runs it — a setpoint offered, then the tick — with and
//! without turning each input into a replay entry, interleaved by criterion in one run: what
//! recording adds to the loop thread's own work (the channel send and the file are elsewhere).
//! On Baxter's 7 joints and the UR5's 6.
//! `cargo bench -p lfd-loop --bench core`

// The tests' arms and their loop cores.
#[path = "../tests/common/mod.rs"]
mod common;

use common::Arm;
use criterion::{Criterion, criterion_group, criterion_main};
use lfd_loop::replay::{EntryCounter, LogEntry};
use lfd_loop::{LoopCore, LoopInput, PlantSample, Reference};
use std::hint::black_box;

fn core<const N: usize>(arm: &Arm<N>) -> LoopCore<N> {
    // The arm here follows the reference by construction, so the update law would integrate a
    // constant offset into saturation; eq. 44 off keeps every timed tick in tracking (the
    // CMAC is still evaluated).
    let mut params = arm.params;
    params.controller.learning = false;
    LoopCore::new(params).unwrap()
}

/// The inputs of tick `k`: a setpoint 3 ticks ahead (the moved joint oscillating by 2 mrad),
/// then the tick with the arm 1 mrad off the reference.
fn inputs<const N: usize>(arm: &Arm<N>, k: u64) -> [LoopInput<N>; 2] {
    let wave = |t: u64| 0.002 * (1.0 - ((t % 400) as f64 / 200.0 - 1.0).abs());
    let mut r = Reference::at_rest(arm.neutral);
    r.q_rad[arm.moved] += wave(k + 3);
    let mut q = arm.neutral;
    q[arm.moved] += wave(k) + 1e-3;
    [
        LoopInput::Setpoint {
            due_tick: k + 3,
            reference: r,
            last_of_motion: false,
            now_tick: k,
        },
        LoopInput::Tick {
            tick: k,
            now_ns: k * common::PERIOD_NS,
            plant: Some(PlantSample {
                q_rad: q,
                qdot_rad_s: nalgebra::SVector::zeros(),
            }),
            overrun: false,
        },
    ]
}

fn bench_arm<const N: usize>(c: &mut Criterion, arm: &Arm<N>) {
    let mut group = c.benchmark_group(format!("loop_core_tick_{}", arm.name));
    for record in [false, true] {
        let mut core = core(arm);
        let mut counter = EntryCounter::default();
        let mut entries: Vec<LogEntry<N>> = Vec::with_capacity(8);
        let mut k = 0u64;
        // Past waiting and the first hold, into tracking.
        for _ in 0..100 {
            k += 1;
            for i in inputs(arm, k) {
                core.apply(&i);
            }
        }
        assert_eq!(
            core.state(),
            lfd_loop::DaemonState::Tracking,
            "{}: {:?} {:?}",
            arm.name,
            core.safety().reason(),
            core.counters()
        );
        let name = if record { "apply_and_record" } else { "apply" };
        group.bench_function(name, |b| {
            b.iter(|| {
                k += 1;
                entries.clear();
                for input in inputs(arm, k) {
                    let effect = core.apply(black_box(&input));
                    if record {
                        entries.push(counter.entry(input, core.recorded(&effect)));
                    }
                    black_box(&effect);
                }
                black_box(&entries);
            })
        });
        // Still tracking: every timed tick ran the controller.
        assert_eq!(core.state(), lfd_loop::DaemonState::Tracking);
    }
    group.finish();
}

fn bench(c: &mut Criterion) {
    bench_arm(c, &common::baxter());
    bench_arm(c, &common::ur5());
}

criterion_group!(benches, bench);
criterion_main!(benches);
