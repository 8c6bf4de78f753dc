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
