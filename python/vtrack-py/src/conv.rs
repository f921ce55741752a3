//! Conversions across the boundary: Python values (dicts, lists, numbers — numpy scalars and
//! arrays included —, strings, None) into the value trees the configuration's dotted paths
//! take, keeping NaN and infinities for the field checks to name; results out as JSON text
//! and little-endian f64 bytes.

use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyBytes, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde_value::Value;
use std::collections::BTreeMap;

/// A Python value as a value tree; `what` names it in a type error. numpy scalars and arrays
/// go through their `tolist()`; other numbers through `__index__` or `__float__`.
pub fn to_value(v: &Bound<'_, PyAny>, what: &str) -> PyResult<Value> {
    if v.is_none() {
        return Ok(Value::Option(None));
    }
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(v.extract()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract()?));
    }
    if v.is_instance_of::<PyInt>() {
        return match v.extract::<i64>() {
            Ok(i) => Ok(Value::I64(i)),
            // Beyond i64: as a float, for the field's range to refuse.
            Err(_) => Ok(Value::F64(v.extract::<f64>()?)),
        };
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(Value::F64(v.extract()?));
    }
    if let Ok(d) = v.cast::<PyDict>() {
        let mut m = BTreeMap::new();
        for (k, x) in d.iter() {
            let key: String = k.str()?.extract()?;
            let inner = to_value(&x, &format!("{what}.{key}"))?;
            m.insert(Value::String(key), inner);
        }
        return Ok(Value::Map(m));
    }
    let seq = |items: Vec<Bound<'_, PyAny>>| -> PyResult<Value> {
        items
            .iter()
            .enumerate()
            .map(|(i, x)| to_value(x, &format!("{what}[{i}]")))
            .collect::<PyResult<_>>()
            .map(Value::Seq)
    };
    if let Ok(l) = v.cast::<PyList>() {
        return seq(l.iter().collect());
    }
    if let Ok(t) = v.cast::<PyTuple>() {
        return seq(t.iter().collect());
    }
    // numpy scalars and arrays: np.int64(3).tolist() is 3, an array a list.
    if v.hasattr("tolist")? {
        let plain = v.call_method0("tolist")?;
        if !plain.is(v) && !plain.hasattr("tolist")? {
            return to_value(&plain, what);
        }
    }
    if v.hasattr("__index__")? {
        return Ok(Value::I64(v.call_method0("__index__")?.extract()?));
    }
    if v.hasattr("__float__")? {
        return Ok(Value::F64(v.call_method0("__float__")?.extract()?));
    }
    Err(PyTypeError::new_err(format!(
        "{what}: a {} is not a configuration value (numbers, strings, booleans, lists, dicts)",
        v.get_type().name()?
    )))
}

/// `{path: value}` overrides as (path, value) pairs, in the dict's order.
pub fn sets(sets: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, Value)>> {
    let mut out = Vec::new();
    if let Some(d) = sets {
        for (k, v) in d.iter() {
            let key: String = k.str()?.extract()?;
            let value = to_value(&v, &key)?;
            out.push((key, value));
        }
    }
    Ok(out)
}

/// Values as little-endian f64 bytes (numpy reads them without a copy per element).
pub fn le_bytes<'py>(py: Python<'py>, v: impl IntoIterator<Item = f64>) -> Bound<'py, PyBytes> {
    let bytes: Vec<u8> = v.into_iter().flat_map(f64::to_le_bytes).collect();
    PyBytes::new(py, &bytes)
}

/// A serialisable value as JSON text (NaN becomes null).
pub fn json<T: serde::Serialize>(v: &T) -> PyResult<String> {
    serde_json::to_string(v).map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
}
