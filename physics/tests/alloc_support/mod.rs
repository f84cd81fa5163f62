//! The counting global allocator of the allocation tests: counts the allocations of the
//! threads marked counted, and only theirs. The test harness runs other tests (and records the
//! running ones in a map on its main thread) in the same process at unpredictable moments, so
//! a process-wide count failed at random; counting marked threads only measures the code under
//! test.

#![allow(dead_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

/// Allocations made by the counted threads.
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    /// Whether this thread's allocations are counted. A const-initialised `Cell` needs no
    /// allocation and no destructor, so the allocator may read it.
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

fn count_allocation() {
    // `try_with`: the slot is gone while a thread is being torn down
    if COUNTED.try_with(Cell::get).unwrap_or(false) {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
    }
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count_allocation();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count_allocation();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Marks the current thread counted or not.
pub fn set_counted(on: bool) {
    COUNTED.with(|c| c.set(on));
}

/// Allocations made while `f` runs, by this thread and by the threads already marked counted.
pub fn count<R>(f: impl FnOnce() -> R) -> (usize, R) {
    set_counted(true);
    let before = ALLOCATIONS.load(Ordering::Relaxed);
    let r = f();
    let n = ALLOCATIONS.load(Ordering::Relaxed) - before;
    set_counted(false);
    (n, r)
}

/// Panics unless an allocation on this thread is counted (so a zero count means something).
pub fn assert_counter_works() {
    let (n, b) = count(|| std::hint::black_box(Box::new([0u8; 64])));
    drop(b);
    assert!(n >= 1, "the counting allocator missed an allocation");
}
