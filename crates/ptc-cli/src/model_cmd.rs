//! placeholder
use ptc::plant::urdf::RobotModel;
pub fn describe(_m: &RobotModel) -> String { String::new() }
pub struct CheckReport;
impl std::fmt::Display for CheckReport { fn fmt(&self, _f: &mut std::fmt::Formatter) -> std::fmt::Result { Ok(()) } }
impl CheckReport { pub fn passed(&self, _t: f64) -> bool { false } }
pub fn check(_m: &RobotModel, _p: &std::path::Path, _t: f64) -> anyhow::Result<CheckReport> { anyhow::bail!("todo") }
