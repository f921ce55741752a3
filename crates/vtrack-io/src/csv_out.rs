//! Writing CSV: every cell through the `csv` crate's writer (RFC 4180: a cell holding a
//! comma, a quote or a line break is quoted, quotes doubled), so that every row has exactly
//! as many cells as its header whatever a station name or a rule's action says; files are
//! written under a temporary name and renamed when complete.

use crate::error::Error;
use crate::run_dir::AtomicWriter;
use std::path::{Path, PathBuf};

/// A CSV file written row by row, renamed into place by [`CsvFile::commit`] (removed if
/// dropped uncommitted).
pub struct CsvFile {
    w: csv::Writer<AtomicWriter>,
    path: PathBuf,
    width: usize,
}

impl CsvFile {
    /// Creates `dir/name` (under a temporary name) and writes the header.
    pub fn create(dir: &Path, name: &str, header: &[&str]) -> Result<Self, Error> {
        let path = dir.join(name);
        let mut w = csv::WriterBuilder::new()
            .flexible(false)
            .from_writer(AtomicWriter::create(dir, name)?);
        w.write_record(header).map_err(|e| Error::write(&path, e))?;
        Ok(CsvFile {
            w,
            path,
            width: header.len(),
        })
    }

    /// Writes one row (as many cells as the header).
    pub fn row<I, T>(&mut self, cells: I) -> Result<(), Error>
    where
        I: IntoIterator<Item = T>,
        T: AsRef<[u8]>,
    {
        self.w
            .write_record(cells)
            .map_err(|e| Error::write(&self.path, e))
    }

    /// The number of cells of every row.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Flushes, syncs and renames the file into place.
    pub fn commit(self) -> Result<(), Error> {
        let path = self.path;
        let inner = self
            .w
            .into_inner()
            .map_err(|e| Error::write(&path, e.error()))?;
        inner.commit()
    }
}

/// A whole CSV table as text (header, then the rows).
pub fn to_csv<R, I, T>(header: &[&str], rows: R) -> String
where
    R: IntoIterator<Item = I>,
    I: IntoIterator<Item = T>,
    T: AsRef<[u8]>,
{
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    // Writing into memory cannot fail.
    let _ = w.write_record(header);
    for r in rows {
        let _ = w.write_record(r);
    }
    String::from_utf8(w.into_inner().unwrap_or_default()).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cell_with_a_comma_quote_or_newline_is_quoted() {
        let t = to_csv(
            &["a", "b"],
            [vec!["KAI, north", "say \"hi\""], vec!["x\ny", "1"]],
        );
        assert_eq!(t, "a,b\n\"KAI, north\",\"say \"\"hi\"\"\"\n\"x\ny\",1\n");
        let mut r = csv::Reader::from_reader(t.as_bytes());
        for rec in r.records() {
            assert_eq!(rec.unwrap().len(), 2);
        }
    }
}
