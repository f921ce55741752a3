//! Sweeps from Python (`vtrack.sweep`, `vtrack.dask.sweep`): the sweep engine through
//! `vtrack_app::sweep`, without the GIL; Ctrl-C stops after the running cases.

use crate::errors::OrRaise;
use pyo3::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use vtrack_app::sweep::{self, Options};
use vtrack_app::Progress;

fn sweep_of(
    py: Python<'_>,
    definition_toml: &str,
    base_dir: &str,
) -> PyResult<vtrack_sweep::Sweep> {
    sweep::from_toml(definition_toml, Path::new(base_dir)).or_raise(py)
}

/// A sweep definition as (TOML text, folder its `config` is relative to): a dict (with an
/// `axis` list), a TOML file, TOML text, or a built-in sweep's name.
#[pyfunction]
pub fn sweep_definition(
    py: Python<'_>,
    definition: &Bound<'_, PyAny>,
) -> PyResult<(String, String)> {
    if definition.cast::<pyo3::types::PyDict>().is_ok() {
        let tree = crate::conv::to_value(definition, "sweep")?;
        let d = sweep::definition_from_tree(tree).or_raise(py)?;
        return Ok((d.to_toml(), ".".into()));
    }
    let text: String = match definition.extract() {
        Ok(t) => t,
        Err(_) => definition.call_method0("__fspath__")?.extract()?,
    };
    if text.contains('\n') || text.contains('=') {
        return Ok((text, ".".into()));
    }
    let p = Path::new(&text);
    if p.extension().is_some_and(|e| e == "toml") && p.exists() {
        let body = std::fs::read_to_string(p)
            .map_err(|e| vtrack_app::Error::read(p, e))
            .or_raise(py)?;
        let base = p.parent().map_or(".".into(), |b| b.display().to_string());
        return Ok((body, if base.is_empty() { ".".into() } else { base }));
    }
    Ok((sweep::preset(&text).or_raise(py)?.to_toml(), ".".into()))
}

/// The plan of a sweep: (index, id, error) per case (error empty for a valid case).
#[pyfunction]
pub fn sweep_plan(
    py: Python<'_>,
    definition_toml: &str,
    base_dir: &str,
) -> PyResult<Vec<(usize, String, String)>> {
    let s = sweep_of(py, definition_toml, base_dir)?;
    Ok(s.cases
        .iter()
        .enumerate()
        .map(|(i, c)| match c {
            Ok(c) => (i, c.id.clone(), String::new()),
            Err((_, e)) => (i, String::new(), e.clone()),
        })
        .collect())
}

/// The ids of the cases committed in `out`.
#[pyfunction]
pub fn sweep_committed(out: PathBuf) -> Vec<String> {
    let mut v: Vec<String> = vtrack_sweep::exec::committed(&out).into_iter().collect();
    v.sort();
    v
}

/// Runs a sweep (or the cases `indices` of it) into `out` on `jobs` threads, each stepping
/// `lockstep` cases together; `write_tables` assembles cases.csv/parquet and the plots at
/// the end. Returns (run now, resumed, failed, stopped).
#[pyfunction]
#[pyo3(signature = (definition_toml, base_dir, out, jobs, indices=None, write_tables=true, lockstep=4))]
#[allow(clippy::too_many_arguments)]
pub fn sweep_run(
    py: Python<'_>,
    definition_toml: &str,
    base_dir: &str,
    out: PathBuf,
    jobs: usize,
    indices: Option<Vec<usize>>,
    write_tables: bool,
    lockstep: usize,
) -> PyResult<(usize, usize, usize, bool)> {
    let stop = Arc::new(AtomicBool::new(false));
    let options = Options {
        jobs: jobs.max(1),
        lockstep,
        indices,
        write_tables,
        stop: stop.clone(),
        ..Options::default()
    };
    options.check().or_raise(py)?;
    let s = sweep_of(py, definition_toml, base_dir)?;
    // Ctrl-C in Python raises the flag: the running cases finish and are committed, then the
    // KeyboardInterrupt is raised.
    let raised: std::sync::Mutex<Option<PyErr>> = std::sync::Mutex::new(None);
    let progress = |p: &Progress<'_>| {
        if !matches!(p, Progress::Cases(_)) {
            return;
        }
        if let Err(e) = Python::attach(|py| py.check_signals()) {
            stop.store(true, Ordering::SeqCst);
            if let Ok(mut r) = raised.lock() {
                r.get_or_insert(e);
            }
        }
    };
    let outcome = py.detach(|| sweep::run(&s, &out, &options, &progress));
    if let Some(e) = raised.into_inner().ok().flatten() {
        return Err(e);
    }
    let r = outcome.or_raise(py)?;
    Ok((r.status.done, r.status.resumed, r.status.failed, r.stopped))
}

/// Assembles cases.csv and cases.parquet in `out` from the committed cases.
#[pyfunction]
pub fn sweep_tables(
    py: Python<'_>,
    definition_toml: &str,
    base_dir: &str,
    out: PathBuf,
) -> PyResult<()> {
    let s = sweep_of(py, definition_toml, base_dir)?;
    vtrack_sweep::exec::write_tables(&s, &out)
        .map_err(vtrack_app::Error::usage)
        .or_raise(py)
}

/// A built-in sweep's definition as TOML.
#[pyfunction]
pub fn sweep_preset(py: Python<'_>, name: &str) -> PyResult<String> {
    sweep::preset(name).map(|d| d.to_toml()).or_raise(py)
}

/// The built-in sweeps: (name, description).
#[pyfunction]
pub fn sweep_presets() -> Vec<(&'static str, &'static str)> {
    sweep::presets()
}
