//! `include/ptc.h` is what cbindgen generates from the crate today.

#[test]
fn the_committed_header_is_current() {
    let dir = env!("CARGO_MANIFEST_DIR");
    let config = cbindgen::Config::from_file(format!("{dir}/cbindgen.toml")).unwrap();
    let mut out = Vec::new();
    cbindgen::Builder::new()
        .with_crate(dir)
        .with_config(config)
        .generate()
        .expect("cbindgen cannot read the crate")
        .write(&mut out);
    let generated = String::from_utf8(out).unwrap();
    let path = format!("{dir}/include/ptc.h");
    if std::env::var_os("PTC_UPDATE_HEADER").is_some() {
        std::fs::write(&path, &generated).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "include/ptc.h is stale: regenerate it with PTC_UPDATE_HEADER=1 cargo test -p ptc-capi --test header"
    );
}
