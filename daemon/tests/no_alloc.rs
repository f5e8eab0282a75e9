//! The loop core's tick and setpoint intake allocate nothing after warm-up.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicU64, Ordering};

use common::{PERIOD_NS, ToyPlant, core, neutral};
use lfd_daemon::Reference;

struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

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
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    run(&mut core, &mut plant, 3000, true, &mut k);
    run(&mut core, &mut plant, 300, false, &mut k);
    for _ in 0..20 {
        k += 1;
        let _ = core.tick(k, k * PERIOD_NS, None, false);
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0, "allocations on the loop path");
}
