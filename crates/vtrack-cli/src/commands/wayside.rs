//! `vtrack wayside size | compare | synth`: detector records (vtrack-app's wayside workflows).

use crate::progress::Bar;
use std::path::PathBuf;
use vtrack_app::wayside::size::{self, SizeOptions};
use vtrack_app::wayside::synth::{self, parse_range, SynthOptions};
use vtrack_app::wayside::{compare, RecordsOptions};
use vtrack_app::Result;

#[derive(clap::Subcommand)]
pub enum WaysideAction {
    /// Apply the alarm rules to every record and size the flat behind each peak (KAM).
    Size(Size),
    /// Records with workshop-measured flats: KAM's predicted peaks against the measured ones
    /// (relative deviations, F-test, paired t-test, Bland–Altman, plots).
    Compare(Common),
    /// Records into a fleet's store (SQLite), idempotent, then every wheel's estimate.
    Ingest(super::fleet::Ingest),
    /// The fleet's wheels ranked by the probability that the flat exceeds the limit.
    Wheels(super::fleet::Wheels),
    /// One wheel: its passages, its estimate now and after each passage.
    Wheel {
        /// The wheel (its id, or VEHICLE:AXLE:SIDE).
        id: String,
        /// The store (an SQLite file written by vtrack wayside ingest).
        #[arg(long)]
        db: PathBuf,
        /// Folder for passages.csv, estimate.csv and the plot estimate.png.
        #[arg(long)]
        out: Option<PathBuf>,
        #[command(flatten)]
        estimate: super::fleet::Estimate,
    },
    /// The stations: their factors and the drift watch.
    Stations {
        /// The store (an SQLite file written by vtrack wayside ingest).
        #[arg(long)]
        db: PathBuf,
        /// Folder for stations.csv, station_days.csv and the plot station_days.png.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// The fleet on a screen: a read-only dashboard and JSON API over the store (loopback
    /// unless --addr says otherwise; any other address needs --token-file).
    Serve(super::fleet::Serve),
    /// A labelled synthetic record set from full-model runs (random flats, speeds, loads and
    /// impact positions; five crib zones; sensor noise): test data for `size`.
    Synth {
        /// A synthetic fleet instead: W wheels over S stations, each with its own track and
        /// its full-model table, passages over D days (records.csv, events.csv and the truth).
        #[arg(long)]
        fleet: bool,
        /// Fleet: wheels.
        #[arg(long, default_value_t = 2400)]
        wheels: usize,
        /// Fleet: stations.
        #[arg(long, default_value_t = 5)]
        stations: usize,
        /// Fleet: days.
        #[arg(long, default_value_t = 90.0)]
        days: f64,
        /// Passages to simulate (a fleet: wheel passages in all; default 10 a wheel).
        #[arg(long)]
        passages: Option<usize>,
        /// Fleet: one detector drifting, `STATION:DAY:PER_DAY` (station 1 = S1, its gain
        /// changing by PER_DAY a day from DAY on), or `none`.
        #[arg(long, default_value = "3:45:0.003")]
        drift: String,
        /// Fleet: the seed of the stations' tracks (their tables), apart from --seed's draw.
        #[arg(long = "track-seed", default_value_t = 1)]
        track_seed: u64,
        /// Fleet: estimate with KAM alone (no full-model table of the estimate's own).
        #[arg(long = "no-method-table")]
        no_method_table: bool,
        /// Fleet: take the full-model tables from this folder (S1.csv … and method.csv: the
        /// cases.csv of earlier runs) instead of running them.
        #[arg(long)]
        tables: Option<PathBuf>,
        /// Ranges drawn uniformly, `LO:HI` or one value: speed, km/h.
        #[arg(long = "speed-kmh", default_value = "20:120")]
        speed_kmh: String,
        /// Flat length, mm (a new chord flat).
        #[arg(long = "flat-mm", default_value = "20:120")]
        flat_mm: String,
        /// Wheel radius, m.
        #[arg(long = "radius-m", default_value = "0.42:0.625")]
        radius_m: String,
        /// Static wheel load, kN.
        #[arg(long = "load-kn", default_value = "50:150")]
        load_kn: String,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Relative sensor noise σ of the recorded peak.
        #[arg(long, default_value_t = 0.02)]
        noise: f64,
        /// Worker threads (default: all cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Output folder (synthetic_records.csv).
        #[arg(long, default_value = "vtrack-synth")]
        out: PathBuf,
    },
}

#[derive(clap::Args)]
pub struct Common {
    /// Detector records: CSV (`,` or `;`) or Parquet (found by its magic bytes; see the
    /// schema in the README).
    records: PathBuf,
    /// Column mapping `field=column[:unit],...` (e.g. `speed=V:mph,peak=Fmax:kips`).
    #[arg(long, default_value = "")]
    columns: String,
    /// Refuse the whole file at the first bad row.
    #[arg(long)]
    strict: bool,
    /// Wheel radius where the records give no diameter, m.
    #[arg(long = "radius-m", default_value_t = 0.46)]
    radius_m: f64,
    /// Static wheel load where the records give none, kN.
    #[arg(long = "load-kn", default_value_t = 100.0)]
    load_kn: f64,
    /// Depth of a flat from its length: chord (new flat) or rounded (Zhu, L²/16R).
    #[arg(long, default_value = "chord")]
    relation: String,
    /// KAM calibration (default: the shipped one).
    #[arg(long)]
    calibration: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "vtrack-wayside")]
    out: PathBuf,
}

impl From<Common> for RecordsOptions {
    fn from(c: Common) -> Self {
        RecordsOptions {
            records: c.records,
            columns: c.columns,
            strict: c.strict,
            radius_m: c.radius_m,
            load_kn: c.load_kn,
            relation: c.relation,
            calibration: c.calibration,
            out: c.out,
        }
    }
}

#[derive(clap::Args)]
pub struct Size {
    #[command(flatten)]
    common: Common,
    /// Rule sets: fra, trafikverket, ratio3 and TOML files, comma-separated.
    #[arg(long, default_value = "fra,trafikverket,ratio3")]
    rules: String,
    /// Relative uncertainty of the track stiffness.
    #[arg(long = "track-uncertainty", default_value_t = 0.10)]
    track: f64,
    /// Relative uncertainty of the measured peak.
    #[arg(long = "measurement-uncertainty", default_value_t = 0.05)]
    measurement: f64,
    /// Relative error of KAM (default: the calibration's RMS against the full model).
    #[arg(long = "model-uncertainty")]
    model: Option<f64>,
    /// A full-model sweep over speeds × flat lengths (its folder or cases.csv, e.g. from
    /// `vtrack sweep --preset fig-s43`): sizes on the table where it covers a record, on KAM
    /// elsewhere.
    #[arg(long)]
    table: Option<PathBuf>,
}

pub fn run(a: WaysideAction) -> Result<()> {
    let bar = Bar::new(false);
    let show = |p: &vtrack_app::Progress<'_>| bar.show(p);
    match a {
        WaysideAction::Ingest(i) => super::fleet::ingest(i)?,
        WaysideAction::Wheels(w) => super::fleet::wheels(w)?,
        WaysideAction::Wheel {
            id,
            db,
            out,
            estimate,
        } => super::fleet::wheel(db, id, out, estimate)?,
        WaysideAction::Stations { db, out } => super::fleet::stations(db, out)?,
        WaysideAction::Serve(a) => super::fleet::serve(a)?,
        WaysideAction::Size(s) => {
            let o = SizeOptions {
                records: s.common.into(),
                rules: s.rules,
                track_uncertainty: s.track,
                measurement_uncertainty: s.measurement,
                model_uncertainty: s.model,
                table: s.table,
            };
            out!("{}", size::size(&o, &show)?);
        }
        WaysideAction::Compare(c) => out!("{}", compare::compare(&c.into(), &show)?),
        WaysideAction::Synth {
            fleet: true,
            wheels,
            stations,
            days,
            passages,
            drift,
            track_seed,
            no_method_table,
            tables,
            seed,
            noise,
            jobs,
            out,
            ..
        } => {
            let defaults = vtrack_app::fleet::synth::SynthFleetOptions::default();
            let drift = vtrack_app::fleet::synth::parse_drift(&drift, stations)?;
            let o = vtrack_app::fleet::synth::SynthFleetOptions {
                spec: vtrack_wayside::fleet::synth::FleetSpec {
                    wheels,
                    days,
                    passages: passages.unwrap_or(10 * wheels),
                    noise,
                    seed,
                    drift,
                    ..Default::default()
                },
                stations,
                track_seed,
                method_table: !no_method_table,
                tables,
                jobs: jobs.unwrap_or(defaults.jobs),
                out,
                stop: crate::stop_flag(),
                ..defaults
            };
            out!("{}", vtrack_app::fleet::synth::synth_fleet(&o, &show)?);
        }
        WaysideAction::Synth {
            passages,
            speed_kmh,
            flat_mm,
            radius_m,
            load_kn,
            seed,
            noise,
            jobs,
            out,
            ..
        } => {
            let o = SynthOptions {
                spec: vtrack_wayside::synth::SynthSpec {
                    passages: passages.unwrap_or(500),
                    seed,
                    noise,
                    speed_kmh: parse_range("speed_kmh", &speed_kmh)?,
                    flat_length_mm: parse_range("flat_mm", &flat_mm)?,
                    wheel_radius_m: parse_range("radius_m", &radius_m)?,
                    static_load_kn: parse_range("load_kn", &load_kn)?,
                    ..Default::default()
                },
                jobs: jobs
                    .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get())),
                out,
                stop: crate::stop_flag(),
            };
            out!("{}", synth::synth(&o, &show)?);
        }
    }
    Ok(())
}
