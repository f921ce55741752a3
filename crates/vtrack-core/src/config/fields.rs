//! The field table: every configuration leaf once, with its unit, typed range and meaning.
//!
//! Validation checks every numeric leaf against its range here (whether or not the chosen
//! model uses it), the commented TOML of `vtrack config` and the docs are printed from it, and
//! a test checks that the table and the serde schema of [`Config`](super::Config) name the same
//! leaves. Defaults live in the `Default` impls of the schema and are read back by path
//! ([`super::path::get`]), so no value is written twice. Ranges that depend on other fields
//! (e.g. a flat's depth on its length) are checked in `validate` and stated in `relation`.

use std::fmt;

/// One end of a numeric range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bound {
    Open(f64),
    Closed(f64),
}

/// What values a field takes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Range {
    /// A finite real number between the bounds.
    Real(Bound, Bound),
    /// A whole number in [lo, hi].
    Count(u64, u64),
    /// One of these names.
    Choice(&'static [&'static str]),
    /// true or false.
    Flag,
    /// Points [[x, y], ...] with x increasing.
    Points,
    /// A list of tables described in the doc.
    List,
    /// A text (file path).
    Text,
}

/// One configuration field.
#[derive(Clone, Copy, Debug)]
pub struct Field {
    /// Dotted path, e.g. `vehicle.speed_kmh`.
    pub path: &'static str,
    /// SI unit ("-" for none).
    pub unit: &'static str,
    pub range: Range,
    /// Meaning and source.
    pub doc: &'static str,
    /// A condition on other fields, checked by `validate` ("" for none).
    pub relation: &'static str,
}

impl Field {
    const fn new(path: &'static str, unit: &'static str, range: Range, doc: &'static str) -> Field {
        Field {
            path,
            unit,
            range,
            doc,
            relation: "",
        }
    }

    const fn relation(mut self, relation: &'static str) -> Field {
        self.relation = relation;
        self
    }

    /// The unit as shown after a number ("" for dimensionless fields).
    pub fn shown_unit(&self) -> &'static str {
        if self.unit == "-" {
            ""
        } else {
            self.unit
        }
    }
}

/// A number as the messages show it: plain between 1e-3 and 1e6, else in exponent form.
pub fn fmt_num(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v == 0.0 || (v.abs() >= 1e-3 && v.abs() < 1e6) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

impl Bound {
    pub fn value(self) -> f64 {
        match self {
            Bound::Open(v) | Bound::Closed(v) => v,
        }
    }
}

impl Range {
    /// Whether a real number lies in a `Real` range (false for NaN and infinities).
    pub fn admits(&self, v: f64) -> bool {
        match *self {
            Range::Real(lo, hi) => {
                v.is_finite()
                    && match lo {
                        Bound::Open(a) => v > a,
                        Bound::Closed(a) => v >= a,
                    }
                    && match hi {
                        Bound::Open(b) => v < b,
                        Bound::Closed(b) => v <= b,
                    }
            }
            Range::Count(lo, hi) => {
                v.is_finite() && v.fract() == 0.0 && v >= lo as f64 && v <= hi as f64
            }
            _ => true,
        }
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Range::Real(lo, hi) => write!(
                f,
                "{}{}, {}{}",
                if matches!(lo, Bound::Open(_)) {
                    "("
                } else {
                    "["
                },
                fmt_num(lo.value()),
                fmt_num(hi.value()),
                if matches!(hi, Bound::Open(_)) {
                    ")"
                } else {
                    "]"
                },
            ),
            Range::Count(lo, hi) => write!(f, "[{lo}, {hi}]"),
            Range::Choice(names) => write!(f, "{}", names.join(" | ")),
            Range::Flag => write!(f, "true | false"),
            Range::Points => write!(f, "[[x, y], ...] with x increasing"),
            Range::List => write!(f, "list"),
            Range::Text => write!(f, "text"),
        }
    }
}

/// Every configuration leaf.
pub const FIELDS: &[Field] = &[
    Field::new("simulation.duration", "s", Range::Real(Bound::Open(0.0), Bound::Closed(60.0)), "simulated time (seed: 0.56 s = 5 wheel revolutions at 100 km/h)"),
    Field::new("simulation.time_step", "s", Range::Real(Bound::Closed(1e-8), Bound::Closed(1e-3)), "Newmark time step (seed: 1e-6 s)"),
    Field::new("simulation.output_interval", "s", Range::Real(Bound::Open(0.0), Bound::Closed(1.0)), "interval of rows in timeseries.csv and pad_forces.csv (rounded to whole time steps, at least one)"),
    Field::new("simulation.gravity", "m/s^2", Range::Real(Bound::Open(0.0), Bound::Closed(20.0)), "gravitational acceleration acting on every mass (the static wheel load is the vehicle's weight)"),
    Field::new("simulation.loss_merge_gap", "s", Range::Real(Bound::Closed(0.0), Bound::Closed(0.01)), "contact losses closer than this are merged into one (MODEL.md §8)"),
    Field::new("simulation.impact_window", "s", Range::Real(Bound::Open(0.0), Bound::Closed(0.1)), "length of the window around the largest impact for impact_spectrum.csv"),
    Field::new("simulation.newton_tolerance", "m", Range::Real(Bound::Open(0.0), Bound::Closed(1e-6)), "Newton stops when the displacement increment is below this"),
    Field::new("simulation.max_newton_iterations", "-", Range::Count(2, 500), "Newton iterations per step before the run is declared diverged"),
    Field::new("vehicle.model", "-", Range::Choice(&["four-mass", "single-mass", "bogie"]), "vehicle model (MODEL.md §1)"),
    Field::new("vehicle.wheelbase", "m", Range::Real(Bound::Closed(0.2), Bound::Closed(5.0)), "distance between the two wheels of the bogie model (18-100 bogie: 1.85 m)")
        .relation(">= the contact window + 0.2 m with vehicle.model = \"bogie\""),
    Field::new("vehicle.bogie_pitch_inertia", "kg m^2", Range::Real(Bound::Open(0.0), Bound::Closed(1e5)), "pitch inertia of the half bogie (bogie model; est.)"),
    Field::new("vehicle.speed_kmh", "km/h", Range::Real(Bound::Closed(0.0), Bound::Closed(500.0)), "running speed"),
    Field::new("vehicle.static_wheel_load", "N", Range::Real(Bound::Open(0.0), Bound::Closed(1e6)), "static wheel load P0; m4 = P0/g - (m1+m2+m3)"),
    Field::new("vehicle.m1", "kg", Range::Real(Bound::Open(0.0), Bound::Closed(1e4)), "wheel mass in direct contact (est. 90 kg, calibrated to the seed's 1006 Hz); for single-mass: the whole unsprung mass"),
    Field::new("vehicle.m2", "kg", Range::Real(Bound::Open(0.0), Bound::Closed(1e4)), "main share of the half wheelset (est.)"),
    Field::new("vehicle.m3", "kg", Range::Real(Bound::Open(0.0), Bound::Closed(1e5)), "1/4 bogie (est., 18-100 bogie)"),
    Field::new("vehicle.k12", "N/m", Range::Real(Bound::Open(0.0), Bound::Closed(1e12)), "wheel rim/web stiffness between m1 and m2 (est.)"),
    Field::new("vehicle.c12", "N s/m", Range::Real(Bound::Closed(0.0), Bound::Closed(1e8)), "damping between m1 and m2 (est.)"),
    Field::new("vehicle.k23", "N/m", Range::Real(Bound::Open(0.0), Bound::Closed(1e12)), "primary suspension / axle box stiffness (est.)"),
    Field::new("vehicle.c23", "N s/m", Range::Real(Bound::Closed(0.0), Bound::Closed(1e8)), "primary suspension damping (est.)"),
    Field::new("vehicle.k34", "N/m", Range::Real(Bound::Open(0.0), Bound::Closed(1e12)), "secondary suspension stiffness (est.)"),
    Field::new("vehicle.c34", "N s/m", Range::Real(Bound::Closed(0.0), Bound::Closed(1e8)), "secondary suspension damping (est.)"),
    Field::new("vehicle.start_position", "m", Range::Real(Bound::Closed(-1e6), Bound::Closed(1e6)), "wheel position along the rail at t = 0 (omit to centre the travel)")
        .relation("the contact window stays a bay inside the rail over the whole run (within 3 bays of an end: a warning)"),
    Field::new("wheel.nominal_radius", "m", Range::Real(Bound::Closed(0.2), Bound::Closed(1.0)), "nominal rolling radius R_W0 (seed: 0.495 m)"),
    Field::new("wheel.youngs_modulus", "Pa", Range::Real(Bound::Open(0.0), Bound::Closed(1e12)), "wheel steel Young's modulus"),
    Field::new("wheel.poisson", "-", Range::Real(Bound::Closed(0.0), Bound::Open(0.5)), "wheel steel Poisson's ratio"),
    Field::new("wheel.representation", "-", Range::Choice(&["exact", "fourier"]), "tread evaluated exactly or by its Fourier series (seed: Fourier)"),
    Field::new("wheel.harmonics", "-", Range::Count(1, 4000), "number of harmonics NH of the Fourier tread (seed: 401)"),
    Field::new("wheel.trailing_defects", "-", Range::List, "defects of the trailing wheel of the bogie model (same form as wheel.defects)"),
    Field::new("wheel.defects", "-", Range::List, "tread defects: {type = \"chord-flat\" | \"haversine-flat\" | \"shallow-flat\", length [m], depth [m], centre_angle [rad, 0 = in contact at t = 0, pi = at the top]}"),
    Field::new("rail.profile", "-", Range::Choice(&["R65", "UIC60", "Custom"]), "rail section (Custom uses rail.section)"),
    Field::new("rail.beam", "-", Range::Choice(&["euler-bernoulli", "timoshenko"]), "beam theory of the rail elements (Timoshenko adds shear and rotary inertia)"),
    Field::new("rail.shear_coefficient", "-", Range::Real(Bound::Open(0.0), Bound::Closed(1.0)), "Timoshenko shear coefficient of the section (est. 0.4 for a rail, Grassie et al. 1982)"),
    Field::new("rail.section.area", "m^2", Range::Real(Bound::Open(0.0), Bound::Closed(0.1)), "cross-section area (Custom only)"),
    Field::new("rail.section.inertia", "m^4", Range::Real(Bound::Open(0.0), Bound::Closed(1e-3)), "second moment of area (Custom only)"),
    Field::new("rail.section.mass_per_length", "kg/m", Range::Real(Bound::Open(0.0), Bound::Closed(500.0)), "mass per metre (Custom only)"),
    Field::new("rail.section.youngs_modulus", "Pa", Range::Real(Bound::Open(0.0), Bound::Closed(1e12)), "Young's modulus (Custom only)"),
    Field::new("rail.section.poisson", "-", Range::Real(Bound::Closed(0.0), Bound::Open(0.5)), "Poisson's ratio (Custom only)"),
    Field::new("rail.section.head_height", "m", Range::Real(Bound::Closed(0.0), Bound::Closed(0.3)), "head top above the neutral axis (Custom only)"),
    Field::new("rail.temperature_change", "K", Range::Real(Bound::Closed(-80.0), Bound::Closed(80.0)), "rail temperature above the stress-free temperature; heating compresses CWR"),
    Field::new("rail.thermal_expansion", "1/K", Range::Real(Bound::Closed(0.0), Bound::Closed(1e-4)), "coefficient of thermal expansion (seed: 1.18e-5)"),
    Field::new("rail.damping_ratio", "-", Range::Real(Bound::Closed(0.0), Bound::Closed(0.5)), "Rayleigh damping ratio of the rail at damping_f1 and damping_f2 (est.)"),
    Field::new("rail.damping_f1", "Hz", Range::Real(Bound::Open(0.0), Bound::Open(1e5)), "lower Rayleigh frequency"),
    Field::new("rail.damping_f2", "Hz", Range::Real(Bound::Open(0.0), Bound::Open(1e5)), "upper Rayleigh frequency")
        .relation("> rail.damping_f1"),
    Field::new("rail.elements_per_bay", "-", Range::Count(1, 200), "Hermite elements between two sleepers (default 14)"),
    Field::new("rail.ends", "-", Range::Choice(&["free", "pinned", "clamped"]), "rail end condition (pinned/clamped at the gravity-settled level)"),
    Field::new("rail.initial_deformation", "m", Range::Points, "stress-free initial rail shape w0(x)"),
    Field::new("track.model", "-", Range::Choice(&["discrete", "rigid", "lumped", "winkler"]), "track model: FE rail on discrete supports, a rigid rail, one mass on a spring under the wheel, or the FE rail on a continuous foundation (meshed over bays x sleeper_spacing, elements_per_bay per bay)"),
    Field::new("track.winkler.stiffness", "N/m^2", Range::Real(Bound::Open(0.0), Bound::Closed(1e10)), "foundation modulus per metre of rail (est. 3.46e7, the reference track's seat stiffness / spacing)"),
    Field::new("track.winkler.damping", "N s/m^2", Range::Real(Bound::Closed(0.0), Bound::Closed(1e8)), "foundation damping per metre of rail (est. 1.38e5, the pad damping / spacing)"),
    Field::new("track.lumped.mass", "kg", Range::Real(Bound::Open(0.0), Bound::Closed(1e5)), "lumped track mass (est. 250 kg)"),
    Field::new("track.lumped.stiffness", "N/m", Range::Real(Bound::Open(0.0), Bound::Closed(1e11)), "lumped track stiffness (est. 6.7e7 N/m, the reference track's static stiffness)"),
    Field::new("track.lumped.damping", "N s/m", Range::Real(Bound::Closed(0.0), Bound::Closed(1e8)), "lumped track damping (est.)"),
    Field::new("track.bays", "-", Range::Count(7, 1_000_000), "number of sleeper bays (sleepers = bays + 1); for rigid/lumped tracks only the rail length; above 2000 only with track.window"),
    Field::new("track.window.bays", "-", Range::Count(12, 2000), "bays of the travelling window (omit: sized from the track decay rate by attenuation_db)"),
    Field::new("track.window.attenuation_db", "dB", Range::Real(Bound::Closed(10.0), Bound::Closed(120.0)), "decay of a wave from the wheel to a window end and back that sizes the default window"),
    Field::new("track.sleeper_spacing", "m", Range::Real(Bound::Closed(0.2), Bound::Closed(1.5)), "sleeper spacing (seed: 0.5435 m = 1840 sleepers/km)"),
    Field::new("track.pads", "-", Range::Choice(&["fastened", "one-sided"]), "pad law: fastened (two-sided) or one-sided everywhere"),
    Field::new("track.pad_stiffness", "N/m", Range::Real(Bound::Open(0.0), Bound::Closed(1e11)), "rail pad stiffness per rail seat (est.)"),
    Field::new("track.pad_damping", "N s/m", Range::Real(Bound::Closed(0.0), Bound::Closed(1e8)), "rail pad damping (est.)"),
    Field::new("track.sleeper_mass", "kg", Range::Real(Bound::Open(0.0), Bound::Closed(1e4)), "sleeper mass per rail seat (half sleeper, est.)"),
    Field::new("track.ballast_stiffness", "N/m", Range::Real(Bound::Open(0.0), Bound::Closed(1e11)), "sleeper-ballast stiffness (one-sided) (Zhai et al. 2004)"),
    Field::new("track.ballast_damping", "N s/m", Range::Real(Bound::Closed(0.0), Bound::Closed(1e8)), "sleeper-ballast damping"),
    Field::new("track.ballast_mass", "kg", Range::Real(Bound::Open(0.0), Bound::Closed(1e5)), "ballast mass per rail seat"),
    Field::new("track.subballast_stiffness", "N/m", Range::Real(Bound::Open(0.0), Bound::Closed(1e11)), "ballast-subballast stiffness"),
    Field::new("track.subballast_damping", "N s/m", Range::Real(Bound::Closed(0.0), Bound::Closed(1e8)), "ballast-subballast damping"),
    Field::new("track.subballast_mass", "kg", Range::Real(Bound::Open(0.0), Bound::Closed(1e5)), "sub-ballast mass per rail seat"),
    Field::new("track.soil_stiffness", "N/m", Range::Real(Bound::Open(0.0), Bound::Closed(1e11)), "subballast-soil stiffness"),
    Field::new("track.soil_damping", "N s/m", Range::Real(Bound::Closed(0.0), Bound::Closed(1e8)), "subballast-soil damping"),
    Field::new("track.soil_mass", "kg", Range::Real(Bound::Open(0.0), Bound::Closed(1e5)), "soil mass per rail seat"),
    Field::new("track.base_stiffness", "N/m", Range::Real(Bound::Open(0.0), Bound::Closed(1e11)), "soil-rigid base stiffness"),
    Field::new("track.base_damping", "N s/m", Range::Real(Bound::Closed(0.0), Bound::Closed(1e8)), "soil-rigid base damping"),
    Field::new("track.sleeper_overrides", "-", Range::List, "per-sleeper changes: {index, pad_gap [m], ballast_gap [m], pad_stiffness [N/m], ballast_stiffness [N/m]}"),
    Field::new("track.midspan_contact.enabled", "-", Range::Flag, "one-sided rail-roadbed contact at mid-bay (seed)"),
    Field::new("track.ballast_shear.stiffness", "N/m", Range::Real(Bound::Closed(0.0), Bound::Closed(1e11)), "shear stiffness between neighbouring ballast masses"),
    Field::new("track.ballast_shear.damping", "N s/m", Range::Real(Bound::Closed(0.0), Bound::Closed(1e8)), "shear damping between neighbouring ballast masses"),
    Field::new("track.fastening.clip_preload", "N", Range::Real(Bound::Closed(0.0), Bound::Closed(1e6)), "toe load of the clips of one rail seat (est. 2 x 10 kN for a Vossloh/Pandrol clip pair)"),
    Field::new("track.fastening.clip_stiffness", "N/m", Range::Real(Bound::Closed(0.0), Bound::Closed(1e10)), "vertical stiffness of the clips of one rail seat (est. 1e6 N/m)"),
    Field::new("track.midspan_contact.gap", "m", Range::Real(Bound::Closed(0.0), Bound::Closed(1.0)), "gap between rail and roadbed at mid-bay"),
    Field::new("track.midspan_contact.stiffness", "N/m", Range::Real(Bound::Open(0.0), Bound::Closed(1e11)), "rail-roadbed contact stiffness (est.)"),
    Field::new("track.midspan_contact.damping", "N s/m", Range::Real(Bound::Closed(0.0), Bound::Closed(1e8)), "rail-roadbed contact damping (est.)"),
    Field::new("contact.model", "-", Range::Choice(&["winkler", "seed-literal", "hertz-trajectory", "hertz-profile", "hertz-linearised"]), "wheel-rail contact law (MODEL.md §6; hertz-linearised §9)"),
    Field::new("contact.hertz_constant", "N/m^1.5", Range::Real(Bound::Open(0.0), Bound::Closed(1e14)), "Hertz constant C_H given directly (omit to compute it from the elastic constants and radii)"),
    Field::new("contact.rail_crown_radius", "m", Range::Real(Bound::Closed(0.05), Bound::Closed(10.0)), "transverse crown radius of the rail head: elliptical Hertz (omit for circular Hertz with the wheel radius)"),
    Field::new("contact.wheel_transverse_radius", "m", Range::Real(Bound::Closed(0.05), Bound::Closed(100.0)), "transverse radius of the wheel tread (omit for a straight, cylindrical tread)"),
    Field::new("contact.points", "-", Range::Count(11, 100001), "number of points NP in the contact window (seed: 1001)"),
    Field::new("contact.window_length", "m", Range::Real(Bound::Closed(0.01), Bound::Closed(2.0)), "contact window length (omit for max(0.14 m, flat length + 0.04 m))"),
    Field::new("contact.damping", "-", Range::Choice(&["none", "lankarani-nikravesh", "hunt-crossley"]), "contact damping law: D = 1 + (3/4)(1-e^2) v/v_max or 1 + (3/2)(1-e) v/v_max"),
    Field::new("contact.restitution", "-", Range::Real(Bound::Open(0.0), Bound::Closed(1.0)), "coefficient of restitution e_C (est. 0.8)"),
    Field::new("contact.min_approach_velocity", "m/s", Range::Real(Bound::Open(0.0), Bound::Closed(100.0)), "floor of the re-contact approach velocity (MODEL.md §6)"),
    Field::new("contact.static_approach_velocity", "m/s", Range::Real(Bound::Open(0.0), Bound::Closed(100.0)), "approach velocity of the episode starting from static equilibrium"),
    Field::new("contact.friction_law", "-", Range::Choice(&["coulomb", "kalker"]), "longitudinal friction law (outputs only)"),
    Field::new("contact.friction_coefficient", "-", Range::Real(Bound::Closed(0.0), Bound::Closed(2.0)), "friction coefficient mu"),
    Field::new("contact.slip_regularisation", "m/s", Range::Real(Bound::Open(0.0), Bound::Closed(1.0)), "sliding velocity over which Coulomb friction reaches mu F"),
    Field::new("contact.creep_coefficient", "-", Range::Real(Bound::Open(0.0), Bound::Closed(1e6)), "linear creep coefficient per unit normal force (Kalker law: friction = k creepage F <= mu F); est. G a b C11 / P0 = 170 for the reference contact"),
    Field::new("rail_geometry.points", "m", Range::Points, "rail-top unevenness points (cubic Hermite between them)"),
    Field::new("rail_geometry.csv", "-", Range::Text, "CSV file with columns x_m, dz_m (read by the CLI into points)"),
    Field::new("wayside.zones", "m", Range::List, "measuring zones of a wayside detector: {type = \"shear\", start [m], length [m]} (strain-gauge pair: the load between the sections) | {type = \"seat\", sleeper} (instrumented rail seat); vtrack run writes wayside.csv"),
    Field::new("rail_geometry.dips", "m", Range::List, "cosine dips {start [m], length [m], depth [m, positive down]}"),
    Field::new("rail_geometry.defects", "m", Range::List, "local defects: {type = \"dipped-joint\" | \"squat\", position, length, depth} | {type = \"weld\", position, length, height} | {type = \"step-joint\", position, height, ramp_length}"),
    Field::new("rail_geometry.random.spectrum", "-", Range::Choice(&["fra-1", "fra-2", "fra-3", "fra-4", "fra-5", "fra-6", "german-low", "german-high", "iso3095-limit"]), "random irregularity: target spectrum (FRA track classes 1-6, German low/high disturbance, ISO 3095 limit)"),
    Field::new("rail_geometry.random.seed", "-", Range::Count(0, u64::MAX), "seed of the random phases (the same seed gives the same profile)"),
    Field::new("rail_geometry.random.wavelength_min", "m", Range::Real(Bound::Closed(1e-3), Bound::Closed(200.0)), "shortest wavelength of the profile (omit for the spectrum's own band)")
        .relation("< rail_geometry.random.wavelength_max"),
    Field::new("rail_geometry.random.wavelength_max", "m", Range::Real(Bound::Closed(1e-3), Bound::Closed(200.0)), "longest wavelength of the profile (omit for the spectrum's own band)")
        .relation("> rail_geometry.random.wavelength_min"),
    Field::new("rail_geometry.random.components", "-", Range::Count(10, 20000), "least number of spectral lines of the profile in its band (the inverse-FFT grid along the whole track may hold more)"),
];

/// Looks up a field by its dotted path; a path into a list item (`wheel.defects[2].length`)
/// finds the list's entry (`wheel.defects`).
pub fn field(path: &str) -> Option<&'static Field> {
    let key = path.split('[').next().unwrap_or(path);
    FIELDS.iter().find(|f| f.path == key)
}

/// Looks up the meaning of a section.
pub fn section_doc(path: &str) -> Option<&'static str> {
    SECTIONS.iter().find(|s| s.0 == path).map(|s| s.1)
}

/// Tables that are sections of the configuration (or optional sub-tables), with their meaning.
pub const SECTIONS: &[(&str, &str)] = &[
    ("simulation", "time integration and outputs (MODEL.md §7, §8)"),
    ("vehicle", "vehicle above the wheel (MODEL.md §1)"),
    ("wheel", "wheel and its tread defects (MODEL.md §4)"),
    ("rail", "rail beam (MODEL.md §2)"),
    ("rail.section", "cross-section and material, used with rail.profile = \"Custom\""),
    ("track", "supports under the rail (MODEL.md §3)"),
    ("track.lumped", "one track mass on a spring (track.model = \"lumped\")"),
    ("track.winkler", "continuous viscoelastic foundation (track.model = \"winkler\")"),
    ("track.midspan_contact", "one-sided rail-roadbed contact at mid-bay (seed)"),
    ("track.fastening", "clip fastening {clip_preload [N], clip_stiffness [N/m]} per rail seat: rail lifts off the pad only beyond the preload (omit: pads fastened two-sided)"),
    ("track.window", "a finite-element span of the track that travels with the vehicle {bays, attenuation_db [dB]} (omit: the whole track is the model)"),
    ("track.ballast_shear", "shear coupling of neighbouring ballast masses {stiffness [N/m], damping [N s/m]} (Zhai et al. 2004: 7.84e7, 8.0e4); widens the band (about 5x slower per step)"),
    ("contact", "wheel-rail contact (MODEL.md §6)"),
    ("rail_geometry", "rail-top unevenness and defects (MODEL.md §5)"),
    ("rail_geometry.random", "random irregularity from a track-quality spectrum"),
    ("wayside", "measuring zones of a wayside detector (issue 12; results in wayside.csv)"),
];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::*;
    use serde_value::Value;
    use std::collections::BTreeSet;

    /// A configuration with every optional field and table set, so that every leaf of the
    /// schema appears in its value tree.
    fn everything_set() -> Config {
        let mut c = Config::default();
        c.vehicle.start_position = Some(5.0);
        c.contact.hertz_constant = Some(1e11);
        c.contact.rail_crown_radius = Some(0.3);
        c.contact.wheel_transverse_radius = Some(1.0);
        c.contact.window_length = Some(0.2);
        c.track.fastening = Some(Fastening {
            clip_preload: 20e3,
            clip_stiffness: 1e6,
        });
        c.track.ballast_shear = Some(BallastShear {
            stiffness: 7.84e7,
            damping: 8e4,
        });
        c.track.window = Some(TrackWindow {
            bays: Some(40),
            attenuation_db: 40.0,
        });
        c.rail_geometry.csv = Some("rail.csv".into());
        c.rail_geometry.random = Some(RandomIrregularity {
            spectrum: SpectrumName::Fra4,
            seed: 1,
            wavelength_min: Some(1.0),
            wavelength_max: Some(30.0),
            components: 400,
        });
        c
    }

    fn leaves(v: &Value, path: &str, out: &mut Vec<String>) {
        match v {
            Value::Option(Some(inner)) => leaves(inner, path, out),
            Value::Map(m) => {
                for (k, child) in m {
                    let Value::String(k) = k else {
                        panic!("non-text key at {path}")
                    };
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    leaves(child, &p, out);
                }
            }
            _ => out.push(path.to_string()),
        }
    }

    #[test]
    fn every_serde_leaf_has_exactly_one_entry_and_every_entry_is_a_leaf() {
        let mut found = Vec::new();
        leaves(&path::to_value(&everything_set()), "", &mut found);
        let schema: BTreeSet<&str> = found.iter().map(String::as_str).collect();
        assert_eq!(schema.len(), found.len());
        let mut table = BTreeSet::new();
        for f in FIELDS {
            assert!(table.insert(f.path), "{} has two entries", f.path);
        }
        let missing: Vec<_> = schema.difference(&table).collect();
        let extra: Vec<_> = table.difference(&schema).collect();
        assert!(missing.is_empty(), "leaves without an entry: {missing:?}");
        assert!(extra.is_empty(), "entries that are not leaves: {extra:?}");
        for (s, _) in SECTIONS {
            assert!(!table.contains(s), "{s} is a section and a field");
        }
    }

    #[test]
    fn every_default_lies_in_its_range_and_every_choice_is_a_serde_name() {
        let c = everything_set();
        for f in FIELDS {
            let v = path::get(&c, f.path).unwrap().unwrap();
            match f.range {
                Range::Real(..) | Range::Count(..) => {
                    let x = path::as_f64(&v).unwrap();
                    assert!(f.range.admits(x), "{} = {x} outside {}", f.path, f.range);
                }
                Range::Choice(names) => {
                    let Value::String(s) = v else {
                        panic!("{} is not a name", f.path)
                    };
                    assert!(
                        names.contains(&s.as_str()),
                        "{}: {s} not in {names:?}",
                        f.path
                    );
                    // Every documented name deserialises.
                    for n in names {
                        let mut c2 = c.clone();
                        path::set(&mut c2, f.path, Value::String(n.to_string()))
                            .unwrap_or_else(|e| panic!("{} = {n}: {e}", f.path));
                    }
                }
                _ => {}
            }
        }
    }

    #[test]
    fn ranges_print_as_the_messages_show_them() {
        assert_eq!(
            Range::Real(Bound::Closed(1e-8), Bound::Closed(1e-3)).to_string(),
            "[1e-8, 0.001]"
        );
        assert_eq!(
            Range::Real(Bound::Open(0.0), Bound::Open(0.5)).to_string(),
            "(0, 0.5)"
        );
        assert_eq!(Range::Count(2, 500).to_string(), "[2, 500]");
        assert!(!Range::Real(Bound::Open(0.0), Bound::Closed(1.0)).admits(f64::NAN));
        assert!(!Range::Count(1, 3).admits(1.5));
    }
}
