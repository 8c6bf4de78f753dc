//! The two-link manipulator exactly as printed in the paper (eqs. 33–35).

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::EulerLagrange;
use crate::error::{check_finite, Result};
use nalgebra::DMatrix;

/// The paper's two-link arm, eqs. 33–35 *as printed*.
///
/// `M11 = cos q2 + 2.16`, `M12 = M21 = 0.5 sin(q1+q2) sin q1 + 0.25 sin²(q1+q2) + 0.33`,
/// `M22 = 0.25 sin²(q1+q2) + 0.33`, `C = −cos(q1+q2) [[q̇2, q̇1+q̇2], [−q̇1, 0]]`,
/// `g = g0 [1.5 cos q1 + 0.5 cos(q1+q2), 0.5 cos(q1+q2)]`.
///
/// These printed matrices are what the paper's Fig. 2 was computed with, but they are not physically
/// consistent: `Ṁ − 2C` is not skew-symmetric and `M12` differs from the textbook arm with the
/// stated parameters. Use [`super::TwoLinkPlanar`] for a physically consistent arm.
#[derive(Debug, Clone, PartialEq)]
pub struct TwoLinkPaper {
    g0: f64,
    trig: super::Trig2,
}

impl Default for TwoLinkPaper {
    fn default() -> Self {
        Self {
            g0: 9.81,
            trig: super::Trig2::default(),
        }
    }
}

impl TwoLinkPaper {
    /// The printed model with gravitational acceleration `g0` (m/s², finite; the paper uses 9.81).
    pub fn new(g0: f64) -> Result<Self> {
        Ok(Self {
            g0: check_finite("g0", g0)?,
            trig: super::Trig2::default(),
        })
    }

    /// The constants of eqs. 33–35.
    #[inline]
    #[must_use]
    pub fn constants(&self) -> super::TwoLinkConstants {
        super::TwoLinkConstants::Paper { g0: self.g0 }
    }

    /// Gravitational acceleration `g0` (m/s²).
    #[must_use]
    pub fn g0(&self) -> f64 {
        self.g0
    }

    // `M(q)` of eq. 33 into any `2 × 2` matrix
    super::two_link::two_link_mass_into!();
}

impl EulerLagrange for TwoLinkPaper {
    fn dof(&self) -> usize {
        2
    }

    /// Eq. 34.
    fn coriolis_matrix(&mut self, q: &[f64], qd: &[f64], c: &mut DMatrix<f64>) {
        let k = -self.trig.at(q).c12;
        c[(0, 0)] = k * qd[1];
        c[(0, 1)] = k * (qd[0] + qd[1]);
        c[(1, 0)] = -k * qd[0];
        c[(1, 1)] = 0.0;
    }

    // `M` (eq. 33), `g` (eq. 35), `C q̇` (eq. 34), `C q̇ + g` and the constants
    super::two_link::two_link_dynamics!();

    fn name(&self) -> &str {
        "two-link-paper"
    }
}
