//! vtrack-app: every workflow a user runs, written once, between the domain crates (core, io,
//! impact, sweep, wayside) and the front ends (the `vtrack` CLI, the Python package). Typed,
//! checked options in; files written through `vtrack-io`; a report out whose `Display` is what
//! the CLI prints; progress through a callback; one [`Error`] that the CLI maps to an exit
//! code and Python to an exception.
//!
//! - [`run`]: a run of the full model into a folder (tables, detector zones, rail profile,
//!   plots and report, summary last), streamed or from memory;
//! - [`post`]: a finished run's spectrum of any channel, several runs compared;
//! - [`sweep`]: parametric studies, resumable, sharded and merged;
//! - [`kam`]: KAM fitted on a sweep, predicted for one case or a batch, compared with a run;
//! - [`wayside`]: detector records sized and alarmed, compared with KAM, synthesised;
//! - [`track`]: the track at rest: receptance, decay rate, hammer blow, natural modes;
//! - [`flat`]: a flat's depth by every relation of the literature;
//! - [`report`]: the plots (SVG, PNG) and pages every workflow draws.

pub mod error;
pub mod flat;
pub mod fleet;
pub mod kam;
pub mod post;
pub mod profile;
pub mod progress;
pub mod report;
pub mod run;
pub mod sweep;
pub mod track;
pub mod wayside;

pub use error::{Error, Kind, Result, Spelling};
pub use progress::{OnProgress, Progress, SILENT};
