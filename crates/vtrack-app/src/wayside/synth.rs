//! `vtrack wayside synth`: a labelled synthetic record set from full-model runs
//! (`vtrack_wayside::synth`: random flats, speeds, loads and impact positions; five crib
//! zones; sensor noise), test data for sizing whose truth the sizing did not make.

use crate::error::{Error, Kind, Result};
use crate::progress::{OnProgress, Progress};
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;
use vtrack_wayside::synth::SynthSpec;

/// The ranges a synthetic set may draw from: (option, allowed range, unit).
pub const RANGES: [(&str, (f64, f64), &str); 4] = [
    ("speed_kmh", (1.0, 400.0), "km/h"),
    ("flat_mm", (1.0, 300.0), "mm"),
    ("radius_m", (0.2, 1.0), "m"),
    ("load_kn", (1.0, 500.0), "kN"),
];

/// `LO:HI` or one value for the range option `name` (one of [`RANGES`]), inside its limits.
pub fn parse_range(name: &str, s: &str) -> Result<(f64, f64)> {
    let (_, allowed, unit) = RANGES
        .iter()
        .find(|r| r.0 == name)
        .copied()
        .ok_or_else(|| Error::usage(format!("{name}: not a range option")))?;
    let parse = |x: &str| x.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    let (a, b) = match s.split_once(':') {
        Some((a, b)) => (parse(a), parse(b)),
        None => (parse(s), parse(s)),
    };
    match (a, b) {
        (Some(a), Some(b)) if a <= b && a >= allowed.0 && b <= allowed.1 => Ok((a, b)),
        _ => Err(Error::option(
            name,
            format!("'{s}'"),
            format!(
                "LO:HI or one value, LO ≤ HI, within {}–{} {unit}",
                allowed.0, allowed.1
            ),
        )),
    }
}

/// What to synthesise and where.
#[derive(Clone, Debug)]
pub struct SynthOptions {
    pub spec: SynthSpec,
    /// Worker threads.
    pub jobs: usize,
    /// Output folder (synthetic_records.csv).
    pub out: PathBuf,
    pub stop: Arc<AtomicBool>,
}

/// What a synthetic set holds.
pub struct SynthReport {
    pub spec: SynthSpec,
    pub file: PathBuf,
    /// Impacts a zone saw.
    pub seen: usize,
    pub seconds: f64,
}

impl fmt::Display for SynthReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = &self.spec;
        writeln!(
            f,
            "vtrack wayside synth: {} SYNTHETIC passages (seed {}, V {}–{} km/h, L_F {}–{} mm chord flats, R_W {}–{} m, P0 {}–{} kN, impact anywhere in the bay, five crib zones at 10–90 % of each bay, noise {:.1} %) in {:.0} s",
            s.passages,
            s.seed,
            s.speed_kmh.0,
            s.speed_kmh.1,
            s.flat_length_mm.0,
            s.flat_length_mm.1,
            s.wheel_radius_m.0,
            s.wheel_radius_m.1,
            s.static_load_kn.0,
            s.static_load_kn.1,
            100.0 * s.noise,
            self.seconds,
        )?;
        writeln!(
            f,
            "  {} impacts seen by a zone, {} not",
            self.seen,
            s.passages - self.seen
        )?;
        writeln!(f, "  {} (every row synthetic = 1)", self.file.display())
    }
}

/// Runs the passages on the full model and writes `synthetic_records.csv`.
pub fn synth(o: &SynthOptions, progress: OnProgress<'_>) -> Result<SynthReport> {
    let spec = &o.spec;
    if !(1..=100_000).contains(&spec.passages) {
        return Err(Error::option("passages", spec.passages, "1–100000"));
    }
    if !(spec.noise.is_finite() && (0.0..0.5).contains(&spec.noise)) {
        return Err(Error::option("noise", spec.noise, "[0, 0.5)"));
    }
    create_dir(&o.out)?;
    let t0 = Instant::now();
    let text = vtrack_wayside::synth::generate(
        spec,
        &vtrack_core::presets::zygiene2015(),
        o.jobs.max(1),
        &o.stop,
        &|done, total| progress(&Progress::Passages { done, total }),
    )
    .map_err(|e| {
        if o.stop.load(Ordering::SeqCst) {
            Error::interrupted(e)
        } else {
            Error::invalid(e)
        }
    })?;
    progress(&Progress::Done);
    vtrack_io::run_dir::write_atomic(&o.out, "synthetic_records.csv", text.as_bytes())?;
    let seen = text
        .lines()
        .skip(1)
        .filter(|l| l.split(',').nth(9) == Some("1"))
        .count();
    Ok(SynthReport {
        spec: spec.clone(),
        file: o.out.join("synthetic_records.csv"),
        seen,
        seconds: t0.elapsed().as_secs_f64(),
    })
}

fn create_dir(p: &Path) -> Result<()> {
    std::fs::create_dir_all(p).map_err(|e| Error::create(p, e).with_kind(Kind::Usage))
}
