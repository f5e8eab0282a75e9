//! Stepping the plant never allocates (counting global allocator), on every arm of `common`.

mod common;

use common::{Arm, Sample, SplitMix64};
use lfd_sim::Plant;

use lfd_rt::alloc_count::CountingAllocator;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

on_every_arm!(stepping_is_allocation_free);

/// Steps (plain and prepared), brakes and releases, counting this thread's allocations.
fn stepping_is_allocation_free<const N: usize>(arm: &Arm<N>) {
    let mut plant = Plant::new(&arm.nominal, &arm.params).unwrap();
    let mut rng = SplitMix64::new(5);
    let effort = arm.effort_nm();
    let torques: Vec<_> = (0..2000).map(|_| rng.torque(&effort, 0.05)).collect();
    plant.step(&torques[0], 1e-3).unwrap(); // warm-up

    let before = CountingAllocator::this_thread();
    for (k, tau) in torques.iter().enumerate() {
        if k == 1000 {
            plant.set_brake(true);
        }
        if k == 1500 {
            plant.set_brake(false);
        }
        let g = plant.true_model().gravity(plant.q());
        if k % 2 == 0 {
            plant.prepare(1e-3);
        }
        plant.step(&(g + tau), 1e-3).unwrap();
        std::hint::black_box(plant.q());
    }
    let after = CountingAllocator::this_thread();
    assert_eq!(
        after - before,
        0,
        "{}: allocations while stepping",
        arm.name
    );
}
