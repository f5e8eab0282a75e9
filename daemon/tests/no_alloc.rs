//! The loop core's tick and setpoint intake allocate nothing after warm-up.

mod common;

use common::{PERIOD_NS, ToyPlant, core, neutral};
use lfd_daemon::Reference;

use lfd_rt::alloc_count::CountingAllocator;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn tick_and_setpoint_intake_do_not_allocate() {
    let mut core = core();
    let mut plant = ToyPlant::new(neutral());
    let mut k = 0u64;
    let run = |core: &mut lfd_daemon::core::LoopCore,
               plant: &mut ToyPlant,
               n: u64,
               stream: bool,
               k: &mut u64| {
        for _ in 0..n {
            *k += 1;
            if stream {
                let mut r = Reference::at_rest(neutral());
                r.q_rad[5] += 0.001 * ((*k % 100) as f64 / 100.0);
                let _ = core.offer_setpoint(*k + 3, r, false, *k);
            }
            let out = core.tick(*k, *k * PERIOD_NS, Some(&plant.sample()), false);
            plant.step(&out.tau_nm, out.brake);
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
        let _ = core.tick(k, k * PERIOD_NS, None, false);
    }
    let after = CountingAllocator::this_thread();
    assert_eq!(after - before, 0, "allocations on the loop path");
}
