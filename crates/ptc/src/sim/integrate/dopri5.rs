//! placeholder
/// Dormand–Prince 5(4).
pub struct Dopri5;
