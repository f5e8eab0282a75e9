//! Criterion benches of the per-tick model functions on Baxter's left arm. Targets
//! (Pinocchio 4.1, C++ -O3, same machine): RNEA 1.0 µs, CRBA 0.45 µs, ABA 2.1 µs,
//! FK 0.29 µs, frame Jacobian 0.45 µs.
//!
//! `cargo bench -p lfd-model --bench dynamics -- --warm-up-time 1 --measurement-time 3`

use std::hint::black_box;
use std::path::PathBuf;

use criterion::{Criterion, criterion_group, criterion_main};
use lfd_model::{ArmSpec, BaxterArm};
use nalgebra::SVector;

fn model() -> BaxterArm {
    let path =
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../config/robots/baxter/baxter.urdf");
    BaxterArm::from_urdf_file(&path, &ArmSpec::baxter_left()).expect("Baxter URDF loads")
}

fn bench(c: &mut Criterion) {
    let m = model();
    let q = SVector::<f64, 7>::from_column_slice(&[0.3, -0.5, 0.2, 1.0, -0.4, 0.8, 0.1]);
    let v = SVector::<f64, 7>::from_element(0.1);
    let a = SVector::<f64, 7>::from_element(0.2);
    let tau = m.rnea(&q, &v, &a);
    c.bench_function("rnea", |b| {
        b.iter(|| m.rnea(black_box(&q), black_box(&v), black_box(&a)))
    });
    c.bench_function("gravity", |b| b.iter(|| m.gravity(black_box(&q))));
    c.bench_function("mass_matrix_crba", |b| {
        b.iter(|| m.mass_matrix(black_box(&q)))
    });
    c.bench_function("forward_dynamics_crba_cholesky", |b| {
        b.iter(|| m.forward_dynamics(black_box(&q), black_box(&v), black_box(&tau)))
    });
    c.bench_function("coriolis_matrix", |b| {
        b.iter(|| m.coriolis_matrix(black_box(&q), black_box(&v)))
    });
    c.bench_function("fk", |b| b.iter(|| m.fk(black_box(&q))));
    c.bench_function("fk_jacobian", |b| b.iter(|| m.fk_jacobian(black_box(&q))));
    c.bench_function("jdot_qdot", |b| {
        b.iter(|| m.jdot_qdot(black_box(&q), black_box(&v)))
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
