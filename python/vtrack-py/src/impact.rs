//! KAM from Python (`vtrack.kam`): many cases through `vtrack_app::kam::kam_cases`, checked
//! as `vtrack kam predict` checks them.

use crate::errors::OrRaise;
use pyo3::prelude::*;
use std::path::PathBuf;
use vtrack_app::kam::{kam_cases, CaseArgs, KAM_COLUMNS};

/// KAM for cases given as rows (speed km/h, flat length mm, depth mm or NaN for the
/// relation's, radius m, load kN, ψ rad): (column names, rows, the domain).
#[pyfunction]
#[pyo3(signature = (cases, relation="chord", calibration=None, extrapolate=false))]
#[allow(clippy::type_complexity)]
pub fn kam(
    py: Python<'_>,
    cases: Vec<CaseArgs>,
    relation: &str,
    calibration: Option<PathBuf>,
    extrapolate: bool,
) -> PyResult<(Vec<&'static str>, Vec<[f64; 12]>, String)> {
    let (rows, domain) =
        kam_cases(&cases, relation, calibration.as_deref(), extrapolate).or_raise(py)?;
    Ok((
        KAM_COLUMNS.to_vec(),
        rows.iter().map(|r| r.values()).collect(),
        domain,
    ))
}
