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

/// The depth of a flat whose length is swept (MODEL.md §4, `vtrack flat`): the core's one
/// relation.
pub use vtrack_core::flat::DepthRelation as FlatRelation;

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
    #[serde(default, rename = "axis", alias = "axes")]
    pub axes: Vec<Axis>,
}

/// Rolling time before the flat's leading edge reaches the rail in impact mode, s: the start
/// from static equilibrium sets off a transient of the moving load, and after 50 ms the peak
/// is within 0.25 % of that after 150 ms (measured at 30 and 70 km/h, 60 and 120 mm flats;
/// 20 ms left 0.4 %, a fixed bay plus a flat length 1 %).
pub const RUN_UP_TIME: f64 = 0.05;

fn run_up_time() -> f64 {
    RUN_UP_TIME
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
    ("kam-calibration", "the full-model cases the shipped KAM calibration is fitted on (Latin hypercube, mid-span)", KAM_CALIBRATION),
    ("kam-worn", "worn (shallow) flats for KAM's depth correction (Latin hypercube, 30-100 % of the chord depth, mid-span)", KAM_WORN),
    ("kam-holdout", "cases the KAM calibration did not see, to check it (V 20-120 km/h, L_F 20-120 mm, R_W 0.42-0.625 m, P0 50-150 kN)", KAM_HOLDOUT),
    ("kam-vs-methods-156", "KAM, Hertz drop, Jenkins P1/P2 and the full model against speed: L_F 100 mm, depth 1.56 mm, R 0.475 m (seed ch. 4)", KAM_VS_METHODS_156),
    ("kam-vs-methods-090", "the same with depth 0.9 mm and Nielsen's linear and non-linear contact as full-model runs (seed ch. 4)", KAM_VS_METHODS_090),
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

/// The box both KAM calibration sweeps sample (V, L_F, R_W, P0), one literal for both.
macro_rules! kam_box {
    () => {
        r#"[[axis]]
key = "vehicle.speed_kmh"
from = 15
to = 125
[[axis]]
key = "flat.length_mm"
from = 15
to = 125
[[axis]]
key = "wheel.nominal_radius"
from = 0.40
to = 0.65
[[axis]]
key = "vehicle.static_wheel_load_kn"
from = 40
to = 160
"#
    };
}

const KAM_CALIBRATION: &str = concat!(
    r#"
title = "KAM calibration: chord flats, impact at mid-span, reference track (R65, 0.5435 m, reference supports)"
preset = "zygiene2015"
set = ["simulation.time_step=1e-5", "contact.points=401"]
mode = "impact"
impact_bay_fraction = 0.5
sampling = "latin-hypercube"
samples = 240
seed = 20151
plots = ["impact_force_above_static_n", "kam_xi_c", "kam_l0_m", "psi_rad"]
notes = ["Regenerate the shipped calibration: vtrack sweep --preset kam-calibration --out kam-cal, the same with kam-worn and kam-holdout, then vtrack kam fit kam-cal --worn kam-worn --holdout kam-hold --out crates/vtrack-impact/calibration/reference.toml."]
"#,
    kam_box!()
);

const KAM_WORN: &str = concat!(
    r#"
title = "KAM depth correction: worn flats, 30-100 % of the chord depth (shallow flats), mid-span, reference track"
preset = "zygiene2015"
set = ["simulation.time_step=1e-5", "contact.points=401"]
mode = "impact"
impact_bay_fraction = 0.5
sampling = "latin-hypercube"
samples = 400
seed = 20151
plots = ["impact_force_above_static_n", "flat_depth_m"]
"#,
    kam_box!(),
    r#"[[axis]]
key = "flat.depth_fraction"
from = 0.3
to = 1.0
"#
);

const KAM_HOLDOUT: &str = r#"
title = "KAM check: cases the calibration did not see (chord flats, mid-span, reference track)"
preset = "zygiene2015"
set = ["simulation.time_step=1e-5", "contact.points=401"]
mode = "impact"
impact_bay_fraction = 0.5
sampling = "sobol"
samples = 100
seed = 7
plots = ["impact_force_above_static_n", "kam_f_max_n"]
[[axis]]
key = "vehicle.speed_kmh"
from = 20
to = 120
[[axis]]
key = "flat.length_mm"
from = 20
to = 120
[[axis]]
key = "wheel.nominal_radius"
from = 0.42
to = 0.625
[[axis]]
key = "vehicle.static_wheel_load_kn"
from = 50
to = 150
"#;

const KAM_VS_METHODS_156: &str = r#"
title = "KAM against the other methods and the full model: L_F 100 mm, depth 1.56 mm, R 0.475 m, 100 kN, static load excluded (seed ch. 4)"
preset = "zygiene2015"
set = ["simulation.time_step=1e-5", "contact.points=401", "wheel.nominal_radius=0.475"]
mode = "impact"
impact_bay_fraction = 0.5
plots = ["impact_force_above_static_n+kam_f_max_n+hertz_drop_n+hertz_drop_capped_n+jenkins_p1_n+jenkins_p2_n", "contact_loss_count"]
notes = ["impact_force_above_static_n is the full model (winkler contact); the other lines are the closed-form methods on the same inputs. KAM uses the shipped calibration, fitted on chord flats: the 1.56 mm flat (shallower than the 2.64 mm chord of 100 mm on R 0.475 m) enters by the depth scaling of S.3.3, and 10 km/h lies below the calibrated speeds."]
[[axis]]
key = "vehicle.speed_kmh"
values = [10, 20, 30, 40, 50, 60, 70, 80, 90, 100]
[[axis]]
key = "flat.length_mm"
values = [100]
[[axis]]
key = "flat.depth_mm"
values = [1.56]
"#;

const KAM_VS_METHODS_090: &str = r#"
title = "KAM against Nielsen linear and non-linear (full-model runs), Hertz drop and Jenkins: L_F 100 mm, depth 0.9 mm, R 0.475 m, 100 kN, static load excluded (seed ch. 4)"
preset = "zygiene2015"
set = ["simulation.time_step=1e-5", "contact.points=401", "wheel.nominal_radius=0.475"]
mode = "impact"
impact_bay_fraction = 0.5
plots = ["impact_force_above_static_n+kam_f_max_n+hertz_drop_n+hertz_drop_capped_n+jenkins_p1_n+jenkins_p2_n", "min_contact_force_n"]
notes = ["contact.model: winkler = the full model; hertz-trajectory = Nielsen non-linear (one Hertz spring with loss of contact); hertz-linearised = Nielsen linear (the spring linearised at the static load, bilateral). The closed-form lines do not depend on the contact model and are drawn once."]
[[axis]]
key = "vehicle.speed_kmh"
values = [10, 20, 30, 40, 43, 50, 56, 60, 70, 80, 90, 100]
[[axis]]
key = "contact.model"
values = ["winkler", "hertz-trajectory", "hertz-linearised"]
[[axis]]
key = "flat.length_mm"
values = [100]
[[axis]]
key = "flat.depth_mm"
values = [0.9]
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
