//! Configuration of a run: plain data (serde), SI units, validated once before any work.
//!
//! Every field has an entry in [`FIELDS`] (path, unit, allowed range, meaning); validation
//! errors and the commented config printed by the CLI both come from it. Defaults are the
//! reference case `zygiene2015` (MODEL.md §10).

use crate::rail::RailSection;
use serde::{Deserialize, Serialize};
use std::fmt;

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    pub simulation: Simulation,
    pub vehicle: Vehicle,
    pub wheel: Wheel,
    pub rail: Rail,
    pub track: Track,
    pub contact: Contact,
    pub rail_geometry: RailGeometry,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Simulation {
    pub duration: f64,
    pub time_step: f64,
    pub output_interval: f64,
    pub gravity: f64,
    pub loss_merge_gap: f64,
    pub impact_window: f64,
    pub newton_tolerance: f64,
    pub max_newton_iterations: u32,
}

impl Default for Simulation {
    fn default() -> Self {
        Self {
            duration: 0.56,
            time_step: 1e-6,
            output_interval: 1e-5,
            gravity: 9.81,
            loss_merge_gap: 5e-5,
            impact_window: 0.01,
            newton_tolerance: 1e-12,
            max_newton_iterations: 40,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum VehicleModel {
    /// m1 (contact mass) – m2 (wheelset) – m3 (bogie share) – m4 (car-body share).
    FourMass,
    /// m1 alone carrying the constant load P0 − m1 g (the benchmark papers' vehicle).
    SingleMass,
    /// Two wheels on this rail under a half bogie with bounce and pitch, and a car-body share.
    Bogie,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Vehicle {
    pub model: VehicleModel,
    pub speed_kmh: f64,
    pub static_wheel_load: f64,
    pub m1: f64,
    pub m2: f64,
    pub m3: f64,
    pub k12: f64,
    pub c12: f64,
    pub k23: f64,
    pub c23: f64,
    pub k34: f64,
    pub c34: f64,
    /// Distance between the two wheels of the bogie model, m.
    pub wheelbase: f64,
    /// Pitch inertia of the half bogie (bogie model), kg m².
    pub bogie_pitch_inertia: f64,
    /// Wheel position at t = 0 (the leading wheel); None centres the travel on the track.
    pub start_position: Option<f64>,
}

impl Default for Vehicle {
    fn default() -> Self {
        Self {
            model: VehicleModel::FourMass,
            speed_kmh: 100.0,
            static_wheel_load: 100e3,
            m1: 90.0,
            m2: 510.0,
            m3: 600.0,
            k12: 2e9,
            c12: 2e3,
            k23: 5e8,
            c23: 5e4,
            k34: 1.75e6,
            c34: 2e4,
            wheelbase: 1.85,
            bogie_pitch_inertia: 500.0,
            start_position: None,
        }
    }
}

impl Vehicle {
    pub fn speed(&self) -> f64 {
        self.speed_kmh / 3.6
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TreadRepresentation {
    Exact,
    Fourier,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum WheelDefect {
    /// New flat: chord of `length`; depth follows from the geometry.
    ChordFlat { length: f64, centre_angle: f64 },
    /// Rounded flat (Uzzal): −(Δ/2)(1 − cos 2πx/L).
    HaversineFlat {
        length: f64,
        depth: f64,
        centre_angle: f64,
    },
    /// Chord flat of `length` worn to `depth` below its geometric maximum.
    ShallowFlat {
        length: f64,
        depth: f64,
        centre_angle: f64,
    },
    /// Measured tread: radius deviation (m, + outwards) against material angle (rad) or arc
    /// length (m) over one revolution, as points or a CSV file read by the front end.
    Measured {
        #[serde(default)]
        points: Vec<[f64; 2]>,
        #[serde(default)]
        csv: Option<String>,
        #[serde(default)]
        abscissa: TreadAbscissa,
    },
}

/// What the first column of a measured tread is.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TreadAbscissa {
    /// Material angle, rad, in [0, 2π).
    #[default]
    Angle,
    /// Arc length along the tread, m, in [0, 2πR0).
    ArcLength,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Wheel {
    pub nominal_radius: f64,
    pub youngs_modulus: f64,
    pub poisson: f64,
    pub representation: TreadRepresentation,
    pub harmonics: usize,
    pub defects: Vec<WheelDefect>,
    /// Defects of the trailing wheel (bogie model only).
    pub trailing_defects: Vec<WheelDefect>,
}

impl Default for Wheel {
    fn default() -> Self {
        Self {
            nominal_radius: 0.495,
            youngs_modulus: 2.1e11,
            poisson: 0.3,
            representation: TreadRepresentation::Fourier,
            harmonics: 401,
            defects: vec![WheelDefect::ChordFlat {
                length: 0.1,
                centre_angle: std::f64::consts::PI,
            }],
            trailing_defects: Vec::new(),
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum RailProfileName {
    R65,
    UIC60,
    Custom,
}

/// Beam theory of the rail (MODEL.md §2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum BeamTheory {
    EulerBernoulli,
    /// Rayleigh–Timoshenko: shear deformation and rotary inertia (matter above ~1 kHz).
    Timoshenko,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RailEnds {
    /// The ends rest on their end sleepers only.
    Free,
    /// End deflections held at the gravity-settled level.
    Pinned,
    /// End deflections and slopes held at the gravity-settled level.
    Clamped,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Rail {
    pub profile: RailProfileName,
    /// Beam theory of the rail elements.
    pub beam: BeamTheory,
    /// Timoshenko shear coefficient κ of the section.
    pub shear_coefficient: f64,
    /// Used when `profile = "Custom"`.
    pub section: RailSection,
    pub temperature_change: f64,
    pub thermal_expansion: f64,
    pub damping_ratio: f64,
    pub damping_f1: f64,
    pub damping_f2: f64,
    pub elements_per_bay: usize,
    pub ends: RailEnds,
    /// Stress-free initial shape w0(x) as (x, w) points; empty = straight.
    pub initial_deformation: Vec<[f64; 2]>,
}

impl Default for Rail {
    fn default() -> Self {
        Self {
            profile: RailProfileName::R65,
            beam: BeamTheory::EulerBernoulli,
            shear_coefficient: 0.4,
            section: RailSection::R65,
            temperature_change: 0.0,
            thermal_expansion: 1.18e-5,
            damping_ratio: 0.01,
            damping_f1: 50.0,
            damping_f2: 1000.0,
            elements_per_bay: 14,
            ends: RailEnds::Free,
            initial_deformation: Vec::new(),
        }
    }
}

impl Rail {
    pub fn section(&self) -> RailSection {
        match self.profile {
            RailProfileName::R65 => RailSection::R65,
            RailProfileName::UIC60 => RailSection::UIC60,
            RailProfileName::Custom => self.section,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PadLaw {
    /// Two-sided: the fastening holds the rail on its pad (one-sided only where a gap is set).
    Fastened,
    /// Every pad one-sided (the rail may lift off).
    OneSided,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SleeperOverride {
    pub index: usize,
    #[serde(default)]
    pub pad_gap: f64,
    #[serde(default)]
    pub ballast_gap: f64,
    #[serde(default)]
    pub pad_stiffness: Option<f64>,
    #[serde(default)]
    pub ballast_stiffness: Option<f64>,
}

/// Track model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum TrackModel {
    /// FE rail on discrete pads, sleepers and three soil layers (the seed's track).
    Discrete,
    /// A rail that does not move (benchmarks of the contact and the vehicle alone).
    Rigid,
    /// One mass on a spring and damper to ground under the wheel (benchmark papers).
    Lumped,
    /// The FE rail on a continuous viscoelastic (Winkler) foundation, no sleepers: the
    /// textbook track of Timoshenko, Hetényi and Fryba, to set beside the discrete one.
    Winkler,
}

/// Continuous foundation of the Winkler rail, per metre of rail.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WinklerFoundation {
    /// Foundation modulus, N/m per m of rail (N/m²).
    pub stiffness: f64,
    /// Foundation damping, N s/m per m of rail (N s/m²).
    pub damping: f64,
}

impl Default for WinklerFoundation {
    /// The reference track smeared over its sleeper spacing: k = k_seat / a, with k_seat the
    /// pad–ballast–sub-ballast–soil–base chain in series (1.88e7 N/m per seat / 0.5435 m =
    /// 3.46e7 N/m²), and the pad damping per metre, 7.5e4 / 0.5435 = 1.38e5 N s/m² [est].
    fn default() -> Self {
        Self {
            stiffness: 3.46e7,
            damping: 1.38e5,
        }
    }
}

/// Lumped track parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LumpedTrack {
    pub mass: f64,
    pub stiffness: f64,
    pub damping: f64,
}

impl Default for LumpedTrack {
    /// Estimates for the reference track: its static stiffness under the wheel, 2k/β = 6.7e7
    /// N/m (Winkler, k = 3.46e7 N/m², β = 1.04 1/m), a rail-and-sleeper participating mass of
    /// 250 kg and 1e5 N s/m [est].
    fn default() -> Self {
        Self {
            mass: 250.0,
            stiffness: 6.7e7,
            damping: 1e5,
        }
    }
}

/// Shear coupling between neighbouring ballast masses (Zhai, Wang & Lin, JSV 270, 2004).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BallastShear {
    /// Shear stiffness between two neighbouring ballast masses, N/m (Zhai: 7.84e7).
    pub stiffness: f64,
    /// Shear damping, N s/m (Zhai: 8.0e4).
    pub damping: f64,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MidspanContact {
    pub enabled: bool,
    pub gap: f64,
    pub stiffness: f64,
    pub damping: f64,
}

impl Default for MidspanContact {
    fn default() -> Self {
        Self {
            enabled: false,
            gap: 0.005,
            stiffness: 1.2e8,
            damping: 5.9e4,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Track {
    /// Track model (MODEL.md §3).
    pub model: TrackModel,
    /// The lumped track's mass, spring and damper (model = "lumped").
    pub lumped: LumpedTrack,
    /// The continuous foundation (model = "winkler").
    pub winkler: WinklerFoundation,
    pub bays: usize,
    pub sleeper_spacing: f64,
    pub pads: PadLaw,
    pub pad_stiffness: f64,
    pub pad_damping: f64,
    pub sleeper_mass: f64,
    pub ballast_stiffness: f64,
    pub ballast_damping: f64,
    pub ballast_mass: f64,
    pub subballast_stiffness: f64,
    pub subballast_damping: f64,
    pub subballast_mass: f64,
    pub soil_stiffness: f64,
    pub soil_damping: f64,
    pub soil_mass: f64,
    pub base_stiffness: f64,
    pub base_damping: f64,
    pub sleeper_overrides: Vec<SleeperOverride>,
    pub midspan_contact: MidspanContact,
    /// Rail fastening with clip preload (omit for fastened two-sided pads).
    pub fastening: Option<Fastening>,
    /// Shear coupling of neighbouring ballast masses (omit: uncoupled).
    pub ballast_shear: Option<BallastShear>,
}

/// A rail fastening whose clips press the rail onto its pad with a toe load: the pad is
/// one-sided and pre-compressed by preload / pad stiffness, and the clip is a spring between
/// rail and sleeper. The rail lifts off the pad only when the uplift exceeds the preload.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Fastening {
    /// Toe load of the clips on one rail seat, N.
    pub clip_preload: f64,
    /// Vertical stiffness of the clips of one rail seat, N/m.
    pub clip_stiffness: f64,
}

impl Default for Track {
    fn default() -> Self {
        Self {
            model: TrackModel::Discrete,
            lumped: LumpedTrack::default(),
            winkler: WinklerFoundation::default(),
            bays: 40,
            sleeper_spacing: 0.5435,
            pads: PadLaw::Fastened,
            pad_stiffness: 1.5e8,
            pad_damping: 7.5e4,
            sleeper_mass: 135.0,
            ballast_stiffness: 1.2e8,
            ballast_damping: 5.9e4,
            ballast_mass: 530.0,
            subballast_stiffness: 8.0e7,
            subballast_damping: 3.1e4,
            subballast_mass: 600.0,
            soil_stiffness: 7.75e7,
            soil_damping: 3.1e4,
            soil_mass: 1000.0,
            base_stiffness: 7.75e7,
            base_damping: 3.1e4,
            sleeper_overrides: Vec::new(),
            midspan_contact: MidspanContact::default(),
            fastening: None,
            ballast_shear: None,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContactModel {
    /// Linear bedding of NP points whose sum is Hertz for a round wheel (MODEL.md §6.1).
    Winkler,
    /// Per-point Hertz with weights 1/N_contact and the 16/(3π) factor (§6.2).
    SeedLiteral,
    /// One Hertz spring fed with the rigid-rail trajectory of the wheel centre (§6.3).
    HertzTrajectory,
    /// One Hertz spring fed with the tread deviation as rail unevenness (§6.4).
    HertzProfile,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ContactDamping {
    None,
    LankaraniNikravesh,
    HuntCrossley,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FrictionLaw {
    /// μF tanh(v_s / v_reg): Coulomb regularised near zero slip.
    Coulomb,
    /// Linear creep force k_c ξ F saturated at μF.
    Kalker,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Contact {
    pub model: ContactModel,
    /// Hertz constant given directly, N/m^1.5 (None: from the elastic constants and radii).
    pub hertz_constant: Option<f64>,
    /// Transverse crown radius of the rail head (None: circular Hertz with the wheel radius).
    pub rail_crown_radius: Option<f64>,
    /// Transverse radius of the wheel tread (None: straight, a cylindrical tread).
    pub wheel_transverse_radius: Option<f64>,
    pub points: usize,
    /// Window length; None = max(0.14 m, flat length + 0.04 m).
    pub window_length: Option<f64>,
    pub damping: ContactDamping,
    pub restitution: f64,
    pub min_approach_velocity: f64,
    pub static_approach_velocity: f64,
    pub friction_law: FrictionLaw,
    pub friction_coefficient: f64,
    pub slip_regularisation: f64,
    pub creep_coefficient: f64,
}

impl Default for Contact {
    fn default() -> Self {
        Self {
            model: ContactModel::Winkler,
            hertz_constant: None,
            rail_crown_radius: None,
            wheel_transverse_radius: None,
            points: 1001,
            window_length: None,
            damping: ContactDamping::LankaraniNikravesh,
            restitution: 0.8,
            min_approach_velocity: 0.05,
            static_approach_velocity: 1.0,
            friction_law: FrictionLaw::Kalker,
            friction_coefficient: 0.3,
            slip_regularisation: 1e-3,
            creep_coefficient: 170.0,
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dip {
    pub start: f64,
    pub length: f64,
    pub depth: f64,
}

/// A local rail defect (MODEL.md §5).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "kebab-case", deny_unknown_fields)]
pub enum RailDefect {
    /// Dipped (battered) joint: a cosine dip centred at `position`.
    DippedJoint {
        position: f64,
        length: f64,
        depth: f64,
    },
    /// Weld: a cosine bump (`height` > 0) or dip (< 0) centred at `position`.
    Weld {
        position: f64,
        length: f64,
        height: f64,
    },
    /// Squat: a short cosine depression centred at `position`.
    Squat {
        position: f64,
        length: f64,
        depth: f64,
    },
    /// Step joint: the running surface rises by `height` (falls if negative) over `ramp_length`.
    StepJoint {
        position: f64,
        height: f64,
        ramp_length: f64,
    },
}

/// Spectrum names of a random irregularity.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum SpectrumName {
    Fra1,
    Fra2,
    Fra3,
    Fra4,
    Fra5,
    Fra6,
    GermanLow,
    GermanHigh,
    Iso3095Limit,
}

/// A random vertical irregularity generated from a PSD (see `irregularity`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RandomIrregularity {
    pub spectrum: SpectrumName,
    #[serde(default = "default_seed")]
    pub seed: u64,
    /// Shortest and longest wavelength, m (omit for the spectrum's usual band).
    #[serde(default)]
    pub wavelength_min: Option<f64>,
    #[serde(default)]
    pub wavelength_max: Option<f64>,
    /// Number of cosine components.
    #[serde(default = "default_components")]
    pub components: usize,
}

fn default_seed() -> u64 {
    1
}

fn default_components() -> usize {
    400
}

impl RandomIrregularity {
    pub fn spectrum(&self) -> crate::irregularity::IrregularitySpectrum {
        use crate::irregularity::IrregularitySpectrum as S;
        match self.spectrum {
            SpectrumName::Fra1 => S::Fra { class: 1 },
            SpectrumName::Fra2 => S::Fra { class: 2 },
            SpectrumName::Fra3 => S::Fra { class: 3 },
            SpectrumName::Fra4 => S::Fra { class: 4 },
            SpectrumName::Fra5 => S::Fra { class: 5 },
            SpectrumName::Fra6 => S::Fra { class: 6 },
            SpectrumName::GermanLow => S::GermanLow,
            SpectrumName::GermanHigh => S::GermanHigh,
            SpectrumName::Iso3095Limit => S::Iso3095Limit,
        }
    }

    /// The wavelength band used, m.
    pub fn band(&self) -> (f64, f64) {
        let (lo, hi) = self.spectrum().default_band();
        (
            self.wavelength_min.unwrap_or(lo),
            self.wavelength_max.unwrap_or(hi),
        )
    }
}

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RailGeometry {
    /// Rail-top unevenness as (x, ΔZ) points, interpolated by cubic Hermite polynomials.
    pub points: Vec<[f64; 2]>,
    /// A CSV file of (x, ΔZ) points, read by the front end into `points`.
    pub csv: Option<String>,
    pub dips: Vec<Dip>,
    pub defects: Vec<RailDefect>,
    pub random: Option<RandomIrregularity>,
}

/// Documentation of one configuration field.
#[derive(Clone, Copy, Debug)]
pub struct FieldDoc {
    pub path: &'static str,
    pub unit: &'static str,
    pub range: &'static str,
    pub doc: &'static str,
}

macro_rules! fields {
    ($( $p:literal, $u:literal, $r:literal, $d:literal; )*) => {
        /// Every configuration field: path, unit, allowed range, meaning (and source).
        pub const FIELDS: &[FieldDoc] = &[ $( FieldDoc { path: $p, unit: $u, range: $r, doc: $d } ),* ];
    };
}

fields! {
    "simulation.duration", "s", "(0, 60]", "simulated time (seed: 0.56 s = 5 wheel revolutions at 100 km/h)";
    "simulation.time_step", "s", "[1e-8, 1e-3]", "Newmark time step (seed: 1e-6 s)";
    "simulation.output_interval", "s", "(0, 1]", "interval of rows in timeseries.csv and pad_forces.csv (rounded to whole time steps, at least one)";
    "simulation.gravity", "m/s^2", "(0, 20]", "gravitational acceleration acting on every mass (the static wheel load is the vehicle's weight)";
    "simulation.loss_merge_gap", "s", "[0, 0.01]", "contact losses closer than this are merged into one (MODEL.md §8)";
    "simulation.impact_window", "s", "(0, 0.1]", "length of the window around the largest impact for impact_spectrum.csv";
    "simulation.newton_tolerance", "m", "(0, 1e-6]", "Newton stops when the displacement increment is below this";
    "simulation.max_newton_iterations", "-", "[2, 500]", "Newton iterations per step before the run is declared diverged";
    "vehicle.model", "-", "four-mass | single-mass | bogie", "vehicle model (MODEL.md §1)";
    "vehicle.wheelbase", "m", "[window + 0.2, 5]", "distance between the two wheels of the bogie model (18-100 bogie: 1.85 m)";
    "vehicle.bogie_pitch_inertia", "kg m^2", "(0, 1e5]", "pitch inertia of the half bogie (bogie model; est.)";
    "vehicle.speed_kmh", "km/h", "[0, 500]", "running speed";
    "vehicle.static_wheel_load", "N", "(0, 1e6]", "static wheel load P0; m4 = P0/g - (m1+m2+m3)";
    "vehicle.m1", "kg", "(0, 1e4]", "wheel mass in direct contact (est. 90 kg, calibrated to the seed's 1006 Hz); for single-mass: the whole unsprung mass";
    "vehicle.m2", "kg", "(0, 1e4]", "main share of the half wheelset (est.)";
    "vehicle.m3", "kg", "(0, 1e5]", "1/4 bogie (est., 18-100 bogie)";
    "vehicle.k12", "N/m", "(0, 1e12]", "wheel rim/web stiffness between m1 and m2 (est.)";
    "vehicle.c12", "N s/m", "[0, 1e8]", "damping between m1 and m2 (est.)";
    "vehicle.k23", "N/m", "(0, 1e12]", "primary suspension / axle box stiffness (est.)";
    "vehicle.c23", "N s/m", "[0, 1e8]", "primary suspension damping (est.)";
    "vehicle.k34", "N/m", "(0, 1e12]", "secondary suspension stiffness (est.)";
    "vehicle.c34", "N s/m", "[0, 1e8]", "secondary suspension damping (est.)";
    "vehicle.start_position", "m", "wheel >= 3 bays from both rail ends", "wheel position along the rail at t = 0 (omit to centre the travel)";
    "wheel.nominal_radius", "m", "[0.2, 1.0]", "nominal rolling radius R_W0 (seed: 0.495 m)";
    "wheel.youngs_modulus", "Pa", "(0, 1e12]", "wheel steel Young's modulus";
    "wheel.poisson", "-", "[0, 0.5)", "wheel steel Poisson's ratio";
    "wheel.representation", "-", "exact | fourier", "tread evaluated exactly or by its Fourier series (seed: Fourier)";
    "wheel.harmonics", "-", "[1, 4000]", "number of harmonics NH of the Fourier tread (seed: 401)";
    "wheel.trailing_defects", "-", "list", "defects of the trailing wheel of the bogie model (same form as wheel.defects)";
    "wheel.defects", "-", "list", "tread defects: {type = \"chord-flat\" | \"haversine-flat\" | \"shallow-flat\", length [m], depth [m], centre_angle [rad, 0 = in contact at t = 0, pi = at the top]}";
    "rail.profile", "-", "R65 | UIC60 | Custom", "rail section (Custom uses rail.section)";
    "rail.beam", "-", "euler-bernoulli | timoshenko", "beam theory of the rail elements (Timoshenko adds shear and rotary inertia)";
    "rail.shear_coefficient", "-", "(0, 1]", "Timoshenko shear coefficient of the section (est. 0.4 for a rail, Grassie et al. 1982)";
    "rail.section.area", "m^2", "(0, 0.1]", "cross-section area (Custom only)";
    "rail.section.inertia", "m^4", "(0, 1e-3]", "second moment of area (Custom only)";
    "rail.section.mass_per_length", "kg/m", "(0, 500]", "mass per metre (Custom only)";
    "rail.section.youngs_modulus", "Pa", "(0, 1e12]", "Young's modulus (Custom only)";
    "rail.section.poisson", "-", "[0, 0.5)", "Poisson's ratio (Custom only)";
    "rail.section.head_height", "m", "[0, 0.3]", "head top above the neutral axis (Custom only)";
    "rail.temperature_change", "K", "[-80, 80]", "rail temperature above the stress-free temperature; heating compresses CWR";
    "rail.thermal_expansion", "1/K", "[0, 1e-4]", "coefficient of thermal expansion (seed: 1.18e-5)";
    "rail.damping_ratio", "-", "[0, 0.5]", "Rayleigh damping ratio of the rail at damping_f1 and damping_f2 (est.)";
    "rail.damping_f1", "Hz", "(0, 1e5)", "lower Rayleigh frequency";
    "rail.damping_f2", "Hz", "(damping_f1, 1e5)", "upper Rayleigh frequency";
    "rail.elements_per_bay", "-", "[1, 200]", "Hermite elements between two sleepers (default 14)";
    "rail.ends", "-", "free | pinned | clamped", "rail end condition (pinned/clamped at the gravity-settled level)";
    "rail.initial_deformation", "m", "[[x, w], ...] with x increasing", "stress-free initial rail shape w0(x)";
    "track.model", "-", "discrete | rigid | lumped | winkler", "track model: FE rail on discrete supports, a rigid rail, one mass on a spring under the wheel, or the FE rail on a continuous foundation (meshed over bays x sleeper_spacing, elements_per_bay per bay)";
    "track.winkler.stiffness", "N/m^2", "(0, 1e10]", "foundation modulus per metre of rail (est. 3.46e7, the reference track's seat stiffness / spacing)";
    "track.winkler.damping", "N s/m^2", "[0, 1e8]", "foundation damping per metre of rail (est. 1.38e5, the pad damping / spacing)";
    "track.lumped.mass", "kg", "(0, 1e5]", "lumped track mass (est. 250 kg)";
    "track.lumped.stiffness", "N/m", "(0, 1e11]", "lumped track stiffness (est. 6.7e7 N/m, the reference track's static stiffness)";
    "track.lumped.damping", "N s/m", "[0, 1e8]", "lumped track damping (est.)";
    "track.bays", "-", "[7, 2000]", "number of sleeper bays (sleepers = bays + 1); for rigid/lumped tracks only the rail length";
    "track.sleeper_spacing", "m", "[0.2, 1.5]", "sleeper spacing (seed: 0.5435 m = 1840 sleepers/km)";
    "track.pads", "-", "fastened | one-sided", "pad law: fastened (two-sided) or one-sided everywhere";
    "track.pad_stiffness", "N/m", "(0, 1e11]", "rail pad stiffness per rail seat (est.)";
    "track.pad_damping", "N s/m", "[0, 1e8]", "rail pad damping (est.)";
    "track.sleeper_mass", "kg", "(0, 1e4]", "sleeper mass per rail seat (half sleeper, est.)";
    "track.ballast_stiffness", "N/m", "(0, 1e11]", "sleeper-ballast stiffness (one-sided) (Zhai et al. 2004)";
    "track.ballast_damping", "N s/m", "[0, 1e8]", "sleeper-ballast damping";
    "track.ballast_mass", "kg", "(0, 1e5]", "ballast mass per rail seat";
    "track.subballast_stiffness", "N/m", "(0, 1e11]", "ballast-subballast stiffness";
    "track.subballast_damping", "N s/m", "[0, 1e8]", "ballast-subballast damping";
    "track.subballast_mass", "kg", "(0, 1e5]", "sub-ballast mass per rail seat";
    "track.soil_stiffness", "N/m", "(0, 1e11]", "subballast-soil stiffness";
    "track.soil_damping", "N s/m", "[0, 1e8]", "subballast-soil damping";
    "track.soil_mass", "kg", "(0, 1e5]", "soil mass per rail seat";
    "track.base_stiffness", "N/m", "(0, 1e11]", "soil-rigid base stiffness";
    "track.base_damping", "N s/m", "[0, 1e8]", "soil-rigid base damping";
    "track.sleeper_overrides", "-", "list", "per-sleeper changes: {index, pad_gap [m], ballast_gap [m], pad_stiffness [N/m], ballast_stiffness [N/m]}";
    "track.midspan_contact.enabled", "-", "true | false", "one-sided rail-roadbed contact at mid-bay (seed)";
    "track.ballast_shear", "-", "table", "shear coupling of neighbouring ballast masses {stiffness [N/m], damping [N s/m]} (Zhai et al. 2004: 7.84e7, 8.0e4); widens the band (about 5x slower per step)";
    "track.ballast_shear.stiffness", "N/m", "[0, 1e11]", "shear stiffness between neighbouring ballast masses";
    "track.ballast_shear.damping", "N s/m", "[0, 1e8]", "shear damping between neighbouring ballast masses";
    "track.fastening", "-", "table", "clip fastening {clip_preload [N], clip_stiffness [N/m]} per rail seat: rail lifts off the pad only beyond the preload (omit: pads fastened two-sided)";
    "track.fastening.clip_preload", "N", "[0, 1e6]", "toe load of the clips of one rail seat (est. 2 x 10 kN for a Vossloh/Pandrol clip pair)";
    "track.fastening.clip_stiffness", "N/m", "[0, 1e10]", "vertical stiffness of the clips of one rail seat (est. 1e6 N/m)";
    "track.midspan_contact.gap", "m", "[0, 1]", "gap between rail and roadbed at mid-bay";
    "track.midspan_contact.stiffness", "N/m", "(0, 1e11]", "rail-roadbed contact stiffness (est.)";
    "track.midspan_contact.damping", "N s/m", "[0, 1e8]", "rail-roadbed contact damping (est.)";
    "contact.model", "-", "winkler | seed-literal | hertz-trajectory | hertz-profile", "wheel-rail contact law (MODEL.md §6)";
    "contact.hertz_constant", "N/m^1.5", "(0, 1e14]", "Hertz constant C_H given directly (omit to compute it from the elastic constants and radii)";
    "contact.rail_crown_radius", "m", "[0.05, 10]", "transverse crown radius of the rail head: elliptical Hertz (omit for circular Hertz with the wheel radius)";
    "contact.wheel_transverse_radius", "m", "[0.05, 100]", "transverse radius of the wheel tread (omit for a straight, cylindrical tread)";
    "contact.points", "-", "[11, 100001]", "number of points NP in the contact window (seed: 1001)";
    "contact.window_length", "m", "[0.01, 2]", "contact window length (omit for max(0.14 m, flat length + 0.04 m))";
    "contact.damping", "-", "none | lankarani-nikravesh | hunt-crossley", "contact damping law: D = 1 + (3/4)(1-e^2) v/v_max or 1 + (3/2)(1-e) v/v_max";
    "contact.restitution", "-", "(0, 1]", "coefficient of restitution e_C (est. 0.8)";
    "contact.min_approach_velocity", "m/s", "(0, 100]", "floor of the re-contact approach velocity (MODEL.md §6)";
    "contact.static_approach_velocity", "m/s", "(0, 100]", "approach velocity of the episode starting from static equilibrium";
    "contact.friction_law", "-", "coulomb | kalker", "longitudinal friction law (outputs only)";
    "contact.friction_coefficient", "-", "[0, 2]", "friction coefficient mu";
    "contact.slip_regularisation", "m/s", "(0, 1]", "sliding velocity over which Coulomb friction reaches mu F";
    "contact.creep_coefficient", "-", "(0, 1e6]", "linear creep coefficient per unit normal force (Kalker law: friction = k creepage F <= mu F); est. G a b C11 / P0 = 170 for the reference contact";
    "rail_geometry.points", "m", "[[x, dz], ...] with x increasing", "rail-top unevenness points (cubic Hermite between them)";
    "rail_geometry.csv", "-", "file path", "CSV file with columns x_m, dz_m (read by the CLI into points)";
    "rail_geometry.dips", "m", "list", "cosine dips {start [m], length [m], depth [m, positive down]}";
    "rail_geometry.defects", "m", "list", "local defects: {type = \"dipped-joint\" | \"squat\", position, length, depth} | {type = \"weld\", position, length, height} | {type = \"step-joint\", position, height, ramp_length}";
    "rail_geometry.random", "-", "table", "random irregularity: spectrum = fra-1..fra-6 | german-low | german-high | iso3095-limit, seed, wavelength_min [m], wavelength_max [m], components";
}

/// Looks up the documentation of a field path.
pub fn field_doc(path: &str) -> Option<&'static FieldDoc> {
    FIELDS.iter().find(|f| f.path == path)
}

/// One invalid field.
#[derive(Clone, Debug, PartialEq)]
pub struct FieldError {
    pub path: String,
    pub value: String,
    pub allowed: String,
    pub unit: String,
    pub reason: Option<String>,
}

impl fmt::Display for FieldError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{} = {}: allowed {}",
            self.path, self.value, self.allowed
        )?;
        if !self.unit.is_empty() && self.unit != "-" {
            write!(f, " {}", self.unit)?;
        }
        if let Some(r) = &self.reason {
            write!(f, " ({r})")?;
        }
        Ok(())
    }
}

/// All the invalid fields of a configuration.
#[derive(Clone, Debug, PartialEq)]
pub struct ConfigError(pub Vec<FieldError>);

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "invalid configuration ({} field(s)):", self.0.len())?;
        for e in &self.0 {
            writeln!(f, "  - {e}")?;
        }
        Ok(())
    }
}

impl std::error::Error for ConfigError {}

#[derive(Default)]
struct Checker {
    errors: Vec<FieldError>,
}

#[derive(Clone, Copy)]
enum Bound {
    Open(f64),
    Closed(f64),
}

impl Checker {
    /// An error whose `allowed` text is a numeric range in the field's unit.
    fn push_range(&mut self, path: &str, value: String, allowed: String) {
        let unit = field_doc(path).map_or("", |d| d.unit).to_string();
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

    fn positive(&mut self, path: &str, v: f64, max: f64) {
        self.range(path, v, Bound::Open(0.0), Bound::Closed(max));
    }

    fn non_negative(&mut self, path: &str, v: f64, max: f64) {
        self.range(path, v, Bound::Closed(0.0), Bound::Closed(max));
    }

    fn points(&mut self, path: &str, pts: &[[f64; 2]]) {
        for (i, p) in pts.iter().enumerate() {
            if !(p[0].is_finite() && p[1].is_finite()) {
                self.push(
                    &format!("{path}[{i}]"),
                    format!("{p:?}"),
                    "finite numbers".into(),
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

fn fmt_num(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v == 0.0 || (v.abs() >= 1e-3 && v.abs() < 1e6) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

impl Config {
    /// Flat length of the longest flat, used by the default contact window.
    pub fn longest_flat(&self) -> f64 {
        self.wheel
            .defects
            .iter()
            .chain(&self.wheel.trailing_defects)
            .map(|d| match d {
                WheelDefect::ChordFlat { length, .. }
                | WheelDefect::HaversineFlat { length, .. }
                | WheelDefect::ShallowFlat { length, .. } => *length,
                WheelDefect::Measured { .. } => 0.0,
            })
            .fold(0.0, f64::max)
    }

    pub fn window_length(&self) -> f64 {
        self.contact
            .window_length
            .unwrap_or_else(|| (self.longest_flat() + 0.04).max(0.14))
    }

    pub fn track_length(&self) -> f64 {
        self.track.bays as f64 * self.track.sleeper_spacing
    }

    /// Wheel position at t = 0.
    pub fn start_position(&self) -> f64 {
        self.vehicle.start_position.unwrap_or_else(|| {
            // Centre the span from the trailing wheel's start to the leading wheel's end.
            let travel = self.vehicle.speed() * self.simulation.duration;
            0.5 * (self.track_length() - travel + self.vehicle_span())
        })
    }

    /// Distance from the leading to the last wheel, m.
    pub fn vehicle_span(&self) -> f64 {
        match self.vehicle.model {
            VehicleModel::Bogie => self.vehicle.wheelbase,
            _ => 0.0,
        }
    }

    /// Wheel positions at the start and the end of the run.
    /// Positions covered by the wheels: from the last wheel at the start to the leading wheel
    /// at the end of the run.
    pub fn wheel_travel(&self) -> (f64, f64) {
        let x0 = self.start_position();
        (
            x0 - self.vehicle_span(),
            x0 + self.vehicle.speed() * self.simulation.duration,
        )
    }

    /// Bays for the wheel travel plus the window and three bays at each end.
    pub fn bays_needed(&self) -> usize {
        let a = self.track.sleeper_spacing;
        ((self.vehicle.speed() * self.simulation.duration
            + self.vehicle_span()
            + self.window_length())
            / a
            + 6.0)
            .ceil() as usize
    }

    /// Advice that does not stop a run: the wheel coming within three bays of a rail end,
    /// where the end condition starts to shape the response (MODEL.md §2).
    pub fn warnings(&self) -> Vec<String> {
        let mut w = Vec::new();
        let a = self.track.sleeper_spacing;
        let (x0, x1) = self.wheel_travel();
        if x0 < 3.0 * a || x1 > self.track_length() - 3.0 * a {
            w.push(format!(
                "the wheel travels over [{x0:.3}, {x1:.3}] m and comes within 3 bays ({:.3} m) of a rail end \
                 of the {:.3} m rail: the end condition shapes the response there; {} bays keep it away",
                3.0 * a,
                self.track_length(),
                self.bays_needed()
            ));
        }
        w
    }

    /// The Hertz constant C_H of the wheel–rail contact (MODEL.md §6).
    pub fn hertz_constant(&self) -> f64 {
        use crate::hertz;
        if let Some(h) = self.contact.hertz_constant {
            return h;
        }
        let sec = self.rail.section();
        let e_star = hertz::contact_modulus(
            self.wheel.youngs_modulus,
            self.wheel.poisson,
            sec.youngs_modulus,
            sec.poisson,
        );
        let r0 = self.wheel.nominal_radius;
        match self.contact.rail_crown_radius {
            None => hertz::circular(e_star, r0),
            Some(rr) => {
                let across = 1.0 / rr
                    + self
                        .contact
                        .wheel_transverse_radius
                        .map_or(0.0, |rt| 1.0 / rt);
                hertz::elliptical(e_star, 0.5 / r0, 0.5 * across)
            }
        }
    }

    /// m4 derived from the static wheel load (MODEL.md §1).
    pub fn m4(&self) -> f64 {
        let v = &self.vehicle;
        v.static_wheel_load / self.simulation.gravity - (v.m1 + v.m2 + v.m3)
    }

    /// Checks every field; returns all the problems at once.
    pub fn validate(&self) -> Result<(), ConfigError> {
        use Bound::*;
        let mut c = Checker::default();
        let s = &self.simulation;
        c.positive("simulation.duration", s.duration, 60.0);
        c.range(
            "simulation.time_step",
            s.time_step,
            Closed(1e-8),
            Closed(1e-3),
        );
        c.positive("simulation.output_interval", s.output_interval, 1.0);
        // The static wheel load is the weight of the vehicle masses: gravity must act.
        c.positive("simulation.gravity", s.gravity, 20.0);
        c.non_negative("simulation.loss_merge_gap", s.loss_merge_gap, 0.01);
        c.positive("simulation.impact_window", s.impact_window, 0.1);
        c.positive("simulation.newton_tolerance", s.newton_tolerance, 1e-6);
        if !(2..=500).contains(&s.max_newton_iterations) {
            c.push(
                "simulation.max_newton_iterations",
                s.max_newton_iterations.to_string(),
                "[2, 500]".into(),
                None,
            );
        }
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
        c.non_negative("vehicle.speed_kmh", v.speed_kmh, 500.0);
        c.positive("vehicle.static_wheel_load", v.static_wheel_load, 1e6);
        c.positive("vehicle.m1", v.m1, 1e4);
        c.positive("vehicle.m2", v.m2, 1e4);
        c.positive("vehicle.m3", v.m3, 1e5);
        for (p, x) in [
            ("vehicle.k12", v.k12),
            ("vehicle.k23", v.k23),
            ("vehicle.k34", v.k34),
        ] {
            c.positive(p, x, 1e12);
        }
        for (p, x) in [
            ("vehicle.c12", v.c12),
            ("vehicle.c23", v.c23),
            ("vehicle.c34", v.c34),
        ] {
            c.non_negative(p, x, 1e8);
        }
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
            c.range("vehicle.wheelbase", v.wheelbase, Closed(lo), Closed(5.0));
            c.positive("vehicle.bogie_pitch_inertia", v.bogie_pitch_inertia, 1e5);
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
        c.range(
            "wheel.nominal_radius",
            w.nominal_radius,
            Closed(0.2),
            Closed(1.0),
        );
        c.positive("wheel.youngs_modulus", w.youngs_modulus, 1e12);
        c.range("wheel.poisson", w.poisson, Closed(0.0), Open(0.5));
        if !(1..=4000).contains(&w.harmonics) {
            c.push(
                "wheel.harmonics",
                w.harmonics.to_string(),
                "[1, 4000]".into(),
                None,
            );
        }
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
                c.points(&format!("{p}.points"), points);
                for (k, q) in points.iter().enumerate() {
                    if !(0.0..period).contains(&q[0]) || q[1].abs() > 0.05 {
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
        if r.profile == RailProfileName::Custom {
            let sc = &r.section;
            c.positive("rail.section.area", sc.area, 0.1);
            c.positive("rail.section.inertia", sc.inertia, 1e-3);
            c.positive("rail.section.mass_per_length", sc.mass_per_length, 500.0);
            c.positive("rail.section.youngs_modulus", sc.youngs_modulus, 1e12);
            c.range("rail.section.poisson", sc.poisson, Closed(0.0), Open(0.5));
            c.non_negative("rail.section.head_height", sc.head_height, 0.3);
        }
        c.range(
            "rail.temperature_change",
            r.temperature_change,
            Closed(-80.0),
            Closed(80.0),
        );
        c.range(
            "rail.shear_coefficient",
            r.shear_coefficient,
            Open(0.0),
            Closed(1.0),
        );
        c.non_negative("rail.thermal_expansion", r.thermal_expansion, 1e-4);
        c.non_negative("rail.damping_ratio", r.damping_ratio, 0.5);
        c.range("rail.damping_f1", r.damping_f1, Open(0.0), Open(1e5));
        if r.damping_f1.is_finite() {
            c.range(
                "rail.damping_f2",
                r.damping_f2,
                Open(r.damping_f1),
                Open(1e5),
            );
        }
        if !(1..=200).contains(&r.elements_per_bay) {
            c.push(
                "rail.elements_per_bay",
                r.elements_per_bay.to_string(),
                "[1, 200]".into(),
                None,
            );
        }
        c.points("rail.initial_deformation", &r.initial_deformation);

        let t = &self.track;
        if !(7..=2000).contains(&t.bays) {
            c.push("track.bays", t.bays.to_string(), "[7, 2000]".into(), None);
        }
        c.range(
            "track.sleeper_spacing",
            t.sleeper_spacing,
            Closed(0.2),
            Closed(1.5),
        );
        for (p, x) in [
            ("track.pad_stiffness", t.pad_stiffness),
            ("track.ballast_stiffness", t.ballast_stiffness),
            ("track.subballast_stiffness", t.subballast_stiffness),
            ("track.soil_stiffness", t.soil_stiffness),
            ("track.base_stiffness", t.base_stiffness),
        ] {
            c.positive(p, x, 1e11);
        }
        for (p, x) in [
            ("track.pad_damping", t.pad_damping),
            ("track.ballast_damping", t.ballast_damping),
            ("track.subballast_damping", t.subballast_damping),
            ("track.soil_damping", t.soil_damping),
            ("track.base_damping", t.base_damping),
        ] {
            c.non_negative(p, x, 1e8);
        }
        c.positive("track.sleeper_mass", t.sleeper_mass, 1e4);
        c.positive("track.ballast_mass", t.ballast_mass, 1e5);
        c.positive("track.subballast_mass", t.subballast_mass, 1e5);
        c.positive("track.soil_mass", t.soil_mass, 1e5);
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
        if let Some(b) = &t.ballast_shear {
            c.range(
                "track.ballast_shear.stiffness",
                b.stiffness,
                Closed(0.0),
                Closed(1e11),
            );
            c.range(
                "track.ballast_shear.damping",
                b.damping,
                Closed(0.0),
                Closed(1e8),
            );
        }
        if let Some(f) = &t.fastening {
            c.range(
                "track.fastening.clip_preload",
                f.clip_preload,
                Closed(0.0),
                Closed(1e6),
            );
            c.range(
                "track.fastening.clip_stiffness",
                f.clip_stiffness,
                Closed(0.0),
                Closed(1e10),
            );
        }
        if t.model == TrackModel::Winkler {
            c.positive("track.winkler.stiffness", t.winkler.stiffness, 1e10);
            c.non_negative("track.winkler.damping", t.winkler.damping, 1e8);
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
        if t.model == TrackModel::Lumped {
            c.positive("track.lumped.mass", t.lumped.mass, 1e5);
            c.positive("track.lumped.stiffness", t.lumped.stiffness, 1e11);
            c.non_negative("track.lumped.damping", t.lumped.damping, 1e8);
        }
        let m = &t.midspan_contact;
        c.non_negative("track.midspan_contact.gap", m.gap, 1.0);
        c.positive("track.midspan_contact.stiffness", m.stiffness, 1e11);
        c.non_negative("track.midspan_contact.damping", m.damping, 1e8);

        let k = &self.contact;
        if !(11..=100_001).contains(&k.points) {
            c.push(
                "contact.points",
                k.points.to_string(),
                "[11, 100001]".into(),
                None,
            );
        }
        if let Some(l) = k.window_length {
            c.range("contact.window_length", l, Closed(0.01), Closed(2.0));
            if l.is_finite() && l < self.longest_flat() {
                c.push(
                    "contact.window_length",
                    fmt_num(l),
                    format!(">= the longest flat, {} m", fmt_num(self.longest_flat())),
                    None,
                );
            }
        }
        c.range("contact.restitution", k.restitution, Open(0.0), Closed(1.0));
        if let Some(h) = k.hertz_constant {
            c.range("contact.hertz_constant", h, Open(0.0), Closed(1e14));
        }
        if let Some(r) = k.rail_crown_radius {
            c.range("contact.rail_crown_radius", r, Closed(0.05), Closed(10.0));
        }
        if let Some(r) = k.wheel_transverse_radius {
            c.range(
                "contact.wheel_transverse_radius",
                r,
                Closed(0.05),
                Closed(100.0),
            );
        }
        c.positive(
            "contact.min_approach_velocity",
            k.min_approach_velocity,
            100.0,
        );
        c.positive(
            "contact.static_approach_velocity",
            k.static_approach_velocity,
            100.0,
        );
        c.non_negative("contact.friction_coefficient", k.friction_coefficient, 2.0);
        c.positive("contact.slip_regularisation", k.slip_regularisation, 1.0);
        c.positive("contact.creep_coefficient", k.creep_coefficient, 1e6);

        let g = &self.rail_geometry;
        c.points("rail_geometry.points", &g.points);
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
            c.range(
                "rail_geometry.random.wavelength_min",
                lo,
                Closed(1e-3),
                Open(hi.max(1e-3)),
            );
            c.range(
                "rail_geometry.random.wavelength_max",
                hi,
                Open(lo),
                Closed(200.0),
            );
            if !(10..=20_000).contains(&r.components) {
                c.push(
                    "rail_geometry.random.components",
                    r.components.to_string(),
                    "[10, 20000]".into(),
                    None,
                );
            }
        }
        for (i, d) in g.dips.iter().enumerate() {
            let p = format!("rail_geometry.dips[{i}]");
            c.range(&format!("{p}.length"), d.length, Open(0.0), Closed(10.0));
            c.range(&format!("{p}.depth"), d.depth, Closed(-0.05), Closed(0.05));
            c.range(&format!("{p}.start"), d.start, Closed(-1e6), Closed(1e6));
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
            Ok(())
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
            assert!(!f.doc.is_empty() && !f.range.is_empty(), "{}", f.path);
        }
        assert!(field_doc("vehicle.speed_kmh").is_some());
    }
}
