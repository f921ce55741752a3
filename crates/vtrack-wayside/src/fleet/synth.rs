//! A synthetic fleet whose truth comes from the full model, not from the estimate being tested:
//! each station has its own track (pad and ballast stiffness drawn around the reference), and a
//! full-model sweep table of that track (speed × flat length × static load × impact position in
//! the bay) gives every passage's dynamic force by interpolation. Vehicles of four axles run
//! between the stations over the days, either end leading; most wheels are round, some have a
//! flat, some of those grow, some are reprofiled on a stated day; each detector reads the peak
//! through its own gain (one of them drifting from a stated day), with a stated noise, and sees
//! an impact only when a measuring zone is under it (a stated coverage).
//!
//! Stated assumptions (not from the full model): a round wheel's dynamic increment from rail
//! roughness and sleeper passing, ρ ~ N(2 %, 1 %) of the static load (≥ 0), on every passage;
//! a detector's gain ~ N(1, gain_sd) held over the days, on the static force it reads (with a
//! relative noise of 0.5 %) as on the peak (the peak, the most of the zone's samples, is never
//! below the static force, their mean): a gain thus shows on the dynamic force only.

use crate::fleet::time::DAY;

/// Relative noise of a detector's static force (the mean over its zones).
const STATIC_NOISE: f64 = 0.005;
use vtrack_io::frame::Frame;
use vtrack_sweep::plan::SplitMix;

/// A station's full-model table: the dynamic force above static at each (speed, flat length,
/// static load, bay fraction) of its sweep, multilinear between the nodes.
#[derive(Clone, Debug, PartialEq)]
pub struct StationTable {
    pub name: String,
    speeds: Vec<f64>,
    lengths: Vec<f64>,
    loads: Vec<f64>,
    fractions: Vec<f64>,
    /// [speed][length][load][fraction], N.
    force: Vec<f64>,
}

fn axis(v: &[f64]) -> Vec<f64> {
    let mut a: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    a.sort_by(f64::total_cmp);
    a.dedup_by(|x, y| (*x - *y).abs() <= 1e-9 * y.abs().max(1e-12));
    a
}

fn bracket(a: &[f64], x: f64) -> (usize, usize, f64) {
    if a.len() == 1 || x <= a[0] {
        return (0, 0, 0.0);
    }
    if x >= a[a.len() - 1] {
        return (a.len() - 1, a.len() - 1, 0.0);
    }
    let j = a.partition_point(|&v| v <= x).max(1);
    (j - 1, j, (x - a[j - 1]) / (a[j] - a[j - 1]))
}

impl StationTable {
    /// The table of a sweep's cases (columns `speed_kmh`, `flat_length_m`,
    /// `static_wheel_load_n`, `impact_bay_fraction`, `impact_force_above_static_n`,
    /// `status`): every node of the grid must be a successful case.
    pub fn from_frame(name: &str, f: &Frame) -> Result<Self, String> {
        let col = |c: &str| {
            f.numbers(c).ok_or_else(|| {
                format!("{name}: no numeric column {c} (a vtrack sweep's cases table?)")
            })
        };
        let (v, l, p, x, d) = (
            col("speed_kmh")?,
            col("flat_length_m")?,
            col("static_wheel_load_n")?,
            col("impact_bay_fraction")?,
            col("impact_force_above_static_n")?,
        );
        let (speeds, lengths, loads, fractions) = (axis(v), axis(l), axis(p), axis(x));
        let dims = [speeds.len(), lengths.len(), loads.len(), fractions.len()];
        let mut force = vec![f64::NAN; dims.iter().product()];
        let at = |a: &[f64], x: f64| {
            a.iter()
                .position(|y| (y - x).abs() <= 1e-9 * y.abs().max(1e-12))
        };
        for i in 0..f.rows() {
            let (Some(a), Some(b), Some(c), Some(e)) = (
                at(&speeds, v[i]),
                at(&lengths, l[i]),
                at(&loads, p[i]),
                at(&fractions, x[i]),
            ) else {
                continue;
            };
            force[((a * dims[1] + b) * dims[2] + c) * dims[3] + e] = d[i];
        }
        if let Some(k) = force.iter().position(|x| !x.is_finite()) {
            return Err(format!(
                "{name}: the grid's node {k} of {} has no successful case: a table for the fleet needs every node",
                force.len()
            ));
        }
        Ok(StationTable {
            name: name.to_string(),
            speeds,
            lengths,
            loads,
            fractions,
            force,
        })
    }

    /// The dynamic force above static, N, at speed km/h, flat length m, static load N and
    /// bay fraction (0–0.5, folded by symmetry), clamped to the table's ranges.
    pub fn force(&self, speed_kmh: f64, length: f64, load: f64, fraction: f64) -> f64 {
        let x = fraction.rem_euclid(1.0);
        let x = if x > 0.5 { 1.0 - x } else { x };
        let b = [
            bracket(&self.speeds, speed_kmh),
            bracket(&self.lengths, length),
            bracket(&self.loads, load),
            bracket(&self.fractions, x),
        ];
        let dims = [
            self.speeds.len(),
            self.lengths.len(),
            self.loads.len(),
            self.fractions.len(),
        ];
        let mut acc = 0.0;
        for corner in 0..16 {
            let mut w = 1.0;
            let mut idx = [0usize; 4];
            for d in 0..4 {
                let hi = corner >> d & 1 == 1;
                let (i0, i1, f) = b[d];
                idx[d] = if hi { i1 } else { i0 };
                w *= if hi { f } else { 1.0 - f };
            }
            if w == 0.0 {
                continue;
            }
            acc +=
                w * self.force[((idx[0] * dims[1] + idx[1]) * dims[2] + idx[2]) * dims[3] + idx[3]];
        }
        acc
    }

    /// The table's ranges: speeds km/h, lengths m, loads N.
    pub fn ranges(&self) -> [(f64, f64); 3] {
        let r = |a: &[f64]| (a[0], a[a.len() - 1]);
        [r(&self.speeds), r(&self.lengths), r(&self.loads)]
    }

    /// The mean over the table's nodes of this table's force against `other`'s (the track's
    /// factor on the dynamic force, between two stations).
    pub fn ratio_to(&self, other: &StationTable) -> f64 {
        let n = self.force.len().min(other.force.len());
        let s: f64 = (0..n).map(|i| (self.force[i] / other.force[i]).ln()).sum();
        (s / n as f64).exp()
    }
}

/// What the synthetic fleet draws.
#[derive(Clone, Debug, PartialEq)]
pub struct FleetSpec {
    pub wheels: usize,
    pub days: f64,
    /// Wheel passages in all (each vehicle passage is eight).
    pub passages: usize,
    /// Share of the wheels with a flat, and its length range (log-uniform), m.
    pub flat_share: f64,
    pub flat_length: (f64, f64),
    /// Shares of the flats that grow (by `growth` m a day) and that are reprofiled mid-way.
    pub growing_share: f64,
    pub growth: f64,
    pub reprofiled_share: f64,
    /// Speeds km/h and static wheel loads N (uniform), inside the tables' ranges.
    pub speed_kmh: (f64, f64),
    pub load: (f64, f64),
    pub wheel_radius: f64,
    /// Relative noise of a recorded peak; the layout's coverage; the detectors' gain spread.
    pub noise: f64,
    pub coverage: f64,
    pub gain_sd: f64,
    /// (station index, start day, gain change a day): one drifting detector.
    pub drift: Option<(usize, f64, f64)>,
    /// When the records start, UTC seconds.
    pub start: f64,
    pub seed: u64,
}

impl Default for FleetSpec {
    fn default() -> Self {
        FleetSpec {
            wheels: 2400,
            days: 90.0,
            passages: 24_000,
            flat_share: 0.12,
            flat_length: (0.02, 0.12),
            growing_share: 0.1,
            growth: 0.0002,
            reprofiled_share: 0.1,
            speed_kmh: (30.0, 120.0),
            load: (60e3, 110e3),
            wheel_radius: 0.46,
            noise: 0.02,
            coverage: 0.75,
            gain_sd: 0.03,
            drift: Some((2, 45.0, 0.003)),
            // 2026-01-01T00:00:00Z.
            start: 20_454.0 * DAY,
            seed: 1,
        }
    }
}

/// One wheel's truth.
#[derive(Clone, Debug, PartialEq)]
pub struct WheelTruth {
    pub wheel: String,
    /// The flat's length at the wheel's last passage, m (0: round then).
    pub length: f64,
    /// Its mean length over the passages since its last reprofiling (what an estimate that
    /// takes the flat as steady over its passages estimates; the same as `length` unless the
    /// flat grew), m.
    pub mean_length: f64,
    pub grew: bool,
    /// The day it was reprofiled (its flat gone from then on).
    pub reprofiled: Option<f64>,
}

/// A station's truth.
#[derive(Clone, Debug, PartialEq)]
pub struct StationTruth {
    pub name: String,
    pub gain: f64,
    /// The track's factor on the dynamic force against the first station's table: over
    /// every node of the tables, and over the impacts of the fleet's flats the detector saw
    /// (the track acts on each speed and length a little differently; the second is the
    /// factor the fleet's flats show).
    pub track: f64,
    pub track_seen: f64,
    /// The station's factor as the fleet's estimate defines it: the dynamic force it reads
    /// against the first station's table at the static force it reads (its gain is in both:
    /// the method is given the detector's static force), over the seen impacts of the flats
    /// before any drift.
    pub factor_seen: f64,
}

/// The synthetic fleet: records, events and the truth.
#[derive(Clone, Debug, PartialEq)]
pub struct SynthFleet {
    /// The records file (CSV, the records schema).
    pub records: String,
    /// The events file (CSV `wheel,time,event`).
    pub events: String,
    pub wheels: Vec<WheelTruth>,
    pub stations: Vec<StationTruth>,
}

struct Rng(SplitMix);

impl Rng {
    fn u(&mut self) -> f64 {
        self.0.unit()
    }
    fn range(&mut self, r: (f64, f64)) -> f64 {
        r.0 + (r.1 - r.0) * self.u()
    }
    fn normal(&mut self) -> f64 {
        let (a, b) = (self.u().max(1e-300), self.u());
        (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
    }
    fn below(&mut self, n: usize) -> usize {
        ((self.u() * n as f64) as usize).min(n - 1)
    }
}

/// A wheel's flat: its length at day t (0: none), m.
#[derive(Clone, Copy)]
struct Flat {
    length: f64,
    growth: f64,
    reprofiled: Option<f64>,
}

impl Flat {
    fn at(&self, day: f64, max: f64) -> f64 {
        if self.reprofiled.is_some_and(|r| day >= r) || self.length == 0.0 {
            return 0.0;
        }
        (self.length + self.growth * day).min(max)
    }
}

/// Draws the fleet over `tables` (one station each) by `spec`.
pub fn generate(spec: &FleetSpec, tables: &[StationTable]) -> Result<SynthFleet, String> {
    if tables.is_empty() {
        return Err("a synthetic fleet needs at least one station table".into());
    }
    if spec.wheels < 8 || spec.passages < spec.wheels {
        return Err(format!(
            "wheels = {}, passages = {}: at least 8 wheels (a vehicle) and a passage each",
            spec.wheels, spec.passages
        ));
    }
    let mut rng = Rng(SplitMix(spec.seed));
    let s = tables.len();
    let stations: Vec<StationTruth> = tables
        .iter()
        .map(|t| StationTruth {
            name: t.name.clone(),
            gain: 1.0 + spec.gain_sd * rng.normal(),
            track: t.ratio_to(&tables[0]),
            track_seen: f64::NAN,
            factor_seen: f64::NAN,
        })
        .collect();
    let vehicles = spec.wheels / 8;
    let max_len = tables[0].ranges()[1].1;
    // Each vehicle: its load, its route (two to all stations), its wheels' flats.
    struct Vehicle {
        load: f64,
        route: Vec<usize>,
        flats: [Flat; 8],
    }
    let mut fleet: Vec<Vehicle> = (0..vehicles)
        .map(|_| {
            let load = rng.range(spec.load);
            let k = 2 + rng.below(s.max(2) - 1);
            let mut route: Vec<usize> = (0..s).collect();
            for i in (1..route.len()).rev() {
                let j = rng.below(i + 1);
                route.swap(i, j);
            }
            route.truncate(k.min(s));
            let mut flats = [Flat {
                length: 0.0,
                growth: 0.0,
                reprofiled: None,
            }; 8];
            for f in &mut flats {
                if rng.u() < spec.flat_share {
                    let (a, b) = spec.flat_length;
                    f.length = (a.ln() + (b.ln() - a.ln()) * rng.u()).exp();
                    if rng.u() < spec.growing_share {
                        f.growth = spec.growth;
                    }
                    if rng.u() < spec.reprofiled_share {
                        f.reprofiled = Some(spec.days * (0.3 + 0.4 * rng.u()));
                    }
                }
            }
            Vehicle { load, route, flats }
        })
        .collect();
    // Passages per vehicle: uniform between a third of the mean and as far above it.
    let mean = (spec.passages / (vehicles * 8)).max(1);
    let fewest = (mean / 3).max(1);
    let mut rows: Vec<[String; 11]> = Vec::new();
    let mut last_day = vec![0.0f64; vehicles * 8];
    // Per wheel: (sum, count) of its flat's length over the passages before and after its
    // reprofiling.
    let mut sums = vec![[(0.0f64, 0usize); 2]; vehicles * 8];
    // Per station: Σ ln(its table / the first's) over the seen impacts of flats, and how many.
    let mut seen_track = vec![(0.0f64, 0usize); s];
    let mut seen_factor = vec![(0.0f64, 0usize); s];
    for (vi, v) in fleet.iter_mut().enumerate() {
        let count = fewest + rng.below(2 * (mean - fewest) + 1);
        for _ in 0..count {
            let day = spec.days * rng.u();
            let st = v.route[rng.below(v.route.len())];
            let speed = rng.range(spec.speed_kmh);
            let reversed = rng.u() < 0.5;
            let t = spec.start + day * DAY;
            let gain = stations[st].gain
                * match spec.drift {
                    Some((k, d0, per_day)) if k == st && day > d0 => 1.0 + per_day * (day - d0),
                    _ => 1.0,
                };
            for w in 0..8 {
                let (axle, left) = (w / 2 + 1, w % 2 == 0);
                let flat = v.flats[w].at(day, max_len);
                let rough = v.load * (0.02 + 0.01 * rng.normal()).max(0.0);
                let x = rng.u();
                let seen = rng.u() < spec.coverage;
                // The detector reads the static force and the peak through its gain; the peak,
                // the most of its samples, is never below their mean.
                let static_read = gain * v.load * (1.0 + STATIC_NOISE * rng.normal());
                let dynamic = if flat > 0.0 && seen {
                    let f = tables[st].force(speed, flat, v.load, x);
                    let slot = &mut seen_track[st];
                    slot.0 += (f / tables[0].force(speed, flat, v.load, x)).ln();
                    slot.1 += 1;
                    if !spec.drift.is_some_and(|(k, d0, _)| k == st && day > d0) {
                        let slot = &mut seen_factor[st];
                        slot.0 += (gain * f / tables[0].force(speed, flat, static_read, x)).ln();
                        slot.1 += 1;
                    }
                    f
                } else {
                    0.0
                };
                let peak = (gain * (v.load + rough + dynamic) * (1.0 + spec.noise * rng.normal()))
                    .max(static_read);
                let (axle_read, side_read) = if reversed {
                    (5 - axle, if left { "R" } else { "L" })
                } else {
                    (axle, if left { "L" } else { "R" })
                };
                last_day[vi * 8 + w] = last_day[vi * 8 + w].max(day);
                let after = usize::from(v.flats[w].reprofiled.is_some_and(|r| day >= r));
                let slot = &mut sums[vi * 8 + w][after];
                slot.0 += flat;
                slot.1 += 1;
                rows.push([
                    tables[st].name.clone(),
                    super::time::format(t),
                    format!("V{vi:05}"),
                    axle_read.to_string(),
                    side_read.to_string(),
                    if reversed { "B" } else { "A" }.to_string(),
                    format!("{speed:.2}"),
                    format!("{:.3}", peak * 1e-3),
                    format!("{:.3}", static_read * 1e-3),
                    format!("{:.1}", 2e3 * spec.wheel_radius),
                    "1".to_string(),
                ]);
            }
        }
    }
    let mut stations = stations;
    for ((t, (sum, n)), (fs, fn_)) in stations.iter_mut().zip(seen_track).zip(seen_factor) {
        t.track_seen = if n > 0 {
            (sum / n as f64).exp()
        } else {
            t.track
        };
        t.factor_seen = if fn_ > 0 {
            (fs / fn_ as f64).exp()
        } else {
            t.gain * t.track
        };
    }
    rows.sort_by(|a, b| a[1].cmp(&b[1]));
    let records = vtrack_io::csv_out::to_csv(
        &[
            "station",
            "time",
            "vehicle",
            "axle",
            "side",
            "orientation",
            "speed_kmh",
            "peak_kn",
            "static_kn",
            "wheel_diameter_mm",
            "synthetic",
        ],
        &rows,
    );
    let mut events = Vec::new();
    let mut wheels = Vec::new();
    for (vi, v) in fleet.iter().enumerate() {
        for (w, f) in v.flats.iter().enumerate() {
            let key = format!(
                "V{vi:05}:{}:{}",
                w / 2 + 1,
                if w % 2 == 0 { "L" } else { "R" }
            );
            if let Some(r) = f.reprofiled {
                events.push([
                    key.clone(),
                    super::time::format(spec.start + r * DAY),
                    "reprofiled".into(),
                ]);
            }
            let last = last_day[vi * 8 + w];
            let (sum, n) = sums[vi * 8 + w][usize::from(f.reprofiled.is_some_and(|r| last >= r))];
            wheels.push(WheelTruth {
                length: f.at(last, max_len),
                mean_length: if n > 0 { sum / n as f64 } else { 0.0 },
                grew: f.growth > 0.0,
                reprofiled: f.reprofiled,
                wheel: key,
            });
        }
    }
    events.sort_by(|a, b| a[1].cmp(&b[1]));
    Ok(SynthFleet {
        records,
        events: vtrack_io::csv_out::to_csv(&["wheel", "time", "event"], &events),
        wheels,
        stations,
    })
}

/// A fleet at scale for the benchmarks (not a test of accuracy: its truth is KAM's): `wheels`
/// wheels (vehicles of eight) × `per` passages each at five stations over 90 days from
/// `start_day` (days after 2026-01-01), one wheel in ten with a flat of 20–120 mm whose impact a
/// zone sees three passages in four. Returns the records CSV and its number of rows.
pub fn scale_records(wheels: usize, per: usize, start_day: f64) -> (String, usize) {
    use std::fmt::Write as _;
    let cal = vtrack_impact::Calibration::reference();
    let flat_of = |w: usize| {
        if w % 10 == 3 {
            0.02 + 0.1 * ((w * 7919) % 1000) as f64 / 1000.0
        } else {
            0.0
        }
    };
    let mut text = String::from(
        "station,time,vehicle,axle,side,speed_kmh,peak_kn,static_kn,wheel_diameter_mm\n",
    );
    let mut n = 0usize;
    for v in 0..wheels / 8 {
        for k in 0..per {
            let speed = 30.0 + 90.0 * (((v * 31 + k * 17) % 97) as f64 / 96.0);
            let t = (20_454.0 + start_day) * DAY
                + 90.0 * DAY * (((v * 13 + k * 7919) % 10_007) as f64 / 10_007.0);
            let station = 1 + (v + k) % 5;
            for w in 0..8 {
                let id = v * 8 + w;
                let l = flat_of(id);
                let load = 60e3 + 50e3 * ((v % 11) as f64 / 10.0);
                let dynamic = if l > 0.0 && (k + w) % 4 != 0 {
                    cal.f_max(&vtrack_impact::ImpactInput {
                        speed: speed / 3.6,
                        flat_length: l,
                        flat_depth: vtrack_impact::chord_depth(l, 0.46),
                        wheel_radius: 0.46,
                        static_load: load,
                        psi: 0.0,
                    })
                } else {
                    0.0
                };
                let rough = load * (0.02 + 0.01 * (((id * 37 + k * 11) % 100) as f64 / 50.0 - 1.0));
                let _ = writeln!(
                    text,
                    "S{station},{},V{v:06},{},{},{speed:.2},{:.3},{:.3},920",
                    crate::fleet::time::format(t),
                    w / 2 + 1,
                    if w % 2 == 0 { "L" } else { "R" },
                    (load + rough + dynamic) * 1e-3,
                    load * 1e-3
                );
                n += 1;
            }
        }
    }
    (text, n)
}
