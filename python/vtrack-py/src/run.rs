//! Runs from Python: `vtrack_app::run::simulate` without the GIL, Ctrl-C looked for every few
//! thousand steps, the results kept in memory and written by `vtrack_app::run::save` (the
//! files of `vtrack run`).

use crate::config::case;
use crate::conv::{json, le_bytes};
use crate::errors::OrRaise;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};
use std::path::PathBuf;
use vtrack_app::run::{save, simulate, Finished};
use vtrack_core::results::SERIES_COLUMNS;
use vtrack_core::{Flow, Observer, Record, Step};
use vtrack_io::run_dir::TableFormat;

/// Stops a run when Python has a pending signal (Ctrl-C): every `CHECK_EVERY` steps the
/// observer takes the GIL for a moment and asks.
struct Interrupt {
    /// The exception the signal handler raised (KeyboardInterrupt), re-raised after the run.
    raised: Option<PyErr>,
}

const CHECK_EVERY: usize = 4096;

impl Observer for Interrupt {
    fn observe(&mut self, s: &Step<'_>) -> Flow {
        if s.index.is_multiple_of(CHECK_EVERY) && s.index > 0 {
            if let Err(e) = Python::attach(|py| py.check_signals()) {
                self.raised = Some(e);
                return Flow::Stop;
            }
        }
        Flow::Continue
    }
}

/// A finished run: its summary, tables and files.
#[pyclass(module = "vtrack._vtrack")]
pub struct RunHandle {
    run: Finished,
}

#[pymethods]
impl RunHandle {
    /// The summary as JSON (the CLI's summary.json).
    fn summary_json(&self) -> PyResult<String> {
        json(&self.run.results.summary)
    }

    /// The time series: (column names, rows, little-endian f64 bytes, row-major).
    fn timeseries<'py>(&self, py: Python<'py>) -> (Vec<&'static str>, usize, Bound<'py, PyBytes>) {
        let rows = &self.run.results.series.rows;
        let bytes = le_bytes(py, rows.iter().flat_map(|r| r.iter().copied()));
        (SERIES_COLUMNS.to_vec(), rows.len(), bytes)
    }

    /// The pad forces: (times as f64 bytes, sleepers, forces as f64 bytes, row-major, and
    /// with a travelling window each row's first track sleeper as f64 bytes, else empty).
    #[allow(clippy::type_complexity)]
    fn pad_forces<'py>(
        &self,
        py: Python<'py>,
    ) -> (
        Bound<'py, PyBytes>,
        usize,
        Bound<'py, PyBytes>,
        Bound<'py, PyBytes>,
    ) {
        let r = &self.run.results;
        (
            le_bytes(py, r.pad_times.iter().copied()),
            r.sleeper_count,
            le_bytes(py, r.pad_forces.iter().copied()),
            le_bytes(py, r.pad_first_sleeper.iter().map(|&j| j as f64)),
        )
    }

    /// Writes the run into `dir` as `vtrack run` does (the same files); returns their names.
    fn save(&self, py: Python<'_>, dir: PathBuf, format: &str) -> PyResult<Vec<String>> {
        let format: TableFormat = format.parse().map_err(PyValueError::new_err)?;
        let r = &self.run;
        py.detach(|| save(r, &dir, format)).or_raise(py)
    }
}

/// Runs a case (a preset, a TOML file or a dict, with `set` overrides) without the GIL.
/// `record`: "full" (tables) or "summary".
#[pyfunction]
#[pyo3(signature = (source, set=None, record="full", label=None))]
pub fn run(
    py: Python<'_>,
    source: &Bound<'_, PyAny>,
    set: Option<&Bound<'_, PyDict>>,
    record: &str,
    label: Option<String>,
) -> PyResult<RunHandle> {
    let record = match record {
        "full" => Record::Full,
        "summary" => Record::Summary,
        other => {
            return Err(PyValueError::new_err(format!(
                "outputs = {other:?}: allowed \"full\" or \"summary\""
            )))
        }
    };
    let c = case(py, source, set, label)?;
    let mut interrupt = Interrupt { raised: None };
    let outcome = py.detach(|| simulate(&c, record, None, &mut interrupt));
    if let Some(e) = interrupt.raised {
        // The KeyboardInterrupt that stopped the run.
        return Err(e);
    }
    Ok(RunHandle {
        run: outcome.or_raise(py)?,
    })
}
