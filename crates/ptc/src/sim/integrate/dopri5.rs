//! Dormand–Prince 5(4) with FSAL, PI step-size control and Shampine's 4th-order dense output.
//!
//! Tableau: J. R. Dormand and P. J. Prince, "A family of embedded Runge–Kutta formulae",
//! *J. Comput. Appl. Math.* 6 (1980) 19–26; error coefficients, dense-output coefficients `d`
//! (L. F. Shampine, "Some practical Runge–Kutta formulas", *Math. Comp.* 46 (1986) 135–150),
//! PI controller and initial step as in Hairer's code `DOPRI5` (Hairer, Nørsett & Wanner,
//! *Solving ODEs I*, 2nd ed., Springer 1993, Sec. II.4–II.6, Table 5.2 and the code's `CONTD5`).
// Index loops over several equally long buffers read more clearly than zipped iterators here.
#![allow(clippy::needless_range_loop)]

use std::cell::RefCell;

use super::common::{
    adaptive_step, all_finite, err_norm, hinit, pow_lower_bound, step_size_options, validate,
    AdaptiveMethod, AdaptiveStages, Attempt, StepControl,
};
use super::{OdeSystem, SolverStats, StepError, Stepper, Tolerances};
use wide::f64x2;

const C2: f64 = 0.2;
const C3: f64 = 0.3;
const C4: f64 = 0.8;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 0.2;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
const A71: f64 = 35.0 / 384.0;
const A73: f64 = 500.0 / 1113.0;
const A74: f64 = 125.0 / 192.0;
const A75: f64 = -2187.0 / 6784.0;
const A76: f64 = 11.0 / 84.0;
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// Safety factor of the step-size controller (`DOPRI5`'s `SAFE`).
const SAFE: f64 = 0.9;
/// Smallest ratio `h_new/h` (`DOPRI5`'s `FAC1`).
const FAC_MIN: f64 = 0.2;
/// Largest ratio `h_new/h` (`DOPRI5`'s `FAC2`).
const FAC_MAX: f64 = 10.0;
/// PI (Lund-stabilisation) exponent of the previous error (`DOPRI5`'s `BETA`).
const BETA: f64 = 0.04;
/// Exponent of the current error, `1/5 − 0.75·β`.
const EXPO1: f64 = 0.2 - BETA * 0.75;

/// Adaptive Dormand–Prince 5(4) (`DOPRI5` of Hairer, Nørsett & Wanner), non-stiff.
///
/// Local extrapolation (the 5th-order solution is propagated), FSAL (six right-hand-side
/// evaluations per step), error norm `sqrt(1/n Σ (errᵢ/(atol + rtol·max(|y0ᵢ|,|y1ᵢ|)))²)`, PI
/// step-size control with Hairer's defaults (safety 0.9, `h_new/h ∈ [0.2, 10]`, β = 0.04),
/// Hairer's automatic initial step and the 4th-order continuous extension for
/// [`Stepper::interpolate`].
///
/// The first stage of a step is the last of the previous one (FSAL): if the right-hand side is
/// switched discontinuously at the current time (a different system, a jump), call
/// [`Stepper::reset`] first; a kink (continuous right-hand side) needs no reset, only a step
/// boundary, which the `t_limit` argument of [`Stepper::step`] provides.
///
/// Until the first [`Stepper::reset`] the state is `t = 0`, `y = 0`.
#[derive(Debug, Clone)]
pub struct Dopri5 {
    n: usize,
    ctl: StepControl,
    y: Vec<f64>,
    /// Stages `k1..k7`, one after the other (`n` values each, see [`rows`]); `k1 = F(t, y)` when
    /// `k1_valid`.
    k: Vec<f64>,
    k1_valid: bool,
    ynew: Vec<f64>,
    ytmp: Vec<f64>,
    /// The last step's stages `k1..k7` (the attempts write `k`) and its size, start and
    /// end (`y_prev` to `y`), for its dense output.
    k_done: Vec<f64>,
    h_done: f64,
    y_prev: Vec<f64>,
    /// The dense-output coefficients (`DOPRI5`'s `RCONT1..RCONT5`) of the last step, formed at
    /// its first interpolation: a simulation whose output instants are step ends (a stop at
    /// every sample) never interpolates, and the coefficients cost about a fifth of a
    /// Dormand–Prince step's work outside its right-hand sides.
    dense: RefCell<Dense>,
    /// The previous accepted error (`DOPRI5`'s `FACOLD`), for the PI controller.
    facold: f64,
    /// `facold^β` for the `facold` in [`Self::facold_pow_of`] (it stays `1e−4` while the errors
    /// are that small, so one `powf` serves many steps).
    facold_pow: f64,
    /// The `facold` of [`Self::facold_pow`] (NaN: none yet).
    facold_pow_of: f64,
}

/// The dense-output coefficients of [`Dopri5`]'s last step, once formed.
#[derive(Debug, Clone)]
struct Dense {
    /// `rcont` holds the last step's coefficients.
    fresh: bool,
    rcont: [Vec<f64>; 5],
}

impl Dopri5 {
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
            k: vec![0.0; 7 * dim],
            k1_valid: false,
            ynew: v(),
            ytmp: v(),
            k_done: vec![0.0; 7 * dim],
            h_done: 0.0,
            y_prev: v(),
            dense: RefCell::new(Dense {
                fresh: false,
                rcont: [v(), v(), v(), v(), v()],
            }),
            facold: 1e-4,
            facold_pow: f64::NAN,
            facold_pow_of: f64::NAN,
        })
    }

    step_size_options!(Dopri5, 5);

    /// [`Stepper::step`] for a system whose type is known at compile time: the same step, the
    /// same bits, with the right-hand side called directly rather than through a trait object.
    ///
    /// # Errors
    /// As [`Stepper::step`].
    #[inline]
    pub fn step_typed<S: OdeSystem>(&mut self, sys: &mut S, t_limit: f64) -> Result<(), StepError> {
        adaptive_step(self, sys, t_limit)
    }

    /// `facold^β` if cached for the current `facold`.
    #[inline]
    fn cached_facold_pow(&self) -> Option<f64> {
        (self.facold_pow_of.to_bits() == self.facold.to_bits()).then_some(self.facold_pow)
    }

    /// Evaluates `F(t, y)` into `k[dst]`; `y` is `ytmp` (or `ynew` for the last stage).
    #[inline]
    fn eval<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        t: f64,
        dst: usize,
        from_ynew: bool,
    ) -> bool {
        let src = if from_ynew { &self.ynew } else { &self.ytmp };
        let n = self.n;
        let k = &mut self.k[dst * n..(dst + 1) * n];
        sys.rhs(t, src, k);
        self.ctl.stats.rhs_evaluations += 1;
        all_finite(k)
    }

    /// One attempt of size `h` from `(t, y)` ending at `t_new`; fills `ynew`, `k[1..7]` and
    /// returns the error norm (non-finite if a stage was).
    fn stages<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, h: f64, t_new: f64) -> f64 {
        if self.n == 4 {
            if let (Ok(y), Ok(k1)) = (
                <[f64; 4]>::try_from(&self.y[..]),
                <[f64; 4]>::try_from(&self.k[..4]),
            ) {
                return self.stages4(sys, h, t_new, y, k1);
            }
        }
        self.stages_any(sys, h, t_new)
    }

    /// [`Self::stages`] for 4 states (the two-link loops), from `y` and the first stage `k1`:
    /// the stages and the states they are evaluated at on the stack, so that nothing is
    /// re-sliced, bounds-checked or reloaded between the right-hand sides; their combinations
    /// unrolled on SIMD pairs ([`combine4`]). The same operations in the same order as
    /// [`Self::stages_any`] (the same bits). The stages and `ynew` are stored for the dense output
    /// and the commit only for an error norm `≤ 1` (a step that is accepted).
    #[inline(always)]
    fn stages4<S: OdeSystem + ?Sized>(
        &mut self,
        sys: &mut S,
        h: f64,
        t_new: f64,
        y: [f64; 4],
        k1: [f64; 4],
    ) -> f64 {
        let t = self.ctl.t;
        let mut k = [[0.0f64; 4]; 7];
        k[0] = k1;
        let mut u = [0.0f64; 4];
        let mut evals = 0u64;
        // `u = y + h·Σ aⱼ kⱼ` (from `0.0` when `$zero`), then `k[$dst] = F($t, u)`
        macro_rules! stage {
            ($dst:expr, $t:expr, $zero:literal, $($a:expr => $j:expr),+) => {{
                combine4::<$zero, _>(&mut u, &y, h, [$(($a, &k[$j][..])),+]);
                sys.rhs($t, &u, &mut k[$dst]);
                evals += 1;
                if !all_finite(&k[$dst]) {
                    self.ctl.stats.rhs_evaluations += evals;
                    return f64::NAN;
                }
            }};
        }
        stage!(1, t + C2 * h, true, A21 => 0);
        stage!(2, t + C3 * h, true, A31 => 0, A32 => 1);
        stage!(3, t + C4 * h, true, A41 => 0, A42 => 1, A43 => 2);
        stage!(4, t + C5 * h, true, A51 => 0, A52 => 1, A53 => 2, A54 => 3);
        // Stage 6 is evaluated at t + h; written as `t_new` so that it is exactly `t_limit`.
        stage!(5, t_new, false, A61 => 0, A62 => 1, A63 => 2, A64 => 3, A65 => 4);
        let mut ynew = [0.0f64; 4];
        combine4::<false, _>(
            &mut ynew,
            &y,
            h,
            [
                (A71, &k[0][..]),
                (A73, &k[2][..]),
                (A74, &k[3][..]),
                (A75, &k[4][..]),
                (A76, &k[5][..]),
            ],
        );
        sys.rhs(t_new, &ynew, &mut k[6]);
        self.ctl.stats.rhs_evaluations += evals + 1;
        if !all_finite(&k[6]) {
            return f64::NAN;
        }
        // the estimate on two lanes, the norm's sum in the scalar order
        let acc = sum4::<false, 6>([
            (E1, &k[0][..]),
            (E3, &k[2][..]),
            (E4, &k[3][..]),
            (E5, &k[4][..]),
            (E6, &k[5][..]),
            (E7, &k[6][..]),
        ]);
        let mut e = [0.0; 4];
        store4(&mut e, acc.map(|a| f64x2::splat(h) * a));
        let err = err_norm(4, &self.ctl.tol, &y, &ynew, |i| e[i]);
        if err <= 1.0 {
            if let (Some(stages), Some(out)) = (self.k.get_mut(4..28), self.ynew.get_mut(..4)) {
                stages.copy_from_slice(k[1..].as_flattened());
                out.copy_from_slice(&ynew);
            }
        }
        err
    }

    /// [`Self::stages`] for any dimension `n`.
    fn stages_any<S: OdeSystem + ?Sized>(&mut self, sys: &mut S, h: f64, t_new: f64) -> f64 {
        let (t, n) = (self.ctl.t, self.n);
        // The buffers re-sliced to `n` so that the loops over `0..n` need no bounds checks.
        macro_rules! stage {
            ($dst:expr, $c:expr, $($a:expr => $j:expr),+) => {{
                {
                    let k = rows::<0>(&self.k, n);
                    let (y, ytmp) = (&self.y[..n], &mut self.ytmp[..n]);
                    for i in 0..n {
                        ytmp[i] = y[i] + h * (0.0 $(+ $a * k[$j][i])+);
                    }
                }
                if !self.eval(sys, t + $c * h, $dst, false) {
                    return f64::NAN;
                }
            }};
        }
        stage!(1, C2, A21 => 0);
        stage!(2, C3, A31 => 0, A32 => 1);
        stage!(3, C4, A41 => 0, A42 => 1, A43 => 2);
        stage!(4, C5, A51 => 0, A52 => 1, A53 => 2, A54 => 3);
        // Stage 6 is evaluated at t + h; written as `t_new` so that it is exactly `t_limit`.
        {
            let k = rows::<0>(&self.k, n);
            let terms = [(A61, 0), (A62, 1), (A63, 2), (A64, 3), (A65, 4)];
            combine5(&mut self.ytmp[..n], &self.y[..n], h, &k, terms);
        }
        if !self.eval(sys, t_new, 5, false) {
            return f64::NAN;
        }
        {
            let k = rows::<0>(&self.k, n);
            let terms = [(A71, 0), (A73, 2), (A74, 3), (A75, 4), (A76, 5)];
            combine5(&mut self.ynew[..n], &self.y[..n], h, &k, terms);
        }
        if !self.eval(sys, t_new, 6, true) {
            return f64::NAN;
        }
        let k = rows::<0>(&self.k, n);
        err_norm(n, &self.ctl.tol, &self.y, &self.ynew, |i| {
            h * (E1 * k[0][i]
                + E3 * k[2][i]
                + E4 * k[3][i]
                + E5 * k[4][i]
                + E6 * k[5][i]
                + E7 * k[6][i])
        })
    }
}

impl AdaptiveMethod for Dopri5 {
    fn control(&mut self) -> &mut StepControl {
        &mut self.ctl
    }

    /// `DOPRI5`'s PI controller: `h·SAFE/(err^EXPO1 / facold^β)`, the ratio within `[0.2, 10]`.
    fn accepted(&mut self, err: f64, h: f64) -> f64 {
        let fac11 = err.powf(EXPO1);
        let facold_pow = self.cached_facold_pow().unwrap_or_else(|| {
            self.facold_pow = self.facold.powf(BETA);
            self.facold_pow_of = self.facold;
            self.facold_pow
        });
        let fac = (fac11 / facold_pow / SAFE).clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
        self.accepted_unproposed(err);
        h / fac
    }

    /// [`Self::accepted`]'s `h / fac` with `err^EXPO1` bounded from below
    /// ([`pow_lower_bound`]) and `facold^β` from above (its cached value, else `1`, as
    /// `facold ≤ 1`): every operation is monotone, so the bound holds for the rounded values.
    #[inline]
    fn accepted_bound(&self, err: f64, h: f64) -> Option<f64> {
        let fac11 = pow_lower_bound(err, EXPO1);
        let facold_pow = self.cached_facold_pow().unwrap_or(1.0);
        let fac = (fac11 / facold_pow / SAFE).clamp(1.0 / FAC_MAX, 1.0 / FAC_MIN);
        Some(h / fac)
    }

    #[inline]
    fn accepted_unproposed(&mut self, err: f64) {
        self.facold = err.max(1e-4);
    }

    fn commit(&mut self, h: f64, h_next: f64) -> f64 {
        self.commit_step(h);
        h_next
    }

    /// The estimate is the 4th-order solution's local error, `O(h⁵)`.
    fn error_power(&self) -> Option<i32> {
        Some(5)
    }
}

impl<S: OdeSystem + ?Sized> AdaptiveStages<S> for Dopri5 {
    fn prepare(&mut self, sys: &mut S, _t_limit: f64) -> Result<(), StepError> {
        if !self.k1_valid {
            let t = self.ctl.t;
            let k1 = &mut self.k[..self.n];
            sys.rhs(t, &self.y, k1);
            self.ctl.stats.rhs_evaluations += 1;
            if !all_finite(k1) {
                return Err(StepError::NonFinite { t });
            }
            self.k1_valid = true;
        }
        Ok(())
    }

    fn initial_step(&mut self, sys: &mut S, h_max: f64) -> f64 {
        let n = self.n;
        let (k1, rest) = self.k.split_at_mut(n);
        let f1 = &mut rest[5 * n..6 * n];
        hinit(
            sys,
            self.ctl.t,
            &self.y,
            k1,
            &self.ctl.tol,
            h_max,
            5,
            &mut self.ytmp,
            f1,
            &mut self.ctl.stats,
        )
    }

    fn attempt(&mut self, sys: &mut S, h: f64, t_new: f64) -> Attempt {
        Attempt::Error(self.stages(sys, h, t_new))
    }

    fn rejected(&mut self, _sys: &mut S, err: f64, h: f64) -> Result<f64, StepError> {
        Ok(h / (1.0 / FAC_MIN).min(err.powf(EXPO1) / SAFE))
    }
}

/// `out = y + h·(a₁k_{j₁} + … + a₅k_{j₅})` for any dimension, the sum taken left to right from
/// its first term (as the five-term stages of Dormand–Prince are written), the rows `k` as
/// [`rows`] gives them.
#[inline(always)]
fn combine5(out: &mut [f64], y: &[f64], h: f64, k: &[&[f64]; 7], terms: [(f64, usize); 5]) {
    let rows = terms.map(|(_, j)| k[j]);
    for (i, (o, yi)) in out.iter_mut().zip(y).enumerate() {
        let mut acc = terms[0].0 * rows[0][i];
        for (&(a, _), row) in terms[1..].iter().zip(&rows[1..]) {
            acc += a * row[i];
        }
        *o = yi + h * acc;
    }
}

/// `out = y + h·Σ aⱼ kⱼ` for 4 states, two at a time on SIMD lanes (`wide::f64x2`), the sum
/// taken left to right from `0.0` when `ZERO` (as the scalar loops write it): each lane does the
/// scalar loop's operations in its order, so the results are the same bits. The state is stored
/// 16 bytes at a time, the width at which the two-link right-hand side loads it (scalar stores
/// followed by a wider load would stall the load until they retire).
#[inline(always)]
fn combine4<const ZERO: bool, const M: usize>(
    out: &mut [f64],
    y: &[f64],
    h: f64,
    terms: [(f64, &[f64]); M],
) {
    let acc = sum4::<ZERO, M>(terms);
    let hv = f64x2::splat(h);
    let y = pairs4(y);
    store4(out, [0, 1].map(|p| y[p] + hv * acc[p]));
}

/// `Σ aⱼ kⱼ` for 4 states on two SIMD lanes, left to right (from `0.0` when `ZERO`), as the
/// scalar loops take it.
#[inline(always)]
fn sum4<const ZERO: bool, const M: usize>(terms: [(f64, &[f64]); M]) -> [f64x2; 2] {
    let first = |p: usize| f64x2::splat(terms[0].0) * pairs4(terms[0].1)[p];
    let mut acc = if ZERO {
        [0, 1].map(|p| f64x2::splat(0.0) + first(p))
    } else {
        [0, 1].map(first)
    };
    for &(a, k) in &terms[1..] {
        let k = pairs4(k);
        for p in 0..2 {
            acc[p] += f64x2::splat(a) * k[p];
        }
    }
    acc
}

/// The 4 values of `v` (the first 4 if longer; NaN if shorter, which the callers' slices of
/// 4 values never are) as two SIMD pairs.
#[inline(always)]
fn pairs4(v: &[f64]) -> [f64x2; 2] {
    match v {
        [a, b, c, d, ..] => [f64x2::new([*a, *b]), f64x2::new([*c, *d])],
        _ => [f64x2::splat(f64::NAN); 2],
    }
}

/// Stores two SIMD pairs into the first 4 values of `out` (nothing if it is shorter).
#[inline(always)]
fn store4(out: &mut [f64], v: [f64x2; 2]) {
    if let [a, b, c, d, ..] = out {
        [*a, *b] = v[0].to_array();
        [*c, *d] = v[1].to_array();
    }
}

/// The seven stage rows of `k` (`m` values each: `N`, or `n` when `N = 0`). For `N > 0` one
/// bounds check covers all rows, and their length is known at compile time.
#[inline(always)]
fn rows<const N: usize>(k: &[f64], n: usize) -> [&[f64]; 7] {
    let m = if N == 0 { n } else { N };
    let k = &k[..7 * m];
    let r = |j: usize| &k[j * m..(j + 1) * m];
    [r(0), r(1), r(2), r(3), r(4), r(5), r(6)]
}

impl Dopri5 {
    /// Makes the attempt of size `h` the last step: its stages and its start kept for the dense
    /// output, `y` and `k7` handed over (`k7 = F(t_new, y_new)` is the next step's `k1`).
    fn commit_step(&mut self, h: f64) {
        let n = self.n;
        std::mem::swap(&mut self.k, &mut self.k_done);
        let (k1, k7) = (&mut self.k[..n], &self.k_done[6 * n..7 * n]);
        k1.copy_from_slice(k7);
        std::mem::swap(&mut self.y_prev, &mut self.y);
        std::mem::swap(&mut self.y, &mut self.ynew);
        self.h_done = h;
        self.dense.get_mut().fresh = false;
    }

    /// The last step's dense-output coefficients (DOPRI5's CONTD5 coefficients) into `rcont`,
    /// for dimension `N` known at compile time as in [`Self::stages_n`].
    #[inline(always)]
    fn dense_coefficients<const N: usize>(&self, rcont: &mut [Vec<f64>; 5]) {
        let n = if N == 0 { self.n } else { N };
        let h = self.h_done;
        let k = rows::<N>(&self.k_done, n);
        if N == 4 {
            // the scalar loop below on two lanes, value for value
            let hv = f64x2::splat(h);
            let (y0, y1) = (pairs4(&self.y_prev), pairs4(&self.y));
            let (k1, k7) = (pairs4(k[0]), pairs4(k[6]));
            let ydiff = [0, 1].map(|p| y1[p] - y0[p]);
            let bspl = [0, 1].map(|p| hv * k1[p] - ydiff[p]);
            let d = sum4::<false, 6>([
                (D1, k[0]),
                (D3, k[2]),
                (D4, k[3]),
                (D5, k[4]),
                (D6, k[5]),
                (D7, k[6]),
            ]);
            let [r1, r2, r3, r4, r5] = rcont;
            store4(r1, y0);
            store4(r2, ydiff);
            store4(r3, bspl);
            store4(r4, [0, 1].map(|p| ydiff[p] - hv * k7[p] - bspl[p]));
            store4(r5, d.map(|a| hv * a));
            return;
        }
        let (y, ynew) = (&self.y_prev[..n], &self.y[..n]);
        let [r1, r2, r3, r4, r5] = rcont;
        let (r1, r2, r3, r4, r5) = (
            &mut r1[..n],
            &mut r2[..n],
            &mut r3[..n],
            &mut r4[..n],
            &mut r5[..n],
        );
        for i in 0..n {
            let y0 = y[i];
            let ydiff = ynew[i] - y0;
            let bspl = h * k[0][i] - ydiff;
            r1[i] = y0;
            r2[i] = ydiff;
            r3[i] = bspl;
            r4[i] = ydiff - h * k[6][i] - bspl;
            r5[i] = h
                * (D1 * k[0][i]
                    + D3 * k[2][i]
                    + D4 * k[3][i]
                    + D5 * k[4][i]
                    + D6 * k[5][i]
                    + D7 * k[6][i]);
        }
    }

    /// [`Stepper::interpolate`] for dimension `N` known at compile time as in [`Self::stages_n`].
    #[inline(always)]
    fn interpolate_n<const N: usize>(&self, s: f64, out: &mut [f64]) {
        let n = if N == 0 { self.n } else { N };
        let s1 = 1.0 - s;
        let mut dense = self.dense.borrow_mut();
        let Dense { fresh, rcont } = &mut *dense;
        if !*fresh {
            self.dense_coefficients::<N>(rcont);
            *fresh = true;
        }
        let [r1, r2, r3, r4, r5] = &*rcont;
        let (r1, r2, r3, r4, r5, out) = (
            &r1[..n],
            &r2[..n],
            &r3[..n],
            &r4[..n],
            &r5[..n],
            &mut out[..n],
        );
        for i in 0..n {
            out[i] = r1[i] + s * (r2[i] + s1 * (r3[i] + s * (r4[i] + s1 * r5[i])));
        }
    }
}

impl Stepper for Dopri5 {
    fn reset(&mut self, sys: &mut dyn OdeSystem, t0: f64, y0: &[f64]) {
        assert_eq!(y0.len(), self.n, "Dopri5::reset: y0 has the wrong length");
        assert_eq!(
            sys.dim(),
            self.n,
            "Dopri5::reset: system has the wrong dimension"
        );
        self.ctl.reset(t0);
        self.y.copy_from_slice(y0);
        self.k1_valid = false;
        self.facold = 1e-4;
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
        match self.n {
            4 => self.interpolate_n::<4>(s, out),
            _ => self.interpolate_n::<0>(s, out),
        }
    }

    fn stats(&self) -> SolverStats {
        self.ctl.stats
    }
}

#[cfg(test)]
mod tests {
    use super::super::common::AdaptiveMethod;
    use super::*;

    /// The cheap bound of the PI controller's proposal is at least the proposal (what lets the
    /// step loop skip it bit for bit) and not far above it, with and without `facold^β` cached,
    /// over errors from 1 down to below the smallest normal number.
    #[test]
    fn proposal_bound_is_above_the_proposal() {
        let tol = Tolerances {
            rtol: 1e-8,
            atol: 1e-10,
        };
        let base = Dopri5::new(4, tol).unwrap();
        let mut errs = vec![1.0, 0.0, 1e-310];
        let mut x = 0.5f64;
        for _ in 0..4000 {
            // a spread of errors over 300 decades
            x = (x * 3.7 + 0.123).fract();
            errs.push(10f64.powf(-300.0 * x * x));
        }
        for facold in [1e-4, 0.3, 1.0] {
            for cached in [false, true] {
                for &err in &errs {
                    let mut m = base.clone();
                    m.facold = facold;
                    if cached {
                        m.facold_pow = facold.powf(BETA);
                        m.facold_pow_of = facold;
                    }
                    let h = 0.01;
                    let bound = m.accepted_bound(err, h).unwrap();
                    let exact = m.clone().accepted(err, h);
                    assert!(bound >= exact, "err = {err:e}: {bound:e} < {exact:e}");
                    let slack = if cached { 1.1 } else { 1.1 / facold.powf(BETA) };
                    assert!(
                        bound <= slack * exact,
                        "err = {err:e}: {bound:e} ≫ {exact:e}"
                    );
                    // the state the skipped proposal leaves is the exact one's
                    let (mut a, mut b) = (m.clone(), m.clone());
                    a.accepted(err, h);
                    b.accepted_unproposed(err);
                    assert_eq!(a.facold.to_bits(), b.facold.to_bits());
                }
            }
        }
    }
}
