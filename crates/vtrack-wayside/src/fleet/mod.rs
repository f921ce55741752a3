//! A fleet, wheel by wheel: every wheel's flat from all its passages over the detectors, with
//! the probability that it exceeds a limit, the stations' factors and the detectors' drift
//! (the statistical design of `FLEET.md`).
//!
//! - [`time`]: passage times (ISO 8601 or seconds since 1970, UTC);
//! - [`history`]: records grouped by wheel (its id, or vehicle + axle + side with the leading
//!   end), ordered, cut by workshop events and a window;
//! - [`force`]: the dynamic force of a flat: KAM's, or a full-model sweep table's;
//! - [`estimate`](mod@estimate): the posterior over each wheel's flat length (no flat included), the station
//!   factors estimated jointly;
//! - [`drift`]: a CUSUM per station on its round wheels' readings;
//! - [`assess`](mod@assess): the estimate, the drift watch, and the estimate without a drifting
//!   detector's passages;
//! - [`synth`]: a synthetic fleet whose truth comes from full-model tables per station.

pub mod assess;
pub mod drift;
pub mod estimate;
pub mod force;
pub mod history;
pub mod synth;
pub mod time;

pub use assess::{assess, Assessment};
pub use estimate::{
    estimate, Exclusion, Fleet, FleetOptions, Method, StationFactor, WheelEstimate,
};
pub use force::SweepTable;
pub use history::{histories, Event, EventKind, History, Identity, Passage};
