//! The exponential Rosenbrock method `exprb32` (order 3, embedded order 2) with Jacobian reuse,
//! for the stiff closed loop after the PTC's gains are frozen.
//!
//! Source: M. Hochbruck, A. Ostermann and J. Schweitzer, "Exponential Rosenbrock-type methods",
//! *SIAM J. Numer. Anal.* 47 (2009) 786–803, and M. Hochbruck and A. Ostermann, "Exponential
//! integrators", *Acta Numerica* 19 (2010) 209–286, Sec. 2.4 (the method `exprb32`, written for the
//! non-autonomous problem by appending `t` to the state). With `J ≈ ∂F/∂y`, `v = ∂F/∂t` at
//! `(tₙ, yₙ)`, `Fₙ = F(tₙ, yₙ)` and `φ_k = φ_k(hJ)`:
//!
//! ```text
//! U  = yₙ + h·φ₁·Fₙ + h²·φ₂·v
//! D  = F(tₙ + h, U) − Fₙ − J·(U − yₙ) − h·v
//! yₙ₊₁ = U + 2h·φ₃·D          (order 3; U is the embedded exponential Rosenbrock–Euler solution)
//! ```
//!
//! The linear part, including a forcing linear in `t`, is integrated exactly, so a stiff mode
//! excited by a kink of the input costs no step-size reduction: after switching, the paper's
//! example takes one step per 10 ms disturbance sample where explicit and Rosenbrock methods need
//! eight to ten.
// Index loops over several equally long buffers read more clearly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

use super::common::{
    all_finite, err_norm, h_min, hinit, jacobian, step_size_options, time_derivative, validate,
};
use super::phi::PhiFunctions;
use super::{OdeSystem, SolverStats, StepError, Stepper, Tolerances};

/// Safety factor of the step-size controller.
const SAFE: f64 = 0.9;
/// Smallest ratio `h_new/h`.
const FAC_MIN: f64 = 0.2;
/// Largest ratio `h_new/h`.
const FAC_MAX: f64 = 5.0;
/// A proposed step in `[h_φ, KEEP·h_φ)` keeps the step `h_φ` of the stored `φ_k(h_φ J)`.
const KEEP: f64 = 2.5;
/// Two step sizes this close (relative) share the stored `φ_k`.
const SAME_H: f64 = 1e-12;
/// Consecutive attempts with a non-finite right-hand side before giving up.
const MAX_NONFINITE: u32 = 8;

/// Adaptive exponential Rosenbrock method `exprb32` (Hochbruck, Ostermann & Schweitzer 2009)
/// with Jacobian and matrix-function reuse, for stiff systems whose Jacobian varies slowly: the
/// closed loop after the PTC's gains are frozen.
///
/// Per step: two right-hand-side evaluations (`F` at the stage and at the new point, which is
/// the next step's `Fₙ`) and one for `∂F/∂t` (forward difference as in [`super::Rodas4`], unless
/// [`OdeSystem::time_derivative`] provides it). The Jacobian `J` (from [`OdeSystem::jacobian`] or
/// forward differences) and the matrices `φ₁, φ₂, φ₃` of `hJ` (scaling and modified squaring,
/// Skaflestad & Wright 2009) are kept across steps: `J` is re-evaluated only when a step with a
/// Jacobian from an earlier point is rejected, and the `φ_k` only when `J` or `h` changes. To
/// make that rare the controller keeps `h` while the proposed step lies in `[h, 2.5h)`. A stale
/// Jacobian is safe: the error estimate `2h·φ₃·D` contains `(∂F/∂y − J)·(U − yₙ)`, so steps it
/// spoils are rejected and redone with a fresh `J`.
///
/// Error norm and initial step as in [`super::Dopri5`]; `h_new/h = 0.9·err^(−1/3) ∈ [0.2, 5]`.
/// [`Stepper::interpolate`] is the cubic Hermite interpolant of `(yₙ, Fₙ)` and `(yₙ₊₁, Fₙ₊₁)`:
/// accurate to the tolerance where the solution is smooth on the scale of the step, but inside a
/// step that spans a fast transient it is only as accurate as the transient is small.
///
/// Until the first [`Stepper::reset`] the state is `t = 0`, `y = 0`.
#[derive(Debug, Clone)]
pub struct Exprb32 {
    n: usize,
    tol: Tolerances,
    h_max: f64,
    h_init: Option<f64>,
    t: f64,
    t_prev: f64,
    y: Vec<f64>,
    y_prev: Vec<f64>,
    /// `F(t, y)` and `F(t_prev, y_prev)`.
    f: Vec<f64>,
    f_prev: Vec<f64>,
    /// `true` when `f` belongs to the current `(t, y)`.
    f_valid: bool,
    /// `∂F/∂t (t, y)`.
    v: Vec<f64>,
    jac: DMatrix<f64>,
    /// A Jacobian is stored; `jac_here`: it was evaluated at the current point.
    jac_valid: bool,
    jac_here: bool,
    phi: PhiFunctions,
    /// Step of the stored `φ_k` (NaN: none).
    h_phi: f64,
    w: Vec<f64>,
    u: Vec<f64>,
    fu: Vec<f64>,
    d: Vec<f64>,
    e: Vec<f64>,
    ynew: Vec<f64>,
    fnew: Vec<f64>,
    ytmp: Vec<f64>,
    /// Proposed size of the next step (0 before the first step after a reset).
    h: f64,
    stats: SolverStats,
}

impl Exprb32 {
    /// A stepper for systems of dimension `dim` with tolerances `tol`.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParameter`] naming `dim`, `rtol` or `atol` if `dim = 0` or a
    /// tolerance is not a finite number `> 0`.
    pub fn new(dim: usize, tol: Tolerances) -> crate::Result<Self> {
        validate(dim, &tol)?;
        let v = || vec![0.0; dim];
        Ok(Self {
            n: dim,
            tol,
            h_max: f64::INFINITY,
            h_init: None,
            t: 0.0,
            t_prev: 0.0,
            y: v(),
            y_prev: v(),
            f: v(),
            f_prev: v(),
            f_valid: false,
            v: v(),
            jac: DMatrix::zeros(dim, dim),
            jac_valid: false,
            jac_here: false,
            phi: PhiFunctions::new(dim, 3),
            h_phi: f64::NAN,
            w: v(),
            u: v(),
            fu: v(),
            d: v(),
            e: v(),
            ynew: v(),
            fnew: v(),
            ytmp: v(),
            h: 0.0,
            stats: SolverStats::default(),
        })
    }

    step_size_options!(Exprb32, 3);

    /// Evaluates the Jacobian at the current point and forgets the stored `φ_k`.
    fn refresh_jacobian(&mut self, sys: &mut dyn OdeSystem) -> bool {
        let ok = jacobian(
            sys,
            self.t,
            &self.y,
            &self.f,
            &mut self.jac,
            &mut self.ytmp,
            &mut self.fu,
            &mut self.stats,
        );
        self.jac_valid = ok;
        self.jac_here = ok;
        self.h_phi = f64::NAN;
        ok
    }

    /// One attempt of size `h` ending at `t_new` with the stored `φ_k(hJ)`: fills `ynew` and `e`,
    /// returns the error norm (NaN if the stage is non-finite).
    fn attempt(&mut self, sys: &mut dyn OdeSystem, h: f64, t_new: f64) -> f64 {
        let n = self.n;
        let [_, phi1, phi2, phi3] = &self.phi.phi[..] else {
            unreachable!("PhiFunctions::new(dim, 3) stores four matrices")
        };
        // w = h·φ₁·F + h²·φ₂·v
        for i in 0..n {
            let mut s1 = 0.0;
            let mut s2 = 0.0;
            for j in 0..n {
                s1 += phi1[(i, j)] * self.f[j];
                s2 += phi2[(i, j)] * self.v[j];
            }
            self.w[i] = h * (s1 + h * s2);
            self.u[i] = self.y[i] + self.w[i];
        }
        sys.rhs(t_new, &self.u, &mut self.fu);
        self.stats.rhs_evaluations += 1;
        if !all_finite(&self.fu) {
            return f64::NAN;
        }
        // D = F(t+h, U) − F − J·w − h·v
        for i in 0..n {
            let mut jw = 0.0;
            for j in 0..n {
                jw += self.jac[(i, j)] * self.w[j];
            }
            self.d[i] = self.fu[i] - self.f[i] - jw - h * self.v[i];
        }
        for i in 0..n {
            let mut s = 0.0;
            for j in 0..n {
                s += phi3[(i, j)] * self.d[j];
            }
            self.e[i] = 2.0 * h * s;
            self.ynew[i] = self.u[i] + self.e[i];
        }
        if !all_finite(&self.ynew) {
            return f64::NAN;
        }
        let e = &self.e;
        err_norm(n, &self.tol, &self.y, &self.ynew, |i| e[i])
    }
}

impl Stepper for Exprb32 {
    fn reset(&mut self, sys: &mut dyn OdeSystem, t0: f64, y0: &[f64]) {
        assert_eq!(y0.len(), self.n, "Exprb32::reset: y0 has the wrong length");
        assert_eq!(
            sys.dim(),
            self.n,
            "Exprb32::reset: system has the wrong dimension"
        );
        self.t = t0;
        self.t_prev = t0;
        self.y.copy_from_slice(y0);
        self.y_prev.copy_from_slice(y0);
        self.f_valid = false;
        self.jac_valid = false;
        self.jac_here = false;
        self.h_phi = f64::NAN;
        self.h = 0.0;
    }

    fn step(&mut self, sys: &mut dyn OdeSystem, t_limit: f64) -> Result<(), StepError> {
        let t = self.t;
        if t_limit <= t || t_limit.is_nan() {
            return Err(StepError::StepSizeTooSmall { t, h: t_limit - t });
        }
        if !self.f_valid {
            sys.rhs(t, &self.y, &mut self.f);
            self.stats.rhs_evaluations += 1;
            if !all_finite(&self.f) {
                return Err(StepError::NonFinite { t });
            }
            self.f_valid = true;
            self.f_prev.copy_from_slice(&self.f);
        }
        if !self.jac_valid && !self.refresh_jacobian(sys) {
            return Err(StepError::NonFinite { t });
        }
        if !time_derivative(
            sys,
            t,
            t_limit,
            &self.y,
            &self.f,
            &mut self.v,
            &mut self.fu,
            &mut self.stats,
        ) {
            return Err(StepError::NonFinite { t });
        }
        if self.h <= 0.0 {
            let hm = self.h_max.min(t_limit - t);
            self.h = match self.h_init {
                Some(h0) => h0.min(self.h_max),
                None => hinit(
                    sys,
                    t,
                    &self.y,
                    &self.f,
                    &self.tol,
                    hm,
                    3,
                    &mut self.ytmp,
                    &mut self.fu,
                    &mut self.stats,
                ),
            };
        }
        let mut h = self.h.min(self.h_max);
        let mut reject = false;
        let mut nonfinite = 0u32;
        let mut last_was_nonfinite = false;
        loop {
            if h < h_min(t) || h.is_nan() {
                return Err(if last_was_nonfinite {
                    StepError::NonFinite { t }
                } else {
                    StepError::StepSizeTooSmall { t, h }
                });
            }
            let (hs, t_new, clipped) = if t + 1.01 * h >= t_limit {
                (t_limit - t, t_limit, true)
            } else {
                (h, t + h, false)
            };
            if (hs - self.h_phi).abs() > SAME_H * hs || self.h_phi.is_nan() {
                if !self.phi.compute(&self.jac, hs) {
                    return Err(StepError::NonFinite { t });
                }
                self.h_phi = hs;
                self.stats.matrix_functions += 1;
            }
            let mut err = self.attempt(sys, hs, t_new);
            if err <= 1.0 {
                sys.rhs(t_new, &self.ynew, &mut self.fnew);
                self.stats.rhs_evaluations += 1;
                if !all_finite(&self.fnew) {
                    err = f64::NAN;
                }
            }
            if !err.is_finite() {
                nonfinite += 1;
                self.stats.rejected += 1;
                if nonfinite >= MAX_NONFINITE {
                    return Err(StepError::NonFinite { t });
                }
                last_was_nonfinite = true;
                reject = true;
                h = 0.1 * hs;
                continue;
            }
            last_was_nonfinite = false;
            if err <= 1.0 {
                let fac = if err == 0.0 {
                    FAC_MAX
                } else {
                    (SAFE * err.powf(-1.0 / 3.0)).clamp(FAC_MIN, FAC_MAX)
                };
                let mut hnew = (hs * fac).min(self.h_max);
                if reject {
                    hnew = hnew.min(hs);
                }
                if clipped && hs < h {
                    // A stop shortened this step: do not let it shrink the following ones.
                    hnew = hnew.max(h);
                }
                if hnew >= self.h_phi && hnew < KEEP * self.h_phi {
                    hnew = self.h_phi;
                }
                // A Jacobian from an earlier point that keeps the step from growing is renewed at
                // the next step (else small steps, each accepted, would never renew it).
                let renew = !self.jac_here && fac < KEEP;
                std::mem::swap(&mut self.y_prev, &mut self.y);
                std::mem::swap(&mut self.y, &mut self.ynew);
                std::mem::swap(&mut self.f_prev, &mut self.f);
                std::mem::swap(&mut self.f, &mut self.fnew);
                self.t_prev = t;
                self.t = t_new;
                self.h = hnew;
                self.jac_here = false;
                if renew {
                    self.jac_valid = false;
                }
                self.stats.steps += 1;
                return Ok(());
            }
            reject = true;
            self.stats.rejected += 1;
            if !self.jac_here {
                // The Jacobian is from an earlier point: renew it and retry the same step.
                if !self.refresh_jacobian(sys) {
                    return Err(StepError::NonFinite { t });
                }
                h = hs;
            } else {
                h = hs * (SAFE * err.powf(-1.0 / 3.0)).clamp(FAC_MIN, 1.0);
            }
        }
    }

    fn t(&self) -> f64 {
        self.t
    }

    fn t_prev(&self) -> f64 {
        self.t_prev
    }

    fn y(&self) -> &[f64] {
        &self.y
    }

    fn interpolate(&self, t: f64, out: &mut [f64]) {
        let h = self.t - self.t_prev;
        if h == 0.0 {
            out.copy_from_slice(&self.y);
            return;
        }
        let s = (t - self.t_prev) / h;
        let h00 = (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s);
        let h10 = s * (1.0 - s) * (1.0 - s);
        let h01 = s * s * (3.0 - 2.0 * s);
        let h11 = s * s * (s - 1.0);
        for i in 0..self.n {
            out[i] = h00 * self.y_prev[i]
                + h10 * h * self.f_prev[i]
                + h01 * self.y[i]
                + h11 * h * self.f[i];
        }
    }

    fn stats(&self) -> SolverStats {
        self.stats
    }

    /// `true`: the Hermite interpolant of a step of `|hλ| ≫ 1` with a mode of amplitude `A` left
    /// errs by about `A·|hλ|/4`, so outputs are computed as step ends instead.
    fn prefers_output_stops(&self) -> bool {
        true
    }
}
