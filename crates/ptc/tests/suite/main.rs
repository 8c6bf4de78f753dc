//! The library's integration tests, one module per subject, built as one test binary: the
//! library's generic code (integrators, controllers, models) is compiled and linked once instead
//! of once per file. `cargo test -p ptc --test suite <module>::` runs one subject.

mod common;

// Counts allocations per thread for the tests that check that the hot paths do not allocate.
#[global_allocator]
static ALLOC: common::CountingAlloc = common::CountingAlloc;

mod alloc;
mod control;
mod design;
mod error_paths;
mod errors;
mod failures;
mod fixed;
mod fuzz_corpus;
mod integrate;
mod k1_maps;
mod mapping;
mod obstacles;
mod plant;
mod reliability;
mod sampled;
mod scenario;
mod simulation;
mod sweep;
mod urdf_reference;
mod user_model;
