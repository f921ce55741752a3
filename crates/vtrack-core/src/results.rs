//! Results of a run (MODEL.md §8): an observer that collects the time series, contact losses,
//! sleeper and impact statistics and spectra, and the summary it produces at the end.
//!
//! Everything that needs the full rate (peaks, losses, impact pad-force rises) is tracked at
//! every step; tables are decimated to the output interval.

use crate::config::Config;
use crate::model::Model;
use crate::observer::{Flow, Observer, Step};
use crate::solver::SolverStats;
use crate::spectrum::{amplitude_spectrum, Spectrum};
use serde::{Deserialize, Serialize};
use std::f64::consts::TAU;

/// Columns of the time series, named with their unit.
pub const SERIES_COLUMNS: &[&str] = &[
    "time_s",
    "wheel_position_m",
    "contact_force_n",
    "contact_points",
    "patch_length_m",
    "z1_m",
    "z2_m",
    "z3_m",
    "z4_m",
    "v1_m_s",
    "v2_m_s",
    "v3_m_s",
    "v4_m_s",
    "a1_m_s2",
    "a2_m_s2",
    "a3_m_s2",
    "a4_m_s2",
    "rail_deflection_m",
    "sliding_velocity_m_s",
    "creepage",
    "friction_force_n",
    "friction_torque_n_m",
    "normal_moment_n_m",
    "newton_iterations",
    "contact_force_2_n",
];

/// Number of time-series columns.
pub const NCOL: usize = SERIES_COLUMNS.len();

/// Spectra above this frequency are searched for peaks (MODEL.md §8 / issue).
pub const PEAK_SEARCH_MIN_HZ: f64 = 20.0;
/// Most samples kept for the whole-run spectra: beyond, the signal is taken as means over
/// blocks of whole steps. The FFT of the whole run (and its plots) is what grew a long run's
/// memory once the tables were streamed (a 10 s run peaked at 4× a 0.56 s one); 2¹⁷ keeps the
/// whole-run spectrum to 10 kHz for runs up to 6.5 s (Nyquist 1/(2 · block · Δt)) and to
/// 6.5 kHz at 10 s. The reference run (560 000 steps) takes means of 5 steps (5 µs): a 0.4 %
/// attenuation at 10 kHz, 1e-6 at 100 Hz. The impact spectra use the same samples.
const MAX_SPECTRUM_SAMPLES: usize = 1 << 17;

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ContactLoss {
    pub start_s: f64,
    pub end_s: f64,
    pub duration_s: f64,
    /// Leading wheel's position when the contact was lost, m.
    pub wheel_position_m: f64,
    /// The flat (index in wheel.defects) passing the contact then, if any.
    pub defect: Option<usize>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SleeperPeak {
    pub index: usize,
    pub x_m: f64,
    pub static_pad_force_n: f64,
    pub peak_pad_force_n: f64,
    pub peak_time_s: f64,
    pub peak_ballast_force_n: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct SleeperIncrease {
    pub index: usize,
    pub increase_n: f64,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Impact {
    pub time_s: f64,
    pub x_m: f64,
    pub peak_contact_force_n: f64,
    pub nearest_sleeper: usize,
    pub offset_from_sleeper_m: f64,
    /// The offset as a fraction of the sleeper spacing, in [−½, ½] (0 over a sleeper, ±½ at
    /// mid-bay).
    pub bay_fraction: f64,
    /// Which wheel (0 = leading) and which of its defects (index in wheel.defects, or
    /// wheel.trailing_defects for wheel 1) caused it.
    pub wheel: usize,
    pub defect: usize,
    pub sleeper_force_increase: Vec<SleeperIncrease>,
}

#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct Summary {
    pub preset: Option<String>,
    pub completed: bool,
    pub dofs: usize,
    pub steps: usize,
    pub dt_s: f64,
    pub duration_s: f64,
    pub wall_time_s: f64,
    pub contact_points: usize,
    pub static_contact_force_n: f64,
    pub peak_contact_force_n: f64,
    pub peak_contact_force_time_s: f64,
    pub min_contact_force_n: f64,
    pub dynamic_factor: f64,
    pub contact_losses: Vec<ContactLoss>,
    pub contact_loss_count: usize,
    pub sleepers: Vec<SleeperPeak>,
    pub impacts: Vec<Impact>,
    pub contact_force_spectrum_peak_hz: Option<f64>,
    pub contact_force_spectrum_peak_n: Option<f64>,
    pub wheel_acceleration_spectrum_peak_hz: Option<f64>,
    pub wheel_acceleration_spectrum_peak_m_s2: Option<f64>,
    pub impact_spectrum_peak_hz: Option<f64>,
    pub impact_spectrum_peak_n: Option<f64>,
    pub impact_spectrum_window_s: Option<[f64; 2]>,
    pub approach_velocity_rule: String,
    pub newton_iterations_mean: f64,
    pub newton_iterations_max: usize,
    pub refactorisations: usize,
    /// Steps whose Newton iterations cycled and were accepted at 1000× the tolerance.
    pub newton_loose_steps: usize,
    /// Steps whose predictor sweep this case shared with other cases in lockstep (bookkeeping:
    /// the results are the same bits either way).
    #[serde(default)]
    pub lockstep_steps: usize,
    /// The travelling track window of the run (absent without one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub window: Option<WindowSummary>,
}

/// How a run's travelling window was laid out and moved ([`crate::window`]).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct WindowSummary {
    pub bays: usize,
    /// Least decay rate of the track over 20–2000 Hz, dB/m, and its frequency, Hz.
    pub decay_db_per_m: f64,
    pub design_frequency_hz: f64,
    /// Bays the window moved on, and the moves that changed the operator (refactorised).
    pub shifts: usize,
    pub shift_refactorisations: usize,
}

/// One scalar of a run's summary, named once for every view of it (terminal table, report
/// page, `vtrack compare`, sweep tables, pandas).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Metric {
    /// Column name with its SI unit, e.g. `peak_contact_force_n`.
    pub key: &'static str,
    /// What it is, for people.
    pub label: &'static str,
    /// The SI value (None where the run has none: no sleepers, no spectrum peak).
    pub value: Option<f64>,
    /// Unit and scale in which people read it (`kN`, 1e-3), and the digits shown.
    pub shown_unit: &'static str,
    pub shown_scale: f64,
    pub digits: usize,
}

impl Metric {
    /// The value in its shown unit with its digits ("–" when absent).
    pub fn shown(&self) -> String {
        self.value.map_or("–".into(), |v| {
            format!("{:.*}", self.digits, v * self.shown_scale)
        })
    }

    /// The value and its shown unit, e.g. "321.79 kN".
    pub fn shown_with_unit(&self) -> String {
        match (self.value, self.shown_unit) {
            (None, _) => "–".into(),
            (Some(_), "") => self.shown(),
            (Some(_), u) => format!("{} {u}", self.shown()),
        }
    }

    /// The label with its shown unit, e.g. "peak contact force, kN".
    pub fn label_with_unit(&self) -> String {
        if self.shown_unit.is_empty() {
            self.label.to_string()
        } else {
            format!("{}, {}", self.label, self.shown_unit)
        }
    }
}

impl Summary {
    /// Mean duration of the contact losses, s (None without losses).
    pub fn mean_loss_duration_s(&self) -> Option<f64> {
        (!self.contact_losses.is_empty()).then(|| {
            self.contact_losses
                .iter()
                .map(|l| l.duration_s)
                .sum::<f64>()
                / self.contact_losses.len() as f64
        })
    }

    /// The sleeper with the largest pad force.
    pub fn largest_pad_force(&self) -> Option<&SleeperPeak> {
        self.sleepers
            .iter()
            .max_by(|a, b| a.peak_pad_force_n.total_cmp(&b.peak_pad_force_n))
    }

    /// The scalars of the summary, in the order people read them.
    pub fn metrics(&self) -> Vec<Metric> {
        let m = |key, label, value: Option<f64>, shown_unit, shown_scale, digits| Metric {
            key,
            label,
            value,
            shown_unit,
            shown_scale,
            digits,
        };
        let pad = self.largest_pad_force();
        let big = self.largest_impact().filter(|_| !self.sleepers.is_empty());
        vec![
            m(
                "dofs",
                "degrees of freedom",
                Some(self.dofs as f64),
                "",
                1.0,
                0,
            ),
            m("steps", "time steps", Some(self.steps as f64), "", 1.0, 0),
            m("dt_s", "time step", Some(self.dt_s), "µs", 1e6, 3),
            m(
                "duration_s",
                "simulated time",
                Some(self.duration_s),
                "s",
                1.0,
                4,
            ),
            m(
                "wall_time_s",
                "wall time",
                Some(self.wall_time_s),
                "s",
                1.0,
                1,
            ),
            m(
                "contact_points",
                "contact points NP",
                Some(self.contact_points as f64),
                "",
                1.0,
                0,
            ),
            m(
                "static_contact_force_n",
                "static contact force",
                Some(self.static_contact_force_n),
                "kN",
                1e-3,
                2,
            ),
            m(
                "peak_contact_force_n",
                "peak contact force",
                Some(self.peak_contact_force_n),
                "kN",
                1e-3,
                2,
            ),
            m(
                "peak_contact_force_time_s",
                "time of the peak",
                Some(self.peak_contact_force_time_s),
                "s",
                1.0,
                5,
            ),
            m(
                "min_contact_force_n",
                "minimum contact force",
                Some(self.min_contact_force_n),
                "kN",
                1e-3,
                2,
            ),
            m(
                "dynamic_factor",
                "dynamic factor (peak / static)",
                Some(self.dynamic_factor),
                "",
                1.0,
                3,
            ),
            m(
                "contact_loss_count",
                "contact losses",
                Some(self.contact_loss_count as f64),
                "",
                1.0,
                0,
            ),
            m(
                "mean_loss_duration_s",
                "mean loss duration",
                self.mean_loss_duration_s(),
                "ms",
                1e3,
                3,
            ),
            m(
                "largest_impact_nearest_sleeper",
                "largest impact: nearest sleeper",
                big.map(|i| i.nearest_sleeper as f64),
                "",
                1.0,
                0,
            ),
            m(
                "largest_impact_offset_m",
                "largest impact: offset from that sleeper",
                big.map(|i| i.offset_from_sleeper_m),
                "m",
                1.0,
                3,
            ),
            m(
                "largest_pad_force_n",
                "largest pad force",
                pad.map(|p| p.peak_pad_force_n),
                "kN",
                1e-3,
                2,
            ),
            m(
                "largest_pad_force_sleeper",
                "sleeper of the largest pad force",
                pad.map(|p| p.index as f64),
                "",
                1.0,
                0,
            ),
            m(
                "force_spectrum_peak_hz",
                "force spectrum peak (whole run)",
                self.contact_force_spectrum_peak_hz,
                "Hz",
                1.0,
                0,
            ),
            m(
                "force_spectrum_peak_n",
                "force spectrum peak amplitude (whole run)",
                self.contact_force_spectrum_peak_n,
                "kN",
                1e-3,
                2,
            ),
            m(
                "impact_spectrum_peak_hz",
                "force spectrum peak (impact window)",
                self.impact_spectrum_peak_hz,
                "Hz",
                1.0,
                0,
            ),
            m(
                "impact_spectrum_peak_n",
                "force spectrum peak amplitude (impact window)",
                self.impact_spectrum_peak_n,
                "kN",
                1e-3,
                2,
            ),
            m(
                "m1_acceleration_spectrum_peak_hz",
                "m1 acceleration spectrum peak",
                self.wheel_acceleration_spectrum_peak_hz,
                "Hz",
                1.0,
                0,
            ),
            m(
                "newton_iterations_mean",
                "Newton iterations per step",
                Some(self.newton_iterations_mean),
                "",
                1.0,
                2,
            ),
            m(
                "newton_iterations_max",
                "most Newton iterations in a step",
                Some(self.newton_iterations_max as f64),
                "",
                1.0,
                0,
            ),
            m(
                "refactorisations",
                "factorisations",
                Some(self.refactorisations as f64),
                "",
                1.0,
                0,
            ),
        ]
    }

    /// The impact with the largest contact force.
    pub fn largest_impact(&self) -> Option<&Impact> {
        largest(&self.impacts)
    }
}

fn largest(impacts: &[Impact]) -> Option<&Impact> {
    impacts
        .iter()
        .max_by(|a, b| a.peak_contact_force_n.total_cmp(&b.peak_contact_force_n))
}

/// Decimated table of per-step quantities.
#[derive(Clone, Debug, Default)]
pub struct TimeSeries {
    pub rows: Vec<[f64; NCOL]>,
}

impl TimeSeries {
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let i = SERIES_COLUMNS.iter().position(|c| *c == name)?;
        Some(self.rows.iter().map(|r| r[i]).collect())
    }
}

/// Everything a run produces.
#[derive(Clone, Debug)]
pub struct RunResults {
    pub summary: Summary,
    pub series: TimeSeries,
    /// Times of the pad-force rows and, row-major, the pad force of every sleeper at them.
    pub pad_times: Vec<f64>,
    pub pad_forces: Vec<f64>,
    /// Pad forces per row (the model's sleepers: the window's with a travelling window).
    pub sleeper_count: usize,
    /// With a travelling window: the track sleeper of each row's first column (empty without).
    pub pad_first_sleeper: Vec<usize>,
    pub spectrum_force: Spectrum,
    pub spectrum_acceleration: Spectrum,
    pub impact_spectrum_force: Spectrum,
    pub impact_spectrum_acceleration: Spectrum,
}

impl RunResults {
    /// Pad force of track sleeper j at pad-table row i (None when the sleeper was outside the
    /// travelling window then).
    pub fn pad_force(&self, i: usize, j: usize) -> Option<f64> {
        let ns = self.sleeper_count;
        let first = self.pad_first_sleeper.get(i).copied().unwrap_or(0);
        (j >= first && j < first + ns).then(|| self.pad_forces[i * ns + j - first])
    }
}

#[derive(Clone, Debug)]
struct ImpactWindow {
    wheel: usize,
    offset: f64,
    defect: usize,
    start: f64,
    end: f64,
    started: bool,
    peak: f64,
    t_peak: f64,
    x_peak: f64,
    base: Vec<f64>,
    max: Vec<f64>,
}

/// What a run keeps besides its summary.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Record {
    /// The time series and pad forces at the output interval (the files of `vtrack run`).
    #[default]
    Full,
    /// The summary (peaks, losses, sleepers, impacts, spectra) without the tables: what a
    /// sweep case needs, in memory independent of the run length.
    Summary,
    /// Every k-th output row, k chosen so that at most [`MAX_KEPT_ROWS`] series rows and
    /// [`MAX_KEPT_PAD_VALUES`] pad forces are held (k = 1 for runs below both): for the plots
    /// of a run whose full tables a front end streams to disk as the run goes
    /// ([`series_row`], [`output_decimation`]), so memory does not grow with the duration.
    Thinned,
}

/// Most time-series rows a [`Record::Thinned`] collector holds.
pub const MAX_KEPT_ROWS: usize = 100_000;
/// Most pad forces (rows × sleepers) a [`Record::Thinned`] collector holds.
pub const MAX_KEPT_PAD_VALUES: usize = 2_500_000;

/// Steps between two output rows (`simulation.output_interval` in whole steps, at least one);
/// a step is an output row when its index is a multiple of this (the static state, index 0,
/// is the first).
pub fn output_decimation(cfg: &Config) -> usize {
    ((cfg.simulation.output_interval / cfg.simulation.time_step).round() as usize).max(1)
}

/// One row of the time series ([`SERIES_COLUMNS`]) at a step: the single definition the
/// collector and the streaming table writers share.
pub fn series_row(s: &Step<'_>) -> [f64; NCOL] {
    let lg = s.longitudinal();
    let (points, patch) = s.patch();
    let (z, v, a) = (
        s.vehicle_displacement,
        s.vehicle_velocity,
        s.vehicle_acceleration,
    );
    [
        s.time,
        s.wheel_position,
        s.contact_force,
        points as f64,
        patch,
        z[0],
        z[1],
        z[2],
        z[3],
        v[0],
        v[1],
        v[2],
        v[3],
        a[0],
        a[1],
        a[2],
        a[3],
        s.rail_deflection(),
        lg.sliding_velocity,
        lg.creepage,
        lg.friction_force,
        lg.friction_torque,
        lg.normal_moment,
        s.newton_iterations as f64,
        s.wheel_forces.get(1).copied().unwrap_or(0.0),
    ]
}

/// Observer collecting the results of a run.
pub struct ResultsCollector {
    record: Record,
    preset: Option<String>,
    dt: f64,
    decimation: usize,
    /// Output rows kept in memory: every `keep_every`-th (see [`Record::Thinned`]).
    keep_every: usize,
    merge_gap: f64,
    impact_window: f64,
    /// x of every sleeper of the track.
    sleeper_x: Vec<f64>,
    /// Sleepers of the model (the window's with a travelling window).
    model_sleepers: usize,
    window: Option<crate::window::WindowPlan>,
    /// Track sleepers seen inside the model so far: [lo, hi).
    seen: (usize, usize),
    pad_first: Vec<usize>,
    spacing: f64,
    dofs: usize,
    contact_points: usize,
    series: TimeSeries,
    pad_times: Vec<f64>,
    /// Row-major pad forces, one row of `n_sleepers` per output time.
    pad_rows: Vec<f64>,
    force_samples: Vec<f64>,
    accel_samples: Vec<f64>,
    block: usize,
    acc_f: f64,
    acc_a: f64,
    acc_n: usize,
    in_loss: bool,
    /// The contact law pulls (`hertz-linearised`): tension is contact, not its loss.
    bilateral: bool,
    loss_start: f64,
    /// (start, end, wheel position at the start, defect) of the leading wheel's losses.
    losses: Vec<(f64, f64, f64, Option<usize>)>,
    loss_x: f64,
    loss_defect: Option<usize>,
    static_force: f64,
    peak: (f64, f64),
    min_force: f64,
    static_pad: Vec<f64>,
    peak_pad: Vec<(f64, f64)>,
    peak_ballast: Vec<f64>,
    windows: Vec<ImpactWindow>,
    last_time: f64,
    steps_seen: usize,
}

impl ResultsCollector {
    pub fn new(cfg: &Config, model: &Model, preset: Option<&str>) -> Self {
        Self::with_record(cfg, model, preset, Record::Full)
    }

    /// A collector that keeps the tables of `record`.
    pub fn with_record(cfg: &Config, model: &Model, preset: Option<&str>, record: Record) -> Self {
        let dt = cfg.simulation.time_step;
        let steps = (cfg.simulation.duration / dt).round() as usize;
        let decimation = output_decimation(cfg);
        let block = steps.div_ceil(MAX_SPECTRUM_SAMPLES).max(1);
        let window = crate::window::plan(cfg);
        let nm = model.sleepers.len();
        let sleeper_x: Vec<f64> = if window.is_some() {
            (0..model.total_sleepers)
                .map(|j| model.sleeper_position(j))
                .collect()
        } else {
            model.sleeper_x.clone()
        };
        let ns = sleeper_x.len();
        let windows: Vec<ImpactWindow> = impact_windows(cfg, model)
            .into_iter()
            .map(|(wheel, defect, start, end)| ImpactWindow {
                wheel,
                offset: model.wheels[wheel].offset,
                defect,
                start,
                end,
                started: false,
                peak: f64::NEG_INFINITY,
                t_peak: 0.0,
                x_peak: 0.0,
                base: vec![0.0; ns],
                max: vec![f64::NEG_INFINITY; ns],
            })
            .collect();
        let n_windows = windows.len();
        let all_rows = steps / decimation + 1;
        let keep_every = match record {
            Record::Thinned => all_rows
                .div_ceil(MAX_KEPT_ROWS)
                .max((all_rows * nm).div_ceil(MAX_KEPT_PAD_VALUES))
                .max(1),
            _ => 1,
        };
        let rows = if record == Record::Summary {
            0
        } else {
            all_rows / keep_every + 2
        };
        Self {
            record,
            preset: preset.map(str::to_string),
            dt,
            decimation,
            keep_every,
            merge_gap: cfg.simulation.loss_merge_gap,
            impact_window: cfg.simulation.impact_window,
            sleeper_x,
            model_sleepers: nm,
            seen: (model.first_sleeper, model.first_sleeper),
            pad_first: Vec::with_capacity(if window.is_some() { rows } else { 0 }),
            window,
            spacing: model.sleeper_spacing,
            dofs: model.n,
            contact_points: cfg.contact.points,
            series: TimeSeries {
                rows: Vec::with_capacity(rows),
            },
            pad_times: Vec::with_capacity(rows),
            pad_rows: Vec::with_capacity(rows * nm),
            force_samples: Vec::with_capacity(steps / block + 2),
            accel_samples: Vec::with_capacity(steps / block + 2),
            block,
            acc_f: 0.0,
            acc_a: 0.0,
            acc_n: 0,
            in_loss: false,
            bilateral: model.contact.law.model.bilateral(),
            loss_start: 0.0,
            // A few losses per flat passage at most; reserved so the time loop does not allocate.
            losses: Vec::with_capacity(4 * n_windows + 16),
            loss_x: 0.0,
            loss_defect: None,
            static_force: 0.0,
            peak: (f64::NEG_INFINITY, 0.0),
            min_force: f64::INFINITY,
            static_pad: vec![0.0; ns],
            peak_pad: vec![(f64::NEG_INFINITY, 0.0); ns],
            peak_ballast: vec![f64::NEG_INFINITY; ns],
            windows,
            last_time: 0.0,
            steps_seen: 0,
        }
    }

    /// Builds the results; `completed` is false for an interrupted run.
    pub fn finish(mut self, stats: SolverStats, wall_time_s: f64, completed: bool) -> RunResults {
        if self.in_loss {
            self.losses.push((
                self.loss_start,
                self.last_time,
                self.loss_x,
                self.loss_defect,
            ));
        }
        let losses: Vec<ContactLoss> = self
            .losses
            .iter()
            .map(|&(s, e, x, defect)| ContactLoss {
                start_s: s,
                end_s: e,
                duration_s: e - s,
                wheel_position_m: x,
                defect,
            })
            .collect();
        let sleepers: Vec<SleeperPeak> = (self.seen.0..self.seen.1)
            .map(|j| SleeperPeak {
                index: j,
                x_m: self.sleeper_x[j],
                static_pad_force_n: self.static_pad[j],
                peak_pad_force_n: self.peak_pad[j].0,
                peak_time_s: self.peak_pad[j].1,
                peak_ballast_force_n: self.peak_ballast[j],
            })
            .collect();
        let ns = self.sleeper_x.len();
        let mut impacts: Vec<Impact> = self
            .windows
            .iter()
            .filter(|w| w.started && w.peak.is_finite())
            .map(|w| {
                if ns == 0 {
                    // A point track has no sleepers.
                    return Impact {
                        time_s: w.t_peak,
                        x_m: w.x_peak,
                        peak_contact_force_n: w.peak,
                        nearest_sleeper: 0,
                        offset_from_sleeper_m: 0.0,
                        bay_fraction: 0.0,
                        wheel: w.wheel,
                        defect: w.defect,
                        sleeper_force_increase: Vec::new(),
                    };
                }
                let nearest = ((w.x_peak / self.spacing).round().max(0.0) as usize).min(ns - 1);
                let lo = nearest.saturating_sub(8);
                let hi = (nearest + 8).min(ns - 1);
                Impact {
                    time_s: w.t_peak,
                    x_m: w.x_peak,
                    peak_contact_force_n: w.peak,
                    nearest_sleeper: nearest,
                    offset_from_sleeper_m: w.x_peak - self.sleeper_x[nearest],
                    bay_fraction: (w.x_peak - self.sleeper_x[nearest]) / self.spacing,
                    wheel: w.wheel,
                    defect: w.defect,
                    sleeper_force_increase: (lo..=hi)
                        .map(|j| SleeperIncrease {
                            index: j,
                            increase_n: (w.max[j] - w.base[j]).max(0.0),
                        })
                        .collect(),
                }
            })
            .collect();
        impacts.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));

        let sdt = self.dt * self.block as f64;
        let spectrum_force = amplitude_spectrum(&self.force_samples, sdt);
        let spectrum_acceleration = amplitude_spectrum(&self.accel_samples, sdt);
        let fpk = spectrum_force.peak_above(PEAK_SEARCH_MIN_HZ);
        let apk = spectrum_acceleration.peak_above(PEAK_SEARCH_MIN_HZ);
        // Impact window centred on the largest impact (or on the force peak without flats).
        let centre = largest(&impacts).map(|i| i.time_s);
        let (mut isf, mut isa, mut iwin) = (Spectrum::default(), Spectrum::default(), None);
        if let Some(tc) = centre {
            let t0 = (tc - 0.5 * self.impact_window).max(0.0);
            let t1 = (t0 + self.impact_window).min(self.last_time);
            let i0 = (t0 / sdt).round() as usize;
            let i1 = ((t1 / sdt).round() as usize).min(self.force_samples.len());
            if i1 > i0 + 1 {
                isf = amplitude_spectrum(&self.force_samples[i0..i1], sdt);
                isa = amplitude_spectrum(&self.accel_samples[i0..i1], sdt);
                iwin = Some([t0, t1]);
            }
        }
        let ipk = isf.peak_above(PEAK_SEARCH_MIN_HZ);
        let summary = Summary {
            preset: self.preset.clone(),
            completed,
            dofs: self.dofs,
            steps: stats.steps,
            dt_s: self.dt,
            duration_s: self.last_time,
            wall_time_s,
            contact_points: self.contact_points,
            static_contact_force_n: self.static_force,
            peak_contact_force_n: self.peak.0,
            peak_contact_force_time_s: self.peak.1,
            min_contact_force_n: self.min_force,
            dynamic_factor: if self.static_force > 0.0 { self.peak.0 / self.static_force } else { 0.0 },
            contact_loss_count: losses.len(),
            contact_losses: losses,
            sleepers,
            impacts,
            contact_force_spectrum_peak_hz: fpk.map(|p| p.0),
            contact_force_spectrum_peak_n: fpk.map(|p| p.1),
            wheel_acceleration_spectrum_peak_hz: apk.map(|p| p.0),
            wheel_acceleration_spectrum_peak_m_s2: apk.map(|p| p.1),
            impact_spectrum_peak_hz: ipk.map(|p| p.0),
            impact_spectrum_peak_n: ipk.map(|p| p.1),
            impact_spectrum_window_s: iwin,
            approach_velocity_rule: "delta_dot_max = largest penetration rate at first contact of each episode, \
                floored at contact.min_approach_velocity; contact.static_approach_velocity for the episode from statics"
                .into(),
            newton_iterations_mean: if stats.steps > 0 {
                stats.newton_iterations as f64 / stats.steps as f64
            } else {
                0.0
            },
            newton_iterations_max: stats.max_newton_iterations,
            refactorisations: stats.refactorisations,
            newton_loose_steps: stats.loose_steps,
            lockstep_steps: stats.lockstep_steps,
            window: self.window.map(|p| WindowSummary {
                bays: p.bays,
                decay_db_per_m: p.decay_db_per_m,
                design_frequency_hz: p.design_frequency_hz,
                shifts: stats.window_shifts,
                shift_refactorisations: stats.window_refactorisations,
            }),
        };
        RunResults {
            summary,
            series: self.series,
            pad_times: self.pad_times,
            pad_forces: self.pad_rows,
            sleeper_count: self.model_sleepers,
            pad_first_sleeper: self.pad_first,
            spectrum_force,
            spectrum_acceleration,
            impact_spectrum_force: isf,
            impact_spectrum_acceleration: isa,
        }
    }
}

/// Impact windows (wheel, defect index, start, end): every passage of a flat through a wheel's
/// contact, from one flat length before to one flat length plus 4 ms after (MODEL.md §10: the
/// flat at material angle ψ_c reaches the contact when Ω t ≡ ψ_c mod 2π).
fn impact_windows(cfg: &Config, model: &Model) -> Vec<(usize, usize, f64, f64)> {
    let omega = model.angular_velocity;
    let v = model.speed;
    let mut out = Vec::new();
    if omega <= 0.0 {
        return out;
    }
    let period = TAU / omega;
    for (wheel, (i, d)) in model
        .wheels
        .iter()
        .enumerate()
        .flat_map(|(k, w)| w.tread.defects().iter().enumerate().map(move |x| (k, x)))
    {
        if !d.is_local() {
            // A measured tread is a whole circumference, not an impact.
            continue;
        }
        let centre = d.centre();
        let lt = d.length(model.wheels[wheel].tread.nominal_radius()) / v;
        let mut t = centre.rem_euclid(TAU) / omega;
        while t - lt <= cfg.simulation.duration {
            let start = (t - lt).max(0.0);
            let end = (t + lt + 0.004).min(t + 0.5 * period);
            if t > 0.0 {
                out.push((wheel, i, start, end));
            }
            t += period;
        }
    }
    out
}

impl Observer for ResultsCollector {
    fn observe(&mut self, s: &Step<'_>) -> Flow {
        let f = s.contact_force;
        let t = s.time;
        self.last_time = t;
        self.steps_seen += 1;
        if s.index == 0 {
            self.static_force = f;
        }
        // A sleeper's static force is its first: at the static state, or as it enters a
        // travelling window (at its static equilibrium).
        let (j0, j1) = (s.first_sleeper, s.first_sleeper + s.pad_forces.len());
        if j1 > self.seen.1 {
            let from = self.seen.1.max(j0);
            self.static_pad[from..j1].copy_from_slice(&s.static_pad_forces[from - j0..]);
            self.seen.1 = j1;
        }
        self.seen.0 = self.seen.0.min(j0);
        if f > self.peak.0 {
            self.peak = (f, t);
        }
        self.min_force = self.min_force.min(f);
        // Contact losses: intervals of zero total force, merged across short re-contacts.
        let lost = f <= 0.0 && !self.bilateral;
        if lost && !self.in_loss {
            self.in_loss = true;
            match self.losses.last() {
                Some(&(s0, e0, x0, d0)) if t - e0 < self.merge_gap => {
                    self.losses.pop();
                    self.loss_start = s0;
                    self.loss_x = x0;
                    self.loss_defect = d0;
                }
                _ => {
                    self.loss_start = t;
                    self.loss_x = s.wheel_position;
                    self.loss_defect = self
                        .windows
                        .iter()
                        .find(|w| w.wheel == 0 && t >= w.start && t <= w.end)
                        .map(|w| w.defect);
                }
            }
        } else if !lost && self.in_loss {
            self.in_loss = false;
            self.losses
                .push((self.loss_start, t, self.loss_x, self.loss_defect));
        }
        for (j, (&p, &b)) in s.pad_forces.iter().zip(s.ballast_forces).enumerate() {
            let k = j0 + j;
            if p > self.peak_pad[k].0 {
                self.peak_pad[k] = (p, t);
            }
            if b > self.peak_ballast[k] {
                self.peak_ballast[k] = b;
            }
        }
        for w in &mut self.windows {
            if t < w.start || t > w.end {
                continue;
            }
            if !w.started {
                w.started = true;
                w.base[j0..j1].copy_from_slice(s.pad_forces);
            }
            let fw = s.wheel_forces[w.wheel];
            if fw > w.peak {
                w.peak = fw;
                w.t_peak = t;
                w.x_peak = s.wheel_position + w.offset;
            }
            for (m, &p) in w.max[j0..j1].iter_mut().zip(s.pad_forces) {
                *m = m.max(p);
            }
        }
        // Spectrum samples (block means when the run is very long).
        self.acc_f += f;
        self.acc_a += s.vehicle_acceleration[0];
        self.acc_n += 1;
        if self.acc_n == self.block {
            self.force_samples.push(self.acc_f / self.block as f64);
            self.accel_samples.push(self.acc_a / self.block as f64);
            self.acc_f = 0.0;
            self.acc_a = 0.0;
            self.acc_n = 0;
        }
        if self.record != Record::Summary
            && s.index.is_multiple_of(self.decimation)
            && (s.index / self.decimation).is_multiple_of(self.keep_every)
        {
            debug_assert!(s.time == t && s.contact_force == f);
            self.series.rows.push(series_row(s));
            self.pad_times.push(t);
            self.pad_rows.extend_from_slice(s.pad_forces);
            if self.window.is_some() {
                self.pad_first.push(j0);
            }
        }
        Flow::Continue
    }
}
