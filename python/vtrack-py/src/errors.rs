//! vtrack's errors as Python exceptions: the classes live in `vtrack/_errors.py` (so that
//! they print under their own names and a `ConfigError` is also a `ValueError`); an
//! `vtrack_app::Error` becomes one by its kind, with the option or the fields attached.

use pyo3::exceptions::{PyKeyboardInterrupt, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use vtrack_app::{Error, Kind, Spelling};

/// The exception class `name` of `vtrack._errors`.
fn class<'py>(py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("vtrack._errors")?.getattr(name)
}

/// The Python exception of a workflow's error: `ConfigError` (with `.fields`, `.option`,
/// `.value`, `.allowed`) for invalid input, `DivergedError`, `KeyboardInterrupt`, else
/// `ValueError`; option names spelled as Python keywords.
pub fn to_py(py: Python<'_>, e: Error) -> PyErr {
    let msg = e.message(Spelling::Keyword).trim_end().to_string();
    let raise = |name: &str| -> PyResult<PyErr> {
        let err = PyErr::from_type(class(py, name)?.cast_into()?, msg.clone());
        let v = err.value(py);
        if name == "ConfigError" {
            let fields = PyList::empty(py);
            for f in &e.fields {
                let d = PyDict::new(py);
                d.set_item("path", &f.path)?;
                d.set_item("value", &f.value)?;
                d.set_item("allowed", &f.allowed)?;
                d.set_item("unit", &f.unit)?;
                d.set_item("reason", f.reason.clone())?;
                fields.append(d)?;
            }
            v.setattr("fields", fields)?;
            let o = e.option.as_ref();
            v.setattr("option", o.map(|o| o.name.clone()))?;
            v.setattr("value", o.map(|o| o.value.clone()))?;
            v.setattr("allowed", o.map(|o| o.allowed.clone()))?;
        }
        Ok(err)
    };
    let made = match e.kind {
        Kind::Invalid => raise("ConfigError"),
        Kind::Diverged => raise("DivergedError"),
        Kind::Interrupted => Ok(PyKeyboardInterrupt::new_err(msg.clone())),
        Kind::Usage => Ok(PyValueError::new_err(msg.clone())),
    };
    made.unwrap_or_else(|err| err)
}

/// `Result<T, vtrack_app::Error>` into a Python result.
pub trait OrRaise<T> {
    fn or_raise(self, py: Python<'_>) -> PyResult<T>;
}

impl<T> OrRaise<T> for Result<T, Error> {
    fn or_raise(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|e| to_py(py, e))
    }
}

impl<T> OrRaise<T> for Result<T, vtrack_io::Error> {
    fn or_raise(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|e| to_py(py, e.into()))
    }
}
