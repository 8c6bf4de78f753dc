//! Forward dynamics `q̈ = M(q)⁻¹ (u + d − C(q̇,q)q̇ − g(q))` without allocation.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use super::EulerLagrange;
use nalgebra::{DMatrix, DVector};

/// A preallocated workspace that solves eq. 2 for the acceleration.
///
/// The Cholesky factorisation of `M(q)` is done in place on the workspace's own buffer (nalgebra's
/// `Cholesky` takes its matrix by value), which for the small dense inertia matrices of manipulators
/// is also several times faster than the general routine.
#[derive(Debug, Clone)]
pub struct ForwardDynamics {
    m: DMatrix<f64>,
    rhs: DVector<f64>,
}

impl ForwardDynamics {
    /// A workspace for an `n`-degree-of-freedom model.
    #[must_use]
    pub fn new(n: usize) -> Self {
        Self {
            m: DMatrix::zeros(n, n),
            rhs: DVector::zeros(n),
        }
    }

    /// Writes `q̈ = M⁻¹(τ_applied − C q̇ − g)` into `qdd`, where `tau_applied = u + d`.
    ///
    /// Returns `false` (and leaves `qdd` untouched) if `M(q)` is not positive definite.
    #[must_use = "`false` means M(q) is not positive definite and `qdd` was not written"]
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
        let n = self.rhs.len();
        if !cholesky_solve_in_place(n, self.m.as_mut_slice(), self.rhs.as_mut_slice()) {
            return false;
        }
        qdd.copy_from_slice(self.rhs.as_slice());
        true
    }

    /// [`Self::acceleration`] for `N` degrees of freedom known at compile time (the same
    /// operations in the same order, so bit-identical results) on stack arrays. Falls back to
    /// [`Self::acceleration`] if a length is not `N`.
    #[must_use = "`false` means M(q) is not positive definite and `qdd` was not written"]
    #[inline]
    pub fn acceleration_fixed<const N: usize, P: EulerLagrange + ?Sized>(
        &mut self,
        plant: &mut P,
        q: &[f64],
        qd: &[f64],
        tau_applied: &[f64; N],
        qdd: &mut [f64],
    ) -> bool {
        if self.rhs.len() != N || qdd.len() != N || self.m.len() != N * N {
            return self.acceleration(plant, q, qd, tau_applied, qdd);
        }
        plant.mass_matrix(q, &mut self.m);
        let mut r = [0.0; N];
        plant.nonlinear_effects(q, qd, &mut r);
        for i in 0..N {
            r[i] = tau_applied[i] - r[i];
        }
        if !cholesky_solve_in_place(N, self.m.as_mut_slice(), &mut r) {
            return false;
        }
        qdd.copy_from_slice(&r);
        true
    }

    /// Solves `M(q)·x = b` into `x` (Cholesky, in place). Returns `false` if `M(q)` is not positive
    /// definite. Does not allocate.
    #[must_use = "`false` means M(q) is not positive definite and `x` is not the solution"]
    pub fn solve_mass<P: EulerLagrange + ?Sized>(
        &mut self,
        plant: &mut P,
        q: &[f64],
        b: &[f64],
        x: &mut [f64],
    ) -> bool {
        plant.mass_matrix(q, &mut self.m);
        x.copy_from_slice(b);
        let n = x.len();
        cholesky_solve_in_place(n, self.m.as_mut_slice(), x)
    }
}

/// Solves `A x = b` for symmetric positive definite `A` (column-major `n × n`, only its lower
/// triangle is read and it is overwritten by the Cholesky factor `L`); `b` becomes `x`. Returns
/// `false` if `A` is not positive definite.
#[inline]
pub(crate) fn cholesky_solve_in_place(n: usize, a: &mut [f64], b: &mut [f64]) -> bool {
    if n == 2 {
        let (a11, a21, a22) = (a[0], a[1], a[3]);
        let det = a11 * a22 - a21 * a21;
        if !(a11 > 0.0 && det > 0.0) {
            return false;
        }
        let (b1, b2) = (b[0], b[1]);
        b[0] = (a22 * b1 - a21 * b2) / det;
        b[1] = (a11 * b2 - a21 * b1) / det;
        return true;
    }
    // Sizes of common arms as constants, so that the loops unroll without bounds checks (the
    // same operations in the same order as for any other size).
    match n {
        3 => cholesky_n::<3>(3, a, b),
        4 => cholesky_n::<4>(4, a, b),
        5 => cholesky_n::<5>(5, a, b),
        6 => cholesky_n::<6>(6, a, b),
        7 => cholesky_n::<7>(7, a, b),
        8 => cholesky_n::<8>(8, a, b),
        9 => cholesky_n::<9>(9, a, b),
        _ => cholesky_n::<0>(n, a, b),
    }
}

/// The factorisation and solves of [`cholesky_solve_in_place`] for `n = N` known at compile
/// time (`N = 0`: `n` at run time).
#[inline(always)]
fn cholesky_n<const N: usize>(n: usize, a: &mut [f64], b: &mut [f64]) -> bool {
    let n = if N == 0 { n } else { N };
    let (a, b) = (&mut a[..n * n], &mut b[..n]);
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[k * n + j] * a[k * n + j];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in (j + 1)..n {
            let mut s = a[j * n + i];
            for k in 0..j {
                s -= a[k * n + i] * a[k * n + j];
            }
            a[j * n + i] = s / d;
        }
    }
    // L y = b
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[k * n + i] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    // Lᵀ x = y
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in (i + 1)..n {
            s -= a[i * n + k] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::cholesky_solve_in_place;

    /// Every size, the unrolled ones (3–9) and the general loop on both sides of them, solves to
    /// 1e−12 and gives the general loop's bits.
    #[test]
    fn solves_spd_systems_and_refuses_indefinite_ones() {
        for n in 1..12 {
            // A = B Bᵀ + n I
            let b: Vec<f64> = (0..n * n)
                .map(|k| ((k * 7919 % 13) as f64 - 6.0) / 5.0)
                .collect();
            let mut a = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    let mut s = if i == j { n as f64 } else { 0.0 };
                    for k in 0..n {
                        s += b[k * n + i] * b[k * n + j];
                    }
                    a[j * n + i] = s;
                }
            }
            let x_true: Vec<f64> = (0..n).map(|i| i as f64 - 1.5).collect();
            let mut rhs: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|j| a[j * n + i] * x_true[j]).sum())
                .collect();
            let (mut f, mut general, mut rhs_general) = (a.clone(), a.clone(), rhs.clone());
            assert!(cholesky_solve_in_place(n, &mut f, &mut rhs));
            for i in 0..n {
                assert!((rhs[i] - x_true[i]).abs() < 1e-12, "n = {n}: {rhs:?}");
            }
            if n > 2 {
                assert!(super::cholesky_n::<0>(n, &mut general, &mut rhs_general));
                assert_eq!(rhs, rhs_general, "n = {n}");
                assert_eq!(f, general, "n = {n}");
            }
        }
        // an indefinite matrix of an unrolled size
        let mut a = vec![0.0; 49];
        for i in 0..7 {
            a[i * 8] = if i == 5 { -1.0 } else { 2.0 };
        }
        assert!(!cholesky_solve_in_place(7, &mut a, &mut [1.0; 7]));
        let mut a = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_solve_in_place(2, &mut a, &mut [1.0, 1.0]));
        let mut a = vec![1.0, 2.0, 0.0, 2.0, 1.0, 0.0, 0.0, 0.0, 1.0];
        assert!(!cholesky_solve_in_place(3, &mut a, &mut [1.0, 1.0, 1.0]));
    }
}
