//! Robot models shipped with the binary and URDF loading.

use anyhow::{Context, Result};
use ptc::plant::urdf::RobotModel;
use std::path::Path;

/// The built-in URDFs: name, text.
pub const BUILTIN_URDF: &[(&str, &str)] = &[
    ("panda", include_str!("../../../reference/panda.urdf")),
    (
        "double-pendulum",
        include_str!("../../../reference/double_pendulum_simple.urdf"),
    ),
];

/// Loads `builtin:NAME` or a URDF file (relative paths against `base`).
pub fn load(file: &str, base: &Path) -> Result<RobotModel> {
    if let Some(name) = file.strip_prefix("builtin:") {
        let (_, text) = BUILTIN_URDF
            .iter()
            .find(|(n, _)| *n == name)
            .with_context(|| {
                format!(
                    "no built-in robot `{name}`; available: {}",
                    BUILTIN_URDF
                        .iter()
                        .map(|(n, _)| format!("builtin:{n}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            })?;
        return RobotModel::from_urdf_str(text).with_context(|| format!("in built-in URDF {name}"));
    }
    let path = base.join(file);
    RobotModel::from_urdf_file(&path).with_context(|| format!("in URDF file {}", path.display()))
}
