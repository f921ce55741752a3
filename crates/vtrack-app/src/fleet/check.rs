//! How well the fleet estimate knows a synthetic fleet's truth (whose truth came from the
//! full model, not from the estimate): coverage of the 90 % intervals, their width against
//! the number of passages, the reliability of P(length > 63.5 mm) and its Brier score beside
//! sizing each passage alone, P(flat) of round wheels, the station factors against the
//! stations' gains and tracks, and when the drifting detector was flagged.
//!
//! The truth an interval is checked against is the flat's length at the wheel's last passage
//! (what the estimate gives, a flat's growth included); for the flats that grew, their own
//! coverage and P(growing) are reported beside.

use std::collections::HashMap;
use std::fmt;
use vtrack_wayside::fleet::drift::DriftAlarm;
use vtrack_wayside::fleet::estimate::{StationFactor, WheelEstimate, CFR_LIMIT};
use vtrack_wayside::fleet::synth::{StationTruth, WheelTruth};

/// One bin of a reliability diagram: predicted probabilities in [lo, hi), their mean and the
/// observed frequency.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bin {
    pub lo: f64,
    pub hi: f64,
    pub n: usize,
    pub predicted: f64,
    pub observed: f64,
}

/// A station's estimated factor against its truth.
#[derive(Clone, Debug, PartialEq)]
pub struct StationCheck {
    pub station: String,
    pub factor: f64,
    pub lo: f64,
    pub hi: f64,
    /// Its detector's gain × its track's factor, normalised like the estimate.
    pub truth: f64,
    pub inside: bool,
}

/// The checks.
#[derive(Clone, Debug, PartialEq)]
pub struct Check {
    pub flat_wheels: usize,
    pub round_wheels: usize,
    /// Share of the flat wheels whose 90 % interval holds the true length.
    pub coverage: f64,
    /// Of the flats that grew: how many, the share whose interval holds the length, and
    /// their mean P(growing) beside the steady flats'.
    pub growing: usize,
    pub growing_coverage: f64,
    pub p_growing_grew: f64,
    pub p_growing_steady: f64,
    /// Flat wheels with ≥ 10 passages: how many, their median interval width (hi − lo), m,
    /// and the median width of the same wheels' intervals from one passage alone.
    pub many: usize,
    pub width_many: f64,
    pub width_one: f64,
    pub reliability: Vec<Bin>,
    /// The wheels predicted between 0.1 and 0.9, pooled (few: the posteriors are sharp).
    pub middle: Bin,
    /// Brier score of P(length > 63.5 mm) of the wheels, and of every passage sized alone.
    pub brier: f64,
    pub brier_single: f64,
    /// Share of the round wheels with P(flat) < 0.1.
    pub round_quiet: f64,
    pub stations: Vec<StationCheck>,
    /// The drift alarms: station, start, flagged (days since the records' start).
    pub alarms: Vec<(String, f64, f64)>,
}

fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Compares the estimate with the truth. `single` holds, per wheel, the estimate from each of
/// its passages alone; `start` is the records' first day (UTC seconds).
pub fn check(
    wheels: &[WheelEstimate],
    single: &HashMap<String, Vec<WheelEstimate>>,
    truth: &[WheelTruth],
    stations: &[StationFactor],
    station_truth: &[StationTruth],
    alarms: &[DriftAlarm],
    start: f64,
) -> Check {
    let t: HashMap<&str, &WheelTruth> = truth.iter().map(|w| (w.wheel.as_str(), w)).collect();
    let (mut flat, mut inside, mut round, mut quiet) = (0, 0, 0, 0);
    let (mut growing, mut growing_inside) = (0, 0);
    let (mut pg_grew, mut pg_steady) = (0.0, 0.0);
    let (mut widths_many, mut widths_one) = (Vec::new(), Vec::new());
    let mut bins: Vec<(f64, f64, usize)> = vec![(0.0, 0.0, 0); 10];
    let mut brier = 0.0;
    let (mut brier_single, mut singles) = (0.0, 0);
    for w in wheels {
        let Some(tr) = t.get(w.wheel.as_str()) else {
            continue;
        };
        let exceeds = f64::from(u8::from(tr.length > CFR_LIMIT));
        brier += (w.p_cfr - exceeds).powi(2);
        let b = ((w.p_cfr * 10.0) as usize).min(9);
        bins[b].0 += w.p_cfr;
        bins[b].1 += exceeds;
        bins[b].2 += 1;
        let alone = single.get(&w.wheel).map_or(&[][..], Vec::as_slice);
        for s in alone {
            brier_single += (s.p_cfr - exceeds).powi(2);
            singles += 1;
        }
        if tr.length > 0.0 {
            flat += 1;
            let holds = tr.length >= w.lo && tr.length <= w.hi;
            inside += usize::from(holds);
            if tr.grew {
                growing += 1;
                growing_inside += usize::from(holds);
                pg_grew += w.p_growing;
            } else {
                pg_steady += w.p_growing;
            }
            if w.passages >= 10 {
                let one: Vec<f64> = alone
                    .iter()
                    .filter(|s| s.p_flat > 0.5)
                    .map(|s| s.hi - s.lo)
                    .collect();
                if !one.is_empty() {
                    widths_many.push(w.hi - w.lo);
                    widths_one.push(median(one));
                }
            }
        } else {
            round += 1;
            if w.p_flat < 0.1 {
                quiet += 1;
            }
        }
    }
    // The truth of a station's factor: the dynamic force it read against the first station's
    // table at the static force it read (its gain and its track), over its flats' seen
    // impacts, normalised to the station the estimate holds at 1.
    let mut truth_ln: Vec<(String, f64)> = station_truth
        .iter()
        .map(|s| (s.name.clone(), s.factor_seen.ln()))
        .collect();
    let reference = stations
        .iter()
        .min_by(|a, b| a.factor.ln().abs().total_cmp(&b.factor.ln().abs()))
        .and_then(|r| truth_ln.iter().find(|x| x.0 == r.station))
        .map_or(0.0, |x| x.1);
    truth_ln.iter_mut().for_each(|x| x.1 -= reference);
    let station_rows = stations
        .iter()
        .map(|s| {
            let tr = truth_ln
                .iter()
                .find(|x| x.0 == s.station)
                .map_or(f64::NAN, |x| x.1.exp());
            StationCheck {
                station: s.station.clone(),
                factor: s.factor,
                lo: s.lo,
                hi: s.hi,
                truth: tr,
                inside: tr >= s.lo && tr <= s.hi,
            }
        })
        .collect();
    let day = vtrack_wayside::fleet::time::DAY;
    Check {
        flat_wheels: flat,
        round_wheels: round,
        coverage: inside as f64 / flat.max(1) as f64,
        growing,
        growing_coverage: growing_inside as f64 / growing.max(1) as f64,
        p_growing_grew: pg_grew / growing.max(1) as f64,
        p_growing_steady: pg_steady / (flat - growing).max(1) as f64,
        many: widths_many.len(),
        width_many: median(widths_many),
        width_one: median(widths_one),
        reliability: bins
            .iter()
            .enumerate()
            .filter(|(_, b)| b.2 > 0)
            .map(|(k, b)| Bin {
                lo: k as f64 / 10.0,
                hi: (k + 1) as f64 / 10.0,
                n: b.2,
                predicted: b.0 / b.2 as f64,
                observed: b.1 / b.2 as f64,
            })
            .collect(),
        middle: {
            let mid = &bins[1..9];
            let n: usize = mid.iter().map(|b| b.2).sum();
            Bin {
                lo: 0.1,
                hi: 0.9,
                n,
                predicted: mid.iter().map(|b| b.0).sum::<f64>() / n.max(1) as f64,
                observed: mid.iter().map(|b| b.1).sum::<f64>() / n.max(1) as f64,
            }
        },
        brier: brier / wheels.len().max(1) as f64,
        brier_single: brier_single / singles.max(1) as f64,
        round_quiet: quiet as f64 / round.max(1) as f64,
        stations: station_rows,
        alarms: alarms
            .iter()
            .map(|a| {
                (
                    a.station.clone(),
                    (a.start - start) / day,
                    (a.flagged - start) / day,
                )
            })
            .collect(),
    }
}

impl fmt::Display for Check {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "{} flat and {} round wheels (the truth at each wheel's last passage)",
            self.flat_wheels, self.round_wheels
        )?;
        writeln!(
            f,
            "  90 % intervals holding the true length: {:.1} % (of the {} flats that grew: {:.1} %, mean P(growing) {:.2} against {:.2} of the steady ones)",
            100.0 * self.coverage,
            self.growing,
            100.0 * self.growing_coverage,
            self.p_growing_grew,
            self.p_growing_steady
        )?;
        writeln!(
            f,
            "  median interval width of the {} flat wheels with 10 passages or more: {:.1} mm; from one passage alone: {:.1} mm (ratio {:.2})",
            self.many,
            self.width_many * 1e3,
            self.width_one * 1e3,
            self.width_many / self.width_one
        )?;
        writeln!(
            f,
            "  P(length > 63.5 mm): Brier score {:.4} (each passage alone: {:.4})",
            self.brier, self.brier_single
        )?;
        for b in &self.reliability {
            writeln!(
                f,
                "    predicted {:.1}–{:.1}: {:>5} wheels, mean {:.3}, observed {:.3}",
                b.lo, b.hi, b.n, b.predicted, b.observed
            )?;
        }
        writeln!(
            f,
            "    pooled 0.1–0.9: {} wheels, mean {:.3}, observed {:.3}",
            self.middle.n, self.middle.predicted, self.middle.observed
        )?;
        writeln!(
            f,
            "  round wheels with P(flat) < 0.1: {:.1} %",
            100.0 * self.round_quiet
        )?;
        for s in &self.stations {
            writeln!(
                f,
                "  station {}: factor {:.4} (90 % {:.4}–{:.4}), truth {:.4}{}",
                s.station,
                s.factor,
                s.lo,
                s.hi,
                s.truth,
                if s.inside { "" } else { "  OUTSIDE" }
            )?;
        }
        for (s, start, flagged) in &self.alarms {
            writeln!(
                f,
                "  drift alarm at {s}: started day {start:.0}, flagged day {flagged:.0}"
            )?;
        }
        Ok(())
    }
}
