//! `vtrack._vtrack`: the Python extension. Thin: every call goes through the same doors as the
//! CLI (configuration by dotted path in `vtrack_core::config::path`, the one run entry
//! `vtrack_core::simulate`, the sweep engine of `vtrack-sweep`, the files of `vtrack-io`).
//! Configurations cross the boundary as JSON text (plain dicts on the Python side), tables as
//! little-endian f64 bytes that numpy views without a copy per element. Runs release the GIL
//! and look for Ctrl-C every few thousand steps.

use pyo3::create_exception;
use pyo3::exceptions::{PyException, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyList};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use vtrack_core::config::{path, Config, ConfigError};
use vtrack_core::results::{RunResults, SERIES_COLUMNS};
use vtrack_core::{Flow, Observer, Record, RunError, RunOptions, Step};

create_exception!(
    _vtrack,
    VtrackError,
    PyException,
    "Base of vtrack's errors."
);
create_exception!(
    _vtrack,
    ConfigError_,
    VtrackError,
    "An invalid configuration: .fields lists each field's path, value, allowed range and unit."
);
create_exception!(
    _vtrack,
    DivergedError,
    VtrackError,
    "The run diverged or could not be set up: the message gives the time, the state and a hint."
);

/// A ConfigError with `.fields`: a list of dicts (path, value, allowed, unit, reason).
fn config_error(py: Python<'_>, e: &ConfigError) -> PyErr {
    let err = ConfigError_::new_err(e.to_string().trim_end().to_string());
    let fields = PyList::empty(py);
    for f in &e.0 {
        let d = PyDict::new(py);
        let _ = d.set_item("path", &f.path);
        let _ = d.set_item("value", &f.value);
        let _ = d.set_item("allowed", &f.allowed);
        let _ = d.set_item("unit", &f.unit);
        let _ = d.set_item("reason", f.reason.clone());
        let _ = fields.append(d);
    }
    let _ = err.value(py).setattr("fields", fields);
    err
}

fn io_error(py: Python<'_>, e: vtrack_io::Error) -> PyErr {
    match e {
        vtrack_io::Error::Config(c) => config_error(py, &c),
        other if other.is_invalid_input() => {
            let err = ConfigError_::new_err(other.to_string());
            let _ = err.value(py).setattr("fields", PyList::empty(py));
            err
        }
        other => PyValueError::new_err(other.to_string()),
    }
}

/// The names and descriptions of the built-in cases.
#[pyfunction]
fn presets() -> Vec<(String, String)> {
    vtrack_core::presets::PRESETS
        .iter()
        .map(|p| (p.name.to_string(), p.description.to_string()))
        .collect()
}

/// A preset's configuration as JSON.
#[pyfunction]
fn preset_json(py: Python<'_>, name: &str) -> PyResult<String> {
    let cfg = vtrack_io::load::preset_config(name).map_err(|e| io_error(py, e))?;
    serde_json::to_string(&cfg).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// A configuration from JSON (a dict's) with `path = value` overrides (JSON values), read
/// through the same dotted paths as `--set`, with its side files read from `base_dir`.
fn configure(
    py: Python<'_>,
    config_json: &str,
    sets_json: &str,
    base_dir: &str,
) -> PyResult<Config> {
    let bad = |e: serde_json::Error| PyValueError::new_err(format!("not JSON: {e}"));
    let json: serde_json::Value = serde_json::from_str(config_json).map_err(bad)?;
    let sets: Vec<(String, serde_json::Value)> = serde_json::from_str(sets_json).map_err(bad)?;
    let mut root = serde_value::to_value(json).map_err(|e| PyValueError::new_err(e.to_string()))?;
    for (k, v) in sets {
        let v = serde_value::to_value(v).map_err(|e| PyValueError::new_err(e.to_string()))?;
        path::set_in(&mut root, &k, v).map_err(|e| config_error(py, &e))?;
    }
    let mut cfg = path::from_value(root).map_err(|e| config_error(py, &e))?;
    vtrack_io::load::read_side_files(&mut cfg, Path::new(base_dir)).map_err(|e| io_error(py, e))?;
    Ok(cfg)
}

/// Checks a configuration; returns it as JSON (canonical, every field) or raises ConfigError.
#[pyfunction]
fn validate_json(
    py: Python<'_>,
    config_json: &str,
    sets_json: &str,
    base_dir: &str,
) -> PyResult<String> {
    let cfg = configure(py, config_json, sets_json, base_dir)?;
    let valid = cfg.validate().map_err(|e| config_error(py, &e))?;
    serde_json::to_string(valid.config()).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The commented TOML of a configuration (what `vtrack config` prints).
#[pyfunction]
fn config_toml(py: Python<'_>, config_json: &str, title: &str) -> PyResult<String> {
    let cfg = configure(py, config_json, "[]", ".")?;
    Ok(vtrack_io::load::commented_toml(&cfg, title))
}

/// Stops a run when Python has a pending signal (Ctrl-C): every CHECK_EVERY steps the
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
struct RunHandle {
    results: RunResults,
    config_toml: String,
}

#[pymethods]
impl RunHandle {
    /// The summary as JSON (the CLI's summary.json).
    fn summary_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.results.summary)
            .map_err(|e| PyValueError::new_err(e.to_string()))
    }

    /// The time series: (column names, rows, little-endian f64 bytes, row-major).
    fn timeseries<'py>(&self, py: Python<'py>) -> (Vec<&'static str>, usize, Bound<'py, PyBytes>) {
        let rows = &self.results.series.rows;
        let mut bytes = Vec::with_capacity(rows.len() * SERIES_COLUMNS.len() * 8);
        for r in rows {
            for v in r {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
        (
            SERIES_COLUMNS.to_vec(),
            rows.len(),
            PyBytes::new(py, &bytes),
        )
    }

    /// The pad forces: (times as f64 bytes, sleepers, forces as f64 bytes, row-major).
    fn pad_forces<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyBytes>, usize, Bound<'py, PyBytes>) {
        let r = &self.results;
        let le = |v: &[f64]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
        (
            PyBytes::new(py, &le(&r.pad_times)),
            r.sleeper_count,
            PyBytes::new(py, &le(&r.pad_forces)),
        )
    }

    /// Writes the run's data files into `dir` as `vtrack run` does (tables, sleepers, spectra,
    /// config.toml, summary.json last; the plots are the CLI's: `vtrack plot DIR` draws them).
    fn save(&self, py: Python<'_>, dir: PathBuf, format: &str) -> PyResult<Vec<String>> {
        let format: vtrack_io::run_dir::TableFormat =
            format.parse().map_err(PyValueError::new_err)?;
        let r = &self.results;
        let toml = &self.config_toml;
        py.detach(|| {
            vtrack_io::run_dir::begin(&dir)
                .and_then(|_| vtrack_io::run_dir::write_results(&dir, r, toml, format))
        })
        .map_err(|e| io_error(py, e))
    }
}

/// Runs a configuration (JSON, with overrides) through `vtrack_core::simulate` without the
/// GIL. `record`: "full" (tables) or "summary".
#[pyfunction]
#[pyo3(signature = (config_json, sets_json, base_dir, record, label=None))]
fn run(
    py: Python<'_>,
    config_json: &str,
    sets_json: &str,
    base_dir: &str,
    record: &str,
    label: Option<String>,
) -> PyResult<RunHandle> {
    let cfg = configure(py, config_json, sets_json, base_dir)?;
    let valid = cfg.validate().map_err(|e| config_error(py, &e))?;
    let record = match record {
        "full" => Record::Full,
        "summary" => Record::Summary,
        other => {
            return Err(PyValueError::new_err(format!(
                "outputs = {other:?}: allowed \"full\" or \"summary\""
            )))
        }
    };
    let stop = Arc::new(AtomicBool::new(false));
    let options = RunOptions {
        stop: Some(stop.clone()),
        record,
        label: label.clone(),
    };
    let mut interrupt = Interrupt { raised: None };
    let outcome = py.detach(|| vtrack_core::simulate(&valid, &options, &mut interrupt));
    if let Some(e) = interrupt.raised {
        // The KeyboardInterrupt that stopped the run.
        return Err(e);
    }
    let results = outcome.map_err(|e: RunError| DivergedError::new_err(e.to_string()))?;
    let config_toml =
        vtrack_io::load::commented_toml(&valid, label.as_deref().unwrap_or("from Python"));
    Ok(RunHandle {
        results,
        config_toml,
    })
}

/// The sweep of a definition (TOML text) whose `config` is relative to `base_dir`.
fn sweep_of(
    py: Python<'_>,
    definition_toml: &str,
    base_dir: &str,
) -> PyResult<vtrack_sweep::Sweep> {
    let d = vtrack_sweep::Definition::from_toml(definition_toml, "sweep")
        .map_err(PyValueError::new_err)?;
    vtrack_sweep::Sweep::load(d, Path::new(base_dir)).map_err(|e| io_error(py, e))
}

/// The plan of a sweep: (index, id, error) per case (error empty for a valid case).
#[pyfunction]
fn sweep_plan(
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
fn sweep_committed(out: PathBuf) -> Vec<String> {
    let mut v: Vec<String> = vtrack_sweep::exec::committed(&out).into_iter().collect();
    v.sort();
    v
}

/// Runs a sweep (or the cases `indices` of it) into `out` on `jobs` threads without the GIL,
/// each thread stepping `lockstep` cases together (1: one at a time; the same results);
/// `write_tables` assembles cases.csv/parquet at the end. Returns (run now, resumed, failed,
/// stopped).
#[pyfunction]
#[pyo3(signature = (definition_toml, base_dir, out, jobs, indices=None, write_tables=true, lockstep=4))]
#[allow(clippy::too_many_arguments)]
fn sweep_run(
    py: Python<'_>,
    definition_toml: &str,
    base_dir: &str,
    out: PathBuf,
    jobs: usize,
    indices: Option<Vec<usize>>,
    write_tables: bool,
    lockstep: usize,
) -> PyResult<(usize, usize, usize, bool)> {
    if lockstep == 0 {
        return Err(PyValueError::new_err(
            "lockstep = 0: allowed 1 or more (cases a thread steps together; 1 = one at a time)",
        ));
    }
    let s = sweep_of(py, definition_toml, base_dir)?;
    let stop = Arc::new(AtomicBool::new(false));
    let options = vtrack_sweep::Options {
        jobs: jobs.max(1),
        indices,
        write_tables,
        lockstep,
        stop: stop.clone(),
        ..vtrack_sweep::Options::default()
    };
    // Ctrl-C in Python raises the flag: the running cases finish and are committed, then the
    // KeyboardInterrupt is raised.
    let raised: std::sync::Mutex<Option<PyErr>> = std::sync::Mutex::new(None);
    let progress = |_: &vtrack_sweep::Status| {
        if let Err(e) = Python::attach(|py| py.check_signals()) {
            stop.store(true, Ordering::SeqCst);
            if let Ok(mut r) = raised.lock() {
                r.get_or_insert(e);
            }
        }
    };
    let outcome = py
        .detach(|| vtrack_sweep::run(&s, &out, &options, &progress))
        .map_err(PyValueError::new_err)?;
    if let Some(e) = raised.into_inner().ok().flatten() {
        return Err(e);
    }
    let st = outcome.status;
    Ok((st.done, st.resumed, st.failed, outcome.stopped))
}

/// Assembles cases.csv and cases.parquet in `out` from the committed cases.
#[pyfunction]
fn sweep_tables(
    py: Python<'_>,
    definition_toml: &str,
    base_dir: &str,
    out: PathBuf,
) -> PyResult<()> {
    let s = sweep_of(py, definition_toml, base_dir)?;
    vtrack_sweep::exec::write_tables(&s, &out).map_err(PyValueError::new_err)
}

/// A built-in sweep's definition as TOML.
#[pyfunction]
fn sweep_preset(name: &str) -> PyResult<String> {
    vtrack_sweep::definition::preset(name)
        .map(|d| d.to_toml())
        .ok_or_else(|| PyValueError::new_err(format!("unknown sweep preset '{name}'")))
}

/// KAM for a batch of cases (SI in, SI out): F_max above static, ξ_C, n1, n2, L0, duration,
/// and whether each case lies in the calibration's domain; the domain's description last.
#[pyfunction]
#[pyo3(signature = (speed, flat_length, flat_depth, wheel_radius, static_load, psi, calibration_toml=None))]
#[allow(clippy::type_complexity)]
fn kam_batch(
    speed: Vec<f64>,
    flat_length: Vec<f64>,
    flat_depth: Vec<f64>,
    wheel_radius: Vec<f64>,
    static_load: Vec<f64>,
    psi: Vec<f64>,
    calibration_toml: Option<&str>,
) -> PyResult<(Vec<[f64; 6]>, Vec<bool>, String)> {
    let n = speed.len();
    if [
        flat_length.len(),
        flat_depth.len(),
        wheel_radius.len(),
        static_load.len(),
        psi.len(),
    ]
    .iter()
    .any(|&m| m != n)
    {
        return Err(PyValueError::new_err(
            "every input needs one value per case",
        ));
    }
    let cal = match calibration_toml {
        Some(t) => vtrack_impact::Calibration::from_toml(t).map_err(PyValueError::new_err)?,
        None => vtrack_impact::Calibration::reference(),
    };
    let mut out = Vec::with_capacity(n);
    let mut inside = Vec::with_capacity(n);
    for i in 0..n {
        let c = vtrack_impact::ImpactInput {
            speed: speed[i],
            flat_length: flat_length[i],
            flat_depth: flat_depth[i],
            wheel_radius: wheel_radius[i],
            static_load: static_load[i],
            psi: psi[i],
        };
        let k = cal.curve(&c);
        out.push([k.f_max, k.xi_c, k.n1, k.n2, k.l0, k.duration(c.speed)]);
        inside.push(cal.domain.violations(&c).is_empty());
    }
    Ok((out, inside, cal.domain.describe()))
}

/// The record schema's fields under a column mapping `field=column[:unit],...`: numeric
/// (field, column, factor to SI, required) in schema order, and text (field, column).
#[pyfunction]
#[allow(clippy::type_complexity)]
fn wayside_fields(
    spec: &str,
) -> PyResult<(
    Vec<(&'static str, String, f64, bool)>,
    Vec<(&'static str, String)>,
)> {
    let m = vtrack_wayside::records::Mapping::parse(spec).map_err(PyValueError::new_err)?;
    Ok((m.numeric(), m.texts()))
}

/// Wayside records assessed (the CLI's `vtrack wayside size`, row for row): `numbers` are the
/// schema's numeric fields in SI in `wayside_fields` order (NaN = missing), `texts` the text
/// fields (or empty). Returns text columns (status, sized_by, cfr_215_103f, rule_1520_depth,
/// measured_cfr_215_103f, measured_1520_depth, alarms, error), number columns (static_kn,
/// dynamic_kn, flat_length_lo_mm, flat_length_mm, flat_length_hi_mm, flat_depth_mm) and a
/// description of what sized them.
#[pyfunction]
#[pyo3(signature = (numbers, texts, relation="chord", radius=0.46, load=100e3, track=0.1, measurement=0.05, model=None, rules=None, rule_tomls=None, calibration_toml=None, table_csv=None))]
#[allow(clippy::too_many_arguments, clippy::type_complexity)]
fn wayside_size(
    numbers: Vec<Vec<f64>>,
    texts: Vec<Vec<String>>,
    relation: &str,
    radius: f64,
    load: f64,
    track: f64,
    measurement: f64,
    model: Option<f64>,
    rules: Option<Vec<String>>,
    rule_tomls: Option<Vec<(String, String)>>,
    calibration_toml: Option<&str>,
    table_csv: Option<(String, String)>,
) -> PyResult<(Vec<Vec<String>>, Vec<Vec<f64>>, String)> {
    use vtrack_wayside::records::Record;
    use vtrack_wayside::sizing::{Relation, Sizer, Status, Uncertainty};
    let bad = |m: String| PyValueError::new_err(m);
    let n = numbers.first().map_or(0, Vec::len);
    if numbers.len() != 8 || numbers.iter().any(|c| c.len() != n) {
        return Err(bad(
            "numbers: 8 columns (wayside_fields order) of one length".into(),
        ));
    }
    if texts.iter().any(|c| !c.is_empty() && c.len() != n) {
        return Err(bad(
            "texts: each column empty or one value per record".into()
        ));
    }
    let relation = Relation::parse(relation).map_err(bad)?;
    if !(radius.is_finite() && (0.2..=1.0).contains(&radius)) {
        return Err(bad(format!("radius_m = {radius}: allowed 0.2–1.0 m")));
    }
    if !(load.is_finite() && load > 0.0) {
        return Err(bad(format!("load_kn = {}: must be positive", load * 1e-3)));
    }
    let cal = match calibration_toml {
        Some(t) => vtrack_impact::Calibration::from_toml(t).map_err(bad)?,
        None => vtrack_impact::Calibration::reference(),
    };
    let model = model.unwrap_or(cal.quality.rms_rel);
    for (name, u) in [
        ("track_uncertainty", track),
        ("measurement_uncertainty", measurement),
        ("model_uncertainty", model),
    ] {
        if !(u.is_finite() && (0.0..0.9).contains(&u)) {
            return Err(bad(format!("{name} = {u}: allowed [0, 0.9)")));
        }
    }
    let mut rule_list = Vec::new();
    for r in rules.unwrap_or_default() {
        rule_list.extend(vtrack_wayside::rules::builtin(&r).map_err(bad)?);
    }
    for (what, text) in rule_tomls.unwrap_or_default() {
        rule_list.extend(vtrack_wayside::rules::from_toml(&text, &what).map_err(bad)?);
    }
    let table = match &table_csv {
        None => None,
        Some((what, text)) => {
            Some(vtrack_wayside::table::ForceTables::from_csv(text, relation, what).map_err(bad)?)
        }
    };
    let sizer = Sizer {
        cal: &cal,
        relation,
        uncertainty: Uncertainty {
            track,
            measurement,
            model,
        },
        default_radius: radius,
        default_static: load,
        table: table.as_ref(),
    };
    let mut tx: Vec<Vec<String>> = (0..8).map(|_| Vec::with_capacity(n)).collect();
    let mut nx: Vec<Vec<f64>> = (0..6).map(|_| Vec::with_capacity(n)).collect();
    let opt = |x: f64| (!x.is_nan()).then_some(x);
    let text = |k: usize, i: usize| {
        texts
            .get(k)
            .and_then(|c| c.get(i))
            .cloned()
            .unwrap_or_default()
    };
    for i in 0..n {
        let col = |k: usize| numbers[k][i];
        let rec = Record {
            line: i as u64 + 1,
            station: text(0, i),
            time: text(1, i),
            train: text(2, i),
            vehicle: text(3, i),
            axle: text(4, i),
            side: text(5, i),
            speed: col(0),
            peak: col(1),
            static_force: opt(col(2)),
            diameter: opt(col(3)),
            flat_length: opt(col(4)),
            flat_depth: opt(col(5)),
            flat2_length: opt(col(6)),
            seen: opt(col(7)).map(|x| x != 0.0),
        };
        let missing = if rec.speed.is_nan() {
            Some("speed is missing".to_string())
        } else if rec.peak.is_nan() {
            Some("peak is missing".to_string())
        } else {
            rec.check().err()
        };
        if let Some(e) = missing {
            for (k, c) in tx.iter_mut().enumerate() {
                c.push(match k {
                    0 => "bad row".into(),
                    7 => e.clone(),
                    _ => String::new(),
                });
            }
            nx.iter_mut().for_each(|c| c.push(f64::NAN));
            continue;
        }
        let a = vtrack_wayside::assessment::assess(&sizer, &rule_list, &rec);
        let z = &a.sizing;
        let sized = matches!(z.status, Status::Sized { .. });
        let [lo, best, hi] = z.status.lengths().map(|l| l.unwrap_or(f64::NAN));
        let names: Vec<&str> = a
            .alarms
            .iter()
            .map(|&k| rule_list[k].name.as_str())
            .collect();
        let cells = [
            z.status.name().to_string(),
            if sized { z.source.name() } else { "" }.to_string(),
            if sized { z.limits[0].name() } else { "" }.to_string(),
            if sized { z.limits[1].name() } else { "" }.to_string(),
            a.measured_cfr_text().to_string(),
            a.measured_depth_text().to_string(),
            names.join(";"),
            String::new(),
        ];
        for (c, v) in tx.iter_mut().zip(cells) {
            c.push(v);
        }
        let nums = [
            z.static_load * 1e-3,
            z.dynamic * 1e-3,
            lo * 1e3,
            best * 1e3,
            hi * 1e3,
            z.depth.map_or(f64::NAN, |d| d.0 * 1e3),
        ];
        for (c, v) in nx.iter_mut().zip(nums) {
            c.push(v);
        }
    }
    let mut about = format!(
        "KAM ({:?}, {}; valid for {}); uncertainties: position s(V) 0.8–7.3 %, track {:.0} %, measurement {:.0} %, model {:.1} %",
        cal.reading,
        cal.track,
        cal.domain.describe(),
        100.0 * track,
        100.0 * measurement,
        100.0 * model
    );
    if let Some(t) = &table {
        about.push_str(&format!(
            "; full-model table {} where it covers: {}",
            t.source,
            t.describe().trim_end().replace('\n', "; ")
        ));
    }
    Ok((tx, nx, about))
}

#[pymodule]
fn _vtrack(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("VtrackError", py.get_type::<VtrackError>())?;
    m.add("ConfigError", py.get_type::<ConfigError_>())?;
    m.add("DivergedError", py.get_type::<DivergedError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<RunHandle>()?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_function(wrap_pyfunction!(preset_json, m)?)?;
    m.add_function(wrap_pyfunction!(validate_json, m)?)?;
    m.add_function(wrap_pyfunction!(config_toml, m)?)?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_plan, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_committed, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_tables, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_preset, m)?)?;
    m.add_function(wrap_pyfunction!(kam_batch, m)?)?;
    m.add_function(wrap_pyfunction!(wayside_fields, m)?)?;
    m.add_function(wrap_pyfunction!(wayside_size, m)?)?;
    Ok(())
}
