//! A counting global allocator for the allocation tests: counts the allocations made by the
//! thread that measures, between `start()` and `stop()`, and no other thread's. The test
//! harness's own threads allocate whenever they like, and a count over every thread made
//! `blocks_alloc` flaky (4 allocations on a busy machine:
//! `regression_blocks_alloc_counted_the_harness_threads`). Counts are per thread too, so
//! tests of one binary running in parallel do not disturb each other.

// Each test binary uses the part it needs.
#![allow(dead_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

pub struct Counting;

thread_local! {
    // const-initialised: reading them never allocates (the allocator itself reads them).
    static COUNTING_HERE: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
    static DEALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count(counter: &'static std::thread::LocalKey<Cell<usize>>) {
    // try_with: during thread teardown the slots may be gone; nothing is measured then.
    if COUNTING_HERE.try_with(Cell::get).unwrap_or(false) {
        let _ = counter.try_with(|c| c.set(c.get() + 1));
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count(&ALLOCATIONS);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        count(&DEALLOCATIONS);
        // SAFETY: forwarded unchanged to the system allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
}

/// Count this thread's allocations and deallocations from now on (counts accumulate over
/// start/stop windows until `reset`).
pub fn start() {
    COUNTING_HERE.with(|c| c.set(true));
}

/// Stop counting on this thread.
pub fn stop() {
    COUNTING_HERE.with(|c| c.set(false));
}

/// Zero this thread's counts.
pub fn reset() {
    ALLOCATIONS.with(|c| c.set(0));
    DEALLOCATIONS.with(|c| c.set(0));
}

/// Allocations this thread made while counting.
pub fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

/// Deallocations this thread made while counting.
pub fn deallocations() -> usize {
    DEALLOCATIONS.with(Cell::get)
}
