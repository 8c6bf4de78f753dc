//! Classical fixed-step fourth-order Runge–Kutta method with cubic Hermite dense output.
//!
//! Tableau: W. Kutta, "Beitrag zur näherungsweisen Integration totaler
//! Differentialgleichungen", *Z. Math. Phys.* 46 (1901) 435–453; see Hairer, Nørsett & Wanner,
//! *Solving ODEs I*, 2nd ed., Sec. II.1, Table 1.2 (left). Dense output: the cubic Hermite
//! interpolant of `(y_n, f_n)` and `(y_{n+1}, f_{n+1})` (ibid., Sec. II.6, eq. 6.7), of order 3.
// Index loops over several equally long buffers read more clearly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use super::common::{all_finite, hermite};
use super::{OdeSystem, SolverStats, StepError, Stepper};
use crate::error::{check_positive, Error};

/// Classical RK4 with a fixed step `h`: how a sampled real-time control loop sees the plant.
///
/// Each step has size `min(h, t_limit − t)` (a step that would overshoot `t_limit` by less than
/// `10⁻⁹·h` ends on it as well). The derivative `f(t_{n+1}, y_{n+1})` at the end of a step is
/// evaluated for the Hermite dense output and reused as the first stage of the next step, so a
/// step costs four right-hand-side evaluations. If the right-hand side is switched
/// discontinuously at the current time (a different system, a jump), call [`Stepper::reset`]
/// first; a kink (continuous right-hand side) needs only a step boundary.
///
/// There is no error control: [`SolverStats::rejected`] stays 0.
///
/// Until the first [`Stepper::reset`] the state is `t = 0`, `y = 0`.
#[derive(Debug, Clone)]
pub struct Rk4 {
    n: usize,
    h: f64,
    t: f64,
    t_prev: f64,
    y: Vec<f64>,
    y_prev: Vec<f64>,
    /// `F(t, y)`, valid when `f_valid`.
    f: Vec<f64>,
    f_valid: bool,
    /// `F(t_prev, y_prev)`.
    f_prev: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    ytmp: Vec<f64>,
    ynew: Vec<f64>,
    fnew: Vec<f64>,
    stats: SolverStats,
}

impl Rk4 {
    /// A fixed-step RK4 for systems of dimension `dim` with step `h` (s).
    ///
    /// # Errors
    /// [`Error::InvalidParameter`] naming `dim` if `dim = 0` or `h` if `h` is not a finite
    /// number `> 0`.
    pub fn new(dim: usize, h: f64) -> crate::Result<Self> {
        if dim == 0 {
            return Err(Error::param("dim", dim, "an integer >= 1"));
        }
        check_positive("h", h)?;
        let v = || vec![0.0; dim];
        Ok(Self {
            n: dim,
            h,
            t: 0.0,
            t_prev: 0.0,
            y: v(),
            y_prev: v(),
            f: v(),
            f_valid: false,
            f_prev: v(),
            k2: v(),
            k3: v(),
            k4: v(),
            ytmp: v(),
            ynew: v(),
            fnew: v(),
            stats: SolverStats::default(),
        })
    }

    /// The nominal step size (s).
    #[must_use]
    pub fn step_size(&self) -> f64 {
        self.h
    }
}

impl Stepper for Rk4 {
    fn reset(&mut self, sys: &mut dyn OdeSystem, t0: f64, y0: &[f64]) {
        assert_eq!(y0.len(), self.n, "Rk4::reset: y0 has the wrong length");
        assert_eq!(
            sys.dim(),
            self.n,
            "Rk4::reset: system has the wrong dimension"
        );
        self.t = t0;
        self.t_prev = t0;
        self.y.copy_from_slice(y0);
        self.y_prev.copy_from_slice(y0);
        self.f_valid = false;
    }

    fn step(&mut self, sys: &mut dyn OdeSystem, t_limit: f64) -> Result<(), StepError> {
        let (t, n) = (self.t, self.n);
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
        }
        let (h, t_new) = if t_limit - t <= self.h * (1.0 + 1e-9) {
            (t_limit - t, t_limit)
        } else {
            (self.h, t + self.h)
        };
        let hh = 0.5 * h;
        for i in 0..n {
            self.ytmp[i] = self.y[i] + hh * self.f[i];
        }
        sys.rhs(t + hh, &self.ytmp, &mut self.k2);
        for i in 0..n {
            self.ytmp[i] = self.y[i] + hh * self.k2[i];
        }
        sys.rhs(t + hh, &self.ytmp, &mut self.k3);
        for i in 0..n {
            self.ytmp[i] = self.y[i] + h * self.k3[i];
        }
        sys.rhs(t_new, &self.ytmp, &mut self.k4);
        for i in 0..n {
            self.ynew[i] =
                self.y[i] + h / 6.0 * (self.f[i] + 2.0 * (self.k2[i] + self.k3[i]) + self.k4[i]);
        }
        sys.rhs(t_new, &self.ynew, &mut self.fnew);
        self.stats.rhs_evaluations += 4;
        if !(all_finite(&self.ynew) && all_finite(&self.fnew)) {
            return Err(StepError::NonFinite { t });
        }
        std::mem::swap(&mut self.y_prev, &mut self.y);
        std::mem::swap(&mut self.y, &mut self.ynew);
        std::mem::swap(&mut self.f_prev, &mut self.f);
        std::mem::swap(&mut self.f, &mut self.fnew);
        self.t_prev = t;
        self.t = t_new;
        self.stats.steps += 1;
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
        hermite(
            self.t_prev,
            self.t,
            &self.y_prev,
            &self.f_prev,
            &self.y,
            &self.f,
            t,
            out,
        );
    }

    fn stats(&self) -> SolverStats {
        self.stats
    }
}
