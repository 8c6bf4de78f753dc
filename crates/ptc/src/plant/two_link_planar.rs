//! The textbook planar two-link arm (Spong, Hutchinson & Vidyasagar), physically consistent.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::EulerLagrange;
use crate::error::{check_finite, check_positive, Error, Result};
use nalgebra::DMatrix;

/// Parameters of the planar two-link arm. Angles are measured from the horizontal (gravity acts
/// along `−y`), `q2` relative to link 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TwoLinkParams {
    /// Length of link 1 (m).
    pub l1: f64,
    /// Length of link 2 (m). Only used for kinematics.
    pub l2: f64,
    /// Distance from joint 1 to the centre of mass of link 1 (m).
    pub lc1: f64,
    /// Distance from joint 2 to the centre of mass of link 2 (m).
    pub lc2: f64,
    /// Mass of link 1 (kg).
    pub m1: f64,
    /// Mass of link 2 (kg).
    pub m2: f64,
    /// Moment of inertia of link 1 about its centre of mass (kg·m²).
    pub i1: f64,
    /// Moment of inertia of link 2 about its centre of mass (kg·m²).
    pub i2: f64,
    /// Gravitational acceleration (m/s²).
    pub g0: f64,
}

impl TwoLinkParams {
    /// The parameters stated in the paper's Section IV-B: `l1 = l2 = 1 m`, `lc1 = lc2 = 0.5 m`,
    /// `m1 = m2 = 1 kg`, `I1 = I2 = 0.33 kg·m²`, `g0 = 9.81 m/s²`.
    #[must_use]
    pub fn paper() -> Self {
        Self {
            l1: 1.0,
            l2: 1.0,
            lc1: 0.5,
            lc2: 0.5,
            m1: 1.0,
            m2: 1.0,
            i1: 0.33,
            i2: 0.33,
            g0: 9.81,
        }
    }
}

/// The textbook planar two-link arm with general parameters:
/// `M11 = m1 lc1² + m2 (l1² + lc2² + 2 l1 lc2 cos q2) + I1 + I2`,
/// `M12 = m2 (lc2² + l1 lc2 cos q2) + I2`, `M22 = m2 lc2² + I2`,
/// `C = [[h q̇2, h (q̇1+q̇2)], [−h q̇1, 0]]` with `h = −m2 l1 lc2 sin q2`,
/// `g = g0 [(m1 lc1 + m2 l1) cos q1 + m2 lc2 cos(q1+q2), m2 lc2 cos(q1+q2)]`.
///
/// With [`TwoLinkParams::paper`] it has the same `M11` and `g` as the paper's printed eqs. 33, 35, but
/// the physically consistent `M12`, `M22` and `C` (so `Ṁ − 2C` is skew-symmetric).
#[derive(Debug, Clone, PartialEq)]
pub struct TwoLinkPlanar {
    p: TwoLinkParams,
    a: f64,
    b: f64,
    d: f64,
    trig: super::Trig2,
}

impl TwoLinkPlanar {
    /// Builds the arm; lengths, masses and inertias must be finite and `> 0` (`lc1`, `lc2`, `I1`,
    /// `I2` may be `0`), `g0` finite.
    pub fn new(p: TwoLinkParams) -> Result<Self> {
        check_positive("l1", p.l1)?;
        check_positive("l2", p.l2)?;
        check_positive("m1", p.m1)?;
        check_positive("m2", p.m2)?;
        for (name, v) in [("lc1", p.lc1), ("lc2", p.lc2), ("I1", p.i1), ("I2", p.i2)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::param(name, v, "a finite number >= 0"));
            }
        }
        check_finite("g0", p.g0)?;
        let a = p.m1 * p.lc1 * p.lc1 + p.m2 * (p.l1 * p.l1 + p.lc2 * p.lc2) + p.i1 + p.i2;
        let b = p.m2 * p.l1 * p.lc2;
        let d = p.m2 * p.lc2 * p.lc2 + p.i2;
        Ok(Self {
            p,
            a,
            b,
            d,
            trig: super::Trig2::default(),
        })
    }

    /// The arm with the paper's parameters ([`TwoLinkParams::paper`]).
    #[must_use]
    pub fn paper() -> Self {
        // cannot fail: the paper's parameters are fixed, finite and positive
        Self::new(TwoLinkParams::paper()).expect("paper parameters are valid")
    }

    /// The parameters.
    #[must_use]
    pub fn params(&self) -> &TwoLinkParams {
        &self.p
    }

    /// Potential energy `P(q) = g0 [(m1 lc1 + m2 l1) sin q1 + m2 lc2 sin(q1+q2)]` (J), with
    /// `g = ∂P/∂q`.
    #[must_use]
    pub fn potential_energy(&self, q: &[f64]) -> f64 {
        let p = &self.p;
        p.g0 * ((p.m1 * p.lc1 + p.m2 * p.l1) * q[0].sin() + p.m2 * p.lc2 * (q[0] + q[1]).sin())
    }

    /// Position `(x, y)` of the end of link 2 (m), from joint 1.
    #[must_use]
    pub fn end_effector(&self, q: &[f64]) -> [f64; 2] {
        let p = &self.p;
        let q12 = q[0] + q[1];
        [
            p.l1 * q[0].cos() + p.l2 * q12.cos(),
            p.l1 * q[0].sin() + p.l2 * q12.sin(),
        ]
    }

    /// Position `(x, y)` of a point at distance `s` (m) from the joint of `link` (0 or 1) along it.
    #[must_use]
    pub fn point_on_link(&self, q: &[f64], link: usize, s: f64) -> [f64; 2] {
        if link == 0 {
            [s * q[0].cos(), s * q[0].sin()]
        } else {
            let q12 = q[0] + q[1];
            [
                self.p.l1 * q[0].cos() + s * q12.cos(),
                self.p.l1 * q[0].sin() + s * q12.sin(),
            ]
        }
    }

    /// Jacobian (2×2, row-major `[[∂x/∂q1, ∂x/∂q2], [∂y/∂q1, ∂y/∂q2]]`) of the point of
    /// [`Self::point_on_link`].
    #[must_use]
    pub fn point_jacobian(&self, q: &[f64], link: usize, s: f64) -> [[f64; 2]; 2] {
        if link == 0 {
            [[-s * q[0].sin(), 0.0], [s * q[0].cos(), 0.0]]
        } else {
            let q12 = q[0] + q[1];
            let (s12, c12) = q12.sin_cos();
            [
                [-self.p.l1 * q[0].sin() - s * s12, -s * s12],
                [self.p.l1 * q[0].cos() + s * c12, s * c12],
            ]
        }
    }
}

impl TwoLinkPlanar {
    // `M(q)` into any `2 × 2` matrix
    super::two_link::two_link_mass_into!();

    /// The constants of `M`, `C` and `g`.
    #[inline]
    #[must_use]
    pub fn constants(&self) -> super::TwoLinkConstants {
        let p = &self.p;
        super::TwoLinkConstants::Planar {
            a: self.a,
            b: self.b,
            d: self.d,
            g0: p.g0,
            w1: p.m1 * p.lc1 + p.m2 * p.l1,
            w2: p.m2 * p.lc2,
            g2c: p.g0 * p.m2 * p.lc2,
        }
    }
}

impl EulerLagrange for TwoLinkPlanar {
    fn dof(&self) -> usize {
        2
    }

    fn coriolis_matrix(&mut self, q: &[f64], qd: &[f64], c: &mut DMatrix<f64>) {
        let h = -self.b * self.trig.at(q).s2;
        c[(0, 0)] = h * qd[1];
        c[(0, 1)] = h * (qd[0] + qd[1]);
        c[(1, 0)] = -h * qd[0];
        c[(1, 1)] = 0.0;
    }

    // `M`, `g`, `C q̇`, `C q̇ + g` and the constants
    super::two_link::two_link_dynamics!();

    fn name(&self) -> &str {
        "two-link-planar"
    }
}
