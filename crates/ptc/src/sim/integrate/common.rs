//! Helpers shared by the steppers: validation, the weighted RMS error norm, Hairer's initial step
//! size, and a small in-place LU factorisation.
// Index loops over several equally long buffers read more clearly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

use super::{OdeSystem, SolverStats, Tolerances};
use crate::error::{check_positive, Error};

/// The step-size options and accessors every adaptive stepper offers (`with_max_step`,
/// `with_initial_step`, `tolerances`, `proposed_step`), for a type with fields `h_max: f64`,
/// `h_init: Option<f64>`, `tol: Tolerances` and `h: f64`. `$order` is the order Hairer's
/// automatic initial step (`HINIT`) is used with.
macro_rules! step_size_options {
    ($ty:ident, $order:literal) => {
        /// Sets the largest step size (s); `f64::INFINITY` (the default) means no limit.
        ///
        /// # Panics
        /// If `h_max` is not `> 0` (NaN included).
        pub fn with_max_step(mut self, h_max: f64) -> Self {
            assert!(
                h_max > 0.0,
                concat!(stringify!($ty), "::with_max_step: h_max = {} must be > 0"),
                h_max
            );
            self.h_max = h_max;
            self
        }

        #[doc = concat!(
            "Sets the first step size after each reset (s) instead of the automatic choice ",
            "(Hairer's `HINIT` with order ", stringify!($order), ").\n\n",
            "# Panics\nIf `h0` is not a finite number `> 0`."
        )]
        pub fn with_initial_step(mut self, h0: f64) -> Self {
            assert!(
                h0.is_finite() && h0 > 0.0,
                concat!(
                    stringify!($ty),
                    "::with_initial_step: h0 = {} must be a finite number > 0"
                ),
                h0
            );
            self.h_init = Some(h0);
            self
        }

        /// The tolerances.
        pub fn tolerances(&self) -> Tolerances {
            self.tol
        }

        /// The step size the controller proposes for the next step (0 before the first step).
        pub fn proposed_step(&self) -> f64 {
            self.h
        }
    };
}
pub(crate) use step_size_options;

/// Validates the dimension and the tolerances of an adaptive method.
pub(crate) fn validate(dim: usize, tol: &Tolerances) -> crate::Result<()> {
    if dim == 0 {
        return Err(Error::param("dim", dim, "an integer >= 1"));
    }
    check_positive("rtol", tol.rtol)?;
    check_positive("atol", tol.atol)?;
    Ok(())
}

/// Smallest admissible step size at time `t`.
#[inline]
pub(crate) fn h_min(t: f64) -> f64 {
    1e-14 * t.abs().max(1.0)
}

/// `true` if every entry is finite.
#[inline]
pub(crate) fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Hairer's weighted RMS norm `sqrt(1/n Σ (eᵢ / (atol + rtol·max(|y0ᵢ|, |y1ᵢ|)))²)` of the error
/// estimate `e` (given component-wise by the closure).
#[inline]
pub(crate) fn err_norm(
    n: usize,
    tol: &Tolerances,
    y0: &[f64],
    y1: &[f64],
    e: impl Fn(usize) -> f64,
) -> f64 {
    let mut s = 0.0;
    for i in 0..n {
        let sk = tol.atol + tol.rtol * y0[i].abs().max(y1[i].abs());
        let r = e(i) / sk;
        s += r * r;
    }
    (s / n as f64).sqrt()
}

/// Hairer's automatic initial step size (subroutine `HINIT` of `DOPRI5`, Hairer, Nørsett & Wanner,
/// *Solving ODEs I*, 2nd ed., Sec. II.4): an explicit Euler step of size `h₀ = 0.01·‖y‖/‖f‖`
/// estimates the second derivative, and `h = min(100·h₀, (0.01/max(‖f'‖, ‖f‖))^(1/order), h_max)`.
/// `f0 = F(t, y)`; `ytmp` and `f1` are work vectors. Costs one right-hand-side evaluation.
#[allow(clippy::too_many_arguments)]
pub(crate) fn hinit(
    sys: &mut dyn OdeSystem,
    t: f64,
    y: &[f64],
    f0: &[f64],
    tol: &Tolerances,
    h_max: f64,
    order: i32,
    ytmp: &mut [f64],
    f1: &mut [f64],
    stats: &mut SolverStats,
) -> f64 {
    let n = y.len();
    let (mut dnf, mut dny) = (0.0, 0.0);
    for i in 0..n {
        let sk = tol.atol + tol.rtol * y[i].abs();
        dnf += (f0[i] / sk).powi(2);
        dny += (y[i] / sk).powi(2);
    }
    let mut h = if dnf <= 1e-10 || dny <= 1e-10 {
        1e-6
    } else {
        (dny / dnf).sqrt() * 0.01
    };
    h = h.min(h_max);
    for i in 0..n {
        ytmp[i] = y[i] + h * f0[i];
    }
    sys.rhs(t + h, ytmp, f1);
    stats.rhs_evaluations += 1;
    let mut der2 = 0.0;
    for i in 0..n {
        let sk = tol.atol + tol.rtol * y[i].abs();
        der2 += ((f1[i] - f0[i]) / sk).powi(2);
    }
    let der2 = der2.sqrt() / h;
    // `f64::max` ignores a NaN operand, so a non-finite trial evaluation falls back to ‖f‖.
    let der12 = der2.abs().max(dnf.sqrt());
    let h1 = if der12 <= 1e-15 || !der12.is_finite() {
        (h * 1e-3).max(1e-6)
    } else {
        (0.01 / der12).powf(1.0 / order as f64)
    };
    (100.0 * h).min(h1).min(h_max)
}

/// Forward-difference increment for a variable of value `x`: `sqrt(ε)·max(|x|, 1)`, the
/// typical-size rule of Dennis & Schnabel (*Numerical Methods for Unconstrained Optimization and
/// Nonlinear Equations*, 1983, Sec. 5.4) with typical size 1 (rad, rad/s, s). A closed loop whose
/// gains are large evaluates `F` as a difference of large terms, with rounding noise far above
/// `ε·|F|`; increments that shrink with `|x|` (a velocity near rest) would drown the difference in
/// that noise (1–2 % error in the Jacobian of the PTC after switching, against 1e-5 here).
#[inline]
pub(crate) fn fd_delta(x: f64) -> f64 {
    f64::EPSILON.sqrt() * x.abs().max(1.0)
}

/// `∂F/∂y (t, y)` into `jac`: from [`OdeSystem::jacobian`] if the system provides it, else by
/// forward differences with `δⱼ = sqrt(ε)·max(|yⱼ|, 1)` (`n` evaluations). `f0 = F(t, y)`;
/// `ytmp` and `ftmp` are work vectors. Returns `false` if an entry is non-finite.
#[allow(clippy::too_many_arguments)]
pub(crate) fn jacobian(
    sys: &mut dyn OdeSystem,
    t: f64,
    y: &[f64],
    f0: &[f64],
    jac: &mut DMatrix<f64>,
    ytmp: &mut [f64],
    ftmp: &mut [f64],
    stats: &mut SolverStats,
) -> bool {
    let n = y.len();
    jac.fill(0.0);
    if !sys.jacobian(t, y, jac) {
        ytmp.copy_from_slice(y);
        for j in 0..n {
            let ysafe = ytmp[j];
            let delt = fd_delta(ysafe);
            ytmp[j] = ysafe + delt;
            sys.rhs(t, ytmp, ftmp);
            ytmp[j] = ysafe;
            for i in 0..n {
                jac[(i, j)] = (ftmp[i] - f0[i]) / delt;
            }
        }
        stats.rhs_evaluations += n as u64;
    }
    stats.jacobian_evaluations += 1;
    jac.iter().all(|x| x.is_finite())
}

/// `∂F/∂t (t, y)` into `fx`: from [`OdeSystem::time_derivative`] if the system provides it, else
/// by a forward difference with `δ = sqrt(ε)·max(|t|, 1)`, kept inside `[t, t_limit]` (a kink
/// may sit at `t_limit`; the derivative is the one from the right of `t`). `f0 = F(t, y)`; `ftmp`
/// is a work vector. Returns `false` if an entry is non-finite.
#[allow(clippy::too_many_arguments)]
pub(crate) fn time_derivative(
    sys: &mut dyn OdeSystem,
    t: f64,
    t_limit: f64,
    y: &[f64],
    f0: &[f64],
    fx: &mut [f64],
    ftmp: &mut [f64],
    stats: &mut SolverStats,
) -> bool {
    if sys.time_derivative(t, y, fx) {
        return all_finite(fx);
    }
    let delt = fd_delta(t).min(0.5 * (t_limit - t));
    sys.rhs(t + delt, y, ftmp);
    stats.rhs_evaluations += 1;
    for i in 0..y.len() {
        fx[i] = (ftmp[i] - f0[i]) / delt;
    }
    all_finite(fx)
}

/// In-place LU factorisation with partial pivoting of the row-major `n×n` matrix `a`
/// (`P·A = L·U`, unit lower `L` below the diagonal, `U` on and above it; `piv[k]` is the row
/// swapped with row `k` at elimination step `k`, LAPACK style). Returns `false` if a pivot is zero
/// or non-finite.
///
/// Written here instead of using `nalgebra::LU` because `LU::new` takes its matrix by value and
/// builds a fresh permutation sequence, which would allocate on every step; the iteration matrices
/// of the closed loops are small (4–14 states), so a plain Doolittle elimination on preallocated
/// storage is both allocation-free and fast.
pub(crate) fn lu_factor(n: usize, a: &mut [f64], piv: &mut [usize]) -> bool {
    for k in 0..n {
        let mut p = k;
        let mut amax = a[k * n + k].abs();
        for i in (k + 1)..n {
            let v = a[i * n + k].abs();
            if v > amax {
                amax = v;
                p = i;
            }
        }
        if amax == 0.0 || !amax.is_finite() {
            return false;
        }
        piv[k] = p;
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
        }
        let akk = a[k * n + k];
        for i in (k + 1)..n {
            let l = a[i * n + k] / akk;
            a[i * n + k] = l;
            if l != 0.0 {
                for j in (k + 1)..n {
                    a[i * n + j] -= l * a[k * n + j];
                }
            }
        }
    }
    true
}

/// Solves `A·x = b` in place (`b` becomes `x`) with the factors from [`lu_factor`].
pub(crate) fn lu_solve(n: usize, lu: &[f64], piv: &[usize], b: &mut [f64]) {
    for k in 0..n {
        b.swap(k, piv[k]);
    }
    for i in 0..n {
        let mut s = b[i];
        for j in 0..i {
            s -= lu[i * n + j] * b[j];
        }
        b[i] = s;
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for j in (i + 1)..n {
            s -= lu[i * n + j] * b[j];
        }
        b[i] = s / lu[i * n + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lu_solves_permuted_system() {
        // A needs pivoting (zero in the top-left corner).
        let a0 = [0.0, 2.0, 1.0, 1.0, 1.0, 0.0, 3.0, 0.0, 4.0];
        let mut a = a0;
        let mut piv = [0usize; 3];
        assert!(lu_factor(3, &mut a, &mut piv));
        let x = [1.0, -2.0, 0.5];
        let mut b = [0.0; 3];
        for i in 0..3 {
            for j in 0..3 {
                b[i] += a0[i * 3 + j] * x[j];
            }
        }
        lu_solve(3, &a, &piv, &mut b);
        for i in 0..3 {
            assert!((b[i] - x[i]).abs() < 1e-14);
        }
        let mut s = [1.0, 2.0, 2.0, 4.0];
        assert!(!lu_factor(2, &mut s, &mut piv[..2]));
    }
}
