//! Replays the committed fuzzing corpora (`fuzz/corpus/<target>/`, minimised by `cargo fuzz
//! cmin`) through the functions the fuzz targets call, so that the ordinary test command keeps
//! every input the fuzzer found interesting (and every past finding, kept as
//! `fuzz/corpus/<target>/finding-*`) passing, without nightly Rust or libFuzzer.

use std::path::PathBuf;

fn replay(target: &str, f: fn(&[u8])) {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/corpus")
        .join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("corpus {}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "corpus {} is empty", dir.display());
    for p in &files {
        let data = std::fs::read(p).unwrap();
        let r = std::panic::catch_unwind(|| f(&data));
        assert!(r.is_ok(), "{target}: corpus file {} fails", p.display());
    }
}

#[test]
fn scenario_corpus() {
    replay("scenario", ptc::fuzz::scenario);
}

#[test]
fn urdf_corpus() {
    replay("urdf", ptc::fuzz::urdf);
}

#[test]
fn disturbance_csv_corpus() {
    replay("disturbance_csv", ptc::fuzz::disturbance_csv);
}

#[test]
fn reference_json_corpus() {
    replay("reference_json", ptc::fuzz::reference_json);
}
