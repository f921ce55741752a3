//! Column tables of a run (the time series and the pad forces) in the two file formats an
//! engineer's tools read: CSV (the default) and Apache Parquet (pandas `read_parquet`, MATLAB
//! `parquetread`, Polars, Spark). Column names carry their unit (`contact_force_n`).
//!
//! Parquet files hold one row group, `required` columns (no nulls), PLAIN encoding and no
//! compression, so every reader in use can open them without optional codecs. Counts
//! (`contact_points`, `newton_iterations`) are INT32, everything else DOUBLE.

use parquet::basic::{Compression, Encoding};
use parquet::data_type::{DoubleType, Int32Type};
use parquet::file::metadata::KeyValue;
use parquet::file::properties::{EnabledStatistics, WriterProperties};
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use std::fmt::Write as _;
use std::sync::Arc;

/// Columns stored as integers in both formats.
const INTEGER_COLUMNS: &[&str] = &["contact_points", "newton_iterations"];

/// A table of named columns of equal length.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    pub names: Vec<String>,
    pub columns: Vec<Vec<f64>>,
}

fn is_integer(name: &str) -> bool {
    INTEGER_COLUMNS.contains(&name)
}

/// CSV number: ten significant digits, exact zero as "0".
pub fn num(v: f64) -> String {
    if v == 0.0 {
        "0".into()
    } else {
        format!("{v:.9e}")
    }
}

impl Table {
    /// A table from row-major data.
    pub fn from_rows<const N: usize>(names: &[&str], rows: &[[f64; N]]) -> Table {
        Table {
            names: names.iter().map(|s| s.to_string()).collect(),
            columns: (0..N)
                .map(|j| rows.iter().map(|r| r[j]).collect())
                .collect(),
        }
    }

    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    pub fn column(&self, name: &str) -> Option<&[f64]> {
        let i = self.names.iter().position(|n| n == name)?;
        Some(&self.columns[i])
    }

    pub fn to_csv(&self) -> String {
        let mut s = String::with_capacity(self.rows() * self.names.len() * 16 + 256);
        s.push_str(&self.names.join(","));
        s.push('\n');
        let int = integer_columns(&self.names);
        let mut row = vec![0.0; self.names.len()];
        for i in 0..self.rows() {
            for (r, c) in row.iter_mut().zip(&self.columns) {
                *r = c[i];
            }
            csv_line(&mut s, &row, &int);
        }
        s
    }

    pub fn from_csv(text: &str, what: &str) -> Result<Table, String> {
        let delimiter = crate::points::detect_delimiter(text);
        let mut records = crate::points::reader(text, delimiter).into_records();
        let header = match records.next() {
            None => return Err(format!("{what}: empty file, expected a header line")),
            Some(r) => r.map_err(|e| format!("{what}: {}", crate::points::csv_message(&e)))?,
        };
        let names: Vec<String> = header.iter().map(str::to_string).collect();
        let mut columns = vec![Vec::new(); names.len()];
        for rec in records {
            let rec = rec.map_err(|e| {
                let line = e.position().map_or(0, |p| p.line());
                match e.kind() {
                    csv::ErrorKind::UnequalLengths { len, .. } => format!(
                        "{what}, line {line}: {len} cells, the header has {}",
                        names.len()
                    ),
                    _ => format!("{what}, line {line}: {}", crate::points::csv_message(&e)),
                }
            })?;
            let line = rec.position().map_or(0, |p| p.line());
            if rec.iter().all(str::is_empty) {
                continue;
            }
            for (j, c) in rec.iter().enumerate() {
                let v: f64 = c.parse().map_err(|_| {
                    format!(
                        "{what}, line {line}, column {}: '{c}' is not a number",
                        names[j]
                    )
                })?;
                columns[j].push(v);
            }
        }
        Ok(Table { names, columns })
    }

    /// The table as a Parquet file; `metadata` goes into the file's key-value metadata.
    pub fn to_parquet(&self, metadata: &[(&str, String)]) -> Result<Vec<u8>, String> {
        let buf = Vec::with_capacity(self.rows() * self.names.len() * 8 + 4096);
        let mut w = parquet_writer(buf, &self.names, metadata)?;
        write_row_group(&mut w, &self.names, &self.columns)?;
        w.into_inner().map_err(parquet_error)
    }

    /// Reads a Parquet file of DOUBLE / INT32 / INT64 / FLOAT columns (one or more row groups).
    pub fn from_parquet(bytes: Vec<u8>, what: &str) -> Result<Table, String> {
        use parquet::column::reader::ColumnReader;
        let err = |e: parquet::errors::ParquetError| format!("{what}: {e}");
        // A damaged file may claim any number of rows: no column holds more values than the
        // file has bytes, so reservations are capped by its size.
        let size = bytes.len();
        let reader = SerializedFileReader::new(bytes::Bytes::from(bytes)).map_err(err)?;
        let schema = reader.metadata().file_metadata().schema_descr_ptr();
        let names: Vec<String> = schema
            .columns()
            .iter()
            .map(|c| c.name().to_string())
            .collect();
        let mut columns = vec![Vec::new(); names.len()];
        for g in 0..reader.num_row_groups() {
            let rg = reader.get_row_group(g).map_err(err)?;
            let n = (rg.metadata().num_rows().max(0) as usize).min(size);
            for (j, out) in columns.iter_mut().enumerate() {
                let mut got = 0;
                match rg.get_column_reader(j).map_err(err)? {
                    ColumnReader::DoubleColumnReader(mut r) => {
                        out.extend(read_values(&mut r, n, &mut got).map_err(err)?)
                    }
                    ColumnReader::FloatColumnReader(mut r) => out.extend(
                        read_values(&mut r, n, &mut got)
                            .map_err(err)?
                            .into_iter()
                            .map(f64::from),
                    ),
                    ColumnReader::Int32ColumnReader(mut r) => out.extend(
                        read_values(&mut r, n, &mut got)
                            .map_err(err)?
                            .into_iter()
                            .map(f64::from),
                    ),
                    ColumnReader::Int64ColumnReader(mut r) => out.extend(
                        read_values(&mut r, n, &mut got)
                            .map_err(err)?
                            .into_iter()
                            .map(|x| x as f64),
                    ),
                    _ => {
                        return Err(format!(
                        "{what}: column {} is not numeric (expected DOUBLE, FLOAT, INT32 or INT64)",
                        names[j]
                    ))
                    }
                }
                if got != n {
                    return Err(format!(
                        "{what}: column {} has {got} values in row group {g}, expected {n} (nulls are not allowed)",
                        names[j]
                    ));
                }
            }
        }
        Ok(Table { names, columns })
    }
}

/// vtrack's Parquet layout: PLAIN, uncompressed, no dictionary, chunk statistics, the creator
/// and the given key-value metadata (every table and frame vtrack writes).
fn parquet_error(e: parquet::errors::ParquetError) -> String {
    format!("Parquet: {e}")
}

/// A Parquet writer of the columns `names` (INT32 for the counts, DOUBLE otherwise, all
/// required) on `sink`; rows go in by [`write_row_group`], as many groups as wanted.
pub fn parquet_writer<W: std::io::Write + Send>(
    sink: W,
    names: &[String],
    metadata: &[(&str, String)],
) -> Result<SerializedFileWriter<W>, String> {
    let fields = names
        .iter()
        .map(|n| {
            let physical = if is_integer(n) {
                parquet::basic::Type::INT32
            } else {
                parquet::basic::Type::DOUBLE
            };
            Type::primitive_type_builder(n, physical)
                .with_repetition(parquet::basic::Repetition::REQUIRED)
                .build()
                .map(Arc::new)
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(parquet_error)?;
    let schema = Type::group_type_builder("vtrack")
        .with_fields(fields)
        .build()
        .map_err(parquet_error)?;
    let props = writer_properties(metadata);
    SerializedFileWriter::new(sink, Arc::new(schema), Arc::new(props)).map_err(parquet_error)
}

/// Writes one row group: `columns[j]` holds the group's values of column `names[j]`.
pub fn write_row_group<W: std::io::Write + Send>(
    w: &mut SerializedFileWriter<W>,
    names: &[String],
    columns: &[Vec<f64>],
) -> Result<(), String> {
    let mut rg = w.next_row_group().map_err(parquet_error)?;
    let mut j = 0;
    while let Some(mut col) = rg.next_column().map_err(parquet_error)? {
        let data = &columns[j];
        if is_integer(&names[j]) {
            let ints: Vec<i32> = data.iter().map(|v| *v as i32).collect();
            col.typed::<Int32Type>()
                .write_batch(&ints, None, None)
                .map_err(parquet_error)?;
        } else {
            col.typed::<DoubleType>()
                .write_batch(data, None, None)
                .map_err(parquet_error)?;
        }
        col.close().map_err(parquet_error)?;
        j += 1;
    }
    rg.close().map_err(parquet_error)?;
    Ok(())
}

/// One CSV line of `row` as [`Table::to_csv`] writes it (integers for the count columns).
pub fn csv_line(out: &mut String, row: &[f64], integer: &[bool]) {
    for (j, (v, int)) in row.iter().zip(integer).enumerate() {
        if j > 0 {
            out.push(',');
        }
        if *int {
            let _ = write!(out, "{}", *v as i64);
        } else {
            out.push_str(&num(*v));
        }
    }
    out.push('\n');
}

/// Which of `names` are stored as integers.
pub fn integer_columns(names: &[String]) -> Vec<bool> {
    names.iter().map(|n| is_integer(n)).collect()
}

pub(crate) fn writer_properties(metadata: &[(&str, String)]) -> WriterProperties {
    WriterProperties::builder()
        .set_compression(Compression::UNCOMPRESSED)
        .set_dictionary_enabled(false)
        .set_encoding(Encoding::PLAIN)
        .set_statistics_enabled(EnabledStatistics::Chunk)
        .set_created_by(format!("vtrack {}", env!("CARGO_PKG_VERSION")))
        .set_key_value_metadata(Some(
            metadata
                .iter()
                .map(|(k, v)| KeyValue::new(k.to_string(), v.clone()))
                .collect(),
        ))
        .build()
}

/// Up to `n` values of one column chunk; `got` counts the records read.
fn read_values<T: parquet::data_type::DataType>(
    r: &mut parquet::column::reader::ColumnReaderImpl<T>,
    n: usize,
    got: &mut usize,
) -> parquet::errors::Result<Vec<T::T>> {
    let mut v = Vec::with_capacity(n);
    while *got < n {
        let (records, _, _) = r.read_records(n - *got, None, None, &mut v)?;
        if records == 0 {
            break;
        }
        *got += records;
    }
    Ok(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Table {
        Table {
            names: vec![
                "time_s".into(),
                "contact_force_n".into(),
                "contact_points".into(),
            ],
            columns: vec![
                vec![0.0, 1e-5, 2e-5, 3e-5],
                vec![100e3, 1.0 / 3.0, -2.5e-300, 1.234_567_890_123e300],
                vec![1001.0, 0.0, 3.0, 1001.0],
            ],
        }
    }

    #[test]
    fn parquet_round_trip_is_exact() {
        // Parquet stores the IEEE doubles themselves: nothing is lost, unlike the CSV's ten digits.
        let t = sample();
        let bytes = t.to_parquet(&[("source", "test".into())]).unwrap();
        assert_eq!(&bytes[..4], b"PAR1");
        assert_eq!(&bytes[bytes.len() - 4..], b"PAR1");
        assert_eq!(Table::from_parquet(bytes, "t").unwrap(), t);
    }

    #[test]
    fn csv_round_trip_keeps_ten_digits_and_integers() {
        let t = sample();
        let csv = t.to_csv();
        assert!(csv.starts_with("time_s,contact_force_n,contact_points\n0,1.000000000e5,1001\n"));
        let back = Table::from_csv(&csv, "t").unwrap();
        for (a, b) in t
            .columns
            .iter()
            .flatten()
            .zip(back.columns.iter().flatten())
        {
            // {:.9e} keeps ten significant digits: relative error below 5e-10.
            assert!((a - b).abs() <= 5e-10 * a.abs(), "{a} {b}");
        }
    }

    #[test]
    fn bad_csv_names_the_line_and_column() {
        let e = Table::from_csv("time_s,x_m\n0,1\n1,abc\n", "timeseries.csv").unwrap_err();
        assert!(
            e.contains("line 3") && e.contains("x_m") && e.contains("abc"),
            "{e}"
        );
        let e = Table::from_csv("time_s,x_m\n0\n", "timeseries.csv").unwrap_err();
        assert!(e.contains("line 2") && e.contains("1 cells"), "{e}");
        assert!(Table::from_parquet(b"not parquet".to_vec(), "x.parquet").is_err());
    }
}
