//! Wayside sizing from Python (`vtrack.size_flats`): the records as CSV bytes (a DataFrame's),
//! read by the same reader as the CLI, sized by `vtrack_app::wayside::size::size_rows`.

use crate::errors::OrRaise;
use pyo3::prelude::*;
use std::path::PathBuf;
use vtrack_app::wayside::size::{size_rows, SizeOptions, RESULT_COLUMNS, RESULT_IS_NUMBER};
use vtrack_app::wayside::RecordsOptions;

/// The sized rows as columns: (result column names, the numeric ones by name, the text ones
/// by name, each row's error or "", what sized them). Column order is `sized.csv`'s.
#[allow(clippy::type_complexity)]
#[pyfunction]
#[pyo3(signature = (records_csv, columns="", relation="chord", radius_m=0.46, load_kn=100.0, track_uncertainty=0.10, measurement_uncertainty=0.05, model_uncertainty=None, rules="fra,trafikverket,ratio3", table=None, calibration=None))]
#[allow(clippy::too_many_arguments)]
pub fn size_flats(
    py: Python<'_>,
    records_csv: &[u8],
    columns: &str,
    relation: &str,
    radius_m: f64,
    load_kn: f64,
    track_uncertainty: f64,
    measurement_uncertainty: f64,
    model_uncertainty: Option<f64>,
    rules: &str,
    table: Option<PathBuf>,
    calibration: Option<PathBuf>,
) -> PyResult<(
    Vec<&'static str>,
    Vec<(&'static str, Vec<f64>)>,
    Vec<(&'static str, Vec<String>)>,
    Vec<String>,
    String,
)> {
    let o = SizeOptions {
        records: RecordsOptions {
            columns: columns.to_string(),
            radius_m,
            load_kn,
            relation: relation.to_string(),
            calibration,
            ..RecordsOptions::default()
        },
        rules: rules.to_string(),
        track_uncertainty,
        measurement_uncertainty,
        model_uncertainty,
        table,
    };
    let sized = py.detach(|| size_rows(&o, records_csv)).or_raise(py)?;
    let n = sized.rows.len();
    let mut nums: Vec<(&'static str, Vec<f64>)> = Vec::new();
    let mut texts: Vec<(&'static str, Vec<String>)> = Vec::new();
    let mut errors = Vec::with_capacity(n);
    for (name, numeric) in RESULT_COLUMNS.iter().zip(RESULT_IS_NUMBER) {
        if numeric {
            nums.push((name, Vec::with_capacity(n)));
        } else {
            texts.push((name, Vec::with_capacity(n)));
        }
    }
    for row in &sized.rows {
        let (vals, strs): (Vec<f64>, Vec<String>) = match row {
            Ok(s) => {
                errors.push(String::new());
                (
                    s.numbers().to_vec(),
                    s.texts().iter().map(|t| t.to_string()).collect(),
                )
            }
            Err(e) => {
                errors.push(e.clone());
                let mut t = vec![String::new(); texts.len()];
                t[0] = "bad row".into();
                (vec![f64::NAN; nums.len()], t)
            }
        };
        for (c, v) in nums.iter_mut().zip(vals) {
            c.1.push(v);
        }
        for (c, v) in texts.iter_mut().zip(strs) {
            c.1.push(v);
        }
    }
    Ok((RESULT_COLUMNS.to_vec(), nums, texts, errors, sized.about))
}
