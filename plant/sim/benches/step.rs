//! One full 1 ms plant step with the default parameters (also after `prepare`, as the
//! lockstep plant runs it), and with 1 and 4 sub-steps — for Baxter's arm (7 joints), the
//! UR5 (6) and the Panda (7).

#[path = "../tests/common/mod.rs"]
mod common;

use criterion::{Criterion, criterion_group, criterion_main};
use lfd_sim::{JointVector, Plant, PlantParams};

use common::Arm;

fn bench_arm<const N: usize>(c: &mut Criterion, arm: &Arm<N>) {
    let name = arm.name;
    let mut plant = Plant::new(&arm.nominal, &arm.params).unwrap();
    let hold = arm.nominal.gravity(plant.q()) + JointVector::repeat(0.5);
    c.bench_function(&format!("plant_step_1ms_default/{name}"), |b| {
        b.iter(|| {
            plant.step(std::hint::black_box(&hold), 1e-3).unwrap();
        })
    });
    // What the lockstep plant does after the command arrives: the step with its first
    // sub-step prepared while waiting (only `step` is timed).
    let mut ready = Plant::new(&arm.nominal, &arm.params).unwrap();
    c.bench_function(
        &format!("plant_step_1ms_default_after_prepare/{name}"),
        |b| {
            b.iter_custom(|iters| {
                let mut total = std::time::Duration::ZERO;
                for _ in 0..iters {
                    ready.prepare(1e-3);
                    let t0 = std::time::Instant::now();
                    ready.step(std::hint::black_box(&hold), 1e-3).unwrap();
                    total += t0.elapsed();
                }
                total
            })
        },
    );
    for substeps in [1, 4] {
        let params = PlantParams {
            substeps,
            ..arm.params
        };
        let mut plant = Plant::new(&arm.nominal, &params).unwrap();
        c.bench_function(&format!("plant_step_1ms_{substeps}_substeps/{name}"), |b| {
            b.iter(|| {
                plant.step(std::hint::black_box(&hold), 1e-3).unwrap();
            })
        });
    }
}

fn bench_step(c: &mut Criterion) {
    bench_arm(c, &common::baxter());
    bench_arm(c, &common::ur5());
    bench_arm(c, &common::panda());
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
