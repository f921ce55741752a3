//! A sweep definition: the base case, the axes and how they combine, the run mode, and what is
//! kept. Read from TOML (`vtrack sweep SWEEP.toml`) or a built-in preset ([`preset`]).
//!
//! ```toml
//! preset = "zygiene2015"                 # or config = "case.toml"
//! set = ["simulation.time_step=1e-5"]    # overrides, as --set
//! mode = "impact"                        # impact | run
//! sampling = "grid"                      # grid | latin-hypercube | sobol
//! [[axis]]
//! key = "vehicle.speed_kmh"
//! values = [20, 60, 100]
//! [[axis]]
//! key = "flat.length_mm"                 # a derived key
//! from = 20
//! to = 120
//! count = 6
//! ```

use serde::{Deserialize, Serialize};

/// How the axes combine into cases.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Sampling {
    /// Every combination (zipped axes advance together).
    #[default]
    Grid,
    /// `samples` cases, each axis's range cut into `samples` strata used once each.
    LatinHypercube,
    /// The first `samples` points of the Sobol sequence (Joe & Kuo direction numbers).
    Sobol,
}

/// What one case simulates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// From static equilibrium through `impacts` passages of the flat of `wheel.defects[0]` to
    /// the decay of the last impact, placed at `impact_bay_fraction` of a bay.
    #[default]
    Impact,
    /// The configured duration.
    Run,
}

/// What is kept of each case besides its row.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Keep {
    #[default]
    Summary,
    /// The full run folder of each case in `cases/ID/`.
    All,
}

/// Where an impact-mode case puts its impact.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ImpactPosition {
    /// The peak contact force lands at the requested bay fraction: the case is placed by the
    /// flat's geometry, a coarse pilot run (Δt ≥ 2e-5 s, NP ≤ 201) measures the peak's offset,
    /// and the case runs shifted by it (corrected once more if still over 1 % of a bay).
    #[default]
    Peak,
    /// The flat's centre reaches the contact at the requested bay fraction (one run).
    Flat,
}

/// The depth of a flat whose length is swept (MODEL.md §4, `vtrack flat`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FlatRelation {
    /// A new flat: the chord, depth R(1 − √(1 − (L/2R)²)).
    #[default]
    Chord,
    /// A rounded (worn) flat, haversine profile with Zhu's depth L²/(16R).
    Rounded,
    /// A chord-shaped flat as deep as the sagitta L²/(8R) (Pieringer, Wu, Steenbergen).
    Sagitta,
}

/// One axis: a key and its values (a list, or a linear or logarithmic range).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// A configuration path (`vehicle.speed_kmh`, `wheel.defects[0].length`) or a derived key
    /// (see [`crate::DERIVED_KEYS`]).
    pub key: String,
    #[serde(default)]
    pub values: Option<Vec<toml::Value>>,
    #[serde(default)]
    pub from: Option<f64>,
    #[serde(default)]
    pub to: Option<f64>,
    #[serde(default)]
    pub count: Option<usize>,
    #[serde(default)]
    pub scale: Scale,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scale {
    #[default]
    Linear,
    Log,
}

fn one() -> usize {
    1
}

fn mid_span() -> f64 {
    0.5
}

/// A whole sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Definition {
    /// What the sweep is for (shown in the report).
    #[serde(default)]
    pub title: String,
    #[serde(default)]
    pub preset: Option<String>,
    /// A configuration file, relative to the sweep file.
    #[serde(default)]
    pub config: Option<String>,
    /// `path=value` overrides of the base case, as `--set`.
    #[serde(default)]
    pub set: Vec<String>,
    #[serde(default)]
    pub mode: Mode,
    #[serde(default = "one")]
    pub impacts: usize,
    /// Where the (first) impact strikes in impact mode unless an axis sets it: 0 over a
    /// sleeper, 0.5 at mid-span (the seed's KAM assumption).
    #[serde(default = "mid_span")]
    pub impact_bay_fraction: f64,
    #[serde(default)]
    pub impact_position: ImpactPosition,
    /// Rolling time before the flat reaches the rail in impact mode, s (the start transient
    /// of the moving load decays over it).
    #[serde(default = "run_up_time")]
    pub run_up_time: f64,
    #[serde(default)]
    pub flat_relation: FlatRelation,
    #[serde(default)]
    pub sampling: Sampling,
    #[serde(default)]
    pub samples: usize,
    #[serde(default = "one_u64")]
    pub seed: u64,
    /// Groups of axis keys whose values advance together.
    #[serde(default)]
    pub zip: Vec<Vec<String>>,
    #[serde(default)]
    pub keep: Keep,
    /// Outputs drawn against the axes (default: peak force, dynamic factor, largest pad force).
    #[serde(default)]
    pub plots: Vec<String>,
    /// Remarks printed with the results (e.g. what a preset's figure assumes).
    #[serde(default)]
    pub notes: Vec<String>,
    #[serde(default, rename = "axis")]
    pub axes: Vec<Axis>,
}

fn run_up_time() -> f64 {
    crate::case::RUN_UP_TIME
}

fn one_u64() -> u64 {
    1
}

impl Definition {
    /// Parses a sweep file's text; `what` names it in errors.
    pub fn from_toml(text: &str, what: &str) -> Result<Definition, String> {
        toml::from_str(text).map_err(|e| format!("{what}: {e}"))
    }

    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_default()
    }
}

/// The built-in sweeps: (name, description, TOML).
pub const PRESETS: &[(&str, &str, &str)] = &[
    ("fig-s43", "peak force against speed 10-120 km/h for flat lengths 20-120 mm (seed Fig. S.4.3)", FIG_S43),
    ("fig-s44", "peak force against speed for wheel radii 0.475, 0.495 and 0.625 m, L_F = 100 mm (seed Fig. S.4.4)", FIG_S44),
    ("load-speed", "m1 displacement amplitude and frequency against speed for wheel loads 50-150 kN (seed ch. 4)", LOAD_SPEED),
    ("impact-position", "spread of the peak force with where the flat strikes in the bay (0 = over a sleeper, 0.5 = mid-span)", IMPACT_POSITION),
    ("smoke", "four short impact cases (CI and a first try)", SMOKE),
];

/// A built-in sweep by name.
pub fn preset(name: &str) -> Option<Definition> {
    PRESETS
        .iter()
        .find(|p| p.0 == name)
        .and_then(|p| Definition::from_toml(p.2, p.0).ok())
}

const FIG_S43: &str = r#"
title = "Fig. S.4.3: peak contact force against speed, one line per flat length (R = 0.495 m, 100 kN, impact at mid-span)"
preset = "zygiene2015"
set = ["simulation.time_step=1e-5", "contact.points=401", "wheel.nominal_radius=0.495", "vehicle.static_wheel_load=100e3"]
mode = "impact"
impact_bay_fraction = 0.5
plots = ["peak_contact_force_n", "impact_force_above_static_n", "dynamic_factor", "largest_pad_force_n"]
[[axis]]
key = "vehicle.speed_kmh"
values = [10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 110, 120]
[[axis]]
key = "flat.length_mm"
values = [20, 40, 60, 80, 100, 120]
"#;

const FIG_S44: &str = r#"
title = "Fig. S.4.4: peak contact force against speed, one line per wheel radius (L_F = 100 mm chord flat, 100 kN, mid-span)"
preset = "zygiene2015"
set = ["simulation.time_step=1e-5", "contact.points=401", "vehicle.static_wheel_load=100e3"]
mode = "impact"
impact_bay_fraction = 0.5
plots = ["peak_contact_force_n", "impact_force_above_static_n", "flat_depth_m"]
notes = ["A 100 mm chord flat is 2.53 mm deep on a 0.495 m wheel, 2.64 mm on 0.475 m and 2.00 mm on the 0.625 m wheel of the 2TE121 locomotive (Ø 1250 mm): the figure's constant depth of 2.53 mm is not geometric for the locomotive wheel. This sweep keeps the geometric chord depth of each radius (column flat_depth_m)."]
[[axis]]
key = "vehicle.speed_kmh"
values = [10, 20, 30, 40, 50, 60, 70, 80, 90, 100, 110, 120]
[[axis]]
key = "wheel.nominal_radius"
values = [0.475, 0.495, 0.625]
[[axis]]
key = "flat.length_mm"
values = [100]
"#;

const LOAD_SPEED: &str = r#"
title = "m1 displacement amplitude and dominant frequency against speed, one line per static wheel load (reference flat, mid-span)"
preset = "zygiene2015"
set = ["simulation.time_step=1e-5", "contact.points=401"]
mode = "impact"
plots = ["m1_displacement_amplitude_m", "m1_dominant_frequency_hz", "peak_contact_force_n"]
[[axis]]
key = "vehicle.speed_kmh"
values = [20, 40, 60, 80, 100, 120]
[[axis]]
key = "vehicle.static_wheel_load_kn"
values = [50, 75, 100, 125, 150]
"#;

const IMPACT_POSITION: &str = r#"
title = "Peak contact force against where the flat strikes in the bay, one line per speed (reference flat)"
preset = "zygiene2015"
set = ["simulation.time_step=1e-5", "contact.points=401"]
mode = "impact"
plots = ["peak_contact_force_n", "largest_pad_force_n", "impact_bay_fraction"]
[[axis]]
key = "impact_bay_fraction"
from = 0.0
to = 0.5
count = 11
[[axis]]
key = "vehicle.speed_kmh"
values = [40, 80, 120]
"#;

const SMOKE: &str = r#"
title = "Smoke test: two speeds and two flat lengths, coarse"
preset = "zygiene2015"
set = ["simulation.time_step=2e-5", "contact.points=201"]
mode = "impact"
plots = ["peak_contact_force_n"]
[[axis]]
key = "vehicle.speed_kmh"
values = [60, 100]
[[axis]]
key = "flat.length_mm"
values = [60, 100]
"#;
