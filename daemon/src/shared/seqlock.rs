//! Single-writer sequence lock: the loop publishes a `Copy` snapshot without ever waiting;
//! readers (status thread) retry while a write is in progress.

use std::cell::UnsafeCell;
use std::sync::atomic::{fence, AtomicU64, Ordering};

pub struct SeqLock<T: Copy> {
    seq: AtomicU64,
    value: UnsafeCell<T>,
}

// SAFETY: access to `value` is coordinated by `seq`; readers copy out only a consistent
// snapshot (checked by re-reading `seq`), and there is a single writer by contract.
unsafe impl<T: Copy + Send> Sync for SeqLock<T> {}

impl<T: Copy> SeqLock<T> {
    pub fn new(value: T) -> Self {
        Self {
            seq: AtomicU64::new(0),
            value: UnsafeCell::new(value),
        }
    }

    /// Publish a new value. Must only be called from one thread (the loop).
    pub fn write(&self, value: &T) {
        let s = self.seq.load(Ordering::Relaxed);
        self.seq.store(s.wrapping_add(1), Ordering::Relaxed);
        fence(Ordering::Release);
        // SAFETY: single writer; readers detect the concurrent write through `seq`.
        unsafe { std::ptr::write_volatile(self.value.get(), *value) };
        self.seq.store(s.wrapping_add(2), Ordering::Release);
    }

    /// A consistent copy of the latest value.
    pub fn read(&self) -> T {
        loop {
            let s1 = self.seq.load(Ordering::Acquire);
            if s1 & 1 == 1 {
                std::hint::spin_loop();
                continue;
            }
            // SAFETY: may race with a write; the copy is discarded unless `seq` is unchanged.
            let v = unsafe { std::ptr::read_volatile(self.value.get()) };
            fence(Ordering::Acquire);
            if self.seq.load(Ordering::Relaxed) == s1 {
                return v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    #[test]
    fn readers_never_see_torn_values() {
        let lock = Arc::new(SeqLock::new([0u64; 16]));
        let writer = {
            let lock = lock.clone();
            std::thread::spawn(move || {
                for i in 0..200_000u64 {
                    lock.write(&[i; 16]);
                }
            })
        };
        for _ in 0..200_000 {
            let v = lock.read();
            assert!(v.iter().all(|x| *x == v[0]));
        }
        writer.join().unwrap();
    }
}
