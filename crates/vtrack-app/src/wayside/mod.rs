//! Wayside detector records (`vtrack wayside`, `vtrack.size_flats`): the flat behind each
//! peak sized with its interval and alarmed ([`size`]), KAM's predictions against
//! workshop-measured flats ([`compare`]), and a labelled synthetic record set from
//! full-model runs ([`synth`]). Records stream: a file of any length is read once, row by
//! row (`vtrack_wayside::records`), and every output is written to a temporary file renamed
//! at the end.

pub mod compare;
pub mod size;
pub mod synth;

use crate::error::{Error, Result};
use crate::progress::{OnProgress, Progress};
use std::fs::File;
use std::io::{BufReader, Read};
use std::path::{Path, PathBuf};
use vtrack_impact::Calibration;
use vtrack_wayside::records::{read_csv_rows, read_parquet_rows, Mapping, ReadReport, Row};
use vtrack_wayside::sizing::Relation;

/// What every records workflow takes: the file, how its columns map to the schema, defaults
/// for what a record does not give, the KAM calibration, and the output folder.
#[derive(Clone, Debug)]
pub struct RecordsOptions {
    /// Detector records: CSV (`,` or `;`) or Parquet (found by its magic bytes).
    pub records: PathBuf,
    /// Column mapping `field=column[:unit],...` (e.g. `speed=V:mph,peak=Fmax:kips`).
    pub columns: String,
    /// Refuse the whole file at the first bad row.
    pub strict: bool,
    /// Wheel radius where the records give no diameter, m.
    pub radius_m: f64,
    /// Static wheel load where the records give none, kN.
    pub load_kn: f64,
    /// Depth of a flat from its length: chord (new flat) or rounded (Zhu, L²/16R).
    pub relation: String,
    /// KAM calibration (default: the shipped one).
    pub calibration: Option<PathBuf>,
    /// Output folder.
    pub out: PathBuf,
}

impl Default for RecordsOptions {
    fn default() -> Self {
        RecordsOptions {
            records: PathBuf::new(),
            columns: String::new(),
            strict: false,
            radius_m: 0.46,
            load_kn: 100.0,
            relation: "chord".into(),
            calibration: None,
            out: PathBuf::from("vtrack-wayside"),
        }
    }
}

/// The checked options: mapping, calibration, relation.
pub(crate) struct Checked {
    pub mapping: Mapping,
    pub cal: Calibration,
    pub relation: Relation,
}

impl RecordsOptions {
    /// Checks the options that do not depend on the records.
    pub(crate) fn check(&self) -> Result<Checked> {
        let mapping = Mapping::parse(&self.columns).map_err(Error::invalid)?;
        let cal = crate::kam::load_calibration(self.calibration.as_deref())?;
        if !(self.radius_m.is_finite() && (0.2..=1.0).contains(&self.radius_m)) {
            return Err(Error::option("radius_m", self.radius_m, "0.2–1.0 m"));
        }
        if !(self.load_kn.is_finite() && self.load_kn > 0.0) {
            return Err(Error::option("load_kn", self.load_kn, "> 0 kN"));
        }
        let relation = Relation::parse(&self.relation).map_err(Error::invalid)?;
        Ok(Checked {
            mapping,
            cal,
            relation,
        })
    }
}

impl RecordsOptions {
    /// [`RecordsOptions::check`], and that the records file opens, before anything is
    /// written.
    pub(crate) fn check_file(&self) -> Result<Checked> {
        File::open(&self.records).map_err(|e| Error::read(&self.records, e))?;
        self.check()
    }
}

/// A records source: a file (CSV or Parquet by its first bytes) or CSV bytes in memory.
#[derive(Clone, Copy)]
pub enum Input<'a> {
    File(&'a Path),
    Csv(&'a [u8]),
}

/// Reads every row of `input` (good records and bad rows, in order) into `each`, with the
/// fraction read passed to `progress` every 4096 records.
pub(crate) fn read_rows(
    input: Input<'_>,
    mapping: &Mapping,
    strict: bool,
    progress: OnProgress<'_>,
    mut each: impl FnMut(Row<'_>),
) -> Result<ReadReport> {
    let mut n = 0u64;
    let mut tick = |fraction: f64| {
        n += 1;
        if n.is_multiple_of(4096) {
            progress(&Progress::Records {
                fraction,
                records: n,
            });
        }
    };
    let r = match input {
        Input::Csv(bytes) => {
            let delimiter =
                vtrack_io::points::detect_delimiter(&String::from_utf8_lossy(head(bytes)));
            read_csv_rows(bytes, delimiter, mapping, strict, |row| {
                tick(0.0);
                each(row)
            })
        }
        Input::File(path) => {
            let open = || File::open(path).map_err(|e| Error::read(path, e));
            let mut first = [0u8; 4096];
            let k = open()?.read(&mut first).map_err(|e| Error::read(path, e))?;
            let first = &first[..k];
            if vtrack_wayside::records::is_parquet(first) {
                let total = vtrack_wayside::records::parquet_rows(open()?)
                    .unwrap_or(0)
                    .max(1) as f64;
                let mut rows = 0u64;
                read_parquet_rows(open()?, mapping, strict, |row| {
                    rows += 1;
                    tick(rows as f64 / total);
                    each(row)
                })
            } else {
                let delimiter =
                    vtrack_io::points::detect_delimiter(&String::from_utf8_lossy(first));
                let f = open()?;
                let size = f.metadata().map(|m| m.len()).unwrap_or(0).max(1) as f64;
                let bytes = std::rc::Rc::new(std::cell::Cell::new(0u64));
                let input = Counted {
                    inner: f,
                    n: bytes.clone(),
                };
                read_csv_rows(BufReader::new(input), delimiter, mapping, strict, |row| {
                    tick(bytes.get() as f64 / size);
                    each(row)
                })
            }
        }
    };
    progress(&Progress::Done);
    r.map_err(|e| Error::invalid(format!("{}: {e}", input_name(&input))))
}

fn head(b: &[u8]) -> &[u8] {
    &b[..b.len().min(4096)]
}

fn input_name(i: &Input<'_>) -> String {
    match i {
        Input::File(p) => p.display().to_string(),
        Input::Csv(_) => "records".into(),
    }
}

/// Whether a records file is Parquet (its unit of position is a row, not a line).
pub(crate) fn unit_of(input: &Input<'_>) -> &'static str {
    match input {
        Input::Csv(_) => "line",
        Input::File(p) => {
            let mut first = [0u8; 4];
            let parquet = File::open(p)
                .and_then(|mut f| f.read_exact(&mut first))
                .is_ok()
                && vtrack_wayside::records::is_parquet(&first);
            if parquet {
                "row"
            } else {
                "line"
            }
        }
    }
}

/// A reader that counts the bytes it has given out (the CSV progress).
struct Counted<R> {
    inner: R,
    n: std::rc::Rc<std::cell::Cell<u64>>,
}

impl<R: Read> Read for Counted<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let k = self.inner.read(buf)?;
        self.n.set(self.n.get() + k as u64);
        Ok(k)
    }
}

/// The bad rows' lines of a report (the first 20 of them).
pub(crate) fn bad_rows_text(r: &ReadReport) -> String {
    use std::fmt::Write as _;
    let mut text = String::new();
    let _ = writeln!(
        text,
        "  {} records used, {} bad rows skipped",
        r.used, r.bad_count
    );
    for (line, msg) in r.bad.iter().take(20) {
        let _ = writeln!(text, "    {} {line}: {msg}", r.unit);
    }
    if r.bad_count > 20 {
        let _ = writeln!(text, "    … {} more in bad_rows.csv", r.bad_count - 20);
    }
    text
}

/// `bad_rows.csv`: each bad row's line (or row) and reason.
pub(crate) fn write_bad_rows(dir: &Path, r: &ReadReport) -> Result<()> {
    let text = vtrack_io::csv_out::to_csv(
        &[r.unit, "reason"],
        r.bad.iter().map(|(l, m)| [l.to_string(), m.clone()]),
    );
    Ok(vtrack_io::run_dir::write_atomic(
        dir,
        "bad_rows.csv",
        text.as_bytes(),
    )?)
}
