//! Writing a run's files: each to a temporary file in the output folder, renamed into place
//! only when complete, so an interrupted or failed write never leaves a half-written file.

use crate::table::{num, Table};
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;
use vtrack_core::results::{RunResults, Summary, TimeSeries, NCOL, SERIES_COLUMNS};
use vtrack_core::spectrum::Spectrum;

/// Highest frequency written to the spectrum tables, Hz (the peaks are searched on the full
/// spectrum; beyond 10 kHz the Hermite rail and the contact discretisation are not resolved).
pub const SPECTRUM_TABLE_MAX_HZ: f64 = 10_000.0;

/// Writes `contents` to `dir/name` atomically.
pub fn write_atomic(dir: &Path, name: &str, contents: &[u8]) -> Result<(), String> {
    let tmp = dir.join(format!(".{name}.tmp"));
    let dest = dir.join(name);
    let mut f =
        std::fs::File::create(&tmp).map_err(|e| format!("cannot create {}: {e}", tmp.display()))?;
    f.write_all(contents)
        .and_then(|_| f.sync_all())
        .map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
    drop(f);
    std::fs::rename(&tmp, &dest)
        .map_err(|e| format!("cannot rename {} to {}: {e}", tmp.display(), dest.display()))
}

/// Writes a figure as `dir/stem.svg` and `dir/stem.png`.
pub fn write_figure(dir: &Path, stem: &str, figure: &crate::plot::Figure) -> Result<(), String> {
    let svg = figure.to_svg();
    write_atomic(dir, &format!("{stem}.svg"), svg.as_bytes())?;
    write_atomic(dir, &format!("{stem}.png"), &crate::png::render(&svg, 1.0)?)
}

/// File format of the tables that grow with the run length (time series, pad forces).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TableFormat {
    Csv,
    Parquet,
    Both,
}

impl TableFormat {
    fn csv(self) -> bool {
        self != TableFormat::Parquet
    }

    fn parquet(self) -> bool {
        self != TableFormat::Csv
    }
}

pub fn timeseries_table(r: &RunResults) -> Table {
    Table::from_rows(SERIES_COLUMNS, &r.series.rows)
}

/// Pad force of every sleeper at the pad-table times: `time_s`, `sleeper_J_n`.
pub fn pad_table(r: &RunResults) -> Table {
    let ns = r.sleeper_count;
    let mut names = vec!["time_s".to_string()];
    names.extend((0..ns).map(|j| format!("sleeper_{j}_n")));
    let mut columns = vec![r.pad_times.clone()];
    columns.extend((0..ns).map(|j| {
        (0..r.pad_times.len())
            .map(|i| r.pad_forces[i * ns + j])
            .collect()
    }));
    Table { names, columns }
}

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

/// Writes the plots (`plots/*.svg`, `*.png`) and `report.html` of a run into `dir`; returns
/// the names written.
pub fn draw(dir: &Path, r: &RunResults, config_toml: &str) -> Result<Vec<String>, String> {
    let plots = dir.join("plots");
    std::fs::create_dir_all(&plots)
        .map_err(|e| format!("cannot create {}: {e}", plots.display()))?;
    let figures = crate::figures::figures(r);
    let mut names = Vec::new();
    for (stem, fig) in &figures {
        write_figure(&plots, stem, fig)?;
        names.push(format!("plots/{stem}.svg"));
        names.push(format!("plots/{stem}.png"));
    }
    write_atomic(
        dir,
        "report.html",
        crate::report::html(r, &figures, config_toml).as_bytes(),
    )?;
    names.push("report.html".into());
    Ok(names)
}

/// Writes every output file of a run into `dir`, the summary last.
pub fn write_all(
    dir: &Path,
    r: &RunResults,
    config_toml: &str,
    format: TableFormat,
) -> Result<Vec<String>, String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    // A previous run's summary would mark a half-rewritten folder as complete.
    let _ = std::fs::remove_file(dir.join("summary.json"));
    let summary = serde_json::to_string_pretty(&r.summary).map_err(|e| e.to_string())?;
    // A rerun into the same folder in another format must not leave the old run's table.
    for (stem, keep) in [("csv", format.csv()), ("parquet", format.parquet())] {
        if !keep {
            for t in ["timeseries", "pad_forces"] {
                let _ = std::fs::remove_file(dir.join(format!("{t}.{stem}")));
            }
        }
    }
    let mut files: Vec<(String, Vec<u8>)> = vec![("config.toml".into(), config_toml.into())];
    let meta = [
        ("vtrack.version", env!("CARGO_PKG_VERSION").to_string()),
        (
            "vtrack.preset",
            r.summary.preset.clone().unwrap_or_default(),
        ),
        (
            "vtrack.units",
            "SI; the unit is the column name's suffix (_s, _m, _n, _m_s, _m_s2, _n_m)".into(),
        ),
    ];
    for (stem, table) in [
        ("timeseries", timeseries_table(r)),
        ("pad_forces", pad_table(r)),
    ] {
        if format.csv() {
            files.push((format!("{stem}.csv"), table.to_csv().into_bytes()));
        }
        if format.parquet() {
            files.push((format!("{stem}.parquet"), table.to_parquet(&meta)?));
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
    let mut names = draw(dir, r, config_toml)?;
    for (name, body) in files {
        write_atomic(dir, &name, &body)?;
        names.push(name);
    }
    Ok(names)
}

fn read_text(dir: &Path, name: &str) -> Result<String, String> {
    std::fs::read_to_string(dir.join(name))
        .map_err(|e| format!("cannot read {}: {e}", dir.join(name).display()))
}

/// A table of a finished run, from `stem.csv` or else `stem.parquet`.
pub fn read_table(dir: &Path, stem: &str) -> Result<Table, String> {
    let csv = dir.join(format!("{stem}.csv"));
    let pq = dir.join(format!("{stem}.parquet"));
    if csv.exists() {
        Table::from_csv(
            &read_text(dir, &format!("{stem}.csv"))?,
            &csv.display().to_string(),
        )
    } else if pq.exists() {
        let bytes = std::fs::read(&pq).map_err(|e| format!("cannot read {}: {e}", pq.display()))?;
        Table::from_parquet(bytes, &pq.display().to_string())
    } else {
        Err(format!(
            "{} has neither {stem}.csv nor {stem}.parquet",
            dir.display()
        ))
    }
}

fn read_spectra(dir: &Path, name: &str) -> Result<(Spectrum, Spectrum), String> {
    let path = dir.join(name).display().to_string();
    let t = Table::from_csv(&read_text(dir, name)?, &path)?;
    let col = |c: &str| {
        t.column(c)
            .map(<[f64]>::to_vec)
            .ok_or_else(|| format!("{path}: no column {c}"))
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
pub fn read_run(dir: &Path) -> Result<(RunResults, String), String> {
    if !dir.join("summary.json").exists() {
        return Err(format!(
            "{} is not a finished vtrack run: it has no summary.json",
            dir.display()
        ));
    }
    let summary: Summary = serde_json::from_str(&read_text(dir, "summary.json")?)
        .map_err(|e| format!("{}: {e}", dir.join("summary.json").display()))?;
    let config = read_text(dir, "config.toml").unwrap_or_default();
    let ts = read_table(dir, "timeseries")?;
    let mut cols = Vec::with_capacity(NCOL);
    for name in SERIES_COLUMNS {
        cols.push(
            ts.column(name).ok_or_else(|| {
                format!("{}: the time series has no column {name}", dir.display())
            })?,
        );
    }
    let rows = (0..ts.rows())
        .map(|i| std::array::from_fn(|j| cols[j][i]))
        .collect();
    let pads = read_table(dir, "pad_forces")?;
    let ns = pads.names.len().saturating_sub(1);
    let pad_times = pads
        .column("time_s")
        .map(<[f64]>::to_vec)
        .unwrap_or_default();
    let mut pad_forces = Vec::with_capacity(pad_times.len() * ns);
    for i in 0..pad_times.len() {
        pad_forces.extend(pads.columns[1..].iter().map(|c| c[i]));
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
            spectrum_force,
            spectrum_acceleration,
            impact_spectrum_force,
            impact_spectrum_acceleration,
        },
        config,
    ))
}
