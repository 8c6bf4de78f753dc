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
//!
//! Without local extrapolation ([`Exprb32::with_local_extrapolation`]) the method propagates `U`,
//! the exponential Rosenbrock–Euler solution (order 2, exact for a linear problem with the exact
//! Jacobian), whose local error `2h·φ₃·D` estimates to leading order. `F(tₙ + h, U)`, evaluated
//! for `D`, is then the next step's `Fₙ`: one right-hand side per step instead of two, with the
//! same error estimates and so the same step sizes (`exprb2`, [`crate::sim::Method::Exprb2`]).
// Index loops over several equally long buffers read more clearly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

use super::common::{
    adaptive_step, all_finite, err_norm, hermite, hinit, jacobian, step_size_options,
    time_derivative, validate, AdaptiveMethod, Attempt, StepControl,
};
use super::phi::PhiFunctions;
use super::{OdeSystem, SolverStats, StepError, Stepper, Tolerances};

/// `prepare` and `initial_step` of an exponential Rosenbrock method (`AdaptiveMethod`) whose
/// fields are `ctl, y, f, f_prev, f_valid, jac_valid, v, fu, ytmp` and which has a
/// `refresh_jacobian`; `$order` is the order of Hairer's initial step.
macro_rules! exponential_prepare {
    ($order:literal) => {
        /// `F`, unless kept from the last step; `J`, unless stored; `∂F/∂t`, always.
        fn prepare(&mut self, sys: &mut dyn OdeSystem, t_limit: f64) -> Result<(), StepError> {
            let t = self.ctl.t;
            if !self.f_valid {
                sys.rhs(t, &self.y, &mut self.f);
                self.ctl.stats.rhs_evaluations += 1;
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
                &mut self.ctl.stats,
            ) {
                return Err(StepError::NonFinite { t });
            }
            Ok(())
        }

        fn initial_step(&mut self, sys: &mut dyn OdeSystem, h_max: f64) -> f64 {
            hinit(
                sys,
                self.ctl.t,
                &self.y,
                &self.f,
                &self.ctl.tol,
                h_max,
                $order,
                &mut self.ytmp,
                &mut self.fu,
                &mut self.ctl.stats,
            )
        }
    };
}
pub(super) use exponential_prepare;

/// The `Stepper` impl of an exponential Rosenbrock method `$ty` (fields `n, ctl, y, y_prev, f,
/// f_prev, f_valid, jac_valid, jac_here, h_phi`): the shared step loop, the cubic Hermite
/// interpolant of the last step, output instants as stops (`$stops_doc` says why).
macro_rules! hermite_exponential_stepper {
    ($ty:ident, $stops_doc:literal) => {
        impl Stepper for $ty {
            fn reset(&mut self, sys: &mut dyn OdeSystem, t0: f64, y0: &[f64]) {
                assert_eq!(
                    y0.len(),
                    self.n,
                    concat!(stringify!($ty), "::reset: y0 has the wrong length")
                );
                assert_eq!(
                    sys.dim(),
                    self.n,
                    concat!(stringify!($ty), "::reset: system has the wrong dimension")
                );
                self.ctl.reset(t0);
                self.y.copy_from_slice(y0);
                self.y_prev.copy_from_slice(y0);
                self.f_valid = false;
                self.jac_valid = false;
                self.jac_here = false;
                self.h_phi = f64::NAN;
            }

            fn step(&mut self, sys: &mut dyn OdeSystem, t_limit: f64) -> Result<(), StepError> {
                adaptive_step(self, sys, t_limit)
            }

            fn t(&self) -> f64 {
                self.ctl.t
            }

            fn t_prev(&self) -> f64 {
                self.ctl.t_prev
            }

            fn y(&self) -> &[f64] {
                &self.y
            }

            fn interpolate(&self, t: f64, out: &mut [f64]) {
                let c = &self.ctl;
                hermite(
                    c.t_prev,
                    c.t,
                    &self.y_prev,
                    &self.f_prev,
                    &self.y,
                    &self.f,
                    t,
                    out,
                );
            }

            fn stats(&self) -> SolverStats {
                self.ctl.stats
            }

            #[doc = $stops_doc]
            fn prefers_output_stops(&self) -> bool {
                true
            }
        }
    };
}
pub(super) use hermite_exponential_stepper;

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

/// Errors at most this small propose [`FAC_MAX`] in [`step_ratio`] of order `p`: half of
/// `(SAFE/FAC_MAX)^p`, below which `SAFE·err^(−1/p)` exceeds `FAC_MAX` by 26 % (`p = 3`) or 19 %
/// (`p = 4`), far beyond `powf`'s rounding.
const fn err_at_fac_max(p: u32) -> f64 {
    let mut bound = 0.5;
    let mut i = 0;
    while i < p {
        bound *= SAFE / FAC_MAX;
        i += 1;
    }
    bound
}

/// The step-size rule of the exponential methods with an error estimate of order `P` (3 for
/// `exprb32`, 4 for `exprb43`) after an accepted step: `h_new/h = SAFE·err^(−1/P)` within
/// `[FAC_MIN, FAC_MAX]`, without a `powf` for errors that propose `FAC_MAX` by far
/// ([`err_at_fac_max`]).
#[inline]
pub(super) fn step_ratio<const P: u32>(err: f64) -> f64 {
    if err <= const { err_at_fac_max(P) } {
        FAC_MAX
    } else {
        (SAFE * err.powf(-1.0 / P as f64)).clamp(FAC_MIN, FAC_MAX)
    }
}

/// [`step_ratio`] after a rejected step: within `[FAC_MIN, 1]`.
#[inline]
pub(super) fn reject_ratio<const P: u32>(err: f64) -> f64 {
    (SAFE * err.powf(-1.0 / P as f64)).clamp(FAC_MIN, 1.0)
}

/// Adaptive exponential Rosenbrock method `exprb32` (Hochbruck, Ostermann & Schweitzer 2009)
/// with Jacobian and matrix-function reuse, for stiff systems whose Jacobian varies slowly: the
/// closed loop after the PTC's gains are frozen.
///
/// Per step: two right-hand-side evaluations (`F` at the stage and at the new point, which is
/// the next step's `Fₙ`; only the first without local extrapolation, `exprb2`, see
/// [`Self::with_local_extrapolation`]) and one for `∂F/∂t` (forward difference as in
/// [`super::Rodas4`], unless [`OdeSystem::time_derivative`] provides it). The Jacobian `J`
/// (from [`OdeSystem::jacobian`] or forward differences) and the matrices `φ₁, φ₂, φ₃` of `hJ`
/// (scaling and modified squaring, Skaflestad & Wright 2009) are kept across steps: `J` is
/// re-evaluated only when a step with a Jacobian from an earlier point is rejected, and the
/// `φ_k` only when `J` or `h` changes. To make that rare the controller keeps `h` while the
/// proposed step lies in `[h, 2.5h)`. A stale Jacobian is safe: the error estimate `2h·φ₃·D`
/// contains `(∂F/∂y − J)·(U − yₙ)`, so steps it spoils are rejected and redone with a fresh `J`.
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
    ctl: StepControl,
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
    /// The step-size ratio of the last accepted attempt.
    fac: f64,
    /// `true`: the order-3 solution `U + 2h·φ₃·D` is propagated (`exprb32`); `false`: `U`
    /// (`exprb2`).
    extrapolate: bool,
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
            ctl: StepControl::new(tol),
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
            fac: 1.0,
            extrapolate: true,
        })
    }

    step_size_options!(Exprb32, 3);

    /// With `false`, the stepper propagates the embedded exponential Rosenbrock–Euler solution
    /// `U` instead of `U + 2h·φ₃·D` (`exprb2`): `2h·φ₃·D` is then the estimate of its local error
    /// (order 2, leading term), so the error norms and the step sizes are the ones of `exprb32`,
    /// and `F(tₙ + h, U)` of the stage serves as the next step's `Fₙ`: one right-hand side per
    /// step instead of two. The default is `true` (`exprb32`).
    #[must_use]
    pub fn with_local_extrapolation(mut self, on: bool) -> Self {
        self.extrapolate = on;
        self
    }

    /// Evaluates the Jacobian at the current point and forgets the stored `φ_k`.
    fn refresh_jacobian(&mut self, sys: &mut dyn OdeSystem) -> bool {
        let ok = jacobian(
            sys,
            self.ctl.t,
            &self.y,
            &self.f,
            &mut self.jac,
            &mut self.ytmp,
            &mut self.fu,
            &mut self.ctl.stats,
        );
        self.jac_valid = ok;
        self.jac_here = ok;
        self.h_phi = f64::NAN;
        ok
    }

    /// One attempt of size `h` ending at `t_new` with the stored `φ_k(hJ)`: fills `ynew` and `e`,
    /// returns the error norm (NaN if the stage is non-finite).
    fn stages(&mut self, sys: &mut dyn OdeSystem, h: f64, t_new: f64) -> f64 {
        let n = self.n;
        if n == 4 {
            return self.stages4(sys, h, t_new);
        }
        let [_, phi1, phi2, phi3] = &self.phi.phi[..] else {
            unreachable!("PhiFunctions::new(dim, 3) stores four matrices")
        };
        // Column-major `n × n` slices and `n`-long vectors: the loops need no bounds checks.
        let nn = n * n;
        let (phi1, phi2, phi3) = (
            &phi1.as_slice()[..nn],
            &phi2.as_slice()[..nn],
            &phi3.as_slice()[..nn],
        );
        // w = h·φ₁·F + h²·φ₂·v
        {
            let (f, v, y) = (&self.f[..n], &self.v[..n], &self.y[..n]);
            let (w, u) = (&mut self.w[..n], &mut self.u[..n]);
            for i in 0..n {
                let mut s1 = 0.0;
                let mut s2 = 0.0;
                for j in 0..n {
                    s1 += phi1[j * n + i] * f[j];
                    s2 += phi2[j * n + i] * v[j];
                }
                w[i] = h * (s1 + h * s2);
                u[i] = y[i] + w[i];
            }
        }
        sys.rhs(t_new, &self.u, &mut self.fu);
        self.ctl.stats.rhs_evaluations += 1;
        if !all_finite(&self.fu) {
            return f64::NAN;
        }
        // D = F(t+h, U) − F − J·w − h·v
        {
            let jac = &self.jac.as_slice()[..nn];
            let (fu, f, v, w) = (&self.fu[..n], &self.f[..n], &self.v[..n], &self.w[..n]);
            let d = &mut self.d[..n];
            for i in 0..n {
                let mut jw = 0.0;
                for j in 0..n {
                    jw += jac[j * n + i] * w[j];
                }
                d[i] = fu[i] - f[i] - jw - h * v[i];
            }
        }
        {
            let ext = self.extrapolate;
            let (d, u) = (&self.d[..n], &self.u[..n]);
            let (e, ynew) = (&mut self.e[..n], &mut self.ynew[..n]);
            for i in 0..n {
                let mut s = 0.0;
                for j in 0..n {
                    s += phi3[j * n + i] * d[j];
                }
                e[i] = 2.0 * h * s;
                ynew[i] = if ext { u[i] + e[i] } else { u[i] };
            }
        }
        if !all_finite(&self.ynew) {
            return f64::NAN;
        }
        let e = &self.e;
        err_norm(n, &self.ctl.tol, &self.y, &self.ynew, |i| e[i])
    }
}

impl Exprb32 {
    /// [`Self::stages`] for 4 states (the two-link loops), two components at a time on SIMD
    /// lanes ([`mat_vec4`]): each lane does the general loops' operations in their order (the
    /// same bits), and the stage and the new point are stored 16 bytes at a time, the width at
    /// which the two-link right-hand side loads its state.
    fn stages4(&mut self, sys: &mut dyn OdeSystem, h: f64, t_new: f64) -> f64 {
        use wide::f64x2;
        let [_, phi1, phi2, phi3] = &self.phi.phi[..] else {
            unreachable!("PhiFunctions::new(dim, 3) stores four matrices")
        };
        let (Ok(phi1), Ok(phi2), Ok(phi3), Ok(jac)) = (
            <&[f64; 16]>::try_from(phi1.as_slice()),
            <&[f64; 16]>::try_from(phi2.as_slice()),
            <&[f64; 16]>::try_from(phi3.as_slice()),
            <&[f64; 16]>::try_from(self.jac.as_slice()),
        ) else {
            return f64::NAN;
        };
        let four = |v: &[f64]| <[f64; 4]>::try_from(v).unwrap_or([f64::NAN; 4]);
        let pairs = |v: [f64; 4]| [f64x2::new([v[0], v[1]]), f64x2::new([v[2], v[3]])];
        let store = |dst: &mut [f64], v: [f64x2; 2]| {
            let ([a, b], [c, d]) = (v[0].to_array(), v[1].to_array());
            dst.copy_from_slice(&[a, b, c, d]);
        };
        let (f, v, y) = (four(&self.f), four(&self.v), four(&self.y));
        let hv = f64x2::splat(h);
        // w = h·φ₁·F + h²·φ₂·v
        let (s1, s2) = (mat_vec4(phi1, &f), mat_vec4(phi2, &v));
        let (yp, vp, fp) = (pairs(y), pairs(v), pairs(f));
        let w = [0, 1].map(|p| hv * (s1[p] + hv * s2[p]));
        let u = [0, 1].map(|p| yp[p] + w[p]);
        store(&mut self.w, w);
        store(&mut self.u, u);
        sys.rhs(t_new, &self.u, &mut self.fu);
        self.ctl.stats.rhs_evaluations += 1;
        if !all_finite(&self.fu) {
            return f64::NAN;
        }
        // D = F(t+h, U) − F − J·w − h·v
        let jw = mat_vec4(jac, &four(&self.w));
        let fu = pairs(four(&self.fu));
        let d = [0, 1].map(|p| fu[p] - fp[p] - jw[p] - hv * vp[p]);
        store(&mut self.d, d);
        let s3 = mat_vec4(phi3, &four(&self.d));
        let e = [0, 1].map(|p| f64x2::splat(2.0 * h) * s3[p]);
        store(&mut self.e, e);
        if self.extrapolate {
            store(&mut self.ynew, [0, 1].map(|p| u[p] + e[p]));
        } else {
            store(&mut self.ynew, u);
        }
        if !all_finite(&self.ynew) {
            return f64::NAN;
        }
        let e = &self.e;
        err_norm(4, &self.ctl.tol, &self.y, &self.ynew, |i| e[i])
    }
}

/// `Σⱼ a[4j + i]·x[j]` for `i = 0..4`, `a` a column-major `4 × 4` matrix, as two SIMD lanes of
/// rows `0, 1` and `2, 3`: each sum starts from `0.0` and adds the terms in the order of `j`, as
/// the general loops do.
#[inline(always)]
fn mat_vec4(a: &[f64; 16], x: &[f64; 4]) -> [wide::f64x2; 2] {
    use wide::f64x2;
    let mut s = [f64x2::splat(0.0); 2];
    for (j, &xj) in x.iter().enumerate() {
        let xv = f64x2::splat(xj);
        for (p, sp) in s.iter_mut().enumerate() {
            *sp += f64x2::new([a[4 * j + 2 * p], a[4 * j + 2 * p + 1]]) * xv;
        }
    }
    s
}

impl AdaptiveMethod for Exprb32 {
    fn control(&mut self) -> &mut StepControl {
        &mut self.ctl
    }

    exponential_prepare!(3);

    /// Computes `φ_k(hJ)` unless stored for this `h`, the stages, and for an error `≤ 1` also
    /// `F` at the new point (non-finite: the attempt counts as non-finite); without local
    /// extrapolation the new point is the stage, whose `F` is known.
    fn attempt(&mut self, sys: &mut dyn OdeSystem, h: f64, t_new: f64) -> Attempt {
        if (h - self.h_phi).abs() > SAME_H * h || self.h_phi.is_nan() {
            if !self.phi.compute(&self.jac, h) {
                return Attempt::Fail(StepError::NonFinite { t: self.ctl.t });
            }
            self.h_phi = h;
            self.ctl.stats.matrix_functions += 1;
        }
        let mut err = self.stages(sys, h, t_new);
        if !self.extrapolate {
            // `fu` is scratch (`F` at the stage, `∂F/∂t`, the Jacobian's columns)
            std::mem::swap(&mut self.fnew, &mut self.fu);
        } else if err <= 1.0 {
            sys.rhs(t_new, &self.ynew, &mut self.fnew);
            self.ctl.stats.rhs_evaluations += 1;
            if !all_finite(&self.fnew) {
                err = f64::NAN;
            }
        }
        Attempt::Error(err)
    }

    /// `h_new/h = 0.9·err^(−1/3)` within `[0.2, 5]`.
    fn accepted(&mut self, err: f64, h: f64) -> f64 {
        self.fac = step_ratio::<3>(err);
        h * self.fac
    }

    /// The same step with a fresh Jacobian if the stored one is from an earlier point, else
    /// `h·0.9·err^(−1/3)` within `[0.2h, h]`.
    fn rejected(&mut self, sys: &mut dyn OdeSystem, err: f64, h: f64) -> Result<f64, StepError> {
        if !self.jac_here {
            // The Jacobian is from an earlier point: renew it and retry the same step.
            if !self.refresh_jacobian(sys) {
                return Err(StepError::NonFinite { t: self.ctl.t });
            }
            Ok(h)
        } else {
            Ok(h * reject_ratio::<3>(err))
        }
    }

    /// Keeps the step of the stored `φ_k` if the proposal lies in `[h_φ, 2.5·h_φ)`.
    fn commit(&mut self, _h: f64, h_next: f64) -> f64 {
        let mut h_next = h_next;
        if h_next >= self.h_phi && h_next < KEEP * self.h_phi {
            h_next = self.h_phi;
        }
        // A Jacobian from an earlier point that keeps the step from growing is renewed at
        // the next step (else small steps, each accepted, would never renew it).
        let renew = !self.jac_here && self.fac < KEEP;
        std::mem::swap(&mut self.y_prev, &mut self.y);
        std::mem::swap(&mut self.y, &mut self.ynew);
        std::mem::swap(&mut self.f_prev, &mut self.f);
        std::mem::swap(&mut self.f, &mut self.fnew);
        self.jac_here = false;
        if renew {
            self.jac_valid = false;
        }
        h_next
    }
}

hermite_exponential_stepper!(
    Exprb32,
    "`true`: the Hermite interpolant of a step of `|hλ| ≫ 1` with a mode of amplitude `A` left \
     errs by about `A·|hλ|/4`, so outputs are computed as step ends instead."
);

#[cfg(test)]
mod tests {
    use super::*;

    /// Below [`err_at_fac_max`] the step-size rule's `powf` would give [`FAC_MAX`] too, for both
    /// orders: on a grid from the smallest normal error to the bound itself (`powf` is
    /// monotone); and the bound is not far below where the ratio leaves `FAC_MAX`.
    #[test]
    fn errors_below_the_bound_propose_the_largest_ratio() {
        for p in [3u32, 4] {
            let e = -1.0 / f64::from(p);
            let bound = err_at_fac_max(p);
            let mut err = bound;
            while err > f64::MIN_POSITIVE {
                assert_eq!(
                    (SAFE * err.powf(e)).clamp(FAC_MIN, FAC_MAX),
                    FAC_MAX,
                    "p = {p}"
                );
                err *= 0.83;
            }
            let edge = (SAFE / FAC_MAX).powi(p as i32);
            assert!((SAFE * (1.01 * edge).powf(e)) < FAC_MAX);
            assert!(bound >= 0.49 * edge);
        }
        // the rule itself, on both sides of the bound
        for err in [1e-30, err_at_fac_max(3), 0.01, 0.5, 1.0, 3.0] {
            let want = (SAFE * err.powf(-1.0 / 3.0)).clamp(FAC_MIN, FAC_MAX);
            assert_eq!(step_ratio::<3>(err), want, "err = {err}");
        }
        for err in [1e-30, err_at_fac_max(4), 0.01, 0.5, 1.0, 3.0] {
            let want = (SAFE * err.powf(-0.25)).clamp(FAC_MIN, FAC_MAX);
            assert_eq!(step_ratio::<4>(err), want, "err = {err}");
        }
    }
}
