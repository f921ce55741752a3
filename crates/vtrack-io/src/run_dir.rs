//! A run folder: checked before the run, each file written to a temporary file and renamed
//! into place only when complete (an interrupted or failed write never leaves a half-written
//! file), the summary last; and a finished run read back.

use crate::error::Error;
use crate::table::{num, Table};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use vtrack_core::results::{RunResults, Summary, TimeSeries, NCOL, SERIES_COLUMNS};
use vtrack_core::spectrum::Spectrum;

/// Highest frequency written to the spectrum tables, Hz (the peaks are searched on the full
/// spectrum; beyond 10 kHz the Hermite rail and the contact discretisation are not resolved).
pub const SPECTRUM_TABLE_MAX_HZ: f64 = 10_000.0;

/// A temporary name of its own for `dir/name` per call: writers of the same file in parallel
/// (sweep workers, Dask tasks committing sweep.toml) must not rename each other's temporary
/// away.
fn temporary(dir: &Path, name: &str) -> std::path::PathBuf {
    static SERIAL: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let serial = SERIAL.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    dir.join(format!(".{name}.{}.{serial}.tmp", std::process::id()))
}

/// Writes `contents` to `dir/name` atomically.
pub fn write_atomic(dir: &Path, name: &str, contents: &[u8]) -> Result<(), Error> {
    let tmp = temporary(dir, name);
    let dest = dir.join(name);
    let result = std::fs::File::create(&tmp)
        .and_then(|mut f| f.write_all(contents).and_then(|_| f.sync_all()))
        .and_then(|_| std::fs::rename(&tmp, &dest));
    if let Err(e) = result {
        // Never leave a temporary behind.
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::write(dest, e));
    }
    Ok(())
}

/// A file written row by row under a temporary name and renamed when complete (removed if
/// abandoned or dropped uncommitted): long outputs streamed without holding them in memory.
pub struct AtomicWriter {
    tmp: std::path::PathBuf,
    dest: std::path::PathBuf,
    w: Option<std::io::BufWriter<std::fs::File>>,
}

impl AtomicWriter {
    pub fn create(dir: &Path, name: &str) -> Result<Self, Error> {
        let tmp = temporary(dir, name);
        let dest = dir.join(name);
        let f = std::fs::File::create(&tmp).map_err(|e| Error::write(&dest, e))?;
        Ok(Self {
            tmp,
            dest,
            w: Some(std::io::BufWriter::new(f)),
        })
    }

    /// Flushes, syncs and renames into place.
    pub fn commit(mut self) -> Result<(), Error> {
        let w = self.w.take().expect("committed once");
        let r = w
            .into_inner()
            .map_err(|e| e.into_error())
            .and_then(|f| f.sync_all())
            .and_then(|_| std::fs::rename(&self.tmp, &self.dest));
        r.map_err(|e| {
            let _ = std::fs::remove_file(&self.tmp);
            Error::write(&self.dest, e)
        })
    }
}

impl std::io::Write for AtomicWriter {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.w.as_mut().expect("not committed").write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.w.as_mut().expect("not committed").flush()
    }
}

impl Drop for AtomicWriter {
    fn drop(&mut self) {
        if self.w.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// File format of the tables that grow with the run length (time series, pad forces).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum TableFormat {
    #[default]
    Csv,
    Parquet,
    Both,
}

impl std::str::FromStr for TableFormat {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "csv" => Ok(TableFormat::Csv),
            "parquet" => Ok(TableFormat::Parquet),
            "both" => Ok(TableFormat::Both),
            _ => Err(format!("'{s}': allowed csv | parquet | both")),
        }
    }
}

impl TableFormat {
    pub fn csv(self) -> bool {
        self != TableFormat::Parquet
    }

    pub fn parquet(self) -> bool {
        self != TableFormat::Csv
    }
}

pub fn timeseries_table(r: &RunResults) -> Table {
    Table::from_rows(SERIES_COLUMNS, &r.series.rows)
}

/// Pad force of every sleeper at the pad-table times: `time_s`, `sleeper_J_n`; with a
/// travelling window `time_s`, `first_sleeper`, `seat_K_n` (seat K is the track sleeper
/// first_sleeper + K of that row).
pub fn pad_table(r: &RunResults) -> Table {
    let ns = r.sleeper_count;
    let mut names = vec!["time_s".to_string()];
    let mut columns = vec![r.pad_times.clone()];
    if r.pad_first_sleeper.is_empty() {
        names.extend((0..ns).map(|j| format!("sleeper_{j}_n")));
    } else {
        names.push(WINDOW_FIRST_COLUMN.into());
        names.extend((0..ns).map(|j| format!("seat_{j}_n")));
        columns.push(r.pad_first_sleeper.iter().map(|&j| j as f64).collect());
    }
    columns.extend((0..ns).map(|j| {
        (0..r.pad_times.len())
            .map(|i| r.pad_forces[i * ns + j])
            .collect()
    }));
    Table { names, columns }
}

/// The column of a travelling window's pad table that names each row's first sleeper.
pub const WINDOW_FIRST_COLUMN: &str = "first_sleeper";

pub fn sleepers_csv(r: &RunResults) -> String {
    let mut s = String::from(
        "index,x_m,static_pad_force_n,peak_pad_force_n,peak_time_s,peak_ballast_force_n\n",
    );
    for p in &r.summary.sleepers {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{}",
            p.index,
            num(p.x_m),
            num(p.static_pad_force_n),
            num(p.peak_pad_force_n),
            num(p.peak_time_s),
            num(p.peak_ballast_force_n)
        );
    }
    s
}

pub fn spectrum_csv(force: &Spectrum, accel: &Spectrum) -> String {
    let mut s =
        String::from("frequency_hz,contact_force_amplitude_n,wheel_acceleration_amplitude_m_s2\n");
    for i in 0..force.frequency.len() {
        let f = force.frequency[i];
        if f > SPECTRUM_TABLE_MAX_HZ {
            break;
        }
        let _ = writeln!(
            s,
            "{},{},{}",
            num(f),
            num(force.amplitude[i]),
            num(accel.amplitude.get(i).copied().unwrap_or(0.0))
        );
    }
    s
}

/// Makes sure `dir` exists and can be written, before a run spends its time (a file in the
/// way, a read-only folder).
pub fn prepare(dir: &Path) -> Result<(), Error> {
    std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
    let probe = dir.join(".vtrack-write-check.tmp");
    std::fs::write(&probe, b"").map_err(|e| Error::write(dir, e))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

/// The list of the files vtrack wrote into a folder, one relative path a line: a rerun
/// removes exactly these (and nothing a user put there), so a folder never mixes two runs.
pub const MANIFEST: &str = ".vtrack-files";

/// Marks `dir` as being rewritten by a new run: removes the previous run's summary first
/// (it would mark a half-rewritten folder as complete), then every file vtrack wrote there
/// before (plots of another track model, spectra of `vtrack spectrum`, tables of the other
/// format).
pub fn begin(dir: &Path) -> Result<(), Error> {
    prepare(dir)?;
    remove_if_present(&dir.join("summary.json"))?;
    remove_stale_streams(dir)?;
    let listed = std::fs::read_to_string(dir.join(MANIFEST)).unwrap_or_default();
    for name in listed.lines().filter(|l| is_inside(l)) {
        remove_if_present(&dir.join(name))?;
    }
    if listed.is_empty() {
        // A folder of a vtrack older than the manifest: its plots and spectra folders.
        for sub in ["plots", "spectra"] {
            let Ok(entries) = std::fs::read_dir(dir.join(sub)) else {
                continue;
            };
            for e in entries.flatten() {
                let p = e.path();
                if matches!(
                    p.extension().and_then(|x| x.to_str()),
                    Some("svg" | "png" | "csv")
                ) {
                    remove_if_present(&p)?;
                }
            }
        }
    }
    remove_if_present(&dir.join(MANIFEST))
}

/// Removes the temporaries of streamed tables ([`crate::stream::TableStream`]) that another
/// process left behind (a run killed by SIGKILL or a power cut cannot clean up after itself):
/// `.timeseries.*.PID.N.tmp` and `.pad_forces.*.PID.N.tmp` of any PID but this one's.
fn remove_stale_streams(dir: &Path) -> Result<(), Error> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(());
    };
    let ours = format!(".{}.", std::process::id());
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().to_string();
        let streamed = name.starts_with(".timeseries.") || name.starts_with(".pad_forces.");
        if streamed && name.ends_with(".tmp") && !name.contains(&ours) {
            remove_if_present(&e.path())?;
        }
    }
    Ok(())
}

/// Adds files (relative to `dir`) to the folder's manifest, before they are written.
pub fn record(dir: &Path, names: &[String]) -> Result<(), Error> {
    let old = std::fs::read_to_string(dir.join(MANIFEST)).unwrap_or_default();
    let mut all: Vec<&str> = old.lines().filter(|l| is_inside(l)).collect();
    for n in names {
        if !all.contains(&n.as_str()) {
            all.push(n);
        }
    }
    let mut text = all.join("\n");
    text.push('\n');
    write_atomic(dir, MANIFEST, text.as_bytes())
}

/// A relative path that stays inside its folder (a damaged manifest must not reach out).
fn is_inside(name: &str) -> bool {
    let p = Path::new(name);
    !name.is_empty()
        && p.is_relative()
        && p.components()
            .all(|c| matches!(c, std::path::Component::Normal(_)))
}

fn remove_if_present(p: &Path) -> Result<(), Error> {
    match std::fs::remove_file(p) {
        Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(Error::write(p, e)),
        _ => Ok(()),
    }
}

/// Writes the data files of a run into `dir` (after [`begin`]; the figures are the front
/// end's), the summary last: its presence marks a complete set.
pub fn write_results(
    dir: &Path,
    r: &RunResults,
    config_toml: &str,
    format: TableFormat,
) -> Result<Vec<String>, Error> {
    write_run_files(dir, r, config_toml, format, true)
}

/// [`write_results`] for a run whose time series and pad tables were streamed
/// ([`crate::stream::TableStream`], committed before): everything else, the summary last.
pub fn write_results_streamed(
    dir: &Path,
    r: &RunResults,
    config_toml: &str,
    format: TableFormat,
) -> Result<Vec<String>, Error> {
    write_run_files(dir, r, config_toml, format, false)
}

/// The Parquet key-value metadata of a run's tables.
pub fn parquet_metadata(preset: Option<&str>) -> Vec<(&'static str, String)> {
    vec![
        ("vtrack.version", env!("CARGO_PKG_VERSION").to_string()),
        ("vtrack.preset", preset.unwrap_or_default().to_string()),
        (
            "vtrack.units",
            "SI; the unit is the column name's suffix (_s, _m, _n, _m_s, _m_s2, _n_m)".into(),
        ),
    ]
}

fn write_run_files(
    dir: &Path,
    r: &RunResults,
    config_toml: &str,
    format: TableFormat,
    tables: bool,
) -> Result<Vec<String>, Error> {
    let summary = serde_json::to_string_pretty(&r.summary)
        .map_err(|e| Error::write(dir.join("summary.json"), e))?;
    // A rerun into the same folder in another format must not leave the old run's table.
    for (stem, keep) in [("csv", format.csv()), ("parquet", format.parquet())] {
        if !keep {
            for t in ["timeseries", "pad_forces"] {
                let _ = std::fs::remove_file(dir.join(format!("{t}.{stem}")));
            }
        }
    }
    let mut files: Vec<(String, Vec<u8>)> = vec![("config.toml".into(), config_toml.into())];
    let meta = parquet_metadata(r.summary.preset.as_deref());
    let kept: &[&str] = if tables {
        &["timeseries", "pad_forces"]
    } else {
        &[]
    };
    for &stem in kept {
        let table = if stem == "timeseries" {
            timeseries_table(r)
        } else {
            pad_table(r)
        };
        if format.csv() {
            files.push((format!("{stem}.csv"), table.to_csv().into_bytes()));
        }
        if format.parquet() {
            files.push((
                format!("{stem}.parquet"),
                table
                    .to_parquet(&meta)
                    .map_err(|e| Error::write(dir.join(format!("{stem}.parquet")), e))?,
            ));
        }
    }
    files.push(("sleepers.csv".into(), sleepers_csv(r).into_bytes()));
    files.push((
        "spectrum.csv".into(),
        spectrum_csv(&r.spectrum_force, &r.spectrum_acceleration).into_bytes(),
    ));
    files.push((
        "impact_spectrum.csv".into(),
        spectrum_csv(&r.impact_spectrum_force, &r.impact_spectrum_acceleration).into_bytes(),
    ));
    // The summary last: its presence marks a complete set.
    files.push(("summary.json".into(), (summary + "\n").into_bytes()));
    let mut names = Vec::new();
    record(dir, &files.iter().map(|f| f.0.clone()).collect::<Vec<_>>())?;
    for (name, body) in files {
        write_atomic(dir, &name, &body)?;
        names.push(name);
    }
    Ok(names)
}

/// A text file of a run folder.
pub fn read_text(dir: &Path, name: &str) -> Result<String, Error> {
    std::fs::read_to_string(dir.join(name)).map_err(|e| Error::read(dir.join(name), e))
}

/// A table of a finished run, from `stem.csv` or else `stem.parquet`.
pub fn read_table(dir: &Path, stem: &str) -> Result<Table, Error> {
    let csv = dir.join(format!("{stem}.csv"));
    let pq = dir.join(format!("{stem}.parquet"));
    if csv.exists() {
        Table::from_csv(
            &read_text(dir, &format!("{stem}.csv"))?,
            &csv.display().to_string(),
        )
        .map_err(|e| Error::format(&csv, e))
    } else if pq.exists() {
        let bytes = std::fs::read(&pq).map_err(|e| Error::read(&pq, e))?;
        Table::from_parquet(bytes, &pq.display().to_string()).map_err(|e| Error::format(&pq, e))
    } else {
        Err(Error::format(
            dir,
            format!("has neither {stem}.csv nor {stem}.parquet"),
        ))
    }
}

fn read_spectra(dir: &Path, name: &str) -> Result<(Spectrum, Spectrum), Error> {
    let path = dir.join(name);
    let t = Table::from_csv(&read_text(dir, name)?, &path.display().to_string())
        .map_err(|e| Error::format(&path, e))?;
    let col = |c: &str| {
        t.column(c)
            .map(<[f64]>::to_vec)
            .ok_or_else(|| Error::format(&path, format!("no column {c}")))
    };
    let f = col("frequency_hz")?;
    Ok((
        Spectrum {
            frequency: f.clone(),
            amplitude: col("contact_force_amplitude_n")?,
        },
        Spectrum {
            frequency: f,
            amplitude: col("wheel_acceleration_amplitude_m_s2")?,
        },
    ))
}

/// A finished run read back from its folder (for `vtrack plot` and `vtrack compare`), with
/// its saved configuration text. The spectra are those of the tables (up to
/// [`SPECTRUM_TABLE_MAX_HZ`]).
pub fn read_run(dir: &Path) -> Result<(RunResults, String), Error> {
    if !dir.join("summary.json").exists() {
        return Err(Error::NotARun {
            path: dir.to_path_buf(),
        });
    }
    let summary: Summary = serde_json::from_str(&read_text(dir, "summary.json")?)
        .map_err(|e| Error::format(dir.join("summary.json"), e))?;
    let config = read_text(dir, "config.toml").unwrap_or_default();
    let ts = read_table(dir, "timeseries")?;
    let mut cols = Vec::with_capacity(NCOL);
    for name in SERIES_COLUMNS {
        cols.push(
            ts.column(name).ok_or_else(|| {
                Error::format(dir, format!("the time series has no column {name}"))
            })?,
        );
    }
    let rows = (0..ts.rows())
        .map(|i| std::array::from_fn(|j| cols[j][i]))
        .collect();
    let pads = read_table(dir, "pad_forces")?;
    let pad_times = pads
        .column("time_s")
        .map(<[f64]>::to_vec)
        .unwrap_or_default();
    let pad_first_sleeper: Vec<usize> = pads
        .column(WINDOW_FIRST_COLUMN)
        .map(|c| c.iter().map(|&j| j as usize).collect())
        .unwrap_or_default();
    let skip = if pad_first_sleeper.is_empty() { 1 } else { 2 };
    let ns = pads.names.len().saturating_sub(skip);
    let mut pad_forces = Vec::with_capacity(pad_times.len() * ns);
    for i in 0..pad_times.len() {
        pad_forces.extend(pads.columns[skip..].iter().map(|c| c[i]));
    }
    let (spectrum_force, spectrum_acceleration) = read_spectra(dir, "spectrum.csv")?;
    let (impact_spectrum_force, impact_spectrum_acceleration) =
        read_spectra(dir, "impact_spectrum.csv")?;
    Ok((
        RunResults {
            summary,
            series: TimeSeries { rows },
            pad_times,
            pad_forces,
            sleeper_count: ns,
            pad_first_sleeper,
            spectrum_force,
            spectrum_acceleration,
            impact_spectrum_force,
            impact_spectrum_acceleration,
        },
        config,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parallel_writers_of_one_file_all_succeed_and_leave_no_temporary() {
        // The Dask sweep's workers each commit sweep.toml at start: with one shared temporary
        // name one writer's rename took the other's file away (ENOENT, seen in CI).
        let dir = std::env::temp_dir().join(format!("vtrack-atomic-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        std::thread::scope(|s| {
            for t in 0..8 {
                let dir = &dir;
                s.spawn(move || {
                    for k in 0..50 {
                        let text = format!("writer {t} round {k}\n").repeat(200);
                        write_atomic(dir, "shared.toml", text.as_bytes()).unwrap();
                    }
                });
            }
        });
        let names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert_eq!(names, vec!["shared.toml"]);
        // Whole, one writer's text: 200 equal lines.
        let text = std::fs::read_to_string(dir.join("shared.toml")).unwrap();
        let first = text.lines().next().unwrap().to_string();
        assert!(text.lines().count() == 200 && text.lines().all(|l| l == first));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
