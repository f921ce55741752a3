//! vtrack-sweep: parametric studies. A [`Definition`] (base case, axes, sampling, run mode) is
//! expanded into cases ([`plan`]), each made a validated configuration ([`case`]: derived keys
//! such as the flat length with its depth relation, and the impact placed in the bay), run on
//! worker threads through the one run entry `vtrack_core::simulate`, committed atomically one
//! by one and resumable ([`exec`]), and gathered into one tidy table ([`table`]).

pub mod case;
pub mod definition;
pub mod exec;
pub mod plan;
pub mod record;
pub mod row;
pub mod table;

pub use case::DERIVED_KEYS;
pub use definition::{Definition, Mode, Sampling};
pub use exec::{merge, run, Options, Outcome, Status, Sweep};
