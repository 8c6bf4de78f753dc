//! `ptc model`: describe a URDF manipulator and check its dynamics against reference values
//! (e.g. Pinocchio's, in the layout of `reference/*-pinocchio.json`).

use std::fmt;
use std::fmt::Write as _;
use std::path::Path;

use anyhow::{bail, Context, Result};
use ptc::plant::urdf::nalgebra::{self, DMatrix, DVector};
use ptc::plant::urdf::{Robot, RobotModel};
use ptc::plant::EulerLagrange;
use serde::Deserialize;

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

#[derive(Deserialize)]
struct Reference {
    joints: Vec<String>,
    nq: usize,
    gravity: [f64; 3],
    samples: Vec<Sample>,
}

#[derive(Deserialize)]
#[allow(non_snake_case)]
struct Sample {
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    M: Vec<Vec<f64>>,
    C: Vec<Vec<f64>>,
    g: Vec<f64>,
    nle: Vec<f64>,
    tau: Vec<f64>,
}

/// Largest relative errors (`‖x − x_ref‖ / max(‖x_ref‖, 1)`) over all samples of a reference file.
#[derive(Debug, Clone, PartialEq)]
pub struct CheckReport {
    /// Number of samples compared.
    pub samples: usize,
    /// Tolerance the check was run with.
    pub tol: f64,
    /// Inertia matrix `M(q)`.
    pub m: f64,
    /// Gravity torque `g(q)`.
    pub g: f64,
    /// Non-linear effects `C(q̇,q)q̇ + g(q)`.
    pub nle: f64,
    /// Inverse dynamics `M a + C v + g`.
    pub tau: f64,
    /// `C(q̇,q)q̇` (RNEA) against the reference `C · v`.
    pub cv: f64,
    /// The Coriolis matrix itself (informative: only equal if the same factorisation is used).
    pub c: f64,
}

impl CheckReport {
    /// `true` when the errors of `M`, `g`, `nle`, `tau` and `C v` are all `<= tol`.
    pub fn passed(&self, tol: f64) -> bool {
        [self.m, self.g, self.nle, self.tau, self.cv]
            .iter()
            .all(|&e| e <= tol)
    }
}

impl fmt::Display for CheckReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "largest relative errors over {} samples:", self.samples)?;
        for (name, e) in [
            ("M", self.m),
            ("g", self.g),
            ("nle", self.nle),
            ("tau", self.tau),
            ("C v", self.cv),
        ] {
            let mark = if e <= self.tol { "ok" } else { "FAIL" };
            writeln!(f, "  {name:<4} {e:.3e}  {mark}")?;
        }
        writeln!(f, "  C    {:.3e}  (informative)", self.c)?;
        write!(
            f,
            "{} at tolerance {:.1e}",
            if self.passed(self.tol) {
                "PASSED"
            } else {
                "FAILED"
            },
            self.tol
        )
    }
}

fn rel(a: &[f64], b: &[f64]) -> f64 {
    let d: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    let nb: f64 = b.iter().map(|y| y * y).sum::<f64>().sqrt();
    d / nb.max(1.0)
}

fn matrix(rows: &[Vec<f64>], n: usize, what: &str, k: usize) -> Result<DMatrix<f64>> {
    if rows.len() != n || rows.iter().any(|r| r.len() != n) {
        bail!("sample {k}: `{what}` is not {n}x{n}");
    }
    Ok(DMatrix::from_fn(n, n, |i, j| rows[i][j]))
}

/// Compares `model` with the reference values in `reference_json_path` (layout of
/// `reference/panda-pinocchio.json`). The reference's joint names must equal the model's (same
/// order); the model's gravity is replaced by the reference's.
pub fn check(
    model: &RobotModel,
    reference_json_path: impl AsRef<Path>,
    tol: f64,
) -> Result<CheckReport> {
    let path = reference_json_path.as_ref();
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read reference `{}`", path.display()))?;
    let r: Reference = serde_json::from_str(&text)
        .with_context(|| format!("malformed reference `{}`", path.display()))?;
    let names = model.joint_names();
    if r.nq != names.len() || r.joints != names {
        bail!(
            "joint names differ: reference has {:?} (nq = {}), model has {:?}",
            r.joints,
            r.nq,
            names
        );
    }
    let n = names.len();
    let model = model
        .clone()
        .with_gravity(nalgebra::Vector3::from(r.gravity));
    let mut robot = Robot::new(model);
    let mut rep = CheckReport {
        samples: r.samples.len(),
        tol,
        m: 0.0,
        g: 0.0,
        nle: 0.0,
        tau: 0.0,
        cv: 0.0,
        c: 0.0,
    };
    let mut m = DMatrix::zeros(n, n);
    let mut c = DMatrix::zeros(n, n);
    let (mut g, mut nle, mut cv, mut tau) =
        (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    for (k, s) in r.samples.iter().enumerate() {
        for (what, x) in [
            ("q", &s.q),
            ("v", &s.v),
            ("a", &s.a),
            ("g", &s.g),
            ("nle", &s.nle),
            ("tau", &s.tau),
        ] {
            if x.len() != n {
                bail!("sample {k}: `{what}` has length {}, expected {n}", x.len());
            }
        }
        let m_ref = matrix(&s.M, n, "M", k)?;
        let c_ref = matrix(&s.C, n, "C", k)?;
        robot.mass_matrix(&s.q, &mut m);
        robot.coriolis_matrix(&s.q, &s.v, &mut c);
        robot.gravity(&s.q, &mut g);
        robot.nonlinear_effects(&s.q, &s.v, &mut nle);
        robot.coriolis_times_velocity(&s.q, &s.v, &mut cv);
        robot.inverse_dynamics(&s.q, &s.v, &s.a, &mut tau);
        let cv_ref = &c_ref * DVector::from_column_slice(&s.v);
        rep.m = rep.m.max(rel(m.as_slice(), m_ref.as_slice()));
        rep.c = rep.c.max(rel(c.as_slice(), c_ref.as_slice()));
        rep.g = rep.g.max(rel(&g, &s.g));
        rep.nle = rep.nle.max(rel(&nle, &s.nle));
        rep.tau = rep.tau.max(rel(&tau, &s.tau));
        rep.cv = rep.cv.max(rel(&cv, cv_ref.as_slice()));
    }
    Ok(rep)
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
