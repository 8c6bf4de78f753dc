//! Helpers shared by the steppers: the adaptive step loop ([`adaptive_step`], driven by an
//! [`AdaptiveMethod`]), the cubic Hermite interpolant, validation, the weighted RMS error norm,
//! Hairer's initial step size, finite-difference derivatives and a small in-place LU
//! factorisation.
// Index loops over several equally long buffers read more clearly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

use super::{OdeSystem, SolverStats, StepError, Tolerances};
use crate::error::{check_positive, Error};

/// Consecutive attempts with a non-finite right-hand side before a step gives up.
const MAX_NONFINITE: u32 = 8;
/// Consecutive singular iteration matrices before a step gives up (as in Hairer & Wanner's
/// `RODAS`).
const MAX_SINGULAR: u32 = 5;

/// What every adaptive stepper keeps about its step-size control: options, the current and the
/// previous time, the proposed step and the work counters.
#[derive(Debug, Clone)]
pub(crate) struct StepControl {
    /// Error tolerances.
    pub tol: Tolerances,
    /// Largest step size (s).
    pub h_max: f64,
    /// First step size after a reset, instead of Hairer's automatic choice.
    pub h_init: Option<f64>,
    /// Current time (end of the last accepted step).
    pub t: f64,
    /// Start of the last accepted step.
    pub t_prev: f64,
    /// Proposed size of the next step (0 before the first step after a reset).
    pub h: f64,
    /// Work done so far.
    pub stats: SolverStats,
    /// The error norm and the size of the last accepted step since the last reset of at least
    /// half the size proposed for it (NaN before one), from which [`adaptive_step`] predicts
    /// the error of a step stretched to a stop.
    pub last_accepted: (f64, f64),
}

impl StepControl {
    /// At `t = 0`, without a step size limit or a proposed step.
    pub fn new(tol: Tolerances) -> Self {
        Self {
            tol,
            h_max: f64::INFINITY,
            h_init: None,
            t: 0.0,
            t_prev: 0.0,
            h: 0.0,
            stats: SolverStats::default(),
            last_accepted: (f64::NAN, f64::NAN),
        }
    }

    /// Restarts at `t0`: no previous step, no proposed step size; the statistics are kept.
    pub fn reset(&mut self, t0: f64) {
        self.t = t0;
        self.t_prev = t0;
        self.h = 0.0;
        self.last_accepted = (f64::NAN, f64::NAN);
    }
}

/// The outcome of one attempted step of an [`AdaptiveMethod`].
pub(crate) enum Attempt {
    /// The weighted RMS norm of the local error estimate; non-finite if a stage was non-finite.
    Error(f64),
    /// The iteration matrix of an implicit method was singular: retry with half the step.
    Singular,
    /// The step cannot be taken.
    Fail(StepError),
}

/// A one-step method with an embedded error estimate, as driven by [`adaptive_step`]: the method
/// computes stages, its error estimate and its step-size proposal; the loop decides acceptance,
/// retries, limits and where the step ends.
pub(crate) trait AdaptiveMethod {
    /// The step-size control state.
    fn control(&mut self) -> &mut StepControl;
    /// The step-size controller after an accepted attempt of size `h` with error `err ≤ 1`: the
    /// size of the next step before the limits.
    fn accepted(&mut self, err: f64, h: f64) -> f64;
    /// An upper bound of the proposal [`Self::accepted`] would make for `(err, h)`, cheaper to
    /// compute than the proposal itself, or `None` (the default). Where the bound shows that the
    /// proposal cannot exceed the size the step-size rule keeps anyway (after a step shortened by
    /// a stop, see [`adaptive_step`]), [`Self::accepted_unproposed`] is called instead.
    fn accepted_bound(&self, _err: f64, _h: f64) -> Option<f64> {
        None
    }
    /// What [`Self::accepted`] does for an error `err` apart from its proposal (the controller's
    /// memory of past errors), where [`Self::accepted_bound`] made the proposal unnecessary.
    fn accepted_unproposed(&mut self, _err: f64) {}
    /// Makes the last attempt (of size `h`) the current step (dense output, state, stages) and
    /// returns the size proposed for the next step, given the limited proposal `h_next`.
    fn commit(&mut self, h: f64, h_next: f64) -> f64;
    /// The power `q` of the step size with which the error estimate grows for small steps
    /// (`err ∝ h^q`), if it is reliable enough to predict whether a step may be stretched to
    /// a stop ([`adaptive_step`]); `None` (the default): never stretched beyond 1 %.
    fn error_power(&self) -> Option<i32> {
        None
    }
}

/// The stages of an [`AdaptiveMethod`] on a system of type `S` (a trait object, or a type known
/// at compile time, whose right-hand side the stages then call directly).
pub(crate) trait AdaptiveStages<S: OdeSystem + ?Sized>: AdaptiveMethod {
    /// Prepares a step from the current point (`F(t, y)`, and for linearly implicit or
    /// exponential methods `∂F/∂y` and `∂F/∂t`), unless still valid from before.
    fn prepare(&mut self, sys: &mut S, t_limit: f64) -> Result<(), StepError>;
    /// Hairer's automatic initial step from the current point, at most `h_max` (see [`hinit`]).
    fn initial_step(&mut self, sys: &mut S, h_max: f64) -> f64;
    /// Attempts a step of size `h` from the current point ending at `t_new`.
    fn attempt(&mut self, sys: &mut S, h: f64, t_new: f64) -> Attempt;
    /// The step-size controller after a rejected attempt of size `h` with error `err > 1`: the
    /// size of the retry.
    fn rejected(&mut self, sys: &mut S, err: f64, h: f64) -> Result<f64, StepError>;
}

/// The longest stretch of a proposed step to a stop ahead of it ([`adaptive_step`]).
const STRETCH_MAX: f64 = 1.5;
/// The largest predicted error norm of a stretched step ([`adaptive_step`]).
const STRETCH_ERR: f64 = 0.6;

/// Whether a step may end on the stop `d` ahead although the proposal `h` is shorter:
/// `d ≤ STRETCH_MAX·h` and `d ≤ h_max`, and the last accepted step (error `err₀`, size `h₀`)
/// predicts an error `err₀ (d/h₀)^q ≤ STRETCH_ERR` for it. (No prediction before a first step:
/// NaN compares false.) Where the proposal would leave a piece of the interval to the stop,
/// which then takes a step of its own, the stretched step saves that step when it is accepted.
#[inline]
fn stretches(q: Option<i32>, c: &StepControl, d: f64, h: f64) -> bool {
    let (err0, h0) = c.last_accepted;
    q.is_some_and(|q| {
        d <= STRETCH_MAX * h && d <= c.h_max && err0 * (d / h0).powi(q) <= STRETCH_ERR
    })
}

/// One accepted step of `m` that ends at or before `t_limit` (exactly on it when the step would
/// reach it or leave a sliver below 1 % of the step, or, for a method with an
/// [`AdaptiveMethod::error_power`] and but for a retry, when `t_limit` is at most 1.5 steps away
/// and the last accepted step predicts an error norm of at most 0.6 for the longer step).
///
/// Attempts are retried until one is accepted: with the method's own proposal after an error
/// above 1, with a tenth of the step after a non-finite stage (at most 8 times in a row), with half
/// the step after a singular iteration matrix (at most 5 times). The next step is limited to
/// `h_max`, to no growth after a rejection, and is not shrunk by a stop that shortened this step.
/// Fails when the step size falls below `1e-14·max(1, |t|)`.
pub(crate) fn adaptive_step<S: OdeSystem + ?Sized, M: AdaptiveStages<S>>(
    m: &mut M,
    sys: &mut S,
    t_limit: f64,
) -> Result<(), StepError> {
    let t = m.control().t;
    if t_limit <= t || t_limit.is_nan() {
        return Err(StepError::StepSizeTooSmall { t, h: t_limit - t });
    }
    m.prepare(sys, t_limit)?;
    let (h_max, h_init) = {
        let c = m.control();
        (c.h_max, c.h_init)
    };
    if m.control().h <= 0.0 {
        let h0 = match h_init {
            Some(h0) => h0.min(h_max),
            None => m.initial_step(sys, h_max.min(t_limit - t)),
        };
        m.control().h = h0;
    }
    let mut h = m.control().h.min(h_max);
    let mut reject = false;
    let mut nsing = 0u32;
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
        // End exactly on t_limit when the step would reach it (or leave a sliver < 1 %), or,
        // but for a retry, when the stop is a little farther and the last step predicts that
        // the longer step meets the tolerance: one step instead of two.
        let (hs, t_new, clipped) = if t + 1.01 * h >= t_limit
            || (!reject && stretches(m.error_power(), m.control(), t_limit - t, h))
        {
            (t_limit - t, t_limit, true)
        } else {
            (h, t + h, false)
        };
        let err = match m.attempt(sys, hs, t_new) {
            Attempt::Error(err) => err,
            Attempt::Singular => {
                nsing += 1;
                if nsing >= MAX_SINGULAR {
                    return Err(StepError::Singular { t });
                }
                reject = true;
                h = 0.5 * hs;
                continue;
            }
            Attempt::Fail(e) => return Err(e),
        };
        if !err.is_finite() {
            nonfinite += 1;
            m.control().stats.rejected += 1;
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
            // A stop shortened this step: the following ones are not shrunk by it, so they keep
            // `h` whenever the proposal is at most `h` (`h ≤ h_max`), whatever its exact value;
            // a bound that shows it spares the method's proposal (a `powf` or two).
            let shortened = clipped && hs < h;
            let h_next = if shortened && m.accepted_bound(err, hs).is_some_and(|b| b <= h) {
                m.accepted_unproposed(err);
                h
            } else {
                let mut h_next = m.accepted(err, hs).min(h_max);
                if reject {
                    h_next = h_next.min(hs);
                }
                if shortened {
                    h_next = h_next.max(h);
                }
                h_next
            };
            let h_next = m.commit(hs, h_next);
            let c = m.control();
            c.t_prev = t;
            c.t = t_new;
            c.h = h_next;
            // the remainder of an interval to a stop, much shorter than the proposal, says
            // little of the error of a step of the proposal's size: the last step of at least
            // half the proposal stays the prediction's base
            if hs >= 0.5 * h {
                c.last_accepted = (err, hs);
            }
            c.stats.steps += 1;
            return Ok(());
        }
        reject = true;
        m.control().stats.rejected += 1;
        h = m.rejected(sys, err, hs)?;
    }
}

/// A lower bound of `x^p` for `0 ≤ x ≤ 1` and `0 < p < 1` from the bits of `x` and no library
/// call (for step-size controllers, [`AdaptiveMethod::accepted_bound`]); within 3 % of `x^p` for
/// `p ≤ 0.2`, within 8 % for any `p < 1`. `log₂ x ≥ e + m` for `x = 2^e (1 + m)`, `0 ≤ m < 1`
/// (`log₂(1 + m) ≥ m` by concavity), and `2^f ≥ 2^a (1 + (f − a) ln 2)` for the fraction `f`
/// of `p (e + m)` (a tangent of a convex function, at `a = ¼` or `¾`), less `10⁻¹²` for the
/// rounding of these few operations (the constants `2^a` are rounded down). `0` for `x` below
/// the smallest normal number (and for a NaN).
#[inline]
pub(crate) fn pow_lower_bound(x: f64, p: f64) -> f64 {
    // (a NaN fails the comparison too)
    if x.is_nan() || x < f64::MIN_POSITIVE {
        return 0.0;
    }
    let bits = x.to_bits();
    let e = ((bits >> 52) & 0x7ff) as i32 - 1023;
    let m = f64::from_bits((bits & ((1u64 << 52) - 1)) | 1f64.to_bits()) - 1.0;
    let y = p * (f64::from(e) + m);
    let k = y.floor();
    let f = y - k;
    // 2^f from below by its tangent at a = ¼ or ¾ (2^a from the two constants below)
    let (a, two_a) = if f < 0.5 {
        (0.25, 1.189_207_115_002_721)
    } else {
        (0.75, 1.681_792_830_507_429)
    };
    let two_f = two_a * (1.0 + (f - a) * core::f64::consts::LN_2);
    // 2^k exactly: `y > −1022` for a normal `x ≤ 1` and `p < 1`, so `k ≥ −1022`
    let scale = if (-1022.0..=1023.0).contains(&k) {
        f64::from_bits(((k as i64 + 1023) as u64) << 52)
    } else {
        0.0
    };
    two_f * scale * (1.0 - 1e-12)
}

/// The cubic Hermite interpolant of `(t0, y0, f0)` and `(t1, y1, f1)` (`f = ẏ`) at `t`, written
/// into `out` (Hairer, Nørsett & Wanner, *Solving ODEs I*, Sec. II.6, eq. 6.7; order 3). A
/// span `t1 − t0 ≤ 0` gives `y1`.
#[allow(clippy::too_many_arguments)]
#[inline]
pub(crate) fn hermite(
    t0: f64,
    t1: f64,
    y0: &[f64],
    f0: &[f64],
    y1: &[f64],
    f1: &[f64],
    t: f64,
    out: &mut [f64],
) {
    let h = t1 - t0;
    if h <= 0.0 {
        out.copy_from_slice(y1);
        return;
    }
    let s = (t - t0) / h;
    let h00 = (1.0 + 2.0 * s) * (1.0 - s) * (1.0 - s);
    let h10 = s * (1.0 - s) * (1.0 - s);
    let h01 = s * s * (3.0 - 2.0 * s);
    let h11 = s * s * (s - 1.0);
    for i in 0..out.len() {
        out[i] = h00 * y0[i] + h10 * h * f0[i] + h01 * y1[i] + h11 * h * f1[i];
    }
}

/// The step-size options and accessors every adaptive stepper offers (`with_max_step`,
/// `with_initial_step`, `tolerances`, `proposed_step`), for a type with a field
/// `ctl: StepControl`. `$order` is the order Hairer's automatic initial step (`HINIT`) is used
/// with.
macro_rules! step_size_options {
    ($ty:ident, $order:literal) => {
        /// Sets the largest step size (s); `f64::INFINITY` (the default) means no limit.
        ///
        /// # Panics
        /// If `h_max` is not `> 0` (NaN included).
        #[must_use]
        pub fn with_max_step(mut self, h_max: f64) -> Self {
            assert!(
                h_max > 0.0,
                concat!(stringify!($ty), "::with_max_step: h_max = {} must be > 0"),
                h_max
            );
            self.ctl.h_max = h_max;
            self
        }

        #[doc = concat!(
            "Sets the first step size after each reset (s) instead of the automatic choice ",
            "(Hairer's `HINIT` with order ", stringify!($order), ").\n\n",
            "# Panics\nIf `h0` is not a finite number `> 0`."
        )]
        #[must_use]
        pub fn with_initial_step(mut self, h0: f64) -> Self {
            assert!(
                h0.is_finite() && h0 > 0.0,
                concat!(
                    stringify!($ty),
                    "::with_initial_step: h0 = {} must be a finite number > 0"
                ),
                h0
            );
            self.ctl.h_init = Some(h0);
            self
        }

        /// The tolerances.
        #[must_use]
        pub fn tolerances(&self) -> Tolerances {
            self.ctl.tol
        }

        /// The step size the controller proposes for the next step (0 before the first step).
        #[must_use]
        pub fn proposed_step(&self) -> f64 {
            self.ctl.h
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
#[allow(clippy::eq_op)] // `x − x` is the point: NaN exactly for a non-finite `x`
pub(crate) fn all_finite(v: &[f64]) -> bool {
    // every entry looked at, without a branch per entry; `x − x` is `0` for a finite `x` and NaN
    // for an infinite or NaN one, so the sum is `0` exactly when all are finite (for the two-link
    // loops' 4 states: three additions and a comparison, no loop)
    if let [a, b, c, d] = *v {
        return (a - a) + (b - b) + (c - c) + (d - d) == 0.0;
    }
    v.iter().fold(true, |ok, x| ok & x.is_finite())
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
    let (y0, y1) = (&y0[..n], &y1[..n]);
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
pub(crate) fn hinit<S: OdeSystem + ?Sized>(
    sys: &mut S,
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
pub(crate) fn jacobian<S: OdeSystem + ?Sized>(
    sys: &mut S,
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
pub(crate) fn time_derivative<S: OdeSystem + ?Sized>(
    sys: &mut S,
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

    /// `pow_lower_bound` is below the library's `powf` (rounded) and within 3 % (8 %) of it, over the
    /// whole normal range of `(0, 1]` and the exponents the controllers use; `0` below it.
    #[test]
    fn pow_lower_bound_is_a_tight_lower_bound() {
        for p in [0.17, 0.04, 0.2, 0.25, 1.0 / 3.0, 0.5, 0.9] {
            for e in 0..1022 {
                for j in 0..64 {
                    let x = (1.0 + f64::from(j) / 64.0) * 2f64.powi(-e - 1);
                    let (lb, exact) = (pow_lower_bound(x, p), x.powf(p));
                    assert!(lb <= exact, "x = {x:e}, p = {p}: {lb:e} > {exact:e}");
                    let within = if p <= 0.2 { 0.97 } else { 0.92 };
                    assert!(
                        lb >= within * exact,
                        "x = {x:e}, p = {p}: {lb:e} ≪ {exact:e}"
                    );
                }
            }
            assert!(pow_lower_bound(1.0, p) <= 1.0 && pow_lower_bound(1.0, p) > 0.9);
            for x in [0.0, f64::MIN_POSITIVE / 2.0, f64::NAN, -1.0] {
                assert_eq!(pow_lower_bound(x, p), 0.0, "x = {x:e}");
            }
        }
    }

    /// The 4-state fast path of `all_finite` agrees with `is_finite` entry by entry.
    #[test]
    fn all_finite_of_four_states() {
        let values = [
            0.0,
            -0.0,
            1.5,
            -1e308,
            f64::MAX,
            f64::MIN_POSITIVE / 4.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for &a in &values {
            for &b in &values {
                for pos in 0..4 {
                    let mut v = [0.25, -3.0, 7e300, 1e-300];
                    v[pos] = a;
                    v[(pos + 1) % 4] = b;
                    let expect = v.iter().all(|x| x.is_finite());
                    assert_eq!(all_finite(&v), expect, "{v:?}");
                    assert_eq!(all_finite(&v[..3]), v[..3].iter().all(|x| x.is_finite()));
                }
            }
        }
    }
}
