//! The fleet, wheel by wheel (`vtrack wayside ingest | wheels | wheel | stations`,
//! `vtrack.fleet`): records ingested into a store (`vtrack_wayside::store`, SQLite), every
//! wheel's flat estimated from all its passages with the probability that it exceeds the
//! limits (`vtrack_wayside::fleet`), the stations' factors and drift, and a synthetic fleet
//! to prove it ([`synth`], [`check`]).

pub mod check;
pub mod synth;

use crate::error::{Error, Result};
use crate::progress::OnProgress;
use crate::wayside::{read_rows, Input};
use std::collections::BTreeMap;
use std::fmt::{self, Write as _};
use std::path::{Path, PathBuf};
use vtrack_wayside::fleet::drift::{DriftAlarm, DriftOptions, StationDay};
use vtrack_wayside::fleet::estimate::{Fitted, RoundLevel};
use vtrack_wayside::fleet::history::{passage, Event, EventKind, Identity, Passage};
use vtrack_wayside::fleet::{
    assess, histories, time, Assessment, Exclusion, FleetOptions, Method, SweepTable, WheelEstimate,
};
use vtrack_wayside::records::{Mapping, Record, Row};
use vtrack_wayside::rules::{self, Rule};
use vtrack_wayside::store::{Ingested, RankOrder, RankQuery, Store};

/// The rule sets whose strongest alarm each wheel shows.
pub const RULE_SETS: [&str; 3] = ["fra", "trafikverket", "ratio3"];

pub(crate) fn store_err(e: vtrack_wayside::store::StoreError) -> Error {
    Error::invalid(e.to_string())
}

/// The estimate's settings as a user gives them (the limit in mm, the depth relation by
/// name), shared by the CLI and Python; [`EstimateSettings::options`] checks them once.
#[derive(Clone, Debug, PartialEq)]
pub struct EstimateSettings {
    pub window_days: f64,
    pub coverage: f64,
    pub noise: f64,
    pub method_error: Option<f64>,
    pub limit_mm: f64,
    pub reference_station: Option<String>,
    pub error_band_kmh: f64,
    /// `chord` or `rounded`: the flat's depth from its length.
    pub relation: String,
}

impl Default for EstimateSettings {
    fn default() -> Self {
        let o = FleetOptions::default();
        EstimateSettings {
            window_days: o.window_days,
            coverage: o.coverage,
            noise: o.noise,
            method_error: o.method_error,
            limit_mm: o.limit * 1e3,
            reference_station: o.reference_station,
            error_band_kmh: o.error_band_kmh,
            relation: "chord".into(),
        }
    }
}

impl EstimateSettings {
    /// The estimate's options, checked (each error names the field, its value and range).
    pub fn options(&self) -> Result<FleetOptions> {
        let relation = vtrack_wayside::sizing::Relation::parse(&self.relation)
            .map_err(|_| Error::option("relation", self.relation.as_str(), "chord or rounded"))?;
        let o = FleetOptions {
            window_days: self.window_days,
            coverage: self.coverage,
            noise: self.noise,
            method_error: self.method_error,
            limit: self.limit_mm * 1e-3,
            reference_station: self.reference_station.clone(),
            error_band_kmh: self.error_band_kmh,
            relation,
            ..FleetOptions::default()
        };
        o.check().map_err(Error::invalid)?;
        Ok(o)
    }
}

/// What `vtrack wayside ingest` takes.
#[derive(Clone, Debug)]
pub struct IngestOptions {
    /// Records files (CSV or Parquet).
    pub files: Vec<PathBuf>,
    /// The store (created if absent).
    pub db: PathBuf,
    /// A workshop events file (CSV `wheel,time,event`: reprofiled or replaced).
    pub events: Option<PathBuf>,
    /// Column mapping `field=column[:unit],...`.
    pub columns: String,
    /// Refuse a whole file at its first bad row.
    pub strict: bool,
    /// Wheel radius and static load where the records give none, m and kN.
    pub radius_m: f64,
    pub load_kn: f64,
    /// Axles of a vehicle (a reversed vehicle's axles are counted from the other end).
    pub axles: u32,
    /// Estimate the fleet after the ingest (and store the estimates).
    pub estimate: bool,
    pub fleet: FleetOptions,
    pub method: MethodFiles,
}

/// Where the estimate takes a flat's dynamic force from: a KAM calibration (default: the
/// shipped one) and, where it covers a passage, a full-model sweep table (a sweep folder or
/// its `cases.csv`; speed × flat length × static load at mid-span, one wheel radius).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MethodFiles {
    pub calibration: Option<PathBuf>,
    pub table: Option<PathBuf>,
}

/// The method as loaded.
pub struct LoadedMethod {
    pub kam: vtrack_impact::Calibration,
    pub table: Option<SweepTable>,
}

impl LoadedMethod {
    pub fn method(&self) -> Method<'_> {
        Method {
            kam: &self.kam,
            table: self.table.as_ref(),
        }
    }
}

/// A full-model sweep table for the fleet from a sweep folder or a `cases.csv`.
pub fn read_sweep_table(path: &Path) -> Result<SweepTable> {
    let file = if path.is_dir() {
        path.join("cases.csv")
    } else {
        path.to_path_buf()
    };
    let text = std::fs::read_to_string(&file).map_err(|e| Error::read(&file, e))?;
    let what = file.display().to_string();
    let f = vtrack_io::frame::Frame::from_csv(&text, &what).map_err(Error::invalid)?;
    SweepTable::from_frame(&f, &what).map_err(Error::invalid)
}

/// Loads the calibration and the table of `m`; without a table, the store's (the one its last
/// estimate used), if any.
pub fn load_method(m: &MethodFiles, store: Option<&Store>) -> Result<LoadedMethod> {
    let kam = crate::kam::load_calibration(m.calibration.as_deref())?;
    let table = match (&m.table, store) {
        (Some(p), _) => Some(read_sweep_table(p)?),
        (None, Some(s)) => match s.force_table().map_err(store_err)? {
            Some(csv) => {
                let what = format!("the table stored in {}", s.path().display());
                let f = vtrack_io::frame::Frame::from_csv(&csv, &what).map_err(Error::invalid)?;
                Some(SweepTable::from_frame(&f, &what).map_err(Error::invalid)?)
            }
            None => None,
        },
        (None, None) => None,
    };
    Ok(LoadedMethod { kam, table })
}

impl Default for IngestOptions {
    fn default() -> Self {
        IngestOptions {
            files: Vec::new(),
            db: PathBuf::from("fleet.sqlite"),
            events: None,
            columns: String::new(),
            strict: false,
            radius_m: 0.46,
            load_kn: 100.0,
            axles: 4,
            estimate: true,
            fleet: FleetOptions::default(),
            method: MethodFiles::default(),
        }
    }
}

/// One file's ingest.
#[derive(Clone, Debug)]
pub struct FileIngest {
    pub file: PathBuf,
    pub unit: &'static str,
    pub ingested: Ingested,
    /// Bad rows: (line or row, reason), the first 1000.
    pub bad: Vec<(u64, String)>,
    pub bad_count: u64,
}

/// What an ingest did.
pub struct IngestReport {
    pub db: PathBuf,
    pub files: Vec<FileIngest>,
    pub events: u64,
    pub estimate: Option<EstimateReport>,
    pub seconds: f64,
}

impl fmt::Display for IngestReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "vtrack wayside ingest into {} ({:.1} s)",
            self.db.display(),
            self.seconds
        )?;
        for fi in &self.files {
            let i = &fi.ingested;
            writeln!(
                f,
                "  {}: {} rows, {} passages added, {} already in the store, {} bad rows",
                fi.file.display(),
                i.rows + fi.bad_count,
                i.added,
                i.repeated,
                fi.bad_count
            )?;
            for (l, m) in fi.bad.iter().take(10) {
                writeln!(f, "    {} {l}: {m}", fi.unit)?;
            }
            if fi.bad_count > 10 {
                writeln!(f, "    … {} more bad rows", fi.bad_count - 10)?;
            }
        }
        if self.events > 0 {
            writeln!(f, "  {} workshop events added", self.events)?;
        }
        if let Some(e) = &self.estimate {
            write!(f, "{e}")?;
        }
        Ok(())
    }
}

/// The workshop events of a CSV file `wheel,time,event`, each with its line.
pub fn read_events(path: &Path) -> Result<Vec<(Event, u64)>> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::read(path, e))?;
    let delimiter = vtrack_io::points::detect_delimiter(&text);
    let mut r = csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_reader(text.as_bytes());
    let head: Vec<String> = r
        .headers()
        .map_err(|e| Error::invalid(format!("{}: {e}", path.display())))?
        .iter()
        .map(str::to_string)
        .collect();
    let col = |n: &str| {
        head.iter().position(|h| h == n).ok_or_else(|| {
            Error::invalid(format!(
                "{}: no column '{n}' (an events file has wheel,time,event)",
                path.display()
            ))
        })
    };
    let (cw, ct, ce) = (col("wheel")?, col("time")?, col("event")?);
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| {
            let line = e.position().map_or(0, |p| p.line());
            Error::invalid(format!("{}, line {line}: {e}", path.display()))
        })?;
        let line = rec.position().map_or(0, |p| p.line());
        let bad = |m: String| Error::invalid(format!("{}, line {line}: {m}", path.display()));
        let wheel = rec.get(cw).unwrap_or("").to_string();
        if wheel.is_empty() {
            return Err(bad("wheel is empty".into()));
        }
        let t = time::parse(rec.get(ct).unwrap_or("")).map_err(bad)?;
        let kind = EventKind::parse(rec.get(ce).unwrap_or("")).map_err(bad)?;
        out.push((
            Event {
                wheel,
                time: t,
                kind,
            },
            line,
        ));
    }
    Ok(out)
}

/// Reads every records file, then adds them (and the events) to the store in one
/// transaction: a failure or a kill leaves the store as it was; then, unless told not to,
/// estimates the fleet.
pub fn ingest(o: &IngestOptions, progress: OnProgress<'_>) -> Result<IngestReport> {
    let t0 = std::time::Instant::now();
    let mapping = Mapping::parse(&o.columns).map_err(Error::invalid)?;
    if !(o.radius_m.is_finite() && (0.2..=1.0).contains(&o.radius_m)) {
        return Err(Error::option("radius_m", o.radius_m, "0.2–1.0 m"));
    }
    if !(o.load_kn.is_finite() && o.load_kn > 0.0 && o.load_kn <= 1000.0) {
        return Err(Error::option("load_kn", o.load_kn, "(0, 1000] kN"));
    }
    if !(1..=24).contains(&o.axles) {
        return Err(Error::option("axles", o.axles as usize, "1–24"));
    }
    if o.files.is_empty() && o.events.is_none() {
        return Err(Error::usage("give records files to ingest (or --events)"));
    }
    o.fleet.check().map_err(Error::invalid)?;
    let id = Identity { axles: o.axles };
    let events = match &o.events {
        Some(p) => read_events(p)?,
        None => Vec::new(),
    };
    // Every file read before the store is touched.
    let mut batches = Vec::new();
    let mut files = Vec::new();
    for path in &o.files {
        std::fs::File::open(path).map_err(|e| Error::read(path, e))?;
        let mut rows: Vec<(Passage, u64)> = Vec::new();
        let mut bad: Vec<(u64, String)> = Vec::new();
        let mut bad_extra = 0u64;
        let mut to_passage = |rec: &Record| match passage(rec, &id, o.load_kn * 1e3, o.radius_m) {
            Ok(p) => rows.push((p, rec.line)),
            Err(m) => {
                if bad.len() < 1000 {
                    bad.push((rec.line, m));
                } else {
                    bad_extra += 1;
                }
            }
        };
        let report = read_rows(Input::File(path), &mapping, o.strict, progress, |row| {
            if let Row::Good(rec) = row {
                to_passage(rec);
            }
        })?;
        if o.strict {
            if let Some((l, m)) = bad.first() {
                return Err(Error::invalid(format!(
                    "{}, {} {l}: {m} (--strict refuses the file)",
                    path.display(),
                    report.unit
                )));
            }
        }
        let mut all_bad = report.bad.clone();
        all_bad.extend(bad.iter().cloned());
        all_bad.sort_by_key(|b| b.0);
        all_bad.truncate(1000);
        let bad_count = report.bad_count + bad.len() as u64 + bad_extra;
        files.push(FileIngest {
            file: path.clone(),
            unit: report.unit,
            ingested: Ingested::default(),
            bad: all_bad,
            bad_count,
        });
        batches.push((path.display().to_string(), rows, bad_count));
    }
    let mut store = Store::open(&o.db).map_err(store_err)?;
    let done = store.ingest(batches, &events).map_err(store_err)?;
    for (fi, d) in files.iter_mut().zip(&done.files) {
        fi.ingested = *d;
    }
    let estimate = if o.estimate {
        Some(estimate_store(&mut store, &o.fleet, &o.method)?)
    } else {
        None
    };
    Ok(IngestReport {
        db: o.db.clone(),
        files,
        events: done.events_added,
        estimate,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// What the fleet's estimate found.
pub struct EstimateReport {
    pub wheels: usize,
    pub passages: usize,
    /// Passages of the current histories left out: at a drifting detector after its drift
    /// started, and outside the method's speed domain.
    pub unused_drifting: usize,
    pub unused_speed: usize,
    pub flagged: usize,
    pub prior_flat: f64,
    pub stations: Vec<vtrack_wayside::fleet::StationFactor>,
    pub alarms: Vec<DriftAlarm>,
    pub seconds: f64,
}

impl fmt::Display for EstimateReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "  fleet estimated in {:.1} s: {} wheels from {} passages; P(flat) a priori {:.3}; {} wheels with P(length > 63.5 mm) > 0.5",
            self.seconds, self.wheels, self.passages, self.prior_flat, self.flagged
        )?;
        if self.unused_drifting + self.unused_speed > 0 {
            writeln!(
                f,
                "  not used: {} passages at a drifting detector after its drift started, {} outside the method's speed range",
                self.unused_drifting, self.unused_speed
            )?;
        }
        for s in &self.stations {
            writeln!(
                f,
                "  station {:<12} factor {:.3} (90 % {:.3}–{:.3}, {} tying passages), round offset {:+.4}",
                s.station, s.factor, s.lo, s.hi, s.tied_passages, s.round_offset
            )?;
        }
        for a in &self.alarms {
            writeln!(
                f,
                "  DETECTOR DRIFT at {} ({}): from {}, flagged {} (readings {:+.1} % of the static load)",
                a.station,
                a.direction,
                time::date(a.start),
                time::date(a.flagged),
                100.0 * a.shift
            )?;
        }
        Ok(())
    }
}

/// The strongest alarm of each rule set among a wheel's passages ("" where none).
fn strongest(rules: &[(String, Vec<Rule>)], ps: &[&Passage]) -> String {
    let mut out = Vec::new();
    for (_, set) in rules {
        let best = set
            .iter()
            .filter(|r| {
                ps.iter().any(|p| {
                    let rec = Record {
                        speed: p.speed,
                        peak: p.peak,
                        static_force: Some(p.static_force),
                        ..Record::default()
                    };
                    r.triggers(&rec) == Some(true)
                })
            })
            .max_by(|a, b| a.threshold.total_cmp(&b.threshold));
        if let Some(r) = best {
            out.push(r.name.clone());
        }
    }
    out.join("; ")
}

/// Estimates every wheel of the store from its passages and events, the station factors and
/// the drift watch, and stores them (one transaction).
pub fn estimate_store(
    store: &mut Store,
    o: &FleetOptions,
    m: &MethodFiles,
) -> Result<EstimateReport> {
    let t0 = std::time::Instant::now();
    let loaded = load_method(m, Some(store))?;
    let passages = store.passages().map_err(store_err)?;
    let events = store.events(None).map_err(store_err)?;
    let hs = histories(&passages, &events, o.window_days);
    let Assessment {
        fleet,
        days,
        alarms,
    } = assess(&passages, &hs, loaded.method(), o, &DriftOptions::default())
        .map_err(Error::invalid)?;
    let rule_sets: Vec<(String, Vec<Rule>)> = RULE_SETS
        .iter()
        .map(|n| (n.to_string(), rules::builtin(n).unwrap_or_default()))
        .collect();
    let alarms_of: BTreeMap<String, String> = hs
        .iter()
        .map(|h| {
            let ps: Vec<&Passage> = h.passages.iter().map(|&i| &passages[i]).collect();
            (h.wheel.clone(), strongest(&rule_sets, &ps))
        })
        .collect();
    let options_json = serde_json::json!({
        "window_days": o.window_days,
        "coverage": o.coverage,
        "noise": o.noise,
        "method_error": fleet.fitted.method_error,
        "error_band_kmh": o.error_band_kmh,
        "lengths_m": [o.lengths.0, o.lengths.1],
        "grid": o.grid,
        "limit_m": o.limit,
        "table": fleet.fitted.table_source,
        "table_error": fleet.fitted.table_error,
    })
    .to_string();
    let table_csv = loaded.table.as_ref().map(SweepTable::to_csv);
    store
        .save_estimates(&vtrack_wayside::store::Estimates {
            wheels: &fleet.wheels,
            alarms_of: &alarms_of,
            stations: &fleet.stations,
            days: &days,
            alarms: &alarms,
            round: &fleet.fitted.round,
            prior_flat: fleet.fitted.prior_flat,
            options_json: &options_json,
            table_csv: table_csv.as_deref(),
            growth_prior: &fleet.fitted.growth_prior,
        })
        .map_err(store_err)?;
    Ok(EstimateReport {
        wheels: fleet.wheels.len(),
        passages: passages.len(),
        unused_drifting: fleet.unused_drifting,
        unused_speed: fleet.unused - fleet.unused_drifting,
        flagged: fleet.wheels.iter().filter(|w| w.p_cfr > 0.5).count(),
        prior_flat: fleet.fitted.prior_flat,
        stations: fleet.stations,
        alarms,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

/// How the ranked wheels are chosen and ordered.
#[derive(Clone, Debug, PartialEq)]
pub struct WheelsQuery {
    /// p_cfr (P(length > 63.5 mm)), p_limit, p_flat, median or last_seen; descending.
    pub order: String,
    /// Wheels seen at this station / of this vehicle / with an alarm of this rule set.
    pub station: Option<String>,
    pub vehicle: Option<String>,
    pub rule: Option<String>,
    /// At least this P(flat).
    pub min_p_flat: f64,
    pub limit: usize,
    pub offset: usize,
}

impl Default for WheelsQuery {
    fn default() -> Self {
        WheelsQuery {
            order: "p_cfr".into(),
            station: None,
            vehicle: None,
            rule: None,
            min_p_flat: 0.0,
            limit: 100,
            offset: 0,
        }
    }
}

/// The columns of the ranked wheels table, in order (`vtrack wayside wheels`).
pub const WHEEL_COLUMNS: [&str; 16] = [
    "rank",
    "wheel",
    "vehicle",
    "p_flat",
    "flat_length_mm",
    "flat_length_lo_mm",
    "flat_length_hi_mm",
    "p_cfr_215_103f",
    "p_limit",
    "p_growing",
    "flat_depth_mm",
    "passages",
    "stations",
    "first_seen",
    "last_seen",
    "alarms",
];

/// One row of the ranked wheels.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct WheelRow {
    pub rank: usize,
    pub wheel: String,
    pub vehicle: String,
    pub p_flat: f64,
    pub median_mm: Option<f64>,
    pub lo_mm: Option<f64>,
    pub hi_mm: Option<f64>,
    pub p_cfr: f64,
    pub p_limit: f64,
    pub p_growing: f64,
    pub depth_mm: Option<f64>,
    pub passages: i64,
    pub stations: i64,
    pub first_seen: String,
    pub last_seen: String,
    pub alarms: String,
}

impl WheelRow {
    /// The cells of [`WHEEL_COLUMNS`].
    pub fn cells(&self) -> [String; 16] {
        let o = |v: Option<f64>, d: usize| v.map_or(String::new(), |x| format!("{x:.d$}"));
        [
            self.rank.to_string(),
            self.wheel.clone(),
            self.vehicle.clone(),
            format!("{:.4}", self.p_flat),
            o(self.median_mm, 1),
            o(self.lo_mm, 1),
            o(self.hi_mm, 1),
            format!("{:.4}", self.p_cfr),
            format!("{:.4}", self.p_limit),
            format!("{:.4}", self.p_growing),
            o(self.depth_mm, 3),
            self.passages.to_string(),
            self.stations.to_string(),
            self.first_seen.clone(),
            self.last_seen.clone(),
            self.alarms.clone(),
        ]
    }
}

/// The ranked wheels of a store (from its last estimate) and how many match in all.
pub fn wheels(store: &Store, q: &WheelsQuery) -> Result<(Vec<WheelRow>, usize)> {
    let order = RankOrder::parse(&q.order).ok_or_else(|| {
        Error::option(
            "order",
            q.order.as_str(),
            "p_cfr, p_limit, p_flat, median or last_seen",
        )
    })?;
    if !(1..=100_000).contains(&q.limit) {
        return Err(Error::option("limit", q.limit, "1–100000 wheels"));
    }
    if !(q.min_p_flat.is_finite() && (0.0..=1.0).contains(&q.min_p_flat)) {
        return Err(Error::option("min_p_flat", q.min_p_flat, "[0, 1]"));
    }
    let alarm = match q.rule.as_deref() {
        None => None,
        Some("fra") => Some("FRA"),
        Some("trafikverket") => Some("Trafikverket"),
        Some("ratio3") => Some("peak/"),
        Some(r) => return Err(Error::option("rule", r, "fra, trafikverket or ratio3")),
    };
    let rq = RankQuery {
        order,
        min_p_flat: q.min_p_flat,
        vehicle: q.vehicle.as_deref(),
        station: q.station.as_deref(),
        alarm,
        limit: q.limit,
        offset: q.offset,
    };
    let (rows, total) = store.ranked(&rq).map_err(store_err)?;
    let mm = |v: Option<f64>| v.map(|x| x * 1e3);
    let out = rows
        .into_iter()
        .enumerate()
        .map(|(k, r)| WheelRow {
            rank: q.offset + k + 1,
            wheel: r.wheel,
            vehicle: r.vehicle,
            p_flat: r.p_flat,
            median_mm: mm(r.median),
            lo_mm: mm(r.lo),
            hi_mm: mm(r.hi),
            p_cfr: r.p_cfr,
            p_limit: r.p_limit,
            p_growing: r.p_growing,
            depth_mm: mm(r.depth),
            passages: r.passages,
            stations: r.stations,
            first_seen: time::format(r.first_seen),
            last_seen: time::format(r.last_seen),
            alarms: r.alarms,
        })
        .collect();
    Ok((out, total))
}

/// The ranked wheels written as `wheels.csv` (and `wheels.parquet`) into `out`.
pub fn write_wheels(rows: &[WheelRow], out: &Path, parquet: bool) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(out).map_err(|e| Error::create(out, e))?;
    let text = wheels_csv(rows);
    vtrack_io::run_dir::write_atomic(out, "wheels.csv", text.as_bytes())?;
    let mut files = vec![out.join("wheels.csv")];
    if parquet {
        let frame =
            vtrack_io::frame::Frame::from_csv(&text, "wheels.csv").map_err(Error::invalid)?;
        let bytes = frame.to_parquet(&[]).map_err(Error::invalid)?;
        vtrack_io::run_dir::write_atomic(out, "wheels.parquet", &bytes)?;
        files.push(out.join("wheels.parquet"));
    }
    Ok(files)
}

/// The columns of a wheel's `estimate.csv`: its estimate after each passage.
pub const ESTIMATE_COLUMNS: [&str; 10] = [
    "time",
    "passages",
    "p_flat",
    "flat_length_mm",
    "flat_length_lo_mm",
    "flat_length_hi_mm",
    "p_cfr_215_103f",
    "p_limit",
    "p_growing",
    "flat_depth_mm",
];

/// A wheel's files: `passages.csv` (its passages), `estimate.csv` (its estimate after each
/// passage, [`ESTIMATE_COLUMNS`]) and `estimate.svg`/`.png` (the length and its 90 % interval
/// over time, with the 63.5 mm limit).
pub fn write_wheel(d: &WheelDetail, out: &Path) -> Result<Vec<PathBuf>> {
    use vtrack_io::run_dir::write_atomic;
    std::fs::create_dir_all(out).map_err(|e| Error::create(out, e))?;
    let (passages, estimate) = wheel_csvs(d);
    write_atomic(out, "passages.csv", passages.as_bytes())?;
    write_atomic(out, "estimate.csv", estimate.as_bytes())?;
    crate::report::write_figure(out, "estimate", &estimate_figure(d))?;
    Ok([
        "passages.csv",
        "estimate.csv",
        "estimate.svg",
        "estimate.png",
    ]
    .iter()
    .map(|f| out.join(f))
    .collect())
}

/// A wheel's estimate after each passage: the median and the 90 % interval of its flat
/// length against days, with the 63.5 mm limit.
pub fn estimate_figure(d: &WheelDetail) -> crate::report::plot::Figure {
    let t0 = d.over_time.first().map_or(0.0, |w| w.last_seen);
    let days: Vec<f64> = d
        .over_time
        .iter()
        .map(|w| (w.last_seen - t0) / time::DAY)
        .collect();
    let pick = |f: &dyn Fn(&WheelEstimate) -> f64| {
        d.over_time.iter().map(|w| f(w) * 1e3).collect::<Vec<_>>()
    };
    let mut fig = crate::report::plot::Figure::new(
        &format!("wheel {}: flat length after each passage", d.wheel),
        "days since its first passage used",
        "flat length given a flat, mm",
    )
    .line("median", days.clone(), pick(&|w| w.median))
    .line("90 % interval, low", days.clone(), pick(&|w| w.lo))
    .line("90 % interval, high", days.clone(), pick(&|w| w.hi));
    if let (Some(a), Some(b)) = (days.first(), days.last()) {
        fig = fig.line(
            "49 CFR 215.103(f): 63.5 mm",
            vec![*a, b.max(a + 1.0)],
            vec![63.5, 63.5],
        );
    }
    fig
}

/// A wheel's passages: the dynamic force (peak less static) against the day, one series of
/// points per station (`against = "speed"`: against the speed instead).
pub fn passages_figure(d: &WheelDetail, against_speed: bool) -> crate::report::plot::Figure {
    let t0 = d.passages.first().map_or(0.0, |p| p.time);
    let (title, x_label) = if against_speed {
        ("dynamic force of each passage against speed", "speed, km/h")
    } else {
        (
            "dynamic force of each passage",
            "days since its first passage",
        )
    };
    let mut fig = crate::report::plot::Figure::new(
        &format!("wheel {}: {title}", d.wheel),
        x_label,
        "peak less static force, kN",
    );
    let mut stations: Vec<&str> = d.passages.iter().map(|p| p.station.as_str()).collect();
    stations.sort_unstable();
    stations.dedup();
    for st in stations {
        let (x, y): (Vec<f64>, Vec<f64>) = d
            .passages
            .iter()
            .filter(|p| p.station == st)
            .map(|p| {
                let x = if against_speed {
                    p.speed * 3.6
                } else {
                    (p.time - t0) / time::DAY
                };
                (x, (p.peak - p.static_force) * 1e-3)
            })
            .unzip();
        fig = fig.scatter(st, x, y);
    }
    fig
}

/// The ranked wheels as `wheels.csv` text ([`WHEEL_COLUMNS`]).
pub fn wheels_csv(rows: &[WheelRow]) -> String {
    vtrack_io::csv_out::to_csv(&WHEEL_COLUMNS, rows.iter().map(|r| r.cells()))
}

/// A wheel's `passages.csv` and `estimate.csv` text.
pub fn wheel_csvs(d: &WheelDetail) -> (String, String) {
    use vtrack_io::csv_out::to_csv;
    let passages = to_csv(
        &[
            "time",
            "station",
            "speed_kmh",
            "peak_kn",
            "static_kn",
            "wheel_radius_m",
            "use",
        ],
        d.passages.iter().zip(&d.use_of).map(|(p, u)| {
            [
                time::format(p.time),
                p.station.clone(),
                format!("{:.2}", p.speed * 3.6),
                format!("{:.3}", p.peak * 1e-3),
                format!("{:.3}", p.static_force * 1e-3),
                format!("{:.4}", p.radius),
                u.clone(),
            ]
        }),
    );
    let mm = |v: f64| {
        if v.is_finite() {
            format!("{:.2}", v * 1e3)
        } else {
            String::new()
        }
    };
    let estimate = to_csv(
        &ESTIMATE_COLUMNS,
        d.over_time.iter().map(|w| {
            [
                time::format(w.last_seen),
                w.passages.to_string(),
                format!("{:.4}", w.p_flat),
                mm(w.median),
                mm(w.lo),
                mm(w.hi),
                format!("{:.4}", w.p_cfr),
                format!("{:.4}", w.p_limit),
                format!("{:.4}", w.p_growing),
                if w.depth.is_finite() {
                    format!("{:.4}", w.depth * 1e3)
                } else {
                    String::new()
                },
            ]
        }),
    );
    (passages, estimate)
}

/// One wheel: its passages, events, estimate now and after each passage.
#[derive(Clone, Debug)]
pub struct WheelDetail {
    pub wheel: String,
    pub passages: Vec<Passage>,
    /// For each passage: `used`, or why the estimate leaves it out.
    pub use_of: Vec<String>,
    pub events: Vec<Event>,
    /// The estimate after each passage of its current history.
    pub over_time: Vec<WheelEstimate>,
    /// The station factors that were applied.
    pub factors: BTreeMap<String, f64>,
    pub alarms: String,
}

impl WheelDetail {
    /// The current estimate (after its last passage).
    pub fn current(&self) -> Option<&WheelEstimate> {
        self.over_time.last()
    }
}

/// The fleet model as the store's last estimate fitted it: its round level (or one fitted on
/// `passages` if the store has none yet), station factors, prior and drift exclusions.
pub fn fitted_from_store(
    store: &Store,
    o: &FleetOptions,
    method: Method<'_>,
    passages: &[Passage],
) -> Result<Fitted> {
    let round = store
        .round_level()
        .map_err(store_err)?
        .unwrap_or_else(|| RoundLevel::fit(passages));
    let mut fit = Fitted::new(method, o, round).map_err(Error::invalid)?;
    fit.set_factors(&store.station_factors().map_err(store_err)?);
    if let Some(p) = store.prior_flat().map_err(store_err)? {
        fit.prior_flat = p;
    }
    if let Some(g) = store.growth_prior().map_err(store_err)? {
        if g.len() == fit.growth_prior.len() && g.iter().all(|x| x.is_finite() && *x > 0.0) {
            fit.growth_prior.copy_from_slice(&g);
        }
    }
    fit.excluded = store
        .drift_alarms()
        .map_err(store_err)?
        .into_iter()
        .map(|a| Exclusion {
            station: a.station,
            from: a.start,
        })
        .collect();
    Ok(fit)
}

/// A wheel of the store, estimated with the store's fitted round level and station factors.
pub fn wheel(store: &Store, id: &str, o: &FleetOptions, m: &MethodFiles) -> Result<WheelDetail> {
    let loaded = load_method(m, Some(store))?;
    wheel_with(store, id, o, &loaded)
}

/// [`wheel`] with the method already loaded (a server keeps it between requests).
pub fn wheel_with(
    store: &Store,
    id: &str,
    o: &FleetOptions,
    loaded: &LoadedMethod,
) -> Result<WheelDetail> {
    let passages = store.wheel_passages(id).map_err(store_err)?;
    if passages.is_empty() {
        return Err(Error::invalid(format!(
            "wheel '{id}': no passage in {}",
            store.path().display()
        )));
    }
    let events = store.events(Some(id)).map_err(store_err)?;
    let fit = fitted_from_store(store, o, loaded.method(), &passages)?;
    let stored = store.station_factors().map_err(store_err)?;
    let hs = histories(&passages, &events, o.window_days);
    let ps: Vec<&Passage> = hs
        .first()
        .map(|h| {
            h.passages
                .iter()
                .map(|&i| &passages[i])
                .filter(|p| fit.usable(p))
                .collect()
        })
        .unwrap_or_default();
    let over_time = fit.over_time(id, &ps);
    let alarms = store.wheel_alarms(id).map_err(store_err)?;
    let current: std::collections::HashSet<usize> = hs
        .first()
        .map(|h| h.passages.iter().copied().collect())
        .unwrap_or_default();
    let last_event = events
        .iter()
        .map(|e| e.time)
        .fold(f64::NEG_INFINITY, f64::max);
    let use_of = passages
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if current.contains(&i) {
                fit.unused_because(p).unwrap_or_else(|| "used".into())
            } else if p.time <= last_event {
                "before the last workshop event".into()
            } else {
                format!("older than the window of {} days", o.window_days)
            }
        })
        .collect();
    Ok(WheelDetail {
        wheel: id.to_string(),
        factors: stored,
        use_of,
        passages,
        events,
        over_time,
        alarms,
    })
}

impl fmt::Display for WheelDetail {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "wheel {}: {} passages", self.wheel, self.passages.len())?;
        if let Some(w) = self.current() {
            let mut s = String::new();
            let _ = write!(
                s,
                "  P(flat) {:.3}; given a flat: {:.1} mm (90 % {:.1}–{:.1} mm), depth {:.3} mm; P(length > 63.5 mm) {:.3}; {} passages at {} stations, {} – {}",
                w.p_flat,
                w.median * 1e3,
                w.lo * 1e3,
                w.hi * 1e3,
                w.depth * 1e3,
                w.p_cfr,
                w.passages,
                w.stations,
                time::date(w.first_seen),
                time::date(w.last_seen)
            );
            writeln!(f, "{s}")?;
        }
        if !self.alarms.is_empty() {
            writeln!(f, "  alarms: {}", self.alarms)?;
        }
        for e in &self.events {
            writeln!(f, "  {} on {}", e.kind.name(), time::format(e.time))?;
        }
        for (p, u) in self.passages.iter().zip(&self.use_of) {
            let note = if u == "used" {
                String::new()
            } else {
                format!("  not used: {u}")
            };
            writeln!(
                f,
                "  {}  {:<10} {:>6.1} km/h  peak {:>7.1} kN  static {:>6.1} kN{note}",
                time::format(p.time),
                p.station,
                p.speed * 3.6,
                p.peak * 1e-3,
                p.static_force * 1e-3
            )?;
        }
        Ok(())
    }
}

/// The stations of a store: factors, the daily drift watch and its alarms.
pub struct Stations {
    pub factors: Vec<vtrack_wayside::fleet::StationFactor>,
    pub days: Vec<StationDay>,
    pub alarms: Vec<DriftAlarm>,
}

impl fmt::Display for Stations {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for s in &self.factors {
            let alarm =
                self.alarms
                    .iter()
                    .find(|a| a.station == s.station)
                    .map_or(String::new(), |a| {
                        format!(
                            "  DRIFT {} from {} (flagged {})",
                            a.direction,
                            time::date(a.start),
                            time::date(a.flagged)
                        )
                    });
            writeln!(
                f,
                "{:<12} factor {:.3} (90 % {:.3}–{:.3}), {} tying passages, round offset {:+.4}{alarm}",
                s.station, s.factor, s.lo, s.hi, s.tied_passages, s.round_offset
            )?;
        }
        Ok(())
    }
}

/// The stations' `stations.csv` and `station_days.csv` text.
pub fn stations_csvs(st: &Stations) -> (String, String) {
    use vtrack_io::csv_out::to_csv;
    let rows = to_csv(
        &[
            "station",
            "factor",
            "factor_lo",
            "factor_hi",
            "tying_passages",
            "round_offset",
            "drift",
            "drift_start",
            "drift_flagged",
        ],
        st.factors.iter().map(|s| {
            let a = st.alarms.iter().find(|a| a.station == s.station);
            [
                s.station.clone(),
                format!("{:.5}", s.factor),
                format!("{:.5}", s.lo),
                format!("{:.5}", s.hi),
                s.tied_passages.to_string(),
                format!("{:.5}", s.round_offset),
                a.map_or(String::new(), |a| a.direction.to_string()),
                a.map_or(String::new(), |a| time::date(a.start)),
                a.map_or(String::new(), |a| time::date(a.flagged)),
            ]
        }),
    );
    let days = to_csv(
        &[
            "station",
            "day",
            "shift",
            "se",
            "train_passages",
            "cusum_up",
            "cusum_down",
        ],
        st.days.iter().map(|d| {
            [
                d.station.clone(),
                time::date(d.day),
                format!("{:.5}", d.shift),
                format!("{:.5}", d.se),
                d.passages.to_string(),
                format!("{:.3}", d.up),
                format!("{:.3}", d.down),
            ]
        }),
    );
    (rows, days)
}

/// The stations' files: `stations.csv` (factors, intervals, drift), `station_days.csv` (the
/// daily watch) and `station_days.svg`/`.png` (each station's daily shift against the others).
pub fn write_stations(st: &Stations, out: &Path) -> Result<Vec<PathBuf>> {
    use vtrack_io::run_dir::write_atomic;
    std::fs::create_dir_all(out).map_err(|e| Error::create(out, e))?;
    let (rows, days) = stations_csvs(st);
    write_atomic(out, "stations.csv", rows.as_bytes())?;
    write_atomic(out, "station_days.csv", days.as_bytes())?;
    crate::report::write_figure(out, "station_days", &cusum_figure(st))?;
    Ok([
        "stations.csv",
        "station_days.csv",
        "station_days.svg",
        "station_days.png",
    ]
    .iter()
    .map(|f| out.join(f))
    .collect())
}

/// The drift watch: each station's CUSUM (up less down) against the day.
pub fn cusum_figure(st: &Stations) -> crate::report::plot::Figure {
    let t0 = st.days.iter().map(|d| d.day).fold(f64::INFINITY, f64::min);
    let mut fig = crate::report::plot::Figure::new(
        "detector drift watch: each station's CUSUM (alarm at 8, confirmed over wheels)",
        "days since the first day watched",
        "CUSUM up − down, standard errors",
    );
    for s in &st.factors {
        let (x, y): (Vec<f64>, Vec<f64>) = st
            .days
            .iter()
            .filter(|d| d.station == s.station)
            .map(|d| ((d.day - t0) / time::DAY, d.up - d.down))
            .unzip();
        if !x.is_empty() {
            fig = fig.line(&s.station, x, y);
        }
    }
    fig
}

/// One station's factor over time: its fitted factor times each day's shift against the
/// other stations, with the band of two standard errors, and the factor's 90 % interval.
pub fn factor_figure(st: &Stations, station: &str) -> crate::report::plot::Figure {
    let t0 = st.days.iter().map(|d| d.day).fold(f64::INFINITY, f64::min);
    let a = st
        .factors
        .iter()
        .find(|f| f.station == station)
        .map_or(1.0, |f| f.factor);
    let days: Vec<&StationDay> = st.days.iter().filter(|d| d.station == station).collect();
    let x: Vec<f64> = days.iter().map(|d| (d.day - t0) / time::DAY).collect();
    let at = |k: f64| {
        days.iter()
            .map(|d| a * (d.shift + k * d.se).exp())
            .collect()
    };
    let mut fig = crate::report::plot::Figure::new(
        &format!("station {station}: factor over time (each day against the others)"),
        "days since the first day watched",
        "station factor",
    )
    .scatter("day", x.clone(), at(0.0))
    .line("+2 standard errors", x.clone(), at(2.0))
    .line("−2 standard errors", x.clone(), at(-2.0));
    if let (Some(f), Some(x0), Some(x1)) = (
        st.factors.iter().find(|f| f.station == station),
        x.first(),
        x.last(),
    ) {
        fig = fig
            .line("fitted factor, 90 % low", vec![*x0, *x1], vec![f.lo, f.lo])
            .line("fitted factor, 90 % high", vec![*x0, *x1], vec![f.hi, f.hi]);
    }
    fig
}

/// The stations of a store.
pub fn stations(store: &Store) -> Result<Stations> {
    Ok(Stations {
        factors: store.station_rows().map_err(store_err)?,
        days: store.station_days().map_err(store_err)?,
        alarms: store.drift_alarms().map_err(store_err)?,
    })
}
