//! Closed-form impact forces of a wheel flat (MODEL.md §9; seed S.3.1–S.3.3 and chapter 4).
//!
//! - [`kam`]: the KAM curve F_dinam(ξ) and reconstruction R1 (physical form with effective
//!   parameters); [`calibration`]: the fitted parameters with their domain and error, R1 or
//!   reading R3 (per-impact curve fit, then regression), and the calibration that ships;
//! - [`methods`]: the methods KAM is compared with (Hertz drop impact, Jenkins P1/P2);
//!   [`method`]: one trait for all of them (one case and a batch, validity, own error);
//! - [`shape`]: the KAM curve fitted to one full-model force history (R3's first step);
//! - [`fit`]: least squares (Levenberg–Marquardt with standard errors, linear regression,
//!   k-fold cross-validation).
//!
//! Everything here is plain arithmetic on [`ImpactInput`]s: no files, no allocation per case.

pub mod calibration;
pub mod fit;
pub mod kam;
pub mod method;
pub mod methods;
pub mod shape;

pub use calibration::Calibration;
pub use kam::{KamCurve, R1};
pub use method::{HertzConstant, ImpactMethod, Vehicle};
use vtrack_core::config::{Config, VehicleModel, WheelDefect};

/// One impact case in SI units: what KAM and the comparison methods take.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactInput {
    /// Running speed V, m/s.
    pub speed: f64,
    /// Flat length L_F (chord), m.
    pub flat_length: f64,
    /// Flat depth Δ, m (the chord's Δ_F = R(1 − cos θ_F) for a new flat; less when worn).
    pub flat_depth: f64,
    /// Nominal wheel radius R_W, m.
    pub wheel_radius: f64,
    /// Static wheel load P0, N.
    pub static_load: f64,
    /// Deviation angle Ψ of the deflected rail from the horizontal, rad (0: level rail).
    pub psi: f64,
}

impl ImpactInput {
    /// A new (chord) flat: depth Δ_F = R(1 − cos θ_F).
    pub fn chord(speed: f64, flat_length: f64, wheel_radius: f64, static_load: f64) -> Self {
        Self {
            speed,
            flat_length,
            flat_depth: chord_depth(flat_length, wheel_radius),
            wheel_radius,
            static_load,
            psi: 0.0,
        }
    }

    /// Half the angle the chord subtends at the wheel centre, θ_F = asin(L_F / 2R_W).
    pub fn theta(&self) -> f64 {
        (0.5 * self.flat_length / self.wheel_radius)
            .clamp(-1.0, 1.0)
            .asin()
    }

    /// Δ/Δ_F: the depth scaling of S.3.3 (1 for a new flat, at most 1).
    pub fn depth_ratio(&self) -> f64 {
        let full = chord_depth(self.flat_length, self.wheel_radius);
        if full > 0.0 {
            (self.flat_depth / full).min(1.0)
        } else {
            0.0
        }
    }
}

impl ImpactInput {
    /// The first flat of a configured wheel as an impact case (None without a parametric
    /// flat: a measured tread has no single length and depth).
    pub fn from_config(cfg: &Config) -> Option<Self> {
        let (flat_length, flat_depth) = flat_size(cfg)?;
        Some(Self {
            speed: cfg.vehicle.speed(),
            flat_length,
            flat_depth,
            wheel_radius: cfg.wheel.nominal_radius,
            static_load: cfg.vehicle.static_wheel_load,
            psi: 0.0,
        })
    }
}

/// The length and depth of the first flat of a configuration, m (a chord flat's depth from
/// its geometry).
pub fn flat_size(cfg: &Config) -> Option<(f64, f64)> {
    let r = cfg.wheel.nominal_radius;
    match cfg.wheel.defects.first()? {
        WheelDefect::ChordFlat { length, .. } => Some((*length, chord_depth(*length, r))),
        WheelDefect::HaversineFlat { length, depth, .. }
        | WheelDefect::ShallowFlat { length, depth, .. } => Some((*length, *depth)),
        WheelDefect::Measured { .. } => None,
    }
}

/// The unsprung mass that strikes the rail: m1 + m2 (contact mass and wheelset), m1 alone
/// for the single-mass vehicle, kg.
pub fn unsprung_mass(cfg: &Config) -> f64 {
    match cfg.vehicle.model {
        VehicleModel::SingleMass => cfg.vehicle.m1,
        _ => cfg.vehicle.m1 + cfg.vehicle.m2,
    }
}

/// Every closed-form method on one configured case, dynamic force above static, N.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MethodForces {
    pub kam: f64,
    /// Whether the case lies in the calibration's domain.
    pub kam_in_domain: bool,
    pub hertz_drop: f64,
    pub hertz_drop_capped: f64,
    /// None where the track is not discrete (its Jenkins parameters are not derived).
    pub jenkins_p1: Option<f64>,
    pub jenkins_p2: Option<f64>,
}

/// The methods of [`Method`] on the configured case with the calibration `cal` (None
/// without a parametric flat), each through [`ImpactMethod`].
pub fn method_forces(cfg: &Config, cal: &Calibration) -> Option<MethodForces> {
    let c = ImpactInput::from_config(cfg)?;
    let v = Vehicle {
        mass: unsprung_mass(cfg),
        hertz: HertzConstant::Given(cfg.hertz_constant()),
        track: methods::JenkinsTrack::from_config(cfg).ok(),
    };
    let f = |m: Method| m.build(cal, &v).map(|m| m.f_max(&c));
    Some(MethodForces {
        kam: f(Method::Kam)?,
        kam_in_domain: cal.violations(&c).is_empty(),
        hertz_drop: f(Method::HertzDrop)?,
        hertz_drop_capped: f(Method::HertzDropCapped)?,
        jenkins_p1: f(Method::JenkinsP1),
        jenkins_p2: f(Method::JenkinsP2),
    })
}

/// Geometric depth of a chord flat, Δ_F = R(1 − cos θ_F) (MODEL.md §4): the core's.
pub use vtrack_core::flat::chord_depth;

/// The closed-form methods, by name (`vtrack kam predict --method`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// KAM with a calibration (MODEL.md §9).
    Kam,
    /// Hertz drop impact with the kinematic approach velocity V sin θ_F.
    HertzDrop,
    /// Hertz drop impact with the approach velocity capped by free fall.
    HertzDropCapped,
    /// Jenkins et al. 1974, the high-frequency force P1.
    JenkinsP1,
    /// Jenkins et al. 1974, the low-frequency force P2.
    JenkinsP2,
}

impl Method {
    pub const ALL: [(&'static str, Method); 5] = [
        ("kam", Method::Kam),
        ("hertz-drop", Method::HertzDrop),
        ("hertz-drop-capped", Method::HertzDropCapped),
        ("jenkins-p1", Method::JenkinsP1),
        ("jenkins-p2", Method::JenkinsP2),
    ];

    pub fn name(self) -> &'static str {
        Self::ALL.iter().find(|(_, m)| *m == self).unwrap().0
    }

    pub fn parse(s: &str) -> Result<Self, String> {
        Self::ALL
            .iter()
            .find(|(n, _)| *n == s)
            .map(|(_, m)| *m)
            .ok_or_else(|| {
                let names: Vec<_> = Self::ALL.iter().map(|(n, _)| *n).collect();
                format!("unknown method '{s}': one of {}", names.join(", "))
            })
    }
}
