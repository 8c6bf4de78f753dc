//! Conversions: JSON values (the scenario schema through serde) to and from Python objects,
//! vectors from NumPy arrays or sequences, row-major samples to `(N, n)` arrays.

use crate::ptc_error;
use numpy::{PyArray1, PyArray2, PyArrayMethods, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_json::{Map, Number, Value};

/// A JSON value as a Python object (dict, list, str, int, float, bool, None).
pub(crate) fn value_to_py<'py>(py: Python<'py>, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        Value::Null => py.None().into_bound(py),
        Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        Value::Number(n) => {
            if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        Value::String(s) => PyString::new(py, s).into_any(),
        Value::Array(a) => {
            let l = PyList::empty(py);
            for x in a {
                l.append(value_to_py(py, x)?)?;
            }
            l.into_any()
        }
        Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, value_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// A Python object as a JSON value; `path` names the field in errors. NumPy arrays and scalars
/// are accepted (through `tolist()` / `float()`); NaN and infinities are refused.
pub(crate) fn py_to_value(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<Value> {
    let field = if path.is_empty() { "scenario" } else { path };
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(obj.extract::<bool>()?));
    }
    if obj.is_instance_of::<PyInt>() {
        if let Ok(i) = obj.extract::<i64>() {
            return Ok(Value::Number(i.into()));
        }
        if let Ok(u) = obj.extract::<u64>() {
            return Ok(Value::Number(u.into()));
        }
        return Err(ptc_error(
            format!("{field}: the integer {obj} is out of range"),
            Some(field),
        ));
    }
    if obj.is_instance_of::<PyFloat>() {
        return float_value(obj.extract::<f64>()?, field);
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(Value::String(obj.extract::<String>()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut m = Map::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                ptc_error(
                    format!("{field}: the keys must be strings, not {k}"),
                    Some(field),
                )
            })?;
            let sub = if path.is_empty() {
                key.clone()
            } else {
                format!("{path}.{key}")
            };
            m.insert(key, py_to_value(&v, &sub)?);
        }
        return Ok(Value::Object(m));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut a = Vec::new();
        for (i, v) in obj.try_iter()?.enumerate() {
            a.push(py_to_value(&v?, &format!("{path}[{i}]"))?);
        }
        return Ok(Value::Array(a));
    }
    if obj.hasattr("tolist")? {
        // NumPy arrays and NumPy scalars
        let l = obj.call_method0("tolist")?;
        if !l.is(obj) {
            return py_to_value(&l, path);
        }
    }
    if let Ok(x) = obj.extract::<f64>() {
        return float_value(x, field);
    }
    Err(ptc_error(
        format!(
            "{field}: cannot use a value of type {} (a number, string, bool, list or dict)",
            obj.get_type().name()?
        ),
        Some(field),
    ))
}

fn float_value(x: f64, field: &str) -> PyResult<Value> {
    Number::from_f64(x).map(Value::Number).ok_or_else(|| {
        ptc_error(
            format!("{field}: invalid value {x}, expected a finite number"),
            Some(field),
        )
    })
}

/// Reads a vector of `n` finite numbers (a 1-D NumPy array of float64, or any sequence of
/// numbers) into `buf`; errors name `field`.
pub(crate) fn read_vec(
    obj: &Bound<'_, PyAny>,
    field: &str,
    n: usize,
    buf: &mut Vec<f64>,
) -> PyResult<()> {
    buf.clear();
    if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, f64>>() {
        match a.as_slice() {
            Ok(s) => buf.extend_from_slice(s),
            Err(_) => buf.extend(a.as_array().iter().copied()),
        }
    } else {
        let v: Vec<f64> = obj.extract().map_err(|_| {
            ptc_error(
                format!(
                    "{field}: expected a vector of {n} numbers (a 1-D array), got {}",
                    describe(obj)
                ),
                Some(field),
            )
        })?;
        buf.extend(v);
    }
    if buf.len() != n {
        return Err(ptc_error(
            format!(
                "{field}: expected {n} values (one per degree of freedom), got {}",
                buf.len()
            ),
            Some(field),
        ));
    }
    if let Some((i, x)) = buf.iter().enumerate().find(|(_, x)| !x.is_finite()) {
        return Err(ptc_error(
            format!("{field}[{i}]: invalid value {x}, expected a finite number"),
            Some(field),
        ));
    }
    Ok(())
}

/// A vector argument as a new `Vec`.
pub(crate) fn vec_arg(obj: &Bound<'_, PyAny>, field: &str, n: usize) -> PyResult<Vec<f64>> {
    let mut v = Vec::with_capacity(n);
    read_vec(obj, field, n, &mut v)?;
    Ok(v)
}

fn describe(obj: &Bound<'_, PyAny>) -> String {
    match obj.getattr("shape") {
        Ok(s) => format!("an array of shape {s}"),
        Err(_) => obj
            .get_type()
            .name()
            .map(|n| format!("a value of type {n}"))
            .unwrap_or_else(|_| "another value".into()),
    }
}

/// Row-major samples (`n` per row) as an `(N, n)` array.
pub(crate) fn rows<'py>(py: Python<'py>, v: &[f64], n: usize) -> Bound<'py, PyArray2<f64>> {
    let rows = v.len().checked_div(n).unwrap_or(0);
    PyArray1::from_slice(py, v)
        .reshape([rows, n])
        .expect("the length is rows × n")
}

/// A column-major `nalgebra` matrix as an `(r, c)` array.
pub(crate) fn matrix<'py>(
    py: Python<'py>,
    m: &nalgebra::DMatrix<f64>,
) -> Bound<'py, PyArray2<f64>> {
    let t = m.transpose();
    rows(py, t.as_slice(), m.ncols())
}
