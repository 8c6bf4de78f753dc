//! Feedback linearisation / computed torque (Corollary 2's ITC).

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::matrix::{add_mass_times, add_mat_vec, check_negative_definite, check_vector};
use super::Itc;
use crate::error::Result;
use crate::plant::EulerLagrange;
use nalgebra::{DMatrix, DVector};

/// `f(q̇, q) = C(q̇,q)q̇ + g(q) + M(q)(P q_e + D q̇)`, `q_e = q − q_d`, `P`, `D` negative definite:
/// the ITC of Corollary 2. The nominal closed loop is linear, `q̈ = P q_e + D q̇`, with state matrix
/// `Q = [[0, I], [P, D]]`.
#[derive(Debug, Clone)]
pub struct ComputedTorque {
    p: DMatrix<f64>,
    d: DMatrix<f64>,
    q_d: Vec<f64>,
    e: Vec<f64>,
    a: Vec<f64>,
    m: DMatrix<f64>,
    nle: DVector<f64>,
}

impl ComputedTorque {
    /// Builds the law; `P`, `D` `n × n` negative definite, `q_d` of length `n`.
    pub fn new(p: DMatrix<f64>, d: DMatrix<f64>, q_d: &[f64]) -> Result<Self> {
        let n = q_d.len();
        check_negative_definite("P", &p, n)?;
        check_negative_definite("D", &d, n)?;
        check_vector("q_d", q_d, n)?;
        Ok(Self {
            p,
            d,
            q_d: q_d.to_vec(),
            e: vec![0.0; n],
            a: vec![0.0; n],
            m: DMatrix::zeros(n, n),
            nle: DVector::zeros(n),
        })
    }

    /// Diagonal gains.
    pub fn diagonal(p: &[f64], d: &[f64], q_d: &[f64]) -> Result<Self> {
        Self::new(
            DMatrix::from_diagonal(&DVector::from_column_slice(p)),
            DMatrix::from_diagonal(&DVector::from_column_slice(d)),
            q_d,
        )
    }

    /// The stiffness gain `P`.
    #[must_use]
    pub fn p(&self) -> &DMatrix<f64> {
        &self.p
    }
    /// The damping gain `D`.
    #[must_use]
    pub fn d(&self) -> &DMatrix<f64> {
        &self.d
    }
    /// The goal `q_d`.
    #[must_use]
    pub fn q_d(&self) -> &[f64] {
        &self.q_d
    }
    /// Corollary 2's closed-loop state matrix `Q = [[0, I], [P, D]]` (`2n × 2n`).
    #[must_use]
    pub fn closed_loop_matrix(&self) -> DMatrix<f64> {
        let n = self.q_d.len();
        let mut q = DMatrix::zeros(2 * n, 2 * n);
        for i in 0..n {
            q[(i, n + i)] = 1.0;
        }
        q.view_mut((n, 0), (n, n)).copy_from(&self.p);
        q.view_mut((n, n), (n, n)).copy_from(&self.d);
        q
    }
}

impl<P: EulerLagrange + ?Sized> Itc<P> for ComputedTorque {
    fn dof(&self) -> usize {
        self.q_d.len()
    }
    fn goal(&self) -> Option<&[f64]> {
        Some(&self.q_d)
    }
    fn add_torque(&mut self, model: &mut P, q: &[f64], qd: &[f64], out: &mut [f64]) {
        for ((e, q), qd) in self.e.iter_mut().zip(q).zip(&self.q_d) {
            *e = q - qd;
        }
        self.a.fill(0.0);
        add_mat_vec(&mut self.a, &self.p, &self.e, 1.0);
        add_mat_vec(&mut self.a, &self.d, qd, 1.0);
        // (`nle` serves as its scratch before it receives `C q̇ + g`)
        add_mass_times(
            model,
            q,
            &self.a,
            1.0,
            &mut self.m,
            self.nle.as_mut_slice(),
            out,
        );
        model.nonlinear_effects(q, qd, self.nle.as_mut_slice());
        for (o, c) in out.iter_mut().zip(self.nle.iter()) {
            *o += c;
        }
    }
    /// Corollary 2: on the nominal model the closed loop is `q̈ = P q_e + D q̇` exactly.
    fn exact_closed_loop_matrix(&self) -> Option<nalgebra::DMatrix<f64>> {
        Some(self.closed_loop_matrix())
    }
    fn fuse_into(&self, f: &mut super::FusedItc) -> bool {
        f.set_computed_torque(self.p.as_slice(), self.d.as_slice(), &self.q_d)
    }
}
