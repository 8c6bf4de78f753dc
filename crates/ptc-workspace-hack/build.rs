// Cargo builds the `[build-dependencies]` (and so unifies their features with the procedural
// macros') only for a package with a build script.
fn main() {}
