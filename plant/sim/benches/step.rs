//! One full 1 ms plant step with the default parameters (also after `prepare`, as the
//! lockstep plant runs it), and with 1 and 4 sub-steps.

use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use lfd_model::{ArmSpec, BaxterArm};
use lfd_sim::{JointVector, Plant, PlantParams};

fn bench_step(c: &mut Criterion) {
    let urdf =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../config/robots/baxter/baxter.urdf");
    let nominal = BaxterArm::from_urdf_file(&urdf, &ArmSpec::baxter_left()).unwrap();
    let mut plant = Plant::new(&nominal, &PlantParams::default()).unwrap();
    let hold = nominal.gravity(plant.q()) + JointVector::repeat(0.5);
    c.bench_function("plant_step_1ms_default", |b| {
        b.iter(|| {
            plant.step(std::hint::black_box(&hold), 1e-3).unwrap();
        })
    });
    // What the lockstep plant does after the command arrives: the step with its first
    // sub-step prepared while waiting (only `step` is timed).
    let mut ready = Plant::new(&nominal, &PlantParams::default()).unwrap();
    c.bench_function("plant_step_1ms_default_after_prepare", |b| {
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
    });
    for substeps in [1, 4] {
        let mut plant = Plant::new(
            &nominal,
            &PlantParams {
                substeps,
                ..PlantParams::default()
            },
        )
        .unwrap();
        c.bench_function(&format!("plant_step_1ms_{substeps}_substeps"), |b| {
            b.iter(|| {
                plant.step(std::hint::black_box(&hold), 1e-3).unwrap();
            })
        });
    }
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
