//! `vtrack wayside synth --fleet`: a synthetic fleet whose truth comes from the full model
//! (`vtrack_wayside::fleet::synth`). Each station's track is drawn (pad and ballast stiffness
//! within ±20 % of the reference), its full-model table (speed × flat length × static load ×
//! bay fraction, impact mode, in lockstep on the sweep engine, resumable) is run into
//! `tables/STATION/`, and the records, the events and the truth are written beside them.

use crate::error::{Error, Result};
use crate::progress::OnProgress;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use vtrack_io::frame::Frame;
use vtrack_sweep::plan::SplitMix;
use vtrack_wayside::fleet::synth::{generate, FleetSpec, StationTable, SynthFleet};

/// The station tables' grid: speeds km/h, flat lengths mm, static loads kN, bay fractions.
pub const TABLE_SPEEDS: [f64; 7] = [30.0, 45.0, 60.0, 75.0, 90.0, 105.0, 120.0];
pub const TABLE_LENGTHS: [f64; 6] = [20.0, 35.0, 50.0, 70.0, 90.0, 120.0];
pub const TABLE_LOADS: [f64; 2] = [60.0, 110.0];
pub const TABLE_FRACTIONS: [f64; 3] = [0.0, 0.25, 0.5];

/// The estimate's own table (the method's, on the reference track, at mid-span): on another
/// grid than the stations' tables, so that it does not share their interpolation nodes.
pub const METHOD_SPEEDS: [f64; 10] = [
    30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0, 100.0, 110.0, 120.0,
];
pub const METHOD_LENGTHS: [f64; 8] = [16.0, 22.0, 30.0, 40.0, 55.0, 75.0, 100.0, 125.0];
pub const METHOD_LOADS: [f64; 3] = [60.0, 85.0, 110.0];

/// What to synthesise.
#[derive(Clone, Debug)]
pub struct SynthFleetOptions {
    pub spec: FleetSpec,
    pub stations: usize,
    /// Pad and ballast stiffness of each station within this share of the reference.
    pub track_spread: f64,
    /// The seed of the stations' tracks (the fleet's draw has the spec's own).
    pub track_seed: u64,
    pub jobs: usize,
    pub out: PathBuf,
    pub stop: Arc<AtomicBool>,
    /// How the fleet is then estimated.
    pub fleet: vtrack_wayside::fleet::FleetOptions,
    /// Run the estimate's own full-model table (the reference track at mid-span) and estimate
    /// with it; the estimate with KAM alone is reported beside.
    pub method_table: bool,
    /// With the estimate's own table, estimate with KAM alone as well (into `fleet-kam.sqlite`)
    /// and report it beside.
    pub compare_kam: bool,
    /// Take the tables from this folder (`S1.csv` … and `method.csv`, the `cases.csv` of
    /// earlier runs) instead of running them.
    pub tables: Option<PathBuf>,
}

impl Default for SynthFleetOptions {
    fn default() -> Self {
        SynthFleetOptions {
            spec: FleetSpec::default(),
            stations: 5,
            track_spread: 0.2,
            track_seed: 1,
            jobs: std::thread::available_parallelism().map_or(1, |n| n.get()),
            out: PathBuf::from("vtrack-fleet"),
            stop: Arc::new(AtomicBool::new(false)),
            fleet: vtrack_wayside::fleet::FleetOptions::default(),
            method_table: true,
            tables: None,
            compare_kam: true,
        }
    }
}

/// The drifting detector of `--drift`: `STATION:DAY:PER_DAY` (station 1 the first) or `none`.
pub fn parse_drift(text: &str, stations: usize) -> Result<Option<(usize, f64, f64)>> {
    if text.trim().eq_ignore_ascii_case("none") {
        return Ok(None);
    }
    let bad = || {
        Error::option(
            "drift",
            text,
            "STATION:DAY:PER_DAY (e.g. 3:45:0.003) or none",
        )
    };
    let parts: Vec<&str> = text.split(':').map(str::trim).collect();
    let [s, d, r] = parts[..] else {
        return Err(bad());
    };
    let (Ok(s), Ok(d), Ok(r)) = (s.parse::<usize>(), d.parse::<f64>(), r.parse::<f64>()) else {
        return Err(bad());
    };
    if s == 0 || s > stations {
        return Err(Error::option("drift station", s, format!("1–{stations}")));
    }
    if !(d.is_finite() && d >= 0.0 && r.is_finite() && r.abs() < 0.1) {
        return Err(bad());
    }
    Ok(Some((s - 1, d, r)))
}

/// A station's track: (name, pad stiffness factor, ballast stiffness factor).
pub fn station_tracks(n: usize, spread: f64, seed: u64) -> Vec<(String, f64, f64)> {
    let mut rng = SplitMix(seed ^ 0x0057_4159_5349_4445);
    (0..n)
        .map(|k| {
            let mut f = || 1.0 + spread * (2.0 * rng.unit() - 1.0);
            (format!("S{}", k + 1), f(), f())
        })
        .collect()
}

/// The sweep definition of a station's table.
pub fn table_definition(pad: f64, ballast: f64) -> String {
    let reference = vtrack_core::presets::zygiene2015();
    definition(
        &format!("a fleet station's track: pad × {pad:.4}, ballast × {ballast:.4}"),
        &[
            format!(
                "track.pad_stiffness={}",
                reference.track.pad_stiffness * pad
            ),
            format!(
                "track.ballast_stiffness={}",
                reference.track.ballast_stiffness * ballast
            ),
        ],
        &TABLE_SPEEDS,
        &TABLE_LENGTHS,
        &TABLE_LOADS,
        &TABLE_FRACTIONS,
    )
}

/// The sweep definition of the estimate's own table (reference track, mid-span).
pub fn method_definition() -> String {
    definition(
        "the fleet estimate's table: reference track, impact at mid-span",
        &[],
        &METHOD_SPEEDS,
        &METHOD_LENGTHS,
        &METHOD_LOADS,
        &[0.5],
    )
}

fn definition(
    title: &str,
    set: &[String],
    speeds: &[f64],
    lengths: &[f64],
    loads: &[f64],
    fractions: &[f64],
) -> String {
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| x.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut keys = vec![
        "\"simulation.time_step=2e-5\"".to_string(),
        "\"contact.points=201\"".to_string(),
        "\"wheel.nominal_radius=0.46\"".to_string(),
    ];
    keys.extend(set.iter().map(|k| format!("\"{k}\"")));
    format!(
        r#"title = "{title}"
preset = "zygiene2015"
set = [{}]
mode = "impact"
impact_position = "flat"
[[axis]]
key = "vehicle.speed_kmh"
values = [{}]
[[axis]]
key = "flat.length_mm"
values = [{}]
[[axis]]
key = "vehicle.static_wheel_load_kn"
values = [{}]
[[axis]]
key = "impact_bay_fraction"
values = [{}]
"#,
        keys.join(", "),
        list(speeds),
        list(lengths),
        list(loads),
        list(fractions),
    )
}

/// A station table from a sweep folder (or a `cases.csv`).
pub fn read_table(name: &str, path: &Path) -> Result<StationTable> {
    let file = if path.is_dir() {
        path.join("cases.csv")
    } else {
        path.to_path_buf()
    };
    let text = std::fs::read_to_string(&file).map_err(|e| Error::read(&file, e))?;
    let f = Frame::from_csv(&text, &file.display().to_string()).map_err(Error::invalid)?;
    StationTable::from_frame(name, &f).map_err(Error::invalid)
}

/// What a synthetic fleet holds.
pub struct SynthFleetReport {
    pub out: PathBuf,
    pub fleet: SynthFleet,
    pub tracks: Vec<(String, f64, f64)>,
    pub cases_run: usize,
    pub days: f64,
    /// The estimate of the fleet against its truth (with the estimate's own table, if run),
    /// and the estimate with KAM alone beside it.
    pub check: super::check::Check,
    pub check_kam: Option<super::check::Check>,
    /// Where the estimate took the force from.
    pub method: String,
}

impl fmt::Display for SynthFleetReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let fl = &self.fleet;
        let flats = fl.wheels.iter().filter(|w| w.length > 0.0).count();
        writeln!(
            f,
            "vtrack wayside synth --fleet: {} SYNTHETIC wheels ({} with a flat at their last passage), {} stations, {} passages over {} days into {}",
            fl.wheels.len(),
            flats,
            fl.stations.len(),
            fl.records.lines().count().saturating_sub(1),
            self.days,
            self.out.display()
        )?;
        for ((name, pad, ballast), s) in self.tracks.iter().zip(&fl.stations) {
            writeln!(
                f,
                "  {name}: pad × {pad:.3}, ballast × {ballast:.3}; detector gain {:.4}; track factor {:.4} (against {})",
                s.gain, s.track, fl.stations[0].name
            )?;
        }
        writeln!(
            f,
            "  full-model cases run now: {} (tables in {}/tables)",
            self.cases_run,
            self.out.display()
        )?;
        writeln!(
            f,
            "  records.csv, events.csv, truth_wheels.csv, truth_stations.csv, fleet.sqlite and this check (check.txt) in {}",
            self.out.display()
        )?;
        match &self.check_kam {
            Some(kam) => {
                writeln!(f, "the estimate ({}) against the truth:", self.method)?;
                write!(f, "{}", self.check)?;
                writeln!(
                    f,
                    "the estimate with KAM alone (fleet-kam.sqlite) against the truth:"
                )?;
                write!(f, "{kam}")
            }
            None => {
                writeln!(f, "the estimate ({}) against the truth:", self.method)?;
                write!(f, "{}", self.check)
            }
        }
    }
}

/// Runs the station tables (resuming what is committed) and draws the fleet.
pub fn synth_fleet(o: &SynthFleetOptions, progress: OnProgress<'_>) -> Result<SynthFleetReport> {
    if !(1..=50).contains(&o.stations) {
        return Err(Error::option("stations", o.stations, "1–50"));
    }
    if !(o.track_spread.is_finite() && (0.0..0.9).contains(&o.track_spread)) {
        return Err(Error::option("track_spread", o.track_spread, "[0, 0.9)"));
    }
    let tracks = station_tracks(o.stations, o.track_spread, o.track_seed);
    let mut tables = Vec::new();
    let mut cases_run = 0;
    let run = |name: &str, definition: &str, dir: &Path| -> Result<usize> {
        let s = crate::sweep::from_toml(definition, Path::new("."))?;
        let options = crate::sweep::Options {
            jobs: o.jobs,
            stop: o.stop.clone(),
            ..crate::sweep::Options::default()
        };
        let r = crate::sweep::run(&s, dir, &options, progress)?;
        if r.stopped {
            return Err(Error::interrupted(format!(
                "interrupted while running the table of {name}: run the same command again to go on"
            )));
        }
        Ok(r.status.done)
    };
    for (name, pad, ballast) in &tracks {
        match &o.tables {
            Some(dir) => tables.push(read_table(name, &dir.join(format!("{name}.csv")))?),
            None => {
                let dir = o.out.join("tables").join(name);
                cases_run += run(name, &table_definition(*pad, *ballast), &dir)?;
                tables.push(read_table(name, &dir)?);
            }
        }
    }
    let method_dir = match &o.tables {
        Some(dir) => dir.join("method.csv"),
        None => o.out.join("tables").join("method"),
    };
    if o.method_table && o.tables.is_none() {
        cases_run += run("the estimate", &method_definition(), &method_dir)?;
    }
    let fleet = generate(&o.spec, &tables).map_err(Error::invalid)?;
    std::fs::create_dir_all(&o.out).map_err(|e| Error::create(&o.out, e))?;
    write_fleet(&o.out, &fleet)?;
    let (check, check_kam) = if o.method_table {
        let with_table = super::MethodFiles {
            calibration: None,
            table: Some(method_dir.clone()),
        };
        (
            ingest_and_check(
                &o.out,
                "fleet.sqlite",
                &fleet,
                o.spec.start,
                &o.fleet,
                &with_table,
                progress,
            )?,
            if o.compare_kam {
                Some(ingest_and_check(
                    &o.out,
                    "fleet-kam.sqlite",
                    &fleet,
                    o.spec.start,
                    &o.fleet,
                    &super::MethodFiles::default(),
                    progress,
                )?)
            } else {
                None
            },
        )
    } else {
        let kam = super::MethodFiles::default();
        (
            ingest_and_check(
                &o.out,
                "fleet.sqlite",
                &fleet,
                o.spec.start,
                &o.fleet,
                &kam,
                progress,
            )?,
            None,
        )
    };
    let report = SynthFleetReport {
        out: o.out.clone(),
        fleet,
        tracks,
        cases_run,
        days: o.spec.days,
        check,
        check_kam,
        method: if o.method_table {
            format!(
                "force from the full-model table {}, KAM outside it",
                method_dir.display()
            )
        } else {
            "KAM".into()
        },
    };
    // The check beside the files it judged, as printed.
    vtrack_io::run_dir::write_atomic(&o.out, "check.txt", report.to_string().as_bytes())?;
    Ok(report)
}

/// The synthetic fleet's files.
pub fn write_fleet(out: &Path, f: &SynthFleet) -> Result<()> {
    use vtrack_io::csv_out::to_csv;
    use vtrack_io::run_dir::write_atomic;
    write_atomic(out, "records.csv", f.records.as_bytes())?;
    write_atomic(out, "events.csv", f.events.as_bytes())?;
    let wheels = to_csv(
        &[
            "wheel",
            "flat_length_mm",
            "mean_flat_length_mm",
            "grew",
            "reprofiled_day",
        ],
        f.wheels.iter().map(|w| {
            [
                w.wheel.clone(),
                format!("{:.3}", w.length * 1e3),
                format!("{:.3}", w.mean_length * 1e3),
                u8::from(w.grew).to_string(),
                w.reprofiled.map_or(String::new(), |d| format!("{d:.3}")),
            ]
        }),
    );
    write_atomic(out, "truth_wheels.csv", wheels.as_bytes())?;
    let stations = to_csv(
        &[
            "station",
            "detector_gain",
            "track_factor",
            "track_factor_seen",
            "station_factor_seen",
        ],
        f.stations.iter().map(|s| {
            [
                s.name.clone(),
                format!("{:.6}", s.gain),
                format!("{:.6}", s.track),
                format!("{:.6}", s.track_seen),
                format!("{:.6}", s.factor_seen),
            ]
        }),
    );
    write_atomic(out, "truth_stations.csv", stations.as_bytes())?;
    Ok(())
}

/// Ingests a synthetic fleet's files into `out/DB` (afresh), estimates it with the method,
/// and checks the estimate against the truth (with each passage's estimate alone beside).
pub fn ingest_and_check(
    out: &Path,
    db: &str,
    fleet: &SynthFleet,
    start: f64,
    o: &vtrack_wayside::fleet::FleetOptions,
    method: &super::MethodFiles,
    progress: OnProgress<'_>,
) -> Result<super::check::Check> {
    use vtrack_wayside::fleet::histories;
    let db = out.join(db);
    for suffix in ["", "-wal", "-shm"] {
        let _ = std::fs::remove_file(format!("{}{suffix}", db.display()));
    }
    let io = super::IngestOptions {
        files: vec![out.join("records.csv")],
        db: db.clone(),
        events: Some(out.join("events.csv")),
        fleet: o.clone(),
        method: method.clone(),
        ..super::IngestOptions::default()
    };
    let rep = super::ingest(&io, progress)?;
    let store = vtrack_wayside::store::Store::open_read_only(&db).map_err(super::store_err)?;
    let (rows, _) = store
        .ranked(&vtrack_wayside::store::RankQuery {
            order: vtrack_wayside::store::RankOrder::PCfr,
            min_p_flat: 0.0,
            vehicle: None,
            station: None,
            alarm: None,
            limit: usize::MAX >> 1,
            offset: 0,
        })
        .map_err(super::store_err)?;
    let wheels: Vec<vtrack_wayside::fleet::WheelEstimate> = rows
        .iter()
        .map(|r| vtrack_wayside::fleet::WheelEstimate {
            wheel: r.wheel.clone(),
            p_flat: r.p_flat,
            median: r.median.unwrap_or(f64::NAN),
            lo: r.lo.unwrap_or(f64::NAN),
            hi: r.hi.unwrap_or(f64::NAN),
            p_cfr: r.p_cfr,
            p_limit: r.p_limit,
            p_growing: r.p_growing,
            growth: Vec::new(),
            depth: r.depth.unwrap_or(f64::NAN),
            passages: r.passages as usize,
            stations: r.stations as usize,
            first_seen: r.first_seen,
            last_seen: r.last_seen,
            posterior: Vec::new(),
        })
        .collect();
    // Each wheel from each of its passages alone, with the fitted model: sizing one record
    // at a time.
    let loaded = super::load_method(&io.method, Some(&store))?;
    let passages = store.passages().map_err(super::store_err)?;
    let events = store.events(None).map_err(super::store_err)?;
    let hs = histories(&passages, &events, o.window_days);
    let fitted = super::fitted_from_store(&store, o, loaded.method(), &passages)?;
    let mut scratch = vtrack_wayside::fleet::estimate::Scratch::default();
    let single: std::collections::HashMap<String, Vec<vtrack_wayside::fleet::WheelEstimate>> = hs
        .iter()
        .map(|h| {
            let alone = h
                .passages
                .iter()
                .map(|&i| &passages[i])
                .filter(|p| fitted.usable(p))
                .filter_map(|p| fitted.wheel(&h.wheel, &[p], &mut scratch))
                .collect();
            (h.wheel.clone(), alone)
        })
        .collect();
    let alarms = rep
        .estimate
        .as_ref()
        .map(|e| e.alarms.clone())
        .unwrap_or_default();
    let stations = rep
        .estimate
        .as_ref()
        .map(|e| e.stations.clone())
        .unwrap_or_default();
    Ok(super::check::check(
        &wheels,
        &single,
        &fleet.wheels,
        &stations,
        &fleet.stations,
        &alarms,
        start,
    ))
}
