//! `vtrack wayside ingest | wheels | wheel | stations`: the fleet's store and its estimates.

use crate::progress::Bar;
use std::path::PathBuf;
use vtrack_app::fleet::{self, EstimateSettings, IngestOptions, MethodFiles, WheelsQuery};
use vtrack_app::Result;
use vtrack_wayside::fleet::FleetOptions;
use vtrack_wayside::store::Store;

/// The estimate's options on the command line.
#[derive(clap::Args, Clone)]
pub struct Estimate {
    /// Passages used: since the wheel's last event, at most this many days back.
    #[arg(long = "window-days", default_value_t = 90.0)]
    window_days: f64,
    /// Probability that a measuring zone saw a passage's impact (the layout's coverage).
    #[arg(long, default_value_t = 0.75)]
    coverage: f64,
    /// Relative noise of a recorded peak.
    #[arg(long, default_value_t = 0.02)]
    noise: f64,
    /// The method's own relative error (default: the calibration's RMS against the full model).
    #[arg(long = "method-error")]
    method_error: Option<f64>,
    /// A limit of your own besides 49 CFR 215.103(f)'s 63.5 mm, mm.
    #[arg(long = "limit-mm", default_value_t = 63.5)]
    limit_mm: f64,
    /// The station whose factor is 1 (default: the median station).
    #[arg(long = "reference-station")]
    reference_station: Option<String>,
    /// KAM calibration (default: the shipped one).
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// A full-model sweep (folder or cases.csv) of speed × flat length × static load at
    /// mid-span for the fleet's wheel radius: the force where it covers a passage, KAM
    /// elsewhere (default: the table of the store's last estimate, if any).
    #[arg(long)]
    table: Option<PathBuf>,
    /// Passages within a speed band this wide share the method's error, km/h.
    #[arg(long = "error-band-kmh", default_value_t = 20.0)]
    error_band_kmh: f64,
    /// The flat's depth from its length: chord or rounded.
    #[arg(long, default_value = "chord")]
    relation: String,
}

impl Estimate {
    fn settings(&self) -> EstimateSettings {
        EstimateSettings {
            window_days: self.window_days,
            coverage: self.coverage,
            noise: self.noise,
            method_error: self.method_error,
            limit_mm: self.limit_mm,
            reference_station: self.reference_station.clone(),
            error_band_kmh: self.error_band_kmh,
            relation: self.relation.clone(),
        }
    }

    fn options(&self) -> Result<FleetOptions> {
        self.settings().options()
    }

    fn method(&self) -> MethodFiles {
        MethodFiles {
            calibration: self.calibration.clone(),
            table: self.table.clone(),
        }
    }
}

#[derive(clap::Args)]
pub struct Ingest {
    /// Records files (CSV or Parquet).
    files: Vec<PathBuf>,
    /// The store (an SQLite file; created if absent).
    #[arg(long)]
    db: PathBuf,
    /// Workshop events (CSV wheel,time,event with event = reprofiled or replaced).
    #[arg(long)]
    events: Option<PathBuf>,
    /// Column mapping `field=column[:unit],...`.
    #[arg(long, default_value = "")]
    columns: String,
    /// Refuse a whole file at its first bad row.
    #[arg(long)]
    strict: bool,
    /// Wheel radius where the records give no diameter, m.
    #[arg(long = "radius-m", default_value_t = 0.46)]
    radius_m: f64,
    /// Static wheel load where the records give none, kN.
    #[arg(long = "load-kn", default_value_t = 100.0)]
    load_kn: f64,
    /// Axles of a vehicle (a reversed vehicle's are counted from the other end).
    #[arg(long, default_value_t = 4)]
    axles: u32,
    /// Only ingest: no estimate of the fleet afterwards.
    #[arg(long = "no-estimate")]
    no_estimate: bool,
    #[command(flatten)]
    estimate: Estimate,
}

#[derive(clap::Args)]
pub struct Wheels {
    /// The store (an SQLite file written by vtrack wayside ingest).
    #[arg(long)]
    db: PathBuf,
    /// Order: p_cfr (P(length > 63.5 mm)), p_limit, p_flat, median, last_seen.
    #[arg(long, default_value = "p_cfr")]
    order: String,
    /// Only wheels that passed this station.
    #[arg(long)]
    station: Option<String>,
    /// Only this vehicle's wheels.
    #[arg(long)]
    vehicle: Option<String>,
    /// Wheels with an alarm of this rule set (fra, trafikverket, ratio3).
    #[arg(long)]
    rule: Option<String>,
    /// Only wheels whose probability of a flat is at least this.
    #[arg(long = "min-p-flat", default_value_t = 0.0)]
    min_p_flat: f64,
    /// Rows shown and written.
    #[arg(long, default_value_t = 50)]
    limit: usize,
    /// Rows skipped first (the next page).
    #[arg(long, default_value_t = 0)]
    offset: usize,
    /// Folder for wheels.csv (and wheels.parquet).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Write wheels.parquet beside wheels.csv.
    #[arg(long)]
    parquet: bool,
}

pub fn ingest(a: Ingest) -> Result<()> {
    let o = IngestOptions {
        files: a.files,
        db: a.db,
        events: a.events,
        columns: a.columns,
        strict: a.strict,
        radius_m: a.radius_m,
        load_kn: a.load_kn,
        axles: a.axles,
        estimate: !a.no_estimate,
        fleet: a.estimate.options()?,
        method: a.estimate.method(),
    };
    let bar = Bar::new(false);
    out!("{}", fleet::ingest(&o, &|p| bar.show(p))?);
    Ok(())
}

fn open(db: &std::path::Path) -> Result<Store> {
    Store::open_read_only(db).map_err(|e| vtrack_app::Error::invalid(e.to_string()))
}

pub fn wheels(a: Wheels) -> Result<()> {
    let store = open(&a.db)?;
    let q = WheelsQuery {
        order: a.order,
        station: a.station,
        vehicle: a.vehicle,
        rule: a.rule,
        min_p_flat: a.min_p_flat,
        limit: a.limit,
        offset: a.offset,
    };
    let (rows, total) = fleet::wheels(&store, &q)?;
    outln!(
        "{:>5} {:<16} {:>7} {:>8} {:>15} {:>8} {:>6} {:>4}  {:<10} alarms",
        "rank",
        "wheel",
        "P(flat)",
        "L, mm",
        "90 %, mm",
        "P>63.5",
        "pass.",
        "st.",
        "last seen"
    );
    for r in &rows {
        let mm = |v: Option<f64>| v.map_or("–".to_string(), |x| format!("{x:.0}"));
        outln!(
            "{:>5} {:<16} {:>7.3} {:>8} {:>15} {:>8.3} {:>6} {:>4}  {:<10} {}",
            r.rank,
            r.wheel,
            r.p_flat,
            mm(r.median_mm),
            format!("{}–{}", mm(r.lo_mm), mm(r.hi_mm)),
            r.p_cfr,
            r.passages,
            r.stations,
            &r.last_seen[..10.min(r.last_seen.len())],
            r.alarms
        );
    }
    outln!("{} of {} wheels", rows.len(), total);
    if let Some(out) = a.out {
        for f in fleet::write_wheels(&rows, &out, a.parquet)? {
            outln!("wrote {}", f.display());
        }
    }
    Ok(())
}

pub fn wheel(db: PathBuf, id: String, out: Option<PathBuf>, e: Estimate) -> Result<()> {
    let store = open(&db)?;
    let detail = fleet::wheel(&store, &id, &e.options()?, &e.method())?;
    out!("{detail}");
    if let Some(out) = out {
        for f in fleet::write_wheel(&detail, &out)? {
            outln!("wrote {}", f.display());
        }
    }
    Ok(())
}

pub fn stations(db: PathBuf, out: Option<PathBuf>) -> Result<()> {
    let store = open(&db)?;
    let st = fleet::stations(&store)?;
    out!("{st}");
    if let Some(out) = out {
        for f in fleet::write_stations(&st, &out)? {
            outln!("wrote {}", f.display());
        }
    }
    Ok(())
}

#[derive(clap::Args)]
pub struct Serve {
    /// The store (an SQLite file written by vtrack wayside ingest; opened query-only).
    #[arg(long)]
    db: PathBuf,
    /// The address to listen on (port 0: any free port).
    #[arg(long, default_value = vtrack_web::DEFAULT_ADDR)]
    addr: std::net::SocketAddr,
    /// A file whose first line is the bearer token every request must carry (required for
    /// an address other than loopback; at least 16 characters).
    #[arg(long = "token-file")]
    token_file: Option<PathBuf>,
    #[command(flatten)]
    estimate: Estimate,
}

pub fn serve(a: Serve) -> Result<()> {
    let token = match &a.token_file {
        Some(p) => Some(vtrack_web::read_token(p)?),
        None => None,
    };
    let o = vtrack_web::ServeOptions {
        db: a.db,
        addr: a.addr,
        token,
        settings: a.estimate.settings(),
        method: a.estimate.method(),
    };
    o.check()?;
    if !o.addr.ip().is_loopback() {
        eprintln!(
            "vtrack: warning: serving on {} (not loopback): every request needs the bearer token; the traffic is not encrypted (put a TLS proxy in front)",
            o.addr
        );
    }
    let db = o.db.display().to_string();
    vtrack_web::serve(&o, crate::stop_flag(), |addr| {
        outln!("vtrack wayside serve: {db} on http://{addr}/ (Ctrl-C stops)");
    })?;
    outln!("vtrack wayside serve: stopped");
    Ok(())
}
