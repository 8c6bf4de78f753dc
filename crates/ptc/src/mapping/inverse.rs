//! Safeguarded Newton root-finders used to invert time-scale functions (private).
//!
//! Both inversions are done in a logarithmic reparametrisation in which the power-law behaviour
//! of `κ` at both ends of `[0, τ)` becomes asymptotically linear, so that Newton's method converges
//! quickly from a fixed starting point for `s` anywhere in `[1e-300, 1e300]`:
//!
//! - `κ(t) = s` is solved in `x = logit(t/τ)`, i.e. `t = τ σ(x)`, `τ − t = τ σ(−x)`, for
//!   `φ(x) = ln(κ(t)/s) = 0`. Near `t = 0`, `ln t ≈ x`; near `τ`, `ln(τ − t) ≈ −x`. The gap `τ − t`
//!   is formed directly from `x` so `t` near `τ` keeps full (absolute, `ulp(τ)`) accuracy.
//! - `μ(s) = t` is solved in `y = ln s` for `ψ(y) = logit(μ(s)/τ) − logit(t/τ) = 0`.
//!
//! The iteration is Numerical Recipes' `rtsafe`: a Newton step is taken when it stays inside the
//! maintained bracket and halves the step at least as fast as bisection would, otherwise the
//! bracket is bisected. Nothing is allocated.

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

const MAX_ITER: usize = 300;

/// Solves `φ(x) = 0` for a non-decreasing `φ` with `φ(lo) ≤ 0 ≤ φ(hi)` (endpoints are not
/// evaluated), starting from `x0 ∈ (lo, hi)`. `phi` returns `(φ, φ')`. Returns NaN if `φ` is NaN.
///
/// A Newton step below the tolerance is only accepted once a probe just beyond it confirms the
/// sign change, so an inaccurate `φ'` (e.g. from saturated members of a [`super::MeanOfM`]) can
/// slow the iteration down to bisection but never stop it early.
fn solve_increasing(mut lo: f64, mut hi: f64, x0: f64, phi: impl Fn(f64) -> (f64, f64)) -> f64 {
    let tol_at = |x: f64| 2.0 * f64::EPSILON * x.abs().max(1.0);
    let mut x = x0;
    let mut dx_old = hi - lo;
    let mut dx = dx_old;
    let mut force_bisect = false;
    let (mut f, mut df) = phi(x);
    for _ in 0..MAX_ITER {
        if f.is_nan() {
            return f64::NAN;
        }
        if f == 0.0 {
            return x;
        }
        if f < 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let newton = x - f / df;
        let newton_ok = !force_bisect
            && newton.is_finite()
            && newton > lo
            && newton < hi
            && (2.0 * f).abs() <= (dx_old * df).abs();
        force_bisect = false;
        dx_old = dx;
        if newton_ok {
            dx = x - newton;
            let tol = tol_at(newton);
            if dx.abs() <= tol {
                // Probe just beyond the Newton iterate, in the step's direction.
                let p = newton - dx.signum() * tol;
                if p <= lo || p >= hi {
                    return newton;
                }
                let (fp, dfp) = phi(p);
                if fp.is_nan() {
                    return f64::NAN;
                }
                if fp == 0.0 || (fp < 0.0) != (f < 0.0) {
                    return newton;
                }
                (x, f, df) = (p, fp, dfp);
                force_bisect = true;
                continue;
            }
            x = newton;
        } else {
            dx = 0.5 * (hi - lo);
            x = lo + dx;
            if hi - lo <= tol_at(x) {
                return x;
            }
        }
        (f, df) = phi(x);
    }
    x
}

/// Bracket in `x = logit(t/τ)`: at `−745`, `t` underflows to (almost) 0; at `40`, `τ − t < ulp(τ)/2`
/// so `t` rounds to `τ` and `κ = ∞`.
const X_LO: f64 = -745.0;
const X_HI: f64 = 40.0;

/// `t = τ σ(x)` and the gap `τ − t`, each computed with full relative accuracy.
#[inline]
fn t_of_x(tau: f64, x: f64) -> (f64, f64) {
    if x >= 0.0 {
        let e = (-x).exp();
        let h = tau * e / (1.0 + e);
        (tau - h, h)
    } else {
        let e = x.exp();
        let t = tau * e / (1.0 + e);
        (t, tau - t)
    }
}

/// Solves `κ(t) = s` for `t ∈ [0, τ)`; `eval(t)` returns `(κ(t), κ̇(t))`.
///
/// `s < 0` or NaN gives NaN, `s = 0` gives 0, `s = +∞` gives `τ`.
pub(crate) fn invert_kappa(tau: f64, s: f64, eval: impl Fn(f64) -> (f64, f64)) -> f64 {
    if s.is_nan() || s < 0.0 {
        return f64::NAN;
    }
    if s == 0.0 {
        return 0.0;
    }
    if s == f64::INFINITY {
        return tau;
    }
    let x = solve_increasing(X_LO, X_HI, 0.0, |x| {
        let (t, h) = t_of_x(tau, x);
        if t >= tau {
            return (f64::INFINITY, f64::NAN);
        }
        let (k, kd) = eval(t);
        ((k / s).ln(), kd / k * (t * h / tau))
    });
    if x.is_nan() {
        return f64::NAN;
    }
    super::below_tau(t_of_x(tau, x).0, tau)
}

/// Bracket in `y = ln s`.
const Y_LO: f64 = -745.0;
const Y_HI: f64 = 709.0;

/// Solves `μ(s) = t` for `s ∈ [0, ∞)`; `mu(s)` returns `(μ(s), μ̇(s))`.
///
/// `t < 0` or NaN gives NaN, `t = 0` gives 0, `t ≥ τ` (or a root beyond `e^709`) gives `+∞`.
pub(crate) fn invert_mu(tau: f64, t: f64, mu: impl Fn(f64) -> (f64, f64)) -> f64 {
    if t.is_nan() || t < 0.0 {
        return f64::NAN;
    }
    if t == 0.0 {
        return 0.0;
    }
    if t >= tau {
        return f64::INFINITY;
    }
    let target = t.ln() - (tau - t).ln();
    let y = solve_increasing(Y_LO, Y_HI, 0.0, |y| {
        let s = y.exp();
        let (m, md) = mu(s);
        let gap = tau - m;
        if gap <= 0.0 {
            return (f64::INFINITY, f64::NAN);
        }
        ((m.ln() - gap.ln()) - target, s * md * tau / (m * gap))
    });
    if y.is_nan() {
        return f64::NAN;
    }
    if y >= Y_HI - 1e-9 {
        return f64::INFINITY;
    }
    y.exp()
}
