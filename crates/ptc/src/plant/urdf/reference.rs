//! Reference dynamics (e.g. Pinocchio's, in the layout of `reference/*-pinocchio.json`) and the
//! comparison of a [`RobotModel`] with them (`ptc model --check`).
//!
//! A reference is `{"joints", "nq", "gravity", "samples": [{"q","v","a","M","C","g","nle","tau"}]}`.
//! [`Reference::from_json_str`] checks its shape (at least one sample, every vector of length
//! `nq`, every matrix `nq × nq`, every number finite); [`check`] compares.

use nalgebra::{DMatrix, DVector, Vector3};
use serde::Deserialize;
use std::fmt;

use super::{Robot, RobotModel};
use crate::error::{Error, Result};
use crate::plant::EulerLagrange;

/// A reference file.
/// Other fields (`model`, `generator`, ...) are ignored.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct Reference {
    /// The moving joints, in the model's order.
    pub joints: Vec<String>,
    /// Number of joints.
    pub nq: usize,
    /// Gravity (m/s²) the values were computed with.
    pub gravity: [f64; 3],
    /// The samples.
    pub samples: Vec<Sample>,
}

/// One state and the dynamics there.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[allow(non_snake_case)]
pub struct Sample {
    /// Positions.
    pub q: Vec<f64>,
    /// Velocities.
    pub v: Vec<f64>,
    /// Accelerations.
    pub a: Vec<f64>,
    /// Inertia matrix `M(q)` (rows).
    pub M: Vec<Vec<f64>>,
    /// Coriolis matrix `C(q̇, q)` (rows).
    pub C: Vec<Vec<f64>>,
    /// Gravity torque `g(q)`.
    pub g: Vec<f64>,
    /// Non-linear effects `C q̇ + g`.
    pub nle: Vec<f64>,
    /// Inverse dynamics `M a + C v + g`.
    pub tau: Vec<f64>,
}

impl Reference {
    /// Parses and checks a reference (see the module documentation); errors say which sample
    /// and which entry is wrong.
    pub fn from_json_str(text: &str) -> Result<Self> {
        let r: Reference = serde_json::from_str(text)
            .map_err(|e| Error::Data(format!("malformed reference: {e}")))?;
        r.validate()?;
        Ok(r)
    }

    fn validate(&self) -> Result<()> {
        let n = self.nq;
        if self.joints.len() != n {
            return Err(Error::Data(format!(
                "reference: `joints` lists {} joints but `nq` = {n}",
                self.joints.len()
            )));
        }
        if self.gravity.iter().any(|x| !x.is_finite()) {
            return Err(Error::Data(
                "reference: `gravity` has a non-finite entry".into(),
            ));
        }
        if self.samples.is_empty() {
            return Err(Error::Data(
                "reference: `samples` is empty: there is nothing to compare".into(),
            ));
        }
        for (k, s) in self.samples.iter().enumerate() {
            for (what, x) in [
                ("q", &s.q),
                ("v", &s.v),
                ("a", &s.a),
                ("g", &s.g),
                ("nle", &s.nle),
                ("tau", &s.tau),
            ] {
                if x.len() != n {
                    return Err(Error::Data(format!(
                        "reference sample {k}: `{what}` has length {}, expected {n}",
                        x.len()
                    )));
                }
                if x.iter().any(|v| !v.is_finite()) {
                    return Err(Error::Data(format!(
                        "reference sample {k}: `{what}` has a non-finite entry"
                    )));
                }
            }
            for (what, m) in [("M", &s.M), ("C", &s.C)] {
                if m.len() != n || m.iter().any(|r| r.len() != n) {
                    return Err(Error::Data(format!(
                        "reference sample {k}: `{what}` is not {n}x{n}"
                    )));
                }
                if m.iter().flatten().any(|v| !v.is_finite()) {
                    return Err(Error::Data(format!(
                        "reference sample {k}: `{what}` has a non-finite entry"
                    )));
                }
            }
        }
        Ok(())
    }
}

/// Largest relative errors (`‖x − x_ref‖ / max(‖x_ref‖, 1)`) over all samples of a reference.
/// An error that is not a number (the model's value overflowed) stays NaN and fails.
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
    /// `true` when the errors of `M`, `g`, `nle`, `tau` and `C v` are all `<= tol` (a NaN error
    /// fails).
    #[must_use]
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

/// The larger of two errors, NaN if either is (unlike `f64::max`, which drops a NaN).
fn worst(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// Checks a relative tolerance: finite, in `[0, 1)`.
pub fn check_tolerance(field: &str, tol: f64) -> Result<f64> {
    if !(0.0..1.0).contains(&tol) {
        return Err(Error::param(
            field,
            tol,
            "a relative error in [0, 1) (e.g. 1e-9)",
        ));
    }
    Ok(tol)
}

/// Compares `model` with `reference`. The reference's joint names must equal the model's (same
/// order); the model's gravity is replaced by the reference's. `tol` must be in `[0, 1)`.
pub fn check(model: &RobotModel, reference: &Reference, tol: f64) -> Result<CheckReport> {
    check_tolerance("tol", tol)?;
    let r = reference;
    r.validate()?;
    let names = model.joint_names();
    if r.nq != names.len() || r.joints != names {
        return Err(Error::Data(format!(
            "joint names differ: reference has {:?} (nq = {}), model has {:?}",
            r.joints, r.nq, names
        )));
    }
    let n = names.len();
    let model = model.clone().with_gravity(Vector3::from(r.gravity));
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
    for s in &r.samples {
        // in bounds: `validate` checked every vector of length `n` and every matrix `n × n`,
        // and `n` is the model's dof (the joint names agree)
        let m_ref = DMatrix::from_fn(n, n, |i, j| s.M[i][j]);
        let c_ref = DMatrix::from_fn(n, n, |i, j| s.C[i][j]);
        robot.mass_matrix(&s.q, &mut m);
        robot.coriolis_matrix(&s.q, &s.v, &mut c);
        robot.gravity(&s.q, &mut g);
        robot.nonlinear_effects(&s.q, &s.v, &mut nle);
        robot.coriolis_times_velocity(&s.q, &s.v, &mut cv);
        robot.inverse_dynamics(&s.q, &s.v, &s.a, &mut tau);
        let cv_ref = &c_ref * DVector::from_column_slice(&s.v);
        rep.m = worst(rep.m, rel(m.as_slice(), m_ref.as_slice()));
        rep.c = worst(rep.c, rel(c.as_slice(), c_ref.as_slice()));
        rep.g = worst(rep.g, rel(&g, &s.g));
        rep.nle = worst(rep.nle, rel(&nle, &s.nle));
        rep.tau = worst(rep.tau, rel(&tau, &s.tau));
        rep.cv = worst(rep.cv, rel(&cv, cv_ref.as_slice()));
    }
    Ok(rep)
}
