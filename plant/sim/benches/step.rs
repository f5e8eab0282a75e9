//! One full 1 ms plant step (4 linearly implicit sub-steps with the default parameters).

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
    let mut one = Plant::new(
        &nominal,
        &PlantParams {
            substeps: 1,
            ..PlantParams::default()
        },
    )
    .unwrap();
    c.bench_function("plant_substep", |b| {
        b.iter(|| {
            one.step(std::hint::black_box(&hold), 1e-3).unwrap();
        })
    });
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
