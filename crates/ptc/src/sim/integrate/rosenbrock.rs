//! RODAS4: an L-stable, stiffly accurate Rosenbrock method of order 4 with an embedded
//! order-3 error estimate and a continuous extension of order 3.
//!
//! Coefficients: E. Hairer and G. Wanner, *Solving ODEs II: Stiff and Differential-Algebraic
//! Problems*, 2nd ed., Springer 1996, Sec. VI.4, Table 4.2 (page 452), in the transformed form
//! (`a_ij`, `c_ij`, `d_i`, and the dense-output coefficients `d_ij`) of subroutine `ROCOE`
//! (`METH = 1`) of their code `RODAS` (version of October 28, 1996); the stage equations,
//! step-size control (with Gustafsson's predictive controller) and finite differences follow the
//! code's core `ROSCOR`.

use nalgebra::DMatrix;

use super::common::{all_finite, err_norm, h_min, hinit, lu_factor, lu_solve, validate};
use super::{OdeSystem, SolverStats, StepError, Stepper, Tolerances};

const C2: f64 = 0.386;
const C3: f64 = 0.21;
const C4: f64 = 0.63;
const D1: f64 = 0.25;
const D2: f64 = -0.1043;
const D3: f64 = 0.1035;
const D4: f64 = -0.362_000_000_000_002_3e-1;
const A21: f64 = 0.1544e1;
const A31: f64 = 0.946_678_528_081_582_6;
const A32: f64 = 0.255_701_169_898_328_4;
const A41: f64 = 0.331_482_518_706_852_1e1;
const A42: f64 = 0.289_612_401_597_220_1e1;
const A43: f64 = 0.998_641_913_997_781_7;
const A51: f64 = 0.122_122_450_922_664_1e1;
const A52: f64 = 0.601_913_448_128_862_9e1;
const A53: f64 = 0.125_370_833_293_208_7e2;
const A54: f64 = -0.687_886_036_105_895;
const C21: f64 = -0.56688e1;
const C31: f64 = -0.243_009_335_683_387_5e1;
const C32: f64 = -0.206_359_915_709_191_5;
const C41: f64 = -0.107_352_905_815_137_5;
const C42: f64 = -0.959_456_225_102_335_5e1;
const C43: f64 = -0.204_702_861_480_961_6e2;
const C51: f64 = 0.749_644_331_396_764_7e1;
const C52: f64 = -0.102_468_043_146_435_2e2;
const C53: f64 = -0.339_999_035_281_990_5e2;
const C54: f64 = 0.117_089_089_320_616e2;
const C61: f64 = 0.808_324_679_592_152_2e1;
const C62: f64 = -0.798_113_298_806_489_3e1;
const C63: f64 = -0.315_215_943_287_437_1e2;
const C64: f64 = 0.163_193_054_312_313_6e2;
const C65: f64 = -0.605_881_823_883_405_4e1;
const GAMMA: f64 = 0.25;
const D21: f64 = 0.101_262_350_834_458_6e2;
const D22: f64 = -0.748_799_587_761_016_7e1;
const D23: f64 = -0.348_009_186_155_574_7e2;
const D24: f64 = -0.799_277_170_756_882_3e1;
const D25: f64 = 0.102_513_772_329_566_2e1;
const D31: f64 = -0.676_280_339_280_125_3;
const D32: f64 = 0.608_771_465_168_001_5e1;
const D33: f64 = 0.164_308_432_089_247_8e2;
const D34: f64 = 0.247_672_251_141_838_6e2;
const D35: f64 = -0.659_438_912_571_687_2e1;

/// Safety factor (`RODAS`'s `SAFE`).
const SAFE: f64 = 0.9;
/// Smallest ratio `h_new/h` (`RODAS`'s `WORK(3)`).
const FAC_MIN: f64 = 0.2;
/// Largest ratio `h_new/h` (`RODAS`'s `WORK(4)`).
const FAC_MAX: f64 = 6.0;
/// Consecutive singular iteration matrices before giving up (as in `RODAS`).
const MAX_SINGULAR: u32 = 5;
/// Consecutive attempts with a non-finite right-hand side before giving up.
const MAX_NONFINITE: u32 = 8;

/// Adaptive RODAS4 (Hairer & Wanner), for the stiff phase of a closed loop.
///
/// Six stages, five new right-hand-side evaluations per attempt; per accepted point also one
/// evaluation of `F(t, y)`, one for `∂F/∂t` (forward difference with
/// `δ = sqrt(ε·max(10⁻⁵, |t|))`, kept inside `[t, t_limit]`) and, unless
/// [`OdeSystem::jacobian`] provides `∂F/∂y`, `n` for a forward-difference Jacobian
/// (`δⱼ = sqrt(ε·max(10⁻⁵, |yⱼ|))`). The Jacobian and `∂F/∂t` are reused across rejected
/// attempts at the same `t`; the iteration matrix `I/(hγ) − J` is factored (in place, partial
/// pivoting) once per attempt. The error estimate is the last stage (difference of the stiffly
/// accurate 4th-order solution and the embedded 3rd-order one) in the norm of
/// [`super::Dopri5`]; step-size control as in `RODAS`: `h_new/h ∈ [0.2, 6]`, safety 0.9,
/// Gustafsson's predictive controller on accepted steps. [`Stepper::interpolate`] uses the
/// method's own continuous extension (order 3, from `RODAS`'s `CONT`), not a Hermite cubic.
///
/// Until the first [`Stepper::reset`] the state is `t = 0`, `y = 0`.
#[derive(Debug, Clone)]
pub struct Rodas4 {
    n: usize,
    tol: Tolerances,
    h_max: f64,
    h_init: Option<f64>,
    t: f64,
    t_prev: f64,
    y: Vec<f64>,
    ynew: Vec<f64>,
    /// `F(t, y)`.
    dy1: Vec<f64>,
    /// Stage right-hand side.
    dy: Vec<f64>,
    /// `∂F/∂t (t, y)`.
    fx: Vec<f64>,
    ytmp: Vec<f64>,
    ak: [Vec<f64>; 6],
    /// `∂F/∂y (t, y)`.
    jac: DMatrix<f64>,
    /// `true` when `dy1`, `fx` and `jac` belong to the current `(t, y)`.
    jac_valid: bool,
    /// LU factors of `I/(hγ) − J`, row-major.
    e: Vec<f64>,
    piv: Vec<usize>,
    /// Dense output of the last step: `y_prev` and the two correction terms.
    cont: [Vec<f64>; 3],
    /// Proposed size of the next step (0 before the first step after a reset).
    h: f64,
    /// Gustafsson controller memory: last accepted step and its error.
    hacc: f64,
    erracc: f64,
    accepted_since_reset: u64,
    stats: SolverStats,
}

impl Rodas4 {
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
            ynew: v(),
            dy1: v(),
            dy: v(),
            fx: v(),
            ytmp: v(),
            ak: [v(), v(), v(), v(), v(), v()],
            jac: DMatrix::zeros(dim, dim),
            jac_valid: false,
            e: vec![0.0; dim * dim],
            piv: vec![0; dim],
            cont: [v(), v(), v()],
            h: 0.0,
            hacc: 0.0,
            erracc: 1e-2,
            accepted_since_reset: 0,
            stats: SolverStats::default(),
        })
    }

    /// Sets the largest step size (s); `f64::INFINITY` (the default) means no limit.
    ///
    /// # Panics
    /// If `h_max` is not `> 0` (NaN included).
    pub fn with_max_step(mut self, h_max: f64) -> Self {
        assert!(h_max > 0.0, "Rodas4::with_max_step: h_max = {h_max} must be > 0");
        self.h_max = h_max;
        self
    }

    /// Sets the first step size after each reset (s) instead of the automatic choice (Hairer's
    /// `HINIT` with order 4).
    ///
    /// # Panics
    /// If `h0` is not a finite number `> 0`.
    pub fn with_initial_step(mut self, h0: f64) -> Self {
        assert!(
            h0.is_finite() && h0 > 0.0,
            "Rodas4::with_initial_step: h0 = {h0} must be a finite number > 0"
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

    /// `F(t, y)`, `∂F/∂y` and `∂F/∂t` at the current point; `false` if any is non-finite.
    fn prepare(&mut self, sys: &mut dyn OdeSystem, t_limit: f64) -> bool {
        let (t, n) = (self.t, self.n);
        sys.rhs(t, &self.y, &mut self.dy1);
        self.stats.rhs_evaluations += 1;
        if !all_finite(&self.dy1) {
            return false;
        }
        self.jac.fill(0.0);
        if !sys.jacobian(t, &self.y, &mut self.jac) {
            self.ytmp.copy_from_slice(&self.y);
            for j in 0..n {
                let ysafe = self.ytmp[j];
                let delt = (f64::EPSILON * ysafe.abs().max(1e-5)).sqrt();
                self.ytmp[j] = ysafe + delt;
                sys.rhs(t, &self.ytmp, &mut self.dy);
                self.ytmp[j] = ysafe;
                for i in 0..n {
                    self.jac[(i, j)] = (self.dy[i] - self.dy1[i]) / delt;
                }
            }
            self.stats.rhs_evaluations += n as u64;
        }
        self.stats.jacobian_evaluations += 1;
        if !self.jac.iter().all(|x| x.is_finite()) {
            return false;
        }
        // Forward difference in t, not crossing t_limit (a kink may sit there).
        let delt = (f64::EPSILON * t.abs().max(1e-5))
            .sqrt()
            .min(0.5 * (t_limit - t));
        sys.rhs(t + delt, &self.y, &mut self.dy);
        self.stats.rhs_evaluations += 1;
        for i in 0..n {
            self.fx[i] = (self.dy[i] - self.dy1[i]) / delt;
        }
        all_finite(&self.fx)
    }

    /// Solves stage `s`: `(I/(hγ) − J)·ak_s = dy + hd·fx + Σⱼ (c_sj/h)·ak_j`, with `dy` the
    /// stage's right-hand side (`dy1` for the first stage).
    #[inline]
    fn solve_stage(&mut self, s: usize, hd: f64, hc: &[f64], first: bool) {
        let n = self.n;
        let (done, rest) = self.ak.split_at_mut(s);
        let out = &mut rest[0];
        let src = if first { &self.dy1 } else { &self.dy };
        for i in 0..n {
            let mut v = src[i] + hd * self.fx[i];
            for (j, c) in hc.iter().enumerate() {
                v += c * done[j][i];
            }
            out[i] = v;
        }
        lu_solve(n, &self.e, &self.piv, out);
    }

    /// `ytmp = y + Σⱼ a_j·ak_j`.
    #[inline]
    fn stage_point(&mut self, a: &[f64]) {
        for i in 0..self.n {
            let mut v = self.y[i];
            for (j, aj) in a.iter().enumerate() {
                v += aj * self.ak[j][i];
            }
            self.ytmp[i] = v;
        }
    }

    /// Evaluates `F` into `dy`; `false` if non-finite.
    #[inline]
    fn eval(&mut self, sys: &mut dyn OdeSystem, t: f64, from_ynew: bool) -> bool {
        let src = if from_ynew { &self.ynew } else { &self.ytmp };
        sys.rhs(t, src, &mut self.dy);
        self.stats.rhs_evaluations += 1;
        all_finite(&self.dy)
    }

    /// One attempt of size `h` ending at `t_new`, with the iteration matrix already factored;
    /// fills `ynew` and `ak`, returns the error norm (NaN if a stage was non-finite).
    fn attempt(&mut self, sys: &mut dyn OdeSystem, h: f64, t_new: f64) -> f64 {
        let t = self.t;
        let ih = 1.0 / h;
        self.solve_stage(0, h * D1, &[], true);
        self.stage_point(&[A21]);
        if !self.eval(sys, t + C2 * h, false) {
            return f64::NAN;
        }
        self.solve_stage(1, h * D2, &[C21 * ih], false);
        self.stage_point(&[A31, A32]);
        if !self.eval(sys, t + C3 * h, false) {
            return f64::NAN;
        }
        self.solve_stage(2, h * D3, &[C31 * ih, C32 * ih], false);
        self.stage_point(&[A41, A42, A43]);
        if !self.eval(sys, t + C4 * h, false) {
            return f64::NAN;
        }
        self.solve_stage(3, h * D4, &[C41 * ih, C42 * ih, C43 * ih], false);
        self.stage_point(&[A51, A52, A53, A54]);
        if !self.eval(sys, t_new, false) {
            return f64::NAN;
        }
        self.solve_stage(4, 0.0, &[C51 * ih, C52 * ih, C53 * ih, C54 * ih], false);
        // Embedded (3rd-order) solution, then the new one.
        for i in 0..self.n {
            self.ynew[i] = self.ytmp[i] + self.ak[4][i];
        }
        if !self.eval(sys, t_new, true) {
            return f64::NAN;
        }
        self.solve_stage(
            5,
            0.0,
            &[C61 * ih, C62 * ih, C63 * ih, C64 * ih, C65 * ih],
            false,
        );
        for i in 0..self.n {
            self.ynew[i] += self.ak[5][i];
        }
        if !all_finite(&self.ynew) {
            return f64::NAN;
        }
        let ak6 = &self.ak[5];
        err_norm(self.n, &self.tol, &self.y, &self.ynew, |i| ak6[i])
    }
}

impl Stepper for Rodas4 {
    fn reset(&mut self, sys: &mut dyn OdeSystem, t0: f64, y0: &[f64]) {
        assert_eq!(y0.len(), self.n, "Rodas4::reset: y0 has the wrong length");
        assert_eq!(sys.dim(), self.n, "Rodas4::reset: system has the wrong dimension");
        self.t = t0;
        self.t_prev = t0;
        self.y.copy_from_slice(y0);
        self.jac_valid = false;
        self.h = 0.0;
        self.hacc = 0.0;
        self.erracc = 1e-2;
        self.accepted_since_reset = 0;
    }

    fn step(&mut self, sys: &mut dyn OdeSystem, t_limit: f64) -> Result<(), StepError> {
        let (t, n) = (self.t, self.n);
        if !(t_limit > t) {
            return Err(StepError::StepSizeTooSmall { t, h: t_limit - t });
        }
        if !self.jac_valid {
            if !self.prepare(sys, t_limit) {
                return Err(StepError::NonFinite { t });
            }
            self.jac_valid = true;
        }
        if self.h <= 0.0 {
            let hm = self.h_max.min(t_limit - t);
            self.h = match self.h_init {
                Some(h0) => h0.min(self.h_max),
                None => {
                    let [_, _, _, _, _, f1] = &mut self.ak;
                    hinit(
                        sys,
                        t,
                        &self.y,
                        &self.dy1,
                        &self.tol,
                        hm,
                        4,
                        &mut self.ytmp,
                        f1,
                        &mut self.stats,
                    )
                }
            };
        }
        let mut h = self.h.min(self.h_max);
        let mut reject = false;
        let mut nsing = 0u32;
        let mut nonfinite = 0u32;
        let mut last_was_nonfinite = false;
        loop {
            if !(h >= h_min(t)) {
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
            // Iteration matrix I/(hγ) − J, factored in place.
            let fac = 1.0 / (hs * GAMMA);
            for i in 0..n {
                for j in 0..n {
                    self.e[i * n + j] = -self.jac[(i, j)];
                }
                self.e[i * n + i] += fac;
            }
            if !lu_factor(n, &mut self.e, &mut self.piv) {
                nsing += 1;
                if nsing >= MAX_SINGULAR {
                    return Err(StepError::Singular { t });
                }
                reject = true;
                h = 0.5 * hs;
                continue;
            }
            self.stats.lu_decompositions += 1;
            let err = self.attempt(sys, hs, t_new);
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
            let mut fac =
                (err.powf(0.25) / SAFE).clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
            if err <= 1.0 {
                self.accepted_since_reset += 1;
                if self.accepted_since_reset > 1 {
                    // Gustafsson's predictive controller.
                    let facgus = (self.hacc / hs * (err * err / self.erracc).powf(0.25) / SAFE)
                        .clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
                    fac = fac.max(facgus);
                }
                self.hacc = hs;
                self.erracc = err.max(1e-2);
                let mut hnew = (hs / fac).min(self.h_max);
                if reject {
                    hnew = hnew.min(hs);
                }
                if clipped && hs < h {
                    // A stop shortened this step: do not let it shrink the following ones.
                    hnew = hnew.max(h);
                }
                let ak = &self.ak;
                let [c0, c2, c3] = &mut self.cont;
                for i in 0..n {
                    c0[i] = self.y[i];
                    c2[i] = D21 * ak[0][i]
                        + D22 * ak[1][i]
                        + D23 * ak[2][i]
                        + D24 * ak[3][i]
                        + D25 * ak[4][i];
                    c3[i] = D31 * ak[0][i]
                        + D32 * ak[1][i]
                        + D33 * ak[2][i]
                        + D34 * ak[3][i]
                        + D35 * ak[4][i];
                }
                std::mem::swap(&mut self.y, &mut self.ynew);
                self.t_prev = t;
                self.t = t_new;
                self.h = hnew;
                self.jac_valid = false;
                self.stats.steps += 1;
                return Ok(());
            }
            reject = true;
            self.stats.rejected += 1;
            h = hs / fac;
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
        let span = self.t - self.t_prev;
        if span == 0.0 {
            out.copy_from_slice(&self.y);
            return;
        }
        let s = (t - self.t_prev) / span;
        let s1 = 1.0 - s;
        let [c0, c2, c3] = &self.cont;
        for i in 0..self.n {
            out[i] = c0[i] * s1 + s * (self.y[i] + s1 * (c2[i] + s * c3[i]));
        }
    }

    fn stats(&self) -> SolverStats {
        self.stats
    }
}
