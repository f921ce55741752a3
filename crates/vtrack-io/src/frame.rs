//! A table of mixed columns (numbers and text) for sweep results: one row per case, the swept
//! inputs, the case's id, status and error, and its outputs. CSV by the `csv` crate (quoting
//! where needed) and Parquet (DOUBLE and UTF-8 BYTE_ARRAY columns, PLAIN, uncompressed), which
//! pandas reads with `read_csv` and `read_parquet`. A missing number (a failed case) is NaN.

use parquet::basic::{ConvertedType, Repetition};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use std::sync::Arc;

/// One column of a [`Frame`].
#[derive(Clone, Debug, PartialEq)]
pub enum Column {
    Num(Vec<f64>),
    Text(Vec<String>),
}

impl Column {
    pub fn len(&self) -> usize {
        match self {
            Column::Num(v) => v.len(),
            Column::Text(v) => v.len(),
        }
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Cell `i` as CSV text (numbers with ten significant digits, NaN as empty).
    fn cell(&self, i: usize) -> String {
        match self {
            Column::Num(v) if v[i].is_nan() => String::new(),
            // Whole numbers (indices, counts, most axis values) as integers.
            Column::Num(v) if v[i].fract() == 0.0 && v[i].abs() < 1e15 => {
                format!("{}", v[i] as i64)
            }
            Column::Num(v) => crate::table::num(v[i]),
            Column::Text(v) => v[i].clone(),
        }
    }
}

/// Named columns of equal length.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Frame {
    pub columns: Vec<(String, Column)>,
}

impl Frame {
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, |c| c.1.len())
    }

    pub fn column(&self, name: &str) -> Option<&Column> {
        self.columns.iter().find(|c| c.0 == name).map(|c| &c.1)
    }

    /// The first cell of a text column that is not a number: (row, first = 0; the cell).
    pub fn first_non_number(&self, name: &str) -> Option<(usize, &str)> {
        match self.column(name)? {
            Column::Num(_) => None,
            Column::Text(t) => t
                .iter()
                .enumerate()
                .find(|(_, s)| !s.is_empty() && s.parse::<f64>().is_err())
                .map(|(i, s)| (i, s.as_str())),
        }
    }

    /// The numbers of a column (None for a text or absent column).
    pub fn numbers(&self, name: &str) -> Option<&[f64]> {
        match self.column(name)? {
            Column::Num(v) => Some(v),
            Column::Text(_) => None,
        }
    }

    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        let _ = w.write_record(self.columns.iter().map(|c| c.0.as_str()));
        for i in 0..self.rows() {
            let _ = w.write_record(self.columns.iter().map(|c| c.1.cell(i)));
        }
        String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
    }

    /// Reads a CSV written by [`Frame::to_csv`]: a column whose cells all parse as numbers
    /// (empty = NaN) is numeric, any other is text.
    pub fn from_csv(text: &str, what: &str) -> Result<Frame, String> {
        Self::from_delimited(text, what, b',')
    }

    /// [`Frame::from_csv`] with another delimiter (`;` for a decimal-comma locale's files).
    pub fn from_delimited(text: &str, what: &str, delimiter: u8) -> Result<Frame, String> {
        let mut r = csv::ReaderBuilder::new()
            .flexible(false)
            .delimiter(delimiter)
            .from_reader(text.trim_start_matches('\u{feff}').as_bytes());
        let names: Vec<String> = r
            .headers()
            .map_err(|e| format!("{what}: {}", crate::points::csv_message(&e)))?
            .iter()
            .map(str::to_string)
            .collect();
        let mut cells: Vec<Vec<String>> = vec![Vec::new(); names.len()];
        for rec in r.records() {
            let rec = rec.map_err(|e| {
                let line = e.position().map_or(0, |p| p.line());
                format!("{what}, line {line}: {}", crate::points::csv_message(&e))
            })?;
            for (j, c) in rec.iter().enumerate() {
                cells[j].push(c.to_string());
            }
        }
        let columns = names
            .into_iter()
            .zip(cells)
            .map(|(n, c)| {
                let nums: Option<Vec<f64>> = c
                    .iter()
                    .map(|s| {
                        if s.is_empty() {
                            Some(f64::NAN)
                        } else {
                            s.parse().ok()
                        }
                    })
                    .collect();
                match nums {
                    Some(v) if !c.iter().all(String::is_empty) || c.is_empty() => {
                        (n, Column::Num(v))
                    }
                    _ => (n, Column::Text(c)),
                }
            })
            .collect();
        Ok(Frame { columns })
    }

    /// The frame as a Parquet file with `metadata` in its key-value metadata.
    pub fn to_parquet(&self, metadata: &[(&str, String)]) -> Result<Vec<u8>, String> {
        let err = |e: parquet::errors::ParquetError| format!("Parquet: {e}");
        let fields = self
            .columns
            .iter()
            .map(|(n, c)| {
                let b = match c {
                    Column::Num(_) => Type::primitive_type_builder(n, parquet::basic::Type::DOUBLE),
                    Column::Text(_) => {
                        Type::primitive_type_builder(n, parquet::basic::Type::BYTE_ARRAY)
                            .with_converted_type(ConvertedType::UTF8)
                    }
                };
                b.with_repetition(Repetition::REQUIRED)
                    .build()
                    .map(Arc::new)
            })
            .collect::<Result<Vec<_>, _>>()
            .map_err(err)?;
        let schema = Type::group_type_builder("vtrack_sweep")
            .with_fields(fields)
            .build()
            .map_err(err)?;
        let props = crate::table::writer_properties(metadata);
        let mut buf = Vec::new();
        let mut w =
            SerializedFileWriter::new(&mut buf, Arc::new(schema), Arc::new(props)).map_err(err)?;
        let mut rg = w.next_row_group().map_err(err)?;
        let mut j = 0;
        while let Some(mut col) = rg.next_column().map_err(err)? {
            match &self.columns[j].1 {
                Column::Num(v) => {
                    col.typed::<DoubleType>()
                        .write_batch(v, None, None)
                        .map_err(err)?;
                }
                Column::Text(v) => {
                    let b: Vec<ByteArray> = v.iter().map(|s| ByteArray::from(s.as_str())).collect();
                    col.typed::<ByteArrayType>()
                        .write_batch(&b, None, None)
                        .map_err(err)?;
                }
            }
            col.close().map_err(err)?;
            j += 1;
        }
        rg.close().map_err(err)?;
        w.close().map_err(err)?;
        Ok(buf)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_round_trip_keeps_text_numbers_and_missing_values() {
        let f = Frame {
            columns: vec![
                (
                    "case_id".into(),
                    Column::Text(vec!["a1".into(), "b,2 \"q\"".into()]),
                ),
                (
                    "peak_n".into(),
                    Column::Num(vec![321790.974503944, f64::NAN]),
                ),
            ],
        };
        let back = Frame::from_csv(&f.to_csv(), "cases.csv").unwrap();
        assert_eq!(back.column("case_id"), f.column("case_id"));
        let p = back.numbers("peak_n").unwrap();
        assert!((p[0] - 321790.9745).abs() < 1e-3 && p[1].is_nan());
        assert!(f.to_parquet(&[]).unwrap().starts_with(b"PAR1"));
    }
}
