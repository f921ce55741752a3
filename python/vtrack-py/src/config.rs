//! Configurations from Python: a preset name, a TOML file or a dict, with `{path: value}`
//! overrides, into a validated case (`vtrack_app::run::Case`); the presets; the commented TOML.

use crate::conv::{json, sets, to_value};
use crate::errors::OrRaise;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};
use std::path::PathBuf;
use vtrack_app::run::Case;
use vtrack_io::load::Source;

/// The case of `source` (a dict, a `.toml` file that exists, or a preset name) with `set`.
pub fn case(
    py: Python<'_>,
    source: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyDict>>,
    label: Option<String>,
) -> PyResult<Case> {
    let overrides = sets(set)?;
    if source.cast::<PyDict>().is_ok() {
        let tree = to_value(source, "config")?;
        return Case::from_source(Source::Preset(""), Some(tree), overrides, label).or_raise(py);
    }
    let text: String = if source.is_instance_of::<PyString>() {
        source.extract()?
    } else {
        source.call_method0("__fspath__")?.extract()?
    };
    let file = PathBuf::from(&text);
    let is_file = file.extension().is_some_and(|e| e == "toml") && file.exists();
    let src = if is_file {
        Source::File(&file)
    } else {
        Source::Preset(&text)
    };
    Case::from_source(src, None, overrides, label).or_raise(py)
}

/// The names and descriptions of the built-in cases.
#[pyfunction]
pub fn presets() -> Vec<(String, String)> {
    vtrack_core::presets::PRESETS
        .iter()
        .map(|p| (p.name.to_string(), p.description.to_string()))
        .collect()
}

/// A configuration, validated and complete, as JSON (a dict on the Python side).
#[pyfunction]
#[pyo3(signature = (source, set=None))]
pub fn validate(
    py: Python<'_>,
    source: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    json(case(py, source, set, None)?.config.config())
}

/// The commented TOML of a configuration (what `vtrack config` prints).
#[pyfunction]
#[pyo3(signature = (source, title, set=None))]
pub fn config_toml(
    py: Python<'_>,
    source: &Bound<'_, PyAny>,
    title: &str,
    set: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    let c = case(py, source, set, None)?;
    Ok(vtrack_io::load::commented_toml(&c.config, title))
}
