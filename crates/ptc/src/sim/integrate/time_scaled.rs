//! The PTC's closed loop integrated in the ITC's time while its gains grow ([`TimeScaled`]).
//!
//! Before switching the PTC is the ITC re-timed (Theorem 1): with `s = κ(t − t0)` and the state
//! `x = (q, v)`, `v = q̇/κ̇`, the closed loop `ẏ = F(t, y)` of `y = (q, q̇)` reads
//!
//! ```text
//! dq/ds = v,   dv/ds = (q̈ − κ̈·v)/κ̇²,   q̈ = F(t, (q, κ̇·v))[n..],   t = t0 + μ(s)
//! ```
//!
//! which for the nominal plant is the ITC's own closed loop plus the disturbance seen in ITC time,
//! `M⁻¹d/κ̇²` (eq. 28). Its Jacobian hardly moves while the gains grow, where the Jacobian of `F`
//! in `t` grows like `κ̇`, so an exponential method with a reused Jacobian resolves the fast mode
//! each disturbance kink excites exactly, in one step per sample, where Dormand–Prince in `t` is
//! held to steps far below the sample by it.

use super::exprb43::Exprb43;
use super::{OdeSystem, SolverStats, StepError, Stepper, Tolerances};
use crate::mapping::KappaEval;

/// The closed loop in the ITC's time `s`, evaluated through the closed loop in `t`.
struct InItcTime<'a> {
    sys: &'a mut dyn OdeSystem,
    t0: f64,
    n: usize,
    /// The step's end, `s` and `t`: `t` is used as is there, not `t0 + μ(s)`.
    s_end: f64,
    t_end: f64,
    y: &'a mut [f64],
    dy: &'a mut [f64],
}

impl InItcTime<'_> {
    /// `t` at the ITC time `s`.
    fn time(&self, s: f64) -> f64 {
        if s.to_bits() == self.s_end.to_bits() {
            return self.t_end;
        }
        match self.sys.time_scale() {
            Some((k, _)) => self.t0 + k.mu(s),
            None => f64::NAN,
        }
    }
}

impl OdeSystem for InItcTime<'_> {
    fn dim(&self) -> usize {
        2 * self.n
    }

    fn rhs(&mut self, s: f64, x: &[f64], dx: &mut [f64]) {
        let n = self.n;
        let t = self.time(s);
        let (_, e) = kappa_at(self.sys, t);
        let (q, v) = x.split_at(n);
        let (yq, yv) = self.y.split_at_mut(n);
        yq.copy_from_slice(q);
        for (o, v) in yv.iter_mut().zip(v) {
            *o = e.kd * v;
        }
        self.sys.rhs(t, self.y, self.dy);
        let inv = 1.0 / (e.kd * e.kd);
        let (dq, dv) = dx.split_at_mut(n);
        dq.copy_from_slice(v);
        for i in 0..n {
            dv[i] = (self.dy[n + i] - e.kdd * v[i]) * inv;
        }
    }
}

/// A stepper for a closed loop `y = (q, q̇)` in `t` whose law follows a time scale
/// ([`OdeSystem::time_scale`]): it integrates the loop in the ITC's time `s = κ(t − t0)` with
/// the state `(q, q̇/κ̇)` by [`Exprb43`] and reports `t` and `(q, q̇)`.
///
/// A step to `t_limit` is a step to `κ(t_limit − t0)`; the stages' times are `t0 + μ(s)`, the
/// step's end `t_limit` itself. The tolerances apply to the state it integrates, `(q, q̇/κ̇)`:
/// the ITC's own position and velocity (Theorem 1). In the paper's example this keeps `q` and
/// `q̇` as close to a reference at rtol 1e-13 as Dormand–Prince in `t` does at the same
/// tolerances (a simulation test says so), at one step per 10 ms disturbance sample. Dense output:
/// the Hermite interpolant in `s` at `s(t)`, with `s(t)` and `κ̇(t)` the cubic Hermite
/// interpolants of `κ, κ̇` and `κ̇, κ̈` between the step's ends (within `h⁴·max|κ⁗|/384` of
/// `κ`, far below the interpolant's own error).
///
/// Valid only while the law follows the time scale: the caller stops the steps at the switching
/// time. A system without a time scale, or a limit at or beyond `t0 + τ`, fails the step
/// ([`StepError::NonFinite`]).
#[derive(Debug, Clone)]
pub struct TimeScaled {
    inner: Exprb43,
    n: usize,
    /// `t0` of the time scale.
    t0: f64,
    t: f64,
    t_prev: f64,
    /// `κ, κ̇, κ̈` at `t` and at `t_prev`.
    k: KappaEval,
    k_prev: KappaEval,
    y: Vec<f64>,
    x_work: Vec<f64>,
    y_work: Vec<f64>,
    dy_work: Vec<f64>,
}

impl TimeScaled {
    /// A stepper for closed loops with `dim = 2n` states and tolerances `tol`.
    ///
    /// # Errors
    /// [`crate::Error::InvalidParameter`] naming `dim`, `rtol` or `atol` if `dim` is not an even
    /// integer `≥ 2` or a tolerance is not a finite number `> 0`.
    pub fn new(dim: usize, tol: Tolerances) -> crate::Result<Self> {
        if dim == 0 || !dim.is_multiple_of(2) {
            return Err(crate::Error::param("dim", dim, "an even integer >= 2"));
        }
        Ok(Self {
            inner: Exprb43::new(dim, tol)?,
            n: dim / 2,
            t0: f64::NAN,
            t: 0.0,
            t_prev: 0.0,
            k: KappaEval::NAN,
            k_prev: KappaEval::NAN,
            y: vec![0.0; dim],
            x_work: vec![0.0; dim],
            y_work: vec![0.0; dim],
            dy_work: vec![0.0; dim],
        })
    }

    /// Sets the largest step size in the ITC's time `s`; see [`Exprb43::with_max_step`].
    #[must_use]
    pub fn with_max_step(mut self, h_max: f64) -> Self {
        self.inner = self.inner.with_max_step(h_max);
        self
    }

    /// The closed loop `sys` seen in the ITC's time, over this stepper's buffers, with the step's
    /// end `(s, t)`.
    fn in_s<'a>(
        sys: &'a mut dyn OdeSystem,
        t0: f64,
        n: usize,
        end: (f64, f64),
        y: &'a mut [f64],
        dy: &'a mut [f64],
    ) -> InItcTime<'a> {
        InItcTime {
            sys,
            t0,
            n,
            s_end: end.0,
            t_end: end.1,
            y,
            dy,
        }
    }
}

/// `κ, κ̇, κ̈` at `t` (NaN without a time scale).
fn kappa_at(sys: &dyn OdeSystem, t: f64) -> (f64, KappaEval) {
    sys.time_scale()
        .map_or((f64::NAN, KappaEval::NAN), |(k, t0)| (t0, k.eval(t - t0)))
}

impl Stepper for TimeScaled {
    fn reset(&mut self, sys: &mut dyn OdeSystem, t0: f64, y0: &[f64]) {
        assert_eq!(
            y0.len(),
            2 * self.n,
            "TimeScaled::reset: y0 has the wrong length"
        );
        let (k_t0, e) = kappa_at(sys, t0);
        self.t0 = k_t0;
        self.t = t0;
        self.t_prev = t0;
        self.k = e;
        self.k_prev = e;
        self.y.copy_from_slice(y0);
        self.x_work.copy_from_slice(y0);
        for v in &mut self.x_work[self.n..] {
            *v /= e.kd;
        }
        let mut sys_s = Self::in_s(
            sys,
            k_t0,
            self.n,
            (e.k, t0),
            &mut self.y_work,
            &mut self.dy_work,
        );
        self.inner.reset(&mut sys_s, e.k, &self.x_work);
    }

    fn step(&mut self, sys: &mut dyn OdeSystem, t_limit: f64) -> Result<(), StepError> {
        let t = self.t;
        let (_, e_limit) = kappa_at(sys, t_limit);
        if !(e_limit.k.is_finite() && e_limit.kd.is_finite() && e_limit.kd > 0.0) {
            return Err(StepError::NonFinite { t });
        }
        let mut sys_s = Self::in_s(
            sys,
            self.t0,
            self.n,
            (e_limit.k, t_limit),
            &mut self.y_work,
            &mut self.dy_work,
        );
        self.inner
            .step(&mut sys_s, e_limit.k)
            .map_err(|err| match err {
                StepError::StepSizeTooSmall { h, .. } => StepError::StepSizeTooSmall { t, h },
                StepError::NonFinite { .. } => StepError::NonFinite { t },
                StepError::Singular { .. } => StepError::Singular { t },
            })?;
        let s_new = self.inner.t();
        let t_new = sys_s.time(s_new);
        let (_, e_new) = kappa_at(sys, t_new);
        self.t_prev = t;
        self.t = t_new;
        self.k_prev = self.k;
        self.k = e_new;
        self.y.copy_from_slice(self.inner.y());
        for v in &mut self.y[self.n..] {
            *v *= e_new.kd;
        }
        Ok(())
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
        if t == self.t || self.t <= self.t_prev {
            out.copy_from_slice(&self.y);
            return;
        }
        let (a, b) = (&self.k_prev, &self.k);
        let mut s = [0.0];
        let mut kd = [0.0];
        super::hermite(
            self.t_prev,
            self.t,
            &[a.k],
            &[a.kd],
            &[b.k],
            &[b.kd],
            t,
            &mut s,
        );
        super::hermite(
            self.t_prev,
            self.t,
            &[a.kd],
            &[a.kdd],
            &[b.kd],
            &[b.kdd],
            t,
            &mut kd,
        );
        let s = if t == self.t_prev {
            self.inner.t_prev()
        } else {
            s[0]
        };
        self.inner.interpolate(s, out);
        for v in &mut out[self.n..] {
            *v *= kd[0];
        }
    }

    fn stats(&self) -> SolverStats {
        self.inner.stats()
    }

    /// `true`, as for [`Exprb43`].
    fn prefers_output_stops(&self) -> bool {
        true
    }
}
