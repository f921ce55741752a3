//! Helpers shared by the integration tests.

use vtrack_core::{observer::Silent, Config, RunError, RunOptions, RunResults};

/// Validates a configuration (panicking on an invalid one: a test bug) and runs it through
/// the one run entry, `vtrack_core::simulate`.
#[allow(dead_code)]
pub fn simulate(c: &Config, label: Option<&str>) -> Result<RunResults, RunError> {
    let valid = c
        .validate()
        .unwrap_or_else(|e| panic!("test configuration invalid: {e}"));
    let options = RunOptions {
        label: label.map(str::to_string),
        ..RunOptions::default()
    };
    vtrack_core::simulate(&valid, &options, &mut Silent)
}
