//! A counting global allocator: the proof that a real-time path allocates nothing after arming
//! is a test that installs it and compares the counts around the path.
//!
//! ```
//! use lfd_rt::alloc_count::CountingAllocator;
//!
//! #[global_allocator]
//! static GLOBAL: CountingAllocator = CountingAllocator;
//!
//! fn main() {
//!     let before = CountingAllocator::this_thread();
//!     let v = std::hint::black_box(vec![1u8; 16]);
//!     assert_eq!(CountingAllocator::this_thread(), before + 1);
//!     drop(v);
//!
//!     let before = CountingAllocator::this_thread();
//!     let x = std::hint::black_box(2.0f64).sqrt() * 3.0; // the path under test
//!     assert_eq!(CountingAllocator::this_thread(), before, "{x}");
//!     assert!(CountingAllocator::total() >= CountingAllocator::this_thread());
//! }
//! ```
//!
//! Every `alloc` and `realloc` (`alloc_zeroed` goes through `alloc`) is counted twice: in a
//! process-wide total and in a counter of the calling thread, so a test can watch one thread
//! while the test harness's other threads allocate as they please. Freeing is not counted.
//! The counts only move when the allocator is installed as the `#[global_allocator]`.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicU64, Ordering};

static TOTAL: AtomicU64 = AtomicU64::new(0);

thread_local! {
    // `const` initialization: touching it never allocates (which would recurse).
    static THREAD: Cell<u64> = const { Cell::new(0) };
}

/// The system allocator, counting allocations per process and per thread.
#[derive(Debug, Clone, Copy, Default)]
pub struct CountingAllocator;

impl CountingAllocator {
    /// Allocations (and reallocations) by every thread of the process so far.
    pub fn total() -> u64 {
        TOTAL.load(Ordering::SeqCst)
    }

    /// Allocations (and reallocations) by the calling thread so far.
    pub fn this_thread() -> u64 {
        THREAD.with(Cell::get)
    }

    fn note() {
        TOTAL.fetch_add(1, Ordering::Relaxed);
        // `try_with`: a thread's locals may already be gone while it is being torn down.
        let _ = THREAD.try_with(|c| c.set(c.get() + 1));
    }
}

// SAFETY: every call is forwarded unchanged to the system allocator; only counters move.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        Self::note();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's (`ptr` came from `System` with `layout`).
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        Self::note();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}
