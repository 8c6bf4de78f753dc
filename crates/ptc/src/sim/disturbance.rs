//! Disturbances `d(t)` (eq. 2): bounded on every finite interval (Assumption on `d`), unknown to the
//! controller.
//!
//! Every random disturbance is generated from a seed (ChaCha8), so a run is reproducible. Piecewise
//! definitions report their breakpoints through [`Disturbance::next_kink`] so the simulator never
//! takes a step across one.

use crate::error::{check_all_finite, check_positive, Error, Result};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// A disturbance torque `d(t)`.
pub trait Disturbance: Send + Sync {
    /// Number of joints.
    fn dof(&self) -> usize;
    /// Writes `d(t)` into `out`. Does not allocate.
    fn eval(&self, t: f64, out: &mut [f64]);
    /// The first breakpoint (kink) strictly after `t`, if any.
    fn next_kink(&self, t: f64) -> Option<f64> {
        let _ = t;
        None
    }
    /// Writes the derivative `ḋ` on the right of `t` into `out` and returns `true`, or returns
    /// `false` if the disturbance does not provide it (the default). At a kink it is the slope of
    /// the piece that starts there; a kink within round-off after `t` (1e-12 relative, the
    /// simulator's tolerance for stops) counts as passed.
    fn rate(&self, t: f64, out: &mut [f64]) -> bool {
        let _ = (t, out);
        false
    }
    /// The sample times `t` and the row-major values (`n` per time) of a disturbance that is
    /// their linear interpolation (and the first or the last row outside them), so that a
    /// simulator may integrate its effect exactly across several kinks; `None` (the default)
    /// for any other.
    fn table(&self) -> Option<(&[f64], &[f64])> {
        None
    }
}

/// No disturbance, `d = 0`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoDisturbance {
    /// Number of joints.
    pub n: usize,
}

impl Disturbance for NoDisturbance {
    fn dof(&self) -> usize {
        self.n
    }
    fn eval(&self, _t: f64, out: &mut [f64]) {
        out.fill(0.0);
    }
    fn rate(&self, _t: f64, out: &mut [f64]) -> bool {
        out.fill(0.0);
        true
    }
}

/// A constant disturbance `d(t) = d0`.
#[derive(Debug, Clone, PartialEq)]
pub struct Constant {
    d0: Vec<f64>,
}

impl Constant {
    /// `d(t) = d0` (finite entries).
    pub fn new(d0: Vec<f64>) -> Result<Self> {
        check_all_finite("disturbance.value", &d0)?;
        Ok(Self { d0 })
    }
}

impl Disturbance for Constant {
    fn dof(&self) -> usize {
        self.d0.len()
    }
    fn eval(&self, _t: f64, out: &mut [f64]) {
        out.copy_from_slice(&self.d0);
    }
    fn rate(&self, _t: f64, out: &mut [f64]) -> bool {
        out.fill(0.0);
        true
    }
}

/// A sinusoidal disturbance per joint, `d_i(t) = A_i sin(ω_i t + φ_i)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Sinusoid {
    amplitude: Vec<f64>,
    omega: Vec<f64>,
    phase: Vec<f64>,
}

impl Sinusoid {
    /// Amplitudes (N·m), angular frequencies (rad/s) and phases (rad), one per joint, all finite.
    pub fn new(amplitude: Vec<f64>, omega: Vec<f64>, phase: Vec<f64>) -> Result<Self> {
        let n = amplitude.len();
        if omega.len() != n {
            return Err(Error::dim("disturbance.omega", n, omega.len()));
        }
        if phase.len() != n {
            return Err(Error::dim("disturbance.phase", n, phase.len()));
        }
        check_all_finite("disturbance.amplitude", &amplitude)?;
        check_all_finite("disturbance.omega", &omega)?;
        check_all_finite("disturbance.phase", &phase)?;
        Ok(Self {
            amplitude,
            omega,
            phase,
        })
    }
}

impl Disturbance for Sinusoid {
    fn dof(&self) -> usize {
        self.amplitude.len()
    }
    fn eval(&self, t: f64, out: &mut [f64]) {
        // in bounds: `out` has `dof()` entries (the trait's contract), as many as each of the
        // three vectors (checked in `new`)
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.amplitude[i] * (self.omega[i] * t + self.phase[i]).sin();
        }
    }
    fn rate(&self, t: f64, out: &mut [f64]) -> bool {
        // in bounds: as in `eval`
        for (i, o) in out.iter_mut().enumerate() {
            *o = self.amplitude[i] * self.omega[i] * (self.omega[i] * t + self.phase[i]).cos();
        }
        true
    }
}

/// A piecewise-linear disturbance through samples `(t_k, d_k)` (`t_k` strictly increasing), held
/// constant before the first and after the last sample. The sample instants are kinks.
///
/// This is the representation of all the tabulated disturbances: the paper's integrated noise, the
/// Wiener process and a recorded disturbance read from CSV.
#[derive(Debug, Clone, PartialEq)]
pub struct PiecewiseLinear {
    n: usize,
    t: Vec<f64>,
    /// Row-major, `n` values per sample.
    d: Vec<f64>,
    /// `(t_0, 1/h)` for uniform spacing `h`, if the samples are uniform (fast lookup).
    uniform: Option<(f64, f64)>,
    /// The segment found last ([`Self::segment`]).
    hint: SegmentHint,
}

/// The segment a table lookup found last: an integrator evaluates the disturbance many times
/// within one segment (its steps end at the kinks), so the next lookup checks it first. A cache,
/// not part of the value: clones start from it, and it takes no part in comparisons. Atomic
/// (with relaxed loads and stores, plain moves) so that a table can be shared between threads;
/// any value it holds is checked before it is used, so the lookups do not depend on it.
#[derive(Debug, Default)]
struct SegmentHint(core::sync::atomic::AtomicUsize);

impl SegmentHint {
    #[inline]
    fn get(&self) -> usize {
        self.0.load(core::sync::atomic::Ordering::Relaxed)
    }
    #[inline]
    fn set(&self, k: usize) {
        self.0.store(k, core::sync::atomic::Ordering::Relaxed);
    }
}

impl Clone for SegmentHint {
    fn clone(&self) -> Self {
        Self(core::sync::atomic::AtomicUsize::new(self.get()))
    }
}

impl PartialEq for SegmentHint {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

impl PiecewiseLinear {
    /// From sample times and row-major values (`n` per sample). Times must be finite and strictly
    /// increasing, values finite, at least one sample.
    pub fn new(n: usize, t: Vec<f64>, d: Vec<f64>) -> Result<Self> {
        if t.is_empty() {
            return Err(Error::Data("disturbance table: no samples".into()));
        }
        let values = n.saturating_mul(t.len());
        if d.len() != values {
            return Err(Error::dim("disturbance table values", values, d.len()));
        }
        check_all_finite("disturbance table t", &t)?;
        check_all_finite("disturbance table d", &d)?;
        // in bounds: `1 <= k < t.len()`
        for k in 1..t.len() {
            if t[k] <= t[k - 1] {
                return Err(Error::Data(format!(
                    "disturbance table: times must increase strictly, but row {} has t = {} after t = {}",
                    k + 1,
                    t[k],
                    t[k - 1]
                )));
            }
        }
        // in bounds: `t` has at least 2 entries in this branch
        let uniform = if t.len() >= 2 {
            let h = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
            // `k` counted in floating point (exact below 2^53): the value of `k as f64` without
            // the conversion's instructions for each sample
            let (t0, tol) = (t[0], 1e-9 * h);
            let mut kf = 0.0f64;
            let ok = t.iter().all(|&tk| {
                let off = (tk - (t0 + kf * h)).abs();
                kf += 1.0;
                off <= tol
            });
            ok.then_some((t[0], 1.0 / h))
        } else {
            None
        };
        Ok(Self {
            n,
            t,
            d,
            uniform,
            hint: SegmentHint::default(),
        })
    }

    /// Parses CSV text `t,d1,...,dn` (an optional first line without numbers is a header and
    /// skipped; `#` starts a comment line). Errors name the line and the column.
    pub fn from_csv(text: &str, n: usize) -> Result<Self> {
        let mut t = Vec::new();
        let mut d = Vec::new();
        let mut first = true;
        for (lineno, line) in text.lines().enumerate() {
            let line = line.trim();
            if line.is_empty() || line.starts_with('#') {
                continue;
            }
            let fields: Vec<&str> = line.split(',').map(|s| s.trim()).collect();
            let parsed: std::result::Result<Vec<f64>, _> =
                fields.iter().map(|f| f.parse::<f64>()).collect();
            let header = first && fields.iter().all(|f| f.parse::<f64>().is_err());
            first = false;
            match parsed {
                // Only a first line without any number is a header; a first line with numbers
                // and a malformed field is an error like any other.
                Err(_) if header => continue,
                Err(_) => {
                    // in bounds: `split` gives at least one field, and `col` is a position in
                    // them (some field failed to parse, so `position` finds one)
                    let col = fields
                        .iter()
                        .position(|f| f.parse::<f64>().is_err())
                        .unwrap_or(0);
                    return Err(Error::Data(format!(
                        "line {}, column {}: `{}` is not a number",
                        lineno + 1,
                        col + 1,
                        fields[col]
                    )));
                }
                Ok(v) => {
                    if v.len() != n + 1 {
                        return Err(Error::Data(format!(
                            "line {}: expected {} columns (t,d1..d{n}), found {}",
                            lineno + 1,
                            n + 1,
                            v.len()
                        )));
                    }
                    // in bounds: `v` has n + 1 ≥ 1 entries, checked just above
                    t.push(v[0]);
                    d.extend_from_slice(&v[1..]);
                }
            }
        }
        Self::new(n, t, d)
    }

    /// Sample times.
    #[must_use]
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    /// Sample values, row-major.
    #[must_use]
    pub fn values(&self) -> &[f64] {
        &self.d
    }

    /// The value at `t` on segment `k` (`ta = t_k`, `tb = t_{k+1}`, `k + 1` a row of the table).
    #[inline(always)]
    fn interpolate(&self, k: usize, ta: f64, tb: f64, t: f64, out: &mut [f64]) {
        let n = self.n;
        let w = (t - ta) / (tb - ta);
        let ab = &self.d[k * n..(k + 2) * n];
        if let (2, [a0, a1, b0, b1], [o0, o1]) = (n, ab, &mut *out) {
            *o0 = a0 + w * (b0 - a0);
            *o1 = a1 + w * (b1 - a1);
            return;
        }
        let (a, b) = ab.split_at(n);
        // in bounds: `a` and `b` have `n` entries, and so has `out` (the trait's contract)
        for i in 0..n {
            out[i] = a[i] + w * (b[i] - a[i]);
        }
    }

    /// Index `k` with `t_k ≤ t < t_{k+1}` (clamped to the table).
    #[inline(always)]
    fn segment(&self, t: f64) -> usize {
        // no underflow: `new` refuses an empty table. `k <= last` throughout, and `k + 1` is
        // read only when `k < last`.
        let last = self.t.len() - 1;
        let hint = self.hint.get();
        if hint < last && self.t[hint] <= t {
            if t < self.t[hint + 1] {
                return hint;
            }
            // the next segment, where a step that ended on a kink goes on
            if hint + 1 < last && t < self.t[hint + 2] {
                self.hint.set(hint + 1);
                return hint + 1;
            }
        }
        let k = self.find_segment(t);
        self.hint.set(k);
        k
    }

    /// [`Self::segment`] without the hint.
    #[inline(never)]
    fn find_segment(&self, t: f64) -> usize {
        let last = self.t.len() - 1;
        if let Some((t0, inv_h)) = self.uniform {
            // `as usize` truncates (= floor for x ≥ 0) and saturates; no libm call. The guards
            // below make `k` exact whatever the rounding of the estimate.
            let x = (t - t0) * inv_h;
            let mut k = if x > 0.0 { (x as usize).min(last) } else { 0 };
            // guard against round-off at the boundaries
            while k > 0 && self.t[k] > t {
                k -= 1;
            }
            while k < last && self.t[k + 1] <= t {
                k += 1;
            }
            k
        } else {
            self.t.partition_point(|&tk| tk <= t).saturating_sub(1)
        }
    }
}

impl Disturbance for PiecewiseLinear {
    fn dof(&self) -> usize {
        self.n
    }
    // inlined into the closed loop's right-hand side, which calls it once per evaluation
    #[inline(always)]
    fn eval(&self, t: f64, out: &mut [f64]) {
        // The common case first: `t` in the segment found last (`t_k ≤ t < t_{k+1}`), and not at
        // the table's first time, where the value is the first row's rather than an
        // interpolation. What follows gives the same there: neither end applies, and `segment`
        // returns `k`.
        let hint = self.hint.get();
        if let (Some(&ta), Some(&tb)) = (self.t.get(hint), self.t.get(hint.wrapping_add(1))) {
            if ta <= t && t < tb && (hint > 0 || t > ta) {
                self.interpolate(hint, ta, tb, t, out);
                return;
            }
        }
        let n = self.n;
        // Indices: `new` refuses an empty table and makes `d` hold `n` values per time, so
        // `last = t.len() − 1` and the rows `0` and `last` exist. Past the two ends below (a
        // single time always is, a NaN `t` included), `t[0] < t < t[last]` or `t` is NaN, and
        // `segment` gives `k < last`, so rows `k` and `k + 1` exist: `(k + 2) n <= d.len()`.
        let last = self.t.len() - 1;
        if last == 0 || t <= self.t[0] {
            out.copy_from_slice(&self.d[..n]);
            return;
        }
        if t >= self.t[last] {
            out.copy_from_slice(&self.d[last * n..]);
            return;
        }
        let k = self.segment(t);
        self.interpolate(k, self.t[k], self.t[k + 1], t, out);
    }
    fn next_kink(&self, t: f64) -> Option<f64> {
        // in bounds: `new` refuses an empty table; `segment` gives `k < last` for
        // `t[0] <= t < t[last]` (a NaN `t` on a single time finds no next one)
        let last = self.t.len() - 1;
        if t >= self.t[last] {
            return None;
        }
        if t < self.t[0] {
            return Some(self.t[0]);
        }
        self.t.get(self.segment(t) + 1).copied()
    }
    fn rate(&self, t: f64, out: &mut [f64]) -> bool {
        let n = self.n;
        // in bounds: as in `eval` (a single time gives 0 here, a NaN `t` included)
        let last = self.t.len() - 1;
        let t = t + super::stop_tolerance(t);
        if last == 0 || t < self.t[0] || t >= self.t[last] {
            out.fill(0.0);
            return true;
        }
        let k = self.segment(t);
        let h = self.t[k + 1] - self.t[k];
        let (a, b) = (
            &self.d[k * n..(k + 1) * n],
            &self.d[(k + 1) * n..(k + 2) * n],
        );
        for ((o, a), b) in out.iter_mut().zip(a).zip(b) {
            *o = (b - a) / h;
        }
        true
    }
    fn table(&self) -> Option<(&[f64], &[f64])> {
        Some((&self.t, &self.d))
    }
}

/// How a random disturbance is built from white noise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NoiseModel {
    /// The paper's sampled construction: `d'` is drawn from `N(0, σ²)` and held for one sample
    /// period `h`; `d = ∫ d'` is then piecewise linear with `d(t_{k+1}) = d(t_k) + h d'_k`.
    SampledIntegrated,
    /// A true Wiener process with intensity `σ`: increments `d(t_{k+1}) − d(t_k) ~ N(0, σ² h)`,
    /// linear between the samples.
    Wiener,
}

/// The largest number of values (`(n + 1)` per sample) a sampled random disturbance may hold:
/// 2·10⁷ values, 160 MB.
pub const MAX_TABLE_VALUES: f64 = 2e7;

/// Random disturbance `d(t) = ∫₀ᵗ d'(s) ds` with zero-mean normal `d'` of standard deviation `σ`
/// (N·m), independent per joint, on `[t0, t_end]` with sample period `h` (Section IV-B). Before `t0`
/// it is `0`; after `t_end` it is held.
pub fn integrated_noise(
    model: NoiseModel,
    n: usize,
    sigma: f64,
    sample_period: f64,
    t0: f64,
    t_end: f64,
    seed: u64,
) -> Result<PiecewiseLinear> {
    if !(sigma.is_finite() && sigma >= 0.0) {
        return Err(Error::param(
            "disturbance.sigma",
            sigma,
            "a finite number >= 0",
        ));
    }
    check_positive("disturbance.sample_period", sample_period)?;
    if t_end.partial_cmp(&t0) != Some(std::cmp::Ordering::Greater) {
        return Err(Error::param("t_end", t_end, format!("> t0 = {t0}")));
    }
    // Memory: (steps + 1)·(n + 1) values, at most MAX_TABLE_VALUES (160 MB).
    let steps_f = ((t_end - t0) / sample_period).ceil();
    let per_sample = (n + 1) as f64;
    let values = (steps_f + 1.0) * per_sample;
    if values.is_nan() || values > MAX_TABLE_VALUES {
        return Err(Error::param(
            "disturbance.sample_period",
            sample_period,
            format!(
                "at least {:e} s: (t_end − t0)/sample_period samples of {} values each must stay \
                 within {MAX_TABLE_VALUES:e} values",
                (t_end - t0) * per_sample / MAX_TABLE_VALUES,
                n + 1
            ),
        ));
    }
    let steps = steps_f as usize;
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut t = Vec::with_capacity(steps + 1);
    let mut d = Vec::with_capacity(n * (steps + 1));
    let scale = match model {
        NoiseModel::SampledIntegrated => sigma * sample_period,
        NoiseModel::Wiener => sigma * sample_period.sqrt(),
    };
    let mut cur = vec![0.0; n];
    t.push(t0);
    d.extend_from_slice(&cur);
    // `k` counted in floating point, as in `PiecewiseLinear::new`
    let mut kf = 0.0f64;
    for _ in 1..=steps {
        for c in cur.iter_mut() {
            let z: f64 = StandardNormal.sample(&mut rng);
            *c += scale * z;
        }
        kf += 1.0;
        t.push(t0 + kf * sample_period);
        d.extend_from_slice(&cur);
    }
    PiecewiseLinear::new(n, t, d)
}

impl<T: Disturbance + ?Sized> Disturbance for Box<T> {
    fn dof(&self) -> usize {
        (**self).dof()
    }
    fn eval(&self, t: f64, out: &mut [f64]) {
        (**self).eval(t, out)
    }
    fn next_kink(&self, t: f64) -> Option<f64> {
        (**self).next_kink(t)
    }
    fn rate(&self, t: f64, out: &mut [f64]) -> bool {
        (**self).rate(t, out)
    }
    fn table(&self) -> Option<(&[f64], &[f64])> {
        (**self).table()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lookup with the last segment as a hint finds what a search from scratch finds, in the
    /// order an integrator asks (stages within a step, the step's end on the next kink), in
    /// random order, outside the table and at the sample instants themselves, on a uniform and
    /// a non-uniform table.
    #[test]
    fn hinted_segment_equals_the_search() {
        let uniform: Vec<f64> = (0..200).map(|k| 0.01 * f64::from(k)).collect();
        let mut x = 0.3f64;
        let mut next = || {
            x = (x * 5.77 + 0.311).fract();
            x
        };
        let mut uneven = vec![0.0];
        for _ in 1..200 {
            let last = *uneven.last().unwrap();
            uneven.push(last + 0.001 + 0.02 * next());
        }
        for times in [uniform, uneven] {
            let n = times.len();
            let values = times.iter().map(|t| (37.0 * t).sin()).collect();
            let table = PiecewiseLinear::new(1, times.clone(), values).unwrap();
            let span = times[n - 1] - times[0];
            let mut queries = Vec::new();
            for w in times.windows(2) {
                for c in [0.0, 0.2, 0.3, 0.8, 8.0 / 9.0, 1.0] {
                    queries.push(w[0] + c * (w[1] - w[0]));
                }
            }
            for _ in 0..2000 {
                queries.push(times[0] - 0.1 * span + 1.2 * span * next());
            }
            queries.extend([f64::NAN, -1.0, times[n - 1], times[n - 1] + 1.0]);
            for &t in &queries {
                let expect = table.find_segment(t);
                assert_eq!(table.segment(t), expect, "t = {t}");
                let by_search = times.partition_point(|&tk| tk <= t).saturating_sub(1);
                if !t.is_nan() {
                    assert_eq!(expect, by_search.min(n - 1), "t = {t}");
                }
            }
            // a clone (its hint included) equals the table, and gives the same values
            let copy = table.clone();
            assert_eq!(copy, table);
            let (mut a, mut b) = ([0.0], [0.0]);
            for &t in &queries {
                table.eval(t, &mut a);
                copy.eval(t, &mut b);
                assert_eq!(a[0].to_bits(), b[0].to_bits());
                assert_eq!(table.next_kink(t), copy.next_kink(t));
            }
        }
    }

    /// The value from the last lookup's segment is the value from a search: bit for bit, in
    /// the order an integrator asks and in random order, on two joints. At the table's first
    /// time it is the first row itself, a `−0` included (where an interpolation would give
    /// `+0`), whichever segment the previous lookup found.
    #[test]
    fn values_from_the_hint_equal_the_values_from_a_search() {
        let times: Vec<f64> = (0..50).map(|k| 0.5 + 0.01 * f64::from(k)).collect();
        let mut values = Vec::new();
        for (k, t) in times.iter().enumerate() {
            values.extend([
                if k == 0 { -0.0 } else { (13.0 * t).sin() },
                (7.0 * t).cos(),
            ]);
        }
        let table = PiecewiseLinear::new(2, times.clone(), values.clone()).unwrap();
        // the value of the segment containing `t` as the interpolation formula gives it
        let reference = |t: f64| -> [f64; 2] {
            let last = times.len() - 1;
            if t <= times[0] {
                return [values[0], values[1]];
            }
            if t >= times[last] {
                return [values[2 * last], values[2 * last + 1]];
            }
            let k = times.partition_point(|&tk| tk <= t) - 1;
            let w = (t - times[k]) / (times[k + 1] - times[k]);
            let (a, b) = (&values[2 * k..2 * k + 2], &values[2 * k + 2..2 * k + 4]);
            [a[0] + w * (b[0] - a[0]), a[1] + w * (b[1] - a[1])]
        };
        let mut x = 0.7f64;
        let mut queries = Vec::new();
        for w in times.windows(2) {
            for c in [0.0, 0.2, 0.5, 1.0] {
                queries.push(w[0] + c * (w[1] - w[0]));
            }
        }
        for _ in 0..500 {
            x = (x * 5.77 + 0.311).fract();
            queries.push(0.4 + 0.7 * x);
        }
        // the first time after a lookup in the first segment, and after others
        queries.extend([0.505, times[0], 0.83, times[0], times[0] + 1e-12, times[0]]);
        let mut out = [0.0; 2];
        for &t in &queries {
            table.eval(t, &mut out);
            let want = reference(t);
            assert_eq!(out.map(f64::to_bits), want.map(f64::to_bits), "t = {t}");
        }
        table.eval(0.505, &mut out);
        table.eval(times[0], &mut out);
        assert!(
            out[0] == 0.0 && out[0].is_sign_negative(),
            "the first row's −0"
        );
    }
}
