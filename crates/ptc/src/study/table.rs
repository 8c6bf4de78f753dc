//! The run table of a sweep: one row per simulated case (every point, controller, nominal case
//! and disturbed run), failed runs included; as Arrow arrays, Parquet, CSV, and a summary per
//! point.
//!
//! Columns, in order: `run_id` (the case's index in the whole study), `point`, one `f64` column
//! per swept number (a swept list gives `path[0]`, `path[1]`, ...), `case` (`itc-nominal`,
//! `ptc-disturbed`, ...), `controller`, `disturbed`, `run` (the Monte Carlo index; null for a
//! nominal case), `seed` (of a random disturbance), `error_at_switch`, `error_at_tau`,
//! `error_at_end` (`‖q − q_d‖`, rad; null where the run did not get there), `t_switch` (s),
//! `peak_torque` (`max_i max_t |u_i|`, N·m), `steps`, `rejected_steps`, `status`
//! (`completed` or `failed`) and `failure` (why, with the time; null when completed).
//!
//! The schema's metadata carries what a merge checks: `ptc.version`, `ptc.scenario` (the
//! scenario's TOML), `ptc.scenario_hash`, `ptc.shard` (`k/N`) and `ptc.total_runs`. Wall-clock
//! times are not in the table, so that a table is a function of the scenario and the shard alone.

use super::metrics::{percentiles, Percentiles};
use super::Case;
use crate::error::{Error, Result};
use crate::scenario::ControllerKind;
use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, UInt64Type};
use arrow_array::{
    Array, ArrayRef, BooleanArray, Float64Array, RecordBatch, StringArray, UInt64Array,
};
use arrow_schema::{DataType, Field, Schema};
use serde::Serialize;
use std::collections::HashMap;
use std::sync::Arc;

/// One shard of a study: `k` of `n`, `0 ≤ k < n`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize)]
pub struct Shard {
    /// Which shard, from 0.
    pub k: usize,
    /// How many.
    pub n: usize,
}

impl Shard {
    /// The whole study as one shard (`0/1`).
    pub const WHOLE: Shard = Shard { k: 0, n: 1 };

    /// A shard; errors name `shard` when `n = 0` or `k ≥ n`.
    pub fn new(k: usize, n: usize) -> Result<Self> {
        if n == 0 {
            return Err(Error::param("shard", format!("{k}/{n}"), "N ≥ 1 in k/N"));
        }
        if k >= n {
            return Err(Error::param(
                "shard",
                format!("{k}/{n}"),
                format!("k in 0..{n} in k/N (shards count from 0)"),
            ));
        }
        Ok(Self { k, n })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.k, self.n)
    }
}

impl std::str::FromStr for Shard {
    type Err = Error;
    /// `k/N`, e.g. `3/16`.
    fn from_str(s: &str) -> Result<Self> {
        let bad = || {
            Error::param(
                "shard",
                format!("\"{s}\""),
                "k/N with whole numbers 0 ≤ k < N",
            )
        };
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k = k.trim().parse().map_err(|_| bad())?;
        let n = n.trim().parse().map_err(|_| bad())?;
        Shard::new(k, n)
    }
}

/// One simulated case of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRow {
    /// The case's index in the whole study (all points).
    pub run_id: usize,
    /// The point.
    pub point: usize,
    /// The point's parameter values (the table's parameter columns).
    pub parameters: Vec<f64>,
    /// Which case.
    pub case: Case,
    /// `‖q − q_d‖` at the switching time (rad).
    pub error_at_switch: Option<f64>,
    /// `‖q − q_d‖` at `t0 + τ` (rad).
    pub error_at_tau: Option<f64>,
    /// `‖q − q_d‖` at the end (rad).
    pub error_at_end: Option<f64>,
    /// The PTC's latched switching time (s).
    pub t_switch: Option<f64>,
    /// `max_i max_t |u_i|` (N·m).
    pub peak_torque: f64,
    /// Accepted steps.
    pub steps: u64,
    /// Rejected steps.
    pub rejected_steps: u64,
    /// Why the run failed; `None` when it completed.
    pub failure: Option<String>,
}

/// What a run table is of.
#[derive(Debug, Clone, PartialEq)]
pub struct TableMeta {
    /// The scenario's TOML (with its `[sweep]`).
    pub scenario: String,
    /// [`scenario_hash`] of it.
    pub scenario_hash: String,
    /// The `ptc` version that ran it.
    pub version: String,
    /// The shard (`0/1`: the whole study).
    pub shard: Shard,
    /// Cases in the whole study (all shards).
    pub total_runs: usize,
}

/// A run table: metadata, parameter column names and rows in `run_id` order.
#[derive(Debug, Clone, PartialEq)]
pub struct RunTable {
    /// What it is of.
    pub meta: TableMeta,
    /// The parameter columns.
    pub parameters: Vec<String>,
    /// The rows, by `run_id`.
    pub rows: Vec<RunRow>,
}

/// A 64-bit FNV-1a hash of a scenario's TOML, as 16 hex digits: what tells the shards of one
/// scenario from those of another.
#[must_use]
pub fn scenario_hash(toml: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in toml.bytes() {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// The version of this library, written into every table.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

const FIXED: [&str; 16] = [
    "run_id",
    "point",
    "case",
    "controller",
    "disturbed",
    "run",
    "seed",
    "error_at_switch",
    "error_at_tau",
    "error_at_end",
    "t_switch",
    "peak_torque",
    "steps",
    "rejected_steps",
    "status",
    "failure",
];

fn data_err(what: impl std::fmt::Display) -> Error {
    Error::Data(format!("run table: {what}"))
}

impl RunTable {
    /// The Arrow schema (with the metadata).
    #[must_use]
    pub fn schema(&self) -> Arc<Schema> {
        let f64n = |n: &str| Field::new(n, DataType::Float64, true);
        let mut fields = vec![
            Field::new("run_id", DataType::UInt64, false),
            Field::new("point", DataType::UInt64, false),
        ];
        fields.extend(
            self.parameters
                .iter()
                .map(|p| Field::new(p, DataType::Float64, false)),
        );
        fields.extend([
            Field::new("case", DataType::Utf8, false),
            Field::new("controller", DataType::Utf8, false),
            Field::new("disturbed", DataType::Boolean, false),
            Field::new("run", DataType::UInt64, true),
            Field::new("seed", DataType::UInt64, true),
            f64n("error_at_switch"),
            f64n("error_at_tau"),
            f64n("error_at_end"),
            f64n("t_switch"),
            Field::new("peak_torque", DataType::Float64, false),
            Field::new("steps", DataType::UInt64, false),
            Field::new("rejected_steps", DataType::UInt64, false),
            Field::new("status", DataType::Utf8, false),
            Field::new("failure", DataType::Utf8, true),
        ]);
        let m = &self.meta;
        let metadata: HashMap<String, String> = [
            ("ptc.version", m.version.clone()),
            ("ptc.scenario", m.scenario.clone()),
            ("ptc.scenario_hash", m.scenario_hash.clone()),
            ("ptc.shard", m.shard.to_string()),
            ("ptc.total_runs", m.total_runs.to_string()),
        ]
        .into_iter()
        .map(|(k, v)| (k.to_string(), v))
        .collect();
        Arc::new(Schema::new_with_metadata(fields, metadata))
    }

    /// The table as one Arrow record batch.
    pub fn to_record_batch(&self) -> Result<RecordBatch> {
        let r = &self.rows;
        let mut cols: Vec<ArrayRef> = vec![
            Arc::new(UInt64Array::from_iter_values(
                r.iter().map(|x| x.run_id as u64),
            )),
            Arc::new(UInt64Array::from_iter_values(
                r.iter().map(|x| x.point as u64),
            )),
        ];
        if let Some(x) = r
            .iter()
            .find(|x| x.parameters.len() != self.parameters.len())
        {
            return Err(data_err(format!(
                "run {} has {} parameter values for the {} parameter columns",
                x.run_id,
                x.parameters.len(),
                self.parameters.len()
            )));
        }
        // in bounds: every row has one value per parameter column (checked just above)
        for j in 0..self.parameters.len() {
            cols.push(Arc::new(Float64Array::from_iter_values(
                r.iter().map(|x| x.parameters[j]),
            )));
        }
        let opt = |f: &dyn Fn(&RunRow) -> Option<f64>| -> ArrayRef {
            Arc::new(r.iter().map(f).collect::<Float64Array>())
        };
        cols.extend([
            Arc::new(StringArray::from_iter_values(
                r.iter().map(|x| x.case.name()),
            )) as ArrayRef,
            Arc::new(StringArray::from_iter_values(
                r.iter().map(|x| x.case.controller.name()),
            )),
            Arc::new(BooleanArray::from(
                r.iter().map(|x| x.case.disturbed).collect::<Vec<_>>(),
            )),
            Arc::new(
                r.iter()
                    .map(|x| x.case.index.map(|i| i as u64))
                    .collect::<UInt64Array>(),
            ),
            Arc::new(r.iter().map(|x| x.case.seed).collect::<UInt64Array>()),
            opt(&|x| x.error_at_switch),
            opt(&|x| x.error_at_tau),
            opt(&|x| x.error_at_end),
            opt(&|x| x.t_switch),
            Arc::new(Float64Array::from_iter_values(
                r.iter().map(|x| x.peak_torque),
            )),
            Arc::new(UInt64Array::from_iter_values(r.iter().map(|x| x.steps))),
            Arc::new(UInt64Array::from_iter_values(
                r.iter().map(|x| x.rejected_steps),
            )),
            Arc::new(StringArray::from_iter_values(r.iter().map(|x| {
                if x.failure.is_some() {
                    "failed"
                } else {
                    "completed"
                }
            }))),
            Arc::new(
                r.iter()
                    .map(|x| x.failure.as_deref())
                    .collect::<StringArray>(),
            ),
        ]);
        RecordBatch::try_new(self.schema(), cols).map_err(data_err)
    }

    /// A table from Arrow record batches of [`RunTable::schema`] (e.g. read from Parquet, or
    /// from Python); errors say which column or metadata entry is missing or of the wrong type.
    pub fn from_record_batches(schema: &Schema, batches: &[RecordBatch]) -> Result<Self> {
        let md = schema.metadata();
        let get = |k: &str| {
            md.get(k)
                .cloned()
                .ok_or_else(|| data_err(format!("no `{k}` in the metadata: not a ptc run table")))
        };
        let meta = TableMeta {
            version: get("ptc.version")?,
            scenario: get("ptc.scenario")?,
            scenario_hash: get("ptc.scenario_hash")?,
            shard: get("ptc.shard")?.parse()?,
            total_runs: get("ptc.total_runs")?
                .parse()
                .map_err(|_| data_err("`ptc.total_runs` is not a whole number"))?,
        };
        let names: Vec<&String> = schema.fields().iter().map(|f| f.name()).collect();
        let (Some(p0), Some(p1)) = (
            names.iter().position(|n| *n == "point"),
            names.iter().position(|n| *n == "case"),
        ) else {
            return Err(data_err("no `point` or `case` column"));
        };
        if p1 < p0 {
            return Err(data_err(
                "the `case` column comes before the `point` column (the parameter columns are \
                 between them)",
            ));
        }
        // in bounds: `p0 < p1 < names.len()` (positions in `names`, checked just above)
        let parameters: Vec<String> = names[p0 + 1..p1].iter().map(|s| s.to_string()).collect();
        let mut rows = Vec::new();
        for b in batches {
            let col = |n: &str| {
                b.column_by_name(n)
                    .ok_or_else(|| data_err(format!("no column `{n}`")))
            };
            let u64c = |n: &str| {
                col(n)?
                    .as_primitive_opt::<UInt64Type>()
                    .ok_or_else(|| data_err(format!("column `{n}` is not uint64")))
            };
            let f64c = |n: &str| {
                col(n)?
                    .as_primitive_opt::<Float64Type>()
                    .ok_or_else(|| data_err(format!("column `{n}` is not float64")))
            };
            let strc = |n: &str| {
                col(n)?
                    .as_string_opt::<i32>()
                    .ok_or_else(|| data_err(format!("column `{n}` is not utf8")))
            };
            let (run_id, point, run, seed) =
                (u64c("run_id")?, u64c("point")?, u64c("run")?, u64c("seed")?);
            let (steps, rejected) = (u64c("steps")?, u64c("rejected_steps")?);
            let pars = parameters
                .iter()
                .map(|p| f64c(p))
                .collect::<Result<Vec<_>>>()?;
            let (es, et, ee, ts, pk) = (
                f64c("error_at_switch")?,
                f64c("error_at_tau")?,
                f64c("error_at_end")?,
                f64c("t_switch")?,
                f64c("peak_torque")?,
            );
            let (controller, failure) = (strc("controller")?, strc("failure")?);
            let disturbed = col("disturbed")?
                .as_boolean_opt()
                .ok_or_else(|| data_err("column `disturbed` is not boolean"))?;
            let of = |a: &arrow_array::PrimitiveArray<Float64Type>, i: usize| {
                (!a.is_null(i)).then(|| a.value(i))
            };
            // in bounds: `i < num_rows()`, the length of every column of a record batch
            for i in 0..b.num_rows() {
                let controller = match controller.value(i) {
                    "itc" => ControllerKind::Itc,
                    "ptc" => ControllerKind::Ptc,
                    c => return Err(data_err(format!("controller `{c}` is not itc or ptc"))),
                };
                rows.push(RunRow {
                    run_id: run_id.value(i) as usize,
                    point: point.value(i) as usize,
                    parameters: pars.iter().map(|a| a.value(i)).collect(),
                    case: Case {
                        controller,
                        disturbed: disturbed.value(i),
                        index: (!run.is_null(i)).then(|| run.value(i) as usize),
                        seed: (!seed.is_null(i)).then(|| seed.value(i)),
                    },
                    error_at_switch: of(es, i),
                    error_at_tau: of(et, i),
                    error_at_end: of(ee, i),
                    t_switch: of(ts, i),
                    peak_torque: pk.value(i),
                    steps: steps.value(i),
                    rejected_steps: rejected.value(i),
                    failure: (!failure.is_null(i)).then(|| failure.value(i).to_string()),
                });
            }
        }
        Ok(Self {
            meta,
            parameters,
            rows,
        })
    }

    /// The table as Parquet (Snappy-compressed), in memory.
    pub fn to_parquet(&self) -> Result<Vec<u8>> {
        use parquet::arrow::ArrowWriter;
        use parquet::basic::Compression;
        use parquet::file::properties::WriterProperties;
        let batch = self.to_record_batch()?;
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .build();
        let mut buf = Vec::new();
        let mut w =
            ArrowWriter::try_new(&mut buf, batch.schema(), Some(props)).map_err(data_err)?;
        w.write(&batch).map_err(data_err)?;
        w.close().map_err(data_err)?;
        Ok(buf)
    }

    /// Reads a table written by [`RunTable::to_parquet`].
    pub fn read_parquet(path: &std::path::Path) -> Result<Self> {
        use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
        let ctx = |e: &dyn std::fmt::Display| {
            Error::Data(format!("cannot read the run table {}: {e}", path.display()))
        };
        let file = std::fs::File::open(path).map_err(|e| Error::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        let builder = ParquetRecordBatchReaderBuilder::try_new(file).map_err(|e| ctx(&e))?;
        let schema = builder.schema().clone();
        let reader = builder.build().map_err(|e| ctx(&e))?;
        let batches = reader
            .collect::<std::result::Result<Vec<_>, _>>()
            .map_err(|e| ctx(&e))?;
        Self::from_record_batches(&schema, &batches).map_err(|e| ctx(&e))
    }

    /// The table as CSV: a header of the column names, then one line per row; empty fields for
    /// nulls, numbers in Rust's shortest round-trip form (`NaN`, `inf` for non-finite ones),
    /// texts quoted where they hold a comma, a quote or a line break.
    #[must_use]
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        // in bounds: `FIXED` has 16 names
        let header: Vec<&str> = FIXED[..2]
            .iter()
            .copied()
            .chain(self.parameters.iter().map(String::as_str))
            .chain(FIXED[2..].iter().copied())
            .collect();
        out.push_str(
            &header
                .iter()
                .map(|h| quote(h))
                .collect::<Vec<_>>()
                .join(","),
        );
        out.push('\n');
        let o = |x: Option<f64>| x.map(|v| v.to_string()).unwrap_or_default();
        for r in &self.rows {
            let mut f: Vec<String> = vec![r.run_id.to_string(), r.point.to_string()];
            f.extend(r.parameters.iter().map(ToString::to_string));
            f.extend([
                r.case.name(),
                r.case.controller.name().to_string(),
                r.case.disturbed.to_string(),
                r.case.index.map(|i| i.to_string()).unwrap_or_default(),
                r.case.seed.map(|i| i.to_string()).unwrap_or_default(),
                o(r.error_at_switch),
                o(r.error_at_tau),
                o(r.error_at_end),
                o(r.t_switch),
                r.peak_torque.to_string(),
                r.steps.to_string(),
                r.rejected_steps.to_string(),
                if r.failure.is_some() {
                    "failed"
                } else {
                    "completed"
                }
                .to_string(),
                r.failure.as_deref().map(quote).unwrap_or_default(),
            ]);
            out.push_str(&f.join(","));
            out.push('\n');
        }
        out
    }

    /// The summary per point (see [`PointsSummary`]).
    #[must_use]
    pub fn summary(&self) -> PointsSummary {
        let mut points: Vec<PointSummary> = Vec::new();
        let mut start = 0;
        // in bounds: `start < rows.len()`, and `end > start` (the row at `start` has point `p`,
        // so `rows[start..end]` is not empty) and `end <= rows.len()`
        while start < self.rows.len() {
            let p = self.rows[start].point;
            let end = start
                + self.rows[start..]
                    .iter()
                    .take_while(|r| r.point == p)
                    .count();
            let rows = &self.rows[start..end];
            let mut nominal = Vec::new();
            let mut disturbed = Vec::new();
            for c in [ControllerKind::Itc, ControllerKind::Ptc] {
                if let Some(r) = rows
                    .iter()
                    .find(|r| r.case.controller == c && !r.case.disturbed)
                {
                    nominal.push(NominalSummary {
                        controller: c,
                        error_at_switch: r.error_at_switch,
                        error_at_tau: r.error_at_tau,
                        error_at_end: r.error_at_end,
                        peak_torque: r.peak_torque,
                        steps: r.steps,
                        failure: r.failure.clone(),
                    });
                }
                let d: Vec<&RunRow> = rows
                    .iter()
                    .filter(|r| r.case.controller == c && r.case.disturbed)
                    .collect();
                if !d.is_empty() {
                    let failed = d.iter().filter(|r| r.failure.is_some()).count();
                    let pc = |f: &dyn Fn(&RunRow) -> Option<f64>| {
                        percentiles(d.iter().filter_map(|r| f(r)).collect(), failed)
                    };
                    disturbed.push(DisturbedSummary {
                        controller: c,
                        runs: d.len(),
                        failed_runs: failed,
                        error_at_switch: pc(&|r| r.error_at_switch),
                        error_at_tau: pc(&|r| r.error_at_tau),
                        error_at_end: pc(&|r| r.error_at_end),
                        peak_torque: pc(&|r| Some(r.peak_torque)),
                    });
                }
            }
            points.push(PointSummary {
                point: p,
                parameters: self
                    .parameters
                    .iter()
                    .cloned()
                    .zip(rows[0].parameters.iter().copied())
                    .collect(),
                nominal,
                disturbed,
            });
            start = end;
        }
        let name = crate::scenario::Scenario::from_toml_str(&self.meta.scenario)
            .map(|s| s.name)
            .unwrap_or_default();
        PointsSummary {
            scenario: name,
            scenario_hash: self.meta.scenario_hash.clone(),
            version: self.meta.version.clone(),
            parameters: self.parameters.clone(),
            runs: self.rows.len(),
            failed_runs: self.rows.iter().filter(|r| r.failure.is_some()).count(),
            points,
        }
    }
}

fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// The summary of a run table per point (written as `points.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointsSummary {
    /// The scenario's name.
    pub scenario: String,
    /// Its hash (see [`scenario_hash`]).
    pub scenario_hash: String,
    /// The `ptc` version.
    pub version: String,
    /// The parameter columns.
    pub parameters: Vec<String>,
    /// Rows (cases) in the table.
    pub runs: usize,
    /// Of which failed.
    pub failed_runs: usize,
    /// Per point, in order.
    pub points: Vec<PointSummary>,
}

/// The summary of one point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointSummary {
    /// The point's index.
    pub point: usize,
    /// Its parameter values, by column.
    pub parameters: Vec<(String, f64)>,
    /// The nominal case of each controller.
    pub nominal: Vec<NominalSummary>,
    /// The disturbed runs of each controller.
    pub disturbed: Vec<DisturbedSummary>,
}

/// The nominal case of a controller at a point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct NominalSummary {
    /// The controller.
    pub controller: ControllerKind,
    /// `‖q − q_d‖` at the switching time (rad).
    pub error_at_switch: Option<f64>,
    /// `‖q − q_d‖` at `t0 + τ` (rad).
    pub error_at_tau: Option<f64>,
    /// `‖q − q_d‖` at the end (rad).
    pub error_at_end: Option<f64>,
    /// `max_i max_t |u_i|` (N·m).
    pub peak_torque: f64,
    /// Accepted steps.
    pub steps: u64,
    /// Why it failed, if it did.
    pub failure: Option<String>,
}

/// The percentiles of a controller's disturbed runs at a point.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DisturbedSummary {
    /// The controller.
    pub controller: ControllerKind,
    /// Runs.
    pub runs: usize,
    /// Failed runs (their values are left out where they did not get there).
    pub failed_runs: usize,
    /// `‖q − q_d‖` at the switching time (rad).
    pub error_at_switch: Percentiles,
    /// `‖q − q_d‖` at `t0 + τ` (rad).
    pub error_at_tau: Percentiles,
    /// `‖q − q_d‖` at the end (rad).
    pub error_at_end: Percentiles,
    /// `max_i max_t |u_i|` (N·m).
    pub peak_torque: Percentiles,
}
