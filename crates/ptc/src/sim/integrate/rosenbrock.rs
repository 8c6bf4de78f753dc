//! placeholder
/// Rodas4.
pub struct Rodas4;
