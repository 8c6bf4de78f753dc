//! Robot models shipped with the library.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

#[cfg(feature = "std")]
use super::RobotModel;
#[cfg(feature = "std")]
use crate::error::{Error, Result};

/// The built-in URDF models: name and text. `panda` is Franka Emika's Panda (7 arm joints and
/// 2 finger joints), `double-pendulum` a planar double pendulum; both are the models of the
/// Pinocchio reference data the dynamics are tested against.
pub const BUILTIN_URDF: &[(&str, &str)] = &[
    ("panda", include_str!("../../../../../reference/panda.urdf")),
    (
        "double-pendulum",
        include_str!("../../../../../reference/double_pendulum_simple.urdf"),
    ),
];

#[cfg(feature = "std")]
impl RobotModel {
    /// A built-in model by name (see [`BUILTIN_URDF`]); in scenario files, `builtin:NAME`.
    pub fn builtin(name: &str) -> Result<Self> {
        let (_, text) = BUILTIN_URDF
            .iter()
            .find(|(n, _)| *n == name)
            .ok_or_else(|| {
                Error::param(
                    "builtin",
                    format!("\"{name}\""),
                    format!(
                        "one of the built-in robots: {}",
                        BUILTIN_URDF
                            .iter()
                            .map(|(n, _)| format!("builtin:{n}"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                )
            })?;
        Self::from_urdf_str(text).map_err(|e| Error::In {
            section: format!("built-in URDF {name}"),
            error: Box::new(e),
        })
    }
}
