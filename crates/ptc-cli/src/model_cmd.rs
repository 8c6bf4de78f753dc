//! `ptc model`: describe a URDF manipulator and check its dynamics against reference values
//! (e.g. Pinocchio's, in the layout of `reference/*-pinocchio.json`).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};
use ptc::plant::urdf::RobotModel;

/// A human-readable summary: joints in dof order with type, axis and limits; links with mass;
/// total mass and number of degrees of freedom.
pub fn describe(model: &RobotModel) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "robot `{}` (root link `{}`)",
        model.name(),
        model.root_link()
    );
    let _ = writeln!(s, "dof: {}", model.dof());
    let _ = writeln!(s, "joints (dof order):");
    for (i, j) in model.joints().enumerate() {
        let l = j.limits;
        let _ = writeln!(
            s,
            "  {i:>2} {:<24} {:<10} axis [{:+.3} {:+.3} {:+.3}]  limits [{}, {}]  effort {}  velocity {}  ({} -> {})",
            j.name,
            j.joint_type.as_str(),
            j.axis.x,
            j.axis.y,
            j.axis.z,
            l.lower,
            l.upper,
            l.effort,
            l.velocity,
            j.parent,
            j.child
        );
        if let Some(m) = &j.mimic {
            let _ = writeln!(
                s,
                "     mimics `{m}` in the URDF: an independent degree of freedom here; a scenario \
                 needs it locked ([plant] lock)"
            );
        }
    }
    let fixed: Vec<&str> = model
        .all_joints()
        .iter()
        .filter(|j| !j.joint_type.is_moving())
        .map(|j| j.name.as_str())
        .collect();
    if !fixed.is_empty() {
        let _ = writeln!(s, "fixed joints (merged): {}", fixed.join(", "));
    }
    let _ = writeln!(s, "links:");
    for l in model.links() {
        let _ = writeln!(s, "  {:<24} mass {:.6} kg", l.name, l.mass);
    }
    let _ = writeln!(
        s,
        "total mass: {:.6} kg (moving: {:.6} kg)",
        model.total_mass(),
        model.moving_mass()
    );
    s
}

pub use ptc::plant::urdf::reference::CheckReport;
use ptc::plant::urdf::reference::{self, Reference};

/// Compares `model` with the reference values in `reference_json_path` (layout of
/// `reference/panda-pinocchio.json`); see [`reference::check`].
pub fn check(
    model: &RobotModel,
    reference_json_path: impl AsRef<Path>,
    tol: f64,
) -> Result<CheckReport> {
    let path = reference_json_path.as_ref();
    let text = ptc::error::read_input_file(path)
        .with_context(|| format!("cannot read reference `{}`", path.display()))?;
    let r = Reference::from_json_str(&text)
        .with_context(|| format!("in reference `{}`", path.display()))?;
    Ok(reference::check(model, &r, tol)?)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;

    fn reference(file: &str) -> PathBuf {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
            .join("../../reference")
            .join(file)
    }

    #[test]
    fn panda_describes_and_checks() {
        let model = RobotModel::from_urdf_file(reference("panda.urdf")).unwrap();
        let d = describe(&model);
        assert!(d.contains("dof: 9"));
        assert!(d.contains("panda_joint4"));
        assert!(d.contains("prismatic"));
        assert!(d.contains("panda_hand"));
        assert!(d.contains("total mass"));
        let rep = check(&model, reference("panda-pinocchio.json"), 1e-9).unwrap();
        assert_eq!(rep.samples, 20);
        assert!(rep.passed(1e-9), "{rep}");
        assert!(rep.to_string().contains("PASSED"));
        assert!(!rep.passed(0.0) || rep.m == 0.0);
    }

    #[test]
    fn joint_names_must_match() {
        let model = RobotModel::from_urdf_file(reference("panda.urdf"))
            .unwrap()
            .lock_joints(&[("panda_finger_joint1", 0.0), ("panda_finger_joint2", 0.0)])
            .unwrap();
        let e = check(&model, reference("panda-pinocchio.json"), 1e-9).unwrap_err();
        assert!(e.to_string().contains("joint names differ"), "{e}");
        let pendulum =
            RobotModel::from_urdf_file(reference("double_pendulum_simple.urdf")).unwrap();
        let rep = check(&pendulum, reference("double-pendulum-pinocchio.json"), 1e-9).unwrap();
        assert!(rep.passed(1e-9), "{rep}");
    }
}
