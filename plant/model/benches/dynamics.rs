//! Criterion benches of the per-tick model functions, one group per robot preset
//! (`tests/common/presets.rs`: `baxter-left/rnea`, `panda/fk`, ...). Targets on Baxter's
//! left arm (Pinocchio 4.1, C++ -O3, same machine): RNEA 1.0 µs, CRBA 0.45 µs, ABA 2.1 µs,
//! FK 0.29 µs, frame Jacobian 0.45 µs.
//!
//! `cargo bench -p lfd-model --bench dynamics -- --warm-up-time 1 --measurement-time 3`
//! (append a preset name, e.g. `panda/`, to run one group).

#[path = "../tests/common/mod.rs"]
mod common;

use std::hint::black_box;

use common::presets::{self, for_each_preset};
use common::{Sample, SplitMix64};
use criterion::{Criterion, criterion_group, criterion_main};
use lfd_model::ArmModel;
use nalgebra::SVector;

/// Every function at one state drawn within the preset's joint limits (the same seed for
/// every preset; the timings do not depend on the values).
fn bench_preset<const N: usize>(c: &mut Criterion, name: &str) {
    let m: ArmModel<N> = presets::preset(name).model();
    let mut rng = SplitMix64::new(7);
    let q = rng.config(&m);
    let v: SVector<f64, N> = rng.vector(2.0);
    let a: SVector<f64, N> = rng.vector(2.0);
    let tau = m.rnea(&q, &v, &a);
    let mut g = c.benchmark_group(name);
    g.bench_function("rnea", |b| {
        b.iter(|| m.rnea(black_box(&q), black_box(&v), black_box(&a)))
    });
    g.bench_function("gravity", |b| b.iter(|| m.gravity(black_box(&q))));
    g.bench_function("mass_matrix_crba", |b| {
        b.iter(|| m.mass_matrix(black_box(&q)))
    });
    g.bench_function("forward_dynamics_crba_cholesky", |b| {
        b.iter(|| m.forward_dynamics(black_box(&q), black_box(&v), black_box(&tau)))
    });
    g.bench_function("coriolis_matrix", |b| {
        b.iter(|| m.coriolis_matrix(black_box(&q), black_box(&v)))
    });
    g.bench_function("fk", |b| b.iter(|| m.fk(black_box(&q))));
    g.bench_function("fk_jacobian", |b| b.iter(|| m.fk_jacobian(black_box(&q))));
    g.bench_function("jdot_qdot", |b| {
        b.iter(|| m.jdot_qdot(black_box(&q), black_box(&v)))
    });
    g.finish();
}

fn bench(c: &mut Criterion) {
    macro_rules! preset_bench {
        ($id:ident, $n:literal, $name:literal) => {
            bench_preset::<$n>(c, $name)
        };
    }
    for_each_preset!(preset_bench);
}

criterion_group!(benches, bench);
criterion_main!(benches);
