//! The exponential Rosenbrock method `exprb43` (order 4, embedded order 3) with Jacobian reuse,
//! for the PTC's closed loop in the ITC's time while the gains grow ([`crate::sim`]'s
//! time-scaled stepper).
//!
//! Source: M. Hochbruck, A. Ostermann and J. Schweitzer, "Exponential Rosenbrock-type methods",
//! *SIAM J. Numer. Anal.* 47 (2009) 786–803, Sec. 5, and M. Hochbruck and A. Ostermann,
//! "Exponential integrators", *Acta Numerica* 19 (2010) 209–286, Sec. 2.4, written for the
//! non-autonomous problem by appending `t` to the state. With `J ≈ ∂F/∂y`, `v = ∂F/∂t` at
//! `(tₙ, yₙ)`, `Fₙ = F(tₙ, yₙ)`, `φ_k = φ_k(hJ)`, `φ̂_k = φ_k(hJ/2)` and the remainders
//! `Dᵢ = F(tₙ + cᵢh, Uᵢ) − Fₙ − J·(Uᵢ − yₙ) − cᵢh·v`:
//!
//! ```text
//! U₂ = yₙ + (h/2)·φ̂₁·Fₙ + (h/2)²·φ̂₂·v                         (c₂ = 1/2)
//! U₃ = yₙ + h·φ₁·(Fₙ + D₂) + h²·φ₂·v                           (c₃ = 1)
//! yₙ₊₁ = yₙ + h·φ₁·Fₙ + h²·φ₂·v + h·φ₃·(16D₂ − 2D₃) + h·φ₄·(−48D₂ + 12D₃)
//! ```
//!
//! The embedded solution of order 3 drops the `φ₄` term, which is the error estimate. The
//! weights satisfy the stiff order conditions `b₂c₂²/2 + b₃c₃²/2 = φ₃` and
//! `b₂c₂³/6 + b₃c₃³/6 = φ₄` (and the order-3 pair the first alone), so a forcing whose third
//! derivative is small costs no step-size reduction whatever `‖hJ‖`; `exprb32`'s estimate, against
//! exponential Euler, is instead set by the forcing's second derivative.
// Index loops over several equally long buffers read more clearly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Const, DMatrix, SMatrix};

use super::common::{
    adaptive_step, all_finite, hermite, hinit, jacobian, step_size_options, time_derivative,
    validate, AdaptiveMethod, AdaptiveStages, Attempt, StepControl,
};
use super::eigen_phi::{EigenPhi4, C64};
use super::exprb::{exponential_prepare, hermite_exponential_stepper, reject_ratio, step_ratio};
use super::phi::PhiFunctions;
use super::{OdeSystem, SolverStats, StepError, Stepper, Tolerances};

/// Two step sizes this close (relative) share the stored `φ_k`.
const SAME_H: f64 = 1e-12;
/// Longest run of steps with a renewed Jacobian before a kept one is tried again.
const MAX_BACKOFF: u32 = 32;

/// Adaptive exponential Rosenbrock method `exprb43` (Hochbruck, Ostermann & Schweitzer 2009)
/// with Jacobian reuse.
///
/// Per step: three right-hand-side evaluations (`F` at the two stages and at the new point,
/// which is the next step's `Fₙ`) and one for `∂F/∂t` (a forward difference unless
/// [`OdeSystem::time_derivative`] provides it); the matrices `φ₁(hJ/2), φ₂(hJ/2)` and
/// `φ₁ … φ₄(hJ)` whenever `J` or `h` changes. The Jacobian is kept across steps and renewed when a
/// step with a Jacobian from an earlier point is rejected (a stale Jacobian only costs accuracy,
/// which the error estimate sees: `Dᵢ` then holds `(∂F/∂y − J)·(Uᵢ − yₙ)`, of first order).
///
/// Error norm as in [`super::Dopri5`]; `h_new/h = 0.9·err^(−1/4) ∈ [0.2, 5]`.
/// [`Stepper::interpolate`] is the cubic Hermite interpolant of `(yₙ, Fₙ)` and `(yₙ₊₁, Fₙ₊₁)`.
///
/// Until the first [`Stepper::reset`] the state is `t = 0`, `y = 0`.
#[derive(Debug, Clone)]
pub struct Exprb43 {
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
    /// For 4 states: the Jacobian's eigendecomposition, and whether it holds for the current
    /// Jacobian (else the matrices of `phi` are used).
    eig: Option<Box<EigenPhi4>>,
    eig_ok: bool,
    /// `φ_k(hJ)`, `k ≤ 4`.
    phi: PhiStore,
    /// `φ₁(hJ/2)` and `φ₂(hJ/2)`, column-major one after the other.
    phi_half: Vec<f64>,
    /// Step of the stored `φ_k` (NaN: none).
    h_phi: f64,
    /// Steps before which the Jacobian is still renewed, and the next such run's length.
    renew_for: u32,
    backoff: u32,
    u: Vec<f64>,
    fu: Vec<f64>,
    d2: Vec<f64>,
    d3: Vec<f64>,
    base: Vec<f64>,
    e: Vec<f64>,
    ynew: Vec<f64>,
    fnew: Vec<f64>,
    ytmp: Vec<f64>,
}

/// The matrix functions of `hJ`: on the stack for a closed loop of two degrees of freedom
/// (unrolled products), else on the heap.
#[derive(Debug, Clone)]
enum PhiStore {
    Four(Box<(PhiFunctions<Const<4>>, SMatrix<f64, 4, 4>)>),
    Any(PhiFunctions),
}

impl PhiStore {
    /// `φ_k(hJ)` for `k ≤ 4`, with `φ₁(hJ/2), φ₂(hJ/2)` into `half`: the functions of `hJ/2`,
    /// then one doubling. `false` if `hJ` is not finite.
    fn compute(&mut self, jac: &DMatrix<f64>, h: f64, half: &mut [f64]) -> bool {
        fn run<D: nalgebra::Dim>(
            p: &mut PhiFunctions<D>,
            j: &nalgebra::OMatrix<f64, D, D>,
            h: f64,
            half: &mut [f64],
        ) -> bool
        where
            nalgebra::DefaultAllocator: nalgebra::allocator::Allocator<D, D>,
        {
            if !p.compute(j, 0.5 * h) {
                return false;
            }
            let nn = j.len();
            half[..nn].copy_from_slice(p.phi[1].as_slice());
            half[nn..2 * nn].copy_from_slice(p.phi[2].as_slice());
            p.double();
            true
        }
        match self {
            PhiStore::Four(b) => {
                let (p, j4) = &mut **b;
                for (o, v) in j4.iter_mut().zip(jac.iter()) {
                    *o = *v;
                }
                run(p, j4, h, half)
            }
            PhiStore::Any(p) => run(p, jac, h, half),
        }
    }

    /// `φ₁ … φ₄` as column-major slices.
    fn slices(&self) -> [&[f64]; 4] {
        let m = |k: usize| match self {
            PhiStore::Four(b) => b.0.phi[k].as_slice(),
            PhiStore::Any(p) => p.phi[k].as_slice(),
        };
        [m(1), m(2), m(3), m(4)]
    }
}

/// `out = Σ_j m[:, j]·x[j]` for a column-major `n × n` slice `m`.
#[inline]
fn matvec(n: usize, m: &[f64], x: &[f64], i: usize) -> f64 {
    let mut s = 0.0;
    for j in 0..n {
        s += m[j * n + i] * x[j];
    }
    s
}

impl Exprb43 {
    /// The cubic Hermite interpolant of `(yₙ, Fₙ)` and `(yₙ₊₁, Fₙ₊₁)` at `t`.
    fn dense_output(&self, t: f64, out: &mut [f64]) {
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
}

impl Exprb43 {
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
            eig: (dim == 4).then(|| Box::new(EigenPhi4::new())),
            eig_ok: false,
            phi: if dim == 4 {
                PhiStore::Four(Box::new((
                    PhiFunctions::with_dim(Const::<4>, 4),
                    SMatrix::zeros(),
                )))
            } else {
                PhiStore::Any(PhiFunctions::new(dim, 4))
            },
            phi_half: vec![0.0; 2 * dim * dim],
            h_phi: f64::NAN,
            renew_for: 0,
            backoff: 1,
            u: v(),
            fu: v(),
            d2: v(),
            d3: v(),
            base: v(),
            e: v(),
            ynew: v(),
            fnew: v(),
            ytmp: v(),
        })
    }

    step_size_options!(Exprb43, 4);

    /// The least work of a step as [`crate::sim::Method::Auto`] counts it (evaluations plus
    /// `2·dim + 2` per matrix function): three evaluations and `∂F/∂t`, and for more than 4
    /// states the matrix functions of the step size (for 4, the scalar functions of the kept
    /// eigendecomposition are not counted).
    pub(crate) fn least_work_per_step(dim: usize) -> f64 {
        if dim == 4 {
            4.0
        } else {
            (4 + 2 * dim + 2) as f64
        }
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
        self.eig_ok = false;
        if ok {
            if let Some(e) = self.eig.as_mut() {
                self.eig_ok = e.decompose(self.jac.as_slice());
                if self.eig_ok {
                    self.ctl.stats.matrix_functions += 1;
                }
            }
        }
        ok
    }

    /// `φ_k(hJ/2)` and `φ_k(hJ)`, unless stored for this `J` and `h`.
    fn ensure_phi(&mut self, h: f64) -> Result<(), StepError> {
        if (h - self.h_phi).abs() > SAME_H * h || self.h_phi.is_nan() {
            if self.eig_ok {
                if let Some(e) = self.eig.as_mut() {
                    e.set_step(h);
                    self.h_phi = h;
                    return Ok(());
                }
            }
            if !self.phi.compute(&self.jac, h, &mut self.phi_half) {
                return Err(StepError::NonFinite { t: self.ctl.t });
            }
            self.h_phi = h;
            self.ctl.stats.matrix_functions += 1;
        }
        Ok(())
    }

    /// A Jacobian from an earlier point failed a step: renew it before each of the next
    /// `backoff` steps, and double the back-off (up to [`MAX_BACKOFF`]).
    fn stale_failed(&mut self) {
        self.renew_for = self.backoff;
        self.backoff = (2 * self.backoff).min(MAX_BACKOFF);
    }

    /// A Jacobian from an earlier point passed a step: reset the back-off.
    fn stale_held(&mut self) {
        self.backoff = 1;
    }

    /// One attempt of size `h` ending at `t_new` with the stored `φ_k`: fills `ynew` and `e`,
    /// returns the error norm (NaN if a stage is non-finite).
    fn stages<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, h: f64, t_new: f64) -> f64 {
        if self.eig_ok {
            return self.stages_modal(sys, h, t_new);
        }
        let n = self.n;
        let nn = n * n;
        let t = self.ctl.t;
        let [p1, p2, p3, p4] = self.phi.slices();
        let phis = PhiMatrices {
            n,
            full: [&p1[..nn], &p2[..nn], &p3[..nn], &p4[..nn]],
            half: [&self.phi_half[..nn], &self.phi_half[nn..2 * nn]],
        };
        let jac = &self.jac.as_slice()[..nn];
        let (y, f, v) = (&self.y[..n], &self.f[..n], &self.v[..n]);
        let hh = 0.5 * h;
        // U₂ = y + (h/2)·φ̂₁·F + (h/2)²·φ̂₂·v
        phis.combine(&[(1, true, hh, f), (2, true, hh * hh, v)], &mut self.ytmp);
        for i in 0..n {
            self.u[i] = y[i] + self.ytmp[i];
        }
        sys.rhs(t + hh, &self.u, &mut self.fu);
        self.ctl.stats.rhs_evaluations += 1;
        if !all_finite(&self.fu) {
            return f64::NAN;
        }
        // D₂ = F(t + h/2, U₂) − F − J·(U₂ − y) − (h/2)·v
        for i in 0..n {
            self.d2[i] = self.fu[i] - f[i] - matvec(n, jac, &self.ytmp, i) - hh * v[i];
        }
        // base = y + h·φ₁·F + h²·φ₂·v; U₃ = base + h·φ₁·D₂
        phis.combine(&[(1, false, h, f), (2, false, h * h, v)], &mut self.base);
        phis.combine(&[(1, false, h, &self.d2)], &mut self.e);
        for i in 0..n {
            self.ytmp[i] = self.base[i] + self.e[i];
            self.base[i] += y[i];
            self.u[i] = y[i] + self.ytmp[i];
        }
        sys.rhs(t_new, &self.u, &mut self.fu);
        self.ctl.stats.rhs_evaluations += 1;
        if !all_finite(&self.fu) {
            return f64::NAN;
        }
        // D₃ = F(t + h, U₃) − F − J·(U₃ − y) − h·v
        for i in 0..n {
            self.d3[i] = self.fu[i] - f[i] - matvec(n, jac, &self.ytmp, i) - h * v[i];
        }
        // yₙ₊₁ = base + h·φ₃·(16D₂ − 2D₃) + h·φ₄·(−48D₂ + 12D₃); e = the φ₄ term
        for i in 0..n {
            self.ytmp[i] = 16.0 * self.d2[i] - 2.0 * self.d3[i];
            self.u[i] = -48.0 * self.d2[i] + 12.0 * self.d3[i];
        }
        phis.combine(&[(4, false, h, &self.u)], &mut self.e);
        phis.combine(&[(3, false, h, &self.ytmp)], &mut self.fu);
        let mut s = 0.0;
        for i in 0..n {
            self.ynew[i] = self.base[i] + self.fu[i] + self.e[i];
            let sk = self.ctl.tol.atol + self.ctl.tol.rtol * y[i].abs().max(self.ynew[i].abs());
            let r = self.e[i] / sk;
            s += r * r;
        }
        if !all_finite(&self.ynew) {
            return f64::NAN;
        }
        (s / n as f64).sqrt()
    }
}

impl Exprb43 {
    /// [`Self::stages`] through the eigendecomposition `J = V·Λ·V⁻¹` of 4 states, in its
    /// coordinates: `Fₙ`, `v` and the stages' `F` are taken to them once each (`V⁻¹x`), the
    /// remainders are formed there (`V⁻¹J·x = Λ·V⁻¹x`), every `φ_k` is a diagonal, and the stages
    /// and the solution return with one product by `V` each: four products by `V⁻¹` and four by
    /// `V` a step, where the matrices' form takes seven and five, and two by `J`.
    fn stages_modal<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, h: f64, t_new: f64) -> f64 {
        let Some(e) = self.eig.as_deref() else {
            return f64::NAN;
        };
        let t = self.ctl.t;
        let hh = 0.5 * h;
        let y = &self.y[..4];
        let lam = e.lambda();
        let (p1, p2, p3, p4) = (
            e.phi(1, false),
            e.phi(2, false),
            e.phi(3, false),
            e.phi(4, false),
        );
        let (q1, q2) = (e.phi(1, true), e.phi(2, true));
        let af = e.modal(&self.f);
        let av = e.modal(&self.v);
        // U₂ − y = (h/2)·φ̂₁·F + (h/2)²·φ̂₂·v
        let c2: [C64; 4] = core::array::from_fn(|i| q1[i] * af[i] * hh + q2[i] * av[i] * (hh * hh));
        e.unmodal(&c2, &mut self.ytmp);
        for i in 0..4 {
            self.u[i] = y[i] + self.ytmp[i];
        }
        sys.rhs(t + hh, &self.u, &mut self.fu);
        self.ctl.stats.rhs_evaluations += 1;
        if !all_finite(&self.fu) {
            return f64::NAN;
        }
        // V⁻¹D₂ = V⁻¹F(t + h/2, U₂) − V⁻¹F − Λ·V⁻¹(U₂ − y) − (h/2)·V⁻¹v
        let w2 = e.modal(&self.fu);
        let d2: [C64; 4] = core::array::from_fn(|i| w2[i] - af[i] - lam[i] * c2[i] - av[i] * hh);
        // base − y = h·φ₁·F + h²·φ₂·v; U₃ − y = base − y + h·φ₁·D₂
        let base: [C64; 4] = core::array::from_fn(|i| p1[i] * af[i] * h + p2[i] * av[i] * (h * h));
        let c3: [C64; 4] = core::array::from_fn(|i| base[i] + p1[i] * d2[i] * h);
        e.unmodal(&c3, &mut self.ytmp);
        for i in 0..4 {
            self.u[i] = y[i] + self.ytmp[i];
        }
        sys.rhs(t_new, &self.u, &mut self.fu);
        self.ctl.stats.rhs_evaluations += 1;
        if !all_finite(&self.fu) {
            return f64::NAN;
        }
        let w3 = e.modal(&self.fu);
        let d3: [C64; 4] = core::array::from_fn(|i| w3[i] - af[i] - lam[i] * c3[i] - av[i] * h);
        // yₙ₊₁ = base + h·φ₃·(16D₂ − 2D₃) + h·φ₄·(−48D₂ + 12D₃); e = the φ₄ term
        let ce: [C64; 4] = core::array::from_fn(|i| p4[i] * (d2[i] * -48.0 + d3[i] * 12.0) * h);
        let cs: [C64; 4] =
            core::array::from_fn(|i| base[i] + p3[i] * (d2[i] * 16.0 - d3[i] * 2.0) * h);
        e.unmodal(&ce, &mut self.e);
        e.unmodal(&cs, &mut self.ytmp);
        let mut s = 0.0;
        for i in 0..4 {
            self.ynew[i] = (y[i] + self.ytmp[i]) + self.e[i];
            let sk = self.ctl.tol.atol + self.ctl.tol.rtol * y[i].abs().max(self.ynew[i].abs());
            let r = self.e[i] / sk;
            s += r * r;
        }
        if !all_finite(&self.ynew) {
            return f64::NAN;
        }
        (s / 4.0).sqrt()
    }
}

/// The stored `φ_k(hJ)`, `k ≤ 4`, and `φ₁(hJ/2)`, `φ₂(hJ/2)` of the step as column-major
/// `n × n` matrices.
struct PhiMatrices<'a> {
    n: usize,
    full: [&'a [f64]; 4],
    half: [&'a [f64]; 2],
}

impl PhiMatrices<'_> {
    /// `out = Σ coef·φ_k(c·hJ)·x` over `terms = (k, half, coef, x)`, `c = 1/2` for `half`.
    fn combine(&self, terms: &[(usize, bool, f64, &[f64])], out: &mut [f64]) {
        let n = self.n;
        for (i, o) in out.iter_mut().enumerate().take(n) {
            let mut acc = 0.0;
            for &(k, is_half, coef, x) in terms {
                let m = if is_half {
                    self.half[k - 1]
                } else {
                    self.full[k - 1]
                };
                acc += coef * matvec(n, m, x, i);
            }
            *o = acc;
        }
    }
}

impl AdaptiveMethod for Exprb43 {
    fn control(&mut self) -> &mut StepControl {
        &mut self.ctl
    }

    /// `h_new/h = 0.9·err^(−1/4)` within `[0.2, 5]`.
    fn accepted(&mut self, err: f64, h: f64) -> f64 {
        h * step_ratio::<4>(err)
    }

    /// Makes the attempt the current step; the Jacobian is renewed before the next step while
    /// the back-off says so.
    fn commit(&mut self, _h: f64, h_next: f64) -> f64 {
        if self.renew_for > 0 {
            self.renew_for -= 1;
            self.jac_valid = false;
        }
        std::mem::swap(&mut self.y_prev, &mut self.y);
        std::mem::swap(&mut self.y, &mut self.ynew);
        std::mem::swap(&mut self.f_prev, &mut self.f);
        std::mem::swap(&mut self.f, &mut self.fnew);
        self.jac_here = false;
        h_next
    }
}

impl<S: OdeSystem + ?Sized> AdaptiveStages<S> for Exprb43 {
    exponential_prepare!(4);

    /// Computes the `φ_k` unless stored for this `h` and the stages; if the error exceeds 1 with
    /// a Jacobian from an earlier point, renews it and redoes the attempt (counted as a rejected
    /// step, but not one that limits the next step's growth). For an error `≤ 1` also `F` at the
    /// new point (non-finite: the attempt counts as non-finite).
    fn attempt(&mut self, sys: &mut S, h: f64, t_new: f64) -> Attempt {
        if let Err(e) = self.ensure_phi(h) {
            return Attempt::Fail(e);
        }
        let mut err = self.stages(sys, h, t_new);
        let failed = err.is_nan() || err > 1.0;
        if failed && !self.jac_here {
            self.ctl.stats.rejected += 1;
            self.stale_failed();
            if !self.refresh_jacobian(sys) {
                return Attempt::Fail(StepError::NonFinite { t: self.ctl.t });
            }
            if let Err(e) = self.ensure_phi(h) {
                return Attempt::Fail(e);
            }
            err = self.stages(sys, h, t_new);
        } else if !self.jac_here {
            self.stale_held();
        }
        if err <= 1.0 {
            sys.rhs(t_new, &self.ynew, &mut self.fnew);
            self.ctl.stats.rhs_evaluations += 1;
            if !all_finite(&self.fnew) {
                err = f64::NAN;
            }
        }
        Attempt::Error(err)
    }

    /// `h·0.9·err^(−1/4)` within `[0.2h, h]` (a stale Jacobian was already renewed by
    /// [`AdaptiveMethod::attempt`]).
    fn rejected(&mut self, _sys: &mut S, err: f64, h: f64) -> Result<f64, StepError> {
        Ok(h * reject_ratio::<4>(err))
    }
}

hermite_exponential_stepper!(
    Exprb43,
    "`true`, as for [`super::Exprb32`]: inside a long step across a fast transient the Hermite \
     interpolant is only as accurate as the transient is small."
);

#[cfg(test)]
mod tests {
    use super::*;

    /// Two coupled damped pendulums with a forcing in time, stiff in one mode.
    struct Pendulums;

    impl OdeSystem for Pendulums {
        fn dim(&self) -> usize {
            4
        }
        fn rhs(&mut self, t: f64, y: &[f64], dy: &mut [f64]) {
            let (q1, q2, v1, v2) = (y[0], y[1], y[2], y[3]);
            dy[0] = v1;
            dy[1] = v2;
            dy[2] = -4.0 * q1.sin() - 0.3 * v1 + 2.0 * (q2 - q1) + 0.5 * (1.3 * t).sin();
            dy[3] = -9.0 * q2.sin() - 40.0 * v2 - 2.0 * (q2 - q1) + 0.2 * t;
        }
    }

    /// An attempt in the eigenvectors' coordinates (4 states) and with the matrices `φ_k(hJ)`
    /// (the path of other sizes, forced here) is the same method: from the same point, with the
    /// same Jacobian, for step sizes from far below to far beyond the stiff mode's time scale,
    /// the same new state and error estimate to rounding (of the state).
    #[test]
    fn modal_stages_equal_the_matrix_stages() {
        let tol = Tolerances {
            rtol: 1e-9,
            atol: 1e-11,
        };
        let mut sys = Pendulums;
        for (t0, y0) in [(0.0, [1.2, -0.4, 0.0, 0.5]), (3.7, [-0.3, 0.9, 1.1, -2.0])] {
            let (mut modal, mut matrices) =
                (Exprb43::new(4, tol).unwrap(), Exprb43::new(4, tol).unwrap());
            matrices.eig = None;
            for st in [&mut modal, &mut matrices] {
                st.reset(&mut sys, t0, &y0);
                st.prepare(&mut sys, t0 + 100.0).unwrap();
            }
            assert!(modal.eig_ok && !matrices.eig_ok);
            for h in [1e-4, 0.003, 0.05, 0.4, 2.0] {
                let mut got = Vec::new();
                for st in [&mut modal, &mut matrices] {
                    st.ensure_phi(h).unwrap();
                    let err = st.stages(&mut sys, h, t0 + h);
                    got.push((err, st.ynew.clone(), st.e.clone()));
                }
                let ((ea, ya, xa), (eb, yb, xb)) = (&got[0], &got[1]);
                assert!(ea.is_finite() && *ea > 0.0, "h = {h}: error {ea}");
                // the error norms agree to 1e-3 of the tolerance: the remainders `Dᵢ` are
                // differences of the stages' `F`, at small `h` down to their rounding
                assert!(
                    (ea - eb).abs() <= 1e-6 * eb + 1e-3,
                    "h = {h}: error {ea:e} vs {eb:e}"
                );
                let scale = yb.iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for i in 0..4 {
                    assert!(
                        (ya[i] - yb[i]).abs() <= 1e-14 * scale,
                        "h = {h}: y[{i}] {} vs {}",
                        ya[i],
                        yb[i]
                    );
                    assert!(
                        (xa[i] - xb[i]).abs() <= 1e-12 * xb[i].abs() + 1e-14 * scale,
                        "h = {h}: e[{i}] {:e} vs {:e}",
                        xa[i],
                        xb[i]
                    );
                }
            }
        }
    }
}
