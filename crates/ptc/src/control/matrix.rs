//! Small matrix checks shared by the controllers.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use crate::error::{Error, Result};
use crate::plant::EulerLagrange;
use nalgebra::DMatrix;

/// Checks that `a` is `n × n` with `n ≥ 1`, finite, and negative definite in its symmetric part
/// `(A + Aᵀ)/2` (all eigenvalues `< 0`); the error names `field` and the largest eigenvalue.
pub fn check_negative_definite(field: &str, a: &DMatrix<f64>, n: usize) -> Result<()> {
    if n == 0 {
        return Err(Error::param(
            field,
            "a 0×0 matrix",
            "n × n with n ≥ 1 (at least one degree of freedom)",
        ));
    }
    if a.nrows() != n || a.ncols() != n {
        return Err(Error::dim(
            format!("{field} (rows×cols = {}×{})", a.nrows(), a.ncols()),
            n,
            a.nrows().max(a.ncols()),
        ));
    }
    for (k, x) in a.iter().enumerate() {
        if !x.is_finite() {
            return Err(Error::param(
                format!("{field}[{},{}]", k % n, k / n),
                x,
                "a finite number",
            ));
        }
    }
    let sym = (a + a.transpose()) * 0.5;
    let max = sym.symmetric_eigenvalues().max();
    if max < 0.0 {
        Ok(())
    } else {
        Err(Error::param(
            field,
            format!("a matrix whose symmetric part has largest eigenvalue {max:e}"),
            "negative definite (every eigenvalue of (A + Aᵀ)/2 < 0)",
        ))
    }
}

/// Checks a vector's length and finiteness.
pub(crate) fn check_vector(field: &str, v: &[f64], n: usize) -> Result<()> {
    if v.len() != n {
        return Err(Error::dim(field, n, v.len()));
    }
    crate::error::check_all_finite(field, v)
}

/// `out += a · x` for a square matrix `a` (no allocation).
#[inline]
pub(crate) fn add_mat_vec(out: &mut [f64], a: &DMatrix<f64>, x: &[f64], scale: f64) {
    let n = x.len();
    let a = &a.as_slice()[..n * n];
    for (j, &x) in x.iter().enumerate() {
        let xj = x * scale;
        for (o, a) in out[..n].iter_mut().zip(&a[j * n..(j + 1) * n]) {
            *o += a * xj;
        }
    }
}

/// `out += scale · M(q) v`: by the model's [`EulerLagrange::mass_times`] (written into `mv`, `n`
/// entries) where it provides it, else by forming `M(q)` in `m` (`n × n`) and [`add_mat_vec`].
pub(crate) fn add_mass_times<P: EulerLagrange + ?Sized>(
    model: &mut P,
    q: &[f64],
    v: &[f64],
    scale: f64,
    m: &mut DMatrix<f64>,
    mv: &mut [f64],
    out: &mut [f64],
) {
    if model.mass_times(q, v, mv) {
        for (o, x) in out.iter_mut().zip(mv.iter()) {
            *o += scale * x;
        }
    } else {
        model.mass_matrix(q, m);
        add_mat_vec(out, m, v, scale);
    }
}
