//! The fleet assessed: every wheel's estimate, the drift watch over the stations, and — when a
//! detector drifts — the estimate again without that station's passages from the day its drift
//! started (a detector out of calibration is not evidence about the wheels; its factor then
//! comes from the passages before the drift).

use super::drift::{self, DriftAlarm, DriftOptions, StationDay};
use super::estimate::{estimate, Exclusion, Fleet, FleetOptions, Method};
use super::history::{History, Passage};

/// The fleet's estimate with its drift watch.
#[derive(Clone, Debug)]
pub struct Assessment {
    pub fleet: Fleet,
    /// The daily watch of every station, and the alarms it raised.
    pub days: Vec<StationDay>,
    pub alarms: Vec<DriftAlarm>,
}

/// Estimates the fleet, watches the stations for drift, and estimates it again without the
/// drifting detectors' passages after their drift started.
pub fn assess(
    passages: &[Passage],
    histories: &[History],
    method: Method<'_>,
    o: &FleetOptions,
    watch: &DriftOptions,
) -> Result<Assessment, String> {
    let first = estimate(passages, histories, method, o, &[])?;
    let (days, alarms) = drift::watch(&first, watch);
    if alarms.is_empty() {
        return Ok(Assessment {
            fleet: first,
            days,
            alarms,
        });
    }
    let excluded: Vec<Exclusion> = alarms
        .iter()
        .map(|a| Exclusion {
            station: a.station.clone(),
            from: a.start,
        })
        .collect();
    Ok(Assessment {
        fleet: estimate(passages, histories, method, o, &excluded)?,
        days,
        alarms,
    })
}
