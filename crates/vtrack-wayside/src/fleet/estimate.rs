//! The flat of each wheel from all its passages (after the design of `FLEET.md`): a posterior
//! over the flat length on a grid (with "no flat"), from a likelihood per passage that
//! separates what each passage draws anew from what the passages share.
//!
//! A passage reads d = y − y0, the peak above the wheel's static force. A round wheel (or a
//! flat whose impact no measuring zone saw) reads the round level, d ~ N(y0 (m0(V) + o_s),
//! (y0 s0(V))²): m0, s0 fitted on the fleet's bulk per speed band, o_s each station's offset
//! (its detector's gain on the static part). A flat of length L adds, when a zone saw its
//! impact (probability `coverage`), the dynamic force D = D̂(L; V, P, R) · g(x; V) · a_s · e:
//!
//! - drawn anew each passage: the impact position x, uniform over the bay, through the
//!   one-sided position factor g ≥ 1 (1 at mid-span; the spread measured by the
//!   `impact-position` sweep), and the measuring noise (relative σ_e on the peak);
//! - shared: the station's factor a_s (its track and its detector), and the method's own
//!   error e, ln e ~ N(0, σ_m²), σ_m the calibration's RMS error against the full model.
//!
//! KAM's error is a function of the conditions: at one wheel (one length, one load) it varies
//! with the speed. Measured against the full model on the reference track (0.46 m wheel,
//! speeds 30–120 km/h every 5 km/h, six lengths, two loads; README, "The fleet"), the
//! correlation of ln(F_full/F_KAM) between two speeds is 0.75 at 10 km/h apart, 0.29 at 20 and
//! −0.10 at 30. Passages of one wheel within a band of `error_band_kmh` (20 km/h) therefore
//! share one error; different bands draw their own. Within a band the error is integrated
//! exactly on the grid: a factor e on D̂ is a shift of ln L by ln e / β, β = d ln D̂ / d ln L
//! (KAM's own slope, at each node), so the band's likelihood is its e = 1 likelihood convolved
//! over ln L with a Gaussian of standard deviation σ_m / β.
//!
//! Given x and e, a hit reads d − round mean ≈ D + noise. Where the noise is small against D
//! (s/D ≤ 0.25) the density is taken in ln d: h_σ(ln(d − m) − ln D) / (d − m), h the
//! position-and-noise kernel h_σ(r) = ∫ φ_σ(r − ln g(x; V)) dx over the half bay, tabulated
//! once per speed band and noise level (FLEET.md's h_V); where it is large (short flats, the
//! round wheels' case) the position spread is small against the noise and the density is a
//! normal one in d with the position factor's mean and variance.
//!
//! The station factors are estimated from the fleet (FLEET.md, "Stations"): the residuals
//! r = ln(d − m) − E[ln D̂] − E[ln g] of the seen impacts of wheels with a sharp flat,
//! seen at two stations or more, are fitted by a two-way model r = u_w + ln a_s (u_w absorbs
//! each wheel's length and its share of KAM's error), the scale fixed by the reference
//! station or the median one, with a wheel-resampling bootstrap for the interval (the passages
//! of one wheel share its errors: resampling them one by one would make the interval too
//! narrow).

use super::force::{Projected, SweepTable};
use super::history::{History, Passage};
use super::time::DAY;
use crate::sizing::{position_spread, Relation};
use vtrack_impact::{Calibration, ImpactInput};
use vtrack_sweep::plan::SplitMix;

/// The 49 CFR 215.103(f)(1) limit: a flat longer than 2½ in, m.
pub const CFR_LIMIT: f64 = 0.0635;

/// The growth rates of a flat's length the estimate allows, relative a day (a flat that
/// wears towards a rounded one grows longer; 1.2 %/day doubles it in two months). Their
/// weights are estimated from the fleet (EM), each at least 1 %.
pub const GROWTH: [f64; 5] = [0.0, 0.0015, 0.003, 0.006, 0.012];

/// The dynamic-force spread of the position factor relative to the total peak's spread s(V)
/// (the reference impact: F ≈ 310 kN, D ≈ 210 kN above the 100 kN static load: F/D ≈ 1.5).
const DYNAMIC_SPREAD: f64 = 1.5;

/// A residual counts for the stations when the round readings' spread is at most this share
/// of its expected dynamic force.
const STRONG: f64 = 0.1;

/// Above this noise-to-force ratio a hit's density is taken as normal in d (module doc).
const NORMAL_BELOW: f64 = 4.0;

/// The position factor g(x; V) on the dynamic force at bay fraction x (0 over a sleeper,
/// 0.5 mid-span): 1 + s_D(V) cos²(πx), highest over the sleeper, 1 at mid-span.
pub fn position_factor(x: f64, speed_kmh: f64) -> f64 {
    1.0 + DYNAMIC_SPREAD * position_spread(speed_kmh) * (std::f64::consts::PI * x).cos().powi(2)
}

/// How the fleet is estimated.
#[derive(Clone, Debug, PartialEq)]
pub struct FleetOptions {
    /// Passages used: since the wheel's last event, at most this many days back, d.
    pub window_days: f64,
    /// Probability that a measuring zone saw a passage's impact (the layout's share of the
    /// wheel's circumference).
    pub coverage: f64,
    /// Relative noise of a recorded peak.
    pub noise: f64,
    /// The method's own relative error σ_m (None: the calibration's RMS error).
    pub method_error: Option<f64>,
    /// Passages of a wheel within a speed band this wide share the method's error, km/h.
    pub error_band_kmh: f64,
    /// Flat lengths of the grid, m (log-uniform prior between them).
    pub lengths: (f64, f64),
    pub grid: usize,
    /// A user's limit besides 49 CFR 215.103(f)'s 63.5 mm, m.
    pub limit: f64,
    pub relation: Relation,
    /// Rounds of wheel posteriors and station factors.
    pub rounds: usize,
    /// The station whose factor is 1 (None: the median station).
    pub reference_station: Option<String>,
}

impl Default for FleetOptions {
    fn default() -> Self {
        FleetOptions {
            window_days: 90.0,
            coverage: 0.75,
            noise: 0.02,
            method_error: None,
            error_band_kmh: 20.0,
            // Inside the shipped calibration's domain (15.3–124.9 mm): nothing extrapolated.
            lengths: (0.016, 0.124),
            grid: 60,
            limit: CFR_LIMIT,
            relation: Relation::Chord,
            rounds: 2,
            reference_station: None,
        }
    }
}

impl FleetOptions {
    /// Checks every option; the message names it with its range.
    pub fn check(&self) -> Result<(), String> {
        let bad =
            |name: &str, v: f64, allowed: &str| Err(format!("{name} = {v}: allowed {allowed}"));
        if !(self.window_days.is_finite() && self.window_days > 0.0 && self.window_days <= 3650.0) {
            return bad("window_days", self.window_days, "(0, 3650] d");
        }
        if !(self.coverage.is_finite() && self.coverage > 0.0 && self.coverage <= 1.0) {
            return bad("coverage", self.coverage, "(0, 1]");
        }
        if !(self.noise.is_finite() && self.noise > 0.0 && self.noise < 0.5) {
            return bad("noise", self.noise, "(0, 0.5)");
        }
        if let Some(m) = self.method_error {
            if !(m.is_finite() && m > 0.0 && m < 1.0) {
                return bad("method_error", m, "(0, 1)");
            }
        }
        if !(self.error_band_kmh.is_finite()
            && self.error_band_kmh >= 1.0
            && self.error_band_kmh <= 1000.0)
        {
            return bad("error_band_kmh", self.error_band_kmh, "[1, 1000] km/h");
        }
        let (a, b) = self.lengths;
        if !(a.is_finite() && b.is_finite() && a >= 0.005 && b <= 0.3 && a < b) {
            return Err(format!(
                "lengths = {}–{} mm: allowed 5 ≤ low < high ≤ 300 mm",
                a * 1e3,
                b * 1e3
            ));
        }
        if !(8..=400).contains(&self.grid) {
            return bad("grid", self.grid as f64, "8–400 lengths");
        }
        if !(self.limit.is_finite() && self.limit > a && self.limit < b) {
            return Err(format!(
                "limit = {} mm: allowed inside the lengths {}–{} mm",
                self.limit * 1e3,
                a * 1e3,
                b * 1e3
            ));
        }
        if !(1..=20).contains(&self.rounds) {
            return bad("rounds", self.rounds as f64, "1–20");
        }
        Ok(())
    }
}

/// Speed bands of the round level and of the kernel, km/h wide.
const BAND_KMH: f64 = 10.0;
const BANDS: usize = 16;

fn band(speed: f64) -> usize {
    ((speed * 3.6 / BAND_KMH) as usize).min(BANDS - 1)
}

/// The kernel's noise levels: σ_k = SIGMA0 · SIGMA_STEP^k.
const SIGMA0: f64 = 0.004;
const SIGMA_STEP: f64 = 1.12;
const SIGMAS: usize = 38;

/// The position-and-noise kernel h_σ(r) per speed band and noise level, on a grid in r, and
/// the position factor's mean and variance per band.
struct Kernel {
    r0: f64,
    dr: f64,
    n: usize,
    /// [band][sigma][r].
    h: Vec<f64>,
    /// The mean of ln g(x; V) over the half bay, per band.
    mean_lg: [f64; BANDS],
    /// The mean and variance of g(x; V), per band.
    mean_g: [f64; BANDS],
    var_g: [f64; BANDS],
}

impl Kernel {
    /// The one kernel of the process: it depends on nothing but its constants and costs
    /// about half a second to tabulate, so it is tabulated once.
    fn shared() -> std::sync::Arc<Kernel> {
        static K: std::sync::OnceLock<std::sync::Arc<Kernel>> = std::sync::OnceLock::new();
        K.get_or_init(|| std::sync::Arc::new(Kernel::new())).clone()
    }

    fn new() -> Self {
        let (r0, r1, dr) = (-1.6, 1.6, 0.002);
        let n = ((r1 - r0) / dr) as usize + 1;
        let mut h = vec![0.0; BANDS * SIGMAS * n];
        let (mut mean_lg, mut mean_g, mut var_g) = ([0.0; BANDS], [0.0; BANDS], [0.0; BANDS]);
        let xs: Vec<f64> = (0..64).map(|i| 0.5 * (i as f64 + 0.5) / 64.0).collect();
        for b in 0..BANDS {
            let v = (b as f64 + 0.5) * BAND_KMH;
            let g: Vec<f64> = xs.iter().map(|&x| position_factor(x, v)).collect();
            let lg: Vec<f64> = g.iter().map(|g| g.ln()).collect();
            let m = g.iter().sum::<f64>() / g.len() as f64;
            mean_g[b] = m;
            var_g[b] = g.iter().map(|x| (x - m).powi(2)).sum::<f64>() / g.len() as f64;
            mean_lg[b] = lg.iter().sum::<f64>() / lg.len() as f64;
            for k in 0..SIGMAS {
                let s = SIGMA0 * SIGMA_STEP.powi(k as i32);
                let row = &mut h[(b * SIGMAS + k) * n..][..n];
                for (j, slot) in row.iter_mut().enumerate() {
                    let r = r0 + j as f64 * dr;
                    let acc: f64 = lg
                        .iter()
                        .map(|&l| (-0.5 * ((r - l) / s).powi(2)).exp())
                        .sum();
                    *slot = acc / lg.len() as f64 / (s * (2.0 * std::f64::consts::PI).sqrt());
                }
            }
        }
        Kernel {
            r0,
            dr,
            n,
            h,
            mean_lg,
            mean_g,
            var_g,
        }
    }

    /// The noise row nearest `s` (geometric levels).
    fn sigma_row(s: f64) -> usize {
        let k = ((s / SIGMA0).ln() / SIGMA_STEP.ln()).round();
        (k.max(0.0) as usize).min(SIGMAS - 1)
    }

    /// h at r for the band and noise row (0 outside the grid), linear interpolation.
    #[inline]
    fn at(&self, band: usize, row: usize, r: f64) -> f64 {
        let u = (r - self.r0) / self.dr;
        if !(u >= 0.0 && u < (self.n - 1) as f64) {
            return 0.0;
        }
        let j = u as usize;
        let f = u - j as f64;
        let base = &self.h[(band * SIGMAS + row) * self.n..][..self.n];
        base[j] * (1.0 - f) + base[j + 1] * f
    }
}

impl std::fmt::Debug for Kernel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Kernel({BANDS} bands × {SIGMAS} noise levels)")
    }
}

/// The round level: d / y0 of a round wheel (or an unseen impact) per speed band (median and
/// robust spread), fitted on the fleet's bulk, and each station's offset.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RoundLevel {
    pub median: [f64; BANDS],
    pub spread: [f64; BANDS],
    /// Station → offset of its round readings (its detector's gain on the static part).
    pub offset: std::collections::BTreeMap<String, f64>,
}

/// Median and 1.4826 × the median absolute deviation.
fn robust(v: &mut [f64]) -> Option<(f64, f64)> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let m = v[v.len() / 2];
    let mut dev: Vec<f64> = v.iter().map(|x| (x - m).abs()).collect();
    dev.sort_by(f64::total_cmp);
    Some((m, 1.4826 * dev[dev.len() / 2]))
}

impl RoundLevel {
    /// The round level of the passages (most wheels of a fleet are round; a flat wheel's
    /// passages lie in the upper tail, trimmed at 3 spreads above the median). Each
    /// station's offset is the median of its trimmed residuals.
    pub fn fit<'a>(passages: impl IntoIterator<Item = &'a Passage> + Clone) -> Self {
        let mut per: Vec<Vec<f64>> = vec![Vec::new(); BANDS];
        for p in passages.clone() {
            per[band(p.speed)].push((p.peak - p.static_force) / p.static_force);
        }
        let all: Vec<f64> = per.iter().flatten().copied().collect();
        let fallback = robust(&mut all.clone()).unwrap_or((0.0, 0.02));
        let mut median = [fallback.0; BANDS];
        let mut spread = [fallback.1.max(1e-3); BANDS];
        for (b, v) in per.iter_mut().enumerate() {
            if v.len() < 30 {
                continue;
            }
            let (m0, s0) = robust(v).unwrap_or(fallback);
            let mut kept: Vec<f64> = v.iter().copied().filter(|x| *x < m0 + 3.0 * s0).collect();
            let (m, s) = robust(&mut kept).unwrap_or((m0, s0));
            median[b] = m;
            spread[b] = s.max(1e-3);
        }
        let mut by_station: std::collections::BTreeMap<String, Vec<f64>> = Default::default();
        for p in passages {
            let b = band(p.speed);
            let z = (p.peak - p.static_force) / p.static_force - median[b];
            let slot = by_station.entry(p.station.clone()).or_default();
            if z < 3.0 * spread[b] {
                slot.push(z);
            }
        }
        let offset = by_station
            .into_iter()
            .map(|(s, mut v)| (s, robust(&mut v).map_or(0.0, |r| r.0)))
            .collect();
        RoundLevel {
            median,
            spread,
            offset,
        }
    }

    /// (mean, spread) of a round reading d = y − y0, N, at this passage.
    pub fn of(&self, p: &Passage) -> (f64, f64) {
        let b = band(p.speed);
        let o = self.offset.get(&p.station).copied().unwrap_or(0.0);
        (
            p.static_force * (self.median[b] + o),
            p.static_force * self.spread[b],
        )
    }
}

/// One wheel's estimate.
#[derive(Clone, Debug, PartialEq)]
pub struct WheelEstimate {
    pub wheel: String,
    /// P(the wheel has a flat | its passages).
    pub p_flat: f64,
    /// Given a flat: the median of its length at the last passage and the 90 % credible
    /// interval, m.
    pub median: f64,
    pub lo: f64,
    pub hi: f64,
    /// P(length > 63.5 mm), P(length > the user's limit).
    pub p_cfr: f64,
    pub p_limit: f64,
    /// The median's depth by the relation, m.
    pub depth: f64,
    pub passages: usize,
    pub stations: usize,
    /// UTC seconds of the first and last passage used.
    pub first_seen: f64,
    pub last_seen: f64,
    /// P(the flat grows | a flat, its passages).
    pub p_growing: f64,
    /// The posterior over the grid of the length at the last passage: P(no flat) first,
    /// then each length's.
    pub posterior: Vec<f64>,
    /// Given a flat, the posterior over the growth rates [`GROWTH`].
    pub growth: Vec<f64>,
}

/// A station's factor on the dynamic force, with its 90 % interval.
#[derive(Clone, Debug, PartialEq)]
pub struct StationFactor {
    pub station: String,
    pub factor: f64,
    pub lo: f64,
    pub hi: f64,
    /// Seen impacts of wheels seen at several stations that tie it to the others.
    pub tied_passages: usize,
    /// The offset of its round readings (its detector's gain on the static part).
    pub round_offset: f64,
}

/// The fleet's estimate.
#[derive(Clone, Debug)]
pub struct Fleet {
    pub wheels: Vec<WheelEstimate>,
    pub stations: Vec<StationFactor>,
    /// The model as fitted (round level, station factors, prior): any wheel's posterior.
    pub fitted: Fitted,
    /// Passages of the wheels' current histories not used: outside the method's speed
    /// domain, or at a drifting detector after its drift started ...
    pub unused: usize,
    /// ... of them the drifting detectors'.
    pub unused_drifting: usize,
    /// The seen impacts of the wheels with a sharp flat (the drift watch's data).
    pub residuals: Vec<Residual>,
}

/// A seen impact of a wheel with a sharp flat: ln(d − m) − E[ln D̂] − E[ln g], what the
/// station factors and the drift watch are estimated from.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Residual {
    /// Index into the fleet's wheels.
    pub wheel: usize,
    /// Index into the fitted stations.
    pub station: usize,
    /// UTC seconds.
    pub time: f64,
    pub r: f64,
}

/// Scratch of one wheel's likelihood (reused: no allocation per wheel once warm).
#[derive(Default)]
pub struct Scratch {
    ln_d: Vec<f64>,
    inputs: Vec<ImpactInput>,
    f: Vec<f64>,
    /// Per (passage, length): ln of the passage's mixture density, and the hit's share.
    lm: Vec<f64>,
    hit_share: Vec<f64>,
    loglik: Vec<f64>,
    pre: Vec<Prepared>,
    order: Vec<usize>,
    acc: Vec<f64>,
    slope: Vec<f64>,
    ext: Vec<f64>,
    /// Per passage: days before the wheel's last passage.
    age: Vec<f64>,
    /// Per (passage, length): d ln D̂ / d ln L.
    slope_rows: Vec<f64>,
    /// The joint posterior given a flat: [growth rate][length now].
    joint: Vec<f64>,
}

/// What each passage contributes, prepared once.
#[derive(Clone, Copy)]
struct Prepared {
    station: usize,
    band: usize,
    /// The band of the method's shared error (× 2, + 1 where the table gives the force).
    error_band: usize,
    /// Above the round mean, N.
    dd: f64,
    /// Density of d under "round" (or unseen).
    p0: f64,
    /// The round readings' spread, N.
    sd_round: f64,
}

fn normal_pdf(x: f64, m: f64, s: f64) -> f64 {
    let z = (x - m) / s;
    (-0.5 * z * z).exp() / (s * (2.0 * std::f64::consts::PI).sqrt())
}

/// Quantile of the conditional (flat) posterior, interpolated in ln L between grid nodes.
fn quantile(lengths: &[f64], w: &[f64], q: f64) -> f64 {
    let total: f64 = w.iter().sum();
    if total <= 0.0 {
        return f64::NAN;
    }
    // Each node carries its mass over a cell in ln L centred on it.
    let h = (lengths[1] / lengths[0]).ln();
    let mut acc = 0.0;
    for (j, &m) in w.iter().enumerate() {
        let m = m / total;
        if acc + m >= q {
            let f = if m > 0.0 { (q - acc) / m } else { 0.5 };
            return (lengths[j].ln() + (f - 0.5) * h).exp();
        }
        acc += m;
    }
    lengths[lengths.len() - 1]
}

/// Passages at a station from a time on that the estimate leaves out (a drifting detector).
#[derive(Clone, Debug, PartialEq)]
pub struct Exclusion {
    pub station: String,
    /// UTC seconds.
    pub from: f64,
}

/// The fleet model once fitted: the round level, the station factors and the prior; it gives
/// any wheel's posterior from its passages.
#[derive(Clone, Debug)]
pub struct Fitted {
    cal: Calibration,
    pub options: FleetOptions,
    kernel: std::sync::Arc<Kernel>,
    /// The flat lengths of the grid, m.
    pub lengths: Vec<f64>,
    pub method_error: f64,
    pub round: RoundLevel,
    pub stations: Vec<String>,
    pub ln_factor: Vec<f64>,
    /// P(flat) a priori (estimated from the fleet by EM).
    pub prior_flat: f64,
    /// The weights of the growth rates [`GROWTH`] a priori, given a flat (EM too).
    pub growth_prior: [f64; GROWTH.len()],
    pub excluded: Vec<Exclusion>,
    /// The full-model table on the length grid, its error σ and what it was read from.
    table: Option<std::sync::Arc<Projected>>,
    pub table_error: f64,
    pub table_source: Option<String>,
}

/// Where the estimate takes the dynamic force of a flat from: KAM, and a full-model sweep
/// table where one covers the passage ([`super::force`]).
#[derive(Clone, Copy, Debug)]
pub struct Method<'a> {
    pub kam: &'a Calibration,
    pub table: Option<&'a SweepTable>,
}

impl<'a> Method<'a> {
    /// KAM alone.
    pub fn kam(kam: &'a Calibration) -> Self {
        Method { kam, table: None }
    }
}

/// Tabulates the estimate's kernel now (a server does it before its first request).
pub fn prepare() {
    let _ = Kernel::shared();
}

impl Fitted {
    /// The model for a calibration, options and round level, every station factor 1.
    pub fn new(method: Method<'_>, o: &FleetOptions, round: RoundLevel) -> Result<Self, String> {
        o.check()?;
        let cal = method.kam;
        let (l0, l1) = o.lengths;
        let lengths: Vec<f64> = (0..o.grid)
            .map(|j| l0 * (l1 / l0).powf(j as f64 / (o.grid - 1) as f64))
            .collect();
        let stations: Vec<String> = round.offset.keys().cloned().collect();
        Ok(Fitted {
            cal: cal.clone(),
            options: o.clone(),
            kernel: Kernel::shared(),
            lengths,
            method_error: o.method_error.unwrap_or(cal.quality.rms_rel).max(1e-3),
            ln_factor: vec![0.0; stations.len()],
            stations,
            round,
            prior_flat: 0.05,
            growth_prior: [0.8, 0.05, 0.05, 0.05, 0.05],
            excluded: Vec::new(),
            table: None,
            table_error: 0.0,
            table_source: None,
        })
        .and_then(|mut f| {
            if let Some(t) = method.table {
                f.table = Some(std::sync::Arc::new(t.project(&f.lengths)?));
                // Its leave-one-out error, floored at 1 % (the stations' tracks differ from
                // the table's beyond their factors).
                f.table_error = t.error.max(0.01);
                f.table_source = Some(t.source.clone());
            }
            Ok(f)
        })
    }

    /// Whether a passage is used: inside KAM's speed domain (outside it the force is
    /// extrapolated), with a static force and a finite peak, and not at a drifting detector
    /// after its drift started.
    pub fn usable(&self, p: &Passage) -> bool {
        self.unused_because(p).is_none()
    }

    /// Why a passage is left out of the estimate (`None`: it is used).
    pub fn unused_because(&self, p: &Passage) -> Option<String> {
        let v = p.speed * 3.6;
        let dom = &self.cal.domain;
        if !(v >= dom.speed_kmh[0] && v <= dom.speed_kmh[1]) {
            return Some(format!(
                "speed {v:.1} km/h outside the method's {}–{} km/h",
                dom.speed_kmh[0], dom.speed_kmh[1]
            ));
        }
        if !(p.static_force > 0.0 && p.peak.is_finite()) {
            return Some("no static force or peak".into());
        }
        self.excluded
            .iter()
            .find(|e| e.station == p.station && p.time >= e.from)
            .map(|e| format!("{} drifting from {}", e.station, super::time::date(e.from)))
    }

    fn station_of(&self, s: &str) -> Option<usize> {
        self.stations.binary_search_by(|n| n.as_str().cmp(s)).ok()
    }

    /// A station's factor (1 for one the fit did not see).
    pub fn factor(&self, station: &str) -> f64 {
        self.station_of(station)
            .map_or(1.0, |k| self.ln_factor[k].exp())
    }

    /// Sets the stations' factors by name (those not named stay 1).
    pub fn set_factors(&mut self, factors: &std::collections::BTreeMap<String, f64>) {
        for (k, name) in self.stations.iter().enumerate() {
            if let Some(f) = factors.get(name).filter(|f| f.is_finite() && **f > 0.0) {
                self.ln_factor[k] = f.ln();
            }
        }
    }

    fn prepare(&self, p: &Passage) -> Prepared {
        let (m, s) = self.round.of(p);
        let d = p.peak - p.static_force;
        Prepared {
            station: self.station_of(&p.station).unwrap_or(usize::MAX),
            band: band(p.speed),
            error_band: 2 * (p.speed * 3.6 / self.options.error_band_kmh) as usize,
            dd: d - m,
            p0: normal_pdf(d, m, s),
            sd_round: s,
        }
    }

    /// Whether the steady-flat log-likelihoods leave P(flat) below 1e-4 (a screen: such a
    /// wheel's growth is not evaluated).
    fn no_flat_evidence(&self, round: f64, steady: &[f64]) -> bool {
        let top = steady.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let flat = top
            + steady.iter().map(|x| (x - top).exp()).sum::<f64>().ln()
            + (self.prior_flat / steady.len() as f64).ln();
        flat - ((1.0 - self.prior_flat).ln() + round) < (1e-4f64).ln()
    }

    /// Log-likelihood of each grid node (no flat first) of one wheel's passages into
    /// `s.loglik`; ln D̂ of each (passage, length) into `s.ln_d`, the hit's share of each
    /// passage's density into `s.hit_share`.
    fn loglik(&self, ps: &[&Passage], s: &mut Scratch) {
        let nl = self.lengths.len();
        let n = ps.len();
        s.loglik.clear();
        s.loglik.resize(nl + 1, 0.0);
        s.loglik[0] = s.pre.iter().map(|q| q.p0.max(1e-300).ln()).sum();
        // ln D̂ at mid-span at every (passage, length): the table's where it covers the
        // passage, else KAM's.
        s.ln_d.clear();
        s.ln_d.resize(n * nl, 0.0);
        s.inputs.clear();
        for (i, p) in ps.iter().enumerate() {
            let row = &mut s.ln_d[i * nl..][..nl];
            if self.table.as_ref().is_some_and(|t| t.fill(p, row)) {
                s.pre[i].error_band += 1;
                continue;
            }
            for &l in &self.lengths {
                s.inputs.push(ImpactInput {
                    speed: p.speed,
                    flat_length: l,
                    flat_depth: self.options.relation.depth(l, p.radius),
                    wheel_radius: p.radius,
                    static_load: p.static_force,
                    psi: 0.0,
                });
            }
        }
        s.f.resize(s.inputs.len(), 0.0);
        self.cal.f_max_batch(&s.inputs, &mut s.f);
        let mut k = 0;
        for i in 0..n {
            if s.pre[i].error_band.is_multiple_of(2) {
                for j in 0..nl {
                    s.ln_d[i * nl + j] = s.f[k].max(1e-9).ln();
                    k += 1;
                }
            }
        }
        // Each passage's mixture density at each length (e = 1).
        let c = self.options.coverage;
        let noise = self.options.noise;
        let k = &*self.kernel;
        s.lm.resize(n * nl, 0.0);
        s.hit_share.resize(n * nl, 0.0);
        for (i, q) in s.pre.iter().enumerate() {
            let ln_a = self.ln_factor.get(q.station).copied().unwrap_or(0.0);
            let ln_dd = if q.dd > 0.0 {
                q.dd.ln()
            } else {
                f64::NEG_INFINITY
            };
            for j in 0..nl {
                let ln_dyn = s.ln_d[i * nl + j] + ln_a;
                let dyn_f = ln_dyn.exp();
                let sd = q.sd_round.hypot(noise * dyn_f);
                let hit = if sd > dyn_f / NORMAL_BELOW || q.dd <= 0.0 {
                    let var = sd * sd + dyn_f * dyn_f * k.var_g[q.band];
                    normal_pdf(q.dd, dyn_f * k.mean_g[q.band], var.sqrt())
                } else {
                    k.at(q.band, Kernel::sigma_row(sd / dyn_f), ln_dd - ln_dyn) / q.dd
                };
                let m = c * hit + (1.0 - c) * q.p0;
                s.lm[i * nl + j] = m.max(1e-300).ln();
                s.hit_share[i * nl + j] = if m > 0.0 { c * hit / m } else { 0.0 };
            }
        }
        // Passages by the band of the method's error: each band's likelihood convolved
        // over ln L by its shared error, for each growth rate (a flat growing at g a day was
        // shorter by g·age in ln L at a passage `age` days before the last: its likelihood
        // there is read `g·age / h` cells lower).
        s.order.clear();
        s.order.extend(0..n);
        let pre = &s.pre;
        s.order.sort_by_key(|&i| pre[i].error_band);
        let h = (self.lengths[1] / self.lengths[0]).ln();
        let last = ps.iter().map(|p| p.time).fold(f64::NEG_INFINITY, f64::max);
        s.age.clear();
        s.age.extend(ps.iter().map(|p| (last - p.time) / DAY));
        s.loglik.resize(1 + GROWTH.len() * nl, 0.0);
        // Each passage's slope d ln D̂ / d ln L at every node, once.
        s.slope_rows.clear();
        for i in 0..n {
            let ld = &s.ln_d[i * nl..][..nl];
            for j in 0..nl {
                let (lo, hi) = (j.saturating_sub(1), (j + 1).min(nl - 1));
                s.slope_rows
                    .push((ld[hi] - ld[lo]) / ((hi - lo).max(1) as f64 * h));
            }
        }
        for (k, g) in GROWTH.iter().enumerate() {
            if k > 0 && self.no_flat_evidence(s.loglik[0], &s.loglik[1..1 + nl]) {
                // A wheel whose passages hold no evidence of a flat at all (P(flat) below
                // 1e-4 without growth): its flat's growth is not evaluated, each rate's
                // likelihood taken as the steady one's (its growth posterior is the prior).
                let (head, tail) = s.loglik.split_at_mut(1 + nl);
                tail[(k - 1) * nl..][..nl].copy_from_slice(&head[1..]);
                continue;
            }
            let mut a = 0;
            while a < n {
                let eb = s.pre[s.order[a]].error_band;
                let mut b = a;
                while b < n && s.pre[s.order[b]].error_band == eb {
                    b += 1;
                }
                s.acc.clear();
                s.acc.resize(nl, 0.0);
                s.slope.clear();
                s.slope.resize(nl, 0.0);
                for &i in &s.order[a..b] {
                    let lm = &s.lm[i * nl..][..nl];
                    let sl = &s.slope_rows[i * nl..][..nl];
                    let shift = g * s.age[i] / h;
                    if shift == 0.0 {
                        for j in 0..nl {
                            s.acc[j] += lm[j];
                            s.slope[j] += sl[j];
                        }
                    } else {
                        for j in 0..nl {
                            let x = j as f64 - shift;
                            s.acc[j] += lerp(lm, x);
                            s.slope[j] += lerp(sl, x);
                        }
                    }
                }
                let count = (b - a) as f64;
                let sigma = if eb % 2 == 1 {
                    self.table_error
                } else {
                    self.method_error
                };
                convolve(
                    &s.acc,
                    &s.slope,
                    count,
                    sigma / h,
                    &mut s.ext,
                    &mut s.loglik[1 + k * nl..][..nl],
                );
                a = b;
            }
        }
    }

    /// The posterior of one wheel from its passages (usable ones, in time order; None if
    /// there are none).
    pub fn wheel(&self, wheel: &str, ps: &[&Passage], s: &mut Scratch) -> Option<WheelEstimate> {
        if ps.is_empty() {
            return None;
        }
        s.pre.clear();
        for p in ps {
            let q = self.prepare(p);
            s.pre.push(q);
        }
        self.loglik(ps, s);
        let nl = self.lengths.len();
        let prior = self.prior_flat;
        let ll = &s.loglik;
        let lp0 = (1.0 - prior).ln() + ll[0];
        let lp = |k: usize, j: usize| {
            (prior * self.growth_prior[k] / nl as f64).ln() + ll[1 + k * nl + j]
        };
        let mut top = lp0;
        for k in 0..GROWTH.len() {
            for j in 0..nl {
                top = top.max(lp(k, j));
            }
        }
        let none = (lp0 - top).exp();
        s.joint.clear();
        for k in 0..GROWTH.len() {
            for j in 0..nl {
                s.joint.push((lp(k, j) - top).exp());
            }
        }
        let z = none + s.joint.iter().sum::<f64>();
        s.joint.iter_mut().for_each(|x| *x /= z);
        // The marginals: over the length now (no flat first), and over the growth rates.
        let mut post = vec![0.0; nl + 1];
        post[0] = none / z;
        let mut growth = vec![0.0; GROWTH.len()];
        for k in 0..GROWTH.len() {
            for j in 0..nl {
                let m = s.joint[k * nl + j];
                post[1 + j] += m;
                growth[k] += m;
            }
        }
        let p_flat = 1.0 - post[0];
        growth.iter_mut().for_each(|g| *g /= p_flat.max(1e-300));
        let flat = &post[1..];
        let hcell = (self.lengths[1] / self.lengths[0]).ln();
        let beyond = |lim: f64| -> f64 {
            // The node's mass split at the limit by its cell in ln L.
            self.lengths
                .iter()
                .zip(flat)
                .map(|(l, m)| m * ((l.ln() - lim.ln()) / hcell + 0.5).clamp(0.0, 1.0))
                .sum::<f64>()
                // A sum of probabilities may pass 1 by its last bit.
                .clamp(0.0, 1.0)
        };
        let median = quantile(&self.lengths, flat, 0.5);
        let mut st: Vec<&str> = ps.iter().map(|p| p.station.as_str()).collect();
        st.sort_unstable();
        st.dedup();
        Some(WheelEstimate {
            wheel: wheel.to_string(),
            p_flat,
            p_growing: (1.0 - growth[0]).clamp(0.0, 1.0),
            median,
            lo: quantile(&self.lengths, flat, 0.05),
            hi: quantile(&self.lengths, flat, 0.95),
            p_cfr: beyond(CFR_LIMIT),
            p_limit: beyond(self.options.limit),
            depth: self.options.relation.depth(median, ps[0].radius),
            passages: ps.len(),
            stations: st.len(),
            first_seen: ps[0].time,
            last_seen: ps[ps.len() - 1].time,
            posterior: post,
            growth,
        })
    }

    /// The wheel's estimate after each of its passages (its first k, k = 1 … n).
    pub fn over_time(&self, wheel: &str, ps: &[&Passage]) -> Vec<WheelEstimate> {
        let mut s = Scratch::default();
        (1..=ps.len())
            .filter_map(|k| self.wheel(wheel, &ps[..k], &mut s))
            .collect()
    }

    /// The residuals of the wheel just estimated into `s` (its seen impacts, if its flat is
    /// sharp): ln(d − m) − E[ln D̂] − E[ln g] of each.
    fn residuals(
        &self,
        w: &WheelEstimate,
        ps: &[&Passage],
        s: &Scratch,
        wheel: usize,
        out: &mut Vec<Residual>,
    ) {
        if w.p_flat < 0.95 || w.hi / w.lo > 2.5 {
            return;
        }
        let nl = self.lengths.len();
        for (i, q) in s.pre.iter().enumerate() {
            if q.dd <= 0.0 || q.station >= self.stations.len() {
                continue;
            }
            let (mut ln_d, mut share) = (0.0, 0.0);
            let h = (self.lengths[1] / self.lengths[0]).ln();
            let (ld, hs) = (&s.ln_d[i * nl..][..nl], &s.hit_share[i * nl..][..nl]);
            for (k, g) in GROWTH.iter().enumerate() {
                let shift = g * s.age[i] / h;
                for j in 0..nl {
                    let pj = s.joint[k * nl + j] / w.p_flat;
                    let x = j as f64 - shift;
                    ln_d += pj * lerp(ld, x);
                    share += pj * lerp(hs, x);
                }
            }
            // Only an impact a zone surely saw says something of the station, and only one
            // well above the round readings' noise: a weak one that read high is the more
            // likely to pass as seen, and the logarithm of a noisy small force is biased.
            let strong = q.sd_round
                <= STRONG * (ln_d + self.ln_factor.get(q.station).copied().unwrap_or(0.0)).exp();
            if share > 0.9 && strong {
                out.push(Residual {
                    wheel,
                    station: q.station,
                    time: ps[i].time,
                    r: q.dd.ln() - ln_d - self.kernel.mean_lg[q.band],
                });
            }
        }
    }
}

/// Linear interpolation of a grid row at a fractional index, held at its ends.
fn lerp(row: &[f64], x: f64) -> f64 {
    let last = row.len() - 1;
    if x.is_nan() || x <= 0.0 {
        return row[0];
    }
    if x >= last as f64 {
        return row[last];
    }
    let j = x as usize;
    let f = x - j as f64;
    row[j] * (1.0 - f) + row[j + 1] * f
}

/// Adds to `out[j]` the band's log-likelihood at node j convolved over ln L with a Gaussian
/// of `sigma_cells / β_j` cells (β_j = `slope_sum[j] / count`, the band's mean d ln D̂/d ln L).
/// Outside the grid the log-likelihood continues from its edges, never rising outward.
fn convolve(
    acc: &[f64],
    slope_sum: &[f64],
    count: f64,
    sigma_cells: f64,
    ext: &mut Vec<f64>,
    out: &mut [f64],
) {
    let nl = acc.len();
    // Each node's kernel (β floored at 0.2), and the reach of the widest: only that much of
    // the continued log-likelihood is needed.
    let width = |j: usize| sigma_cells / (slope_sum[j] / count).max(0.2);
    let reach = (0..nl)
        .map(|j| ((3.5 * width(j)).ceil() as usize).clamp(1, 4 * nl))
        .max()
        .unwrap_or(1);
    let down_lo = (acc[0] - acc[1.min(nl - 1)]).min(0.0);
    let down_hi = (acc[nl - 1] - acc[nl.saturating_sub(2)]).min(0.0);
    ext.clear();
    ext.extend((0..reach).rev().map(|k| acc[0] + down_lo * (k + 1) as f64));
    ext.extend_from_slice(acc);
    ext.extend((0..reach).map(|k| acc[nl - 1] + down_hi * (k + 1) as f64));
    let top = ext.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    ext.iter_mut().for_each(|x| *x = (*x - top).exp());
    for j in 0..nl {
        let sc = width(j);
        let m = ((3.5 * sc).ceil() as usize).clamp(1, reach);
        // Gaussian weights by recurrence: w_k = q^(k²), q = exp(−1/(2 sc²)).
        let q = (-0.5 / (sc * sc)).exp();
        let q2 = q * q;
        let c = j + reach;
        let (mut sum, mut norm) = (ext[c], 1.0);
        let (mut w, mut step) = (1.0, q);
        for k in 1..=m {
            w *= step;
            step *= q2;
            sum += w * (ext[c - k] + ext[c + k]);
            norm += 2.0 * w;
        }
        out[j] += (sum / norm).max(1e-300).ln() + top;
    }
}

/// The two-way fit of the residuals r = u_w + ln a_s over wheels (each a slice of
/// (station, residual)), least squares with ln a_s shrunk towards 0 by a prior N(0, 0.1²),
/// before the scale is fixed. Each wheel's u_w is profiled out exactly: with c_ws the
/// wheel's passages at station s, n_w all of them, S_ws and R_w their residual sums, the
/// factors solve (Σ_w diag(c_w) − c_w c_wᵀ / n_w + λ I) ln a = Σ_w S_w − c_w R_w / n_w,
/// λ = σ² / 0.1² (σ² the residuals' variance, from a first solve).
fn two_way(wheels: &[&[(usize, f64)]], ns: usize) -> Vec<f64> {
    if ns == 0 {
        return Vec::new();
    }
    // Per wheel: (station, count, sum) of its passages.
    let mut per: Vec<(usize, f64, f64)> = Vec::new();
    let solve_with = |lambda: f64, per: &mut Vec<(usize, f64, f64)>| -> Vec<f64> {
        let mut m = vec![0.0; ns * ns];
        let mut b = vec![0.0; ns];
        for w in wheels {
            per.clear();
            for &(s, r) in w.iter() {
                match per.iter_mut().find(|x| x.0 == s) {
                    Some(x) => {
                        x.1 += 1.0;
                        x.2 += r;
                    }
                    None => per.push((s, 1.0, r)),
                }
            }
            let n = w.len() as f64;
            let total: f64 = w.iter().map(|x| x.1).sum();
            for &(s1, c1, sum1) in per.iter() {
                m[s1 * ns + s1] += c1;
                b[s1] += sum1 - c1 * total / n;
                for &(s2, c2, _) in per.iter() {
                    m[s1 * ns + s2] -= c1 * c2 / n;
                }
            }
        }
        for s in 0..ns {
            m[s * ns + s] += lambda;
        }
        solve(&mut m, &mut b, ns);
        b
    };
    let first = solve_with(1.0, &mut per);
    // The residual variance about the first fit.
    let (mut sse, mut n) = (0.0, 0.0f64);
    for w in wheels {
        let u = w.iter().map(|(s, r)| r - first[*s]).sum::<f64>() / w.len() as f64;
        for (s, r) in w.iter() {
            sse += (r - u - first[*s]).powi(2);
            n += 1.0;
        }
    }
    solve_with((sse / n.max(1.0)).max(1e-6) / 0.01, &mut per)
}

/// Solves the symmetric positive definite system m x = b in place (b becomes x) by Gaussian
/// elimination with partial pivoting (a handful of stations).
fn solve(m: &mut [f64], b: &mut [f64], n: usize) {
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| m[i * n + k].abs().total_cmp(&m[j * n + k].abs()))
            .unwrap_or(k);
        if p != k {
            for j in 0..n {
                m.swap(k * n + j, p * n + j);
            }
            b.swap(k, p);
        }
        let d = m[k * n + k];
        if d.abs() < 1e-300 {
            continue;
        }
        for i in k + 1..n {
            let f = m[i * n + k] / d;
            if f == 0.0 {
                continue;
            }
            for j in k..n {
                m[i * n + j] -= f * m[k * n + j];
            }
            b[i] -= f * b[k];
        }
    }
    for k in (0..n).rev() {
        let mut acc = b[k];
        for j in k + 1..n {
            acc -= m[k * n + j] * b[j];
        }
        let d = m[k * n + k];
        b[k] = if d.abs() < 1e-300 { 0.0 } else { acc / d };
    }
}

/// Fixes the scale of the factors: the reference station's (or the median station's) is 1.
fn normalise(ln_a: &mut [f64], reference: Option<usize>) {
    if ln_a.is_empty() {
        return;
    }
    let r = match reference {
        Some(k) => ln_a[k],
        None => {
            let mut v = ln_a.to_vec();
            v.sort_by(f64::total_cmp);
            v[v.len() / 2]
        }
    };
    ln_a.iter_mut().for_each(|x| *x -= r);
}

/// Wheels the rounds before the last are fitted on.
const SAMPLE: usize = 20_000;

/// Bootstrap resamples of the wheels for the factors' interval.
const BOOTSTRAP: usize = 64;

/// The fleet's wheels estimated from their histories, with the station factors estimated
/// jointly; `method` gives the dynamic force (KAM, or a table where it covers); passages of `excluded` stations after
/// their time are left out.
pub fn estimate(
    passages: &[Passage],
    histories: &[History],
    method: Method<'_>,
    o: &FleetOptions,
    excluded: &[Exclusion],
) -> Result<Fleet, String> {
    o.check()?;
    let mut probe = Fitted::new(method, o, RoundLevel::fit(&[]))?;
    probe.excluded = excluded.to_vec();
    let groups: Vec<Vec<&Passage>> = histories
        .iter()
        .map(|h| {
            h.passages
                .iter()
                .map(|&i| &passages[i])
                .filter(|p| probe.usable(p))
                .collect()
        })
        .collect();
    let unused = histories.iter().map(|h| h.passages.len()).sum::<usize>()
        - groups.iter().map(Vec::len).sum::<usize>();
    let unused_drifting = histories
        .iter()
        .flat_map(|h| h.passages.iter().map(|&i| &passages[i]))
        .filter(|p| {
            excluded
                .iter()
                .any(|e| e.station == p.station && p.time >= e.from)
        })
        .count();
    let mut fit = Fitted::new(method, o, RoundLevel::fit(groups.iter().flatten().copied()))?;
    fit.excluded = excluded.to_vec();
    let ns = fit.stations.len();
    let reference = match &o.reference_station {
        Some(name) => Some(
            fit.station_of(name)
                .ok_or_else(|| format!("reference_station = {name}: no passage used at it"))?,
        ),
        None => None,
    };
    let mut scratch = Scratch::default();
    let mut wheels = Vec::new();
    // The residuals of the sharp flat wheels, and the (station, residual) sets of those seen
    // at two stations or more, which tie the stations.
    let mut residuals: Vec<Residual> = Vec::new();
    let mut tying: Vec<(usize, f64)> = Vec::new();
    let mut spans: Vec<(usize, usize)> = Vec::new();
    // The rounds before the last fit the factors and the prior on at most SAMPLE wheels
    // (every k-th: a fleet's worth of flats tie the stations as well as the whole fleet).
    let stride = histories.len().div_ceil(SAMPLE).max(1);
    for round in 0..o.rounds {
        let last = round + 1 == o.rounds;
        wheels.clear();
        residuals.clear();
        tying.clear();
        spans.clear();
        for (k, (h, ps)) in histories.iter().zip(&groups).enumerate() {
            if !last && k % stride != 0 {
                continue;
            }
            let Some(w) = fit.wheel(&h.wheel, ps, &mut scratch) else {
                continue;
            };
            let a = residuals.len();
            fit.residuals(&w, ps, &scratch, wheels.len(), &mut residuals);
            let own = &residuals[a..];
            if own.iter().any(|r| r.station != own[0].station) {
                let b = tying.len();
                tying.extend(own.iter().map(|r| (r.station, r.r)));
                spans.push((b, tying.len()));
            }
            wheels.push(w);
        }
        // EM step of the prior, floored so that a rare defect is never impossible.
        fit.prior_flat = (wheels.iter().map(|w| w.p_flat).sum::<f64>()
            / wheels.len().max(1) as f64)
            .clamp(0.002, 0.5);
        // And of the growth rates, over the flats.
        let mut g = [0.0; GROWTH.len()];
        for w in &wheels {
            for (k, x) in w.growth.iter().enumerate() {
                g[k] += w.p_flat * x;
            }
        }
        let total: f64 = g.iter().sum();
        if total > 1.0 {
            for (k, x) in g.iter().enumerate() {
                fit.growth_prior[k] = (x / total).max(0.01);
            }
            let z: f64 = fit.growth_prior.iter().sum();
            fit.growth_prior.iter_mut().for_each(|x| *x /= z);
        }
        let sets: Vec<&[(usize, f64)]> = spans.iter().map(|&(a, b)| &tying[a..b]).collect();
        let mut ln_a = two_way(&sets, ns);
        normalise(&mut ln_a, reference);
        fit.ln_factor = ln_a;
    }
    // The factors' interval: the two-way fit on wheels resampled with replacement.
    let sets: Vec<&[(usize, f64)]> = spans.iter().map(|&(a, b)| &tying[a..b]).collect();
    let mut draws: Vec<Vec<f64>> = vec![Vec::with_capacity(BOOTSTRAP); ns];
    let mut rng = SplitMix(0x0046_4c45_4554);
    let mut sample: Vec<&[(usize, f64)]> = Vec::with_capacity(sets.len());
    for _ in 0..if sets.is_empty() { 0 } else { BOOTSTRAP } {
        sample.clear();
        for _ in 0..sets.len() {
            sample.push(sets[(rng.next_u64() % sets.len() as u64) as usize]);
        }
        let mut ln_a = two_way(&sample, ns);
        normalise(&mut ln_a, reference);
        for (s, v) in ln_a.iter().enumerate() {
            draws[s].push(*v);
        }
    }
    let mut counts = vec![0usize; ns];
    for (s, _) in &tying {
        counts[*s] += 1;
    }
    let stations = fit
        .stations
        .iter()
        .enumerate()
        .map(|(s, name)| {
            let la = fit.ln_factor[s];
            let d = &draws[s];
            // No tie: the prior's interval, ln a ~ N(0, 0.1²).
            let se = if d.len() < 2 {
                0.1
            } else {
                let m = d.iter().sum::<f64>() / d.len() as f64;
                (d.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (d.len() - 1) as f64).sqrt()
            };
            StationFactor {
                station: name.clone(),
                factor: la.exp(),
                lo: (la - 1.645 * se).exp(),
                hi: (la + 1.645 * se).exp(),
                tied_passages: counts[s],
                round_offset: fit.round.offset.get(name).copied().unwrap_or(0.0),
            }
        })
        .collect();
    Ok(Fleet {
        wheels,
        stations,
        fitted: fit,
        unused,
        unused_drifting,
        residuals,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_kernel_integrates_to_one_and_is_shifted_by_the_position_factor() {
        let k = Kernel::new();
        for (b, row) in [(3, 2), (11, 10), (12, 30)] {
            let mass: f64 = (0..k.n)
                .map(|j| k.at(b, row, k.r0 + j as f64 * k.dr))
                .sum::<f64>()
                * k.dr;
            assert!((mass - 1.0).abs() < 2e-3, "band {b} row {row}: {mass}");
            // The mean of r is the mean of ln g over the half bay (g ≥ 1: one-sided).
            let mean: f64 = (0..k.n)
                .map(|j| {
                    let r = k.r0 + j as f64 * k.dr;
                    r * k.at(b, row, r)
                })
                .sum::<f64>()
                * k.dr;
            let v = (b as f64 + 0.5) * BAND_KMH;
            let want: f64 = (0..1000)
                .map(|i| position_factor(0.5 * (i as f64 + 0.5) / 1000.0, v).ln())
                .sum::<f64>()
                / 1000.0;
            assert!(mean > 0.0 && (mean - want).abs() < 2e-3, "{mean} vs {want}");
        }
    }

    #[test]
    fn quantiles_of_a_posterior_on_the_grid() {
        let l: Vec<f64> = (0..41).map(|j| 0.01 * 1.05f64.powi(j)).collect();
        // All mass on one node: its cell's ends bound every quantile.
        let mut w = vec![0.0; 41];
        w[20] = 1.0;
        let (lo, mid, hi) = (
            quantile(&l, &w, 0.05),
            quantile(&l, &w, 0.5),
            quantile(&l, &w, 0.95),
        );
        assert!((mid / l[20] - 1.0).abs() < 1e-12);
        assert!(lo < mid && hi > mid && hi / lo < 1.05 + 1e-9);
    }

    #[test]
    fn the_convolution_widens_a_gaussian_log_likelihood_by_the_shared_error() {
        // A Gaussian likelihood of sd 3 cells convolved with a kernel of 4 cells (β = 1) is a
        // Gaussian of sd 5 cells (variances add): its curvature at the peak is −1/25.
        let nl = 81;
        let acc: Vec<f64> = (0..nl)
            .map(|j| -0.5 * ((j as f64 - 40.0) / 3.0).powi(2))
            .collect();
        let slope = vec![1.0; nl];
        let mut out = vec![0.0; nl];
        convolve(&acc, &slope, 1.0, 4.0, &mut Vec::new(), &mut out);
        let curv = out[39] - 2.0 * out[40] + out[41];
        assert!((curv + 1.0 / 25.0).abs() < 1e-3, "curvature {curv}");
        // β = 2 halves the kernel's width in cells: sd² = 9 + 4.
        let mut out2 = vec![0.0; nl];
        convolve(&acc, &vec![2.0; nl], 1.0, 4.0, &mut Vec::new(), &mut out2);
        let curv2 = out2[39] - 2.0 * out2[40] + out2[41];
        assert!((curv2 + 1.0 / 13.0).abs() < 1e-3, "curvature {curv2}");
    }

    #[test]
    fn the_two_way_fit_is_exact_when_wheels_tie_the_stations_only_in_a_chain() {
        // Each wheel passes two neighbouring stations of five (1–2, 2–3, …): the weakest
        // tie. ln a = (0, 0.06, −0.05, 0.03, −0.07), no noise: the fit is exact but for the
        // prior's pull, λ ≈ 0 here (the residuals are exact).
        let truth = [0.0, 0.06, -0.05, 0.03, -0.07];
        let data: Vec<Vec<(usize, f64)>> = (0..200)
            .map(|k| {
                let s = k % 4;
                let u = 0.3 * ((k * 37 % 11) as f64 / 11.0 - 0.5);
                vec![
                    (s, u + truth[s]),
                    (s + 1, u + truth[s + 1]),
                    (s, u + truth[s]),
                ]
            })
            .collect();
        let sets: Vec<&[(usize, f64)]> = data.iter().map(Vec::as_slice).collect();
        let mut a = two_way(&sets, 5);
        normalise(&mut a, Some(0));
        for (e, t) in a.iter().zip(truth) {
            assert!((e - t).abs() < 1e-6, "{a:?}");
        }
    }

    #[test]
    fn the_two_way_fit_recovers_station_factors_whatever_each_wheel_reads() {
        // Wheels with arbitrary levels u_w, seen at stations with ln a = (0, 0.05, −0.03).
        let truth = [0.0, 0.05, -0.03];
        let mut rng = SplitMix(7);
        let data: Vec<Vec<(usize, f64)>> = (0..400)
            .map(|_| {
                let u = rng.unit() - 0.5;
                (0..6)
                    .map(|k| {
                        let s = (k + (rng.next_u64() % 3) as usize) % 3;
                        (s, u + truth[s] + 0.02 * (rng.unit() - 0.5))
                    })
                    .collect()
            })
            .collect();
        let sets: Vec<&[(usize, f64)]> = data.iter().map(Vec::as_slice).collect();
        let mut a = two_way(&sets, 3);
        normalise(&mut a, Some(0));
        for (e, t) in a.iter().zip(truth) {
            assert!((e - t).abs() < 2e-3, "{a:?}");
        }
    }
}
