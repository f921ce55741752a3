//! `vtrack._vtrack`: the Python extension. It only converts: every call goes to the one
//! workflow of `vtrack-app` that the CLI also calls (configurations by dotted path, runs and
//! their folders, sweeps, KAM, wayside sizing). Bindings are split by domain — [`config`],
//! [`run`], [`sweep`], [`impact`], [`wayside`], [`fleet`], [`errors`] — with the conversions in [`conv`].
//! Runs release the GIL and look for Ctrl-C every few thousand steps.

mod config;
mod conv;
mod errors;
mod fleet;
mod impact;
mod run;
mod sweep;
mod wayside;

use pyo3::prelude::*;

#[pymodule]
fn _vtrack(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<run::RunHandle>()?;
    m.add_function(wrap_pyfunction!(config::presets, m)?)?;
    m.add_function(wrap_pyfunction!(config::validate, m)?)?;
    m.add_function(wrap_pyfunction!(config::config_toml, m)?)?;
    m.add_function(wrap_pyfunction!(run::run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_definition, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_plan, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_committed, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_run, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_tables, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_preset, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep_presets, m)?)?;
    m.add_function(wrap_pyfunction!(impact::kam, m)?)?;
    m.add_function(wrap_pyfunction!(wayside::size_flats, m)?)?;
    m.add_function(wrap_pyfunction!(fleet::fleet_ingest, m)?)?;
    m.add_function(wrap_pyfunction!(fleet::fleet_wheels, m)?)?;
    m.add_function(wrap_pyfunction!(fleet::fleet_wheel, m)?)?;
    m.add_function(wrap_pyfunction!(fleet::fleet_stations, m)?)?;
    Ok(())
}
