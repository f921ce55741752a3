//! vtrack-io: everything vtrack reads and writes, for every front end (CLI, sweeps, Python).
//!
//! - [`mod@load`]: a configuration from a preset or a TOML file, `--set` overrides (through the
//!   core's dotted paths) and CSV side files, validated; the commented TOML of `vtrack config`;
//! - [`points`]: the CSV side files (rail unevenness, measured treads);
//! - [`table`]: column tables as CSV and Parquet; [`csv_out`]: any table as valid CSV;
//! - [`stream`]: the time series and pad tables written while the run goes (bounded memory);
//! - [`run_dir`]: a run folder: checked before the run, every file written atomically, the
//!   summary last, and read back for `vtrack plot` and `vtrack compare`.
//!
//! Errors are one typed enum, [`Error`], that front ends map to exit codes by `match`.

pub mod csv_out;
pub mod error;
pub mod frame;
pub mod load;
pub mod points;
pub mod run_dir;
pub mod stream;
pub mod table;

pub use error::Error;
pub use load::{load, Loaded, Source};
