#![no_main]
//! `ptc::fuzz::reference_json` on every input (see `crates/ptc/src/fuzz.rs`).

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| ptc::fuzz::reference_json(data));
