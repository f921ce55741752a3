//! The tables that grow with the run (the time series and the pad forces) written while the
//! run goes, so that a run of any duration (a whole train over a long track) holds none of
//! them in memory: an [`Observer`] that turns every output step into one CSV line and one
//! row of a Parquet row group ([`ROW_GROUP_ROWS`] rows each), under temporary names.
//! [`TableStream::commit`] renames them into place after the front end has cleared the folder
//! ([`crate::run_dir::begin`]); a stream dropped uncommitted (a failed run) leaves nothing.
//!
//! The rows are the collector's own ([`vtrack_core::results::series_row`]) at the same output
//! steps ([`vtrack_core::results::output_decimation`]), so the files equal those written from
//! a run kept whole ([`crate::run_dir::write_results`]), byte for byte in CSV.

use crate::error::Error;
use crate::run_dir::{AtomicWriter, TableFormat};
use crate::table::{csv_line, integer_columns, parquet_writer, write_row_group};
use parquet::file::writer::SerializedFileWriter;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use vtrack_core::observer::{Flow, Observer, RunStart, Step};
use vtrack_core::results::{series_row, SERIES_COLUMNS};

/// Rows per Parquet row group of a narrow table (the time series: 13 MB a group).
pub const ROW_GROUP_ROWS: usize = 65_536;
/// Values per row group at most: a wide table (the pad forces of a long track, one column
/// per sleeper) takes fewer rows a group, so the group being filled stays below 16 MB.
pub const ROW_GROUP_VALUES: usize = 2 << 20;

/// One table in one format.
enum Sink {
    Csv {
        w: AtomicWriter,
        integer: Vec<bool>,
        line: String,
    },
    Parquet {
        w: SerializedFileWriter<AtomicWriter>,
        names: Vec<String>,
        /// The row group being filled, by column.
        columns: Vec<Vec<f64>>,
        group_rows: usize,
    },
}

impl Sink {
    fn csv(dir: &Path, name: &str, names: &[String]) -> Result<Sink, Error> {
        let mut w = AtomicWriter::create(dir, name)?;
        let header = names.join(",") + "\n";
        w.write_all(header.as_bytes())
            .map_err(|e| Error::write(dir.join(name), e))?;
        Ok(Sink::Csv {
            w,
            integer: integer_columns(names),
            line: String::with_capacity(names.len() * 17),
        })
    }

    fn parquet(
        dir: &Path,
        name: &str,
        names: &[String],
        meta: &[(&str, String)],
    ) -> Result<Sink, Error> {
        let w = AtomicWriter::create(dir, name)?;
        let w = parquet_writer(w, names, meta).map_err(|e| Error::write(dir.join(name), e))?;
        let group_rows = ROW_GROUP_ROWS
            .min(ROW_GROUP_VALUES / names.len().max(1))
            .max(256);
        Ok(Sink::Parquet {
            w,
            names: names.to_vec(),
            columns: names
                .iter()
                .map(|_| Vec::with_capacity(group_rows))
                .collect(),
            group_rows,
        })
    }

    fn push(&mut self, row: &[f64]) -> Result<(), String> {
        match self {
            Sink::Csv { w, integer, line } => {
                line.clear();
                csv_line(line, row, integer);
                w.write_all(line.as_bytes()).map_err(|e| e.to_string())
            }
            Sink::Parquet {
                w,
                names,
                columns,
                group_rows,
            } => {
                for (c, v) in columns.iter_mut().zip(row) {
                    c.push(*v);
                }
                if columns[0].len() >= *group_rows {
                    write_row_group(w, names, columns)?;
                    columns.iter_mut().for_each(Vec::clear);
                }
                Ok(())
            }
        }
    }

    fn commit(self) -> Result<(), String> {
        match self {
            Sink::Csv { w, .. } => w.commit().map_err(|e| e.to_string()),
            Sink::Parquet {
                mut w,
                names,
                columns,
                ..
            } => {
                if !columns[0].is_empty() {
                    write_row_group(&mut w, &names, &columns)?;
                }
                let w = w.into_inner().map_err(|e| format!("Parquet: {e}"))?;
                w.commit().map_err(|e| e.to_string())
            }
        }
    }
}

/// The streamed tables of one run folder (see the module documentation).
pub struct TableStream {
    dir: PathBuf,
    format: TableFormat,
    decimation: usize,
    metadata: Vec<(&'static str, String)>,
    /// (file name, sink) of the series and then the pad tables.
    series: Vec<(String, Sink)>,
    pads: Vec<(String, Sink)>,
    /// The pad table has a travelling window's layout (`first_sleeper`, seats).
    travelling: bool,
    pad_row: Vec<f64>,
    rows: usize,
    error: Option<Error>,
}

impl TableStream {
    /// Tables in `format` into `dir`, a row every `decimation` steps; `metadata` goes into the
    /// Parquet files. The files open when the run starts (the pad table's width is the
    /// model's sleeper count).
    pub fn new(
        dir: &Path,
        format: TableFormat,
        decimation: usize,
        metadata: Vec<(&'static str, String)>,
    ) -> Self {
        Self {
            dir: dir.to_path_buf(),
            format,
            decimation: decimation.max(1),
            metadata,
            series: vec![],
            pads: vec![],
            pad_row: vec![],
            travelling: false,
            rows: 0,
            error: None,
        }
    }

    /// The file names this stream writes (for the folder's manifest).
    pub fn names(&self) -> Vec<String> {
        let mut v = vec![];
        for stem in ["timeseries", "pad_forces"] {
            if self.format.csv() {
                v.push(format!("{stem}.csv"));
            }
            if self.format.parquet() {
                v.push(format!("{stem}.parquet"));
            }
        }
        v
    }

    /// Output rows written so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The first write error, if any (the run was stopped at it).
    pub fn error(&self) -> Option<&Error> {
        self.error.as_ref()
    }

    fn open(&mut self, sleepers: usize, travelling: bool) -> Result<(), Error> {
        let series: Vec<String> = SERIES_COLUMNS.iter().map(|s| s.to_string()).collect();
        // The layout of `run_dir::pad_table`.
        let mut pads = vec!["time_s".to_string()];
        if travelling {
            pads.push(crate::run_dir::WINDOW_FIRST_COLUMN.into());
            pads.extend((0..sleepers).map(|j| format!("seat_{j}_n")));
        } else {
            pads.extend((0..sleepers).map(|j| format!("sleeper_{j}_n")));
        }
        self.travelling = travelling;
        for (stem, names, out) in [
            ("timeseries", &series, &mut self.series),
            ("pad_forces", &pads, &mut self.pads),
        ] {
            if self.format.csv() {
                let name = format!("{stem}.csv");
                out.push((name.clone(), Sink::csv(&self.dir, &name, names)?));
            }
            if self.format.parquet() {
                let name = format!("{stem}.parquet");
                let sink = Sink::parquet(&self.dir, &name, names, &self.metadata)?;
                out.push((name, sink));
            }
        }
        self.pad_row = vec![0.0; sleepers + 1 + usize::from(travelling)];
        Ok(())
    }

    fn write(&mut self, s: &Step<'_>) -> Result<(), Error> {
        let row = series_row(s);
        for (name, sink) in &mut self.series {
            sink.push(&row)
                .map_err(|e| Error::write(self.dir.join(&*name), e))?;
        }
        self.pad_row[0] = s.time;
        if self.travelling {
            self.pad_row[1] = s.first_sleeper as f64;
            self.pad_row[2..].copy_from_slice(s.pad_forces);
        } else {
            self.pad_row[1..].copy_from_slice(s.pad_forces);
        }
        for (name, sink) in &mut self.pads {
            sink.push(&self.pad_row)
                .map_err(|e| Error::write(self.dir.join(&*name), e))?;
        }
        self.rows += 1;
        Ok(())
    }

    /// Finishes every file and renames it into place; call after [`crate::run_dir::begin`]
    /// and [`crate::run_dir::record`] of [`TableStream::names`].
    pub fn commit(self) -> Result<(), Error> {
        if let Some(e) = self.error {
            return Err(e);
        }
        for (name, sink) in self.series.into_iter().chain(self.pads) {
            sink.commit()
                .map_err(|e| Error::write(self.dir.join(&name), e))?;
        }
        Ok(())
    }
}

impl Observer for TableStream {
    fn start(&mut self, run: &RunStart<'_>) {
        if let Err(e) = self.open(run.model.sleepers.len(), run.model.travelling) {
            self.error = Some(e);
        }
    }

    fn observe(&mut self, s: &Step<'_>) -> Flow {
        if self.error.is_some() {
            return Flow::Stop;
        }
        if !s.index.is_multiple_of(self.decimation) {
            return Flow::Continue;
        }
        match self.write(s) {
            Ok(()) => Flow::Continue,
            Err(e) => {
                self.error = Some(e);
                Flow::Stop
            }
        }
    }
}
