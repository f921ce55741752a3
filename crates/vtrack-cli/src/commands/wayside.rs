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
    /// A labelled synthetic record set from full-model runs (random flats, speeds, loads and
    /// impact positions; five crib zones; sensor noise): test data for `size`.
    Synth {
        /// Passages to simulate.
        #[arg(long, default_value_t = 500)]
        passages: usize,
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
            passages,
            speed_kmh,
            flat_mm,
            radius_m,
            load_kn,
            seed,
            noise,
            jobs,
            out,
        } => {
            let o = SynthOptions {
                spec: vtrack_wayside::synth::SynthSpec {
                    passages,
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
