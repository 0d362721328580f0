//! A fixed pool for the loop thread's small allocations.
//!
//! iceoryx2 0.10's `Publisher::loan_uninit` allocates one small `Rc` per sample (its
//! `ChunkMutSharedState`), so publishing a torque command would reach the system allocator on
//! every cycle. armd installs [`LoopPool`] as the global allocator: on the loop thread (once
//! [`enter_loop`] has been called) allocations up to [`BLOCK`] bytes come from a static,
//! preallocated pool of [`BLOCKS`] blocks (lock-free: one atomic flag per block, no system
//! call, bounded time); everything else, and every other thread, uses the system allocator.
//! A pool block freed on any thread returns to the pool.
//!
//! The counting-allocator test (`daemon/tests/runtime_alloc.rs`) counts the allocations that
//! reach the system allocator on the loop thread in steady state (zero) and, separately, the
//! pool allocations (one per cycle, from iceoryx2).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::{Cell, UnsafeCell};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Largest allocation served from the pool, bytes.
pub const BLOCK: usize = 256;
/// Blocks in the pool.
pub const BLOCKS: usize = 64;

#[repr(C, align(64))]
struct Blocks(UnsafeCell<[[u8; BLOCK]; BLOCKS]>);

// SAFETY: each block is handed to at most one owner at a time, guarded by `USED`.
unsafe impl Sync for Blocks {}

static POOL: Blocks = Blocks(UnsafeCell::new([[0; BLOCK]; BLOCKS]));
static USED: [AtomicBool; BLOCKS] = [const { AtomicBool::new(false) }; BLOCKS];
static POOL_ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

thread_local! {
    static ON_LOOP: Cell<bool> = const { Cell::new(false) };
}

/// Mark the calling thread as the loop thread (call after setup, before the first cycle).
pub fn enter_loop() {
    ON_LOOP.with(|c| c.set(true));
}

/// Unmark it (before teardown, whose allocations are long-lived or large).
pub fn leave_loop() {
    ON_LOOP.with(|c| c.set(false));
}

/// Allocations served from the pool since start.
pub fn pool_allocations() -> u64 {
    POOL_ALLOCATIONS.load(Ordering::Relaxed)
}

fn base() -> usize {
    POOL.0.get() as usize
}

/// A pool block for `layout`, if the caller is the loop thread and one is free.
pub fn try_alloc(layout: Layout) -> Option<*mut u8> {
    if layout.size() > BLOCK || layout.align() > 64 || !ON_LOOP.with(|c| c.get()) {
        return None;
    }
    for (i, used) in USED.iter().enumerate() {
        if used
            .compare_exchange(false, true, Ordering::Acquire, Ordering::Relaxed)
            .is_ok()
        {
            POOL_ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
            return Some((base() + i * BLOCK) as *mut u8);
        }
    }
    None
}

/// Return `ptr` to the pool if it is a pool block; false otherwise.
pub fn try_dealloc(ptr: *mut u8) -> bool {
    let p = ptr as usize;
    let b = base();
    if p < b || p >= b + BLOCK * BLOCKS {
        return false;
    }
    USED[(p - b) / BLOCK].store(false, Ordering::Release);
    true
}

/// The global allocator of the armd binary.
pub struct LoopPool;

unsafe impl GlobalAlloc for LoopPool {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        match try_alloc(layout) {
            Some(p) => p,
            None => unsafe { System.alloc(layout) },
        }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        if !try_dealloc(ptr) {
            unsafe { System.dealloc(ptr, layout) }
        }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let from_pool = {
            let p = ptr as usize;
            p >= base() && p < base() + BLOCK * BLOCKS
        };
        if !from_pool {
            return unsafe { System.realloc(ptr, layout, new_size) };
        }
        if new_size <= BLOCK {
            return ptr;
        }
        // Grow out of the pool.
        let new_layout = unsafe { Layout::from_size_align_unchecked(new_size, layout.align()) };
        let new = unsafe { System.alloc(new_layout) };
        if !new.is_null() {
            unsafe { std::ptr::copy_nonoverlapping(ptr, new, layout.size().min(new_size)) };
            try_dealloc(ptr);
        }
        new
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn serves_only_the_loop_thread_and_recycles() {
        let l = Layout::from_size_align(48, 8).unwrap();
        assert!(try_alloc(l).is_none(), "not on the loop thread yet");
        enter_loop();
        let a = try_alloc(l).unwrap();
        let b = try_alloc(l).unwrap();
        assert_ne!(a, b);
        assert!(try_dealloc(a));
        assert!(try_dealloc(b));
        assert!(try_alloc(Layout::from_size_align(BLOCK + 1, 8).unwrap()).is_none());
        leave_loop();
        let mut x = 0u8;
        assert!(!try_dealloc(&mut x));
    }
}
