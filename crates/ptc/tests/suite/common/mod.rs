//! Shared test fixtures: a counting global allocator and the paper's example (Section IV-B).
//!
//! The counting allocator is the test binary's global allocator (`main.rs`); it counts per thread,
//! so tests running in parallel do not disturb each other's counts.
#![allow(dead_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

// ---------------------------------------------------------------- allocation counting

/// The system allocator, counting allocations (and reallocations) per thread, so that tests
/// running in parallel do not disturb each other's counts.
pub struct CountingAlloc;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

fn bump() {
    // `try_with`: the allocator is also called while thread-local storage is torn down
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        System.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        bump();
        System.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        System.realloc(ptr, layout, new_size)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
}

/// Allocations made on this thread so far (0 unless [`CountingAlloc`] is the global allocator).
pub fn allocations() -> usize {
    ALLOCS.with(|c| c.get())
}

/// The number of allocations `f` makes on this thread.
pub fn count<F: FnMut()>(mut f: F) -> usize {
    let before = allocations();
    f();
    allocations() - before
}

// ---------------------------------------------------------------- the paper's example

// The cases of the benches and the profiling examples, the paper's ITC and PTC among them.
#[path = "../../../benches/fixtures/mod.rs"]
pub mod fixtures;
// (not every test file uses all of them)
#[allow(unused_imports)]
pub use fixtures::{paper_itc, paper_ptc_with as paper_ptc, DEG};

/// The paper's goal `q_d = [90°, 0]`.
pub const GOAL: [f64; 2] = [90.0 * DEG, 0.0];

/// A count of finished runs that one run can wait on: for the tests that a study lets an idle
/// thread take every run not yet started while another thread is held in one run.
#[derive(Default)]
pub struct Finished {
    count: std::sync::Mutex<usize>,
    changed: std::sync::Condvar,
}

impl Finished {
    /// Counts one finished run.
    pub fn add(&self) {
        *self.count.lock().unwrap() += 1;
        self.changed.notify_all();
    }

    /// Waits until at least `n` runs have finished, or 60 s have passed; whether they did.
    pub fn wait_for(&self, n: usize) -> bool {
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
        let mut count = self.count.lock().unwrap();
        while *count < n {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            if left.is_zero() {
                return false;
            }
            count = self.changed.wait_timeout(count, left).unwrap().0;
        }
        true
    }
}
