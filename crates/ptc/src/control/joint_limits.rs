//! Joint-limit avoidance by Khatib's potential (eq. 37).

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::Itc;
use crate::error::{check_finite, check_positive, Error, Result};
use crate::plant::EulerLagrange;

/// One joint's limits for eq. 37: range `[q_min, q_max]` (rad, or m for a prismatic joint),
/// influence distance `ρ > 0` and gain `η > 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimit {
    /// Index of the joint in `q`.
    pub joint: usize,
    /// Lower limit.
    pub q_min: f64,
    /// Upper limit (`> q_min`).
    pub q_max: f64,
    /// Influence distance `ρ > 0`: the potential acts within `ρ` of a limit.
    pub rho: f64,
    /// Gain `η > 0`.
    pub eta: f64,
}

impl JointLimit {
    /// Eq. 37's term for this joint at position `q`:
    /// `η (1/(q − q_min) − 1/ρ) / (q − q_min)²` when `q < q_min + ρ`,
    /// `−η (1/(q_max − q) − 1/ρ) / (q_max − q)²` when `q > q_max − ρ`, else `0`.
    ///
    /// At or beyond a limit eq. 37 is singular; the distance is then clamped to `ρ·1e-6`, so the
    /// term stays finite, very large, and pushes back inside.
    #[inline]
    #[must_use]
    pub fn gamma(&self, q: f64) -> f64 {
        let floor = self.rho * 1e-6;
        let mut out = 0.0;
        let dl = q - self.q_min;
        if dl < self.rho {
            let d = dl.max(floor);
            out += self.eta * (1.0 / d - 1.0 / self.rho) / (d * d);
        }
        let du = self.q_max - q;
        if du < self.rho {
            let d = du.max(floor);
            out -= self.eta * (1.0 / d - 1.0 / self.rho) / (d * d);
        }
        out
    }

    /// Checks the limit for an `n`-joint system: `joint < n`, `q_min < q_max`, `ρ > 0`, `η > 0`,
    /// all finite. Errors name `field("joint")`, `field("q_min")`, ...; `field` is only called
    /// for an error, so a valid limit is checked without allocating.
    pub(crate) fn check(&self, n: usize, field: impl Fn(&str) -> String) -> Result<()> {
        if self.joint >= n {
            return Err(Error::param(
                field("joint"),
                self.joint,
                format!("a joint index in 0..{n}"),
            ));
        }
        for (name, x) in [("q_min", self.q_min), ("q_max", self.q_max)] {
            if !x.is_finite() {
                return check_finite(&field(name), x).map(|_| ());
            }
        }
        if self.q_min >= self.q_max {
            return Err(Error::param(
                field("q_max"),
                self.q_max,
                format!("> q_min = {}", self.q_min),
            ));
        }
        for (name, x) in [("rho", self.rho), ("eta", self.eta)] {
            if !(x.is_finite() && x > 0.0) {
                return check_positive(&field(name), x).map(|_| ());
            }
        }
        Ok(())
    }
}

/// `γ(q)` of eq. 37 for any subset of joints (joints not listed get `0`).
#[derive(Debug, Clone, PartialEq)]
pub struct JointLimits {
    n: usize,
    limits: Vec<JointLimit>,
}

impl JointLimits {
    /// Builds `γ` for an `n`-joint system. Errors name the entry (`joint_limits[k].q_max`, ...):
    /// the joint index must be `< n` and unique, `q_min < q_max`, `ρ > 0`, `η > 0`, all finite.
    pub fn new(n: usize, limits: Vec<JointLimit>) -> Result<Self> {
        for (k, l) in limits.iter().enumerate() {
            let f = |s: &str| format!("joint_limits[{k}].{s}");
            if limits[..k].iter().any(|o| o.joint == l.joint) && l.joint < n {
                return Err(Error::param(f("joint"), l.joint, "listed once"));
            }
            l.check(n, f)?;
        }
        Ok(Self { n, limits })
    }

    /// Eq. 37 for every joint of a URDF model whose limits are finite with `lower < upper`
    /// (revolute and prismatic joints; continuous joints have none), with influence distance
    /// `rho` and gain `eta` for all of them. Joint indices are the model's (0-based).
    #[must_use]
    pub fn urdf_limits(
        model: &crate::plant::urdf::RobotModel,
        rho: f64,
        eta: f64,
    ) -> Vec<JointLimit> {
        model
            .joint_limits()
            .iter()
            .enumerate()
            .filter(|(_, l)| l.lower.is_finite() && l.upper.is_finite() && l.lower < l.upper)
            .map(|(i, l)| JointLimit {
                joint: i,
                q_min: l.lower,
                q_max: l.upper,
                rho,
                eta,
            })
            .collect()
    }

    /// Eq. 37 with the limits of a URDF model (see [`JointLimits::urdf_limits`]); errors as
    /// [`JointLimits::new`] (`rho`, `eta` finite and `> 0`).
    pub fn from_urdf(model: &crate::plant::urdf::RobotModel, rho: f64, eta: f64) -> Result<Self> {
        check_positive("rho", rho)?;
        check_positive("eta", eta)?;
        Self::new(model.dof(), Self::urdf_limits(model, rho, eta))
    }

    /// The limits.
    #[must_use]
    pub fn limits(&self) -> &[JointLimit] {
        &self.limits
    }
}

impl<P: EulerLagrange + ?Sized> Itc<P> for JointLimits {
    fn dof(&self) -> usize {
        self.n
    }
    fn goal(&self) -> Option<&[f64]> {
        None
    }
    fn fuse_into(&self, f: &mut super::FusedItc) -> bool {
        self.n == 2 && self.limits.iter().all(|l| f.add_limit(l))
    }
    fn add_torque(&mut self, _model: &mut P, q: &[f64], _qd: &[f64], out: &mut [f64]) {
        for l in &self.limits {
            out[l.joint] += l.gamma(q[l.joint]);
        }
    }
}
