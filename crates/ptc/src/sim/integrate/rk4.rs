//! placeholder
/// RK4.
pub struct Rk4;
