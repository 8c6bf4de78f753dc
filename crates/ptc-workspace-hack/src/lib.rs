//! No code: a dependency of the workspace's crates with binaries that turns on, in the crates they
//! share, the features their test builds and the Python package turn on (see `Cargo.toml`).
#![no_std]
