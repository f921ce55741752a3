//! The records schema: one row per wheel passage.
//!
//! | field | default column | unit (default) | required |
//! |---|---|---|---|
//! | `station`, `time`, `train`, `vehicle`, `axle`, `side` | same names | text | no |
//! | `wheel_id`, `orientation` | same names | text | no: a wheel's own id; the vehicle's end leading (A or B) |
//! | `speed` | `speed_kmh` | km/h (m/s, mph) | yes |
//! | `peak` | `peak_kn` | kN (N, kips, tf) | yes: the peak vertical wheel force |
//! | `static` | `static_kn` | kN | no: the static or mean wheel force, if the detector gives it |
//! | `diameter` | `wheel_diameter_mm` | mm (m, in) | no |
//! | `flat_length`, `flat_depth` | `flat_length_mm`, `flat_depth_mm` | mm (m, in) | no: a workshop measurement |
//! | `flat2_length` | `flat2_length_mm` | mm (m, in) | no: a second flat adjoining the first (49 CFR 215.103(f)(2)) |
//! | `seen` | `seen` | 0 or 1 | no: a synthetic set's label, whether a zone saw the impact |
//!
//! A mapping `field=column[:unit]` (comma-separated, e.g. `speed=V:mph,peak=Fmax_kips:kips`)
//! renames columns and sets units. Rows are read one at a time (a file of any length streams);
//! a bad row (missing or non-numeric required value, non-finite or negative number, zero
//! speed, peak below the static force, a row with the wrong number of cells) is reported with
//! its line and skipped, or refuses the file in strict mode.

use crate::units::{self, Unit};
use std::io::Read;

/// One wheel passage in SI units (texts as written).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Record {
    /// Line of a CSV file (header = 1) or row of a Parquet file (first = 1).
    pub line: u64,
    /// Position among the file's rows, bad ones included (first = 0).
    pub index: u64,
    pub station: String,
    pub time: String,
    pub train: String,
    pub vehicle: String,
    pub axle: String,
    pub side: String,
    /// A wheel's own identifier (when the detector or the fleet system gives one).
    pub wheel_id: String,
    /// Which end of the vehicle led (`A` or `B`): maps axle numbers and sides of a vehicle
    /// that runs reversed.
    pub orientation: String,
    /// m/s.
    pub speed: f64,
    /// Peak vertical force, N.
    pub peak: f64,
    /// Static (or mean) wheel force, N.
    pub static_force: Option<f64>,
    /// Wheel diameter, m.
    pub diameter: Option<f64>,
    /// Workshop-measured flat length and depth, m.
    pub flat_length: Option<f64>,
    pub flat_depth: Option<f64>,
    /// A second measured flat adjoining the first, m.
    pub flat2_length: Option<f64>,
    /// Synthetic sets only: whether a measuring zone saw the impact.
    pub seen: Option<bool>,
}

impl Record {
    /// The checks every record passes, however it was read: every number finite and ≥ 0, a
    /// speed > 0 and a peak, the peak not below the static force.
    pub fn check(&self) -> Result<(), String> {
        let nums = [
            ("speed", Some(self.speed)),
            ("peak", Some(self.peak)),
            ("static", self.static_force),
            ("diameter", self.diameter),
            ("flat_length", self.flat_length),
            ("flat_depth", self.flat_depth),
            ("flat2_length", self.flat2_length),
        ];
        for (name, x) in nums {
            if let Some(x) = x {
                if !x.is_finite() {
                    return Err(format!("{name} = {x} is not finite"));
                }
                if x < 0.0 {
                    return Err(format!("{name} = {x} is negative"));
                }
            }
        }
        if self.speed == 0.0 {
            return Err("speed is 0: a standing wheel strikes nothing".into());
        }
        if let Some(s) = self.static_force {
            if self.peak < s {
                return Err(format!(
                    "peak {:.1} kN is below the static force {:.1} kN",
                    self.peak * 1e-3,
                    s * 1e-3
                ));
            }
        }
        Ok(())
    }
}

/// The fields of the schema: name, default column, unit list, default unit, required.
const TEXT_FIELDS: [&str; 8] = [
    "station",
    "time",
    "train",
    "vehicle",
    "axle",
    "side",
    "wheel_id",
    "orientation",
];
type NumField = (
    &'static str,
    &'static str,
    &'static [Unit],
    &'static str,
    bool,
);
const NUM_FIELDS: [NumField; 8] = [
    ("speed", "speed_kmh", units::SPEED, "km/h", true),
    ("peak", "peak_kn", units::FORCE, "kN", true),
    ("static", "static_kn", units::FORCE, "kN", false),
    ("diameter", "wheel_diameter_mm", units::LENGTH, "mm", false),
    ("flat_length", "flat_length_mm", units::LENGTH, "mm", false),
    ("flat_depth", "flat_depth_mm", units::LENGTH, "mm", false),
    (
        "flat2_length",
        "flat2_length_mm",
        units::LENGTH,
        "mm",
        false,
    ),
    ("seen", "seen", units::NONE, "-", false),
];

/// Where each field is read from and in which unit.
#[derive(Clone, Debug, PartialEq)]
pub struct Mapping {
    text: Vec<(&'static str, String)>,
    num: Vec<(&'static str, String, Unit, bool)>,
}

impl Default for Mapping {
    fn default() -> Self {
        Self {
            text: TEXT_FIELDS.iter().map(|f| (*f, f.to_string())).collect(),
            num: NUM_FIELDS
                .iter()
                .map(|(f, c, list, u, req)| {
                    (
                        *f,
                        c.to_string(),
                        units::find(list, u).expect("a listed unit"),
                        *req,
                    )
                })
                .collect(),
        }
    }
}

impl Mapping {
    /// The default mapping changed by `field=column[:unit],...`.
    pub fn parse(spec: &str) -> Result<Self, String> {
        let mut m = Self::default();
        for item in spec.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (field, rest) = item
                .split_once('=')
                .ok_or_else(|| format!("--columns item '{item}': expected field=column[:unit]"))?;
            let (column, unit) = match rest.rsplit_once(':') {
                Some((c, u)) => (c.trim(), Some(u.trim())),
                None => (rest.trim(), None),
            };
            if column.is_empty() {
                return Err(format!("--columns item '{item}': no column name"));
            }
            let field = field.trim();
            if let Some(t) = m.text.iter_mut().find(|t| t.0 == field) {
                if unit.is_some() {
                    return Err(format!("--columns {field}: a text field has no unit"));
                }
                t.1 = column.to_string();
            } else if let Some(n) = m.num.iter_mut().find(|n| n.0 == field) {
                n.1 = column.to_string();
                if let Some(u) = unit {
                    let list = NUM_FIELDS.iter().find(|f| f.0 == field).expect("listed").2;
                    n.2 = units::find(list, u).map_err(|e| format!("--columns {field}: {e}"))?;
                }
            } else {
                let mut names: Vec<&str> = TEXT_FIELDS.to_vec();
                names.extend(NUM_FIELDS.iter().map(|f| f.0));
                return Err(format!(
                    "--columns: unknown field '{field}': one of {}",
                    names.join(", ")
                ));
            }
        }
        Ok(m)
    }

    /// The numeric fields: (field, column, factor to SI, required), in schema order.
    pub fn numeric(&self) -> Vec<(&'static str, String, f64, bool)> {
        self.num
            .iter()
            .map(|(f, c, u, r)| (*f, c.clone(), u.to_si, *r))
            .collect()
    }

    /// The text fields: (field, column).
    pub fn texts(&self) -> Vec<(&'static str, String)> {
        self.text.clone()
    }

    /// One line per field: column and unit.
    pub fn describe(&self) -> String {
        let mut parts: Vec<String> = self
            .num
            .iter()
            .map(|(f, c, u, _)| format!("{f}={c} [{}]", u.name))
            .collect();
        parts.extend(self.text.iter().map(|(f, c)| format!("{f}={c}")));
        parts.join(", ")
    }
}

/// What reading a file gave: rows used, rows refused (line, reason).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ReadReport {
    /// What [`Record::line`] counts: "line" (CSV, header = 1) or "row" (Parquet, first = 1).
    pub unit: &'static str,
    pub used: u64,
    pub bad: Vec<(u64, String)>,
    /// Bad rows beyond the first 1000 are counted, not kept.
    pub bad_count: u64,
}

/// One row of a records file: a good record, or a bad row with its line (or row number),
/// its position among the rows (first = 0) and the reason.
#[derive(Clone, Copy, Debug)]
pub enum Row<'a> {
    Good(&'a Record),
    Bad {
        line: u64,
        index: u64,
        reason: &'a str,
    },
}

/// Reads records from CSV text in `input` (delimiter `,` or `;`, `#` comments), calling
/// `each` for every good record (the same buffer, refilled: no allocation per row once warm).
/// A missing column, an empty file or (in `strict` mode) any bad row is an error for the
/// whole file; `each` has then seen only rows before it.
pub fn read_csv<R: Read>(
    input: R,
    delimiter: u8,
    mapping: &Mapping,
    strict: bool,
    mut each: impl FnMut(&Record),
) -> Result<ReadReport, String> {
    read_csv_rows(input, delimiter, mapping, strict, |r| {
        if let Row::Good(rec) = r {
            each(rec)
        }
    })
}

/// [`read_csv`] that also shows `each` every bad row, in file order.
pub fn read_csv_rows<R: Read>(
    input: R,
    delimiter: u8,
    mapping: &Mapping,
    strict: bool,
    mut each: impl FnMut(Row<'_>),
) -> Result<ReadReport, String> {
    let mut rdr = csv::ReaderBuilder::new()
        .delimiter(delimiter)
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(true)
        .from_reader(input);
    let header = rdr
        .headers()
        .map_err(|e| format!("line 1: {}", vtrack_io::points::csv_message(&e)))?
        .clone();
    if header.is_empty() || header.iter().all(str::is_empty) {
        return Err("the file is empty: no header line".into());
    }
    let names: Vec<String> = header
        .iter()
        .map(|h| h.trim_start_matches('\u{feff}').to_string())
        .collect();
    let (num_idx, text_idx) = resolve(&names, mapping)?;
    let mut report = ReadReport {
        unit: "line",
        ..Default::default()
    };
    let mut rec = Record::default();
    let mut row = csv::StringRecord::new();
    let mut index = 0u64;
    loop {
        let line = rdr.position().line() + 1;
        match rdr.read_record(&mut row) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => {
                let msg = vtrack_io::points::csv_message(&e);
                if strict {
                    return Err(format!("line {line}: {msg}"));
                }
                each(Row::Bad {
                    line,
                    index,
                    reason: &msg,
                });
                push_bad(&mut report, line, msg);
                index += 1;
                continue;
            }
        }
        let line = row.position().map_or(line, |p| p.line());
        let filled = fill(&mut rec, &row, names.len(), &num_idx, &text_idx);
        take(
            &mut report,
            &mut rec,
            (line, index),
            filled,
            strict,
            &mut each,
        )?;
        index += 1;
    }
    if report.used == 0 && report.bad_count == 0 {
        return Err("the file has a header but no records".into());
    }
    Ok(report)
}

/// Where each mapped field is in a header: (field, column index, factor to SI) for the
/// numbers, the column index for the texts; a required column missing is an error.
#[allow(clippy::type_complexity)]
fn resolve(
    names: &[String],
    mapping: &Mapping,
) -> Result<(Vec<(&'static str, Option<usize>, f64)>, Vec<Option<usize>>), String> {
    let col = |c: &str| names.iter().position(|n| n == c);
    let mut num_idx = Vec::new();
    for (f, c, u, req) in &mapping.num {
        match col(c) {
            Some(i) => num_idx.push((*f, Some(i), u.to_si)),
            None if *req => {
                return Err(format!(
                    "no column '{c}' for the required field {f} (columns: {}); map it with --columns {f}=COLUMN[:UNIT]",
                    names.join(", ")
                ))
            }
            None => num_idx.push((*f, None, u.to_si)),
        }
    }
    let text_idx = mapping.text.iter().map(|(_, c)| col(c)).collect();
    Ok((num_idx, text_idx))
}

/// Whether `head` (a file's first bytes) is Parquet: the magic `PAR1`.
pub fn is_parquet(head: &[u8]) -> bool {
    head.starts_with(b"PAR1")
}

/// The number of rows a Parquet file's footer declares (the progress of [`read_parquet`]).
pub fn parquet_rows(file: std::fs::File) -> Result<u64, String> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let r =
        SerializedFileReader::new(file).map_err(|e| format!("not a readable Parquet file: {e}"))?;
    Ok(r.metadata().file_metadata().num_rows().max(0) as u64)
}

/// Reads records from a Parquet file (any column types: numbers, texts, timestamps; nulls are
/// empty cells; PLAIN or dictionary encoded, uncompressed or Snappy, as pandas and Arrow
/// write by default), one row group at a time, with the same checks, mapping and `each`
/// contract as [`read_csv`]. A NaN float is a missing value (pandas' convention). Bad rows are
/// named by their row number (first = 1).
pub fn read_parquet(
    file: std::fs::File,
    mapping: &Mapping,
    strict: bool,
    mut each: impl FnMut(&Record),
) -> Result<ReadReport, String> {
    read_parquet_rows(file, mapping, strict, |r| {
        if let Row::Good(rec) = r {
            each(rec)
        }
    })
}

/// [`read_parquet`] that also shows `each` every bad row, in file order.
pub fn read_parquet_rows(
    file: std::fs::File,
    mapping: &Mapping,
    strict: bool,
    mut each: impl FnMut(Row<'_>),
) -> Result<ReadReport, String> {
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;
    let reader =
        SerializedFileReader::new(file).map_err(|e| format!("not a readable Parquet file: {e}"))?;
    let names: Vec<String> = reader
        .metadata()
        .file_metadata()
        .schema_descr()
        .root_schema()
        .get_fields()
        .iter()
        .map(|f| f.name().to_string())
        .collect();
    if names.is_empty() {
        return Err("the file is empty: no columns".into());
    }
    let (num_idx, text_idx) = resolve(&names, mapping)?;
    let mut report = ReadReport {
        unit: "row",
        ..Default::default()
    };
    let rows = reader
        .get_row_iter(None)
        .map_err(|e| format!("cannot read the rows: {e}"))?;
    let mut rec = Record::default();
    let mut row = csv::StringRecord::new();
    let mut cell = String::new();
    for (k, r) in rows.enumerate() {
        let line = k as u64 + 1;
        // A damaged page refuses the rest of the file: a row reader cannot resynchronise.
        let r = r.map_err(|e| format!("row {line}: {e}"))?;
        row.clear();
        for (_, f) in r.get_column_iter() {
            cell.clear();
            match f {
                // pandas writes a missing float as NaN or null: both are an empty cell.
                Field::Null => {}
                Field::Double(x) if x.is_nan() => {}
                Field::Float(x) if x.is_nan() => {}
                Field::Str(s) => cell.push_str(s),
                // Rust's shortest round-trip form: an axle id 1.0 reads "1", as in the CSV.
                Field::Double(x) => {
                    use std::fmt::Write as _;
                    let _ = write!(cell, "{x}");
                }
                Field::Float(x) => {
                    use std::fmt::Write as _;
                    let _ = write!(cell, "{x}");
                }
                other => {
                    use std::fmt::Write as _;
                    let _ = write!(cell, "{other}");
                }
            }
            row.push_field(&cell);
        }
        let filled = fill(&mut rec, &row, names.len(), &num_idx, &text_idx);
        take(
            &mut report,
            &mut rec,
            (line, k as u64),
            filled,
            strict,
            &mut each,
        )?;
    }
    if report.used == 0 && report.bad_count == 0 {
        return Err("the file has columns but no records".into());
    }
    Ok(report)
}

/// One row's outcome: a good record goes to `each`, a bad one into the report (or, strict,
/// refuses the file, naming its line or row).
fn take(
    report: &mut ReadReport,
    rec: &mut Record,
    (line, index): (u64, u64),
    filled: Result<(), String>,
    strict: bool,
    each: &mut impl FnMut(Row<'_>),
) -> Result<(), String> {
    match filled {
        Ok(()) => {
            rec.line = line;
            rec.index = index;
            report.used += 1;
            each(Row::Good(rec));
        }
        Err(msg) => {
            if strict {
                return Err(format!(
                    "{} {line}: {msg} (--strict refuses the file)",
                    report.unit
                ));
            }
            each(Row::Bad {
                line,
                index,
                reason: &msg,
            });
            push_bad(report, line, msg);
        }
    }
    Ok(())
}

fn push_bad(r: &mut ReadReport, line: u64, msg: String) {
    r.bad_count += 1;
    if r.bad.len() < 1000 {
        r.bad.push((line, msg));
    }
}

fn fill(
    rec: &mut Record,
    row: &csv::StringRecord,
    width: usize,
    num: &[(&str, Option<usize>, f64)],
    text: &[Option<usize>],
) -> Result<(), String> {
    if row.len() != width {
        return Err(format!("{} cells, the header has {width}", row.len()));
    }
    let mut vals = [None; NUM_FIELDS.len()];
    for (k, (name, idx, scale)) in num.iter().enumerate() {
        let Some(i) = idx else { continue };
        let cell = &row[*i];
        if cell.is_empty() {
            continue;
        }
        let x: f64 = cell
            .parse()
            .map_err(|_| format!("{name} = '{cell}' is not a number"))?;
        if !x.is_finite() {
            return Err(format!("{name} = {cell} is not finite"));
        }
        if x < 0.0 {
            return Err(format!("{name} = {cell} is negative"));
        }
        vals[k] = Some(x * scale);
    }
    let speed = vals[0].ok_or("speed is missing")?;
    let peak = vals[1].ok_or("peak is missing")?;
    rec.speed = speed;
    rec.peak = peak;
    rec.static_force = vals[2];
    rec.diameter = vals[3];
    rec.flat_length = vals[4];
    rec.flat_depth = vals[5];
    rec.flat2_length = vals[6];
    rec.seen = vals[7].map(|x| x != 0.0);
    rec.check()?;
    let fields = [
        &mut rec.station,
        &mut rec.time,
        &mut rec.train,
        &mut rec.vehicle,
        &mut rec.axle,
        &mut rec.side,
        &mut rec.wheel_id,
        &mut rec.orientation,
    ];
    for (f, idx) in fields.into_iter().zip(text) {
        f.clear();
        if let Some(i) = idx {
            f.push_str(&row[*i]);
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str, m: &Mapping, strict: bool) -> Result<(Vec<Record>, ReadReport), String> {
        let mut out = Vec::new();
        let r = read_csv(text.as_bytes(), b',', m, strict, |r| out.push(r.clone()))?;
        Ok((out, r))
    }

    #[test]
    fn reads_with_a_mapping_and_units() {
        let m = Mapping::parse("speed=V:mph,peak=F:kips,static=P:kips").unwrap();
        let (r, rep) = read("train,V,F,P\nT1,50,80,30\n", &m, false).unwrap();
        assert_eq!(rep.used, 1);
        assert_eq!(r[0].train, "T1");
        assert!((r[0].speed - 22.352).abs() < 1e-9);
        assert!((r[0].peak - 355_857.729_220_84).abs() < 1e-6);
        assert_eq!(r[0].line, 2);
    }

    #[test]
    fn every_bad_row_kind_is_named_with_its_line() {
        let text = "speed_kmh,peak_kn,static_kn\n\
                    60,300,100\n\
                    ,300,100\n\
                    sixty,300,100\n\
                    -5,300,100\n\
                    60,80,100\n\
                    60,inf,100\n\
                    0,300,100\n\
                    60,300\n\
                    80,250,90\n";
        let (r, rep) = read(text, &Mapping::default(), false).unwrap();
        assert_eq!(rep.used, 2);
        assert_eq!(r.iter().map(|x| x.line).collect::<Vec<_>>(), vec![2, 10]);
        let lines: Vec<u64> = rep.bad.iter().map(|b| b.0).collect();
        assert_eq!(lines, vec![3, 4, 5, 6, 7, 8, 9]);
        let all: String = rep.bad.iter().map(|b| b.1.clone() + "\n").collect();
        for want in [
            "speed is missing",
            "'sixty' is not a number",
            "negative",
            "below the static",
            "not finite",
            "speed is 0",
            "2 cells",
        ] {
            assert!(all.contains(want), "{want}: {all}");
        }
        let e = read(text, &Mapping::default(), true).unwrap_err();
        assert!(e.starts_with("line 3: speed is missing"), "{e}");
    }

    /// A Parquet file as pandas/Arrow write it: Snappy pages, dictionary encoding, nullable
    /// columns, an INT64 speed and a text station; one null peak, one NaN, one peak below the
    /// static force.
    fn pandas_like_parquet(path: &std::path::Path) {
        use parquet::basic::{Compression, ConvertedType, Repetition, Type as Phys};
        use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
        use parquet::file::properties::WriterProperties;
        use parquet::file::writer::SerializedFileWriter;
        use parquet::schema::types::Type;
        use std::sync::Arc;
        let col = |n: &str, t: Phys| {
            let b = Type::primitive_type_builder(n, t).with_repetition(Repetition::OPTIONAL);
            let b = if t == Phys::BYTE_ARRAY {
                b.with_converted_type(ConvertedType::UTF8)
            } else {
                b
            };
            Arc::new(b.build().unwrap())
        };
        let schema = Type::group_type_builder("schema")
            .with_fields(vec![
                col("station", Phys::BYTE_ARRAY),
                col("V", Phys::INT64),
                col("F", Phys::DOUBLE),
                col("static_kn", Phys::DOUBLE),
            ])
            .build()
            .unwrap();
        let props = WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_dictionary_enabled(true)
            .build();
        let f = std::fs::File::create(path).unwrap();
        let mut w = SerializedFileWriter::new(f, Arc::new(schema), Arc::new(props)).unwrap();
        let mut rg = w.next_row_group().unwrap();
        // Rows: (KAI, 60, 300, 100), (KAI, 80, null, 100), (KAI, 80, NaN, 100), (KAI, 50, 90, 100).
        let def = [1i16, 1, 1, 1];
        let mut j = 0;
        while let Some(mut c) = rg.next_column().unwrap() {
            match j {
                0 => {
                    let v = vec![ByteArray::from("KAI"); 4];
                    c.typed::<ByteArrayType>()
                        .write_batch(&v, Some(&def), None)
                        .unwrap();
                }
                1 => {
                    c.typed::<Int64Type>()
                        .write_batch(&[60, 80, 80, 50], Some(&def), None)
                        .unwrap();
                }
                2 => {
                    c.typed::<DoubleType>()
                        .write_batch(&[300.0, f64::NAN, 90.0], Some(&[1, 0, 1, 1]), None)
                        .unwrap();
                }
                _ => {
                    c.typed::<DoubleType>()
                        .write_batch(&[100.0; 4], Some(&def), None)
                        .unwrap();
                }
            }
            c.close().unwrap();
            j += 1;
        }
        rg.close().unwrap();
        w.close().unwrap();
    }

    #[test]
    fn reads_snappy_parquet_with_nulls_and_names_bad_rows() {
        let dir = std::env::temp_dir().join(format!("vtrack-records-pq-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("records.parquet");
        pandas_like_parquet(&path);
        let mut head = [0u8; 4];
        std::io::Read::read_exact(&mut std::fs::File::open(&path).unwrap(), &mut head).unwrap();
        assert!(is_parquet(&head));
        let m = Mapping::parse("speed=V:mph,peak=F").unwrap();
        let mut got = Vec::new();
        let rep = read_parquet(std::fs::File::open(&path).unwrap(), &m, false, |r| {
            got.push(r.clone())
        })
        .unwrap();
        assert_eq!(rep.unit, "row");
        assert_eq!(rep.used, 1);
        assert_eq!(got[0].station, "KAI");
        // 60 mph = 26.8224 m/s exactly (1 mile = 1609.344 m).
        assert!((got[0].speed - 26.8224).abs() < 1e-12);
        assert_eq!(got[0].peak, 300e3);
        let lines: Vec<u64> = rep.bad.iter().map(|b| b.0).collect();
        assert_eq!(lines, vec![2, 3, 4], "{:?}", rep.bad);
        assert!(rep.bad[0].1.contains("peak is missing"), "{:?}", rep.bad);
        assert!(
            rep.bad[1].1.contains("peak is missing"),
            "NaN = missing, as in pandas"
        );
        assert!(rep.bad[2].1.contains("below the static"), "{:?}", rep.bad);
        let e = read_parquet(std::fs::File::open(&path).unwrap(), &m, true, |_| {}).unwrap_err();
        assert!(e.starts_with("row 2: peak is missing"), "{e}");
        let e = read_parquet(
            std::fs::File::open(&path).unwrap(),
            &Mapping::default(),
            false,
            |_| {},
        )
        .unwrap_err();
        assert!(e.contains("no column 'speed_kmh'"), "{e}");
        // A truncated file is refused as a whole, not half read.
        let bytes = std::fs::read(&path).unwrap();
        let cut = dir.join("cut.parquet");
        std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
        let e = read_parquet(std::fs::File::open(&cut).unwrap(), &m, false, |_| {}).unwrap_err();
        assert!(e.contains("not a readable Parquet file"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn whole_file_errors() {
        assert!(read("", &Mapping::default(), false)
            .unwrap_err()
            .contains("empty"));
        assert!(read("speed_kmh,peak_kn\n", &Mapping::default(), false)
            .unwrap_err()
            .contains("no records"));
        let e = read("\u{1}\u{2}garbage\nxx\n", &Mapping::default(), false).unwrap_err();
        assert!(e.contains("no column 'speed_kmh'"), "{e}");
        let e = read(
            "v,f\n1,2\n",
            &Mapping::parse("speed=v,peak=F").unwrap(),
            false,
        )
        .unwrap_err();
        assert!(
            e.contains("no column 'F' for the required field peak"),
            "{e}"
        );
        assert!(Mapping::parse("speed")
            .unwrap_err()
            .contains("field=column"));
        assert!(Mapping::parse("sped=v")
            .unwrap_err()
            .contains("unknown field 'sped'"));
        assert!(Mapping::parse("peak=f:lb")
            .unwrap_err()
            .contains("unknown unit"));
    }
}
