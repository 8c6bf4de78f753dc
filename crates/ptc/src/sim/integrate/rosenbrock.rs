//! RODAS-type Rosenbrock methods: L-stable, stiffly accurate, order 4 with an embedded order-3
//! error estimate and a continuous extension of order 3.
//!
//! Source: E. Hairer and G. Wanner, *Solving ODEs II: Stiff and Differential-Algebraic
//! Problems*, 2nd ed., Springer 1996, Sec. VI.4 (method of Table 4.2, page 452) and their code
//! `RODAS` (version of October 28, 1996): the coefficients in transformed form (`a_ij`, `c_ij`,
//! `d_i`, and the dense-output coefficients `d_ij`) are those of its subroutine `ROCOE`, `METH = 1`
//! (Hairer & Wanner) and `METH = 3` (G. Steinebach's "RODASP", 1993, the default here); the stage
//! equations, step-size control (with Gustafsson's predictive controller), finite differences and
//! dense output follow the code's core `ROSCOR` and function `CONTRO`.
// Index loops over several equally long buffers read more clearly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use nalgebra::DMatrix;

use super::common::{
    adaptive_step, all_finite, err_norm, hinit, jacobian, lu_factor, lu_solve, step_size_options,
    time_derivative, validate, AdaptiveMethod, AdaptiveStages, Attempt, StepControl,
};
use super::{OdeSystem, SolverStats, StepError, Stepper, Tolerances};

/// Coefficients of a RODAS-type method in `ROCOE`'s transformed form.
#[derive(Debug, Clone, Copy)]
struct Coefficients {
    c2: f64,
    c3: f64,
    c4: f64,
    d1: f64,
    d2: f64,
    d3: f64,
    d4: f64,
    a21: f64,
    a31: f64,
    a32: f64,
    a41: f64,
    a42: f64,
    a43: f64,
    a51: f64,
    a52: f64,
    a53: f64,
    a54: f64,
    c21: f64,
    c31: f64,
    c32: f64,
    c41: f64,
    c42: f64,
    c43: f64,
    c51: f64,
    c52: f64,
    c53: f64,
    c54: f64,
    c61: f64,
    c62: f64,
    c63: f64,
    c64: f64,
    c65: f64,
    gamma: f64,
    d21: f64,
    d22: f64,
    d23: f64,
    d24: f64,
    d25: f64,
    d31: f64,
    d32: f64,
    d33: f64,
    d34: f64,
    d35: f64,
}

/// `ROCOE`, `METH = 1`: Hairer & Wanner's RODAS (Solving ODEs II, Table VI.4.2).
#[allow(clippy::excessive_precision)]
const HAIRER_WANNER: Coefficients = Coefficients {
    c2: 0.386,
    c3: 0.21,
    c4: 0.63,
    d1: 0.25,
    d2: -0.1043,
    d3: 0.1035,
    d4: -0.362_000_000_000_002_3e-1,
    a21: 0.1544e1,
    a31: 0.946_678_528_081_582_6,
    a32: 0.255_701_169_898_328_4,
    a41: 0.331_482_518_706_852_1e1,
    a42: 0.289_612_401_597_220_1e1,
    a43: 0.998_641_913_997_781_7,
    a51: 0.122_122_450_922_664_1e1,
    a52: 0.601_913_448_128_862_9e1,
    a53: 0.125_370_833_293_208_7e2,
    a54: -0.687_886_036_105_895,
    c21: -0.56688e1,
    c31: -0.243_009_335_683_387_5e1,
    c32: -0.206_359_915_709_191_5,
    c41: -0.107_352_905_815_137_5,
    c42: -0.959_456_225_102_335_5e1,
    c43: -0.204_702_861_480_961_6e2,
    c51: 0.749_644_331_396_764_7e1,
    c52: -0.102_468_043_146_435_2e2,
    c53: -0.339_999_035_281_990_5e2,
    c54: 0.117_089_089_320_616e2,
    c61: 0.808_324_679_592_152_2e1,
    c62: -0.798_113_298_806_489_3e1,
    c63: -0.315_215_943_287_437_1e2,
    c64: 0.163_193_054_312_313_6e2,
    c65: -0.605_881_823_883_405_4e1,
    gamma: 0.25,
    d21: 0.101_262_350_834_458_6e2,
    d22: -0.748_799_587_761_016_7e1,
    d23: -0.348_009_186_155_574_7e2,
    d24: -0.799_277_170_756_882_3e1,
    d25: 0.102_513_772_329_566_2e1,
    d31: -0.676_280_339_280_125_3,
    d32: 0.608_771_465_168_001_5e1,
    d33: 0.164_308_432_089_247_8e2,
    d34: 0.247_672_251_141_838_6e2,
    d35: -0.659_438_912_571_687_2e1,
};

/// `ROCOE`, `METH = 3`: G. Steinebach's coefficients (1993; "RODASP", see G. Steinebach,
/// "Order-reduction of ROW-methods for DAEs and method of lines applications", Preprint 1741,
/// TH Darmstadt, 1995), order 4 also for linear parabolic / Prothero–Robinson-type problems.
#[allow(clippy::excessive_precision)]
const STEINEBACH: Coefficients = Coefficients {
    c2: 0.75,
    c3: 0.21,
    c4: 0.63,
    d1: 0.25,
    d2: -0.5,
    d3: -0.023504,
    d4: -0.0362,
    a21: 3.0,
    a31: 1.831036793486759,
    a32: 0.4955183967433795,
    a41: 2.304376582692669,
    a42: -0.05249275245743001,
    a43: -1.176798761832782,
    a51: -7.170454962423024,
    a52: -4.741636671481785,
    a53: -16.31002631330971,
    a54: -1.062004044111401,
    c21: -12.0,
    c31: -8.791795173947035,
    c32: -2.207865586973518,
    c41: 10.81793056857153,
    c42: 6.780270611428266,
    c43: 19.5348594464241,
    c51: 34.19095006749676,
    c52: 15.49671153725963,
    c53: 54.7476087596413,
    c54: 14.16005392148534,
    c61: 34.62605830930532,
    c62: 15.30084976114473,
    c63: 56.99955578662667,
    c64: 18.40807009793095,
    c65: -5.714285714285717,
    gamma: 0.25,
    d21: 25.09876703708589,
    d22: 11.62013104361867,
    d23: 28.49148307714626,
    d24: -5.664021568594133,
    d25: 0.0,
    d31: 1.638054557396973,
    d32: -0.7373619806678748,
    d33: 8.47791821923899,
    d34: 15.9925314877952,
    d35: -1.882352941176471,
};

/// Which coefficient set of Hairer & Wanner's `RODAS` code a [`Rodas4`] uses. Both are L-stable,
/// stiffly accurate Rosenbrock methods of order 4 with an embedded order-3 solution and an
/// order-3 continuous extension, with six stages in the same transformed form.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum RodasCoefficients {
    /// `METH = 1`: the original RODAS (Hairer & Wanner, *Solving ODEs II*, Sec. VI.4,
    /// Table 4.2). Suffers order reduction on stiff problems with smooth time-dependent forcing
    /// (Prothero–Robinson type `ẏ = λ(y − φ(t)) + φ'(t)`, `|hλ| ≫ 1`): on the 4-state test
    /// system with eigenvalues −2090, −41, −55 ± 38i and such forcing it takes ~17× more steps at
    /// `rtol = 1e-8` than [`RodasCoefficients::Steinebach`].
    HairerWanner,
    /// `METH = 3` (the default): G. Steinebach's "RODASP" coefficients (1993; G. Steinebach,
    /// "Order-reduction of ROW-methods for DAEs and method of lines applications", Preprint
    /// 1741, TH Darmstadt, 1995), built to keep order 4 on linear parabolic and
    /// Prothero–Robinson-type problems — the situation of a stiff closed loop tracking a smooth
    /// reference.
    #[default]
    Steinebach,
}

impl RodasCoefficients {
    fn table(self) -> Coefficients {
        match self {
            RodasCoefficients::HairerWanner => HAIRER_WANNER,
            RodasCoefficients::Steinebach => STEINEBACH,
        }
    }
}

/// Safety factor (`RODAS`'s `SAFE`).
const SAFE: f64 = 0.9;
/// Smallest ratio `h_new/h` (`RODAS`'s `WORK(3)`).
const FAC_MIN: f64 = 0.2;
/// Largest ratio `h_new/h` (`RODAS`'s `WORK(4)`).
const FAC_MAX: f64 = 6.0;

/// Adaptive RODAS-type Rosenbrock method of order 4(3), for the stiff phase of a closed loop.
///
/// By default it uses Steinebach's RODASP coefficients ([`RodasCoefficients::Steinebach`]),
/// which avoid the order reduction of the original RODAS (Hairer & Wanner,
/// [`RodasCoefficients::HairerWanner`], selectable with [`Rodas4::with_coefficients`]) on stiff
/// systems driven by smooth time-dependent inputs.
///
/// Six stages, five new right-hand-side evaluations per attempt; per accepted point also one
/// evaluation of `F(t, y)`, one for `∂F/∂t` (forward difference with
/// `δ = sqrt(ε)·max(|t|, 1)`, kept inside `[t, t_limit]`) and, unless
/// [`OdeSystem::jacobian`] provides `∂F/∂y`, `n` for a forward-difference Jacobian
/// (`δⱼ = sqrt(ε)·max(|yⱼ|, 1)`). The Jacobian and `∂F/∂t` are reused across rejected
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
    coef: Coefficients,
    coef_kind: RodasCoefficients,
    ctl: StepControl,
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
    /// Gustafsson controller memory: last accepted step and its error.
    hacc: f64,
    erracc: f64,
    accepted_since_reset: u64,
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
            coef: STEINEBACH,
            coef_kind: RodasCoefficients::Steinebach,
            ctl: StepControl::new(tol),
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
            hacc: 0.0,
            erracc: 1e-2,
            accepted_since_reset: 0,
        })
    }

    step_size_options!(Rodas4, 4);

    /// Selects the coefficient set (default [`RodasCoefficients::Steinebach`]).
    #[must_use]
    pub fn with_coefficients(mut self, c: RodasCoefficients) -> Self {
        self.coef = c.table();
        self.coef_kind = c;
        self
    }

    /// The coefficient set in use.
    #[must_use]
    pub fn coefficients(&self) -> RodasCoefficients {
        self.coef_kind
    }

    /// `F(t, y)`, `∂F/∂y` and `∂F/∂t` at the current point; `false` if any is non-finite.
    fn evaluate_at_point<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t_limit: f64) -> bool {
        let t = self.ctl.t;
        sys.rhs(t, &self.y, &mut self.dy1);
        self.ctl.stats.rhs_evaluations += 1;
        if !all_finite(&self.dy1) {
            return false;
        }
        if !jacobian(
            sys,
            t,
            &self.y,
            &self.dy1,
            &mut self.jac,
            &mut self.ytmp,
            &mut self.dy,
            &mut self.ctl.stats,
        ) {
            return false;
        }
        time_derivative(
            sys,
            t,
            t_limit,
            &self.y,
            &self.dy1,
            &mut self.fx,
            &mut self.dy,
            &mut self.ctl.stats,
        )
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
    fn eval<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, t: f64, from_ynew: bool) -> bool {
        let src = if from_ynew { &self.ynew } else { &self.ytmp };
        sys.rhs(t, src, &mut self.dy);
        self.ctl.stats.rhs_evaluations += 1;
        all_finite(&self.dy)
    }

    /// One attempt of size `h` ending at `t_new`, with the iteration matrix already factored;
    /// fills `ynew` and `ak`, returns the error norm (NaN if a stage was non-finite).
    fn stages<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, h: f64, t_new: f64) -> f64 {
        let t = self.ctl.t;
        let k = self.coef;
        let ih = 1.0 / h;
        self.solve_stage(0, h * k.d1, &[], true);
        self.stage_point(&[k.a21]);
        if !self.eval(sys, t + k.c2 * h, false) {
            return f64::NAN;
        }
        self.solve_stage(1, h * k.d2, &[k.c21 * ih], false);
        self.stage_point(&[k.a31, k.a32]);
        if !self.eval(sys, t + k.c3 * h, false) {
            return f64::NAN;
        }
        self.solve_stage(2, h * k.d3, &[k.c31 * ih, k.c32 * ih], false);
        self.stage_point(&[k.a41, k.a42, k.a43]);
        if !self.eval(sys, t + k.c4 * h, false) {
            return f64::NAN;
        }
        self.solve_stage(3, h * k.d4, &[k.c41 * ih, k.c42 * ih, k.c43 * ih], false);
        self.stage_point(&[k.a51, k.a52, k.a53, k.a54]);
        if !self.eval(sys, t_new, false) {
            return f64::NAN;
        }
        self.solve_stage(
            4,
            0.0,
            &[k.c51 * ih, k.c52 * ih, k.c53 * ih, k.c54 * ih],
            false,
        );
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
            &[k.c61 * ih, k.c62 * ih, k.c63 * ih, k.c64 * ih, k.c65 * ih],
            false,
        );
        for i in 0..self.n {
            self.ynew[i] += self.ak[5][i];
        }
        if !all_finite(&self.ynew) {
            return f64::NAN;
        }
        let ak6 = &self.ak[5];
        err_norm(self.n, &self.ctl.tol, &self.y, &self.ynew, |i| ak6[i])
    }
}

impl Rodas4 {
    /// The step-size ratio `err^(1/4)/SAFE` within `[1/6, 5]` (`h_new = h/fac`).
    fn factor(err: f64) -> f64 {
        (err.powf(0.25) / SAFE).clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN)
    }
}

impl AdaptiveMethod for Rodas4 {
    fn control(&mut self) -> &mut StepControl {
        &mut self.ctl
    }

    /// `RODAS`'s controller with Gustafsson's predictive correction from the second accepted
    /// step after a reset.
    fn accepted(&mut self, err: f64, h: f64) -> f64 {
        let mut fac = Self::factor(err);
        self.accepted_since_reset += 1;
        if self.accepted_since_reset > 1 {
            // Gustafsson's predictive controller.
            let facgus = (self.hacc / h * (err * err / self.erracc).powf(0.25) / SAFE)
                .clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
            fac = fac.max(facgus);
        }
        self.hacc = h;
        self.erracc = err.max(1e-2);
        h / fac
    }

    fn commit(&mut self, _h: f64, h_next: f64) -> f64 {
        let ak = &self.ak;
        let k = &self.coef;
        let [c0, c2, c3] = &mut self.cont;
        for i in 0..self.n {
            c0[i] = self.y[i];
            c2[i] = k.d21 * ak[0][i]
                + k.d22 * ak[1][i]
                + k.d23 * ak[2][i]
                + k.d24 * ak[3][i]
                + k.d25 * ak[4][i];
            c3[i] = k.d31 * ak[0][i]
                + k.d32 * ak[1][i]
                + k.d33 * ak[2][i]
                + k.d34 * ak[3][i]
                + k.d35 * ak[4][i];
        }
        std::mem::swap(&mut self.y, &mut self.ynew);
        self.jac_valid = false;
        h_next
    }
}

impl<S: OdeSystem + ?Sized> AdaptiveStages<S> for Rodas4 {
    fn prepare(&mut self, sys: &mut S, t_limit: f64) -> Result<(), StepError> {
        if !self.jac_valid {
            if !self.evaluate_at_point(sys, t_limit) {
                return Err(StepError::NonFinite { t: self.ctl.t });
            }
            self.jac_valid = true;
        }
        Ok(())
    }

    fn initial_step(&mut self, sys: &mut S, h_max: f64) -> f64 {
        let [_, _, _, _, _, f1] = &mut self.ak;
        hinit(
            sys,
            self.ctl.t,
            &self.y,
            &self.dy1,
            &self.ctl.tol,
            h_max,
            4,
            &mut self.ytmp,
            f1,
            &mut self.ctl.stats,
        )
    }

    /// Factors the iteration matrix `I/(hγ) − J` in place, then computes the stages.
    fn attempt(&mut self, sys: &mut S, h: f64, t_new: f64) -> Attempt {
        let n = self.n;
        let fac = 1.0 / (h * self.coef.gamma);
        for i in 0..n {
            for j in 0..n {
                self.e[i * n + j] = -self.jac[(i, j)];
            }
            self.e[i * n + i] += fac;
        }
        if !lu_factor(n, &mut self.e, &mut self.piv) {
            return Attempt::Singular;
        }
        self.ctl.stats.lu_decompositions += 1;
        Attempt::Error(self.stages(sys, h, t_new))
    }

    fn rejected(&mut self, _sys: &mut S, err: f64, h: f64) -> Result<f64, StepError> {
        Ok(h / Self::factor(err))
    }
}

impl Stepper for Rodas4 {
    fn reset(&mut self, sys: &mut dyn OdeSystem, t0: f64, y0: &[f64]) {
        assert_eq!(y0.len(), self.n, "Rodas4::reset: y0 has the wrong length");
        assert_eq!(
            sys.dim(),
            self.n,
            "Rodas4::reset: system has the wrong dimension"
        );
        self.ctl.reset(t0);
        self.y.copy_from_slice(y0);
        self.jac_valid = false;
        self.hacc = 0.0;
        self.erracc = 1e-2;
        self.accepted_since_reset = 0;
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
        let span = self.ctl.t - self.ctl.t_prev;
        if span == 0.0 {
            out.copy_from_slice(&self.y);
            return;
        }
        let s = (t - self.ctl.t_prev) / span;
        let s1 = 1.0 - s;
        let [c0, c2, c3] = &self.cont;
        for i in 0..self.n {
            out[i] = c0[i] * s1 + s * (self.y[i] + s1 * (c2[i] + s * c3[i]));
        }
    }

    fn stats(&self) -> SolverStats {
        self.ctl.stats
    }
}
