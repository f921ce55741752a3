//! Detector emulation: measuring zones on the track and what each records for a wheel
//! passage (an [`Observer`]).
//!
//! A shear zone is a strain-gauge pair at two rail sections x0 < x1 (WILD's shear bridges in
//! a crib): the difference of the rail's shear forces at the two sections is the load applied
//! between them, the wheel's contact force while its contact lies between x0 and x1 minus the
//! pad reactions of any sleeper between them (none for a crib). A sleeper zone is an
//! instrumented rail seat: it reads that pad's force. Each zone keeps the largest reading and
//! its time: a flat that strikes while the wheel is in no zone is not seen.

use vtrack_core::{Flow, Observer, RunStart, Step};

/// One measuring zone.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Zone {
    /// Shear-difference zone from x0 to x1, m (rail coordinates).
    Shear { x0: f64, x1: f64 },
    /// Instrumented rail seat of sleeper `index` (0-based).
    Sleeper { index: usize },
}

/// The zones of a configuration's `[wayside]` section.
pub fn zones_of(cfg: &vtrack_core::config::Config) -> Vec<Zone> {
    use vtrack_core::config::MeasuringZone;
    cfg.wayside
        .zones
        .iter()
        .map(|z| match *z {
            MeasuringZone::Shear { start, length } => Zone::Shear {
                x0: start,
                x1: start + length,
            },
            MeasuringZone::Seat { sleeper } => Zone::Sleeper { index: sleeper },
        })
        .collect()
}

/// What each zone recorded, as CSV (zone, kind, start_m, end_m or sleeper, peak_n, time_s,
/// wheel_x_m).
pub fn readings_csv(d: &Detector) -> String {
    let mut s = String::from("zone,kind,start_m,end_m,sleeper,peak_n,time_s,wheel_x_m\n");
    for (k, (z, r)) in d.zones.iter().zip(&d.readings).enumerate() {
        let (kind, a, b, sl) = match *z {
            Zone::Shear { x0, x1 } => ("shear", format!("{x0}"), format!("{x1}"), String::new()),
            Zone::Sleeper { index } => ("seat", String::new(), String::new(), index.to_string()),
        };
        s.push_str(&format!(
            "{k},{kind},{a},{b},{sl},{:.6e},{:.6},{:.6}\n",
            r.peak, r.time, r.wheel_x
        ));
    }
    s
}

/// The crib zones of `bays` consecutive bays from the sleeper at `first_sleeper_x`, each
/// from `margin` of the spacing after one sleeper to `margin` before the next.
pub fn cribs(first_sleeper_x: f64, spacing: f64, bays: usize, margin: f64) -> Vec<Zone> {
    (0..bays)
        .map(|k| {
            let s = first_sleeper_x + k as f64 * spacing;
            Zone::Shear {
                x0: s + margin * spacing,
                x1: s + (1.0 - margin) * spacing,
            }
        })
        .collect()
}

/// What a zone read: its largest value, N, and when, s.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Reading {
    pub peak: f64,
    pub time: f64,
    pub wheel_x: f64,
}

/// Observer of the zones (the leading wheel).
pub struct Detector {
    pub zones: Vec<Zone>,
    /// Sleepers inside each shear zone (found at the start).
    inside: Vec<Vec<usize>>,
    pub readings: Vec<Reading>,
}

impl Detector {
    pub fn new(zones: Vec<Zone>) -> Self {
        let n = zones.len();
        Self {
            zones,
            inside: vec![Vec::new(); n],
            readings: vec![Reading::default(); n],
        }
    }

    /// The largest reading of all zones.
    pub fn peak(&self) -> Option<Reading> {
        self.readings
            .iter()
            .copied()
            .max_by(|a, b| a.peak.total_cmp(&b.peak))
    }
}

impl Observer for Detector {
    fn start(&mut self, run: &RunStart<'_>) {
        for (z, inside) in self.zones.iter().zip(&mut self.inside) {
            inside.clear();
            if let Zone::Shear { x0, x1 } = *z {
                inside.extend(
                    run.model
                        .sleeper_x
                        .iter()
                        .enumerate()
                        .filter(|(_, &x)| x > x0 && x < x1)
                        .map(|(i, _)| i),
                );
            }
        }
        self.readings
            .iter_mut()
            .for_each(|r| *r = Reading::default());
    }

    fn observe(&mut self, s: &Step<'_>) -> Flow {
        for ((z, inside), r) in self.zones.iter().zip(&self.inside).zip(&mut self.readings) {
            let v = match *z {
                Zone::Shear { x0, x1 } => {
                    let wheel = if s.wheel_position >= x0 && s.wheel_position <= x1 {
                        s.contact_force
                    } else {
                        0.0
                    };
                    wheel - inside.iter().map(|&i| s.pad_forces[i]).sum::<f64>()
                }
                Zone::Sleeper { index } => s.pad_forces.get(index).copied().unwrap_or(0.0),
            };
            if v > r.peak {
                *r = Reading {
                    peak: v,
                    time: s.time,
                    wheel_x: s.wheel_position,
                };
            }
        }
        Flow::Continue
    }
}
