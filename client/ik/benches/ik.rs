//! Criterion benches of the IK, one group per robot preset (lfd-testkit's `presets`:
//! `baxter-left/solve_cold_...`, `ur5/joint_velocity`, ...). Targets on
//! Baxter's left arm: cold solve under TRAC-IK's protocol faster than its 0.43 ms mean;
//! warm-started streaming solve (1 mm step) ≤ 20 µs. The success-rate table is printed by
//! the `trac_ik_protocol` example.
//!
//! `cargo bench -p lfd-ik --bench ik -- --warm-up-time 1 --measurement-time 3` (append a
//! preset name, e.g. `panda/`, to run one group).

use lfd_testkit::presets;

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use lfd_ik::{IkParams, IkSolver, SplitMix64};
use lfd_model::ArmModel;
use nalgebra::{Isometry3, Translation3, Vector6};
use presets::for_each_preset;

/// Smallest singular value of the Jacobian, from the 6×6 `J Jᵀ` (no bounds on `N` needed).
fn sigma_min<const N: usize>(m: &ArmModel<N>, q: &nalgebra::SVector<f64, N>) -> f64 {
    let j = m.jacobian(q);
    (j * j.transpose())
        .symmetric_eigenvalues()
        .min()
        .max(0.0)
        .sqrt()
}

fn bench_preset<const N: usize>(c: &mut Criterion, name: &str) {
    let model: ArmModel<N> = presets::preset(name).model();
    let mut cold = IkSolver::new(model.clone(), IkParams::cold_start()).expect("params valid");
    let mut rng = SplitMix64::new(99);
    // TRAC-IK protocol: FK of uniformly random joint vectors, seed at mid-range; the
    // solver cycles through 1000 such targets.
    let targets: Vec<_> = (0..1000)
        .map(|_| model.fk(&cold.random_configuration(&mut rng)))
        .collect();
    let seed = cold.mid_range_rad();
    let mut g = c.benchmark_group(name);
    let mut k = 0;
    g.bench_function("solve_cold_mid_range_seed_tol_1e-5", |b| {
        b.iter(|| {
            k = (k + 1) % targets.len();
            let _ = black_box(cold.solve(black_box(&targets[k]), &seed));
        })
    });

    // Streaming: 1 mm step from configurations away from singularities.
    let mut warm = IkSolver::new(model.clone(), IkParams::streaming()).expect("params valid");
    let mut steps = Vec::new();
    while steps.len() < 1000 {
        let q0 = warm.random_configuration(&mut rng);
        if sigma_min(&model, &q0) < 0.02 {
            continue;
        }
        let pose = model.fk(&q0);
        let target = Isometry3::from_parts(
            Translation3::from(pose.translation.vector + lfd_ik::unit_vector(&mut rng) * 1e-3),
            pose.rotation,
        );
        steps.push((q0, target));
    }
    let mut k = 0;
    g.bench_function("solve_warm_1mm_step_tol_1e-9", |b| {
        b.iter(|| {
            k = (k + 1) % steps.len();
            let (q0, t) = &steps[k];
            let _ = black_box(warm.solve_warm(black_box(t), q0));
        })
    });

    let q = steps[0].0;
    let xdot = Vector6::new(0.1, -0.2, 0.05, 0.3, 0.0, -0.1);
    let xddot = Vector6::new(0.5, 0.2, -0.3, 0.1, 0.4, 0.0);
    let qdot = warm.joint_velocity(&q, &xdot);
    g.bench_function("joint_velocity", |b| {
        b.iter(|| warm.joint_velocity(black_box(&q), black_box(&xdot)))
    });
    g.bench_function("joint_acceleration", |b| {
        b.iter(|| warm.joint_acceleration(black_box(&q), black_box(&qdot), black_box(&xddot)))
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
