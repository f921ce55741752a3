//! Detector drift: a station whose factor moves over time (FLEET.md, "Stations and drift").
//! A detector reads its static force and its peak through one gain, so a gain that creeps
//! leaves a round wheel's d / y0 unchanged and shows only on the dynamic force of the flats.
//! The watch therefore takes the seen impacts of wheels with a sharp flat: each residual
//! r = ln(d − m) − E[ln D̂] − E[ln g] less the mean of the same wheel's residuals at the same
//! station (which holds the wheel's length, its share of the method's error and how this track
//! acts on that wheel) is how the station read the wheel at one time against another. The wheels of one train passage (one time at one station: one
//! speed, one load) share what the station's track does to them, so they count as one value,
//! their mean. Each station's daily mean of these, less the other stations'
//! mean over the week around the day (only the stations' ratios are known: a change every
//! station sees, such as flats that grow, is no detector's), relative to its own baseline
//! (its first third of days with data), is standardised by its standard error
//! (σ √(1/n + 1/n_others), σ the residuals' robust spread, inflated by the square root of the
//! daily z's long-run variance measured over blocks of a week in the first half of the days —
//! a wheel that passes a station again brings its own share of the method's error, so the
//! days are not independent) and watched by a two-sided CUSUM (Page 1954) with
//! reference k and threshold h: with k = 0.5 and h = 8 a station without drift raises a false
//! alarm once in about 19 000 days of data on each side (Siegmund's approximation of the
//! in-control average run length, (e^{2kb} − 2kb − 1)/(2k²), b = h + 1.166), and a shift of
//! one standard error a day is flagged within about 17 days. The drift starts the day after
//! the CUSUM's last zero. An alarm stands only if the change from that day on, the station's
//! against the others', is at least 3 standard errors by a sandwich over wheel clusters (one
//! wheel the method reads badly, or that grows otherwise than modelled, cannot make it);
//! otherwise the CUSUM starts again from zero.

use super::estimate::{Fleet, Residual};
use super::time::DAY;

/// How drift is watched.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriftOptions {
    /// The CUSUM's reference value and threshold, in standard errors of a day's mean.
    pub k: f64,
    pub h: f64,
    /// A wheel's seen impacts at a station count when there are at least this many.
    pub min_per_wheel: usize,
    /// Stations with fewer days of data are not watched.
    pub min_days: usize,
    /// A CUSUM alarm stands when the change it found, tested over wheel clusters, is at
    /// least this many standard errors.
    pub confirm: f64,
}

impl Default for DriftOptions {
    fn default() -> Self {
        DriftOptions {
            k: 0.5,
            h: 8.0,
            min_per_wheel: 2,
            min_days: 12,
            confirm: 3.0,
        }
    }
}

/// One station-day of the watch.
#[derive(Clone, Debug, PartialEq)]
pub struct StationDay {
    pub station: String,
    /// UTC seconds of the day's start.
    pub day: f64,
    /// The day's mean residual against the station's baseline (ln of the factor's change),
    /// and its standard error.
    pub shift: f64,
    pub se: f64,
    /// Train passages with seen impacts of sharp flat wheels that day.
    pub passages: usize,
    /// The CUSUMs up and down after the day.
    pub up: f64,
    pub down: f64,
}

/// A station flagged for drift.
#[derive(Clone, Debug, PartialEq)]
pub struct DriftAlarm {
    pub station: String,
    /// UTC seconds: the day the drift started (after the CUSUM's last zero), the day it was
    /// flagged.
    pub start: f64,
    pub flagged: f64,
    /// The factor's change on the day flagged (ln).
    pub shift: f64,
    /// "up" or "down".
    pub direction: &'static str,
}

/// The other stations' residuals are taken over this many days either side of a day.
const OTHERS_DAYS: i64 = 3;
/// The CUSUM's reference value is raised by this many standard errors of the baseline.
const BASELINE_SDS: f64 = 0.5;
/// Days of a block for the long-run variance of the daily z's.
const BLOCK: usize = 7;

/// A residual of the watch: its station, wheel, time and what is left of it.
#[derive(Clone, Copy)]
struct Cell {
    station: usize,
    wheel: usize,
    time: f64,
    e: f64,
}

/// The change of station `s`'s residuals from `from` (to `to`) against before, less the other
/// stations' over the same times, in standard errors from wheel clusters (a wheel's residuals
/// may share anything: the sandwich over wheels allows it). 0 with fewer than three wheels
/// on either side.
fn confirm(cells: &[Cell], s: usize, from: f64, to: f64) -> f64 {
    let side = |own: bool| -> Option<(f64, f64)> {
        // Per wheel: sums after and before.
        let mut per: std::collections::BTreeMap<usize, (f64, f64)> = Default::default();
        let (mut na, mut nb) = (0.0, 0.0);
        let (mut after, mut before) = (
            std::collections::BTreeSet::new(),
            std::collections::BTreeSet::new(),
        );
        for c in cells
            .iter()
            .filter(|c| (c.station == s) == own && c.time < to)
        {
            let slot = per.entry(c.wheel).or_default();
            if c.time >= from {
                slot.0 += c.e;
                na += 1.0;
                after.insert(c.wheel);
            } else {
                slot.1 += c.e;
                nb += 1.0;
                before.insert(c.wheel);
            }
        }
        if after.len() < 3 || before.len() < 3 {
            return None;
        }
        let diff = per.values().map(|x| x.0).sum::<f64>() / na
            - per.values().map(|x| x.1).sum::<f64>() / nb;
        let var = per
            .values()
            .map(|x| (x.0 / na - x.1 / nb).powi(2))
            .sum::<f64>();
        Some((diff, var))
    };
    match (side(true), side(false)) {
        (Some((d, v)), Some((d_o, v_o))) if v + v_o > 0.0 => (d - d_o) / (v + v_o).sqrt(),
        _ => 0.0,
    }
}

/// Median and 1.4826 × the median absolute deviation.
fn robust(v: &[f64]) -> (f64, f64) {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let m = s[s.len() / 2];
    let mut d: Vec<f64> = s.iter().map(|x| (x - m).abs()).collect();
    d.sort_by(f64::total_cmp);
    (m, 1.4826 * d[d.len() / 2])
}

/// The daily watch of every station over the fleet's residuals, and the alarms it raised.
/// A flagged station's residuals from its drift's start are then left out (of the wheels'
/// means and of the other stations' reference) and the others watched again, until no new
/// station is flagged.
pub fn watch(fleet: &Fleet, o: &DriftOptions) -> (Vec<StationDay>, Vec<DriftAlarm>) {
    let data = Watched {
        residuals: &fleet.residuals,
        ln_factor: &fleet.fitted.ln_factor,
        stations: &fleet.fitted.stations,
    };
    watch_residuals(&data, o)
}

/// What the watch reads: the seen impacts' residuals (ln of the reading against the wheel's
/// estimate) and the stations' fitted factors (ln), by station index.
pub struct Watched<'a> {
    pub residuals: &'a [Residual],
    pub ln_factor: &'a [f64],
    pub stations: &'a [String],
}

/// [`watch`] on its data.
pub fn watch_residuals(
    fleet: &Watched<'_>,
    o: &DriftOptions,
) -> (Vec<StationDay>, Vec<DriftAlarm>) {
    let mut alarms: Vec<DriftAlarm> = Vec::new();
    let mut flagged_days: Vec<StationDay> = Vec::new();
    loop {
        let (days, new) = pass(fleet, o, &alarms);
        // The first station flagged (of two flagged the same day, the larger shift: a drift
        // up at one station shows as a smaller one down at the others, whose reference it is
        // part of); the others are watched again without it.
        let Some(first) = new
            .into_iter()
            .filter(|a| !alarms.iter().any(|b| b.station == a.station))
            .min_by(|a, b| {
                a.flagged
                    .total_cmp(&b.flagged)
                    .then(b.shift.abs().total_cmp(&a.shift.abs()))
            })
        else {
            let mut all: Vec<StationDay> = days
                .into_iter()
                .filter(|d| !alarms.iter().any(|a| a.station == d.station))
                .collect();
            all.extend(flagged_days);
            all.sort_by(|a, b| a.station.cmp(&b.station).then(a.day.total_cmp(&b.day)));
            return (all, alarms);
        };
        flagged_days.extend(days.into_iter().filter(|d| d.station == first.station));
        alarms.push(first);
    }
}

/// One station day in the watch: (day, shift against the other stations, its standard error,
/// train passages).
type DayShift = (i64, f64, f64, usize);

/// One pass of the watch without the residuals of the stations already flagged (from their
/// drift's start on).
fn pass(
    fleet: &Watched<'_>,
    o: &DriftOptions,
    flagged: &[DriftAlarm],
) -> (Vec<StationDay>, Vec<DriftAlarm>) {
    let ln_a = |s: usize| fleet.ln_factor.get(s).copied().unwrap_or(0.0);
    let name = |s: usize| fleet.stations.get(s).map_or("", String::as_str);
    let out = |s: usize, t: f64| flagged.iter().any(|a| a.station == name(s) && t >= a.start);
    // Each wheel's residuals at a station less their mean there: what is left is how the
    // station read that wheel at one time against another (the wheel's length, its share of
    // the method's error and how this track acts on it are in the mean).
    let mut by_cell: std::collections::BTreeMap<(usize, usize), Vec<(f64, f64)>> =
        Default::default();
    for r in fleet.residuals.iter().filter(|r| !out(r.station, r.time)) {
        by_cell
            .entry((r.wheel, r.station))
            .or_default()
            .push((r.time, r.r - ln_a(r.station)));
    }
    let mut cells: Vec<Cell> = Vec::new();
    for (&(w, s), v) in by_cell.iter().filter(|(_, v)| v.len() >= o.min_per_wheel) {
        let n = v.len() as f64;
        let u = v.iter().map(|x| x.1).sum::<f64>() / n;
        // Removing the cell's mean shrinks the spread by √(1 − 1/n): undone here.
        let scale = (n / (n - 1.0)).sqrt();
        cells.extend(v.iter().map(|&(t, e)| Cell {
            station: s,
            wheel: w,
            time: t,
            e: (e - u) * scale,
        }));
    }
    if cells.is_empty() {
        return (Vec::new(), Vec::new());
    }
    // One value per passage of a train over a station (the wheels of one vehicle pass at one
    // time, at one speed and load: they share what the station's track does to them).
    cells.sort_by(|a, b| a.station.cmp(&b.station).then(a.time.total_cmp(&b.time)));
    let mut groups: Vec<(usize, f64, f64)> = Vec::new();
    let mut k = 0;
    while k < cells.len() {
        let (s, t) = (cells[k].station, cells[k].time);
        let mut m = k;
        while m < cells.len() && cells[m].station == s && cells[m].time == t {
            m += 1;
        }
        groups.push((
            s,
            t,
            cells[k..m].iter().map(|c| c.e).sum::<f64>() / (m - k) as f64,
        ));
        k = m;
    }
    let sigma = robust(&groups.iter().map(|x| x.2).collect::<Vec<_>>())
        .1
        .max(1e-3);
    // Sums and counts per (station, day) and per day over all stations.
    let mut by: std::collections::BTreeMap<usize, std::collections::BTreeMap<i64, (f64, f64)>> =
        Default::default();
    let mut all: std::collections::BTreeMap<i64, (f64, f64)> = Default::default();
    for &(s, t, e) in &groups {
        let d = (t / DAY).floor() as i64;
        for slot in [
            by.entry(s).or_default().entry(d).or_default(),
            all.entry(d).or_default(),
        ] {
            slot.0 += e;
            slot.1 += 1.0;
        }
    }
    // Each station's days: (day, shift against the others, standard error, train passages).
    let mut series: Vec<(usize, Vec<DayShift>)> = Vec::new();
    for (s, per_day) in by {
        if per_day.len() < o.min_days {
            continue;
        }
        // The day's mean against the other stations' over the days around it (a change
        // all stations see — flats that grow, a fleet's season — is no detector's).
        let mut rel: Vec<DayShift> = Vec::new();
        for (&day, &(sum, n)) in &per_day {
            let (mut os, mut on) = (0.0, 0.0);
            for d in day - OTHERS_DAYS..=day + OTHERS_DAYS {
                if let Some(&(a, m)) = all.get(&d) {
                    let (own_a, own_m) = per_day.get(&d).copied().unwrap_or((0.0, 0.0));
                    os += a - own_a;
                    on += m - own_m;
                }
            }
            if on < 1.0 {
                continue;
            }
            rel.push((
                day,
                sum / n - os / on,
                sigma * (1.0 / n + 1.0 / on).sqrt(),
                n as usize,
            ));
        }
        if rel.len() >= o.min_days {
            series.push((s, rel));
        }
    }
    // The daily z's are neither of unit variance nor independent (a wheel passes a station
    // again, with its own share of the method's error; a station's track acts on each speed
    // differently): their long-run variance, from means over blocks of a week in each
    // station's first half of days (before most drifts), is each station's own or the median
    // station's, whichever is larger.
    let own: Vec<Option<f64>> = series
        .iter()
        .map(|(_, rel)| {
            let z: Vec<f64> = rel[..rel.len() / 2].iter().map(|x| x.1 / x.2).collect();
            let blocks: Vec<f64> = z
                .chunks_exact(BLOCK)
                .map(|c| c.iter().sum::<f64>() / BLOCK as f64)
                .collect();
            (blocks.len() >= 3).then(|| {
                let m = blocks.iter().sum::<f64>() / blocks.len() as f64;
                BLOCK as f64 * blocks.iter().map(|b| (b - m).powi(2)).sum::<f64>()
                    / (blocks.len() - 1) as f64
            })
        })
        .collect();
    let mut sorted: Vec<f64> = own.iter().flatten().copied().collect();
    sorted.sort_by(f64::total_cmp);
    let median_lrv = sorted.get(sorted.len() / 2).copied().unwrap_or(1.0);
    let mut days = Vec::new();
    let mut alarms = Vec::new();
    for ((s, rel), own) in series.into_iter().zip(own) {
        let inflate = own.unwrap_or(median_lrv).max(median_lrv).max(1.0).sqrt();
        let name = name(s).to_string();
        let third = &rel[..rel.len() / 3];
        let w: f64 = third.iter().map(|x| 1.0 / (x.2 * x.2)).sum();
        let b = third.iter().map(|x| x.1 / (x.2 * x.2)).sum::<f64>() / w;
        // The baseline's own error stays in every later day: a CUSUM adds it up. The reference
        // value is raised by half that error (in each day's standard errors). Measured on the
        // test's fleets of residuals drawn directly (100 without drift, 100 with): false
        // alarms in 12 of 500 station-runs without the term, 7 with half, 1 with twice; the
        // drift flagged in 100 of 100 each time. A whole error missed 2 of the 10 drifts of the
        // synthetic fleet (README, "The fleet"), whose flats give far fewer readings a day;
        // half missed none of them.
        let sd_b = inflate / w.sqrt();
        let (mut up, mut down) = (0.0f64, 0.0f64);
        let (mut up_zero, mut down_zero) = (rel[0].0, rel[0].0);
        let mut flagged = false;
        for (day, shift, se, n) in rel {
            let shift = shift - b;
            let se = se * inflate;
            let z = shift / se;
            let k = o.k + BASELINE_SDS * sd_b / se;
            up = (up + z - k).max(0.0);
            down = (down - z - k).max(0.0);
            if up == 0.0 {
                up_zero = day;
            }
            if down == 0.0 {
                down_zero = day;
            }
            days.push(StationDay {
                station: name.clone(),
                day: day as f64 * DAY,
                shift,
                se,
                passages: n,
                up,
                down,
            });
            if !flagged && (up > o.h || down > o.h) {
                let is_up = up > o.h;
                let start = ((if is_up { up_zero } else { down_zero }) + 1) as f64 * DAY;
                // Confirmed only by a change that many wheels show (wheel clusters).
                if confirm(&cells, s, start, (day + 1) as f64 * DAY).abs() >= o.confirm {
                    flagged = true;
                    alarms.push(DriftAlarm {
                        station: name.clone(),
                        start,
                        flagged: day as f64 * DAY,
                        shift,
                        direction: if is_up { "up" } else { "down" },
                    });
                } else if is_up {
                    up = 0.0;
                    up_zero = day;
                } else {
                    down = 0.0;
                    down_zero = day;
                }
            }
        }
    }
    (days, alarms)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fleet's residuals drawn directly: 400 flat wheels, each on a route of three of five
    /// stations, passing one of them every 1–4 days over 90 days; each wheel has its own
    /// level (its length, its share of the method's error), each reading 4 % noise (ln), and
    /// a train's eight wheels pass together. `drift`: station, start day, ln change a day.
    fn residuals(seed: u64, drift: Option<(usize, f64, f64)>) -> Vec<Residual> {
        let mut x = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut u = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut normal = || {
            let (a, b) = (u().max(1e-300), u());
            (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
        };
        let mut out = Vec::new();
        for train in 0..50 {
            let route = [train % 5, (train + 1) % 5, (train + 3) % 5];
            let levels: Vec<f64> = (0..8).map(|_| 0.1 * normal()).collect();
            let mut t = normal().abs() * DAY;
            let mut k = train;
            while t < 90.0 * DAY {
                let s = route[k % 3];
                k += 1;
                let shift = match drift {
                    Some((ds, start, rate)) if ds == s && t >= start * DAY => {
                        rate * (t / DAY - start)
                    }
                    _ => 0.0,
                };
                for (w, level) in levels.iter().enumerate() {
                    out.push(Residual {
                        wheel: train * 8 + w,
                        station: s,
                        time: t,
                        r: level + shift + 0.04 * normal(),
                    });
                }
                t += (1.0 + 3.0 * normal().abs().min(1.0)) * DAY;
            }
        }
        out
    }

    fn run(res: &[Residual]) -> Vec<DriftAlarm> {
        let stations: Vec<String> = (1..=5).map(|i| format!("S{i}")).collect();
        let data = Watched {
            residuals: res,
            ln_factor: &[0.0; 5],
            stations: &stations,
        };
        watch_residuals(&data, &DriftOptions::default()).1
    }

    #[test]
    fn steady_detectors_rarely_raise_an_alarm() {
        // 100 fleets without drift, five stations each: the CUSUM's threshold of 8 standard
        // errors, its reference raised by the baseline's error and the wheel-clustered
        // confirmation hold the false alarms to at most 2 % of the station-runs of 90 days
        // (measured: 7 of 500; 12 without the baseline's term).
        let false_alarms: usize = (1..=100)
            .map(|seed| run(&residuals(seed, None)).len())
            .sum();
        assert!(
            false_alarms <= 10,
            "{false_alarms} false alarms in 500 station-runs"
        );
    }

    #[test]
    fn a_drifting_detector_is_flagged_with_its_start_and_direction() {
        // S3 reading 0.3 % a day higher from day 45 (its readings +4.5 % by day 60), in 100
        // fleets: flagged in every one, up, the start dated no more than ten days before the
        // change began (a CUSUM dates it at its last zero; measured: day 37 at the earliest)
        // and before the day flagged; other
        // stations flagged beside it in at most 3 % of the 400 steady station-runs (measured:
        // 8; a drift up at one station reads as a smaller one down at the others, whose
        // reference it is part of until it is flagged).
        let mut others = 0;
        for seed in 1..=100 {
            let alarms = run(&residuals(seed, Some((2, 45.0, 0.003))));
            let a = alarms
                .iter()
                .find(|a| a.station == "S3")
                .unwrap_or_else(|| panic!("seed {seed}: S3 not flagged"));
            assert_eq!(a.direction, "up");
            let (start, flagged) = (a.start / DAY, a.flagged / DAY);
            assert!(
                (35.0..=flagged).contains(&start) && flagged <= 90.0,
                "seed {seed}: start {start}, flagged {flagged}"
            );
            others += alarms.len() - 1;
        }
        assert!(others <= 12, "{others} steady stations flagged");
        // The same drift downward is flagged down.
        let alarms = run(&residuals(1, Some((2, 45.0, -0.003))));
        assert_eq!(alarms.len(), 1);
        assert_eq!(alarms[0].direction, "down");
    }
}
