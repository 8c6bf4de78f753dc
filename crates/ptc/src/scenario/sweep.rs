//! Parameter sweeps: a scenario's `[sweep]` section, expanded into points, each a scenario with
//! some of its numeric fields set.
//!
//! ```toml
//! [sweep]
//! combine = "grid"          # or "zip": the i-th values of every parameter together
//! seeds = "common"          # or "independent"
//!
//! [[sweep.parameter]]
//! path = "ptc.tau"
//! values = [10.0, 20.0, 30.0]
//!
//! [[sweep.parameter]]
//! path = "ptc.switching.epsilon"
//! range = { start = 0.25, stop = 2.0, num = 4, scale = "log" }
//!
//! [[sweep.parameter]]
//! path = "disturbance.sigma"
//! random = { distribution = "log-uniform", low = 0.01, high = 1.0, samples = 5, seed = 7 }
//! ```
//!
//! A parameter's `path` is any numeric field of the scenario as it is written in the file
//! (`ptc.tau`, `itc.p`, `itc.p[1]`, `plant.m2`, `initial.q`, `initial.q[1]`,
//! `ptc.mapping.terms[0].a`, `monte_carlo.runs`, ...): a number, or a whole list of numbers
//! (`values = [[0.0, 0.0], [0.2, 0.0]]`). Its values are a list, a range (`num` values from
//! `start` to `stop`, both included, `linear` or `log`), or `samples` random draws (`uniform` and
//! `log-uniform` in `[low, high]`, `normal` with `mean` and `std`) from a seeded generator
//! (`seed`, by default derived from `monte_carlo.seed` and the parameter's position).
//!
//! `grid` crosses every parameter (the first varies slowest, like nested loops); `zip` takes
//! the `i`-th value of every parameter together (all of one length). Each point runs the
//! scenario's study (`monte_carlo.runs` disturbed runs per controller). With `seeds = "common"`
//! (the default) every point uses the scenario's `monte_carlo.seed`, so disturbed run `i` sees
//! the same disturbance at every point (common random numbers: the points differ by their
//! parameters, not by their noise); `independent` gives point `p` the seed
//! `run_seed(monte_carlo.seed, 2⁴⁰ + p)`. Either way a run's seed depends only on the point,
//! the run index and the base seed.
//!
//! A point's value is set by editing the scenario's value tree at the path and reading it back,
//! so every field check of the schema and of [`Scenario::build`] applies; errors name
//! `sweep.<path>` (bad path or value) or the point and the field that its values broke.

use super::schema::Scenario;
use crate::error::{Error, Result};
use crate::sim::run_seed;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// The most points a sweep may have.
pub const MAX_SWEEP_POINTS: usize = 1_000_000;

/// The offset of the point index in the seed of an `independent` point.
const POINT_SEED_OFFSET: u64 = 1 << 40;
/// The offset of the parameter index in the default seed of a `random` parameter.
const PARAMETER_SEED_OFFSET: u64 = 1 << 41;

/// A scenario's `[sweep]` section.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// How the parameters' values are combined into points.
    #[serde(default)]
    pub combine: Combine,
    /// The Monte Carlo seed of each point.
    #[serde(default)]
    pub seeds: SeedMode,
    /// The swept parameters (`[[sweep.parameter]]`), in the order of the table's columns.
    #[serde(rename = "parameter")]
    pub parameters: Vec<SweepParameter>,
}

/// How a sweep combines its parameters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Combine {
    /// Every combination (the first parameter varies slowest).
    #[default]
    Grid,
    /// The `i`-th value of every parameter together.
    Zip,
}

/// The Monte Carlo seed of the points of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SeedMode {
    /// Every point uses `monte_carlo.seed` (common random numbers).
    #[default]
    Common,
    /// Point `p` uses `run_seed(monte_carlo.seed, 2⁴⁰ + p)`.
    Independent,
}

/// One swept parameter: a path and exactly one of `values`, `range`, `random`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepParameter {
    /// The field, e.g. `ptc.tau` or `initial.q[1]`.
    pub path: String,
    /// Explicit values.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub values: Option<Vec<SweepValue>>,
    /// A range.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub range: Option<RangeSpec>,
    /// Random samples.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub random: Option<RandomSpec>,
}

/// A value of a swept parameter: a number, or a whole list of numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SweepValue {
    /// A number.
    Number(f64),
    /// A list of numbers (a whole array field, such as `initial.q`).
    List(Vec<f64>),
}

impl SweepValue {
    /// The numbers of the value (one for a number).
    #[must_use]
    pub fn numbers(&self) -> &[f64] {
        match self {
            SweepValue::Number(x) => std::slice::from_ref(x),
            SweepValue::List(v) => v,
        }
    }
}

impl std::fmt::Display for SweepValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SweepValue::Number(x) => write!(f, "{x}"),
            SweepValue::List(v) => write!(f, "{v:?}"),
        }
    }
}

/// `num` values from `start` to `stop`, both included.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeSpec {
    /// First value.
    pub start: f64,
    /// Last value.
    pub stop: f64,
    /// Number of values, `≥ 1` (`1`: `start` only).
    pub num: usize,
    /// Spacing.
    #[serde(default)]
    pub scale: Scale,
}

/// The spacing of a range.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scale {
    /// Equal differences.
    #[default]
    Linear,
    /// Equal ratios (`start`, `stop` of one sign, not 0).
    Log,
}

/// Random samples of a parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomSpec {
    /// The distribution.
    pub distribution: Distribution,
    /// Lower bound (`uniform`, `log-uniform`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub low: Option<f64>,
    /// Upper bound (`uniform`, `log-uniform`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub high: Option<f64>,
    /// Mean (`normal`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mean: Option<f64>,
    /// Standard deviation (`normal`), `≥ 0`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub std: Option<f64>,
    /// Number of samples, `≥ 1`.
    pub samples: usize,
    /// Seed of the samples; default `run_seed(monte_carlo.seed, 2⁴¹ + parameter index)`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
}

/// Distributions of random sweep samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Distribution {
    /// Uniform in `[low, high]`.
    Uniform,
    /// Normal with `mean`, `std`.
    Normal,
    /// `exp` of a uniform in `[ln low, ln high]`, `0 < low < high`.
    LogUniform,
}

/// One point of a sweep: its values (one per parameter) and the scenario with them set.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPoint {
    /// Index of the point (grid order or zip order).
    pub index: usize,
    /// The value of each parameter, in the order of [`SweepSpec::parameters`].
    pub values: Vec<SweepValue>,
    /// The scenario at this point (without `[sweep]`, its seed set by [`SeedMode`]).
    pub scenario: Scenario,
}

impl SweepPoint {
    /// `ptc.tau = 10, ptc.switching.epsilon = 0.5` (the point's values).
    #[must_use]
    pub fn describe(&self, spec: Option<&SweepSpec>) -> String {
        let Some(spec) = spec else {
            return String::new();
        };
        spec.parameters
            .iter()
            .zip(&self.values)
            .map(|(p, v)| format!("{} = {v}", p.path))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

fn field(path: &str) -> String {
    format!("sweep.{path}")
}

fn check_finite(path: &str, what: &str, x: f64) -> Result<()> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(Error::param(
            field(path),
            format!("{what} = {x}"),
            "a finite number",
        ))
    }
}

impl SweepParameter {
    /// The values of the parameter. `index` is its position in `[[sweep.parameter]]`, `seed`
    /// the scenario's `monte_carlo.seed` (for the default seed of random samples).
    pub fn values(&self, index: usize, seed: u64) -> Result<Vec<SweepValue>> {
        let path = self.path.as_str();
        let given = [
            self.values.is_some(),
            self.range.is_some(),
            self.random.is_some(),
        ];
        if given.iter().filter(|&&g| g).count() != 1 {
            return Err(Error::param(
                field(path),
                format!(
                    "{} of values, range, random",
                    given.iter().filter(|&&g| g).count()
                ),
                "exactly one of `values`, `range` or `random`",
            ));
        }
        let v: Vec<SweepValue> = if let Some(v) = &self.values {
            for x in v.iter().flat_map(SweepValue::numbers) {
                check_finite(path, "a value", *x)?;
            }
            v.clone()
        } else if let Some(r) = &self.range {
            check_finite(path, "range.start", r.start)?;
            check_finite(path, "range.stop", r.stop)?;
            if r.num == 0 || r.num > MAX_SWEEP_POINTS {
                return Err(Error::param(
                    field(path),
                    format!("range.num = {}", r.num),
                    format!(
                        "at least 1 and at most {MAX_SWEEP_POINTS} (the most points of a sweep)"
                    ),
                ));
            }
            // both finite (checked above)
            if r.scale == Scale::Log && r.start * r.stop <= 0.0 {
                return Err(Error::param(
                    field(path),
                    format!("range from {} to {}, scale = \"log\"", r.start, r.stop),
                    "`start` and `stop` of one sign and not 0 for a log range",
                ));
            }
            // no underflow: `r.num - 1` only for `r.num > 1`
            (0..r.num)
                .map(|i| {
                    let w = if r.num == 1 {
                        0.0
                    } else {
                        i as f64 / (r.num - 1) as f64
                    };
                    let x = if i + 1 == r.num && r.num > 1 {
                        r.stop
                    } else if i == 0 {
                        r.start
                    } else {
                        match r.scale {
                            Scale::Linear => r.start + (r.stop - r.start) * w,
                            Scale::Log => {
                                r.start.signum()
                                    * (r.start.abs().ln() * (1.0 - w) + r.stop.abs().ln() * w).exp()
                            }
                        }
                    };
                    SweepValue::Number(x)
                })
                .collect()
        } else if let Some(r) = &self.random {
            random_values(path, r, index, seed)?
        } else {
            unreachable!("one of the three is set: counted above")
        };
        if v.is_empty() {
            return Err(Error::param(field(path), "no values", "at least one value"));
        }
        // in bounds: `v` is not empty (checked just above)
        let width = v[0].numbers().len();
        let same = v.iter().all(|x| {
            matches!(
                (x, &v[0]),
                (SweepValue::Number(_), SweepValue::Number(_))
                    | (SweepValue::List(_), SweepValue::List(_))
            ) && x.numbers().len() == width
        });
        if !same || width == 0 {
            return Err(Error::param(
                field(path),
                format!(
                    "{:?}",
                    v.iter().map(ToString::to_string).collect::<Vec<_>>()
                ),
                "values that are all numbers, or all non-empty lists of one length",
            ));
        }
        Ok(v)
    }
}

fn random_values(path: &str, r: &RandomSpec, index: usize, seed: u64) -> Result<Vec<SweepValue>> {
    if r.samples == 0 || r.samples > MAX_SWEEP_POINTS {
        return Err(Error::param(
            field(path),
            format!("random.samples = {}", r.samples),
            format!("at least 1 and at most {MAX_SWEEP_POINTS} (the most points of a sweep)"),
        ));
    }
    let seed = r
        .seed
        // no overflow: `index` is a parameter's position, far below 2⁶³
        .unwrap_or_else(|| run_seed(seed, PARAMETER_SEED_OFFSET + index as u64));
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let need = |name: &str, x: Option<f64>| -> Result<f64> {
        let x = x.ok_or_else(|| {
            Error::param(
                field(path),
                format!("random.{name} unset"),
                format!("set for a {:?} distribution", r.distribution).to_lowercase(),
            )
        })?;
        check_finite(path, &format!("random.{name}"), x)?;
        Ok(x)
    };
    let draw: Vec<f64> = match r.distribution {
        Distribution::Uniform | Distribution::LogUniform => {
            let (lo, hi) = (need("low", r.low)?, need("high", r.high)?);
            let log = r.distribution == Distribution::LogUniform;
            // both finite (checked by `need`)
            if lo >= hi || (log && lo <= 0.0) {
                return Err(Error::param(
                    field(path),
                    format!("random.low = {lo}, random.high = {hi}"),
                    if log { "0 < low < high" } else { "low < high" },
                ));
            }
            let (a, b) = if log { (lo.ln(), hi.ln()) } else { (lo, hi) };
            (0..r.samples)
                .map(|_| {
                    let u = a + (b - a) * rng.gen::<f64>();
                    if log {
                        u.exp()
                    } else {
                        u
                    }
                })
                .collect()
        }
        Distribution::Normal => {
            let (m, s) = (need("mean", r.mean)?, need("std", r.std)?);
            if s < 0.0 {
                return Err(Error::param(
                    field(path),
                    format!("random.std = {s}"),
                    ">= 0",
                ));
            }
            let n = rand_distr::Normal::new(m, s).map_err(|e| {
                Error::param(field(path), format!("random.std = {s}"), e.to_string())
            })?;
            (0..r.samples).map(|_| rng.sample(n)).collect()
        }
    };
    Ok(draw.into_iter().map(SweepValue::Number).collect())
}

/// One step of a path: a name and the indices after it (`terms[0]` → `terms`, `[0]`).
fn parse_path(path: &str) -> Result<Vec<(String, Vec<usize>)>> {
    let bad = |why: String| Error::param(field(path), format!("\"{path}\""), why);
    if path.is_empty() {
        return Err(bad(
            "a field path such as `ptc.tau` or `initial.q[1]`".into()
        ));
    }
    path.split('.')
        .map(|part| {
            // in bounds: `find` gives the byte position of a `[` (a char boundary) in `part`
            let (name, rest) = part.split_at(part.find('[').unwrap_or(part.len()));
            if name.is_empty() {
                return Err(bad(format!("a field name before `{rest}`")));
            }
            let mut idx = Vec::new();
            if !rest.is_empty() {
                let inner = rest
                    .strip_prefix('[')
                    .and_then(|r| r.strip_suffix(']'))
                    .ok_or_else(|| bad(format!("indices written `[0]` in `{part}`")))?;
                for s in inner.split("][") {
                    idx.push(
                        s.parse::<usize>()
                            .map_err(|_| bad(format!("a whole-number index in `{part}`")))?,
                    );
                }
            }
            Ok((name.to_string(), idx))
        })
        .collect()
}

fn is_numeric(v: &Value) -> bool {
    v.is_number() || v.as_array().is_some_and(|a| a.iter().all(Value::is_number))
}

fn number(path: &str, old: Option<&Value>, x: f64) -> Result<Value> {
    match old {
        Some(o) if o.is_u64() || o.is_i64() => {
            if x.fract() != 0.0 || x.abs() > 9.0e15 {
                return Err(Error::param(
                    field(path),
                    x,
                    "a whole number (the field is an integer)",
                ));
            }
            if x < 0.0 {
                Ok(Value::from(x as i64))
            } else {
                Ok(Value::from(x as u64))
            }
        }
        _ => Ok(Value::from(x)),
    }
}

/// Sets `value` at `path` in the scenario's value tree. The field must be numeric (a number or
/// a list of numbers), or absent inside an existing table (an optional field).
fn set_value(root: &mut Value, path: &str, value: &SweepValue) -> Result<()> {
    let bad = |why: String| Error::param(field(path), value, why);
    let steps = parse_path(path)?;
    let mut cur = root;
    for (k, (name, idx)) in steps.iter().enumerate() {
        let last = k + 1 == steps.len();
        let obj = cur.as_object_mut().ok_or_else(|| {
            bad(format!(
                "a field inside a table, but `{name}` is not in one"
            ))
        })?;
        if last && idx.is_empty() {
            let old = obj.get(name);
            if let Some(o) = old {
                if !is_numeric(o) {
                    return Err(bad(format!(
                        "a numeric field, but `{path}` is {}",
                        describe_value(o)
                    )));
                }
            }
            let new = match value {
                SweepValue::Number(x) => number(path, old, *x)?,
                SweepValue::List(v) => Value::Array(
                    v.iter()
                        .enumerate()
                        .map(|(i, &x)| {
                            number(
                                path,
                                old.and_then(|o| o.as_array()).and_then(|a| a.get(i)),
                                x,
                            )
                        })
                        .collect::<Result<_>>()?,
                ),
            };
            obj.insert(name.clone(), new);
            return Ok(());
        }
        cur = obj.get_mut(name).ok_or_else(|| {
            bad(format!(
                "an existing field: the scenario has no `{name}` there (set it in the scenario first)"
            ))
        })?;
        for (j, &i) in idx.iter().enumerate() {
            let arr = cur
                .as_array_mut()
                .ok_or_else(|| bad(format!("a list at `{name}`, indexed by `[{i}]`")))?;
            let len = arr.len();
            let slot = arr
                .get_mut(i)
                .ok_or_else(|| bad(format!("an index below {len} (the length of `{name}`)")))?;
            if last && j + 1 == idx.len() {
                if !is_numeric(slot) {
                    return Err(bad(format!(
                        "a numeric field, but `{path}` is {}",
                        describe_value(slot)
                    )));
                }
                *slot = match value {
                    SweepValue::Number(x) => number(path, Some(slot), *x)?,
                    SweepValue::List(v) => {
                        Value::Array(v.iter().map(|&x| Value::from(x)).collect())
                    }
                };
                return Ok(());
            }
            cur = slot;
        }
    }
    Ok(())
}

fn describe_value(v: &Value) -> &'static str {
    match v {
        Value::Null => "empty",
        Value::Bool(_) => "true or false",
        Value::String(_) => "a text",
        Value::Array(_) => "a list of non-numbers",
        Value::Object(_) => "a table (name one of its fields)",
        Value::Number(_) => "a number",
    }
}

impl SweepSpec {
    /// The values of every parameter (see [`SweepParameter::values`]) and the number of
    /// points; errors name `sweep.<path>` or `sweep.combine`.
    pub fn parameter_values(&self, seed: u64) -> Result<(Vec<Vec<SweepValue>>, usize)> {
        if self.parameters.is_empty() {
            return Err(Error::param(
                "sweep.parameter",
                "none",
                "at least one [[sweep.parameter]]",
            ));
        }
        // in bounds: `i < parameters.len()` by the enumerate; below, `parameters` is not empty
        // (checked above) and `values` has one entry per parameter
        for (i, p) in self.parameters.iter().enumerate() {
            if self.parameters[..i].iter().any(|q| q.path == p.path) {
                return Err(Error::param(
                    field(&p.path),
                    "given twice",
                    "each path once in [[sweep.parameter]]",
                ));
            }
        }
        let values: Vec<Vec<SweepValue>> = self
            .parameters
            .iter()
            .enumerate()
            .map(|(i, p)| p.values(i, seed))
            .collect::<Result<_>>()?;
        let count = match self.combine {
            Combine::Grid => values
                .iter()
                .try_fold(1usize, |a, v| a.checked_mul(v.len()))
                .unwrap_or(usize::MAX),
            Combine::Zip => {
                let n = values[0].len();
                if let Some((p, v)) = self
                    .parameters
                    .iter()
                    .zip(&values)
                    .find(|(_, v)| v.len() != n)
                {
                    return Err(Error::param(
                        "sweep.combine",
                        "\"zip\"",
                        format!(
                            "parameters with one number of values: `{}` has {n}, `{}` has {}",
                            self.parameters[0].path,
                            p.path,
                            v.len()
                        ),
                    ));
                }
                n
            }
        };
        if count > MAX_SWEEP_POINTS {
            return Err(Error::param(
                "sweep",
                format!("{count} points"),
                format!("at most {MAX_SWEEP_POINTS} points"),
            ));
        }
        Ok((values, count))
    }

    /// The column names of the parameters in a run table: the path of a number, `path[i]` for
    /// each element of a list.
    pub fn columns(&self, seed: u64) -> Result<Vec<String>> {
        let (values, _) = self.parameter_values(seed)?;
        Ok(self
            .parameters
            .iter()
            .zip(&values)
            // in bounds: `values` gives each parameter at least one value
            .flat_map(|(p, v)| match &v[0] {
                SweepValue::Number(_) => vec![p.path.clone()],
                SweepValue::List(l) => (0..l.len()).map(|i| format!("{}[{i}]", p.path)).collect(),
            })
            .collect())
    }
}

impl Scenario {
    /// The points of the scenario's sweep, each a scenario with its values set (not yet built:
    /// [`Scenario::build`] each, as [`crate::study::Sweep::validate`] does); a scenario without
    /// `[sweep]` is one point, itself. Errors name `sweep.<path>` for a bad path or value, and
    /// the point and field for a value that the schema refuses.
    pub fn sweep_points(&self) -> Result<Vec<SweepPoint>> {
        let Some(spec) = &self.sweep else {
            let mut s = self.clone();
            s.sweep = None;
            return Ok(vec![SweepPoint {
                index: 0,
                values: Vec::new(),
                scenario: s,
            }]);
        };
        let seed = self.monte_carlo.seed;
        let (values, count) = spec.parameter_values(seed)?;
        let mut base = self.clone();
        base.sweep = None;
        let tree = serde_json::to_value(&base)
            .map_err(|e| Error::Data(format!("cannot convert the scenario for the sweep: {e}")))?;
        let mut points = Vec::with_capacity(count);
        for index in 0..count {
            // grid: the last parameter varies fastest
            let mut rest = index;
            let mut pick = vec![0usize; values.len()];
            // in bounds: `pick` has one entry per parameter; each `v` is not empty (no division
            // by zero); `k < v.len()`: a remainder for a grid, `index < count`, the common
            // length, for a zip
            for (j, v) in values.iter().enumerate().rev() {
                pick[j] = match spec.combine {
                    Combine::Grid => {
                        let k = rest % v.len();
                        rest /= v.len();
                        k
                    }
                    Combine::Zip => index,
                };
            }
            let vals: Vec<SweepValue> = pick
                .iter()
                .zip(&values)
                .map(|(&k, v)| v[k].clone())
                .collect();
            let mut t = tree.clone();
            for (p, v) in spec.parameters.iter().zip(&vals) {
                set_value(&mut t, &p.path, v)?;
            }
            let mut s: Scenario = serde_path_to_error::deserialize(t).map_err(|e| {
                let f = e.path().to_string();
                Error::Parse {
                    field: f,
                    message: e.into_inner().to_string(),
                }
                .within_point(index, &vals, spec)
            })?;
            s.base_dir = self.base_dir.clone();
            if spec.seeds == SeedMode::Independent {
                // no overflow: `index < count <= MAX_SWEEP_POINTS`
                s.monte_carlo.seed = run_seed(s.monte_carlo.seed, POINT_SEED_OFFSET + index as u64);
            }
            points.push(SweepPoint {
                index,
                values: vals,
                scenario: s,
            });
        }
        Ok(points)
    }
}

impl Error {
    /// The error as raised at point `index` of a sweep: wrapped in [`Error::In`] with a section
    /// naming the point and its values.
    #[must_use]
    pub fn within_point(self, index: usize, values: &[SweepValue], spec: &SweepSpec) -> Self {
        let desc = spec
            .parameters
            .iter()
            .zip(values)
            .map(|(p, v)| format!("sweep.{} = {v}", p.path))
            .collect::<Vec<_>>()
            .join(", ");
        Error::In {
            section: format!("sweep point {index}: {desc}"),
            error: Box::new(self),
        }
    }
}
