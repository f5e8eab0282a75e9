//! Stepping the plant never allocates (counting global allocator).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use common::{SplitMix64, baxter_left};
use lfd_sim::{Plant, PlantParams};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards to the system allocator, only counting calls.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn stepping_is_allocation_free() {
    let mut plant = Plant::new(&baxter_left(), &PlantParams::default()).unwrap();
    let mut rng = SplitMix64(5);
    let torques: Vec<_> = (0..2000).map(|_| rng.torque(20.0)).collect();
    plant.step(&torques[0], 1e-3).unwrap(); // warm-up

    let before = ALLOCATIONS.load(Ordering::SeqCst);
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
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0, "allocations while stepping");
}
