//! A heap-free path for small robots: the degrees of freedom `N` are a const generic, states and
//! torques are `[f64; N]`, `M(q)` is a stack [`SMatrix`]. Nothing here allocates, neither to build
//! (for valid parameters) nor to evaluate, so firmware runs the paper's PTC on the two-link arms
//! without a heap.
//!
//! - [`FixedModel`]: `M(q)` and `g(q)` of an `N`-joint model into stack storage, implemented for
//!   [`TwoLinkPaper`] (eqs. 33, 35) and [`TwoLinkPlanar`] by their own code (the same operations
//!   as their [`EulerLagrange`] methods, so the same numbers).
//! - [`FixedItc`] and [`FixedPd`]: eq. 36, `f = P q_e + D q̇ + g(q) + γ(q)` with diagonal gains and
//!   the joint-limit potential of eq. 37 ([`JointLimit::gamma`]).
//! - [`FixedPrescribedTime`]: eq. 19 with the switching of eqs. 26p–26pp on any [`TimeScale`]
//!   (e.g. eq. 29's [`crate::mapping::FractionalPolynomial`]), the same law as
//!   [`super::PrescribedTime`] evaluated in the same order.
//!
//! ```
//! use ptc::control::fixed::{FixedPd, FixedPrescribedTime};
//! use ptc::control::{JointLimit, Switching};
//! use ptc::mapping::FractionalPolynomial;
//! use ptc::plant::TwoLinkPaper;
//!
//! // the paper's Section IV-B example: eq. 36 with a limit on joint 2, eq. 29, ε = 1 s
//! let itc = FixedPd::new([-0.1, -0.1], [-1.0, -1.0], [core::f64::consts::FRAC_PI_2, 0.0], true)?
//!     .with_joint_limit(JointLimit { joint: 1, q_min: -0.0524, q_max: 0.0524, rho: 0.0087, eta: 1e-9 })?;
//! let mut ptc = FixedPrescribedTime::new(
//!     TwoLinkPaper::default(),
//!     itc,
//!     FractionalPolynomial::paper_example(),
//!     0.0,
//!     Switching::time(1.0),
//! )?;
//! let mut u = [0.0; 2];
//! ptc.torque(0.5, &[0.1, 0.0], &[0.0, 0.0], &mut u);
//! assert!(u.iter().all(|x| x.is_finite()));
//! # Ok::<(), ptc::Error>(())
//! ```

#[cfg(not(feature = "std"))]
#[allow(unused_imports)]
use crate::prelude::*;

use nalgebra::SMatrix;

use super::prescribed::{eq19_fixed, error_norm, scaled_velocity};
use super::switching::{Phase, SwitchClock, Switching};
use super::{ControllerStatus, JointLimit};
use crate::error::{Error, Result};
use crate::mapping::TimeScale;
use crate::plant::{EulerLagrange, TwoLinkPaper, TwoLinkPlanar};

/// An Euler–Lagrange model with `N` degrees of freedom known at compile time (eq. 2's `M(q)` and
/// `g(q)`), evaluated into stack storage. Implementations must not allocate.
pub trait FixedModel<const N: usize>: Send {
    /// Writes the inertia matrix `M(q)` into `m`.
    fn mass_matrix_fixed(&mut self, q: &[f64; N], m: &mut SMatrix<f64, N, N>);
    /// Writes the gravity torque `g(q)` into `g`.
    fn gravity_fixed(&mut self, q: &[f64; N], g: &mut [f64; N]);
}

/// Eqs. 33 and 35.
impl FixedModel<2> for TwoLinkPaper {
    #[inline]
    fn mass_matrix_fixed(&mut self, q: &[f64; 2], m: &mut SMatrix<f64, 2, 2>) {
        self.mass_matrix_into(q, m);
    }
    #[inline]
    fn gravity_fixed(&mut self, q: &[f64; 2], g: &mut [f64; 2]) {
        EulerLagrange::gravity(self, q, g);
    }
}

impl FixedModel<2> for TwoLinkPlanar {
    #[inline]
    fn mass_matrix_fixed(&mut self, q: &[f64; 2], m: &mut SMatrix<f64, 2, 2>) {
        self.mass_matrix_into(q, m);
    }
    #[inline]
    fn gravity_fixed(&mut self, q: &[f64; 2], g: &mut [f64; 2]) {
        EulerLagrange::gravity(self, q, g);
    }
}

impl<const N: usize, T: FixedModel<N> + ?Sized> FixedModel<N> for &mut T {
    fn mass_matrix_fixed(&mut self, q: &[f64; N], m: &mut SMatrix<f64, N, N>) {
        (**self).mass_matrix_fixed(q, m);
    }
    fn gravity_fixed(&mut self, q: &[f64; N], g: &mut [f64; N]) {
        (**self).gravity_fixed(q, g);
    }
}

/// An ITC `u = f(q̇, q)` (Section II, eq. 3's `f`) with `N` degrees of freedom known at compile
/// time, for the nominal model `P`. Implementations add their torque to `out` and must not
/// allocate.
pub trait FixedItc<const N: usize, P: ?Sized>: Send {
    /// The goal `q_d` the ITC stabilises, if it has one (used by state switching, eq. 26pp).
    fn goal(&self) -> Option<&[f64; N]>;
    /// Adds `f(q̇, q)` to `out`.
    fn add_torque(&mut self, model: &mut P, q: &[f64; N], qd: &[f64; N], out: &mut [f64; N]);
    /// Writes `f(q̇, q)` into `out`.
    fn torque(&mut self, model: &mut P, q: &[f64; N], qd: &[f64; N], out: &mut [f64; N]) {
        *out = [0.0; N];
        self.add_torque(model, q, qd, out);
    }
}

/// Eq. 36 with diagonal gains: `f(q̇, q) = P (q − q_d) + D q̇ [+ g(q)] + γ(q)`, `P = diag(p)`,
/// `D = diag(d)` with negative entries, and `γ` the joint-limit potential of eq. 37 on the joints
/// given by [`FixedPd::with_joint_limit`]. The same operations as
/// [`super::PdGravity`] followed by [`super::JointLimits`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FixedPd<const N: usize> {
    p: [f64; N],
    d: [f64; N],
    q_d: [f64; N],
    gravity_compensation: bool,
    limits: [Option<JointLimit>; N],
}

impl<const N: usize> FixedPd<N> {
    /// Builds the law. Errors name the entry (`p[1]`, `d[0]`, `q_d[1]`): the gains must be finite
    /// and `< 0` (so `P`, `D` are negative definite), the goal finite. Does not allocate unless
    /// it errors.
    pub fn new(
        p: [f64; N],
        d: [f64; N],
        q_d: [f64; N],
        gravity_compensation: bool,
    ) -> Result<Self> {
        for (name, gains) in [("p", &p), ("d", &d)] {
            if let Some(i) = gains.iter().position(|x| !(x.is_finite() && *x < 0.0)) {
                return Err(Error::param(
                    format!("{name}[{i}]"),
                    gains[i],
                    "a finite number < 0 (a diagonal gain of a negative-definite matrix)",
                ));
            }
        }
        if let Some(i) = q_d.iter().position(|x| !x.is_finite()) {
            return Err(Error::param(format!("q_d[{i}]"), q_d[i], "a finite number"));
        }
        Ok(Self {
            p,
            d,
            q_d,
            gravity_compensation,
            limits: [None; N],
        })
    }

    /// Adds eq. 37's potential for `limit.joint` (0-based). Errors as
    /// [`super::JointLimits::new`], with fields `joint_limit.q_max`, ...: the joint must be
    /// `< N` and not limited already, `q_min < q_max`, `ρ > 0`, `η > 0`, all finite.
    pub fn with_joint_limit(mut self, limit: JointLimit) -> Result<Self> {
        limit.check(N, |s| format!("joint_limit.{s}"))?;
        let slot = &mut self.limits[limit.joint];
        if slot.is_some() {
            return Err(Error::param(
                "joint_limit.joint",
                limit.joint,
                "a joint without a limit yet (each joint is limited once)",
            ));
        }
        *slot = Some(limit);
        Ok(self)
    }

    /// `diag P`.
    #[must_use]
    pub fn p(&self) -> &[f64; N] {
        &self.p
    }
    /// `diag D`.
    #[must_use]
    pub fn d(&self) -> &[f64; N] {
        &self.d
    }
    /// The joint limits, by joint.
    #[must_use]
    pub fn joint_limits(&self) -> &[Option<JointLimit>; N] {
        &self.limits
    }
    /// Whether `g(q)` is added.
    #[must_use]
    pub fn gravity_compensation(&self) -> bool {
        self.gravity_compensation
    }
}

impl<const N: usize, P: FixedModel<N> + ?Sized> FixedItc<N, P> for FixedPd<N> {
    fn goal(&self) -> Option<&[f64; N]> {
        Some(&self.q_d)
    }
    #[inline]
    fn add_torque(&mut self, model: &mut P, q: &[f64; N], qd: &[f64; N], out: &mut [f64; N]) {
        for i in 0..N {
            out[i] += self.p[i] * (q[i] - self.q_d[i]) + self.d[i] * qd[i];
        }
        if self.gravity_compensation {
            let mut g = [0.0; N];
            model.gravity_fixed(q, &mut g);
            for i in 0..N {
                out[i] += g[i];
            }
        }
        for (i, l) in self.limits.iter().enumerate() {
            if let Some(l) = l {
                out[i] += l.gamma(q[i]);
            }
        }
    }
}

/// The PTC of Theorem 1 (eq. 19) with the switching of eq. 26p, for `N` degrees of freedom known
/// at compile time:
///
/// `h(q̇, q, t) = κ̇²(Δt) f(q̇/κ̇(Δt), q) + [κ̈(Δt)/κ̇(Δt)] M(q) q̇ + [1 − κ̇²(Δt)] g(q)`
///
/// with `Δt` frozen at the switch (eq. 26pp) and `h = f` for `t ≥ t0 + τ` without switching, as
/// [`super::PrescribedTime`] (which it equals, operation for operation), on stack storage only.
#[derive(Debug, Clone)]
pub struct FixedPrescribedTime<const N: usize, P, F, K> {
    model: P,
    itc: F,
    kappa: K,
    clock: SwitchClock,
    goal: [f64; N],
    status: ControllerStatus,
}

impl<const N: usize, P: FixedModel<N>, F: FixedItc<N, P>, K: TimeScale>
    FixedPrescribedTime<N, P, F, K>
{
    /// Builds the PTC. Checks as [`super::PrescribedTime::new`]: `κ` of class K1 (Definition
    /// 1.2; its `τ` is the horizon), `t0` finite, `ε ∈ (0, τ)`, `σ ≥ 0`, and state switching only
    /// with an ITC that has a goal. Does not allocate unless it errors.
    pub fn new(model: P, itc: F, kappa: K, t0: f64, switching: Switching) -> Result<Self> {
        crate::mapping::check_k1(&kappa)?;
        let clock = SwitchClock::new(t0, kappa.tau(), switching)?;
        let goal = match itc.goal() {
            Some(g) => *g,
            None if switching.sigma.is_some() => {
                return Err(Error::param(
                    "switching.sigma",
                    switching.sigma.unwrap_or_default(),
                    "unset: state switching needs an ITC with a goal q_d",
                ))
            }
            None => [0.0; N],
        };
        Ok(Self {
            model,
            itc,
            kappa,
            clock,
            goal,
            status: ControllerStatus {
                kappa_dot: 1.0,
                ..Default::default()
            },
        })
    }

    /// Evaluates the law at `(t, q, q̇)` into `out`, latching a switch if the state has left
    /// `S(ε, σ)` (eq. 26pp). Does not allocate.
    pub fn torque(&mut self, t: f64, q: &[f64; N], qd: &[f64; N], out: &mut [f64; N]) {
        let en = if self.clock.sigma().is_some() {
            error_norm(q, qd, &self.goal)
        } else {
            f64::INFINITY
        };
        let phase = self.clock.update(t, en);
        self.eval_phase(phase, q, qd, out);
    }

    /// Evaluates the law without changing the switching latch (time switching applies; state
    /// switching only once latched), as [`super::Simulated::torque_frozen`].
    pub fn torque_frozen(&mut self, t: f64, q: &[f64; N], qd: &[f64; N], out: &mut [f64; N]) {
        let phase = self.clock.phase(t);
        self.eval_phase(phase, q, qd, out);
    }

    /// Eq. 19 / 26p in the given branch.
    #[inline]
    fn eval_phase(&mut self, phase: Phase, q: &[f64; N], qd: &[f64; N], out: &mut [f64; N]) {
        match phase {
            Phase::Final => {
                self.itc.torque(&mut self.model, q, qd, out);
                self.status.kappa_dot = 1.0;
                self.status.kddot_over_kdot = 0.0;
                self.status.switched = true;
            }
            Phase::Scaled { dt, frozen } => {
                let e = self.kappa.eval(dt);
                let kd = e.kd;
                let ratio = e.kdd / e.kd;
                let qs = scaled_velocity(kd, qd);
                self.itc.torque(&mut self.model, q, &qs, out);
                let mut m = SMatrix::<f64, N, N>::zeros();
                self.model.mass_matrix_fixed(q, &mut m);
                let mut g = [0.0; N];
                self.model.gravity_fixed(q, &mut g);
                eq19_fixed(kd, ratio, qd, m.as_slice(), &g, out);
                self.status.kappa_dot = kd;
                self.status.kddot_over_kdot = ratio;
                self.status.switched = frozen;
            }
        }
        self.status.t_switch = self.clock.t_switch();
    }

    /// What the last evaluation used: `κ̇`, `κ̈/κ̇`, whether the gains are frozen, and `t_s`.
    #[must_use]
    pub fn status(&self) -> ControllerStatus {
        self.status
    }
    /// Clears the switching latch (a new manoeuvre from the same `t0`).
    pub fn reset(&mut self) {
        self.clock.reset();
    }
    /// Starts a new manoeuvre at `t0` (clears the latch). Errors (field `t0`) unless `t0` is
    /// finite.
    pub fn restart(&mut self, t0: f64) -> Result<()> {
        self.clock.restart(t0)
    }
    /// The switching clock.
    #[must_use]
    pub fn clock(&self) -> &SwitchClock {
        &self.clock
    }
    /// The goal `q_d` used by the state test.
    #[must_use]
    pub fn goal(&self) -> &[f64; N] {
        &self.goal
    }
    /// The nominal model.
    #[must_use]
    pub fn model(&self) -> &P {
        &self.model
    }
    /// The ITC `f`.
    #[must_use]
    pub fn itc(&self) -> &F {
        &self.itc
    }
    /// The time-scale function `κ`.
    #[must_use]
    pub fn kappa(&self) -> &K {
        &self.kappa
    }
}
