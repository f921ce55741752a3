//! Validation: a [`Config`] becomes a [`Valid`] configuration, or a [`ConfigError`] that names
//! every invalid field at once with its value, the allowed range and the unit.
//!
//! Every numeric leaf is checked against its range in the field table ([`super::fields`]),
//! whether or not the chosen model uses it; what follows checks what the table cannot say:
//! ranges that depend on other fields, list items, and combinations of models.

use super::fields::{field, fmt_num, Bound, Range, FIELDS};
use super::path;
use super::*;

/// Most points of a profile given as points (unevenness, initial deformation, measured tread).
pub const MAX_POINTS: usize = 1_000_000;

/// Most points of a measured rail-top profile (`rail_geometry.points` or its CSV): 5·10⁷,
/// 1.6–2 GB held.
pub const MAX_RAIL_PROFILE_POINTS: usize = 50_000_000;

/// Most knots of a random irregularity profile (λ_min/16 apart along the track): what memory
/// allows (16 bytes a knot held, about 80 while the FFT generates it: 4 GB at this bound).
const RANDOM_PROFILE_MAX_SAMPLES: f64 = 5e7;

/// A configuration that passed [`Config::validate`]: the only input the model builder and the
/// run entry accept, so no unchecked value reaches the physics.
#[derive(Clone, Debug, PartialEq)]
pub struct Valid(Config);

impl Valid {
    pub fn config(&self) -> &Config {
        &self.0
    }

    pub fn into_config(self) -> Config {
        self.0
    }
}

impl std::ops::Deref for Valid {
    type Target = Config;
    fn deref(&self) -> &Config {
        &self.0
    }
}

pub use super::error::{ConfigError, FieldError};

#[derive(Default)]
struct Checker {
    errors: Vec<FieldError>,
}

impl Checker {
    /// An error whose `allowed` text is a numeric range in the field's unit.
    fn push_range(&mut self, path: &str, value: String, allowed: String) {
        let unit = field(path).map_or("", |d| d.shown_unit()).to_string();
        self.errors.push(FieldError {
            path: path.to_string(),
            value,
            allowed,
            unit,
            reason: None,
        });
    }

    /// An error with a free-form `allowed` text (which carries its own units).
    fn push(&mut self, path: &str, value: String, allowed: String, reason: Option<String>) {
        self.errors.push(FieldError {
            path: path.to_string(),
            value,
            allowed,
            unit: String::new(),
            reason,
        });
    }

    fn range(&mut self, path: &str, v: f64, lo: Bound, hi: Bound) {
        let ok_lo = match lo {
            Bound::Open(a) => v > a,
            Bound::Closed(a) => v >= a,
        };
        let ok_hi = match hi {
            Bound::Open(b) => v < b,
            Bound::Closed(b) => v <= b,
        };
        if !(v.is_finite() && ok_lo && ok_hi) {
            let allowed = format!(
                "{}{}, {}{}",
                if matches!(lo, Bound::Open(_)) {
                    "("
                } else {
                    "["
                },
                match lo {
                    Bound::Open(a) | Bound::Closed(a) => fmt_num(a),
                },
                match hi {
                    Bound::Open(b) | Bound::Closed(b) => fmt_num(b),
                },
                if matches!(hi, Bound::Open(_)) {
                    ")"
                } else {
                    "]"
                },
            );
            self.push_range(path, fmt_num(v), allowed);
        }
    }

    /// Points [[x, y], ...]: finite, x increasing within ±1e6 m, |y| ≤ `max_y` m, at most
    /// `MAX_POINTS` of them (a profile is interpolated at every contact point of every step).
    fn points(&mut self, path: &str, pts: &[[f64; 2]], max_y: f64) {
        self.points_up_to(path, pts, max_y, MAX_POINTS);
    }

    /// [`Checker::points`] with another bound on their number.
    fn points_up_to(&mut self, path: &str, pts: &[[f64; 2]], max_y: f64, max: usize) {
        if pts.len() > max {
            self.push(
                path,
                format!("{} points", pts.len()),
                format!("at most {max} points"),
                None,
            );
            return;
        }
        for (i, p) in pts.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite()) {
                self.push(
                    &format!("{path}[{i}]"),
                    format!("{p:?}"),
                    "finite numbers".into(),
                    None,
                );
            } else if p[0].abs() > 1e6 || p[1].abs() > max_y {
                self.push(
                    &format!("{path}[{i}]"),
                    format!("{p:?}"),
                    format!("x within ±1e6 m, y within ±{} m", fmt_num(max_y)),
                    None,
                );
            } else if i > 0 && p[0] <= pts[i - 1][0] {
                self.push(
                    &format!("{path}[{i}]"),
                    format!("{p:?}"),
                    format!("x > {} (x must increase)", fmt_num(pts[i - 1][0])),
                    None,
                );
            }
        }
    }
}

/// Largest track without a travelling window (a step costs ~5 ms at 2000 bays).
pub const MAX_BAYS_WITHOUT_WINDOW: usize = 2000;

impl Checker {
    /// Every numeric leaf of the configuration against its range in the field table.
    fn table_ranges(&mut self, cfg: &Config) {
        let root = path::to_value(cfg);
        for f in FIELDS {
            if !matches!(f.range, Range::Real(..) | Range::Count(..)) {
                continue;
            }
            let Ok(Some(v)) = path::lookup(&root, f.path) else {
                continue;
            };
            let Some(x) = path::as_f64(&v) else { continue };
            if !f.range.admits(x) {
                self.errors.push(FieldError {
                    path: f.path.to_string(),
                    value: path::describe(&v),
                    allowed: f.range.to_string(),
                    unit: f.shown_unit().to_string(),
                    reason: None,
                });
            }
        }
    }
}

impl Config {
    /// Checks every field; returns all the problems at once, or the configuration as [`Valid`].
    pub fn validate(&self) -> Result<Valid, ConfigError> {
        use Bound::*;
        let mut c = Checker::default();
        c.table_ranges(self);
        let s = &self.simulation;
        if s.duration.is_finite() && s.time_step >= 1e-8 && s.duration / s.time_step > 2e8 {
            c.push(
                "simulation.duration",
                fmt_num(s.duration),
                "at most 2e8 time steps".into(),
                Some(format!(
                    "{} steps of {} s",
                    fmt_num(s.duration / s.time_step),
                    fmt_num(s.time_step)
                )),
            );
        }

        let v = &self.vehicle;
        if v.model == VehicleModel::Bogie
            && matches!(self.track.model, TrackModel::Rigid | TrackModel::Lumped)
        {
            c.push(
                "track.model",
                format!("{:?}", self.track.model).to_lowercase(),
                "discrete with vehicle.model = \"bogie\"".into(),
                Some("a rigid or lumped track is one point under one wheel".into()),
            );
        }
        if v.model == VehicleModel::Bogie {
            let lo = self.window_length() + 0.2;
            if v.wheelbase.is_finite() && v.wheelbase < lo {
                c.range("vehicle.wheelbase", v.wheelbase, Closed(lo), Closed(5.0));
            }
        } else if !self.wheel.trailing_defects.is_empty() {
            c.push(
                "wheel.trailing_defects",
                format!("{} defect(s)", self.wheel.trailing_defects.len()),
                "empty unless vehicle.model = \"bogie\"".into(),
                Some("only the bogie model has a trailing wheel".into()),
            );
        }
        if v.model == VehicleModel::SingleMass {
            if s.gravity > 0.0 && c.errors.is_empty() && v.static_wheel_load < v.m1 * s.gravity {
                c.push(
                    "vehicle.static_wheel_load",
                    fmt_num(v.static_wheel_load),
                    format!(">= m1 g = {}", fmt_num(v.m1 * s.gravity)),
                    Some("the single mass carries the load P0 - m1 g".into()),
                );
            }
        } else if s.gravity > 0.0 && c.errors.is_empty() && self.m4() <= 0.0 {
            c.push(
                "vehicle.static_wheel_load",
                fmt_num(v.static_wheel_load),
                format!(
                    "> (m1 + m2 + m3) g = {}",
                    fmt_num((v.m1 + v.m2 + v.m3) * s.gravity)
                ),
                Some("the derived car-body share m4 = P0/g - (m1+m2+m3) must be positive".into()),
            );
        }
        let w = &self.wheel;
        let r0 = w.nominal_radius;
        for (i, d, list) in w
            .defects
            .iter()
            .enumerate()
            .map(|(i, d)| (i, d, "wheel.defects"))
            .chain(
                w.trailing_defects
                    .iter()
                    .enumerate()
                    .map(|(i, d)| (i, d, "wheel.trailing_defects")),
            )
        {
            let p = format!("{list}[{i}]");
            if let WheelDefect::Measured {
                points, abscissa, ..
            } = d
            {
                let period = match abscissa {
                    TreadAbscissa::Angle => std::f64::consts::TAU,
                    TreadAbscissa::ArcLength => std::f64::consts::TAU * r0,
                };
                if points.len() < 4 {
                    c.push(
                        &format!("{p}.points"),
                        format!("{} points", points.len()),
                        "at least 4 points over the revolution".into(),
                        None,
                    );
                }
                c.points(&format!("{p}.points"), points, 0.05);
                // The deviation's ±0.05 m is `points`' check: each point is named once.
                for (k, q) in points.iter().enumerate() {
                    if q[1].abs() <= 0.05 && !(0.0..period).contains(&q[0]) {
                        c.push(
                            &format!("{p}.points[{k}]"),
                            format!("{q:?}"),
                            format!("abscissa in [0, {period:.4}), deviation within ±0.05 m"),
                            None,
                        );
                    }
                }
                continue;
            }
            let (length, depth, angle) = match *d {
                WheelDefect::ChordFlat {
                    length,
                    centre_angle,
                } => (length, None, centre_angle),
                WheelDefect::HaversineFlat {
                    length,
                    depth,
                    centre_angle,
                }
                | WheelDefect::ShallowFlat {
                    length,
                    depth,
                    centre_angle,
                } => (length, Some(depth), centre_angle),
                WheelDefect::Measured { .. } => unreachable!("measured treads are checked above"),
            };
            let lmax = if r0.is_finite() {
                (0.5 * r0).min(1.0)
            } else {
                0.5
            };
            if !(length.is_finite() && length > 0.0 && length <= lmax) {
                c.push(
                    &format!("{p}.length"),
                    fmt_num(length),
                    format!("(0, {}] m", fmt_num(lmax)),
                    Some("at most half the wheel radius".into()),
                );
            }
            if !angle.is_finite() {
                c.push(
                    &format!("{p}.centre_angle"),
                    fmt_num(angle),
                    "a finite angle".into(),
                    None,
                );
            }
            if let Some(depth) = depth {
                let dmax = match d {
                    WheelDefect::ShallowFlat { .. } => {
                        crate::flat::chord_depth(length.max(0.0), r0)
                    }
                    _ => 0.05,
                };
                if !(depth.is_finite() && depth > 0.0 && depth <= dmax * (1.0 + 1e-12)) {
                    let why = matches!(d, WheelDefect::ShallowFlat { .. }).then(|| {
                        "a shallow flat is at most as deep as the chord of its length".to_string()
                    });
                    c.push(
                        &format!("{p}.depth"),
                        fmt_num(depth),
                        format!("(0, {}] m", fmt_num(dmax)),
                        why,
                    );
                }
            }
        }

        let r = &self.rail;
        if r.damping_f1.is_finite() && r.damping_f2.is_finite() && r.damping_f2 <= r.damping_f1 {
            c.range(
                "rail.damping_f2",
                r.damping_f2,
                Open(r.damping_f1),
                Open(1e5),
            );
        }
        c.points("rail.initial_deformation", &r.initial_deformation, 0.1);

        let t = &self.track;
        for (i, o) in t.sleeper_overrides.iter().enumerate() {
            let p = format!("track.sleeper_overrides[{i}]");
            if o.index > t.bays {
                c.push(
                    &format!("{p}.index"),
                    o.index.to_string(),
                    format!("[0, {}] (sleepers are numbered from 0)", t.bays),
                    None,
                );
            }
            c.range(&format!("{p}.pad_gap"), o.pad_gap, Closed(0.0), Closed(0.1));
            c.range(
                &format!("{p}.ballast_gap"),
                o.ballast_gap,
                Closed(0.0),
                Closed(0.1),
            );
            if let Some(k) = o.pad_stiffness {
                c.range(&format!("{p}.pad_stiffness"), k, Open(0.0), Closed(1e11));
            }
            if let Some(k) = o.ballast_stiffness {
                c.range(
                    &format!("{p}.ballast_stiffness"),
                    k,
                    Open(0.0),
                    Closed(1e11),
                );
            }
        }
        if t.model == TrackModel::Winkler {
            // What belongs to sleepers has no meaning on a continuous foundation.
            let why = Some("the Winkler track has no sleepers".to_string());
            if !t.sleeper_overrides.is_empty() {
                c.push(
                    "track.sleeper_overrides",
                    format!("{} entries", t.sleeper_overrides.len()),
                    "empty with track.model = \"winkler\"".into(),
                    why.clone(),
                );
            }
            for (path, set) in [
                ("track.fastening", t.fastening.is_some()),
                ("track.ballast_shear", t.ballast_shear.is_some()),
                ("track.midspan_contact.enabled", t.midspan_contact.enabled),
            ] {
                if set {
                    c.push(
                        path,
                        "set".into(),
                        "absent with track.model = \"winkler\"".into(),
                        why.clone(),
                    );
                }
            }
        }

        match &t.window {
            None if t.bays > MAX_BAYS_WITHOUT_WINDOW => c.push(
                "track.bays",
                t.bays.to_string(),
                format!("at most {MAX_BAYS_WITHOUT_WINDOW} without track.window"),
                Some(
                    "a step costs in proportion to the track: set track.window for a long track"
                        .into(),
                ),
            ),
            None => {}
            Some(w) => {
                if t.model != TrackModel::Discrete {
                    c.push(
                        "track.window",
                        "set".into(),
                        "absent unless track.model = \"discrete\"".into(),
                        Some("only the discretely supported track has bays to travel".into()),
                    );
                }
                if let Some(b) = w.bays {
                    if b > t.bays {
                        c.push(
                            "track.window.bays",
                            b.to_string(),
                            format!("at most track.bays = {}", t.bays),
                            None,
                        );
                    }
                }
            }
        }

        let k = &self.contact;
        if let Some(l) = k.window_length {
            if l.is_finite() && l < self.longest_flat() {
                c.push(
                    "contact.window_length",
                    fmt_num(l),
                    format!(">= the longest flat, {} m", fmt_num(self.longest_flat())),
                    None,
                );
            }
        }

        let g = &self.rail_geometry;
        // A measured rail profile may run along a long track: bounded by memory (16 bytes a
        // point in the configuration, 16 more in the model when evenly spaced, 24 otherwise).
        c.points_up_to(
            "rail_geometry.points",
            &g.points,
            0.05,
            MAX_RAIL_PROFILE_POINTS,
        );
        for (i, d) in g.defects.iter().enumerate() {
            let p = format!("rail_geometry.defects[{i}]");
            let (position, extent, vertical) = match *d {
                RailDefect::DippedJoint {
                    position,
                    length,
                    depth,
                }
                | RailDefect::Squat {
                    position,
                    length,
                    depth,
                } => (
                    position,
                    ("length", length, Open(0.0), Closed(10.0)),
                    ("depth", depth, Open(0.0)),
                ),
                RailDefect::Weld {
                    position,
                    length,
                    height,
                } => (
                    position,
                    ("length", length, Open(0.0), Closed(10.0)),
                    ("height", height, Closed(-0.05)),
                ),
                RailDefect::StepJoint {
                    position,
                    height,
                    ramp_length,
                } => (
                    position,
                    ("ramp_length", ramp_length, Closed(1e-4), Closed(10.0)),
                    ("height", height, Closed(-0.05)),
                ),
            };
            c.range(
                &format!("{p}.position"),
                position,
                Closed(-1e6),
                Closed(1e6),
            );
            c.range(&format!("{p}.{}", extent.0), extent.1, extent.2, extent.3);
            c.range(
                &format!("{p}.{}", vertical.0),
                vertical.1,
                vertical.2,
                Closed(0.05),
            );
        }
        if let Some(r) = &g.random {
            let (lo, hi) = r.band();
            if lo.is_finite() && hi.is_finite() && lo >= hi {
                c.push(
                    "rail_geometry.random.wavelength_min",
                    fmt_num(lo),
                    format!("< wavelength_max = {} m", fmt_num(hi)),
                    None,
                );
            } else if lo.is_finite() && lo > 0.0 && self.track_length().is_finite() {
                // The profile has a knot every λ_min/16 along the track (see
                // `irregularity::generate_fft`): bound its memory.
                let per_wave = crate::irregularity::SAMPLES_PER_SHORTEST_WAVE;
                let samples = (self.track_length() / (lo / per_wave)).ceil() + 1.0;
                if samples > RANDOM_PROFILE_MAX_SAMPLES {
                    c.push(
                        "rail_geometry.random.wavelength_min",
                        fmt_num(lo),
                        format!(
                            "at least {} m on this {} m track",
                            fmt_num(per_wave * self.track_length() / RANDOM_PROFILE_MAX_SAMPLES),
                            fmt_num(self.track_length())
                        ),
                        Some(format!(
                            "{} knots of the profile (λ_min/16 apart, 16 bytes each, about 80 while generated); at most {}",
                            fmt_num(samples),
                            fmt_num(RANDOM_PROFILE_MAX_SAMPLES)
                        )),
                    );
                }
            }
        }
        for (i, d) in g.dips.iter().enumerate() {
            let p = format!("rail_geometry.dips[{i}]");
            c.range(&format!("{p}.length"), d.length, Open(0.0), Closed(10.0));
            c.range(&format!("{p}.depth"), d.depth, Closed(-0.05), Closed(0.05));
            c.range(&format!("{p}.start"), d.start, Closed(-1e6), Closed(1e6));
        }

        let rail_end = self.track_length();
        for (i, z) in self.wayside.zones.iter().enumerate() {
            let p = format!("wayside.zones[{i}]");
            match *z {
                MeasuringZone::Shear { start, length } => {
                    c.range(&format!("{p}.start"), start, Closed(0.0), Closed(rail_end));
                    c.range(&format!("{p}.length"), length, Open(0.0), Closed(rail_end));
                    if start.is_finite() && length.is_finite() && start + length > rail_end {
                        c.push(
                            &format!("{p}.length"),
                            fmt_num(length),
                            format!(
                                "at most {} m (the zone must end on the {} m rail)",
                                fmt_num(rail_end - start),
                                fmt_num(rail_end)
                            ),
                            None,
                        );
                    }
                }
                MeasuringZone::Seat { sleeper } => {
                    if sleeper > t.bays {
                        c.push(
                            &format!("{p}.sleeper"),
                            sleeper.to_string(),
                            format!("0..={} (the track has {} sleepers)", t.bays, t.bays + 1),
                            None,
                        );
                    }
                }
            }
        }

        // The contact window must stay on the rail (MODEL.md §2; closer than 3 bays is only
        // a warning, see `warnings`).
        if c.errors.is_empty() {
            let (x0, x1) = self.wheel_travel();
            let half = 0.5 * self.window_length();
            let (lo, hi) = (
                half + t.sleeper_spacing,
                self.track_length() - half - t.sleeper_spacing,
            );
            if x0 < lo || x1 > hi {
                let advice = if v.start_position.is_some() {
                    let span = self.vehicle_span();
                    format!(
                        "the contact window must stay a bay inside the rail; start the wheel between {:.3} and {:.3} m, or use at least {} bays",
                        lo + span,
                        hi - self.vehicle.speed() * s.duration,
                        self.bays_needed()
                    )
                } else {
                    format!(
                        "the contact window must stay a bay inside the rail; use at least {} bays or a shorter duration",
                        self.bays_needed()
                    )
                };
                c.push(
                    if v.start_position.is_some() {
                        "vehicle.start_position"
                    } else {
                        "track.bays"
                    },
                    if v.start_position.is_some() {
                        fmt_num(x0)
                    } else {
                        t.bays.to_string()
                    },
                    format!("a wheel travel [{x0:.3}, {x1:.3}] m inside [{lo:.3}, {hi:.3}] m"),
                    Some(advice),
                );
            }
        }

        if c.errors.is_empty() {
            Ok(Valid(self.clone()))
        } else {
            Err(ConfigError(c.errors))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_valid_and_derives_m4() {
        let c = Config::default();
        c.validate().unwrap();
        // MODEL.md §10: m4 ≈ 8994 kg (100 kN / 9.81 − 1200 kg).
        assert!((c.m4() - 8993.7).abs() < 0.1, "{}", c.m4());
    }

    #[test]
    fn every_invalid_field_is_named_with_value_range_and_unit() {
        let mut c = Config::default();
        c.vehicle.speed_kmh = -5.0;
        c.simulation.time_step = 0.0;
        c.track.pad_stiffness = f64::NAN;
        c.wheel.poisson = 0.7;
        c.track.sleeper_overrides.push(SleeperOverride {
            index: 999,
            pad_gap: -1.0,
            ballast_gap: 0.0,
            pad_stiffness: None,
            ballast_stiffness: None,
        });
        let e = c.validate().unwrap_err();
        let text = e.to_string();
        for needle in [
            "vehicle.speed_kmh = -5: allowed [0, 500] km/h",
            "simulation.time_step = 0: allowed [1e-8, 0.001] s",
            "track.pad_stiffness = NaN: allowed (0, 1e11] N/m",
            "wheel.poisson = 0.7: allowed [0, 0.5)",
            "track.sleeper_overrides[0].index = 999",
            "track.sleeper_overrides[0].pad_gap = -1",
        ] {
            assert!(text.contains(needle), "missing {needle:?} in\n{text}");
        }
    }

    #[test]
    fn too_heavy_vehicle_and_too_short_track_are_refused() {
        let mut c = Config::default();
        c.vehicle.static_wheel_load = 5000.0;
        assert!(c.validate().unwrap_err().to_string().contains("m4"));
        let mut c = Config::default();
        c.track.bays = 20;
        let t = c.validate().unwrap_err().to_string();
        // (15.56 m travel + 0.14 m window) / 0.5435 m + 6 bays = 34.9 → 35.
        assert!(
            t.contains("track.bays = 20") && t.contains("use at least 35 bays"),
            "{t}"
        );
        // 31 bays: the window stays on the rail, but the wheel comes within 3 bays of the ends.
        c.track.bays = 31;
        c.validate().unwrap();
        assert!(c.warnings()[0].contains("within 3 bays"));
        assert!(Config::default().warnings().is_empty());
        // One point of track cannot carry two wheels.
        let mut c = Config::default();
        c.vehicle.model = VehicleModel::Bogie;
        c.track.model = TrackModel::Lumped;
        assert!(c
            .validate()
            .unwrap_err()
            .to_string()
            .contains("track.model = lumped"));
    }

    #[test]
    fn a_winkler_track_refuses_what_belongs_to_sleepers_and_carries_a_bogie() {
        let mut c = Config::default();
        c.track.model = TrackModel::Winkler;
        c.vehicle.model = VehicleModel::Bogie;
        c.track.bays = 44;
        c.validate().unwrap();
        c.track.fastening = Some(Fastening {
            clip_preload: 20e3,
            clip_stiffness: 1e6,
        });
        c.track.midspan_contact.enabled = true;
        c.track.winkler.stiffness = 0.0;
        let e = c.validate().unwrap_err().to_string();
        for needle in [
            "track.fastening = set: allowed absent with track.model = \"winkler\"",
            "track.midspan_contact.enabled = set",
            "track.winkler.stiffness = 0: allowed (0, 1e10] N/m^2",
            "the Winkler track has no sleepers",
        ] {
            assert!(e.contains(needle), "{needle} not in {e}");
        }
    }

    #[test]
    fn every_field_has_documentation() {
        for f in FIELDS {
            assert!(!f.doc.is_empty() && !f.unit.is_empty(), "{}", f.path);
        }
        assert!(field("vehicle.speed_kmh").is_some());
        assert!(field("wheel.defects[3].length").is_some_and(|f| f.path == "wheel.defects"));
    }
}
