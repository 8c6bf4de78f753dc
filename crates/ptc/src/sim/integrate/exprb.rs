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
    time_derivative, validate, AdaptiveMethod, AdaptiveStages, Attempt, StepControl,
};
use super::phi::PhiFunctions;
use super::{OdeSystem, SolverStats, StepError, Stepper, Tolerances};

/// `prepare` and `initial_step` of an exponential Rosenbrock method (`AdaptiveMethod`) whose
/// fields are `ctl, y, f, f_prev, f_valid, jac_valid, v, fu, ytmp` and which has a
/// `refresh_jacobian`; `$order` is the order of Hairer's initial step.
macro_rules! exponential_prepare {
    ($order:literal) => {
        /// `F`, unless kept from the last step; `J`, unless stored; `∂F/∂t`, always.
        fn prepare(&mut self, sys: &mut S, t_limit: f64) -> Result<(), StepError> {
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

        fn initial_step(&mut self, sys: &mut S, h_max: f64) -> f64 {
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
/// f_prev, f_valid, jac_valid, jac_here, h_phi` and a `dense_output`): the shared step loop (or
/// `$step`), output instants as stops (`$stops_doc` says why), steps across kinks where
/// `$spans` says so.
macro_rules! hermite_exponential_stepper {
    ($ty:ident, $stops_doc:literal) => {
        hermite_exponential_stepper!($ty, $stops_doc, adaptive_step, |_: &$ty| false);
    };
    ($ty:ident, $stops_doc:literal, $step:path, $spans:expr) => {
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
                $step(self, sys, t_limit)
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
                self.dense_output(t, out)
            }

            fn stats(&self) -> SolverStats {
                self.ctl.stats
            }

            #[doc = $stops_doc]
            fn prefers_output_stops(&self) -> bool {
                true
            }

            #[allow(clippy::redundant_closure_call)]
            fn spans_kinks(&self) -> bool {
                ($spans)(self)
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
    /// Steps across several kinks of a piecewise-linear forcing (`exprb2` only).
    span: Span,
    /// Counts the computations of `φ_k(h_φ J)`.
    phi_generation: u64,
}

/// The work space of `exprb2`'s steps across `m = 2^p` samples of a forcing linear between its
/// kinks ([`Exprb32::span_step`]).
#[derive(Debug, Clone)]
struct Span {
    /// Spanning allowed.
    enabled: bool,
    /// `φ₀ … φ₃` at `2^levels·h_φ` and `φ₃` at `2^p·h_φ` for `p = 1 ..= levels`, valid for the
    /// stored `φ_k(h_φ J)` of generation `generation`.
    work: PhiFunctions,
    phi3: Vec<DMatrix<f64>>,
    levels: usize,
    generation: u64,
    /// `M(q)⁻¹` (column-major `n × n`) and `h_φ·φ₁`, `h_φ·φ₂` times it on the velocity rows
    /// (column-major `2n × n`).
    b: Vec<f64>,
    p1: Vec<f64>,
    p2: Vec<f64>,
    /// The ends of the pieces of a step, `d` there (row-major) and the index of the first kink
    /// after the current time in the forcing's table.
    ends: Vec<f64>,
    values: Vec<f64>,
    kink: usize,
    /// The step-size proposal of the last step across kinks, kept across steps that a stop
    /// shortened (0 before one).
    h_prop: f64,
    /// `d` at the step's start, and at a piece's start and end less it.
    d0: Vec<f64>,
    da: Vec<f64>,
    db: Vec<f64>,
    /// The increments `w_j` at the ends of the pieces of the last step across kinks
    /// (`2n` values each), and how many (0: the last step was not one).
    states: Vec<f64>,
    last_m: usize,
    /// The piece of the last dense output.
    dense_hint: std::cell::Cell<usize>,
    /// `h_φ·φ₁·F` and the state's increment (2n each).
    a: Vec<f64>,
    w: Vec<f64>,
    wn: Vec<f64>,
}

/// The longest step across kinks: `2^MAX_LEVEL` samples.
const MAX_LEVEL: usize = 12;

/// The largest `p ≤ MAX_LEVEL` with `2^p ≥ 2` samples of length `h` within the proposal `h_prop`
/// (at most `h_max`); `0` if not even two fit.
fn span_level(h_prop: f64, h_max: f64, h: f64) -> usize {
    let m = (h_prop.min(h_max) / h).floor();
    if m >= 2.0 {
        (m.log2().floor() as usize).min(MAX_LEVEL)
    } else {
        0
    }
}
/// The most states whose dense output between the kinks of a step across them is the
/// linearisation's (32 degrees of freedom).
const DENSE_MAX: usize = 64;

impl Span {
    /// The pieces of [`Exprb32::span_step`]: `w` from `0` over the first `m` pieces (`dim = 2n`
    /// states), and `da = d(t_m) − dₙ`.
    fn pieces(&mut self, phi0: &DMatrix<f64>, m: usize, n: usize) {
        let dim = 2 * n;
        self.w.fill(0.0);
        self.da.fill(0.0);
        for j in 0..m {
            for k in 0..n {
                self.db[k] = self.values[j * n + k] - self.d0[k];
            }
            for i in 0..dim {
                let mut s = self.a[i];
                for k in 0..dim {
                    s += phi0[(i, k)] * self.w[k];
                }
                for k in 0..n {
                    s += self.p1[k * dim + i] * self.da[k]
                        + self.p2[k * dim + i] * (self.db[k] - self.da[k]);
                }
                self.wn[i] = s;
            }
            std::mem::swap(&mut self.w, &mut self.wn);
            std::mem::swap(&mut self.da, &mut self.db);
            self.states.extend_from_slice(&self.w);
        }
    }

    /// [`Self::pieces`] for 4 states (2 degrees of freedom) on stack arrays.
    fn pieces4(&mut self, phi0: &[f64], m: usize) {
        let (Ok(phi0), Ok(&a), Ok(&p1), Ok(&p2), Ok(&d0)) = (
            <&[f64; 16]>::try_from(phi0),
            <&[f64; 4]>::try_from(&self.a[..]),
            <&[f64; 8]>::try_from(&self.p1[..]),
            <&[f64; 8]>::try_from(&self.p2[..]),
            <&[f64; 2]>::try_from(&self.d0[..]),
        ) else {
            self.w.fill(f64::NAN);
            return;
        };
        let mut w = [0.0; 4];
        let mut da = [0.0; 2];
        for d in self.values[..2 * m].chunks_exact(2) {
            let db = [d[0] - d0[0], d[1] - d0[1]];
            let dd = [db[0] - da[0], db[1] - da[1]];
            let mut wn = a;
            for (k, &wk) in w.iter().enumerate() {
                for (i, o) in wn.iter_mut().enumerate() {
                    *o += phi0[4 * k + i] * wk;
                }
            }
            for k in 0..2 {
                for (i, o) in wn.iter_mut().enumerate() {
                    *o += p1[4 * k + i] * da[k] + p2[4 * k + i] * dd[k];
                }
            }
            w = wn;
            da = db;
            self.states.extend_from_slice(&w);
        }
        self.w.copy_from_slice(&w);
        self.da.copy_from_slice(&da);
    }

    fn new(dim: usize) -> Self {
        let n = dim / 2;
        let v = |k: usize| vec![0.0; k];
        Self {
            enabled: false,
            work: PhiFunctions::new(dim, 3),
            phi3: (0..MAX_LEVEL).map(|_| DMatrix::zeros(dim, dim)).collect(),
            levels: 0,
            generation: u64::MAX,
            b: v(n * n),
            p1: v(dim * n),
            p2: v(dim * n),
            ends: Vec::new(),
            values: Vec::new(),
            states: Vec::new(),
            last_m: 0,
            dense_hint: std::cell::Cell::new(0),
            kink: 0,
            h_prop: 0.0,
            d0: v(n),
            da: v(n),
            db: v(n),
            a: v(dim),
            w: v(dim),
            wn: v(dim),
        }
    }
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
            span: Span::new(dim),
            phi_generation: 0,
        })
    }

    step_size_options!(Exprb32, 3);

    /// With `false`, the stepper propagates the embedded exponential Rosenbrock–Euler solution
    /// `U` instead of `U + 2h·φ₃·D` (`exprb2`): `2h·φ₃·D` is then the estimate of its local error
    /// (order 2, leading term), so the error norms and the step sizes are the ones of `exprb32`,
    /// and `F(tₙ + h, U)` of the stage serves as the next step's `Fₙ`: one right-hand side per
    /// step instead of two. On a system whose forcing is a table of samples
    /// ([`OdeSystem::forcing_table`]) its steps then span several samples where the proposal
    /// allows. The default is `true` (`exprb32`).
    #[must_use]
    pub fn with_local_extrapolation(mut self, on: bool) -> Self {
        self.extrapolate = on;
        self.span.enabled = !on && self.n.is_multiple_of(2);
        if self.span.enabled {
            // the longest step's pieces, so that no step allocates
            let span = &mut self.span;
            span.ends.reserve(1 << MAX_LEVEL);
            span.values.reserve((self.n / 2) << MAX_LEVEL);
            span.states.reserve(self.n << MAX_LEVEL);
        }
        self
    }

    /// Evaluates the Jacobian at the current point and forgets the stored `φ_k`.
    fn refresh_jacobian<S: OdeSystem + ?Sized>(&mut self, sys: &mut S) -> bool {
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
    fn stages<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, h: f64, t_new: f64) -> f64 {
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
    fn stages4<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, h: f64, t_new: f64) -> f64 {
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

impl Exprb32 {
    /// The state at `t ∈ [t_prev, t]`: after a step across kinks ([`Self::span_step`]) the
    /// linearisation's state at the kinks, and between two kinks its cubic Hermite interpolant
    /// (with the linearisation's derivatives); else the cubic Hermite interpolant of
    /// `(yₙ, Fₙ)` and `(yₙ₊₁, Fₙ₊₁)`.
    fn dense_output(&self, t: f64, out: &mut [f64]) {
        let c = &self.ctl;
        let span = &self.span;
        let m = span.last_m;
        // the step's own interpolant
        let whole = |out: &mut [f64]| {
            hermite(
                c.t_prev,
                c.t,
                &self.y_prev,
                &self.f_prev,
                &self.y,
                &self.f,
                t,
                out,
            )
        };
        if m == 0 || span.ends.get(m - 1).map(|e| e.to_bits()) != Some(c.t.to_bits()) {
            whole(out);
            return;
        }
        let dim = self.n;
        let n = dim / 2;
        // the piece `j` that holds `t`: `ends[j − 1] < t ≤ ends[j]`; outputs come in order, so
        // first the piece after the last one asked for
        let ends = &span.ends[..m];
        let holds = |j: usize| t <= ends[j] && (j == 0 || ends[j - 1] < t);
        let next = span.dense_hint.get() + 1;
        let j = if next < m && holds(next) {
            next
        } else {
            ends.partition_point(|&e| e < t).min(m - 1)
        };
        span.dense_hint.set(j);
        let tol = crate::sim::stop_tolerance(span.ends[j]);
        let state = |j: usize, out: &mut [f64]| {
            for i in 0..dim {
                out[i] = self.y_prev[i] + span.states[j * dim + i];
            }
        };
        if (span.ends[j] - t).abs() <= tol {
            state(j, out);
            return;
        }
        // `ẇ = J w + Fₙ + [0; B (d − dₙ)]` at a piece's end (`Fₙ` at the step's start)
        let rate = |j: Option<usize>, out: &mut [f64]| {
            let Some(j) = j else {
                out.copy_from_slice(&self.f_prev);
                return;
            };
            let w = &span.states[j * dim..(j + 1) * dim];
            for i in 0..dim {
                let mut s = self.f_prev[i];
                for k in 0..dim {
                    s += self.jac[(i, k)] * w[k];
                }
                if i >= n {
                    for k in 0..n {
                        let dk = span.values[j * n + k] - span.d0[k];
                        s += span.b[k * n + (i - n)] * dk;
                    }
                }
                out[i] = s;
            }
        };
        let mut y0 = [0.0; DENSE_MAX];
        let mut f0 = [0.0; DENSE_MAX];
        let mut y1 = [0.0; DENSE_MAX];
        let mut f1 = [0.0; DENSE_MAX];
        if dim > DENSE_MAX {
            // (beyond the stack buffers)
            whole(out);
            return;
        }
        let (y0, f0, y1, f1) = (
            &mut y0[..dim],
            &mut f0[..dim],
            &mut y1[..dim],
            &mut f1[..dim],
        );
        let t0 = if j == 0 {
            y0.copy_from_slice(&self.y_prev);
            c.t_prev
        } else {
            state(j - 1, y0);
            span.ends[j - 1]
        };
        rate(j.checked_sub(1), f0);
        state(j, y1);
        rate(Some(j), f1);
        hermite(t0, span.ends[j], y0, f0, y1, f1, t, out);
    }

    /// One accepted step to at most `t_limit`: for `exprb2` on a system whose forcing is the
    /// linear interpolation of a table ([`OdeSystem::forcing_table`]) a step across several of
    /// its kinks ([`Self::span_step`]) where it can take one, else the adaptive step to
    /// `t_limit` or to the next kink before it.
    fn step_any(&mut self, sys: &mut dyn OdeSystem, t_limit: f64) -> Result<(), StepError> {
        if !self.span.enabled {
            return adaptive_step(self, sys, t_limit);
        }
        let t = self.ctl.t;
        self.span.last_m = 0;
        if self.ctl.h <= 0.0 {
            // after a reset
            self.span.h_prop = 0.0;
        }
        // the kinks ahead, up to `t_limit` and as many as the longest step can span
        let tol = crate::sim::stop_tolerance(t);
        let lim_tol = crate::sim::stop_tolerance(t_limit);
        let span = &mut self.span;
        span.ends.clear();
        span.values.clear();
        let Some((times, values)) = sys.forcing_table() else {
            return adaptive_step(self, sys, t_limit);
        };
        let n = self.n / 2;
        if values.len() != n * times.len() {
            return adaptive_step(self, sys, t_limit);
        }
        // the first kink after `t` (one within round-off counts as passed, as in the driver),
        // from the last step's when it is still ahead
        let mut k = span.kink;
        if k == 0 || k > times.len() || times[k - 1] > t + tol {
            k = times.partition_point(|&x| x <= t + tol);
        } else {
            while k < times.len() && times[k] <= t + tol {
                k += 1;
            }
        }
        span.kink = k;
        let Some(&k1) = times.get(k).filter(|&&x| x < t_limit) else {
            return adaptive_step(self, sys, t_limit);
        };
        // the pieces of one sample period `h` each: their ends and `d` there (the start's row
        // `k − 1`, on which the first piece starts)
        let h = k1 - t;
        // the proposal of the last step's error (the adaptive step keeps `h` where it lies in
        // `[h, 2.5h)` and is held to the stops), or of the last step across kinks if a stop
        // shortened the steps since; no pieces where the stored `φ_k` are not of one sample
        let c = &self.ctl;
        let level = if self.f_valid && (h - self.h_phi).abs() <= SAME_H * h {
            span_level(
                c.h.max((t - c.t_prev) * self.fac).max(span.h_prop),
                c.h_max,
                h,
            )
        } else {
            0
        };
        let same = |len: f64| (len - h).abs() <= SAME_H * h;
        if level > 0 && k > 0 && (times[k - 1] - t).abs() <= tol {
            span.d0.copy_from_slice(&values[(k - 1) * n..k * n]);
            let mut start = t;
            for (j, &end) in times[k..].iter().enumerate().take(1 << level) {
                if !same(end - start) || end > t_limit + lim_tol {
                    break;
                }
                let row = &values[(k + j) * n..(k + j + 1) * n];
                if end >= t_limit - lim_tol {
                    span.ends.push(end.min(t_limit));
                    span.values.extend_from_slice(row);
                    break;
                }
                span.ends.push(end);
                span.values.extend_from_slice(row);
                start = end;
            }
        }
        if self.span.ends.len() >= 2 && self.span_step(sys, level)? {
            return Ok(());
        }
        adaptive_step(self, sys, k1)
    }

    /// A step of `exprb2` across `m = 2^p ≥ 2` pieces of the forcing from the current point,
    /// ending on a kink (or on the limit within round-off of one): the pieces collected by
    /// [`Self::step_any`], each of the sample period `h` of the stored `φ_k`. With
    /// `w = y − yₙ`, `Fₙ = F(tₙ, yₙ)`, `φ_k = φ_k(hJ)` and `B = M(qₙ)⁻¹`, the linearisation
    /// `ẇ = J w + Fₙ + [0; B (d(t) − dₙ)]` is integrated exactly piece by piece (`d` linear on
    /// each):
    ///
    /// ```text
    /// w_{j+1} = φ₀ w_j + h φ₁ Fₙ + h φ₁ [0; B (d_j − dₙ)] + h φ₂ [0; B (d_{j+1} − d_j)]
    /// ```
    ///
    /// (for `m = 1` the step of `exprb2` itself), `U = yₙ + w_m` and, as in `exprb32`, the
    /// defect `D = F(t_m, U) − Fₙ − J w_m − [0; B (d_m − dₙ)]` gives the error estimate
    /// `2H·φ₃(HJ)·D` of the step `H = mh`, with `φ₃(HJ)` from `p` doublings of the stored
    /// `φ_k` (kept for each `p` until they change). The step-size rule is `exprb32`'s, in
    /// whole powers of two of samples, and a step shortened by the limit does not shrink the
    /// next; a rejected step with a Jacobian from an earlier point renews it.
    ///
    /// `level_proposed` is the `p` of the proposal ([`span_level`]), which [`Self::step_any`]
    /// collected at most `2^p` pieces for.
    ///
    /// `Ok(false)` (nothing done) where such a step does not apply: the stored `φ_k` are not of
    /// the sample period, fewer than two pieces are proposed or collected, the controller is not
    /// time-invariant, or a rejected step renewed the Jacobian (the adaptive step then takes
    /// the next piece with the new `φ_k`).
    fn span_step<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        level_proposed: usize,
    ) -> Result<bool, StepError> {
        let t = self.ctl.t;
        let h = self.span.ends[0] - t;
        if self.h_phi.is_nan() || (h - self.h_phi).abs() > SAME_H * h || !self.f_valid {
            return Ok(false);
        }
        if !self.jac_valid && !self.refresh_jacobian(sys) {
            return Err(StepError::NonFinite { t });
        }
        if self.h_phi.is_nan() {
            // the fresh Jacobian's `φ_k` come from the next adaptive step
            return Ok(false);
        }
        let dim = self.n;
        let n = dim / 2;
        let mut level = level_proposed.min(self.span.ends.len().ilog2() as usize);
        if level == 0 {
            return Ok(false);
        }
        let span = &mut self.span;
        // `B = M(qₙ)⁻¹`, and `h φ₁`, `h φ₂` on the velocity rows times `B`
        if !sys.forcing_gain(t, &self.y, &mut span.b) {
            return Ok(false);
        }
        let [phi0, phi1, phi2, _] = &self.phi.phi[..] else {
            unreachable!("PhiFunctions::new(dim, 3) stores four matrices")
        };
        for j in 0..n {
            for i in 0..dim {
                let (mut s1, mut s2) = (0.0, 0.0);
                for k in 0..n {
                    let bkj = span.b[j * n + k];
                    s1 += phi1[(i, n + k)] * bkj;
                    s2 += phi2[(i, n + k)] * bkj;
                }
                span.p1[j * dim + i] = h * s1;
                span.p2[j * dim + i] = h * s2;
            }
        }
        for i in 0..dim {
            let mut s = 0.0;
            for k in 0..dim {
                s += phi1[(i, k)] * self.f[k];
            }
            span.a[i] = h * s;
        }
        loop {
            let m = 1usize << level;
            // the pieces: `w` and `da = d(t_m) − dₙ`
            span.states.clear();
            if dim == 4 {
                span.pieces4(phi0.as_slice(), m);
            } else {
                span.pieces(phi0, m, n);
            }
            let t_new = span.ends[m - 1];
            let big_h = t_new - t;
            for i in 0..dim {
                self.u[i] = self.y[i] + span.w[i];
            }
            sys.rhs(t_new, &self.u, &mut self.fnew);
            self.ctl.stats.rhs_evaluations += 1;
            // φ₃ at 2^level·h
            if span.generation != self.phi_generation {
                span.generation = self.phi_generation;
                span.levels = 0;
                for k in 0..4 {
                    span.work.phi[k].copy_from(&self.phi.phi[k]);
                }
            }
            // (a doubling is `p + 1 = 4` matrix products, a fraction of an evaluation of the
            // `φ_k`: not counted as one)
            while span.levels < level {
                span.work.double();
                span.phi3[span.levels].copy_from(&span.work.phi[3]);
                span.levels += 1;
            }
            let phi3 = &span.phi3[level - 1];
            // D = F(t_m, U) − Fₙ − J w − [0; B (d_m − dₙ)]
            for i in 0..dim {
                let mut jw = 0.0;
                for k in 0..dim {
                    jw += self.jac[(i, k)] * span.w[k];
                }
                let mut forcing = 0.0;
                if i >= n {
                    for k in 0..n {
                        forcing += span.b[k * n + (i - n)] * span.da[k];
                    }
                }
                self.d[i] = self.fnew[i] - self.f[i] - jw - forcing;
            }
            for i in 0..dim {
                let mut s = 0.0;
                for k in 0..dim {
                    s += phi3[(i, k)] * self.d[k];
                }
                self.e[i] = 2.0 * big_h * s;
            }
            let err = if all_finite(&self.fnew) && all_finite(&self.u) {
                let e = &self.e;
                err_norm(dim, &self.ctl.tol, &self.y, &self.u, |i| e[i])
            } else {
                f64::NAN
            };
            if err <= 1.0 {
                self.fac = step_ratio::<3>(err);
                // a step shortened by the limit does not shrink the next proposal
                let proposal = big_h * self.fac;
                span.h_prop = if level < level_proposed {
                    proposal.max(span.h_prop)
                } else {
                    proposal
                };
                let renew = !self.jac_here && self.fac < KEEP;
                std::mem::swap(&mut self.y_prev, &mut self.y);
                self.y.copy_from_slice(&self.u);
                std::mem::swap(&mut self.f_prev, &mut self.f);
                std::mem::swap(&mut self.f, &mut self.fnew);
                self.jac_here = false;
                if renew {
                    self.jac_valid = false;
                }
                span.last_m = m;
                let c = &mut self.ctl;
                c.t_prev = t;
                c.t = t_new;
                c.h = (big_h * self.fac).min(c.h_max);
                c.last_accepted = (err, big_h);
                c.stats.steps += 1;
                return Ok(true);
            }
            self.ctl.stats.rejected += 1;
            let ratio = if err.is_finite() {
                reject_ratio::<3>(err)
            } else {
                FAC_MIN
            };
            self.ctl.h = big_h * ratio;
            span.h_prop = self.ctl.h;
            if !self.jac_here {
                // renewed; its `φ_k` come from the next adaptive step
                if !self.refresh_jacobian(sys) {
                    return Err(StepError::NonFinite { t });
                }
                return Ok(false);
            }
            level = level.min(span_level(self.ctl.h, self.ctl.h_max, h));
            if level == 0 {
                return Ok(false);
            }
        }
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

    /// `h_new/h = 0.9·err^(−1/3)` within `[0.2, 5]`.
    fn accepted(&mut self, err: f64, h: f64) -> f64 {
        self.fac = step_ratio::<3>(err);
        h * self.fac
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

impl<S: OdeSystem + ?Sized> AdaptiveStages<S> for Exprb32 {
    exponential_prepare!(3);

    /// Computes `φ_k(hJ)` unless stored for this `h`, the stages, and for an error `≤ 1` also
    /// `F` at the new point (non-finite: the attempt counts as non-finite); without local
    /// extrapolation the new point is the stage, whose `F` is known.
    fn attempt(&mut self, sys: &mut S, h: f64, t_new: f64) -> Attempt {
        if (h - self.h_phi).abs() > SAME_H * h || self.h_phi.is_nan() {
            if !self.phi.compute(&self.jac, h) {
                return Attempt::Fail(StepError::NonFinite { t: self.ctl.t });
            }
            self.phi_generation += 1;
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

    /// The same step with a fresh Jacobian if the stored one is from an earlier point, else
    /// `h·0.9·err^(−1/3)` within `[0.2h, h]`.
    fn rejected(&mut self, sys: &mut S, err: f64, h: f64) -> Result<f64, StepError> {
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
}

hermite_exponential_stepper!(
    Exprb32,
    "`true`: the Hermite interpolant of a step of `|hλ| ≫ 1` with a mode of amplitude `A` left \
     errs by about `A·|hλ|/4`, so outputs are computed as step ends instead.",
    Exprb32::step_any,
    |s: &Exprb32| s.span.enabled
);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::integrate::Dopri5;

    /// `q̈ = −K q − C q̇ + B d(t)` on two joints, `d` the linear interpolation of a table of
    /// 10 ms samples: linear, so that `exprb2`'s steps across samples are exact.
    struct LinearForced {
        k: [f64; 2],
        c: [f64; 2],
        b: [f64; 4],
        t: Vec<f64>,
        d: Vec<f64>,
        /// `false`: no table (a stepper then stops only where it is told).
        table: bool,
    }

    impl LinearForced {
        fn new(table: bool) -> Self {
            let t: Vec<f64> = (0..=300).map(|k| k as f64 * 0.01).collect();
            // a deterministic sequence in [−1, 1]
            let mut x = 12345u64;
            let d = (0..2 * t.len())
                .map(|_| {
                    x = x
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
                })
                .collect();
            Self {
                k: [400.0, 2500.0],
                c: [30.0, 90.0],
                b: [0.5, 0.1, 0.1, 0.8],
                t,
                d,
                table,
            }
        }
        fn d_at(&self, t: f64) -> [f64; 2] {
            let last = self.t.len() - 1;
            let k = ((t / 0.01).floor() as usize).min(last - 1);
            let w = ((t - self.t[k]) / 0.01).clamp(0.0, 1.0);
            [0, 1].map(|i| self.d[2 * k + i] + w * (self.d[2 * k + 2 + i] - self.d[2 * k + i]))
        }
    }

    impl OdeSystem for LinearForced {
        fn dim(&self) -> usize {
            4
        }
        fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
            let d = self.d_at(t);
            dy[0] = y[2];
            dy[1] = y[3];
            for i in 0..2 {
                let bd = self.b[i] * d[0] + self.b[2 + i] * d[1];
                dy[2 + i] = -self.k[i] * y[i] - self.c[i] * y[2 + i] + bd;
            }
        }
        fn jacobian(&mut self, _t: f64, _y: &[f64], jac: &mut DMatrix<f64>) -> bool {
            jac.fill(0.0);
            jac[(0, 2)] = 1.0;
            jac[(1, 3)] = 1.0;
            for i in 0..2 {
                jac[(2 + i, i)] = -self.k[i];
                jac[(2 + i, 2 + i)] = -self.c[i];
            }
            true
        }
        fn time_derivative(&mut self, t: f64, _y: &[f64], dfdt: &mut [f64]) -> bool {
            let k = ((t * (1.0 + 1e-12) / 0.01).floor() as usize).min(self.t.len() - 2);
            let r = [0, 1].map(|i| (self.d[2 * k + 2 + i] - self.d[2 * k + i]) / 0.01);
            dfdt[0] = 0.0;
            dfdt[1] = 0.0;
            for i in 0..2 {
                dfdt[2 + i] = self.b[i] * r[0] + self.b[2 + i] * r[1];
            }
            true
        }
        fn forcing_table(&self) -> Option<(&[f64], &[f64])> {
            self.table.then_some((&self.t[..], &self.d[..]))
        }
        fn forcing_gain(&mut self, _t: f64, _y: &[f64], b: &mut [f64]) -> bool {
            b.copy_from_slice(&self.b);
            true
        }
    }

    /// On a linear system with a piecewise-linear forcing, `exprb2`'s steps across several
    /// samples give the exact solution: the same as Dormand–Prince at rtol 1e-13 stopped at
    /// every sample, to 1e-11 of the solution's size, in far fewer steps than samples; and the
    /// same as `exprb2` stopped at every sample.
    #[test]
    fn steps_across_samples_are_exact_for_a_linear_system() {
        let tol = Tolerances {
            rtol: 1e-8,
            atol: 1e-10,
        };
        let y0 = [0.01, -0.02, 0.0, 0.1];
        let mut sys = LinearForced::new(true);
        let mut spanning = Exprb32::new(4, tol)
            .unwrap()
            .with_local_extrapolation(false);
        assert!(spanning.spans_kinks());
        spanning.reset(&mut sys, 0.0, &y0);
        let mut steps = 0;
        while spanning.t() < 3.0 {
            spanning.step(&mut sys, 3.0).unwrap();
            steps += 1;
        }
        // the reference and `exprb2` without the table, stopped at every sample
        let mut plain = LinearForced::new(false);
        let mut reference = Dopri5::new(
            4,
            Tolerances {
                rtol: 1e-13,
                atol: 1e-16,
            },
        )
        .unwrap();
        reference.reset(&mut plain, 0.0, &y0);
        let mut per_sample = Exprb32::new(4, tol)
            .unwrap()
            .with_local_extrapolation(false);
        per_sample.reset(&mut plain, 0.0, &y0);
        for k in 1..=300 {
            let tk = k as f64 * 0.01;
            reference.advance_to(&mut plain, tk).unwrap();
            per_sample.advance_to(&mut plain, tk).unwrap();
        }
        let size = reference.y().iter().fold(0.0f64, |a, v| a.max(v.abs()));
        assert!(size > 1e-4, "the forcing moves the state: {size:e}");
        for i in 0..4 {
            let (a, b, c) = (spanning.y()[i], reference.y()[i], per_sample.y()[i]);
            assert!((a - b).abs() <= 1e-11 * size, "y[{i}]: {a:e} against {b:e}");
            assert!((a - c).abs() <= 1e-11 * size, "y[{i}]: {a:e} against {c:e}");
        }
        assert!(steps * 10 < 300, "{steps} steps for 300 samples");
        assert!(per_sample.stats().steps >= 300);
    }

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
