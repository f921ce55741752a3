//! Configuration of a run: plain data (serde), SI units, validated once before any work.
//!
//! - this module: the schema (one serde struct per section; defaults are the reference case
//!   `zygiene2015`, MODEL.md §10) and quantities derived from it (travel, window, Hertz
//!   constant);
//! - [`fields`]: every leaf once, with unit, typed range and meaning;
//! - `validate`: `Config` → [`Valid`] or a [`ConfigError`] naming every invalid field;
//! - [`path`]: get and set by dotted path, and reading a configuration from a value tree.

mod error;
pub mod fields;
pub mod path;
mod validate;

pub use error::{ConfigError, FieldError};
pub use fields::{Bound, Field, Range, FIELDS};
pub use validate::{Valid, MAX_POINTS};

use crate::rail::RailSection;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    pub simulation: RunSettings,
    pub vehicle: Vehicle,
    pub wheel: Wheel,
    pub rail: Rail,
    pub track: Track,
    pub contact: Contact,
    pub rail_geometry: RailGeometry,
    pub wayside: Wayside,
}

/// Measuring zones of a wayside detector on this track (what each zone records is reported by
/// the front end's detector observer; the model does not change).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Wayside {
    pub zones: Vec<MeasuringZone>,
}

/// One measuring zone.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, tag = "type", rename_all = "kebab-case")]
pub enum MeasuringZone {
    /// A strain-gauge pair at two rail sections `start` and `start + length` (m): the shear
    /// difference, the load applied between them.
    Shear { start: f64, length: f64 },
    /// An instrumented rail seat: the pad force of sleeper `sleeper` (0-based).
    Seat { sleeper: usize },
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
/// Time integration and outputs (the `[simulation]` table).
pub struct RunSettings {
    pub duration: f64,
    pub time_step: f64,
    pub output_interval: f64,
    pub gravity: f64,
    pub loss_merge_gap: f64,
    pub impact_window: f64,
    pub newton_tolerance: f64,
    pub max_newton_iterations: u32,
}

impl Default for RunSettings {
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
    /// 3.46e7 N/m²), and the pad damping per metre, 7.5e4 / 0.5435 = 1.38e5 N s/m² (est.).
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
    /// 250 kg and 1e5 N s/m (est.).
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
    /// A finite-element span that travels with the vehicle along the `bays` of the track
    /// (omit: the whole track is the model). See [`crate::window`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<TrackWindow>,
}

/// The travelling track window (issue 26): the FE model spans `bays` bays around the wheels
/// and moves one bay at a time with them along the whole track; its ends absorb the waves
/// that reach them (see [`crate::window`]).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackWindow {
    /// Bays of the window (omit: the shortest in which a wave leaving the wheel has decayed by
    /// `attenuation_db` when it comes back from a window end).
    pub bays: Option<usize>,
    /// Round-trip attenuation that sizes the default window, dB.
    pub attenuation_db: f64,
}

impl Default for TrackWindow {
    fn default() -> Self {
        Self {
            bays: None,
            attenuation_db: 40.0,
        }
    }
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
            window: None,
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
    /// The Hertz spring of `hertz-trajectory` linearised about the static wheel load,
    /// k_H = (3/2) C_H^(2/3) P0^(1/3), bilateral: it pulls and never loses contact (MODEL.md §9,
    /// Nielsen & Igeland, JSV 187, 1995).
    HertzLinearised,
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
    #[serde(rename = "fra-1", alias = "fra1")]
    Fra1,
    #[serde(rename = "fra-2", alias = "fra2")]
    Fra2,
    #[serde(rename = "fra-3", alias = "fra3")]
    Fra3,
    #[serde(rename = "fra-4", alias = "fra4")]
    Fra4,
    #[serde(rename = "fra-5", alias = "fra5")]
    Fra5,
    #[serde(rename = "fra-6", alias = "fra6")]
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
    /// Least number of spectral lines in the band (the inverse-FFT grid may hold more).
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
        let (period, dt) = (self.contact_period(), self.simulation.time_step);
        if dt > 0.1 * period {
            w.push(format!(
                "simulation.time_step = {dt:e} s is coarser than a tenth of the contact period \
                 ({period:.3e} s: m1 = {} kg on the Hertz spring linearised at the static load): \
                 the impact is not resolved and its peak is overestimated; use at most {:.1e} s",
                self.vehicle.m1,
                0.1 * period
            ));
        }
        w
    }

    /// Period of the contact mass m1 on the Hertz spring linearised at the static wheel load,
    /// k = (3/2) C_H^(2/3) P0^(1/3) (MODEL.md §6), s.
    pub fn contact_period(&self) -> f64 {
        let k = 1.5 * self.hertz_constant().powf(2.0 / 3.0) * self.vehicle.static_wheel_load.cbrt();
        std::f64::consts::TAU * (self.vehicle.m1 / k).sqrt()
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
}
