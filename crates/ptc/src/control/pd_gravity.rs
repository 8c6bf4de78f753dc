//! PD control with optional gravity compensation (eq. 36 without `γ`, Corollary 1's ITC).

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::matrix::{add_mat_vec, check_negative_definite, check_vector};
use super::Itc;
use crate::error::Result;
use crate::plant::EulerLagrange;
use nalgebra::{DMatrix, DVector};

/// `f(q̇, q) = P q_e + D q̇ [+ g(q)]` with `q_e = q − q_d` and `P`, `D` negative definite (eq. 36
/// without `γ`; with gravity compensation it is the ITC of Corollary 1).
#[derive(Debug, Clone)]
pub struct PdGravity {
    p: DMatrix<f64>,
    d: DMatrix<f64>,
    q_d: Vec<f64>,
    gravity_compensation: bool,
    e: Vec<f64>,
    g: DVector<f64>,
    /// `(diag P, diag D)` when both gains are diagonal (a faster path).
    diag: Option<(Vec<f64>, Vec<f64>)>,
}

impl PdGravity {
    /// Builds the law. `P` and `D` must be `n × n` with negative-definite symmetric part, `q_d` of
    /// length `n`, everything finite.
    pub fn new(
        p: DMatrix<f64>,
        d: DMatrix<f64>,
        q_d: &[f64],
        gravity_compensation: bool,
    ) -> Result<Self> {
        let n = q_d.len();
        check_negative_definite("P", &p, n)?;
        check_negative_definite("D", &d, n)?;
        check_vector("q_d", q_d, n)?;
        let is_diag = |a: &DMatrix<f64>| (0..n).all(|i| (0..n).all(|j| i == j || a[(i, j)] == 0.0));
        let diag = (is_diag(&p) && is_diag(&d)).then(|| {
            (
                p.diagonal().as_slice().to_vec(),
                d.diagonal().as_slice().to_vec(),
            )
        });
        Ok(Self {
            p,
            d,
            q_d: q_d.to_vec(),
            gravity_compensation,
            e: vec![0.0; n],
            g: DVector::zeros(n),
            diag,
        })
    }

    /// Diagonal gains `P = diag(p)`, `D = diag(d)` (each entry `< 0`).
    pub fn diagonal(p: &[f64], d: &[f64], q_d: &[f64], gravity_compensation: bool) -> Result<Self> {
        Self::new(
            DMatrix::from_diagonal(&DVector::from_column_slice(p)),
            DMatrix::from_diagonal(&DVector::from_column_slice(d)),
            q_d,
            gravity_compensation,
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
    /// Whether `g(q)` is added.
    #[must_use]
    pub fn gravity_compensation(&self) -> bool {
        self.gravity_compensation
    }
}

impl<P: EulerLagrange + ?Sized> Itc<P> for PdGravity {
    fn dof(&self) -> usize {
        self.q_d.len()
    }
    fn goal(&self) -> Option<&[f64]> {
        Some(&self.q_d)
    }
    fn fuse_into(&self, f: &mut super::FusedItc) -> bool {
        match &self.diag {
            Some((p, d)) => f.set_pd(p, d, &self.q_d, self.gravity_compensation),
            None => false,
        }
    }
    fn add_torque(&mut self, model: &mut P, q: &[f64], qd: &[f64], out: &mut [f64]) {
        match out.len() {
            1 => self.add_torque_fixed::<1, P>(model, q, qd, out),
            2 => self.add_torque_fixed::<2, P>(model, q, qd, out),
            3 => self.add_torque_fixed::<3, P>(model, q, qd, out),
            _ => self.add_torque_dyn(model, q, qd, out),
        }
    }
}

impl PdGravity {
    /// [`Itc::add_torque`] for `N` degrees of freedom known at compile time: the same
    /// operations in the same order as [`Self::add_torque_dyn`] on stack arrays.
    #[inline]
    pub(crate) fn add_torque_fixed<const N: usize, P: EulerLagrange + ?Sized>(
        &mut self,
        model: &mut P,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) {
        let lengths_ok = q.len() == N && qd.len() == N && self.q_d.len() == N;
        if !lengths_ok || self.diag.is_none() {
            return self.add_torque_dyn(model, q, qd, out);
        }
        let (Ok(qa), Ok(qda), Ok(o), Ok(q_d), Some((Ok(p), Ok(d)))) = (
            <&[f64; N]>::try_from(q),
            <&[f64; N]>::try_from(qd),
            <&mut [f64; N]>::try_from(out),
            <&[f64; N]>::try_from(&self.q_d[..]),
            self.diag
                .as_ref()
                .map(|(p, d)| (<&[f64; N]>::try_from(&p[..]), <&[f64; N]>::try_from(&d[..]))),
        ) else {
            return;
        };
        for i in 0..N {
            o[i] += p[i] * (qa[i] - q_d[i]) + d[i] * qda[i];
        }
        if self.gravity_compensation {
            let mut g = [0.0; N];
            model.gravity(q, &mut g);
            for i in 0..N {
                o[i] += g[i];
            }
        }
    }

    /// [`Itc::add_torque`] for any `n`.
    pub(crate) fn add_torque_dyn<P: EulerLagrange + ?Sized>(
        &mut self,
        model: &mut P,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) {
        if let Some((p, d)) = &self.diag {
            // zipped, without a bounds check per entry (the same operations)
            let gains = p.iter().zip(d.iter());
            let states = q.iter().zip(&self.q_d).zip(qd);
            for (o, ((pi, di), ((qi, qdi), vi))) in out.iter_mut().zip(gains.zip(states)) {
                *o += pi * (qi - qdi) + di * vi;
            }
        } else {
            for ((e, q), qd) in self.e.iter_mut().zip(q).zip(&self.q_d) {
                *e = q - qd;
            }
            add_mat_vec(out, &self.p, &self.e, 1.0);
            add_mat_vec(out, &self.d, qd, 1.0);
        }
        if self.gravity_compensation {
            model.gravity(q, self.g.as_mut_slice());
            for (o, g) in out.iter_mut().zip(self.g.iter()) {
                *o += g;
            }
        }
    }
}
