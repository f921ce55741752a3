//! Wayside detector records (seed chapter 4: ATLAS-LG on Lithuanian Railways; WILD in North
//! America and Europe): one row per wheel passage with its speed and peak vertical force.
//!
//! - [`units`]: the force, speed and length units detectors write (kN, N, kips, t-force;
//!   km/h, m/s, mph; mm, m, in);
//! - [`records`]: the record schema, the column mapping with units, streaming CSV reading with
//!   every bad row reported by line;
//! - [`rules`]: alarm rule sets with their sources (FRA Safety Advisory 2023-04, Trafikverket,
//!   a peak/mean ratio) and user thresholds;
//! - [`sizing`]: the inverse: the flat length (and depth) that explains a measured peak, with
//!   an interval, by KAM ([`vtrack_impact::Calibration`]); workshop limits on the sized flat;
//! - [`table`]: sizing on a full-model sweep table (monotone interpolation in flat length,
//!   linear in speed, its leave-one-out error measured);
//! - [`assessment`]: one record's sizing, alarms and workshop verdicts (every front end);
//! - [`stats`]: relative deviations, variance-ratio F-test, paired t-test, Bland–Altman;
//! - [`detector`]: measuring zones (shear-difference cribs, instrumented rail seats) as an
//!   observer of a run; [`synth`]: a labelled synthetic record set from full-model runs;
//! - [`fleet`]: every wheel's flat from all its passages, the stations' factors and drift;
//!   [`store`]: the fleet's passages and estimates in SQLite.

pub mod assessment;
pub mod detector;
pub mod fleet;
pub mod records;
pub mod rules;
pub mod sizing;
pub mod stats;
pub mod store;
pub mod synth;
pub mod table;
pub mod units;
