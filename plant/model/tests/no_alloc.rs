//! The per-tick functions never touch the heap: a counting global allocator sees zero
//! allocations while they run (counted per thread, so parallel tests do not interfere).

mod common;

use common::Sample;
use nalgebra::{Matrix3, SVector, Vector3};

use lfd_rt::alloc_count::CountingAllocator;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn allocations_during(f: impl FnOnce()) -> u64 {
    let before = CountingAllocator::this_thread();
    f();
    CountingAllocator::this_thread() - before
}

#[test]
fn per_tick_functions_do_not_allocate() {
    let mut model = common::baxter_left();
    let mut rng = common::SplitMix64::new(31);
    let q = rng.config(&model);
    let v: SVector<f64, 7> = rng.vector(1.0);
    let a: SVector<f64, 7> = rng.vector(1.0);
    // The counter must see allocations at all, or the test proves nothing.
    assert!(allocations_during(|| drop(std::hint::black_box(vec![1u8; 16]))) > 0);
    let n = allocations_during(|| {
        let tau = model.rnea(&q, &v, &a);
        std::hint::black_box(model.gravity(&q));
        std::hint::black_box(model.coriolis_torque(&q, &v));
        std::hint::black_box(model.bias_torque(&q, &v));
        std::hint::black_box(model.mass_matrix(&q));
        std::hint::black_box(model.coriolis_matrix(&q, &v));
        std::hint::black_box(model.forward_dynamics(&q, &v, &tau));
        std::hint::black_box(model.forward_dynamics_ext(&q, &v, &tau, &a));
        std::hint::black_box(model.solve_mass_matrix(&q, &tau));
        std::hint::black_box(model.fk(&q));
        std::hint::black_box(model.jacobian(&q));
        std::hint::black_box(model.fk_jacobian(&q));
        std::hint::black_box(model.jdot_qdot(&q, &v));
        std::hint::black_box(model.kinetic_energy(&q, &v));
        std::hint::black_box(model.potential_energy(&q));
        // Mutations on valid values too (the plant may change the payload at run time).
        model
            .add_payload(
                0.5,
                Vector3::new(0.0, 0.0, 0.05),
                Matrix3::from_diagonal_element(1e-3),
            )
            .unwrap();
        model.scale_body_mass(3, 1.01).unwrap();
        model
            .offset_body_com(2, Vector3::new(0.001, 0.0, 0.0))
            .unwrap();
    });
    assert_eq!(n, 0, "{n} heap allocations in the per-tick functions");
}
