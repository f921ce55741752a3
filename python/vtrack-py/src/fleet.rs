//! The fleet from Python (`vtrack.fleet`): ingest into the store, the ranked wheels, one
//! wheel, the stations — each the `vtrack_app::fleet` workflow the CLI calls; tables come back
//! as the CSV text of the CLI's files, which `vtrack.fleet` reads into DataFrames.

use crate::errors::OrRaise;
use pyo3::prelude::*;
use std::path::PathBuf;
use vtrack_app::fleet::{self, EstimateSettings, IngestOptions, MethodFiles, WheelsQuery};
use vtrack_wayside::fleet::FleetOptions;
use vtrack_wayside::store::Store;

#[allow(clippy::too_many_arguments)]
fn options(
    py: Python<'_>,
    window_days: f64,
    coverage: f64,
    noise: f64,
    method_error: Option<f64>,
    limit_mm: f64,
    reference_station: Option<String>,
    error_band_kmh: f64,
    relation: &str,
) -> PyResult<FleetOptions> {
    EstimateSettings {
        window_days,
        coverage,
        noise,
        method_error,
        limit_mm,
        reference_station,
        error_band_kmh,
        relation: relation.to_string(),
    }
    .options()
    .or_raise(py)
}

/// Records files into the store (one transaction), then every wheel's estimate: (the report
/// as the CLI prints it, per file (file, rows, added, repeated, bad)).
#[allow(clippy::type_complexity)]
#[pyfunction]
#[pyo3(signature = (files, db, events=None, columns="", strict=false, radius_m=0.46, load_kn=100.0, axles=4, estimate=true, table=None, calibration=None, window_days=90.0, coverage=0.75, noise=0.02, method_error=None, limit_mm=63.5, reference_station=None, error_band_kmh=20.0, relation="chord"))]
#[allow(clippy::too_many_arguments)]
pub fn fleet_ingest(
    py: Python<'_>,
    files: Vec<PathBuf>,
    db: PathBuf,
    events: Option<PathBuf>,
    columns: &str,
    strict: bool,
    radius_m: f64,
    load_kn: f64,
    axles: u32,
    estimate: bool,
    table: Option<PathBuf>,
    calibration: Option<PathBuf>,
    window_days: f64,
    coverage: f64,
    noise: f64,
    method_error: Option<f64>,
    limit_mm: f64,
    reference_station: Option<String>,
    error_band_kmh: f64,
    relation: &str,
) -> PyResult<(String, Vec<(String, u64, u64, u64, u64)>)> {
    let fleet = options(
        py,
        window_days,
        coverage,
        noise,
        method_error,
        limit_mm,
        reference_station,
        error_band_kmh,
        relation,
    )?;
    let o = IngestOptions {
        files,
        db,
        events,
        columns: columns.to_string(),
        strict,
        radius_m,
        load_kn,
        axles,
        estimate,
        fleet,
        method: MethodFiles { calibration, table },
    };
    let r = py
        .detach(|| fleet::ingest(&o, vtrack_app::SILENT))
        .or_raise(py)?;
    let files = r
        .files
        .iter()
        .map(|f| {
            let i = &f.ingested;
            (
                f.file.display().to_string(),
                i.rows + f.bad_count,
                i.added,
                i.repeated,
                f.bad_count,
            )
        })
        .collect();
    Ok((r.to_string(), files))
}

fn open(py: Python<'_>, db: &std::path::Path) -> PyResult<Store> {
    Store::open_read_only(db)
        .map_err(|e| vtrack_app::Error::invalid(e.to_string()))
        .or_raise(py)
}

/// The ranked wheels: (wheels.csv text, how many match in all).
#[pyfunction]
#[pyo3(signature = (db, order="p_cfr", station=None, vehicle=None, rule=None, min_p_flat=0.0, limit=100_000, offset=0))]
#[allow(clippy::too_many_arguments)]
pub fn fleet_wheels(
    py: Python<'_>,
    db: PathBuf,
    order: &str,
    station: Option<String>,
    vehicle: Option<String>,
    rule: Option<String>,
    min_p_flat: f64,
    limit: usize,
    offset: usize,
) -> PyResult<(String, usize)> {
    let store = open(py, &db)?;
    let q = WheelsQuery {
        order: order.to_string(),
        station,
        vehicle,
        rule,
        min_p_flat,
        limit,
        offset,
    };
    let (rows, total) = fleet::wheels(&store, &q).or_raise(py)?;
    Ok((fleet::wheels_csv(&rows), total))
}

/// One wheel: (its summary as the CLI prints it, passages.csv text, estimate.csv text).
#[pyfunction]
#[pyo3(signature = (db, wheel, table=None, calibration=None, window_days=90.0, coverage=0.75, noise=0.02, method_error=None, limit_mm=63.5, error_band_kmh=20.0, relation="chord"))]
#[allow(clippy::too_many_arguments)]
pub fn fleet_wheel(
    py: Python<'_>,
    db: PathBuf,
    wheel: &str,
    table: Option<PathBuf>,
    calibration: Option<PathBuf>,
    window_days: f64,
    coverage: f64,
    noise: f64,
    method_error: Option<f64>,
    limit_mm: f64,
    error_band_kmh: f64,
    relation: &str,
) -> PyResult<(String, String, String)> {
    let store = open(py, &db)?;
    let o = options(
        py,
        window_days,
        coverage,
        noise,
        method_error,
        limit_mm,
        None,
        error_band_kmh,
        relation,
    )?;
    let d = fleet::wheel(&store, wheel, &o, &MethodFiles { calibration, table }).or_raise(py)?;
    let (passages, estimate) = fleet::wheel_csvs(&d);
    Ok((d.to_string(), passages, estimate))
}

/// The stations: (stations.csv text, station_days.csv text).
#[pyfunction]
pub fn fleet_stations(py: Python<'_>, db: PathBuf) -> PyResult<(String, String)> {
    let store = open(py, &db)?;
    let st = fleet::stations(&store).or_raise(py)?;
    Ok(fleet::stations_csvs(&st))
}
