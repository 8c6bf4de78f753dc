//! Forward dynamics `q̈ = M(q)⁻¹ (u + d − C(q̇,q)q̇ − g(q))` without allocation.

use super::EulerLagrange;
use nalgebra::{DMatrix, DVector};

/// A preallocated workspace that solves eq. 2 for the acceleration.
#[derive(Debug, Clone)]
pub struct ForwardDynamics {
    m: DMatrix<f64>,
    rhs: DVector<f64>,
}

impl ForwardDynamics {
    /// A workspace for an `n`-degree-of-freedom model.
    pub fn new(n: usize) -> Self {
        Self {
            m: DMatrix::zeros(n, n),
            rhs: DVector::zeros(n),
        }
    }

    /// Writes `q̈ = M⁻¹(τ_applied − C q̇ − g)` into `qdd`, where `tau_applied = u + d`.
    ///
    /// Returns `false` (and leaves `qdd` untouched) if `M(q)` is not positive definite.
    pub fn acceleration<P: EulerLagrange + ?Sized>(
        &mut self,
        plant: &mut P,
        q: &[f64],
        qd: &[f64],
        tau_applied: &[f64],
        qdd: &mut [f64],
    ) -> bool {
        plant.mass_matrix(q, &mut self.m);
        plant.nonlinear_effects(q, qd, self.rhs.as_mut_slice());
        for (r, t) in self.rhs.iter_mut().zip(tau_applied) {
            *r = t - *r;
        }
        let m = std::mem::take(&mut self.m);
        match nalgebra::Cholesky::new(m) {
            Some(chol) => {
                chol.solve_mut(&mut self.rhs);
                self.m = chol.unpack();
                qdd.copy_from_slice(self.rhs.as_slice());
                true
            }
            None => {
                let n = self.rhs.len();
                self.m = DMatrix::zeros(n, n);
                false
            }
        }
    }
}
