//! Wheel histories: records grouped by wheel — its own `wheel_id`, or vehicle + axle + side
//! (a vehicle that ran reversed, `orientation = B`, has its axles counted from the other end
//! and its sides swapped) — ordered by time, cut by the workshop's events (a wheel
//! reprofiled or replaced starts a new history) and by a window of days.

use super::time;
use crate::records::Record;

/// One wheel passage over a detector, in SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct Passage {
    /// The wheel's key ([`wheel_key`]).
    pub wheel: String,
    pub station: String,
    /// UTC seconds since 1970.
    pub time: f64,
    /// m/s.
    pub speed: f64,
    /// The peak vertical force, N.
    pub peak: f64,
    /// The detector's static (mean) wheel force, N.
    pub static_force: f64,
    /// m.
    pub radius: f64,
}

/// What the workshop did to a wheel.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventKind {
    Reprofiled,
    Replaced,
}

impl EventKind {
    pub fn parse(s: &str) -> Result<Self, String> {
        match s.trim().to_ascii_lowercase().as_str() {
            "reprofiled" | "reprofile" | "turned" => Ok(EventKind::Reprofiled),
            "replaced" | "replace" => Ok(EventKind::Replaced),
            o => Err(format!("event = '{o}': reprofiled or replaced")),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            EventKind::Reprofiled => "reprofiled",
            EventKind::Replaced => "replaced",
        }
    }
}

/// A workshop event: from `time` on, the wheel's history starts anew.
#[derive(Clone, Debug, PartialEq)]
pub struct Event {
    pub wheel: String,
    pub time: f64,
    pub kind: EventKind,
}

/// How a record names its wheel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Identity {
    /// Axles of a vehicle (to count them from the other end when it runs reversed).
    pub axles: u32,
}

impl Default for Identity {
    fn default() -> Self {
        Identity { axles: 4 }
    }
}

/// The key of a record's wheel: its `wheel_id`, else `VEHICLE:AXLE:SIDE` with the axle and
/// side as seen from the vehicle's A end.
pub fn wheel_key(rec: &Record, id: &Identity) -> Result<String, String> {
    if !rec.wheel_id.trim().is_empty() {
        return Ok(rec.wheel_id.trim().to_string());
    }
    let (v, a, s) = (rec.vehicle.trim(), rec.axle.trim(), rec.side.trim());
    if v.is_empty() || a.is_empty() {
        return Err(
            "no wheel_id and no vehicle + axle: the fleet cannot tell which wheel passed".into(),
        );
    }
    match rec.orientation.trim().to_ascii_uppercase().as_str() {
        "" | "A" => Ok(format!("{v}:{a}:{s}")),
        "B" => {
            let n: u32 = a.parse().map_err(|_| {
                format!("axle = '{a}': a reversed vehicle (orientation B) needs axle numbers")
            })?;
            if n == 0 || n > id.axles {
                return Err(format!(
                    "axle = {n}: a vehicle has axles 1–{} (orientation B counts them from the other end)",
                    id.axles
                ));
            }
            let side = match s.to_ascii_uppercase().as_str() {
                "L" => "R".to_string(),
                "R" => "L".to_string(),
                "1" => "2".to_string(),
                "2" => "1".to_string(),
                other => other.to_string(),
            };
            Ok(format!("{v}:{}:{side}", id.axles + 1 - n))
        }
        o => Err(format!(
            "orientation = '{o}': A or B (the vehicle's end that led)"
        )),
    }
}

/// A record as a passage: its wheel, its time, the default static force and radius where the
/// record gives none.
pub fn passage(
    rec: &Record,
    id: &Identity,
    default_static: f64,
    default_radius: f64,
) -> Result<Passage, String> {
    if rec.station.trim().is_empty() {
        return Err("station is empty: a passage needs the detector that read it".into());
    }
    Ok(Passage {
        wheel: wheel_key(rec, id)?,
        station: rec.station.trim().to_string(),
        time: time::parse(&rec.time)?,
        speed: rec.speed,
        peak: rec.peak,
        static_force: rec.static_force.unwrap_or(default_static),
        radius: rec.diameter.map_or(default_radius, |d| 0.5 * d),
    })
}

/// One wheel's passages that the estimate uses: since its last event, within the window.
#[derive(Clone, Debug, PartialEq)]
pub struct History {
    pub wheel: String,
    /// Indices into the passages, in time order.
    pub passages: Vec<usize>,
    /// The event this history starts after (None: the wheel's first).
    pub since: Option<(f64, EventKind)>,
    /// Passages of the wheel before the window or before the event (not used).
    pub older: usize,
}

/// The current history of every wheel: the passages after its last event and at most
/// `window_days` before its last passage, in time order; wheels in key order.
pub fn histories(passages: &[Passage], events: &[Event], window_days: f64) -> Vec<History> {
    let mut by_wheel: std::collections::BTreeMap<&str, Vec<usize>> = Default::default();
    for (i, p) in passages.iter().enumerate() {
        by_wheel.entry(p.wheel.as_str()).or_default().push(i);
    }
    let mut last_event: std::collections::HashMap<&str, (f64, EventKind)> = Default::default();
    for e in events {
        let slot = last_event
            .entry(e.wheel.as_str())
            .or_insert((e.time, e.kind));
        if e.time > slot.0 {
            *slot = (e.time, e.kind);
        }
    }
    by_wheel
        .into_iter()
        .map(|(wheel, mut idx)| {
            idx.sort_by(|&a, &b| passages[a].time.total_cmp(&passages[b].time));
            let since = last_event.get(wheel).copied();
            let last = idx.last().map_or(0.0, |&i| passages[i].time);
            let from = last - window_days * time::DAY;
            let keep: Vec<usize> = idx
                .iter()
                .copied()
                .filter(|&i| {
                    let t = passages[i].time;
                    t >= from && since.is_none_or(|(te, _)| t > te)
                })
                .collect();
            History {
                wheel: wheel.to_string(),
                older: idx.len() - keep.len(),
                passages: keep,
                since,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(vehicle: &str, axle: &str, side: &str, orientation: &str) -> Record {
        Record {
            vehicle: vehicle.into(),
            axle: axle.into(),
            side: side.into(),
            orientation: orientation.into(),
            ..Record::default()
        }
    }

    #[test]
    fn a_reversed_vehicle_names_the_same_wheel() {
        let id = Identity::default();
        // Axle 1 left seen from the A end is axle 4 right when the B end leads.
        assert_eq!(wheel_key(&rec("W1", "1", "L", "A"), &id).unwrap(), "W1:1:L");
        assert_eq!(wheel_key(&rec("W1", "4", "R", "B"), &id).unwrap(), "W1:1:L");
        assert_eq!(wheel_key(&rec("W1", "2", "1", "b"), &id).unwrap(), "W1:3:2");
        let mut r = rec("W1", "1", "L", "");
        r.wheel_id = "WS-0042".into();
        assert_eq!(wheel_key(&r, &id).unwrap(), "WS-0042");
        assert!(wheel_key(&rec("W1", "5", "L", "B"), &id)
            .unwrap_err()
            .contains("axles 1–4"));
        assert!(wheel_key(&rec("W1", "1", "L", "C"), &id)
            .unwrap_err()
            .contains("orientation"));
        assert!(wheel_key(&rec("", "1", "L", ""), &id).is_err());
    }

    #[test]
    fn an_event_and_the_window_cut_a_history() {
        let p = |wheel: &str, day: f64| Passage {
            wheel: wheel.into(),
            station: "S".into(),
            time: day * time::DAY,
            speed: 20.0,
            peak: 2e5,
            static_force: 1e5,
            radius: 0.46,
        };
        let ps = vec![
            p("a", 5.0),
            p("a", 1.0),
            p("a", 50.0),
            p("a", 200.0),
            p("b", 3.0),
        ];
        let ev = vec![Event {
            wheel: "a".into(),
            time: 10.0 * time::DAY,
            kind: EventKind::Reprofiled,
        }];
        let h = histories(&ps, &ev, 90.0);
        assert_eq!(h.len(), 2);
        // Day 1 and 5 are before the reprofiling, day 50 more than 90 days before day 200.
        assert_eq!(h[0].passages, vec![3]);
        assert_eq!(h[0].older, 3);
        assert_eq!(h[0].since, Some((10.0 * time::DAY, EventKind::Reprofiled)));
        assert_eq!(h[1].passages, vec![4]);
    }
}
